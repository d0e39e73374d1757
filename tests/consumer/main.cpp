// The same from C++: the headers declare extern "C".
#include <cstdio>
#include <cstring>

#include "ehb_api.h"

int main()
{
  ehb_f32_params p = EHB_PARAMS_DEFAULT;
  ehb_f32_prepared q;
  ehb_f32_state c;
  const float x[EHB_NX] = {0.0f, 0.0f, 0.0f, 0.0f};
  float u = 1.0f;
  p.u_max = -5.0f;  // refused by name: a negative limit would command reverse torque
  const int refused = ehb_f32_prepare(&p, &q);
  if (refused != EHB_ERR_PARAM(EHB_PC_U_MAX) || !std::strstr(ehb_strerror(refused), "u_max")) {
    return 5;
  }
  p.u_max = 20.0f;
  if (ehb_f32_prepare(&p, &q) != EHB_OK) return 4;
  if (ehb_f32_sat_init(&q, x, 0.0f, 1.0f, &c) != EHB_OK) return 1;
  if (ehb_f32_sat_update(&q, x, 0.0f, 1.0f, 1e-5f, &c, &u) != EHB_OK) return 2;
  std::printf("u = %.9g\n", static_cast<double>(u));
  return (u >= -20.0f && u <= 20.0f) ? 0 : 3;
}
