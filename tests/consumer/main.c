/* A firmware-like consumer of the generated package: one controller step from rest. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "ehb_api.h"

int main(void)
{
  ehb_params p = EHB_PARAMS_DEFAULT;
  ehb_prepared q;
  ehb_state c;
  const double x[EHB_NX] = {0.0, 0.0, 0.0, 0.0};
  double u = 1.0;
  p.u_max = 20.0;
  const double k1 = p.k1;
  p.k1 = NAN;  /* a parameter that is not a number is refused */
  if (ehb_prepare(&p, &q) != EHB_ERR_NONFINITE) return 5;
  p.k1 = k1;
  p.u_max = -5.0;  /* a negative torque limit is refused, by name, and q cannot run */
  if (ehb_prepare(&p, &q) != EHB_ERR_PARAM(EHB_PC_U_MAX)) return 6;
  if (q.param != EHB_PC_U_MAX || strcmp(ehb_param_name(EHB_ERR_PARAM(q.param)), "u_max")) {
    return 7;
  }
  if (ehb_sat_init(&q, x, 0.0, 1.0, &c) != EHB_ERR_UNPREPARED) return 8;
  p.u_max = 20.0;
  if (ehb_prepare(&p, &q) != EHB_OK) return 4;
  if (ehb_prepare(0, 0) != EHB_ERR_NULL) return 9;
  if (ehb_sat_init(&q, x, 0.0, 1.0, &c) != EHB_OK) return 1;
  /* refused calls write u = 0 and leave the state as it was */
  if (ehb_sat_update(&q, x, 0.0, 1.0, 0.0, &c, &u) != EHB_ERR_DT || u != 0.0) return 10;
  if (ehb_sat_update(&q, 0, 0.0, 1.0, EHB_DT_DEFAULT, &c, &u) != EHB_ERR_NULL) return 11;
  if (ehb_sat_update(&q, x, 0.0, 1.0, EHB_DT_DEFAULT, &c, 0) != EHB_ERR_NULL) return 12;
  if (ehb_sat_update(&q, x, 0.0, 1.0, EHB_DT_DEFAULT, &c, &u) != EHB_OK) return 2;
  printf("u = %.9g\n", u);
  return (u >= -20.0 && u <= 20.0) ? 0 : 3;
}
