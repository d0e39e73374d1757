/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 08c40e69065d77509e59a4144b6c2f27c475b5ead57d54e50801524ece0beb5a.
 */
/* N-step simulation loops: controller_update, then plant_step, per sample.
 * No heap, no static state: the casadi work arrays live on the stack and are
 * a few words long (the *_SZ_* macros of the generated headers). */
#include <math.h>

#include "ehb_simulate.h"

#define MAX2(a, b) ((a) > (b) ? (a) : (b))

long ehb_ft_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[MAX2(ehb_ft_controller_update_SZ_ARG, ehb_plant_step_SZ_ARG)];
  casadi_real* res[MAX2(ehb_ft_controller_update_SZ_RES, ehb_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_ft_controller_update_SZ_IW, ehb_plant_step_SZ_IW), 1)];
  casadi_real w[MAX2(MAX2(ehb_ft_controller_update_SZ_W, ehb_plant_step_SZ_W), 1)];
  casadi_real u_k;
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const casadi_real* now = s + k * EHB_NS;
    casadi_real* next = s + (k + 1) * EHB_NS;
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = p_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX; res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_ft_controller_update(arg, res, iw, w, 0)) return -1;
    if (u) u[k] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = p_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_plant_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) return k + 1;
    }
  }
  return 0;
}

long ehb_star_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[MAX2(ehb_star_controller_update_SZ_ARG, ehb_plant_step_SZ_ARG)];
  casadi_real* res[MAX2(ehb_star_controller_update_SZ_RES, ehb_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_star_controller_update_SZ_IW, ehb_plant_step_SZ_IW), 1)];
  casadi_real w[MAX2(MAX2(ehb_star_controller_update_SZ_W, ehb_plant_step_SZ_W), 1)];
  casadi_real u_k;
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const casadi_real* now = s + k * EHB_NS;
    casadi_real* next = s + (k + 1) * EHB_NS;
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = p_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX; res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_star_controller_update(arg, res, iw, w, 0)) return -1;
    if (u) u[k] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = p_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_plant_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) return k + 1;
    }
  }
  return 0;
}

long ehb_sat_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[MAX2(ehb_sat_controller_update_SZ_ARG, ehb_plant_step_SZ_ARG)];
  casadi_real* res[MAX2(ehb_sat_controller_update_SZ_RES, ehb_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_sat_controller_update_SZ_IW, ehb_plant_step_SZ_IW), 1)];
  casadi_real w[MAX2(MAX2(ehb_sat_controller_update_SZ_W, ehb_plant_step_SZ_W), 1)];
  casadi_real u_k;
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const casadi_real* now = s + k * EHB_NS;
    casadi_real* next = s + (k + 1) * EHB_NS;
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = p_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX; res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_sat_controller_update(arg, res, iw, w, 0)) return -1;
    if (u) u[k] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = p_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_plant_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) return k + 1;
    }
  }
  return 0;
}

long ehb_f32_ft_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[MAX2(ehb_f32_ft_controller_update_SZ_ARG, ehb_f32_plant_step_SZ_ARG)];
  casadi_float* res[MAX2(ehb_f32_ft_controller_update_SZ_RES, ehb_f32_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_f32_ft_controller_update_SZ_IW, ehb_f32_plant_step_SZ_IW), 1)];
  casadi_float w[MAX2(MAX2(ehb_f32_ft_controller_update_SZ_W, ehb_f32_plant_step_SZ_W), 1)];
  casadi_float u_k;
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const casadi_float* now = s + k * EHB_NS;
    casadi_float* next = s + (k + 1) * EHB_NS;
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = p_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX; res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_f32_ft_controller_update(arg, res, iw, w, 0)) return -1;
    if (u) u[k] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = p_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_f32_plant_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) return k + 1;
    }
  }
  return 0;
}

long ehb_f32_star_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[MAX2(ehb_f32_star_controller_update_SZ_ARG, ehb_f32_plant_step_SZ_ARG)];
  casadi_float* res[MAX2(ehb_f32_star_controller_update_SZ_RES, ehb_f32_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_f32_star_controller_update_SZ_IW, ehb_f32_plant_step_SZ_IW), 1)];
  casadi_float w[MAX2(MAX2(ehb_f32_star_controller_update_SZ_W, ehb_f32_plant_step_SZ_W), 1)];
  casadi_float u_k;
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const casadi_float* now = s + k * EHB_NS;
    casadi_float* next = s + (k + 1) * EHB_NS;
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = p_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX; res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_f32_star_controller_update(arg, res, iw, w, 0)) return -1;
    if (u) u[k] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = p_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_f32_plant_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) return k + 1;
    }
  }
  return 0;
}

long ehb_f32_sat_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[MAX2(ehb_f32_sat_controller_update_SZ_ARG, ehb_f32_plant_step_SZ_ARG)];
  casadi_float* res[MAX2(ehb_f32_sat_controller_update_SZ_RES, ehb_f32_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_f32_sat_controller_update_SZ_IW, ehb_f32_plant_step_SZ_IW), 1)];
  casadi_float w[MAX2(MAX2(ehb_f32_sat_controller_update_SZ_W, ehb_f32_plant_step_SZ_W), 1)];
  casadi_float u_k;
  long k;
  int i;
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const casadi_float* now = s + k * EHB_NS;
    casadi_float* next = s + (k + 1) * EHB_NS;
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = p_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX; res[2] = alpha ? alpha + k * EHB_NALPHA : 0;
    if (ehb_f32_sat_controller_update(arg, res, iw, w, 0)) return -1;
    if (u) u[k] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = p_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_f32_plant_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) return k + 1;
    }
  }
  return 0;
}

