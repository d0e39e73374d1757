/* The model's first experiment through a float32 controller and the plant, any order.
 *
 * One file, built twice by `make firmware-check` (ehbfta.validate.firmware): for the host
 * (cc) and for an MPS2-AN386 Cortex-M4F under QEMU (arm-none-eabi-gcc, newlib, semihosting
 * for output).  Both print every HARNESS_EVERY-th sample's u and x as the bits of the
 * floats, so the two runs can be compared exactly.  On the M4 it then times the controller
 * update with SysTick, which under QEMU's -icount counts executed instructions.
 *
 * With -DEHB_OF (a model with [sensors]) the controller runs as deployed on the
 * measured states only: each sample it gets y (the measured states of x) and calls the
 * strategy's _measure, the observer supplying the rest; the measure call is timed too.
 *
 * harness_reference.h, written beside the generated sources for each model, holds the
 * experiment: reference(t, &y_r, &yd_r) in float, HARNESS_STEPS, HARNESS_EVERY,
 * HARNESS_HOLD (the controller runs every HARNESS_HOLD plant steps and its u is held in
 * between, as the generated *_sampled loops do) and HARNESS_TIMING_X, the state the
 * update is timed at. */
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "ehb_api.h"
#include "ehb_controller_f32.h"
#include "harness_reference.h"

/* The strategy under test: -DEHB_SAT for the saturation-aware one, else finite-time. */
#ifdef EHB_SAT
#define INIT ehb_f32_sat_init
#define UPDATE ehb_f32_sat_update
#define MEASURE_INIT ehb_f32_sat_measure_init
#define MEASURE ehb_f32_sat_measure
#else
#define INIT ehb_f32_ft_init
#define UPDATE ehb_f32_ft_update
#define MEASURE_INIT ehb_f32_ft_measure_init
#define MEASURE ehb_f32_ft_measure
#endif

#define TIMED 1000L /* controller updates per timing */

static unsigned long bits(float v)
{
  uint32_t b;
  memcpy(&b, &v, sizeof b);
  return (unsigned long)b;
}

static int plant_prepare(const float p_p[EHB_NPP], float q_p[EHB_NQP])
{
  const float* arg[ehb_f32_plant_prepare_SZ_ARG];
  float* res[ehb_f32_plant_prepare_SZ_RES];
  casadi_int iw[ehb_f32_plant_prepare_SZ_IW + 1];
  float w[ehb_f32_plant_prepare_SZ_W + 1];
  arg[0] = p_p;
  res[0] = q_p;
  return ehb_f32_plant_prepare(arg, res, iw, w, 0);
}

static int plant(float x[EHB_NX], float u, const float q_p[EHB_NQP], float dt)
{
  const float* arg[ehb_f32_plant_step_SZ_ARG];
  float* res[ehb_f32_plant_step_SZ_RES];
  casadi_int iw[ehb_f32_plant_step_SZ_IW + 1];
  float w[ehb_f32_plant_step_SZ_W + 1], next[EHB_NX];
  int i;
  arg[0] = x; arg[1] = &u; arg[2] = q_p; arg[3] = &dt;
  res[0] = next;
  if (ehb_f32_plant_step(arg, res, iw, w, 0)) return 1;
  for (i = 0; i < EHB_NX; ++i) x[i] = next[i];
  return 0;
}

#ifdef EHB_M4
#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)

/* SysTick ticks (24 bits, counting down) over `count` calls of `body`. */
static uint32_t ticks(void (*body)(void), long count)
{
  uint32_t start, end;
  long k;
  SYST_RVR = 0xFFFFFFu;
  SYST_CVR = 0u;
  SYST_CSR = 5u; /* enabled, processor clock */
  start = SYST_CVR;
  for (k = 0; k < count; ++k) body();
  end = SYST_CVR;
  SYST_CSR = 0u;
  return (start - end) & 0xFFFFFFu;
}

static void nops(void) /* a known count of instructions: 100 nops, then the return */
{
  __asm volatile(".rept 100\n nop\n .endr");
}

static ehb_f32_prepared tp;
static ehb_f32_state tc;
static float tx[EHB_NX] = HARNESS_TIMING_X, tu;
#define TIMED_DT ((float)EHB_DT_DEFAULT)
static void ft_update(void) { ehb_f32_ft_update(&tp, tx, 0.3f, 1.0f, TIMED_DT, &tc, &tu); }
static void sat_update(void) { ehb_f32_sat_update(&tp, tx, 0.3f, 1.0f, TIMED_DT, &tc, &tu); }
static void empty(void) {}
#ifdef EHB_PL_NW
/* The planned strategy's sample (a model with a torque limit): the planner, then its law,
 * through the generated functions; the FISTA iterations are a fixed count, so the cost
 * does not depend on the state. */
#define PL_MAX(a, b) ((a) > (b) ? (a) : (b))
static const float* pl_arg[PL_MAX(ehb_f32_pl_plan_SZ_ARG, ehb_f32_pl_update_SZ_ARG)];
static float* pl_res[PL_MAX(ehb_f32_pl_plan_SZ_RES, ehb_f32_pl_update_SZ_RES)];
static casadi_int pl_iw[PL_MAX(ehb_f32_pl_plan_SZ_IW, ehb_f32_pl_update_SZ_IW) + 1];
static float pl_w[PL_MAX(ehb_f32_pl_plan_SZ_W, ehb_f32_pl_update_SZ_W) + 1];
static float pl_m[EHB_NX] = HARNESS_TIMING_X, pl_m_next[EHB_NX], pl_plan[EHB_PL_NW],
    pl_plan_next[EHB_PL_NW], pl_ell, pl_ell_next, pl_v, pl_c[EHB_PL_NC], pl_c_next[EHB_PL_NC],
    pl_p[EHB_NPC] = EHB_PC_DEFAULT, pl_y = 0.3f, pl_yd = 1.0f, pl_dt = (float)EHB_PL_PERIOD;
