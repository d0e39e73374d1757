/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen` (ehbfta codegen).
 * Generator: ehbfta 0.1.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: sha256 b712488a2e0a7d5a533de7b2657055b8f1263a6618918d0b4401281d87dc14a9.
 */
/* N-step simulation loops around the generated closed_loop_step functions.
 * No heap, no static state: the casadi work arrays live on the stack and are
 * a few words long (the *_SZ_* macros of the generated headers). */
#include <math.h>

#include "ehb_simulate.h"

long ehb_ft_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[ehb_ft_closed_loop_step_SZ_ARG];
  casadi_real* res[ehb_ft_closed_loop_step_SZ_RES];
  casadi_int iw[ehb_ft_closed_loop_step_SZ_IW > 0 ? ehb_ft_closed_loop_step_SZ_IW : 1];
  casadi_real w[ehb_ft_closed_loop_step_SZ_W > 0 ? ehb_ft_closed_loop_step_SZ_W : 1];
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    arg[0] = s + k * EHB_NS;
    arg[1] = y_r + k;
    arg[2] = yd_r + k;
    arg[3] = p_c;
    arg[4] = p_p;
    arg[5] = &dt;
    res[0] = s + (k + 1) * EHB_NS;
    res[1] = u ? u + k : 0;
    res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_ft_closed_loop_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(res[0][i])) return k + 1;
    }
  }
  return 0;
}

long ehb_star_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[ehb_star_closed_loop_step_SZ_ARG];
  casadi_real* res[ehb_star_closed_loop_step_SZ_RES];
  casadi_int iw[ehb_star_closed_loop_step_SZ_IW > 0 ? ehb_star_closed_loop_step_SZ_IW : 1];
  casadi_real w[ehb_star_closed_loop_step_SZ_W > 0 ? ehb_star_closed_loop_step_SZ_W : 1];
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    arg[0] = s + k * EHB_NS;
    arg[1] = y_r + k;
    arg[2] = yd_r + k;
    arg[3] = p_c;
    arg[4] = p_p;
    arg[5] = &dt;
    res[0] = s + (k + 1) * EHB_NS;
    res[1] = u ? u + k : 0;
    res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_star_closed_loop_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(res[0][i])) return k + 1;
    }
  }
  return 0;
}

long ehb_f32_ft_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[ehb_f32_ft_closed_loop_step_SZ_ARG];
  casadi_float* res[ehb_f32_ft_closed_loop_step_SZ_RES];
  casadi_int iw[ehb_f32_ft_closed_loop_step_SZ_IW > 0 ? ehb_f32_ft_closed_loop_step_SZ_IW : 1];
  casadi_float w[ehb_f32_ft_closed_loop_step_SZ_W > 0 ? ehb_f32_ft_closed_loop_step_SZ_W : 1];
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    arg[0] = s + k * EHB_NS;
    arg[1] = y_r + k;
    arg[2] = yd_r + k;
    arg[3] = p_c;
    arg[4] = p_p;
    arg[5] = &dt;
    res[0] = s + (k + 1) * EHB_NS;
    res[1] = u ? u + k : 0;
    res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_f32_ft_closed_loop_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(res[0][i])) return k + 1;
    }
  }
  return 0;
}

long ehb_f32_star_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[ehb_f32_star_closed_loop_step_SZ_ARG];
  casadi_float* res[ehb_f32_star_closed_loop_step_SZ_RES];
  casadi_int iw[ehb_f32_star_closed_loop_step_SZ_IW > 0 ? ehb_f32_star_closed_loop_step_SZ_IW : 1];
  casadi_float w[ehb_f32_star_closed_loop_step_SZ_W > 0 ? ehb_f32_star_closed_loop_step_SZ_W : 1];
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    arg[0] = s + k * EHB_NS;
    arg[1] = y_r + k;
    arg[2] = yd_r + k;
    arg[3] = p_c;
    arg[4] = p_p;
    arg[5] = &dt;
    res[0] = s + (k + 1) * EHB_NS;
    res[1] = u ? u + k : 0;
    res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_f32_star_closed_loop_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(res[0][i])) return k + 1;
    }
  }
  return 0;
}

