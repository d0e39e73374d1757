/* expf, logf, sinf and cosf in portable IEEE arithmetic, for the Cortex-M4 check: linked
 * with -Wl,--wrap=expf,--wrap=logf,--wrap=sinf,--wrap=cosf into both the host and the M4
 * build, so that the two run the same operations on the same IEEE numbers and must agree
 * bit for bit (C99: no contraction into fused multiply-adds, FLT_EVAL_METHOD 0 on both).
 * Beside the exact ones (sqrtf, fabsf, fmodf, ...) they are the libm calls the check
 * supports: every power term is |x|^r = expf(r logf|x|), every tanh one expf, and a model
 * file's sin and cos are sinf and cosf.  Accuracy: within 2 ulp of the correctly rounded
 * result (tests/test_firmware.py measures it; sinf/cosf for |x| <= 1e5); expf results
 * below FLT_MIN flush to 0. */
#include <math.h>
#include <stdint.h>
#include <string.h>

float __wrap_expf(float x);
float __wrap_logf(float x);

float __wrap_expf(float x)
{
  const float shift = 12582912.0f; /* 1.5 * 2^23: adding it rounds to an integer */
  float k, r, p, scale;
  uint32_t bits;
  if (x != x) return x;
  if (x > 88.72283f) return INFINITY;
  if (x < -87.33654f) return 0.0f;
  k = (x * 1.44269502f + shift) - shift; /* round(x / ln 2) */
  r = (x - k * 0.693145751953125f) - k * 1.42860677e-06f; /* ln 2 in two parts */
  /* e^r for |r| <= 0.347: Taylor to r^7 (truncation below 2^-26 relative) */
  p = 1.0f + r * (1.0f + r * (0.5f + r * (1.66666672e-01f + r * (4.16666679e-02f
      + r * (8.33333377e-03f + r * (1.38888892e-03f + r * 1.98412701e-04f))))));
  /* times 2^k built from its bits; 2^k = 2^(k-1) * 2 for k > 0, so that k = 128 works */
  bits = (uint32_t)((int32_t)k + (k > 0.0f ? 126 : 127)) << 23;
  memcpy(&scale, &bits, sizeof scale);
  return k > 0.0f ? p * scale * 2.0f : p * scale;
}

float __wrap_logf(float x)
{
  /* fdlibm's e_logf: log(m 2^e) = e ln 2 + log m, m in [sqrt(1/2), sqrt(2)), with
   * log m = f - s (f - R), f = m - 1, s = f / (2 + f), R from a polynomial in s^2 */
  const float lg1 = 6.6666668653e-01f, lg2 = 4.0000000596e-01f, lg3 = 2.8571429849e-01f,
      lg4 = 2.2222198546e-01f, lg5 = 1.8183572590e-01f, lg6 = 1.5313838422e-01f,
      lg7 = 1.4798198640e-01f;
  uint32_t bits;
  int32_t e;
  float m, f, s, z, w, R, hfsq, k;
  if (x != x || x == INFINITY) return x;
  if (x < 0.0f) return NAN;
  if (x == 0.0f) return -INFINITY;
  e = 0;
  if (x < 1.17549435e-38f) { /* subnormal: scale by 2^25 first */
    x *= 33554432.0f;
    e = -25;
  }
  memcpy(&bits, &x, sizeof bits);
  e += (int32_t)(bits >> 23) - 127;
  bits = (bits & 0x007fffffu) | 0x3f800000u; /* m in [1, 2) */
  memcpy(&m, &bits, sizeof m);
  if (m > 1.41421356f) {
    m *= 0.5f;
    ++e;
  }
  f = m - 1.0f;
  s = f / (2.0f + f);
  z = s * s;
  w = z * z;
  R = z * (lg1 + w * (lg3 + w * (lg5 + w * lg7))) + w * (lg2 + w * (lg4 + w * lg6));
  hfsq = 0.5f * f * f;
  k = (float)e;
  return k * 6.9313812256e-01f - ((hfsq - (s * (hfsq + R) + k * 9.0580006145e-06f)) - f);
}

/* sinf and cosf: x reduced by pi/2 in double (the Cortex-M4's double is libgcc's IEEE
 * software arithmetic, so both builds round alike), then FreeBSD's float kernels
 * __kernel_sindf/__kernel_cosdf on [-pi/4, pi/4], in double, rounded once to float.  The
 * reduction (pi/2 in two parts, the first of 33 bits) is exact for |x| < 2^20 pi/2; beyond
 * it the result loses accuracy (the loop's angles are a few rad). */
float __wrap_sinf(float x);
float __wrap_cosf(float x);

static double kernel_sin(double x)
{
  const double s1 = -0x15555554cbac77.0p-55, s2 = 0x111110896efbb2.0p-59,
      s3 = -0x1a00f9e2cae774.0p-65, s4 = 0x16cd878c3b46a7.0p-71;
  const double z = x * x, w = z * z, r = s3 + z * s4, s = z * x;
  return (x + s * (s1 + z * s2)) + s * w * r;
}

static double kernel_cos(double x)
{
  const double c0 = -0x1ffffffd0c5e81.0p-54, c1 = 0x155553e1053a42.0p-57,
      c2 = -0x16c087e80f1e27.0p-62, c3 = 0x199342e0ee5069.0p-68;
  const double z = x * x, w = z * z, r = c2 + z * c3;
  return ((1.0 + z * c0) + w * c1) + (w * z) * r;
}

/* x = n pi/2 + *y with |*y| <= pi/4 (about); returns n mod 4 */
static int reduce(float x, double* y)
{
  const double shift = 0x1.8p52, two_over_pi = 6.36619772367581382433e-01,
      pio2_1 = 1.57079631090164184570e+00, pio2_1t = 1.58932547735281966916e-08;
  const double n = ((double)x * two_over_pi + shift) - shift; /* round(x 2/pi) */
  *y = ((double)x - n * pio2_1) - n * pio2_1t;
  return (int)((long)n & 3);
}

float __wrap_sinf(float x)
{
  double y;
  if (x != x || x == INFINITY || x == -INFINITY) return x - x;
  switch (reduce(x, &y)) {
  case 0: return (float)kernel_sin(y);
  case 1: return (float)kernel_cos(y);
  case 2: return (float)-kernel_sin(y);
  default: return (float)-kernel_cos(y);
  }
}

float __wrap_cosf(float x)
{
  double y;
  if (x != x || x == INFINITY || x == -INFINITY) return x - x;
  switch (reduce(x, &y)) {
  case 0: return (float)kernel_cos(y);
  case 1: return (float)-kernel_sin(y);
  case 2: return (float)-kernel_cos(y);
  default: return (float)kernel_sin(y);
  }
}
