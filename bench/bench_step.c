/* Benchmark driver for `make bench`: each strategy's closed_loop_step in a tight C loop,
 * the same steps as generated before issue 16 (base_*, the previous code's C with its own
 * default parameters), the finite-time step generated today with r a runtime parameter
 * (rt_*: exp(r log|x|) where the preset's r = 1/2 is one sqrt), and a whole experiment in
 * one simulate call.  bench.py writes the variants and variants.h (their BASE_*, RT_*
 * sizes and defaults) beside this file.  The variants alternate within each repeat, so
 * every ratio comes from one run.  Prints "name median" lines. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "base_controller.h"
#include "ehb_simulate.h"
#include "rt_controller.h"
#include "variants.h"

#define REPEATS 11
#define STEPS 1000000L
#define LANES 4 /* independent states stepped in turn */

static double now(void)
{
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int compare(const void* a, const void* b)
{
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static double median(double* v)
{
  qsort(v, REPEATS, sizeof *v, compare);
  return v[REPEATS / 2];
}

typedef int (*step_fn)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int);

/* q = f(p) for one of the *_prepare functions (work arrays big enough for either) */
#ifdef BASE_PREPARED /* a baseline whose step takes the derived parameters q, as today's */
#define BASE_PREP_IW (base_controller_prepare_SZ_IW + base_plant_prepare_SZ_IW)
#define BASE_PREP_W (base_controller_prepare_SZ_W + base_plant_prepare_SZ_W)
#else /* a baseline from before the prepare functions: its step takes p itself */
#define BASE_PREP_IW 0
#define BASE_PREP_W 0
#endif

static void prepare(step_fn f, const double* p, double* q)
{
  const double* arg[1];
  double* res[1];
  casadi_int iw[ehb_controller_prepare_SZ_IW + ehb_plant_prepare_SZ_IW
                + rt_controller_prepare_SZ_IW + BASE_PREP_IW + 1];
  double w[ehb_controller_prepare_SZ_W + ehb_plant_prepare_SZ_W + rt_controller_prepare_SZ_W
           + BASE_PREP_W + 1];
  arg[0] = p;
  res[0] = q;
  f(arg, res, iw, w, 0);
}

/* seconds per step, each step starting from the last one's state (the copy back is a
 * fixed-length loop of scalar moves: a memcpy here would read the step's scalar stores
 * with wide loads, which the core cannot forward, and lengthen the chain by 40 ns) */
static double chained(step_fn step, const double* p_c, const double* p_p)
{
  double s[EHB_NS] = {0}, s_next[EHB_NS], u, alpha[EHB_NALPHA], y = 0.0, yd = 1.0, dt = 1e-5;
  const double* arg[8];
  double* res[3];
  casadi_int iw[1];
  double w[1], t0;
  long k;
  int i;
  arg[0] = s; arg[1] = &y; arg[2] = &yd; arg[3] = p_c; arg[4] = p_p; arg[5] = &dt;
  res[0] = s_next; res[1] = &u; res[2] = alpha;
  t0 = now();
  for (k = 0; k < STEPS; ++k) {
    y = 1e-5 * (double)k;
    step(arg, res, iw, w, 0);
    for (i = 0; i < EHB_NS; ++i) s[i] = s_next[i];
  }
  return (now() - t0) / (double)STEPS;
}

/* seconds per step of one of LANES independent states stepped in turn */
static double lanes(step_fn step, const double* p_c, const double* p_p)
{
  double s[LANES][EHB_NS] = {{0}}, s_next[LANES][EHB_NS], u[LANES], alpha[LANES][EHB_NALPHA];
  double y = 0.0, yd = 1.0, dt = 1e-5, t0;
  const double* arg[LANES][8];
  double* res[LANES][3];
  casadi_int iw[1];
  double w[1];
  long k;
  int i, j;
  for (j = 0; j < LANES; ++j) {
    s[j][0] = 1e-3 * j;
    arg[j][0] = s[j]; arg[j][1] = &y; arg[j][2] = &yd; arg[j][3] = p_c; arg[j][4] = p_p;
    arg[j][5] = &dt;
    res[j][0] = s_next[j]; res[j][1] = &u[j]; res[j][2] = alpha[j];
  }
  t0 = now();
  for (k = 0; k < STEPS / LANES; ++k) {
    y = 1e-5 * (double)k;
    for (j = 0; j < LANES; ++j) {
      step(arg[j], res[j], iw, w, 0);
      for (i = 0; i < EHB_NS; ++i) s[j][i] = s_next[j][i];
    }
  }
  return (now() - t0) / (double)(STEPS / LANES * LANES);
}

/* the clock: a chain of dependent integer multiplies, three cycles each on x86-64 cores
 * since the Pentium Pro (a chain of adds of an immediate runs faster than one a cycle on
 * cores that fold them at renaming) */
static double clock_hz(void)
{
#if defined(__x86_64__)
  long x = 1, k;
  const long n = 1000000, three = 3;
  double t0 = now();
  for (k = 0; k < n; ++k) __asm__ volatile(".rept 100\n imul %1, %0\n .endr" : "+r"(x) : "r"(three));
  return 300.0 * (double)n / (now() - t0);
#else
  return 0.0;
#endif
}

int main(void)
{
  const double p_c[EHB_NPC] = EHB_PC_DEFAULT;
  const double p_p[EHB_NPP] = EHB_PP_DEFAULT;
  const double base_pc[BASE_NPC] = BASE_PC_DEFAULT, base_pp[] = BASE_PP_DEFAULT;
  const double rt_pc[RT_NPC] = RT_PC_DEFAULT;
  double q_c[EHB_NQC], q_p[EHB_NQP], rt_qc[RT_NQC];
  const long n = 500000;  /* 5 s at dt = 1e-5 */
  double *y = malloc((size_t)n * sizeof *y), *yd = malloc((size_t)n * sizeof *yd);
  double *s = malloc((size_t)(n + 1) * EHB_NS * sizeof *s), *u = malloc((size_t)n * sizeof *u);
  double s0[EHB_NS] = {0}, t[13][REPEATS], t0;
  long k;
  int r;
  if (!y || !yd || !s || !u) return 1;
  prepare(ehb_controller_prepare, p_c, q_c);
  prepare(ehb_plant_prepare, p_p, q_p);
  prepare(rt_controller_prepare, rt_pc, rt_qc);
#ifdef BASE_PREPARED
  double base_qc[BASE_NQC], base_qp[BASE_NQP];
  prepare(base_controller_prepare, base_pc, base_qc);
  prepare(base_plant_prepare, base_pp, base_qp);
#define BASE_C base_qc
#define BASE_P base_qp
#else
#define BASE_C base_pc
#define BASE_P base_pp
#endif
  for (k = 0; k < n; ++k) {
    const double tk = 1e-5 * (double)k;
    y[k] = tk < 1.0 ? tk : 1.0;
    yd[k] = tk < 1.0 ? 1.0 : 0.0;
  }
  for (r = 0; r < REPEATS; ++r) {
    t[0][r] = chained(ehb_ft_closed_loop_step, q_c, q_p);
    t[1][r] = chained(base_ft_closed_loop_step, BASE_C, BASE_P);
    t[2][r] = chained(ehb_star_closed_loop_step, q_c, q_p);
    t[3][r] = chained(base_star_closed_loop_step, BASE_C, BASE_P);
    t[4][r] = chained(ehb_sat_closed_loop_step, q_c, q_p);
    t[5][r] = chained(rt_ft_closed_loop_step, rt_qc, q_p);
    t[6][r] = lanes(ehb_ft_closed_loop_step, q_c, q_p);
    t0 = now();
    if (ehb_ft_simulate(s0, y, yd, p_c, p_p, 1e-5, n, 1, s, u, 0) != 0) return 2;
    t[7][r] = now() - t0;
    t[8][r] = t[0][r] / t[1][r];
    t[9][r] = t[2][r] / t[3][r];
    t[10][r] = t[4][r] / t[0][r];
    t[11][r] = clock_hz();
    t[12][r] = t[5][r] / t[1][r];
  }
  printf("ft_closed_loop_step %.9e\n", median(t[0]));
  printf("base_ft_closed_loop_step %.9e\n", median(t[1]));
  printf("star_closed_loop_step %.9e\n", median(t[2]));
  printf("base_star_closed_loop_step %.9e\n", median(t[3]));
  printf("sat_closed_loop_step %.9e\n", median(t[4]));
  printf("rt_ft_closed_loop_step %.9e\n", median(t[5]));
  printf("ft_closed_loop_step_lanes %.9e\n", median(t[6]));
  printf("ft_simulate_5s %.9e\n", median(t[7]));
  printf("ft_over_base %.9e\n", median(t[8]));
  printf("star_over_base %.9e\n", median(t[9]));
  printf("sat_over_ft %.9e\n", median(t[10]));
  printf("clock_hz %.9e\n", median(t[11]));
  printf("rt_over_base %.9e\n", median(t[12]));
  free(y); free(yd); free(s); free(u);
  return 0;
}
