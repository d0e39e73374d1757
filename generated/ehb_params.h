/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 821ad4255d29976435c192a78c483b0856fd17454b2368788ad464711f528137.
 */
#ifndef EHB_PARAMS_H
#define EHB_PARAMS_H

#include <math.h> /* INFINITY: a parameter without a limit */

#define EHB_NX 4    /* plant state x = (x1 load angle, x2 load speed, x3 motor angle, x4 motor speed) */
#define EHB_NC 9    /* controller state c */
#define EHB_NS 13   /* closed-loop state s = (x, c) */
#define EHB_NALPHA 3 /* virtual controls alpha_2..alpha_4 */
#define EHB_NPC 27  /* controller parameters p_c */
#define EHB_NPP 8   /* plant parameters p_p */
#define EHB_NQC 32  /* derived controller parameters q_c = ehb_controller_prepare(p_c) */
#define EHB_NQP 11  /* derived plant parameters q_p = ehb_plant_prepare(p_p) */

/* controller state c (abar2, abar3, abar4, xi1, xi2, xi3, xi4, Dhat1, Dhat2) */
#define EHB_C_ABAR2 0
#define EHB_C_ABAR3 1
#define EHB_C_ABAR4 2
#define EHB_C_XI1 3
#define EHB_C_XI2 4
#define EHB_C_XI3 5
#define EHB_C_XI4 6
#define EHB_C_DHAT1 7
#define EHB_C_DHAT2 8

/* controller parameters p_c: the controller's plant model (Table 1 symbols), then the gains; the "*" strategy ignores s1..s4 and r */
#define EHB_PC_J_L 0
#define EHB_PC_J_M 1
#define EHB_PC_C_L 2
#define EHB_PC_C_M 3
#define EHB_PC_N0 4
#define EHB_PC_H 5
#define EHB_PC_K1 6
#define EHB_PC_K2 7
#define EHB_PC_K3 8
#define EHB_PC_K4 9
#define EHB_PC_L1 10
#define EHB_PC_L2 11
#define EHB_PC_L3 12
#define EHB_PC_L4 13
#define EHB_PC_S1 14
#define EHB_PC_S2 15
#define EHB_PC_S3 16
#define EHB_PC_S4 17
#define EHB_PC_C2 18
#define EHB_PC_C4 19
#define EHB_PC_GAMMA 20
#define EHB_PC_LAMBDA1 21
#define EHB_PC_LAMBDA2 22
#define EHB_PC_EPS2 23
#define EHB_PC_EPS3 24
#define EHB_PC_EPS4 25
#define EHB_PC_U_MAX 26

/* plant parameters p_p (dead zone: unilateral) */
#define EHB_PP_J_L 0
#define EHB_PP_J_M 1
#define EHB_PP_C_L 2
#define EHB_PP_C_M 3
#define EHB_PP_N0 4
#define EHB_PP_H 5
#define EHB_PP_ALPHA 6
#define EHB_PP_U_MAX 7

/* The source model's values, as initializers: double p_c[EHB_NPC] = EHB_PC_DEFAULT; */
#define EHB_PC_DEFAULT { 0.5, 0.01, 0.12, 0.1, 5.0, 0.2, 0.7460740498188793, 25.09257775811453, 499.204827042695, 83.45225221226949, 0.04840656013198281, 0.0005097208575516011, 262.7540301509239, 0.00317504760915755, 3.1099233428884383, 19.385940739781468, 1.0651082730965726, 0.0011851124507253397, 0.00063180515478067, 0.004611358738321986, 0.05797321338500408, 0.0034577989166601902, 0.6324661710082522, 0.0014020228162657821, 0.0016129438818114402, 0.0020935687609991913, INFINITY }
#define EHB_PP_DEFAULT { 0.5, 0.01, 0.12, 0.1, 5.0, 0.2, 0.05, INFINITY }
#define EHB_DT_DEFAULT 1e-05
/* the same as an ehb_params initializer (ehb_api.h): the fields are p_c's */
#define EHB_PARAMS_DEFAULT EHB_PC_DEFAULT

#endif /* EHB_PARAMS_H */
