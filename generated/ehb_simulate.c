/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
 */
/* N-step simulation loops: controller_update, then plant_step, per sample.
 * No heap, no static state: the casadi work arrays live on the stack and are
 * a few words long (the *_SZ_* macros of the generated headers). */
#include <math.h>
#include <stdint.h>

#include "ehb_simulate.h"

#define MAX2(a, b) ((a) > (b) ? (a) : (b))

/* The sampled-data runs' noise: splitmix64, seeded per run (no static state). */
typedef struct {
  uint64_t state;
} ehb_rng;

static uint64_t ehb_next(ehb_rng* r)
{
  uint64_t z = (r->state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/* q = f(p) with f one of the *_prepare functions (derived parameters); returns -1 from
 * the calling function if f fails. */
#define EHB_PREPARE(f, real, p, q) \
  do { \
    const real* arg_[MAX2(f##_SZ_ARG, 1)]; \
    real* res_[MAX2(f##_SZ_RES, 1)]; \
    casadi_int iw_[MAX2(f##_SZ_IW, 1)]; \
    real w_[MAX2(f##_SZ_W, 1)]; \
    arg_[0] = (p); res_[0] = (q); \
    if (f(arg_, res_, iw_, w_, 0)) return -1; \
  } while (0)

long ehb_plant_run(const double* x0, const double* u, const double* p_p, double dt,
    long n_steps, double* x)
{
  const double* arg[ehb_plant_step_SZ_ARG];
  double* res[ehb_plant_step_SZ_RES];
  casadi_int iw[MAX2(ehb_plant_step_SZ_IW, 1)];
  double w[MAX2(ehb_plant_step_SZ_W, 1)], q_p[EHB_NQP];
  long k;
  int i;
  EHB_PREPARE(ehb_plant_prepare, double, p_p, q_p);
  for (i = 0; i < EHB_NX; ++i) x[i] = x0[i];
  for (k = 0; k < n_steps; ++k) {
    arg[0] = x + k * EHB_NX; arg[1] = u + k; arg[2] = q_p; arg[3] = &dt;
    res[0] = x + (k + 1) * EHB_NX;
    if (ehb_plant_step(arg, res, iw, w, 0)) return -1;
    for (i = 0; i < EHB_NX; ++i) {
      if (!isfinite(x[(k + 1) * EHB_NX + i])) return k + 1;
    }
  }
  return 0;
}

/* A standard normal sample (Box-Muller on two uniforms in (0, 1)). */
static double ehb_gauss(ehb_rng* r)
{
  const double u1 = ((double)(ehb_next(r) >> 11) + 0.5) / 9007199254740992.0;
  const double u2 = ((double)(ehb_next(r) >> 11) + 0.5) / 9007199254740992.0;
  return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

long ehb_ft_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, long stride,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[MAX2(ehb_ft_controller_update_SZ_ARG, ehb_plant_step_SZ_ARG)];
  casadi_real* res[MAX2(ehb_ft_controller_update_SZ_RES, ehb_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_ft_controller_update_SZ_IW, ehb_plant_step_SZ_IW), 1)];
  casadi_real w[MAX2(MAX2(ehb_ft_controller_update_SZ_W, ehb_plant_step_SZ_W), 1)];
  casadi_real between[2][EHB_NS];  /* the states that are not stored (stride > 1) */
  casadi_real q_c[EHB_NQC], q_p[EHB_NQP];
  const casadi_real* now = s;
  casadi_real u_k;
  long k, row = 0, left = stride;
  int i;
  if (stride < 1 || n_steps % stride != 0) return -1;
  EHB_PREPARE(ehb_controller_prepare, casadi_real, p_c, q_c);
  EHB_PREPARE(ehb_plant_prepare, casadi_real, p_p, q_p);
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const int stored = left == stride;  /* the sample at t_k is stored in row `row` */
    casadi_real* next = stride == 1 ? s + (k + 1) * EHB_NS : between[k & 1];
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = q_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX;
    res[2] = alpha && stored ? alpha + row * EHB_NALPHA : 0;
    if (ehb_ft_controller_update(arg, res, iw, w, 0)) return -1;
    if (u && stored) u[row] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = q_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_plant_step(arg, res, iw, w, 0)) return -1;
    if (--left == 0) {
      left = stride;
      ++row;
      if (stride > 1) for (i = 0; i < EHB_NS; ++i) s[row * EHB_NS + i] = next[i];
    }
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) {  /* stored in the row the step falls in, and stop */
        if (left != stride) for (i = 0; i < EHB_NS; ++i) s[(row + 1) * EHB_NS + i] = next[i];
        return k + 1;
      }
    }
    now = next;
  }
  return 0;
}

long ehb_ft_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out)
{
  const casadi_real* carg[MAX2(ehb_ft_controller_update_SZ_ARG, ehb_ft_controller_init_SZ_ARG)];
  casadi_real* cres[MAX2(ehb_ft_controller_update_SZ_RES, ehb_ft_controller_init_SZ_RES)];
  casadi_int ciw[MAX2(MAX2(ehb_ft_controller_update_SZ_IW, ehb_ft_controller_init_SZ_IW), 1)];
  casadi_real cw[MAX2(MAX2(ehb_ft_controller_update_SZ_W, ehb_ft_controller_init_SZ_W), 1)];
  const double* parg[ehb_plant_step_SZ_ARG];
  double* pres[ehb_plant_step_SZ_RES];
  casadi_int piw[MAX2(ehb_plant_step_SZ_IW, 1)];
  double pw[MAX2(ehb_plant_step_SZ_W, 1)];
  casadi_real pc[EHB_NPC], q_c[EHB_NQC], xm[EHB_NX], yk, ydk, dtc, uc = 0;
  casadi_real c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];
  double q_p[EHB_NQP];
  const long every = cfg[0] >= 1.0 ? (long)cfg[0] : 1;
  const double q = cfg[1], sigma_speed = cfg[2], sigma_torque = cfg[3];
  const double u_max = p_p[EHB_PP_U_MAX];
  ehb_rng rng;
  double x[EHB_NX] = {0}, x_next[EHB_NX], u = 0, e, max_after = 0, max_all = 0, sum_sq = 0,
      peak_u = 0;
  long k, at_limit = 0;
  int i;
  rng.state = (uint64_t)cfg[4];
  for (i = 0; i < EHB_NPC; ++i) pc[i] = (casadi_real)p_c[i];
  EHB_PREPARE(ehb_controller_prepare, casadi_real, pc, q_c);  /* on the controller's chip */
  EHB_PREPARE(ehb_plant_prepare, double, p_p, q_p);
  dtc = (casadi_real)(dt * (double)every);
  parg[1] = &u; parg[2] = q_p; parg[3] = &dt;
  pres[0] = x_next;
  if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[i] = x[i];
  for (k = 0; k < n_steps; ++k) {
    if (k % every == 0) { /* a controller sample: measure, update, hold u */
      xm[0] = (casadi_real)(q > 0 ? q * floor(x[0] / q + 0.5) : x[0]);
      xm[1] = (casadi_real)(x[1] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      xm[2] = (casadi_real)(q > 0 ? q * floor(x[2] / q + 0.5) : x[2]);
      xm[3] = (casadi_real)(x[3] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      yk = (casadi_real)y_r[k];
      ydk = (casadi_real)yd_r[k];
      carg[0] = xm; carg[1] = &yk; carg[2] = &ydk;
      if (k == 0) {
        carg[3] = q_c;
        cres[0] = c;
        if (ehb_ft_controller_init(carg, cres, ciw, cw, 0)) return -1;
      }
      carg[3] = c; carg[4] = q_c; carg[5] = &dtc;
      cres[0] = &uc; cres[1] = c_next; cres[2] = alpha;
      if (ehb_ft_controller_update(carg, cres, ciw, cw, 0)) return -1;
      for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];
      u = (double)uc + (sigma_torque > 0 ? sigma_torque * ehb_gauss(&rng) : 0.0);
    }
    parg[0] = x;
    if (ehb_plant_step(parg, pres, piw, pw, 0)) return -1;
    for (i = 0; i < EHB_NX; ++i) {
      x[i] = x_next[i];
      if (!isfinite(x[i])) {
        summary[5] = (double)(k + 1);
        return k + 1;
      }
    }
    if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[(k + 1) * EHB_NX + i] = x[i];
    if (u_out) u_out[k] = u;
    e = fabs(x[0] - y_r[k + 1]);
    if (k + 1 >= window && e > max_after) max_after = e;
    if (e > max_all) max_all = e;
    sum_sq += e * e;
    if (fabs(u) > peak_u) peak_u = fabs(u);
    if (fabs(u) >= u_max) ++at_limit;
  }
  summary[0] = max_after;
  summary[1] = sqrt(sum_sq / (double)(n_steps > 0 ? n_steps : 1));
  summary[2] = peak_u;
  summary[3] = (double)at_limit / (double)(n_steps > 0 ? n_steps : 1);
  summary[4] = max_all;
  summary[5] = 0;
  return 0;
}

long ehb_ft_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary)
{
  long r;
  for (r = 0; r < runs; ++r) {
    if (ehb_ft_sampled(p_c + r * EHB_NPC, p_p + r * EHB_NPP, y_r, yd_r, dt, n_steps,
                       cfg + r * EHB_NCFG, window, summary + r * EHB_NSUMMARY, 0, 0) < 0) {
      return -1;
    }
  }
  return 0;
}

long ehb_star_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, long stride,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[MAX2(ehb_star_controller_update_SZ_ARG, ehb_plant_step_SZ_ARG)];
  casadi_real* res[MAX2(ehb_star_controller_update_SZ_RES, ehb_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_star_controller_update_SZ_IW, ehb_plant_step_SZ_IW), 1)];
  casadi_real w[MAX2(MAX2(ehb_star_controller_update_SZ_W, ehb_plant_step_SZ_W), 1)];
  casadi_real between[2][EHB_NS];  /* the states that are not stored (stride > 1) */
  casadi_real q_c[EHB_NQC], q_p[EHB_NQP];
  const casadi_real* now = s;
  casadi_real u_k;
  long k, row = 0, left = stride;
  int i;
  if (stride < 1 || n_steps % stride != 0) return -1;
  EHB_PREPARE(ehb_controller_prepare, casadi_real, p_c, q_c);
  EHB_PREPARE(ehb_plant_prepare, casadi_real, p_p, q_p);
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const int stored = left == stride;  /* the sample at t_k is stored in row `row` */
    casadi_real* next = stride == 1 ? s + (k + 1) * EHB_NS : between[k & 1];
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = q_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX;
    res[2] = alpha && stored ? alpha + row * EHB_NALPHA : 0;
    if (ehb_star_controller_update(arg, res, iw, w, 0)) return -1;
    if (u && stored) u[row] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = q_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_plant_step(arg, res, iw, w, 0)) return -1;
    if (--left == 0) {
      left = stride;
      ++row;
      if (stride > 1) for (i = 0; i < EHB_NS; ++i) s[row * EHB_NS + i] = next[i];
    }
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) {  /* stored in the row the step falls in, and stop */
        if (left != stride) for (i = 0; i < EHB_NS; ++i) s[(row + 1) * EHB_NS + i] = next[i];
        return k + 1;
      }
    }
    now = next;
  }
  return 0;
}

