/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
 */
/* The typed controller API: named parameters and state, one call per sample.
 *
 *   ehb_params p = EHB_PARAMS_DEFAULT;            (or fill the fields)
 *   ehb_prepared q;
 *   ehb_state c;
 *   if (ehb_prepare(&p, &q) != EHB_OK) { ... }   once, and whenever p changes
 *   ehb_sat_init(&q, x, y_r, yd_r, &c);          once, with the first measurement
 *   every sample period dt:
 *     if (ehb_sat_update(&q, x, y_r, yd_r, dt, &c, &u) != EHB_OK) { u is 0 }
 *     apply u (N m, held until the next sample)
 *
 * x = (x1 load angle, x2 load speed, x3 motor angle, x4 motor speed) in rad, rad/s;
 * y_r, yd_r the reference and its derivative.  Strategies: ft (the paper's
 * finite-time controller), star (its "*" comparison), sat (finite-time with the
 * torque limit p.u_max built in: |u| <= u_max always).  ft and star return the
 * designed command unclipped.  ehb_f32_* are the same in single precision.
 * ehb_prepare computes what depends on p alone (1/J_m, -k1, ...) so that a sample
 * multiplies where it would divide.
 *
 * The contract (the same for ehb_f32_*):
 *
 * Return codes.  EHB_OK, or one of the EHB_ERR_* below; ehb_strerror(code) says what a
 * code means, ehb_param_name(code) names the parameter of an EHB_ERR_PARAM code.
 *
 * ehb_prepare(p, q) checks, in this order: q == NULL: EHB_ERR_NULL, nothing written;
 * p == NULL: EHB_ERR_NULL; a field of p is NaN: EHB_ERR_NONFINITE (q->param = its
 * index); a field outside its admissible range (the table below; +-inf is outside
 * every range except u_max = +INFINITY): EHB_ERR_PARAM(EHB_PC_<NAME>) of the first such
 * field (q->param = its index); the derived values overflow: EHB_ERR_NONFINITE
 * (q->param = -1).  On every error q is left invalid (q->valid != EHB_PREPARED_VALID),
 * and every init and update with it returns EHB_ERR_UNPREPARED (u = 0) until an
 * ehb_prepare of good parameters succeeds: a refused p never runs, and neither do the
 * parameters q held before.  EHB_OK: q->valid = EHB_PREPARED_VALID, q->param = -1.
 * A q that no ehb_prepare filled is refused as well if it is zeroed (static storage,
 * or = {0}); do not pass one that holds leftover memory.
 *
 * ehb_<s>_init(q, x, y_r, yd_r, c) and ehb_<s>_update(q, x, y_r, yd_r, dt, c, u)
 * check, in this order: u == NULL (update): EHB_ERR_NULL, nothing written; otherwise
 * *u = 0 first, so that u is 0 after every error; q, x or c == NULL: EHB_ERR_NULL;
 * q not from a successful ehb_prepare: EHB_ERR_UNPREPARED; x, y_r, yd_r or dt not
 * finite: EHB_ERR_NONFINITE; dt <= 0: EHB_ERR_DT; the state c not finite, or the
 * result (u or the next state) not finite: EHB_ERR_NONFINITE.  On every error the
 * state c is left as it was and u = 0 (zero torque: the brake's hydraulic backup takes
 * over).  EHB_OK: u and the next state are finite, and for sat |u| <= p.u_max.
 * No function dereferences a NULL pointer, allocates, or keeps state between calls.
 * The checks need IEEE NaN and infinity: do not compile with -ffast-math or
 * -ffinite-math-only (which let the compiler assume every value finite).
 *
 * Not checked here (the model file loader demands them; keep them when p changes at
 * run time): l_i < 2 k_i (sigma > 0 in the paper's proof), dt < min(eps2, eps3, eps4)
 * (the command filters' Euler step) and dt within 1e-07..0.01 s.
 *
 * Admissible parameter ranges (the model file's ranges, derivation/model.py Model.ranges, the table the
 * model file loader checks; a float field must lie in the same real interval):
 *   EHB_PC_J_L      0.05 <= J_l <= 5
 *   EHB_PC_J_M      0.001 <= J_m <= 0.1
 *   EHB_PC_C_L      0.012 <= C_l <= 1.2
 *   EHB_PC_C_M      0.01 <= C_m <= 1
 *   EHB_PC_N0       0.5 <= N0 <= 50
 *   EHB_PC_H        0.02 <= h <= 2
 *   EHB_PC_K1       1e-12 <= k1 <= 1e+12
 *   EHB_PC_K2       1e-12 <= k2 <= 1e+12
 *   EHB_PC_K3       1e-12 <= k3 <= 1e+12
 *   EHB_PC_K4       1e-12 <= k4 <= 1e+12
 *   EHB_PC_L1       1e-12 <= l1 <= 1e+12
 *   EHB_PC_L2       1e-12 <= l2 <= 1e+12
 *   EHB_PC_L3       1e-12 <= l3 <= 1e+12
 *   EHB_PC_L4       1e-12 <= l4 <= 1e+12
 *   EHB_PC_S1       1e-12 <= s1 <= 1e+12
 *   EHB_PC_S2       1e-12 <= s2 <= 1e+12
 *   EHB_PC_S3       1e-12 <= s3 <= 1e+12
 *   EHB_PC_S4       1e-12 <= s4 <= 1e+12
 *   EHB_PC_C2       1e-12 <= c2 <= 1e+12
 *   EHB_PC_C4       1e-12 <= c4 <= 1e+12
 *   EHB_PC_GAMMA    1e-12 <= gamma <= 1e+12
 *   EHB_PC_LAMBDA1  1e-12 <= lambda1 <= 1e+12
 *   EHB_PC_LAMBDA2  1e-12 <= lambda2 <= 1e+12
 *   EHB_PC_EPS2     1e-12 <= eps2 <= 1e+12
 *   EHB_PC_EPS3     1e-12 <= eps3 <= 1e+12
 *   EHB_PC_EPS4     1e-12 <= eps4 <= 1e+12
 *   EHB_PC_U_MAX    1e-12 <= u_max <= 1e+12 or inf (no limit)
 */
