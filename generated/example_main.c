/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen` (ehbfta codegen).
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: sha256 08c40e69065d77509e59a4144b6c2f27c475b5ead57d54e50801524ece0beb5a.
 */
/* Experiment 1 of the paper (ramp to 1 rad in 1 s, then held; 5 s) with the
 * finite-time controller, run the way firmware runs it: every sample period,
 * controller_update (measurement -> u and the next controller state), then the
 * plant, here simulated by plant_step, moves on with u held.
 * Prints CSV (t, y_r, x1..x4, u) every EHB_EXAMPLE_EVERY samples. */
#include <stdio.h>

#include "ehb_simulate.h"

#ifndef EHB_EXAMPLE_EVERY
#define EHB_EXAMPLE_EVERY 1000
#endif

#define MAX2(a, b) ((a) > (b) ? (a) : (b))
#define SZ_ARG MAX2(ehb_ft_controller_update_SZ_ARG, ehb_plant_step_SZ_ARG)
#define SZ_RES MAX2(ehb_ft_controller_update_SZ_RES, ehb_plant_step_SZ_RES)
#define SZ_IW MAX2(MAX2(ehb_ft_controller_update_SZ_IW, ehb_plant_step_SZ_IW), 1)
#define SZ_W MAX2(MAX2(ehb_ft_controller_update_SZ_W, ehb_plant_step_SZ_W), 1)

static void ramp(double t, double* y, double* yd)
{
  *y = t < 1.0 ? t : 1.0;
  *yd = t < 1.0 ? 1.0 : 0.0;
}

int main(void)
{
  const double p_c[EHB_NPC] = EHB_PC_DEFAULT;
  const double p_p[EHB_NPP] = EHB_PP_DEFAULT;
  const double dt = EHB_DT_DEFAULT;
  const long n_steps = (long)(5.0 / dt + 0.5);
  double x[EHB_NX] = {0}, x_next[EHB_NX], c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];
  double u = 0, y, yd;
  const double* arg[SZ_ARG];
  double* res[SZ_RES];
  casadi_int iw[SZ_IW];
  double w[SZ_W];
  long k;
  int i;

  ramp(0.0, &y, &yd);
  arg[0] = x; arg[1] = &y; arg[2] = &yd; arg[3] = p_c;
  res[0] = c;
  if (ehb_ft_controller_init(arg, res, iw, w, 0)) return 1;

  printf("t,y_r,x1,x2,x3,x4,u\n");
  for (k = 0; k < n_steps; ++k) {
    const double t = (double)k * dt;
    ramp(t, &y, &yd);
    arg[0] = x; arg[1] = &y; arg[2] = &yd; arg[3] = c; arg[4] = p_c; arg[5] = &dt;
    res[0] = &u; res[1] = c_next; res[2] = alpha;
    if (ehb_ft_controller_update(arg, res, iw, w, 0)) return 1;
    if (k % EHB_EXAMPLE_EVERY == 0) {
      printf("%.5f,%.6f,%.9f,%.9f,%.9f,%.9f,%.9f\n", t, y, x[0], x[1], x[2], x[3], u);
    }
    arg[0] = x; arg[1] = &u; arg[2] = p_p; arg[3] = &dt;
    res[0] = x_next;
    if (ehb_plant_step(arg, res, iw, w, 0)) return 1;
    for (i = 0; i < EHB_NX; ++i) x[i] = x_next[i];
    for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];
  }
  return 0;
}
