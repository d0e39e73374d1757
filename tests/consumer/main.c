/* A firmware-like consumer of the generated package: one controller step from rest. */
#include <math.h>
#include <stdio.h>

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
  if (ehb_prepare(&p, &q) != EHB_OK) return 4;
  if (ehb_sat_init(&q, x, 0.0, 1.0, &c) != EHB_OK) return 1;
  if (ehb_sat_update(&q, x, 0.0, 1.0, EHB_DT_DEFAULT, &c, &u) != EHB_OK) return 2;
  printf("u = %.9g\n", u);
  return (u >= -20.0 && u <= 20.0) ? 0 : 3;
}
