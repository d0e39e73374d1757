/* Benchmark driver for `make bench`: each strategy's closed_loop_step in a tight C loop,
 * and a whole experiment in one simulate call.  Prints "name median_seconds" lines. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "ehb_simulate.h"

#define REPEATS 15
#define STEPS 1000000L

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

typedef int (*step_fn)(const casadi_real**, casadi_real**, casadi_int*, casadi_real*, int);

/* q = f(p) for one of the *_prepare functions (work arrays big enough for either) */
static void prepare(step_fn f, const double* p, double* q)
{
  const double* arg[1];
  double* res[1];
  casadi_int iw[ehb_controller_prepare_SZ_IW + ehb_plant_prepare_SZ_IW + 1];
  double w[ehb_controller_prepare_SZ_W + ehb_plant_prepare_SZ_W + 1];
  arg[0] = p;
  res[0] = q;
  f(arg, res, iw, w, 0);
}

static double step_loop(step_fn step, const double* q_c, const double* q_p)
{
  double s[EHB_NS] = {0}, s_next[EHB_NS], u, alpha[EHB_NALPHA], y = 0.0, yd = 1.0, dt = 1e-5;
  const double* arg[ehb_ft_closed_loop_step_SZ_ARG];
  double* res[ehb_ft_closed_loop_step_SZ_RES];
  casadi_int iw[1];
  double w[1];
  double t0;
  long k;
  int i;
  arg[0] = s; arg[1] = &y; arg[2] = &yd; arg[3] = q_c; arg[4] = q_p; arg[5] = &dt;
  res[0] = s_next; res[1] = &u; res[2] = alpha;
  t0 = now();
  for (k = 0; k < STEPS; ++k) {
    y = 1e-5 * (double)k;
    step(arg, res, iw, w, 0);
    for (i = 0; i < EHB_NS; ++i) s[i] = s_next[i];
  }
  return (now() - t0) / (double)STEPS;
}

int main(void)
{
  const double p_c[EHB_NPC] = EHB_PC_DEFAULT;
  const double p_p[EHB_NPP] = EHB_PP_DEFAULT;
  double q_c[EHB_NQC], q_p[EHB_NQP];
  const long n = 500000;  /* 5 s at dt = 1e-5 */
  double *y = malloc((size_t)n * sizeof *y), *yd = malloc((size_t)n * sizeof *yd);
  double *s = malloc((size_t)(n + 1) * EHB_NS * sizeof *s), *u = malloc((size_t)n * sizeof *u);
  double s0[EHB_NS] = {0}, times[REPEATS], t0;
  long k;
  int r;
  if (!y || !yd || !s || !u) return 1;
  prepare(ehb_controller_prepare, p_c, q_c);
  prepare(ehb_plant_prepare, p_p, q_p);
  for (k = 0; k < n; ++k) {
    const double t = 1e-5 * (double)k;
    y[k] = t < 1.0 ? t : 1.0;
    yd[k] = t < 1.0 ? 1.0 : 0.0;
  }
  for (r = 0; r < REPEATS; ++r) times[r] = step_loop(ehb_ft_closed_loop_step, q_c, q_p);
  qsort(times, REPEATS, sizeof *times, compare);
  printf("ft_closed_loop_step %.9e\n", times[REPEATS / 2]);
  for (r = 0; r < REPEATS; ++r) times[r] = step_loop(ehb_star_closed_loop_step, q_c, q_p);
  qsort(times, REPEATS, sizeof *times, compare);
  printf("star_closed_loop_step %.9e\n", times[REPEATS / 2]);
  for (r = 0; r < REPEATS; ++r) times[r] = step_loop(ehb_sat_closed_loop_step, q_c, q_p);
  qsort(times, REPEATS, sizeof *times, compare);
  printf("sat_closed_loop_step %.9e\n", times[REPEATS / 2]);
  for (r = 0; r < REPEATS; ++r) {
    t0 = now();
    if (ehb_ft_simulate(s0, y, yd, p_c, p_p, 1e-5, n, 1, s, u, 0) != 0) return 2;
    times[r] = now() - t0;
  }
  qsort(times, REPEATS, sizeof *times, compare);
  printf("ft_simulate_5s %.9e\n", times[REPEATS / 2]);
  free(y); free(yd); free(s); free(u);
  return 0;
}