long ehb_star_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out)
{
  const casadi_real* carg[MAX2(ehb_star_controller_update_SZ_ARG, ehb_star_controller_init_SZ_ARG)];
  casadi_real* cres[MAX2(ehb_star_controller_update_SZ_RES, ehb_star_controller_init_SZ_RES)];
  casadi_int ciw[MAX2(MAX2(ehb_star_controller_update_SZ_IW, ehb_star_controller_init_SZ_IW), 1)];
  casadi_real cw[MAX2(MAX2(ehb_star_controller_update_SZ_W, ehb_star_controller_init_SZ_W), 1)];
  const double* parg[ehb_plant_step_SZ_ARG];
  double* pres[ehb_plant_step_SZ_RES];
  casadi_int piw[MAX2(ehb_plant_step_SZ_IW, 1)];
  double pw[MAX2(ehb_plant_step_SZ_W, 1)];
  casadi_real pc[EHB_NPC], q_c[EHB_NQC], xm[EHB_NX], yk, ydk, dtc, uc = 0;
  casadi_real c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];
  double q_p[EHB_NQP];
  const long every = cfg[0] >= 1.0 ? (long)cfg[0] : 1;
  const double q = cfg[1], sigma_speed = cfg[2], sigma_torque = cfg[3];
  const double u_max = p_p[EHB_PP_U_MAX];
  ehb_rng rng;
  double x[EHB_NX] = {0}, x_next[EHB_NX], u = 0, e, max_after = 0, max_all = 0, sum_sq = 0,
      peak_u = 0;
  long k, at_limit = 0;
  int i;
  rng.state = (uint64_t)cfg[4];
  for (i = 0; i < EHB_NPC; ++i) pc[i] = (casadi_real)p_c[i];
  EHB_PREPARE(ehb_controller_prepare, casadi_real, pc, q_c);  /* on the controller's chip */
  EHB_PREPARE(ehb_plant_prepare, double, p_p, q_p);
  dtc = (casadi_real)(dt * (double)every);
  parg[1] = &u; parg[2] = q_p; parg[3] = &dt;
  pres[0] = x_next;
  if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[i] = x[i];
  for (k = 0; k < n_steps; ++k) {
    if (k % every == 0) { /* a controller sample: measure, update, hold u */
      xm[0] = (casadi_real)(q > 0 ? q * floor(x[0] / q + 0.5) : x[0]);
      xm[1] = (casadi_real)(x[1] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      xm[2] = (casadi_real)(q > 0 ? q * floor(x[2] / q + 0.5) : x[2]);
      xm[3] = (casadi_real)(x[3] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      yk = (casadi_real)y_r[k];
      ydk = (casadi_real)yd_r[k];
      carg[0] = xm; carg[1] = &yk; carg[2] = &ydk;
      if (k == 0) {
        carg[3] = q_c;
        cres[0] = c;
        if (ehb_star_controller_init(carg, cres, ciw, cw, 0)) return -1;
      }
      carg[3] = c; carg[4] = q_c; carg[5] = &dtc;
      cres[0] = &uc; cres[1] = c_next; cres[2] = alpha;
      if (ehb_star_controller_update(carg, cres, ciw, cw, 0)) return -1;
      for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];
      u = (double)uc + (sigma_torque > 0 ? sigma_torque * ehb_gauss(&rng) : 0.0);
    }
    parg[0] = x;
    if (ehb_plant_step(parg, pres, piw, pw, 0)) return -1;
    for (i = 0; i < EHB_NX; ++i) {
      x[i] = x_next[i];
      if (!isfinite(x[i])) {
        summary[5] = (double)(k + 1);
        return k + 1;
      }
    }
    if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[(k + 1) * EHB_NX + i] = x[i];
    if (u_out) u_out[k] = u;
    e = fabs(x[0] - y_r[k + 1]);
    if (k + 1 >= window && e > max_after) max_after = e;
    if (e > max_all) max_all = e;
    sum_sq += e * e;
    if (fabs(u) > peak_u) peak_u = fabs(u);
    if (fabs(u) >= u_max) ++at_limit;
  }
  summary[0] = max_after;
  summary[1] = sqrt(sum_sq / (double)(n_steps > 0 ? n_steps : 1));
  summary[2] = peak_u;
  summary[3] = (double)at_limit / (double)(n_steps > 0 ? n_steps : 1);
  summary[4] = max_all;
  summary[5] = 0;
  return 0;
}

