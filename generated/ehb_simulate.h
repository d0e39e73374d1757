/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 08c40e69065d77509e59a4144b6c2f27c475b5ead57d54e50801524ece0beb5a.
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
 * derivative at t_k = k dt (n_steps values each).  Writes s[(n_steps + 1) *
 * EHB_NS] (row k is the state at t_k), and, where the pointers are not null, u[n_steps] and alpha[n_steps * EHB_NALPHA] (the
 * virtual controls alpha_2..alpha_n at t_k).  Returns 0; k + 1 if the state
 * became non-finite at step k (the run stops there); -1 if a generated
 * function failed. */
long ehb_ft_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_star_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_sat_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_f32_ft_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha);
long ehb_f32_star_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha);
long ehb_f32_sat_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps,
    casadi_float* s, casadi_float* u, casadi_float* alpha);

#ifdef __cplusplus
}
#endif

#endif /* EHB_SIMULATE_H */
