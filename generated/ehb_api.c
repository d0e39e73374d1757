/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
 */
/* The typed controller API in double (see ehb_api.h for the contract): packs the named
 * structs into the vectors of the casadi functions, checks every pointer for NULL, every
 * parameter against its admissible range and every input and output for finiteness. */
#include <math.h>

#include "ehb_api.h"
#include "ehb_controller.h"

#define MAX2(a, b) ((a) > (b) ? (a) : (b))

static int all_finite_double(const double* v, int n)
{
  int i;
  for (i = 0; i < n; ++i) {
    if (!isfinite(v[i])) return 0;
  }
  return 1;
}

/* q_c[i] follows the parameter q_follows[i] that may be +INFINITY (no limit: q_c[i] may
 * be infinite then), or -1 (q_c[i] must be finite) */
static const signed char q_follows[EHB_NQC] = {-1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, -1, 26, 26, -1};

/* parameter i is outside its range: q stays invalid, the code names i */
static int refuse_double(ehb_prepared* q, int i)
{
  q->param = i;
  return EHB_ERR_PARAM(i);
}

int ehb_prepare(const ehb_params* p, ehb_prepared* q)
{
  const casadi_real* arg[MAX2(ehb_controller_prepare_SZ_ARG, 1)];
  casadi_real* res[MAX2(ehb_controller_prepare_SZ_RES, 1)];
  casadi_int iw[MAX2(ehb_controller_prepare_SZ_IW, 1)];
  casadi_real w[MAX2(ehb_controller_prepare_SZ_W, 1)];
  casadi_real pc[EHB_NPC], next[EHB_NQC];
  int i;
  if (!q) return EHB_ERR_NULL;
  q->valid = 0;  /* until every check below has passed */
  q->param = -1;
  if (!p) return EHB_ERR_NULL;
  pc[0] = p->J_l;
  pc[1] = p->J_m;
  pc[2] = p->C_l;
  pc[3] = p->C_m;
  pc[4] = p->N0;
  pc[5] = p->h;
  pc[6] = p->k1;
  pc[7] = p->k2;
  pc[8] = p->k3;
  pc[9] = p->k4;
  pc[10] = p->l1;
  pc[11] = p->l2;
  pc[12] = p->l3;
  pc[13] = p->l4;
  pc[14] = p->s1;
  pc[15] = p->s2;
  pc[16] = p->s3;
  pc[17] = p->s4;
  pc[18] = p->c2;
  pc[19] = p->c4;
  pc[20] = p->gamma;
  pc[21] = p->lambda1;
  pc[22] = p->lambda2;
  pc[23] = p->eps2;
  pc[24] = p->eps3;
  pc[25] = p->eps4;
  pc[26] = p->u_max;
  for (i = 0; i < EHB_NPC; ++i) {
    if (isnan(pc[i])) {
      q->param = i;
      return EHB_ERR_NONFINITE;
    }
  }
  /* the admissible ranges: the model file's (Model.ranges), as the model loader */
  if (!(p->J_l >= 0.05 && p->J_l <= 5.0)) return refuse_double(q, EHB_PC_J_L);  /* 0.05 <= J_l <= 5 */
  if (!(p->J_m >= 0.001 && p->J_m <= 0.1)) return refuse_double(q, EHB_PC_J_M);  /* 0.001 <= J_m <= 0.1 */
  if (!(p->C_l >= 0.012 && p->C_l <= 1.2)) return refuse_double(q, EHB_PC_C_L);  /* 0.012 <= C_l <= 1.2 */
  if (!(p->C_m >= 0.01 && p->C_m <= 1.0)) return refuse_double(q, EHB_PC_C_M);  /* 0.01 <= C_m <= 1 */
  if (!(p->N0 >= 0.5 && p->N0 <= 5e+01)) return refuse_double(q, EHB_PC_N0);  /* 0.5 <= N0 <= 50 */
  if (!(p->h >= 0.02 && p->h <= 2.0)) return refuse_double(q, EHB_PC_H);  /* 0.02 <= h <= 2 */
  if (!(p->k1 >= 1e-12 && p->k1 <= 1e+12)) return refuse_double(q, EHB_PC_K1);  /* 1e-12 <= k1 <= 1e+12 */
  if (!(p->k2 >= 1e-12 && p->k2 <= 1e+12)) return refuse_double(q, EHB_PC_K2);  /* 1e-12 <= k2 <= 1e+12 */
  if (!(p->k3 >= 1e-12 && p->k3 <= 1e+12)) return refuse_double(q, EHB_PC_K3);  /* 1e-12 <= k3 <= 1e+12 */
  if (!(p->k4 >= 1e-12 && p->k4 <= 1e+12)) return refuse_double(q, EHB_PC_K4);  /* 1e-12 <= k4 <= 1e+12 */
  if (!(p->l1 >= 1e-12 && p->l1 <= 1e+12)) return refuse_double(q, EHB_PC_L1);  /* 1e-12 <= l1 <= 1e+12 */
  if (!(p->l2 >= 1e-12 && p->l2 <= 1e+12)) return refuse_double(q, EHB_PC_L2);  /* 1e-12 <= l2 <= 1e+12 */
  if (!(p->l3 >= 1e-12 && p->l3 <= 1e+12)) return refuse_double(q, EHB_PC_L3);  /* 1e-12 <= l3 <= 1e+12 */
  if (!(p->l4 >= 1e-12 && p->l4 <= 1e+12)) return refuse_double(q, EHB_PC_L4);  /* 1e-12 <= l4 <= 1e+12 */
  if (!(p->s1 >= 1e-12 && p->s1 <= 1e+12)) return refuse_double(q, EHB_PC_S1);  /* 1e-12 <= s1 <= 1e+12 */
  if (!(p->s2 >= 1e-12 && p->s2 <= 1e+12)) return refuse_double(q, EHB_PC_S2);  /* 1e-12 <= s2 <= 1e+12 */
  if (!(p->s3 >= 1e-12 && p->s3 <= 1e+12)) return refuse_double(q, EHB_PC_S3);  /* 1e-12 <= s3 <= 1e+12 */
  if (!(p->s4 >= 1e-12 && p->s4 <= 1e+12)) return refuse_double(q, EHB_PC_S4);  /* 1e-12 <= s4 <= 1e+12 */
  if (!(p->c2 >= 1e-12 && p->c2 <= 1e+12)) return refuse_double(q, EHB_PC_C2);  /* 1e-12 <= c2 <= 1e+12 */
  if (!(p->c4 >= 1e-12 && p->c4 <= 1e+12)) return refuse_double(q, EHB_PC_C4);  /* 1e-12 <= c4 <= 1e+12 */
  if (!(p->gamma >= 1e-12 && p->gamma <= 1e+12)) return refuse_double(q, EHB_PC_GAMMA);  /* 1e-12 <= gamma <= 1e+12 */
  if (!(p->lambda1 >= 1e-12 && p->lambda1 <= 1e+12)) return refuse_double(q, EHB_PC_LAMBDA1);  /* 1e-12 <= lambda1 <= 1e+12 */
  if (!(p->lambda2 >= 1e-12 && p->lambda2 <= 1e+12)) return refuse_double(q, EHB_PC_LAMBDA2);  /* 1e-12 <= lambda2 <= 1e+12 */
  if (!(p->eps2 >= 1e-12 && p->eps2 <= 1e+12)) return refuse_double(q, EHB_PC_EPS2);  /* 1e-12 <= eps2 <= 1e+12 */
  if (!(p->eps3 >= 1e-12 && p->eps3 <= 1e+12)) return refuse_double(q, EHB_PC_EPS3);  /* 1e-12 <= eps3 <= 1e+12 */
  if (!(p->eps4 >= 1e-12 && p->eps4 <= 1e+12)) return refuse_double(q, EHB_PC_EPS4);  /* 1e-12 <= eps4 <= 1e+12 */
  if (!(p->u_max >= 1e-12 && p->u_max <= 1e+12) && !(isinf(p->u_max) && p->u_max > 0)) return refuse_double(q, EHB_PC_U_MAX);  /* 1e-12 <= u_max <= 1e+12 or inf (no limit) */
  arg[0] = pc;
  res[0] = next;
  if (ehb_controller_prepare(arg, res, iw, w, 0)) return EHB_ERR_INTERNAL;
  for (i = 0; i < EHB_NQC; ++i) {  /* NaN or an overflow; +-u_max is infinite without a limit */
    const int k = q_follows[i];
    if (isnan(next[i]) || (isinf(next[i]) && !(k >= 0 && isinf(pc[k])))) {
      return EHB_ERR_NONFINITE;
    }
  }
  for (i = 0; i < EHB_NQC; ++i) q->q[i] = next[i];
  q->valid = EHB_PREPARED_VALID;
  return EHB_OK;
}