long ehb_star_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary)
{
  long r;
  for (r = 0; r < runs; ++r) {
    if (ehb_star_sampled(p_c + r * EHB_NPC, p_p + r * EHB_NPP, y_r, yd_r, dt, n_steps,
                       cfg + r * EHB_NCFG, window, summary + r * EHB_NSUMMARY, 0, 0) < 0) {
      return -1;
    }
  }
  return 0;
}

long ehb_sat_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, long stride,
    casadi_real* s, casadi_real* u, casadi_real* alpha)
{
  const casadi_real* arg[MAX2(ehb_sat_controller_update_SZ_ARG, ehb_plant_step_SZ_ARG)];
  casadi_real* res[MAX2(ehb_sat_controller_update_SZ_RES, ehb_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_sat_controller_update_SZ_IW, ehb_plant_step_SZ_IW), 1)];
  casadi_real w[MAX2(MAX2(ehb_sat_controller_update_SZ_W, ehb_plant_step_SZ_W), 1)];
  casadi_real between[2][EHB_NS];  /* the states that are not stored (stride > 1) */
  casadi_real q_c[EHB_NQC], q_p[EHB_NQP];
  const casadi_real* now = s;
  casadi_real u_k;
  long k, row = 0, left = stride;
  int i;
  if (stride < 1 || n_steps % stride != 0) return -1;
  EHB_PREPARE(ehb_controller_prepare, casadi_real, p_c, q_c);
  EHB_PREPARE(ehb_plant_prepare, casadi_real, p_p, q_p);
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const int stored = left == stride;  /* the sample at t_k is stored in row `row` */
    casadi_real* next = stride == 1 ? s + (k + 1) * EHB_NS : between[k & 1];
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = q_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX;
    res[2] = alpha && stored ? alpha + row * EHB_NALPHA : 0;
    if (ehb_sat_controller_update(arg, res, iw, w, 0)) return -1;
    if (u && stored) u[row] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = q_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_plant_step(arg, res, iw, w, 0)) return -1;
    if (--left == 0) {
      left = stride;
      ++row;
      if (stride > 1) for (i = 0; i < EHB_NS; ++i) s[row * EHB_NS + i] = next[i];
    }
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) {  /* stored in the row the step falls in, and stop */
        if (left != stride) for (i = 0; i < EHB_NS; ++i) s[(row + 1) * EHB_NS + i] = next[i];
        return k + 1;
      }
    }
    now = next;
  }
  return 0;
}

