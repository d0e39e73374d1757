/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
 */
#ifndef EHB_SIMULATE_H
#define EHB_SIMULATE_H

#include "ehb_controller.h"
#include "ehb_controller_f32.h"
#include "ehb_params.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Run n_steps samples of the closed loop from the stacked state s0 = (x, c)
 * (EHB_NS values): each sample, <strategy>_controller_update on the measured
 * state, then plant_step with u held.  y_r[k], yd_r[k] are the reference and its
 * derivative at t_k = k dt (n_steps values each).  Stores every stride-th sample
 * (stride >= 1 dividing n_steps; 1: every one): s[(n_steps / stride + 1) * EHB_NS]
 * (row j is the state at t_{j stride}) and, where the pointers are not null,
 * u[n_steps / stride] and alpha[n_steps / stride * EHB_NALPHA] (the torque and the
 * virtual controls alpha_2..alpha_n at the stored t_k).  Returns 0; k + 1 if the
 * state became non-finite at step k (the run stops there, the state in row
 * ceil((k + 1) / stride)); -1 if a generated function failed or stride is invalid. */
long ehb_ft_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, long stride,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_star_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, long stride,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_sat_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, long stride,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_f32_ft_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, long stride,
    casadi_float* s, casadi_float* u, casadi_float* alpha);
long ehb_f32_star_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, long stride,
    casadi_float* s, casadi_float* u, casadi_float* alpha);
long ehb_f32_sat_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, long stride,
    casadi_float* s, casadi_float* u, casadi_float* alpha);

/* Sampled-data runs (what `ehbfta sweep` drives): the plant in double at dt, the
 * controller (<strategy>_sampled: double; ehb_f32_<strategy>_sampled: float) every
 * cfg[0] plant steps, its u held in between (zero-order hold) and clipped by the
 * plant to p_p[EHB_PP_U_MAX].  From rest.  y_r, yd_r: n_steps + 1 values at t_k = k dt.
 * cfg[EHB_NCFG] = {samples per controller period, angle quantum (rad; 0: none),
 * speed noise sigma (rad/s), torque noise sigma (N m), noise seed}: the controller sees
 * x1, x3 rounded to the quantum and x2, x4 plus Gaussian noise; the torque gets its
 * own.  summary[EHB_NSUMMARY] = {max |e1| from step `window` on, RMS e1, peak |u|,
 * share of steps at |u| >= u_max, max |e1|, status}.  x_out ((n_steps + 1) * EHB_NX)
 * and u_out (n_steps) may be null.  Returns 0, k + 1 if the state became non-finite at
 * step k, -1 if a generated function failed.  *_sampled_batch runs `runs` of them with
 * p_c, p_p, cfg, summary laid out run after run. */
/* The plant alone, open loop: x[(n_steps + 1) * EHB_NX] from x0 under the torques u[k]
 * held over [t_k, t_k+1) (clipped to p_p[EHB_PP_U_MAX]); returns 0, k + 1 if the state
 * became non-finite at step k, -1 if plant_step failed.  (What replays the
 * optimal-control benchmark.) */
long ehb_plant_run(const double* x0, const double* u, const double* p_p, double dt,
    long n_steps, double* x);

#define EHB_NCFG 5
#define EHB_NSUMMARY 6
long ehb_ft_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out);
long ehb_ft_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary);
long ehb_star_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out);
long ehb_star_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary);
long ehb_sat_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out);
long ehb_sat_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary);
long ehb_f32_ft_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out);
long ehb_f32_ft_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary);
long ehb_f32_star_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out);
long ehb_f32_star_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary);
long ehb_f32_sat_sampled(const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary, double* x_out, double* u_out);
long ehb_f32_sat_sampled_batch(long runs, const double* p_c, const double* p_p, const double* y_r,
    const double* yd_r, double dt, long n_steps, const double* cfg, long window,
    double* summary);

#ifdef __cplusplus
}
#endif

#endif /* EHB_SIMULATE_H */
