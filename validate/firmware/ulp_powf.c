/* powf rounded one ulp up, linked with -Wl,--wrap=powf into a third host build: how the run
 * responds to one-ulp differences between C libraries (the bound of the Cortex-M4 check). */
#include <math.h>

float __real_powf(float base, float exponent);
float __wrap_powf(float base, float exponent);

float __wrap_powf(float base, float exponent)
{
  return nextafterf(__real_powf(base, exponent), INFINITY);
}