long ehb_sat_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out)
{
  const casadi_real* carg[MAX2(ehb_sat_controller_update_SZ_ARG, ehb_sat_controller_init_SZ_ARG)];
  casadi_real* cres[MAX2(ehb_sat_controller_update_SZ_RES, ehb_sat_controller_init_SZ_RES)];
  casadi_int ciw[MAX2(MAX2(ehb_sat_controller_update_SZ_IW, ehb_sat_controller_init_SZ_IW), 1)];
  casadi_real cw[MAX2(MAX2(ehb_sat_controller_update_SZ_W, ehb_sat_controller_init_SZ_W), 1)];
  const double* parg[ehb_plant_step_SZ_ARG];
  double* pres[ehb_plant_step_SZ_RES];
  casadi_int piw[MAX2(ehb_plant_step_SZ_IW, 1)];
  double pw[MAX2(ehb_plant_step_SZ_W, 1)];
  casadi_real pc[EHB_NPC], q_c[EHB_NQC], xm[EHB_NX], yk, ydk, dtc, uc = 0;
  casadi_real c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];
  double q_p[EHB_NQP];
  const long every = cfg[0] >= 1.0 ? (long)cfg[0] : 1;
  const double q = cfg[1], sigma_speed = cfg[2], sigma_torque = cfg[3];
  const double u_max = p_p[EHB_PP_U_MAX];
  ehb_rng rng;
  double x[EHB_NX] = {0}, x_next[EHB_NX], u = 0, e, max_after = 0, max_all = 0, sum_sq = 0,
      peak_u = 0;
  long k, at_limit = 0;
  int i;
  rng.state = (uint64_t)cfg[4];
  for (i = 0; i < EHB_NPC; ++i) pc[i] = (casadi_real)p_c[i];
  EHB_PREPARE(ehb_controller_prepare, casadi_real, pc, q_c);  /* on the controller's chip */
  EHB_PREPARE(ehb_plant_prepare, double, p_p, q_p);
  dtc = (casadi_real)(dt * (double)every);
  parg[1] = &u; parg[2] = q_p; parg[3] = &dt;
  pres[0] = x_next;
  if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[i] = x[i];
  for (k = 0; k < n_steps; ++k) {
    if (k % every == 0) { /* a controller sample: measure, update, hold u */
      xm[0] = (casadi_real)(q > 0 ? q * floor(x[0] / q + 0.5) : x[0]);
      xm[1] = (casadi_real)(x[1] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      xm[2] = (casadi_real)(q > 0 ? q * floor(x[2] / q + 0.5) : x[2]);
      xm[3] = (casadi_real)(x[3] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      yk = (casadi_real)y_r[k];
      ydk = (casadi_real)yd_r[k];
      carg[0] = xm; carg[1] = &yk; carg[2] = &ydk;
      if (k == 0) {
        carg[3] = q_c;
        cres[0] = c;
        if (ehb_sat_controller_init(carg, cres, ciw, cw, 0)) return -1;
      }
      carg[3] = c; carg[4] = q_c; carg[5] = &dtc;
      cres[0] = &uc; cres[1] = c_next; cres[2] = alpha;
      if (ehb_sat_controller_update(carg, cres, ciw, cw, 0)) return -1;
      for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];
      u = (double)uc + (sigma_torque > 0 ? sigma_torque * ehb_gauss(&rng) : 0.0);
    }
    parg[0] = x;
    if (ehb_plant_step(parg, pres, piw, pw, 0)) return -1;
    for (i = 0; i < EHB_NX; ++i) {
      x[i] = x_next[i];
      if (!isfinite(x[i])) {
        summary[5] = (double)(k + 1);
        return k + 1;
      }
    }
    if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[(k + 1) * EHB_NX + i] = x[i];
    if (u_out) u_out[k] = u;
    e = fabs(x[0] - y_r[k + 1]);
    if (k + 1 >= window && e > max_after) max_after = e;
    if (e > max_all) max_all = e;
    sum_sq += e * e;
    if (fabs(u) > peak_u) peak_u = fabs(u);
    if (fabs(u) >= u_max) ++at_limit;
  }
  summary[0] = max_after;
  summary[1] = sqrt(sum_sq / (double)(n_steps > 0 ? n_steps : 1));
  summary[2] = peak_u;
  summary[3] = (double)at_limit / (double)(n_steps > 0 ? n_steps : 1);
  summary[4] = max_all;
  summary[5] = 0;
  return 0;
}

