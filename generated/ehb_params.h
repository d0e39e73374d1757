/* GENERATED FILE - DO NOT EDIT. Regenerate with `make regen` (ehbfta codegen).
 * Generator: ehbfta 0.2.0, casadi 3.8.2, sympy 1.14.0.
 * Source model: sha256 fd5971b0e4ae24c88ec912d2e487b395061b8b08db1409e0d7f1f047cf6e7125.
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
#define EHB_PC_DEFAULT { 0.5, 0.01, 0.12, 0.1, 5.0, 0.2, 0.4646364833970447, 32.46201986900765, 177.60337185722588, 273.37986345388987, 0.17058915527410892, 0.003481775603018043, 13.762989924665199, 0.0911139860214468, 20.475494167325014, 0.00581064115628836, 0.008635440864733637, 0.9505681055516657, 0.14662492620022688, 0.003651380024152106, 0.00420067019552552, 0.018749260674467253, 0.003380815371437392, 0.0012859757752501748, 0.0017212717095704021, 0.0020026574634294933, 0.0003132889439408681, INFINITY }
#define EHB_PP_DEFAULT { 0.5, 0.01, 0.12, 0.1, 5.0, 0.2, 0.05, INFINITY }
#define EHB_DT_DEFAULT 1e-05

#endif /* EHB_PARAMS_H */
