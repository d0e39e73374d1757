/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen` (ehbfta codegen).
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: sha256 a0d3393ffad5aaf11227e983d6ead42f720475cd940e9a9d67f0ace76bcf7c1e.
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
 * derivative at t_k = k dt (n_steps values each).  With geared_sensing != 0
 * the controller measures the load side through the gear ratio,
 * (x3 / N0, x4 / N0, x3, x4), as on the paper's test rig (Section 5); else x.
 * Writes s[(n_steps + 1) * EHB_NS] (row k is the state at t_k), and, where the
 * pointers are not null, u[n_steps] and alpha[n_steps * EHB_NALPHA] (the
 * virtual controls alpha_2..alpha_n at t_k).  Returns 0; k + 1 if the state
 * became non-finite at step k (the run stops there); -1 if a generated
 * function failed. */
long ehb_ft_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, int geared_sensing,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_star_simulate(const casadi_real* s0, const casadi_real* y_r, const casadi_real* yd_r,
    const casadi_real* p_c, const casadi_real* p_p, casadi_real dt, long n_steps, int geared_sensing,
    casadi_real* s, casadi_real* u, casadi_real* alpha);
long ehb_f32_ft_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, int geared_sensing,
    casadi_float* s, casadi_float* u, casadi_float* alpha);
long ehb_f32_star_simulate(const casadi_float* s0, const casadi_float* y_r, const casadi_float* yd_r,
    const casadi_float* p_c, const casadi_float* p_p, casadi_float dt, long n_steps, int geared_sensing,
    casadi_float* s, casadi_float* u, casadi_float* alpha);

#ifdef __cplusplus
}
#endif

#endif /* EHB_SIMULATE_H */