long ehb_sat_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary)
{
  long r;
  for (r = 0; r < runs; ++r) {
    if (ehb_sat_sampled(p_c + r * EHB_NPC, p_p + r * EHB_NPP, y_r, yd_r, dt, n_steps,
                       cfg + r * EHB_NCFG, window, summary + r * EHB_NSUMMARY, 0, 0) < 0) {
      return -1;
    }
  }
  return 0;
}

long ehb_f32_ft_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, long stride,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[MAX2(ehb_f32_ft_controller_update_SZ_ARG, ehb_f32_plant_step_SZ_ARG)];
  casadi_float* res[MAX2(ehb_f32_ft_controller_update_SZ_RES, ehb_f32_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_f32_ft_controller_update_SZ_IW, ehb_f32_plant_step_SZ_IW), 1)];
  casadi_float w[MAX2(MAX2(ehb_f32_ft_controller_update_SZ_W, ehb_f32_plant_step_SZ_W), 1)];
  casadi_float between[2][EHB_NS];  /* the states that are not stored (stride > 1) */
  casadi_float q_c[EHB_NQC], q_p[EHB_NQP];
  const casadi_float* now = s;
  casadi_float u_k;
  long k, row = 0, left = stride;
  int i;
  if (stride < 1 || n_steps % stride != 0) return -1;
  EHB_PREPARE(ehb_f32_controller_prepare, casadi_float, p_c, q_c);
  EHB_PREPARE(ehb_f32_plant_prepare, casadi_float, p_p, q_p);
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const int stored = left == stride;  /* the sample at t_k is stored in row `row` */
    casadi_float* next = stride == 1 ? s + (k + 1) * EHB_NS : between[k & 1];
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = q_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX;
    res[2] = alpha && stored ? alpha + row * EHB_NALPHA : 0;
    if (ehb_f32_ft_controller_update(arg, res, iw, w, 0)) return -1;
    if (u && stored) u[row] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = q_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_f32_plant_step(arg, res, iw, w, 0)) return -1;
    if (--left == 0) {
      left = stride;
      ++row;
      if (stride > 1) for (i = 0; i < EHB_NS; ++i) s[row * EHB_NS + i] = next[i];
    }
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) {  /* stored in the row the step falls in, and stop */
        if (left != stride) for (i = 0; i < EHB_NS; ++i) s[(row + 1) * EHB_NS + i] = next[i];
        return k + 1;
      }
    }
    now = next;
  }
  return 0;
}

long ehb_f32_ft_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out)
{
  const casadi_float* carg[MAX2(ehb_f32_ft_controller_update_SZ_ARG, ehb_f32_ft_controller_init_SZ_ARG)];
  casadi_float* cres[MAX2(ehb_f32_ft_controller_update_SZ_RES, ehb_f32_ft_controller_init_SZ_RES)];
  casadi_int ciw[MAX2(MAX2(ehb_f32_ft_controller_update_SZ_IW, ehb_f32_ft_controller_init_SZ_IW), 1)];
  casadi_float cw[MAX2(MAX2(ehb_f32_ft_controller_update_SZ_W, ehb_f32_ft_controller_init_SZ_W), 1)];
  const double* parg[ehb_plant_step_SZ_ARG];
  double* pres[ehb_plant_step_SZ_RES];
  casadi_int piw[MAX2(ehb_plant_step_SZ_IW, 1)];
  double pw[MAX2(ehb_plant_step_SZ_W, 1)];
  casadi_float pc[EHB_NPC], q_c[EHB_NQC], xm[EHB_NX], yk, ydk, dtc, uc = 0;
  casadi_float c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];
  double q_p[EHB_NQP];
  const long every = cfg[0] >= 1.0 ? (long)cfg[0] : 1;
  const double q = cfg[1], sigma_speed = cfg[2], sigma_torque = cfg[3];
  const double u_max = p_p[EHB_PP_U_MAX];
  ehb_rng rng;
  double x[EHB_NX] = {0}, x_next[EHB_NX], u = 0, e, max_after = 0, max_all = 0, sum_sq = 0,
      peak_u = 0;
  long k, at_limit = 0;
  int i;
  rng.state = (uint64_t)cfg[4];
  for (i = 0; i < EHB_NPC; ++i) pc[i] = (casadi_float)p_c[i];
  EHB_PREPARE(ehb_f32_controller_prepare, casadi_float, pc, q_c);  /* on the controller's chip */
  EHB_PREPARE(ehb_plant_prepare, double, p_p, q_p);
  dtc = (casadi_float)(dt * (double)every);
  parg[1] = &u; parg[2] = q_p; parg[3] = &dt;
  pres[0] = x_next;
  if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[i] = x[i];
  for (k = 0; k < n_steps; ++k) {
    if (k % every == 0) { /* a controller sample: measure, update, hold u */
      xm[0] = (casadi_float)(q > 0 ? q * floor(x[0] / q + 0.5) : x[0]);
      xm[1] = (casadi_float)(x[1] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      xm[2] = (casadi_float)(q > 0 ? q * floor(x[2] / q + 0.5) : x[2]);
      xm[3] = (casadi_float)(x[3] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      yk = (casadi_float)y_r[k];
      ydk = (casadi_float)yd_r[k];
      carg[0] = xm; carg[1] = &yk; carg[2] = &ydk;
      if (k == 0) {
        carg[3] = q_c;
        cres[0] = c;
        if (ehb_f32_ft_controller_init(carg, cres, ciw, cw, 0)) return -1;
      }
      carg[3] = c; carg[4] = q_c; carg[5] = &dtc;
      cres[0] = &uc; cres[1] = c_next; cres[2] = alpha;
      if (ehb_f32_ft_controller_update(carg, cres, ciw, cw, 0)) return -1;
      for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];
      u = (double)uc + (sigma_torque > 0 ? sigma_torque * ehb_gauss(&rng) : 0.0);
    }
    parg[0] = x;
    if (ehb_plant_step(parg, pres, piw, pw, 0)) return -1;
    for (i = 0; i < EHB_NX; ++i) {
      x[i] = x_next[i];
      if (!isfinite(x[i])) {
        summary[5] = (double)(k + 1);
        return k + 1;
      }
    }
    if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[(k + 1) * EHB_NX + i] = x[i];
    if (u_out) u_out[k] = u;
    e = fabs(x[0] - y_r[k + 1]);
    if (k + 1 >= window && e > max_after) max_after = e;
    if (e > max_all) max_all = e;
    sum_sq += e * e;
    if (fabs(u) > peak_u) peak_u = fabs(u);
    if (fabs(u) >= u_max) ++at_limit;
  }
  summary[0] = max_after;
  summary[1] = sqrt(sum_sq / (double)(n_steps > 0 ? n_steps : 1));
  summary[2] = peak_u;
  summary[3] = (double)at_limit / (double)(n_steps > 0 ? n_steps : 1);
  summary[4] = max_all;
  summary[5] = 0;
  return 0;
}

