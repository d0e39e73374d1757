/* A fuzz of the generated typed C API (ehb_api.h), double and float32.
 *
 *   fuzz_api ITERATIONS SEED
 *
 * Each iteration draws a parameter vector (near the defaults, with fields set to
 * adversarial values: negative, zero, NaN, +-inf, huge, tiny, subnormal, each range's
 * ends and the next value beyond them; or spread over the whole admissible box; or
 * garbage), calls ehb_prepare (sometimes with NULL p or q, or skips it, or zeroes q),
 * then an init and a few updates of a random strategy with random measurements,
 * references, states and dt (finite, zero, negative, subnormal, huge, NaN, inf) and,
 * now and then, NULL pointers.  Against each result it checks the contract in ehb_api.h:
 * never EHB_OK with a parameter out of its range, with an unprepared q, a non-finite
 * input or state or dt <= 0; after EHB_OK u and the state are finite and, for sat,
 * |u| <= u_max; after an error u = 0 and the state is unchanged; the code is the one the
 * contract names.  The ranges come from fuzz_ranges.h, which the harness writes from
 * derivation/model.py PARAMETER_RANGES (not from the generated checks under test).
 *
 * Prints "<precision> <counter> <value>" lines; exits 1 if any check failed.
 * Compile it with the generated sources: cc -std=c99 -I<generated> -I<this folder>
 * -I<folder of fuzz_ranges.h> fuzz_api.c ehb_controller*.c ehb_api*.c -lm.
 */
#ifndef FUZZ_BODY

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <float.h>

#include "ehb_api.h"
#include "fuzz_ranges.h" /* struct fuzz_range RANGES[EHB_NPC]; FUZZ_PACK(p, v) */

static unsigned long long rng_state;

