/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
 */
/* Experiment 1 of the paper (ramp to 1 rad in 1 s, then held; 5 s) with the
 * saturation-aware controller, run the way firmware runs it: every sample period,
 * ehb_sat_update (measurement -> u and the next controller state), then the
 * plant, here simulated by ehb_plant_step, moves on with u held.
 * Prints CSV (t, y_r, x1..x4, u) every EHB_EXAMPLE_EVERY samples. */
#include <stdio.h>

#include "ehb_api.h"
#include "ehb_controller.h"

#ifndef EHB_EXAMPLE_EVERY
#define EHB_EXAMPLE_EVERY 1000
#endif

static void ramp(double t, double* y, double* yd)
{
  *y = t < 1.0 ? t : 1.0;
  *yd = t < 1.0 ? 1.0 : 0.0;
}

/* the plant's derived parameters q_p (simulation only), through the raw casadi call */
static int plant_prepare(const double p_p[EHB_NPP], double q_p[EHB_NQP])
{
  const double* arg[ehb_plant_prepare_SZ_ARG];
  double* res[ehb_plant_prepare_SZ_RES];
  casadi_int iw[ehb_plant_prepare_SZ_IW + 1];
  double w[ehb_plant_prepare_SZ_W + 1];
  arg[0] = p_p;
  res[0] = q_p;
  return ehb_plant_prepare(arg, res, iw, w, 0);
}

/* the plant (simulation only): one RK4 step with u held, through the raw casadi call */
static int plant(double x[EHB_NX], double u, const double q_p[EHB_NQP], double dt)
{
  const double* arg[ehb_plant_step_SZ_ARG];
  double* res[ehb_plant_step_SZ_RES];
  casadi_int iw[ehb_plant_step_SZ_IW + 1];
  double w[ehb_plant_step_SZ_W + 1], next[EHB_NX];
  int i;
  arg[0] = x; arg[1] = &u; arg[2] = q_p; arg[3] = &dt;
  res[0] = next;
  if (ehb_plant_step(arg, res, iw, w, 0)) return 1;
  for (i = 0; i < EHB_NX; ++i) x[i] = next[i];
  return 0;
}

int main(void)
{
#if EHB_LAYOUT_VERSION != 143059729
#error "ehb_api.h is of another parameter layout than this example"
#endif
  const ehb_params p = EHB_PARAMS_DEFAULT;
  const double p_p[EHB_NPP] = EHB_PP_DEFAULT;
  double q_p[EHB_NQP];
  ehb_prepared q;
  const double dt = EHB_DT_DEFAULT;
  const long n_steps = (long)(5.0 / dt + 0.5);
  double x[EHB_NX] = {0}, u = 0, y, yd;
  ehb_state c;
  long k;
  int rc;

  if (plant_prepare(p_p, q_p)) return 1;
  if ((rc = ehb_prepare(&p, &q)) != EHB_OK) {  /* e.g. a parameter out of its range */
    fprintf(stderr, "ehb_prepare: %s\n", ehb_strerror(rc));
    return 1;
  }
  ramp(0.0, &y, &yd);
  if (ehb_sat_init(&q, x, y, yd, &c) != EHB_OK) return 1;
  printf("t,y_r,x1,x2,x3,x4,u\n");
  for (k = 0; k < n_steps; ++k) {
    const double t = (double)k * dt;
    ramp(t, &y, &yd);
    if ((rc = ehb_sat_update(&q, x, y, yd, dt, &c, &u)) != EHB_OK) {  /* u is 0 */
      fprintf(stderr, "ehb_sat_update: %s\n", ehb_strerror(rc));
      return 1;
    }
    if (k % EHB_EXAMPLE_EVERY == 0) {
      printf("%.5f,%.6f,%.9f,%.9f,%.9f,%.9f,%.9f\n", t, y, x[0], x[1], x[2], x[3], u);
    }
    if (plant(x, u, q_p, dt)) return 1;
  }
  return 0;
}