long ehb_f32_ft_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary)
{
  long r;
  for (r = 0; r < runs; ++r) {
    if (ehb_f32_ft_sampled(p_c + r * EHB_NPC, p_p + r * EHB_NPP, y_r, yd_r, dt, n_steps,
                       cfg + r * EHB_NCFG, window, summary + r * EHB_NSUMMARY, 0, 0) < 0) {
      return -1;
    }
  }
  return 0;
}

long ehb_f32_star_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, long stride,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[MAX2(ehb_f32_star_controller_update_SZ_ARG, ehb_f32_plant_step_SZ_ARG)];
  casadi_float* res[MAX2(ehb_f32_star_controller_update_SZ_RES, ehb_f32_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_f32_star_controller_update_SZ_IW, ehb_f32_plant_step_SZ_IW), 1)];
  casadi_float w[MAX2(MAX2(ehb_f32_star_controller_update_SZ_W, ehb_f32_plant_step_SZ_W), 1)];
  casadi_float between[2][EHB_NS];  /* the states that are not stored (stride > 1) */
  casadi_float q_c[EHB_NQC], q_p[EHB_NQP];
  const casadi_float* now = s;
  casadi_float u_k;
  long k, row = 0, left = stride;
  int i;
  if (stride < 1 || n_steps % stride != 0) return -1;
  EHB_PREPARE(ehb_f32_controller_prepare, casadi_float, p_c, q_c);
  EHB_PREPARE(ehb_f32_plant_prepare, casadi_float, p_p, q_p);
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const int stored = left == stride;  /* the sample at t_k is stored in row `row` */
    casadi_float* next = stride == 1 ? s + (k + 1) * EHB_NS : between[k & 1];
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = q_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX;
    res[2] = alpha && stored ? alpha + row * EHB_NALPHA : 0;
    if (ehb_f32_star_controller_update(arg, res, iw, w, 0)) return -1;
    if (u && stored) u[row] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = q_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_f32_plant_step(arg, res, iw, w, 0)) return -1;
    if (--left == 0) {
      left = stride;
      ++row;
      if (stride > 1) for (i = 0; i < EHB_NS; ++i) s[row * EHB_NS + i] = next[i];
    }
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) {  /* stored in the row the step falls in, and stop */
        if (left != stride) for (i = 0; i < EHB_NS; ++i) s[(row + 1) * EHB_NS + i] = next[i];
        return k + 1;
      }
    }
    now = next;
  }
  return 0;
}