int ehb_ft_init(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    ehb_state* c)
{
  const casadi_real* arg[MAX2(ehb_ft_controller_init_SZ_ARG, 1)];
  casadi_real* res[MAX2(ehb_ft_controller_init_SZ_RES, 1)];
  casadi_int iw[MAX2(ehb_ft_controller_init_SZ_IW, 1)];
  casadi_real w[MAX2(ehb_ft_controller_init_SZ_W, 1)];
  casadi_real next[EHB_NC];
  if (!q || !x || !c) return EHB_ERR_NULL;
  if (q->valid != EHB_PREPARED_VALID) return EHB_ERR_UNPREPARED;
  if (!all_finite_double(x, EHB_NX) || !isfinite(y_r) || !isfinite(yd_r)) {
    return EHB_ERR_NONFINITE;
  }
  arg[0] = x; arg[1] = &y_r; arg[2] = &yd_r; arg[3] = q->q;
  res[0] = next;
  if (ehb_ft_controller_init(arg, res, iw, w, 0)) return EHB_ERR_INTERNAL;
  if (!all_finite_double(next, EHB_NC)) return EHB_ERR_NONFINITE;
  c->abar2 = next[0];
  c->abar3 = next[1];
  c->abar4 = next[2];
  c->xi1 = next[3];
  c->xi2 = next[4];
  c->xi3 = next[5];
  c->xi4 = next[6];
  c->Dhat1 = next[7];
  c->Dhat2 = next[8];
  return EHB_OK;
}