static unsigned long long next_u64(void)
{
  unsigned long long z = (rng_state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

static double uniform(void) /* [0, 1) */
{
  return (double)(next_u64() >> 11) * (1.0 / 9007199254740992.0);
}

static int chance(double p) { return uniform() < p; }
static int below(int n) { return (int)(uniform() * n); }

static double normal(void)
{
  double a = uniform() + 1e-300, b = uniform();
  return sqrt(-2.0 * log(a)) * cos(6.283185307179586 * b);
}

/* v in [lo, hi] (or open ends) of range r, compared in double: the real interval */
static int admitted(double v, const struct fuzz_range* r)
{
  if (isnan(v)) return 0;
  if (r->unlimited && v == INFINITY) return 1;
  if (r->lo_closed ? !(v >= r->lo) : !(v > r->lo)) return 0;
  if (r->hi_closed ? !(v <= r->hi) : !(v < r->hi)) return 0;
  return 1;
}

enum {
  V_OK_PARAM,         /* prepare EHB_OK with a field out of its range */
  V_CODE,             /* an error code other than the contract's */
  V_OK_UNPREPARED,    /* init/update EHB_OK with q not from a successful prepare */
  V_OK_INPUT,         /* init/update EHB_OK with a non-finite input or state */
  V_OK_DT,            /* update EHB_OK with dt <= 0 or not finite */
  V_OK_NONFINITE,     /* EHB_OK with u or the next state not finite */
  V_U_LIMIT,          /* sat EHB_OK with |u| > u_max (or a u_max out of range) */
  V_U_ON_ERROR,       /* an error with u != 0 */
  V_STATE_ON_ERROR,   /* an error that changed the state */
  V_NULL,             /* a NULL argument not answered with EHB_ERR_NULL */
  V_COUNT
};
static const char* const V_NAMES[V_COUNT] = {
  "ok_with_param_out_of_range", "wrong_code", "ok_unprepared", "ok_nonfinite_input",
  "ok_bad_dt", "ok_nonfinite_output", "ok_u_beyond_u_max", "u_nonzero_on_error",
  "state_changed_on_error", "null_not_refused"};

typedef struct {
  long calls, ok, prepare_calls, prepare_ok, prepare_param, prepare_nonfinite,
      prepare_overflow, init_calls, init_ok, update_calls, update_ok, update_sat_ok,
      update_sat_at_limit, null_calls, unprepared_refused, dt_refused;
  long violations[V_COUNT];
  long param_ok[EHB_NPC]; /* EHB_OK from prepare with this field out of range */
  long first_reported;
} counters;

static void violation(counters* n, int kind, const char* precision, const char* what)
{
  n->violations[kind]++;
  if (n->first_reported++ < 5) {
    fprintf(stderr, "%s: %s: %s\n", precision, V_NAMES[kind], what);
  }
}

static void report(const char* precision, const counters* n)
{
  long total = 0;
  int i;
  printf("%s calls %ld\n%s ok %ld\n", precision, n->calls, precision, n->ok);
  printf("%s prepare_calls %ld\n%s prepare_ok %ld\n", precision, n->prepare_calls, precision,
         n->prepare_ok);
  printf("%s prepare_refused_param %ld\n%s prepare_refused_nan %ld\n", precision,
         n->prepare_param, precision, n->prepare_nonfinite);
  printf("%s prepare_refused_overflow %ld\n", precision, n->prepare_overflow);
  printf("%s init_calls %ld\n%s init_ok %ld\n", precision, n->init_calls, precision,
         n->init_ok);
  printf("%s update_calls %ld\n%s update_ok %ld\n", precision, n->update_calls, precision,
         n->update_ok);
  printf("%s update_sat_ok %ld\n%s update_sat_at_limit %ld\n", precision, n->update_sat_ok,
         precision, n->update_sat_at_limit);
  printf("%s null_calls %ld\n%s unprepared_refused %ld\n%s dt_refused %ld\n", precision,
         n->null_calls, precision, n->unprepared_refused, precision, n->dt_refused);
  for (i = 0; i < V_COUNT; ++i) {
    printf("%s %s %ld\n", precision, V_NAMES[i], n->violations[i]);
    total += n->violations[i];
  }
  for (i = 0; i < EHB_NPC; ++i) {
    if (n->param_ok[i]) printf("%s ok_with_param_out_of_range.%s %ld\n", precision,
                               RANGES[i].name, n->param_ok[i]);
  }
  printf("%s violations %ld\n", precision, total);
}

/* ------------------------------------------------------------------ double */
#define FUZZ_BODY
#define REAL double
#define REAL_MAX DBL_MAX
#define REAL_MIN DBL_MIN
#define NEXT nextafter
#define API(name) ehb_##name
#define FUZZ(name) name##_double
#define PRECISION "double"
#include "fuzz_api.c"
#undef REAL
#undef REAL_MAX
#undef REAL_MIN
#undef NEXT
#undef API
#undef FUZZ
#undef PRECISION

/* ------------------------------------------------------------------ float */
#define REAL float
#define REAL_MAX FLT_MAX
#define REAL_MIN FLT_MIN
#define NEXT nextafterf
#define API(name) ehb_f32_##name
#define FUZZ(name) name##_float
#define PRECISION "float32"
#include "fuzz_api.c"

int main(int argc, char** argv)
{
  long iterations = argc > 1 ? atol(argv[1]) : 10000;
  unsigned long long seed = argc > 2 ? strtoull(argv[2], 0, 10) : 1;
  counters nd, nf;
  long bad;
  int i;
  memset(&nd, 0, sizeof nd);
  memset(&nf, 0, sizeof nf);
  rng_state = seed;
  fuzz_double(iterations, &nd);
  rng_state = seed ^ 0x5555555555555555ULL;
  fuzz_float(iterations, &nf);
  report("double", &nd);
  report("float32", &nf);
  for (bad = 0, i = 0; i < V_COUNT; ++i) bad += nd.violations[i] + nf.violations[i];
  return bad ? 1 : 0;
}

#else /* FUZZ_BODY: one precision, REAL and API(name) defined by the includer */

/* a value the table's end `end` takes in REAL, moved to lie inside (step > 0: above it) */
static REAL FUZZ(inside)(double end, int step, int closed)
{
  REAL v = (REAL)end;
  if (step > 0 ? (double)v < end || (!closed && (double)v == end)
               : (double)v > end || (!closed && (double)v == end)) {
    v = NEXT(v, step > 0 ? (REAL)INFINITY : (REAL)-INFINITY);
  }
  return v;
}

/* an adversarial value for field i */
static REAL FUZZ(special)(int i, REAL def)
{
  const struct fuzz_range* r = &RANGES[i];
  REAL lo = FUZZ(inside)(r->lo, 1, r->lo_closed), hi = FUZZ(inside)(r->hi, -1, r->hi_closed);
  switch (below(24)) {
    case 0: return 0;
    case 1: return (REAL)-0.0;
    case 2: return -1;
    case 3: return -5;
    case 4: return -def;
    case 5: return (REAL)NAN;
    case 6: return (REAL)INFINITY;
    case 7: return (REAL)-INFINITY;
    case 8: return REAL_MAX;
    case 9: return -REAL_MAX;
    case 10: return REAL_MIN;
    case 11: return NEXT((REAL)0, (REAL)1); /* the least subnormal */
    case 12: return (REAL)1e-30;
    case 13: return (REAL)1e30;
    case 14: return lo;                             /* at the lower end, inside */
    case 15: return NEXT(lo, (REAL)-INFINITY);      /* just beyond it */
    case 16: return hi;
    case 17: return NEXT(hi, (REAL)INFINITY);
    case 18: return (REAL)r->lo;                    /* the end as REAL rounds it */
    case 19: return (REAL)r->hi;
    case 20: return -lo;
    case 21: return (REAL)(r->hi * 10 < REAL_MAX ? r->hi * 10 : REAL_MAX);
    case 22: return (REAL)(r->lo / 10);
    default: return (REAL)(def * 1e6);
  }
}

/* log-uniform inside field i's range */
static REAL FUZZ(anywhere)(int i)
{
  const struct fuzz_range* r = &RANGES[i];
  double lo = log(r->lo), hi = log(r->hi);
  REAL v = (REAL)exp(lo + (hi - lo) * uniform());
  if (!admitted((double)v, r)) v = FUZZ(inside)(r->lo, 1, r->lo_closed);
  return v;
}

static REAL FUZZ(garbage)(void)
{
  const double top = log10((double)REAL_MAX);
  double e = -45.0 + (top + 45.0) * uniform();
  REAL v = (REAL)(pow(10.0, e < top ? e : top - 0.01));
  if (chance(0.1)) v = FUZZ(special)(below(EHB_NPC), 1);
  return chance(0.5) ? -v : v;
}

static REAL FUZZ(input)(double scale)
{
  switch (chance(0.06) ? below(7) : 7) {
    case 0: return (REAL)NAN;
    case 1: return (REAL)INFINITY;
    case 2: return (REAL)-INFINITY;
    case 3: return REAL_MAX;
    case 4: return -REAL_MAX;
    case 5: return NEXT((REAL)0, (REAL)1);
    case 6: return 0;
    default: return (REAL)(normal() * scale);
  }
}

static REAL FUZZ(dt)(void)
{
  if (chance(0.7)) return (REAL)pow(10.0, -7.0 + 5.0 * uniform());
  switch (below(11)) {
    case 0: return 0;
    case 1: return (REAL)-0.0;
    case 2: return (REAL)-1e-5;
    case 3: return (REAL)NAN;
    case 4: return (REAL)INFINITY;
    case 5: return (REAL)-INFINITY;
    case 6: return REAL_MIN;
    case 7: return NEXT((REAL)0, (REAL)1);
    case 8: return (REAL)1e3;
    case 9: return REAL_MAX;
    default: return -REAL_MAX;
  }
}

static int FUZZ(finite_state)(const API(state)* c)
{
  REAL v[EHB_NC];
  int i;
  memcpy(v, c, sizeof v);
  for (i = 0; i < EHB_NC; ++i) {
    if (!isfinite(v[i])) return 0;
  }
  return 1;
}

typedef int (*FUZZ(init_fn))(const API(prepared)*, const REAL*, REAL, REAL, API(state)*);
typedef int (*FUZZ(update_fn))(const API(prepared)*, const REAL*, REAL, REAL, REAL,
                               API(state)*, REAL*);

static void FUZZ(fuzz)(long iterations, counters* n)
{
  static const REAL defaults[EHB_NPC] = EHB_PC_DEFAULT;
  const FUZZ(init_fn) inits[3] = {API(ft_init), API(star_init), API(sat_init)};
  const FUZZ(update_fn) updates[3] = {API(ft_update), API(star_update), API(sat_update)};
  API(params) p;
  API(prepared) q;
  API(state) c, before;
  REAL v[EHB_NPC], x[EHB_NX], u, y_r, yd_r, dt = 0;
  int prepared = 0;   /* the last prepare on q returned EHB_OK */
  double q_u_max = 0; /* p.u_max of that prepare */
  long it;
  char what[200];
  memset(&q, 0, sizeof q);
  memset(&c, 0, sizeof c);
  /* the model's own parameters (u_max = INFINITY in the paper's preset) are accepted */
  FUZZ_PACK(p, defaults);
  n->calls++;
  n->prepare_calls++;
  if (API(prepare)(&p, &q) != EHB_OK) {
    violation(n, V_CODE, PRECISION, "EHB_PARAMS_DEFAULT refused");
  } else {
    n->ok++;
    n->prepare_ok++;
  }
  memset(&q, 0, sizeof q);
  for (it = 0; it < iterations; ++it) {
    int mode = below(100), i, k, rc, strategy = below(3), steps = 1 + below(6);
    int first_nan = -1, first_out = -1, null_p = 0, null_q = 0, skip = 0;
    /* ---- the parameters */
    for (i = 0; i < EHB_NPC; ++i) {
      v[i] = defaults[i];
      if (mode < 72) v[i] = (REAL)(defaults[i] * pow(10.0, uniform() * 2 - 1));
    }
    if (mode < 72 && chance(0.7)) v[EHB_PC_U_MAX] = (REAL)pow(10.0, -2.0 + 5.0 * uniform());
    if (mode < 40) {
      /* near the defaults, all in range */
    } else if (mode < 65) {
      int changes = 1 + below(3);
      for (k = 0; k < changes; ++k) {
        i = below(EHB_NPC);
        v[i] = FUZZ(special)(i, defaults[i]);
      }
    } else if (mode < 72) {
      for (i = 0; i < EHB_NPC; ++i) v[i] = FUZZ(anywhere)(i);
    } else if (mode < 80) {
      for (i = 0; i < EHB_NPC; ++i) v[i] = FUZZ(garbage)();
    } else if (mode < 88) {
      null_p = chance(0.5);
      null_q = !null_p;
    } else if (mode < 94) {
      skip = 1; /* keep q as the last prepare left it */
    } else {
      skip = 1;
      memset(&q, 0, sizeof q); /* never prepared */
      prepared = 0;
    }
    FUZZ_PACK(p, v);
    for (i = 0; i < EHB_NPC; ++i) {
      if (first_nan < 0 && isnan(v[i])) first_nan = i;
      if (first_out < 0 && !admitted((double)v[i], &RANGES[i])) first_out = i;
    }
    if (!skip) {
      n->calls++;
      n->prepare_calls++;
      rc = API(prepare)(null_p ? 0 : &p, null_q ? 0 : &q);
      if (null_p || null_q) {
        n->null_calls++;
        if (rc != EHB_ERR_NULL) violation(n, V_NULL, PRECISION, "prepare with NULL");
        if (null_p) prepared = 0; /* the contract: q is left invalid */
        if (null_p && q.valid == EHB_PREPARED_VALID) {
          violation(n, V_CODE, PRECISION, "prepare(NULL, q) left q valid");
        }
      } else {
        prepared = rc == EHB_OK;
        if (rc == EHB_OK) {
          q_u_max = (double)p.u_max;
          n->ok++;
          n->prepare_ok++;
          if (first_out >= 0) {
            n->param_ok[first_out]++;
            snprintf(what, sizeof what, "prepare EHB_OK with %s = %.9g", RANGES[first_out].name,
                     (double)v[first_out]);
            violation(n, V_OK_PARAM, PRECISION, what);
          }
          if (q.valid != EHB_PREPARED_VALID || q.param != -1) {
            violation(n, V_CODE, PRECISION, "EHB_OK without a valid q");
          }
        } else {
          if (q.valid == EHB_PREPARED_VALID) {
            violation(n, V_CODE, PRECISION, "refused prepare left q valid");
          }
          if (first_nan >= 0) {
            n->prepare_nonfinite++;
            if (rc != EHB_ERR_NONFINITE || q.param != first_nan) {
              violation(n, V_CODE, PRECISION, "NaN parameter: not EHB_ERR_NONFINITE");
            }
          } else if (first_out >= 0) {
            n->prepare_param++;
            if (rc != EHB_ERR_PARAM(first_out) || q.param != first_out ||
                !ehb_param_name(rc) || strcmp(ehb_param_name(rc), RANGES[first_out].name) ||
                strstr(ehb_strerror(rc), RANGES[first_out].name) == 0) {
              snprintf(what, sizeof what, "%s out of range: code %d", RANGES[first_out].name,
                       rc);
              violation(n, V_CODE, PRECISION, what);
            }
          } else {
            n->prepare_overflow++; /* in range, derived values overflow REAL */
            if (rc != EHB_ERR_NONFINITE || q.param != -1) {
              snprintf(what, sizeof what, "in-range parameters refused with code %d", rc);
              violation(n, V_CODE, PRECISION, what);
            }
          }
          if (ehb_strerror(rc) == 0 || ehb_param_name(EHB_OK) != 0) {
            violation(n, V_CODE, PRECISION, "ehb_strerror/ehb_param_name");
          }
        }
      }
    }
    /* ---- init and updates */
    {
      const double scale = pow(10.0, -3.0 + 6.0 * uniform());
      for (k = 0; k <= steps; ++k) {
        int null_x = chance(0.03), null_c = chance(0.03), null_u = chance(0.03),
            null_qq = chance(0.02), bad_input = 0, bad_state = 0, expect;
        REAL* up = null_u ? 0 : &u;
        for (i = 0; i < EHB_NX; ++i) {
          x[i] = FUZZ(input)(scale);
          if (!isfinite(x[i])) bad_input = 1;
        }
        y_r = FUZZ(input)(scale);
        yd_r = FUZZ(input)(scale);
        if (!isfinite(y_r) || !isfinite(yd_r)) bad_input = 1;
        if (k > 0 && chance(0.03)) { /* a corrupted state */
          REAL s[EHB_NC];
          memcpy(s, &c, sizeof s);
          s[below(EHB_NC)] = chance(0.5) ? (REAL)NAN : (REAL)INFINITY;
          memcpy(&c, s, sizeof s);
        }
        bad_state = !FUZZ(finite_state)(&c);
        before = c;
        u = (REAL)12345;
        n->calls++;
        if (k == 0) {
          n->init_calls++;
          null_u = 0;
          rc = inits[strategy](null_qq ? 0 : &q, null_x ? 0 : x, y_r, yd_r, null_c ? 0 : &c);
          expect = (null_qq || null_x || null_c) ? EHB_ERR_NULL
                   : !prepared                   ? EHB_ERR_UNPREPARED
                   : bad_input                   ? EHB_ERR_NONFINITE
                                                 : -1;
        } else {
          dt = FUZZ(dt)();
          n->update_calls++;
          rc = updates[strategy](null_qq ? 0 : &q, null_x ? 0 : x, y_r, yd_r, dt,
                                 null_c ? 0 : &c, up);
          expect = (null_u || null_qq || null_x || null_c) ? EHB_ERR_NULL
                   : !prepared                             ? EHB_ERR_UNPREPARED
                   : bad_input || !isfinite(dt)            ? EHB_ERR_NONFINITE
                   : !(dt > 0)                             ? EHB_ERR_DT
                   : bad_state                             ? EHB_ERR_NONFINITE
                                                           : -1;
        }
        if (null_qq || null_x || null_c || null_u) n->null_calls++;
        if (expect == EHB_ERR_UNPREPARED && rc == EHB_ERR_UNPREPARED) n->unprepared_refused++;
        if (expect == EHB_ERR_DT && rc == EHB_ERR_DT) n->dt_refused++;
        if (rc == EHB_OK) {
          n->ok++;
          if (k == 0) n->init_ok++; else n->update_ok++;
          if (expect == EHB_ERR_NULL) violation(n, V_NULL, PRECISION, "EHB_OK with NULL");
          if (expect == EHB_ERR_UNPREPARED) {
            violation(n, V_OK_UNPREPARED, PRECISION, "EHB_OK with an unprepared q");
          }
          if (expect == EHB_ERR_NONFINITE) {
            violation(n, V_OK_INPUT, PRECISION, "EHB_OK with a non-finite input");
          }
          if (k > 0 && !(isfinite(dt) && dt > 0)) {
            snprintf(what, sizeof what, "update EHB_OK with dt = %g", (double)dt);
            violation(n, V_OK_DT, PRECISION, what);
          }
          if (!FUZZ(finite_state)(&c) || (k > 0 && !isfinite(u))) {
            violation(n, V_OK_NONFINITE, PRECISION, "EHB_OK with a non-finite output");
          }
          if (k > 0 && strategy == 2) {
            const double limit = q_u_max;
            n->update_sat_ok++;
            if (!admitted(limit, &RANGES[EHB_PC_U_MAX]) || !(fabs((double)u) <= limit)) {
              snprintf(what, sizeof what, "sat u = %.9g with u_max = %.9g", (double)u, limit);
              violation(n, V_U_LIMIT, PRECISION, what);
            }
            if (fabs((double)u) == limit) n->update_sat_at_limit++;
          }
        } else {
          if (expect >= 0 && rc != expect) {
            snprintf(what, sizeof what, "%s: code %d, expected %d", k ? "update" : "init", rc,
                     expect);
            violation(n, expect == EHB_ERR_NULL ? V_NULL : V_CODE, PRECISION, what);
          }
          if (expect < 0 && rc != EHB_ERR_NONFINITE && rc != EHB_ERR_INTERNAL) {
            snprintf(what, sizeof what, "%s: code %d on good inputs", k ? "update" : "init", rc);
            violation(n, V_CODE, PRECISION, what);
          }
          if (k > 0 && !null_u && u != 0) {
            snprintf(what, sizeof what, "code %d with u = %g", rc, (double)u);
            violation(n, V_U_ON_ERROR, PRECISION, what);
          }
          if (memcmp(&before, &c, sizeof c) != 0) {
            violation(n, V_STATE_ON_ERROR, PRECISION, "an error changed the state");
          }
        }
      }
    }
  }
}

#endif /* FUZZ_BODY */
