/* A float32-only firmware consumer (no double library linked): one step from rest, and
 * the model digest the library was generated from. */
#include <stdio.h>
#include <string.h>

#include "ehb_api.h"

int main(void)
{
  ehb_f32_params p = EHB_PARAMS_DEFAULT;
  ehb_f32_prepared q;
  ehb_f32_state c;
  const float x[EHB_NX] = {0.0f, 0.0f, 0.0f, 0.0f};
  float u = 1.0f;
  p.u_max = 20.0f;
  if (strcmp(ehb_model_digest(), EHB_MODEL_DIGEST) != 0) return 6;
  if (ehb_f32_prepare(&p, &q) != EHB_OK) return 4;
  if (ehb_f32_sat_init(&q, x, 0.0f, 1.0f, &c) != EHB_OK) return 1;
  if (ehb_f32_sat_update(&q, x, 0.0f, 1.0f, 1e-5f, &c, &u) != EHB_OK) return 2;
  printf("u = %.9g\n", (double)u);
  return (u >= -20.0f && u <= 20.0f) ? 0 : 3;
}