int ehb_ft_update(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    double dt, ehb_state* c, double* u)
{
  const casadi_real* arg[MAX2(ehb_ft_controller_update_SZ_ARG, 1)];
  casadi_real* res[MAX2(ehb_ft_controller_update_SZ_RES, 1)];
  casadi_int iw[MAX2(ehb_ft_controller_update_SZ_IW, 1)];
  casadi_real w[MAX2(ehb_ft_controller_update_SZ_W, 1)];
  casadi_real cc[EHB_NC], next[EHB_NC], alpha[EHB_NALPHA], u_next;
  if (!u) return EHB_ERR_NULL;
  *u = 0;
  if (!q || !x || !c) return EHB_ERR_NULL;
  if (q->valid != EHB_PREPARED_VALID) return EHB_ERR_UNPREPARED;
  if (!all_finite_double(x, EHB_NX) || !isfinite(y_r) || !isfinite(yd_r) || !isfinite(dt)) {
    return EHB_ERR_NONFINITE;
  }
  if (!(dt > 0)) return EHB_ERR_DT;
  cc[0] = c->abar2;
  cc[1] = c->abar3;
  cc[2] = c->abar4;
  cc[3] = c->xi1;
  cc[4] = c->xi2;
  cc[5] = c->xi3;
  cc[6] = c->xi4;
  cc[7] = c->Dhat1;
  cc[8] = c->Dhat2;
  if (!all_finite_double(cc, EHB_NC)) return EHB_ERR_NONFINITE;
  arg[0] = x; arg[1] = &y_r; arg[2] = &yd_r; arg[3] = cc; arg[4] = q->q; arg[5] = &dt;
  res[0] = &u_next; res[1] = next; res[2] = alpha;
  if (ehb_ft_controller_update(arg, res, iw, w, 0)) return EHB_ERR_INTERNAL;
  if (!isfinite(u_next) || !all_finite_double(next, EHB_NC)) return EHB_ERR_NONFINITE;
  *u = u_next;
  c->abar2 = next[0];
  c->abar3 = next[1];
  c->abar4 = next[2];
  c->xi1 = next[3];
  c->xi2 = next[4];
  c->xi3 = next[5];
  c->xi4 = next[6];
  c->Dhat1 = next[7];
  c->Dhat2 = next[8];
  return EHB_OK;
}

