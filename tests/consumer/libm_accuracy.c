/* The portable expf/logf of the Cortex-M4 check (validate/firmware/portable_libm.c) against
 * glibc's double exp/log: prints the largest error in ulps of the float result over every
 * STRIDE-th float (finite, normal results). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define STRIDE 997u

float __wrap_expf(float x);
float __wrap_logf(float x);

static double ulps(float got, double exact)
{
  const float nearest = (float)exact;
  const double ulp = (double)nearest - (double)nextafterf(nearest, 0.0f);
  return fabs((double)got - exact) / ulp;
}

int main(void)
{
  double worst_exp = 0, worst_log = 0, e;
  uint32_t b;
  float x;
  for (b = 0; b < 0xff800000u; b += STRIDE) {
    memcpy(&x, &b, sizeof x);
    if (x != x) continue;
    e = exp((double)x);
    if (e >= 1.17549435e-38 && e <= 3.4e38 && ulps(__wrap_expf(x), e) > worst_exp) {
      worst_exp = ulps(__wrap_expf(x), e);
    }
    if (x > 0 && x != 1.0f && ulps(__wrap_logf(x), log((double)x)) > worst_log) {
      worst_log = ulps(__wrap_logf(x), log((double)x));
    }
  }
  printf("%.6f %.6f\n", worst_exp, worst_log);
  return 0;
}
