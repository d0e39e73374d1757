/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
 */
/* ehb_model_digest, in its own file: each precision's library holds a copy, and a
 * program that links both static libraries takes one. */
#include "ehb_api.h"

const char* ehb_model_digest(void)
{
  return EHB_MODEL_DIGEST;
}