int ehb_star_init(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    ehb_state* c)
{
  const casadi_real* arg[MAX2(ehb_star_controller_init_SZ_ARG, 1)];
  casadi_real* res[MAX2(ehb_star_controller_init_SZ_RES, 1)];
  casadi_int iw[MAX2(ehb_star_controller_init_SZ_IW, 1)];
  casadi_real w[MAX2(ehb_star_controller_init_SZ_W, 1)];
  casadi_real next[EHB_NC];
  if (!q || !x || !c) return EHB_ERR_NULL;
  if (q->valid != EHB_PREPARED_VALID) return EHB_ERR_UNPREPARED;
  if (!all_finite_double(x, EHB_NX) || !isfinite(y_r) || !isfinite(yd_r)) {
    return EHB_ERR_NONFINITE;
  }
  arg[0] = x; arg[1] = &y_r; arg[2] = &yd_r; arg[3] = q->q;
  res[0] = next;
  if (ehb_star_controller_init(arg, res, iw, w, 0)) return EHB_ERR_INTERNAL;
  if (!all_finite_double(next, EHB_NC)) return EHB_ERR_NONFINITE;
  c->abar2 = next[0];
  c->abar3 = next[1];
  c->abar4 = next[2];
  c->xi1 = next[3];
  c->xi2 = next[4];
  c->xi3 = next[5];
  c->xi4 = next[6];
  c->Dhat1 = next[7];
  c->Dhat2 = next[8];
  return EHB_OK;
}

int ehb_star_update(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    double dt, ehb_state* c, double* u)
{
  const casadi_real* arg[MAX2(ehb_star_controller_update_SZ_ARG, 1)];
  casadi_real* res[MAX2(ehb_star_controller_update_SZ_RES, 1)];
  casadi_int iw[MAX2(ehb_star_controller_update_SZ_IW, 1)];
  casadi_real w[MAX2(ehb_star_controller_update_SZ_W, 1)];
  casadi_real cc[EHB_NC], next[EHB_NC], alpha[EHB_NALPHA], u_next;
  if (!u) return EHB_ERR_NULL;
  *u = 0;
  if (!q || !x || !c) return EHB_ERR_NULL;
  if (q->valid != EHB_PREPARED_VALID) return EHB_ERR_UNPREPARED;
  if (!all_finite_double(x, EHB_NX) || !isfinite(y_r) || !isfinite(yd_r) || !isfinite(dt)) {
    return EHB_ERR_NONFINITE;
  }
  if (!(dt > 0)) return EHB_ERR_DT;
  cc[0] = c->abar2;
  cc[1] = c->abar3;
  cc[2] = c->abar4;
  cc[3] = c->xi1;
  cc[4] = c->xi2;
  cc[5] = c->xi3;
  cc[6] = c->xi4;
  cc[7] = c->Dhat1;
  cc[8] = c->Dhat2;
  if (!all_finite_double(cc, EHB_NC)) return EHB_ERR_NONFINITE;
  arg[0] = x; arg[1] = &y_r; arg[2] = &yd_r; arg[3] = cc; arg[4] = q->q; arg[5] = &dt;
  res[0] = &u_next; res[1] = next; res[2] = alpha;
  if (ehb_star_controller_update(arg, res, iw, w, 0)) return EHB_ERR_INTERNAL;
  if (!isfinite(u_next) || !all_finite_double(next, EHB_NC)) return EHB_ERR_NONFINITE;
  *u = u_next;
  c->abar2 = next[0];
  c->abar3 = next[1];
  c->abar4 = next[2];
  c->xi1 = next[3];
  c->xi2 = next[4];
  c->xi3 = next[5];
  c->xi4 = next[6];
  c->Dhat1 = next[7];
  c->Dhat2 = next[8];
  return EHB_OK;
}