long ehb_f32_star_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out)
{
  const casadi_float* carg[MAX2(ehb_f32_star_controller_update_SZ_ARG, ehb_f32_star_controller_init_SZ_ARG)];
  casadi_float* cres[MAX2(ehb_f32_star_controller_update_SZ_RES, ehb_f32_star_controller_init_SZ_RES)];
  casadi_int ciw[MAX2(MAX2(ehb_f32_star_controller_update_SZ_IW, ehb_f32_star_controller_init_SZ_IW), 1)];
  casadi_float cw[MAX2(MAX2(ehb_f32_star_controller_update_SZ_W, ehb_f32_star_controller_init_SZ_W), 1)];
  const double* parg[ehb_plant_step_SZ_ARG];
  double* pres[ehb_plant_step_SZ_RES];
  casadi_int piw[MAX2(ehb_plant_step_SZ_IW, 1)];
  double pw[MAX2(ehb_plant_step_SZ_W, 1)];
  casadi_float pc[EHB_NPC], q_c[EHB_NQC], xm[EHB_NX], yk, ydk, dtc, uc = 0;
  casadi_float c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];
  double q_p[EHB_NQP];
  const long every = cfg[0] >= 1.0 ? (long)cfg[0] : 1;
  const double q = cfg[1], sigma_speed = cfg[2], sigma_torque = cfg[3];
  const double u_max = p_p[EHB_PP_U_MAX];
  ehb_rng rng;
  double x[EHB_NX] = {0}, x_next[EHB_NX], u = 0, e, max_after = 0, max_all = 0, sum_sq = 0,
      peak_u = 0;
  long k, at_limit = 0;
  int i;
  rng.state = (uint64_t)cfg[4];
  for (i = 0; i < EHB_NPC; ++i) pc[i] = (casadi_float)p_c[i];
  EHB_PREPARE(ehb_f32_controller_prepare, casadi_float, pc, q_c);  /* on the controller's chip */
  EHB_PREPARE(ehb_plant_prepare, double, p_p, q_p);
  dtc = (casadi_float)(dt * (double)every);
  parg[1] = &u; parg[2] = q_p; parg[3] = &dt;
  pres[0] = x_next;
  if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[i] = x[i];
  for (k = 0; k < n_steps; ++k) {
    if (k % every == 0) { /* a controller sample: measure, update, hold u */
      xm[0] = (casadi_float)(q > 0 ? q * floor(x[0] / q + 0.5) : x[0]);
      xm[1] = (casadi_float)(x[1] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      xm[2] = (casadi_float)(q > 0 ? q * floor(x[2] / q + 0.5) : x[2]);
      xm[3] = (casadi_float)(x[3] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      yk = (casadi_float)y_r[k];
      ydk = (casadi_float)yd_r[k];
      carg[0] = xm; carg[1] = &yk; carg[2] = &ydk;
      if (k == 0) {
        carg[3] = q_c;
        cres[0] = c;
        if (ehb_f32_star_controller_init(carg, cres, ciw, cw, 0)) return -1;
      }
      carg[3] = c; carg[4] = q_c; carg[5] = &dtc;
      cres[0] = &uc; cres[1] = c_next; cres[2] = alpha;
      if (ehb_f32_star_controller_update(carg, cres, ciw, cw, 0)) return -1;
      for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];
      u = (double)uc + (sigma_torque > 0 ? sigma_torque * ehb_gauss(&rng) : 0.0);
    }
    parg[0] = x;
    if (ehb_plant_step(parg, pres, piw, pw, 0)) return -1;
    for (i = 0; i < EHB_NX; ++i) {
      x[i] = x_next[i];
      if (!isfinite(x[i])) {
        summary[5] = (double)(k + 1);
        return k + 1;
      }
    }
    if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[(k + 1) * EHB_NX + i] = x[i];
    if (u_out) u_out[k] = u;
    e = fabs(x[0] - y_r[k + 1]);
    if (k + 1 >= window && e > max_after) max_after = e;
    if (e > max_all) max_all = e;
    sum_sq += e * e;
    if (fabs(u) > peak_u) peak_u = fabs(u);
    if (fabs(u) >= u_max) ++at_limit;
  }
  summary[0] = max_after;
  summary[1] = sqrt(sum_sq / (double)(n_steps > 0 ? n_steps : 1));
  summary[2] = peak_u;
  summary[3] = (double)at_limit / (double)(n_steps > 0 ? n_steps : 1);
  summary[4] = max_all;
  summary[5] = 0;
  return 0;
}

long ehb_f32_star_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary)
{
  long r;
  for (r = 0; r < runs; ++r) {
    if (ehb_f32_star_sampled(p_c + r * EHB_NPC, p_p + r * EHB_NPP, y_r, yd_r, dt, n_steps,
                       cfg + r * EHB_NCFG, window, summary + r * EHB_NSUMMARY, 0, 0) < 0) {
      return -1;
    }
  }
  return 0;
}

long ehb_f32_sat_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, long stride,
    casadi_float* s, casadi_float* u, casadi_float* alpha)
{
  const casadi_float* arg[MAX2(ehb_f32_sat_controller_update_SZ_ARG, ehb_f32_plant_step_SZ_ARG)];
  casadi_float* res[MAX2(ehb_f32_sat_controller_update_SZ_RES, ehb_f32_plant_step_SZ_RES)];
  casadi_int iw[MAX2(MAX2(ehb_f32_sat_controller_update_SZ_IW, ehb_f32_plant_step_SZ_IW), 1)];
  casadi_float w[MAX2(MAX2(ehb_f32_sat_controller_update_SZ_W, ehb_f32_plant_step_SZ_W), 1)];
  casadi_float between[2][EHB_NS];  /* the states that are not stored (stride > 1) */
  casadi_float q_c[EHB_NQC], q_p[EHB_NQP];
  const casadi_float* now = s;
  casadi_float u_k;
  long k, row = 0, left = stride;
  int i;
  if (stride < 1 || n_steps % stride != 0) return -1;
  EHB_PREPARE(ehb_f32_controller_prepare, casadi_float, p_c, q_c);
  EHB_PREPARE(ehb_f32_plant_prepare, casadi_float, p_p, q_p);
  for (i = 0; i < EHB_NS; ++i) s[i] = s0[i];
  for (k = 0; k < n_steps; ++k) {
    const int stored = left == stride;  /* the sample at t_k is stored in row `row` */
    casadi_float* next = stride == 1 ? s + (k + 1) * EHB_NS : between[k & 1];
    arg[0] = now; arg[1] = y_r + k; arg[2] = yd_r + k; arg[3] = now + EHB_NX;
    arg[4] = q_c; arg[5] = &dt;
    res[0] = &u_k; res[1] = next + EHB_NX;
    res[2] = alpha && stored ? alpha + row * EHB_NALPHA : 0;
    if (ehb_f32_sat_controller_update(arg, res, iw, w, 0)) return -1;
    if (u && stored) u[row] = u_k;
    arg[0] = now; arg[1] = &u_k; arg[2] = q_p; arg[3] = &dt;
    res[0] = next;
    if (ehb_f32_plant_step(arg, res, iw, w, 0)) return -1;
    if (--left == 0) {
      left = stride;
      ++row;
      if (stride > 1) for (i = 0; i < EHB_NS; ++i) s[row * EHB_NS + i] = next[i];
    }
    for (i = 0; i < EHB_NS; ++i) {
      if (!isfinite(next[i])) {  /* stored in the row the step falls in, and stop */
        if (left != stride) for (i = 0; i < EHB_NS; ++i) s[(row + 1) * EHB_NS + i] = next[i];
        return k + 1;
      }
    }
    now = next;
  }
  return 0;
}