static void pl_update(void)
{
  pl_arg[0] = pl_m; pl_arg[1] = pl_plan; pl_arg[2] = &pl_ell; pl_arg[3] = &pl_y;
  pl_arg[4] = &pl_yd;
  pl_res[0] = &pl_v; pl_res[1] = pl_m_next; pl_res[2] = pl_plan_next; pl_res[3] = &pl_ell_next;
  ehb_f32_pl_plan(pl_arg, pl_res, pl_iw, pl_w, 0);
  pl_arg[0] = tx; pl_arg[1] = pl_m; pl_arg[2] = &pl_v; pl_arg[3] = pl_c; pl_arg[4] = pl_p;
  pl_arg[5] = &pl_dt;
  pl_res[0] = &tu; pl_res[1] = pl_c_next;
  ehb_f32_pl_update(pl_arg, pl_res, pl_iw, pl_w, 0);
}
#endif
#ifdef EHB_OF
static ehb_f32_observer to;
static float ty[EHB_NY];
static void measure(void) { MEASURE(&tp, &to, ty, 0.3f, 1.0f, &tc, &tu); }
#endif

static void timing(const ehb_f32_prepared* p)
{
  const double per_nop = (double)(ticks(nops, TIMED) - ticks(empty, TIMED)) / (100.0 * TIMED);
  tp = *p;
  ehb_f32_ft_init(&tp, tx, 0.3f, 1.0f, &tc);
  printf("insn ft_update %.0f\n",
         (double)(ticks(ft_update, TIMED) - ticks(empty, TIMED)) / per_nop / TIMED);
  ehb_f32_sat_init(&tp, tx, 0.3f, 1.0f, &tc);
  printf("insn sat_update %.0f\n",
         (double)(ticks(sat_update, TIMED) - ticks(empty, TIMED)) / per_nop / TIMED);
#ifdef EHB_PL_NW
  printf("insn pl_update %.0f\n",
         (double)(ticks(pl_update, TIMED) - ticks(empty, TIMED)) / per_nop / TIMED);
#endif
#ifdef EHB_OF
  {
    const float p_o[EHB_NPO] = EHB_PO_DEFAULT;
    const int states[EHB_NY] = EHB_Y_STATES;
    int i;
    for (i = 0; i < EHB_NY; ++i) ty[i] = tx[states[i]];
    ehb_f32_observer_prepare(p_o, TIMED_DT, &to);
    MEASURE_INIT(&tp, &to, ty, 0.3f, 1.0f, &tc);
    printf("insn measure %.0f\n",
           (double)(ticks(measure, TIMED) - ticks(empty, TIMED)) / per_nop / TIMED);
  }
#endif
}
#endif

int main(void)
{
  ehb_f32_params p = EHB_PC_DEFAULT;
  const float p_p[EHB_NPP] = EHB_PP_DEFAULT;
  float q_p[EHB_NQP];
  ehb_f32_prepared q;
  const float dt = (float)EHB_DT_DEFAULT;
  const float dtc = (float)(EHB_DT_DEFAULT * (double)HARNESS_HOLD); /* the sample period */
  const long n_steps = HARNESS_STEPS;
  float x[EHB_NX] = {0}, u = 0, y, yd;
  ehb_f32_state c;
  long k;
  int i;
#ifdef EHB_OF
  const float p_o[EHB_NPO] = EHB_PO_DEFAULT;
  const int measured[EHB_NY] = EHB_Y_STATES;
  ehb_f32_observer o;
  float ym[EHB_NY];
#define SENSE() for (i = 0; i < EHB_NY; ++i) ym[i] = x[measured[i]]
#endif

#ifdef EHB_K1_FACTOR /* a deliberately wrong firmware, for the check's own test */
  p.k1 *= EHB_K1_FACTOR;
#endif
  if (plant_prepare(p_p, q_p) || ehb_f32_prepare(&p, &q) != EHB_OK) return 4;
  reference(0.0f, &y, &yd);
#ifdef EHB_OF
  SENSE();
  if (ehb_f32_observer_prepare(p_o, dtc, &o) != EHB_OK) return 4;
  if (MEASURE_INIT(&q, &o, ym, y, yd, &c) != EHB_OK) return 1;
#else
  if (INIT(&q, x, y, yd, &c) != EHB_OK) return 1;
#endif
  for (k = 0; k < n_steps; ++k) {
    if (k % HARNESS_HOLD == 0) { /* a controller sample; u is held until the next */
      reference((float)k * dt, &y, &yd);
#ifdef EHB_OF
      SENSE();
      if (MEASURE(&q, &o, ym, y, yd, &c, &u) != EHB_OK) return 2;
#else
      if (UPDATE(&q, x, y, yd, dtc, &c, &u) != EHB_OK) return 2;
#endif
    }
    if (plant(x, u, q_p, dt)) return 3;
    if (k % HARNESS_EVERY == 0 || k == n_steps - 1) {
      printf("%ld %08lx", k, bits(u));
      for (i = 0; i < EHB_NX; ++i) printf(" %08lx", bits(x[i]));
      printf("\n");
    }
  }
#ifdef EHB_M4
  timing(&q);
#endif
  return 0;
}