int ehb_sat_init(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    ehb_state* c)
{
  const casadi_real* arg[MAX2(ehb_sat_controller_init_SZ_ARG, 1)];
  casadi_real* res[MAX2(ehb_sat_controller_init_SZ_RES, 1)];
  casadi_int iw[MAX2(ehb_sat_controller_init_SZ_IW, 1)];
  casadi_real w[MAX2(ehb_sat_controller_init_SZ_W, 1)];
  casadi_real next[EHB_NC];
  if (!q || !x || !c) return EHB_ERR_NULL;
  if (q->valid != EHB_PREPARED_VALID) return EHB_ERR_UNPREPARED;
  if (!all_finite_double(x, EHB_NX) || !isfinite(y_r) || !isfinite(yd_r)) {
    return EHB_ERR_NONFINITE;
  }
  arg[0] = x; arg[1] = &y_r; arg[2] = &yd_r; arg[3] = q->q;
  res[0] = next;
  if (ehb_sat_controller_init(arg, res, iw, w, 0)) return EHB_ERR_INTERNAL;
  if (!all_finite_double(next, EHB_NC)) return EHB_ERR_NONFINITE;
  c->abar2 = next[0];
  c->abar3 = next[1];
  c->abar4 = next[2];
  c->xi1 = next[3];
  c->xi2 = next[4];
  c->xi3 = next[5];
  c->xi4 = next[6];
  c->Dhat1 = next[7];
  c->Dhat2 = next[8];
  return EHB_OK;
}

int ehb_sat_update(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    double dt, ehb_state* c, double* u)
{
  const casadi_real* arg[MAX2(ehb_sat_controller_update_SZ_ARG, 1)];
  casadi_real* res[MAX2(ehb_sat_controller_update_SZ_RES, 1)];
  casadi_int iw[MAX2(ehb_sat_controller_update_SZ_IW, 1)];
  casadi_real w[MAX2(ehb_sat_controller_update_SZ_W, 1)];
  casadi_real cc[EHB_NC], next[EHB_NC], alpha[EHB_NALPHA], u_next;
  if (!u) return EHB_ERR_NULL;
  *u = 0;
  if (!q || !x || !c) return EHB_ERR_NULL;
  if (q->valid != EHB_PREPARED_VALID) return EHB_ERR_UNPREPARED;
  if (!all_finite_double(x, EHB_NX) || !isfinite(y_r) || !isfinite(yd_r) || !isfinite(dt)) {
    return EHB_ERR_NONFINITE;
  }
  if (!(dt > 0)) return EHB_ERR_DT;
  cc[0] = c->abar2;
  cc[1] = c->abar3;
  cc[2] = c->abar4;
  cc[3] = c->xi1;
  cc[4] = c->xi2;
  cc[5] = c->xi3;
  cc[6] = c->xi4;
  cc[7] = c->Dhat1;
  cc[8] = c->Dhat2;
  if (!all_finite_double(cc, EHB_NC)) return EHB_ERR_NONFINITE;
  arg[0] = x; arg[1] = &y_r; arg[2] = &yd_r; arg[3] = cc; arg[4] = q->q; arg[5] = &dt;
  res[0] = &u_next; res[1] = next; res[2] = alpha;
  if (ehb_sat_controller_update(arg, res, iw, w, 0)) return EHB_ERR_INTERNAL;
  if (!isfinite(u_next) || !all_finite_double(next, EHB_NC)) return EHB_ERR_NONFINITE;
  *u = u_next;
  c->abar2 = next[0];
  c->abar3 = next[1];
  c->abar4 = next[2];
  c->xi1 = next[3];
  c->xi2 = next[4];
  c->xi3 = next[5];
  c->xi4 = next[6];
  c->Dhat1 = next[7];
  c->Dhat2 = next[8];
  return EHB_OK;
}
