/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen (ehbfta codegen --model derivation/presets/paper.toml --out generated)`.
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: derivation/presets/paper.toml, sha256 08c40e69065d77509e59a4144b6c2f27c475b5ead57d54e50801524ece0beb5a.
 */
#ifndef EHB_PARAMS_H
#define EHB_PARAMS_H

#include <math.h> /* INFINITY: a parameter without a limit */

#define EHB_NX 4    /* plant state x = (x1 load angle, x2 load speed, x3 motor angle, x4 motor speed) */
#define EHB_NC 9    /* controller state c */
#define EHB_NS 13   /* closed-loop state s = (x, c) */
#define EHB_NALPHA 3 /* virtual controls alpha_2..alpha_4 */
#define EHB_NPC 28  /* controller parameters p_c */
#define EHB_NPP 8   /* plant parameters p_p */
#define EHB_NQC 33  /* derived controller parameters q_c = ehb_controller_prepare(p_c) */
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
#define EHB_PC_R 18
#define EHB_PC_C2 19
#define EHB_PC_C4 20
#define EHB_PC_GAMMA 21
#define EHB_PC_LAMBDA1 22
#define EHB_PC_LAMBDA2 23
#define EHB_PC_EPS2 24
#define EHB_PC_EPS3 25
#define EHB_PC_EPS4 26
#define EHB_PC_U_MAX 27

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
#define EHB_PC_DEFAULT { 0.5, 0.01, 0.12, 0.1, 5.0, 0.2, 0.49124025956156636, 28.934824406661193, 497.1668792187061, 180.19857453101247, 0.6509796248046058, 0.0024780212741276346, 669.7566462945377, 0.05603585295572253, 9.11202940270698, 0.01792093543436746, 0.018278752372633426, 0.032036246267636855, 0.600442183298098, 0.003653352330608644, 0.00021443344376419706, 0.07084518201468666, 0.00322163896277155, 0.4466437905314046, 0.002160409928553009, 0.0003565269142654131, 0.0016020592750175138, INFINITY }
#define EHB_PP_DEFAULT { 0.5, 0.01, 0.12, 0.1, 5.0, 0.2, 0.05, INFINITY }
#define EHB_DT_DEFAULT 1e-05
/* the same as an ehb_params initializer (ehb_api.h): the fields are p_c's */
#define EHB_PARAMS_DEFAULT EHB_PC_DEFAULT

#endif /* EHB_PARAMS_H */