long ehb_f32_sat_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out)
{
  const casadi_float* carg[MAX2(ehb_f32_sat_controller_update_SZ_ARG, ehb_f32_sat_controller_init_SZ_ARG)];
  casadi_float* cres[MAX2(ehb_f32_sat_controller_update_SZ_RES, ehb_f32_sat_controller_init_SZ_RES)];
  casadi_int ciw[MAX2(MAX2(ehb_f32_sat_controller_update_SZ_IW, ehb_f32_sat_controller_init_SZ_IW), 1)];
  casadi_float cw[MAX2(MAX2(ehb_f32_sat_controller_update_SZ_W, ehb_f32_sat_controller_init_SZ_W), 1)];
  const double* parg[ehb_plant_step_SZ_ARG];
  double* pres[ehb_plant_step_SZ_RES];
  casadi_int piw[MAX2(ehb_plant_step_SZ_IW, 1)];
  double pw[MAX2(ehb_plant_step_SZ_W, 1)];
  casadi_float pc[EHB_NPC], q_c[EHB_NQC], xm[EHB_NX], yk, ydk, dtc, uc = 0;
  casadi_float c[EHB_NC], c_next[EHB_NC], alpha[EHB_NALPHA];
  double q_p[EHB_NQP];
  const long every = cfg[0] >= 1.0 ? (long)cfg[0] : 1;
  const double q = cfg[1], sigma_speed = cfg[2], sigma_torque = cfg[3];
  const double u_max = p_p[EHB_PP_U_MAX];
  ehb_rng rng;
  double x[EHB_NX] = {0}, x_next[EHB_NX], u = 0, e, max_after = 0, max_all = 0, sum_sq = 0,
      peak_u = 0;
  long k, at_limit = 0;
  int i;
  rng.state = (uint64_t)cfg[4];
  for (i = 0; i < EHB_NPC; ++i) pc[i] = (casadi_float)p_c[i];
  EHB_PREPARE(ehb_f32_controller_prepare, casadi_float, pc, q_c);  /* on the controller's chip */
  EHB_PREPARE(ehb_plant_prepare, double, p_p, q_p);
  dtc = (casadi_float)(dt * (double)every);
  parg[1] = &u; parg[2] = q_p; parg[3] = &dt;
  pres[0] = x_next;
  if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[i] = x[i];
  for (k = 0; k < n_steps; ++k) {
    if (k % every == 0) { /* a controller sample: measure, update, hold u */
      xm[0] = (casadi_float)(q > 0 ? q * floor(x[0] / q + 0.5) : x[0]);
      xm[1] = (casadi_float)(x[1] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      xm[2] = (casadi_float)(q > 0 ? q * floor(x[2] / q + 0.5) : x[2]);
      xm[3] = (casadi_float)(x[3] + (sigma_speed > 0 ? sigma_speed * ehb_gauss(&rng) : 0.0));
      yk = (casadi_float)y_r[k];
      ydk = (casadi_float)yd_r[k];
      carg[0] = xm; carg[1] = &yk; carg[2] = &ydk;
      if (k == 0) {
        carg[3] = q_c;
        cres[0] = c;
        if (ehb_f32_sat_controller_init(carg, cres, ciw, cw, 0)) return -1;
      }
      carg[3] = c; carg[4] = q_c; carg[5] = &dtc;
      cres[0] = &uc; cres[1] = c_next; cres[2] = alpha;
      if (ehb_f32_sat_controller_update(carg, cres, ciw, cw, 0)) return -1;
      for (i = 0; i < EHB_NC; ++i) c[i] = c_next[i];
      u = (double)uc + (sigma_torque > 0 ? sigma_torque * ehb_gauss(&rng) : 0.0);
    }
    parg[0] = x;
    if (ehb_plant_step(parg, pres, piw, pw, 0)) return -1;
    for (i = 0; i < EHB_NX; ++i) {
      x[i] = x_next[i];
      if (!isfinite(x[i])) {
        summary[5] = (double)(k + 1);
        return k + 1;
      }
    }
    if (x_out) for (i = 0; i < EHB_NX; ++i) x_out[(k + 1) * EHB_NX + i] = x[i];
    if (u_out) u_out[k] = u;
    e = fabs(x[0] - y_r[k + 1]);
    if (k + 1 >= window && e > max_after) max_after = e;
    if (e > max_all) max_all = e;
    sum_sq += e * e;
    if (fabs(u) > peak_u) peak_u = fabs(u);
    if (fabs(u) >= u_max) ++at_limit;
  }
  summary[0] = max_after;
  summary[1] = sqrt(sum_sq / (double)(n_steps > 0 ? n_steps : 1));
  summary[2] = peak_u;
  summary[3] = (double)at_limit / (double)(n_steps > 0 ? n_steps : 1);
  summary[4] = max_all;
  summary[5] = 0;
  return 0;
}

long ehb_f32_sat_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary)
{
  long r;
  for (r = 0; r < runs; ++r) {
    if (ehb_f32_sat_sampled(p_c + r * EHB_NPC, p_p + r * EHB_NPP, y_r, yd_r, dt, n_steps,
                       cfg + r * EHB_NCFG, window, summary + r * EHB_NSUMMARY, 0, 0) < 0) {
      return -1;
    }
  }
  return 0;
}

