/* The portable expf/logf/sinf/cosf of the Cortex-M4 check (validate/firmware/portable_libm.c)
 * against glibc's double exp/log/sin/cos: prints the largest error in ulps of the float
 * result over every STRIDE-th float (finite, normal results; sin and cos for |x| <= 1e5). */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define STRIDE 997u

float __wrap_expf(float x);
float __wrap_logf(float x);
float __wrap_sinf(float x);
float __wrap_cosf(float x);

static double ulps(float got, double exact)
{
  const float nearest = (float)exact;
  const double ulp = (double)nearest - (double)nextafterf(nearest, 0.0f);
  return fabs((double)got - exact) / ulp;
}

static void worst(double* w, float got, double exact)
{
  if (fabs(exact) >= 1.17549435e-38 && exact <= 3.4e38 && ulps(got, exact) > *w) {
    *w = ulps(got, exact);
  }
}

int main(void)
{
  double w_exp = 0, w_log = 0, w_sin = 0, w_cos = 0;
  uint32_t b;
  float x;
  for (b = 0; b < 0xff800000u; b += STRIDE) {
    memcpy(&x, &b, sizeof x);
    if (x != x) continue;
    worst(&w_exp, __wrap_expf(x), exp((double)x));
    if (x > 0 && x != 1.0f) worst(&w_log, __wrap_logf(x), log((double)x));
    if (fabsf(x) <= 1e5f) {
      worst(&w_sin, __wrap_sinf(x), sin((double)x));
      worst(&w_cos, __wrap_cosf(x), cos((double)x));
    }
  }
  printf("%.6f %.6f %.6f %.6f\n", w_exp, w_log, w_sin, w_cos);
  return 0;
}