#ifndef EHB_API_H
#define EHB_API_H

#include "ehb_params.h"

#ifdef __cplusplus
extern "C" {
#endif

#define EHB_LAYOUT_VERSION 143059729 /* changes with the order or names of any vector */
#define EHB_API_VERSION 2 /* 2: parameter ranges, NULL, dt and EHB_PREPARED_VALID checked */
#define EHB_MODEL_DIGEST "821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137" /* sha256 of the source model */
#define EHB_OK 0
#define EHB_ERR_NONFINITE 1  /* an input, the state, a parameter or a result is NaN/inf */
#define EHB_ERR_INTERNAL 2   /* a casadi function failed */
#define EHB_ERR_NULL 3       /* a pointer argument is NULL */
#define EHB_ERR_UNPREPARED 4 /* q is not from a successful ehb_prepare */
#define EHB_ERR_DT 5         /* the sample period dt is <= 0 */
#define EHB_ERR_PARAM_BASE 100
#define EHB_ERR_PARAM(i) (EHB_ERR_PARAM_BASE + (i)) /* parameter EHB_PC_<NAME> = i out of range */
#define EHB_PREPARED_VALID 0x45484232 /* q->valid after a successful ehb_prepare */

/* EHB_MODEL_DIGEST as compiled into the library (ehb_digest.c, in both precisions'
 * libraries): tells a loader which model a library holds. */
const char* ehb_model_digest(void);

/* The name of the parameter an EHB_ERR_PARAM code refers to ("J_m"), or NULL for any
 * other code.  Defined here (static inline) for either library. */
static inline const char* ehb_param_name(int code)
{
  static const char* const names[EHB_NPC] = {
    "J_l",
    "J_m",
    "C_l",
    "C_m",
    "N0",
    "h",
    "k1",
    "k2",
    "k3",
    "k4",
    "l1",
    "l2",
    "l3",
    "l4",
    "s1",
    "s2",
    "s3",
    "s4",
    "c2",
    "c4",
    "gamma",
    "lambda1",
    "lambda2",
    "eps2",
    "eps3",
    "eps4",
    "u_max",
  };
  return code >= EHB_ERR_PARAM_BASE && code < EHB_ERR_PARAM_BASE + EHB_NPC
             ? names[code - EHB_ERR_PARAM_BASE] : 0;
}

/* What a return code means, as one line of text (never NULL). */
static inline const char* ehb_strerror(int code)
{
  static const char* const ranges[EHB_NPC] = {
    "parameter J_l out of its range: 0.05 <= J_l <= 5",
    "parameter J_m out of its range: 0.001 <= J_m <= 0.1",
    "parameter C_l out of its range: 0.012 <= C_l <= 1.2",
    "parameter C_m out of its range: 0.01 <= C_m <= 1",
    "parameter N0 out of its range: 0.5 <= N0 <= 50",
    "parameter h out of its range: 0.02 <= h <= 2",
    "parameter k1 out of its range: 1e-12 <= k1 <= 1e+12",
    "parameter k2 out of its range: 1e-12 <= k2 <= 1e+12",
    "parameter k3 out of its range: 1e-12 <= k3 <= 1e+12",
    "parameter k4 out of its range: 1e-12 <= k4 <= 1e+12",
    "parameter l1 out of its range: 1e-12 <= l1 <= 1e+12",
    "parameter l2 out of its range: 1e-12 <= l2 <= 1e+12",
    "parameter l3 out of its range: 1e-12 <= l3 <= 1e+12",
    "parameter l4 out of its range: 1e-12 <= l4 <= 1e+12",
    "parameter s1 out of its range: 1e-12 <= s1 <= 1e+12",
    "parameter s2 out of its range: 1e-12 <= s2 <= 1e+12",
    "parameter s3 out of its range: 1e-12 <= s3 <= 1e+12",
    "parameter s4 out of its range: 1e-12 <= s4 <= 1e+12",
    "parameter c2 out of its range: 1e-12 <= c2 <= 1e+12",
    "parameter c4 out of its range: 1e-12 <= c4 <= 1e+12",
    "parameter gamma out of its range: 1e-12 <= gamma <= 1e+12",
    "parameter lambda1 out of its range: 1e-12 <= lambda1 <= 1e+12",
    "parameter lambda2 out of its range: 1e-12 <= lambda2 <= 1e+12",
    "parameter eps2 out of its range: 1e-12 <= eps2 <= 1e+12",
    "parameter eps3 out of its range: 1e-12 <= eps3 <= 1e+12",
    "parameter eps4 out of its range: 1e-12 <= eps4 <= 1e+12",
    "parameter u_max out of its range: 1e-12 <= u_max <= 1e+12 or inf (no limit)",
  };
  switch (code) {
    case EHB_OK: return "ok";
    case EHB_ERR_NONFINITE: return "an input, the state, a parameter or a result is not finite";
    case EHB_ERR_INTERNAL: return "internal error of a casadi function";
    case EHB_ERR_NULL: return "a pointer argument is NULL";
    case EHB_ERR_UNPREPARED: return "the parameters are not prepared (ehb_prepare failed or was not called)";
    case EHB_ERR_DT: return "the sample period dt is not > 0";
    default: break;
  }
  if (code >= EHB_ERR_PARAM_BASE && code < EHB_ERR_PARAM_BASE + EHB_NPC) {
    return ranges[code - EHB_ERR_PARAM_BASE];
  }
  return "unknown error code";
}

/* controller parameters p_c: the plant model, the gains, the torque limit (INFINITY: none) */
typedef struct {
  double J_l;
  double J_m;
  double C_l;
  double C_m;
  double N0;
  double h;
  double k1;
  double k2;
  double k3;
  double k4;
  double l1;
  double l2;
  double l3;
  double l4;
  double s1;
  double s2;
  double s3;
  double s4;
  double c2;
  double c4;
  double gamma;
  double lambda1;
  double lambda2;
  double eps2;
  double eps3;
  double eps4;
  double u_max;
} ehb_params;

/* derived parameters q_c (1/J_m, -k1, ...): ehb_prepare(&p, &q) once, and again whenever p changes */
typedef struct {
  double q[EHB_NQC];
  int valid; /* EHB_PREPARED_VALID after a successful prepare, else not */
  int param; /* after a refused parameter: its index EHB_PC_<NAME>, else -1 */
} ehb_prepared;

/* controller state c: filter outputs abar, compensation signals xi, estimates Dhat */
typedef struct {
  double abar2;
  double abar3;
  double abar4;
  double xi1;
  double xi2;
  double xi3;
  double xi4;
  double Dhat1;
  double Dhat2;
} ehb_state;

/* q from p: EHB_OK; EHB_ERR_NULL, EHB_ERR_NONFINITE (a field is NaN) or EHB_ERR_PARAM(i)
 * (field i out of its range), and q is then invalid (the contract above) */
int ehb_prepare(const ehb_params* p, ehb_prepared* q);

/* finite_time: c = its state at the first sample (filters start at alpha_i(0), eq. 10) */
int ehb_ft_init(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    ehb_state* c);
/* finite_time: u for this sample and the state for the next one (one Euler step of dt) */
int ehb_ft_update(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    double dt, ehb_state* c, double* u);

/* star: c = its state at the first sample (filters start at alpha_i(0), eq. 10) */
int ehb_star_init(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    ehb_state* c);
/* star: u for this sample and the state for the next one (one Euler step of dt) */
int ehb_star_update(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    double dt, ehb_state* c, double* u);

/* saturated: c = its state at the first sample (filters start at alpha_i(0), eq. 10) */
int ehb_sat_init(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    ehb_state* c);
/* saturated: u for this sample and the state for the next one (one Euler step of dt) */
int ehb_sat_update(const ehb_prepared* q, const double x[EHB_NX], double y_r, double yd_r,
    double dt, ehb_state* c, double* u);

/* controller parameters p_c: the plant model, the gains, the torque limit (INFINITY: none) */
typedef struct {
  float J_l;
  float J_m;
  float C_l;
  float C_m;
  float N0;
  float h;
  float k1;
  float k2;
  float k3;
  float k4;
  float l1;
  float l2;
  float l3;
  float l4;
  float s1;
  float s2;
  float s3;
  float s4;
  float c2;
  float c4;
  float gamma;
  float lambda1;
  float lambda2;
  float eps2;
  float eps3;
  float eps4;
  float u_max;
} ehb_f32_params;

/* derived parameters q_c (1/J_m, -k1, ...): ehb_f32_prepare(&p, &q) once, and again whenever p changes */
typedef struct {
  float q[EHB_NQC];
  int valid; /* EHB_PREPARED_VALID after a successful prepare, else not */
  int param; /* after a refused parameter: its index EHB_PC_<NAME>, else -1 */
} ehb_f32_prepared;

/* controller state c: filter outputs abar, compensation signals xi, estimates Dhat */
typedef struct {
  float abar2;
  float abar3;
  float abar4;
  float xi1;
  float xi2;
  float xi3;
  float xi4;
  float Dhat1;
  float Dhat2;
} ehb_f32_state;

/* q from p: EHB_OK; EHB_ERR_NULL, EHB_ERR_NONFINITE (a field is NaN) or EHB_ERR_PARAM(i)
 * (field i out of its range), and q is then invalid (the contract above) */
int ehb_f32_prepare(const ehb_f32_params* p, ehb_f32_prepared* q);

/* finite_time: c = its state at the first sample (filters start at alpha_i(0), eq. 10) */
int ehb_f32_ft_init(const ehb_f32_prepared* q, const float x[EHB_NX], float y_r, float yd_r,
    ehb_f32_state* c);
/* finite_time: u for this sample and the state for the next one (one Euler step of dt) */
int ehb_f32_ft_update(const ehb_f32_prepared* q, const float x[EHB_NX], float y_r, float yd_r,
    float dt, ehb_f32_state* c, float* u);

/* star: c = its state at the first sample (filters start at alpha_i(0), eq. 10) */
int ehb_f32_star_init(const ehb_f32_prepared* q, const float x[EHB_NX], float y_r, float yd_r,
    ehb_f32_state* c);
/* star: u for this sample and the state for the next one (one Euler step of dt) */
int ehb_f32_star_update(const ehb_f32_prepared* q, const float x[EHB_NX], float y_r, float yd_r,
    float dt, ehb_f32_state* c, float* u);

/* saturated: c = its state at the first sample (filters start at alpha_i(0), eq. 10) */
int ehb_f32_sat_init(const ehb_f32_prepared* q, const float x[EHB_NX], float y_r, float yd_r,
    ehb_f32_state* c);
/* saturated: u for this sample and the state for the next one (one Euler step of dt) */
int ehb_f32_sat_update(const ehb_f32_prepared* q, const float x[EHB_NX], float y_r, float yd_r,
    float dt, ehb_f32_state* c, float* u);

#ifdef __cplusplus
}
#endif

#endif /* EHB_API_H */
