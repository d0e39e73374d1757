/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 d45b76ac6847d13307be1178dd2dc5b06452a432d94d5cae95f60f009c14562a.
 */
/* ehb_model_digest, in its own file: each precision's library holds a copy, and a
 * program that links both static libraries takes one. */
#include "ehb_api.h"

const char* ehb_model_digest(void)
{
  return EHB_MODEL_DIGEST;
}
