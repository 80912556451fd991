/* The flow-rate estimator on synthetic exit times of known rate: value and honest error bars. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <gsl/gsl_cdf.h>

#include "siloflow/flow_rate.h"

#define assert_close(a, b, tol)                                                                    \
    do {                                                                                           \
        const double a_ = (a), b_ = (b), t_ = (tol);                                               \
        if (!(fabs(a_ - b_) <= t_)) {                                                              \
            print_error("%s = %.17g, %s = %.17g, differ by %.3g > %.3g\n", #a, a_, #b, b_,         \
                        fabs(a_ - b_), t_);                                                        \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

#define N 2000
#define RHO 0.01
#define D 1.0
#define G 9.81
static const double grain_mass = RHO * M_PI / 4.0;

static uint64_t next_u64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
static double uniform(uint64_t *s)
{
    return ((double)(next_u64(s) >> 11) + 0.5) * 0x1.0p-53;
}
static double exponential(uint64_t *s, double rate)
{
    return -log(uniform(s)) / rate;
}

static void fill(sf_exit_event *e, int n, const double *t)
{
    for (int i = 0; i < n; ++i)
        e[i] = (sf_exit_event){.grain = i, .t = t[i], .mass = grain_mass};
}

/* Poisson exits at `rate`: independent exponential gaps. */
static void poisson(uint64_t *s, double rate, sf_exit_event *e)
{
    double t[N], now = 0.0;
    for (int i = 0; i < N; ++i) {
        now += exponential(s, rate);
        t[i] = now;
    }
    fill(e, N, t);
}

/* Clustered exits: clusters start after exponential pauses; each holds 1 + geometric(mean 4)
 * grains leaving 1 ms apart. Long-run rate = mean size / (mean pause + mean cluster length)
 * = 5 / (1 / cluster_rate + 4 ms). */
static void clustered(uint64_t *s, double cluster_rate, sf_exit_event *e)
{
    double t[N], now = 0.0;
    int i = 0;
    while (i < N) {
        now += exponential(s, cluster_rate);
        int size = 1;
        while (uniform(s) < 0.8)
            ++size;
        for (int k = 0; k < size && i < N; ++k)
            t[i++] = now + 1e-3 * k;
        now += 1e-3 * (size - 1);
    }
    fill(e, N, t);
}

static void test_regular_exits(void **state)
{
    (void)state;
    sf_exit_event e[N];
    double t[N];
    for (int i = 0; i < N; ++i)
        t[i] = 0.3 + 0.0125 * i; /* 80 grains/s after a delay */
    fill(e, N, t);
    const sf_flow_def def = sf_default_flow_def();
    sf_flow_rate f;
    char msg[256];
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, &def, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_OK);
    assert_int_equal(f.rank_start, 200);
    assert_int_equal(f.rank_end, 1400);
    assert_int_equal(f.exits_in_window, 1200);
    assert_close(f.t0, t[199], 0.0);
    assert_close(f.t1, t[1399], 0.0);
    assert_close(f.particle_rate, 80.0, 1e-9);
    assert_true(f.particle_rate_se < 1e-9);
    assert_close(f.mass_rate, 80.0 * grain_mass, 1e-9);
    assert_close(f.mass_in_window, 1200 * grain_mass, 1e-12);
    assert_close(f.mass_rate_dimensionless, 80.0 * grain_mass / (RHO * sqrt(G) * pow(D, 1.5)),
                 1e-9);
}

static void test_custom_window(void **state)
{
    (void)state;
    sf_exit_event e[N];
    double t[N];
    /* 40 grains/s until exit 1000, then 100 grains/s: a window on each part sees its rate */
    double now = 0.0;
    for (int i = 0; i < N; ++i) {
        now += i < 1000 ? 1.0 / 40.0 : 1.0 / 100.0;
        t[i] = now;
    }
    fill(e, N, t);
    sf_flow_rate f;
    sf_flow_def def = {.window_start = 0.1, .window_end = 0.5, .batches = 8};
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, &def, &f, NULL, 0), SF_OK);
    assert_close(f.particle_rate, 40.0, 1e-9);
    def = (sf_flow_def){.window_start = 0.5, .window_end = 0.9, .batches = 8};
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, &def, &f, NULL, 0), SF_OK);
    assert_close(f.particle_rate, 100.0, 1e-9);
    assert_int_equal(f.batches, 8);
}

static void test_poisson_single(void **state)
{
    (void)state;
    uint64_t s = 1;
    sf_exit_event e[N];
    poisson(&s, 80.0, e);
    sf_flow_rate f;
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, NULL, &f, NULL, 0), SF_OK);
    assert_int_equal(f.status, SF_FLOW_OK);
    /* for independent exits the error estimates rate / sqrt(exits); with B batches the estimate
     * scatters as sqrt(chi2_{B-1} / (B-1)): within 0.25..2 with > 99 % probability for B = 5 */
    const double poisson_se = 80.0 / sqrt(1200.0);
    assert_true(f.particle_rate_se > 0.25 * poisson_se && f.particle_rate_se < 2.0 * poisson_se);
    assert_true(fabs(f.particle_rate - 80.0) < 4.0 * f.particle_rate_se);
    assert_close(f.mass_rate_se, f.particle_rate_se * grain_mass, 1e-12);
}

/* Fraction of realisations whose 1-standard-error interval holds the true rate. */
static double coverage(int kind, int reps, double *naive)
{
    uint64_t s = 99;
    sf_exit_event *e = malloc(N * sizeof *e);
    int hit = 0, hit_naive = 0;
    for (int r = 0; r < reps; ++r) {
        double truth;
        if (kind == 0) {
            truth = 80.0;
            poisson(&s, truth, e);
        } else {
            truth = 5.0 / (1.0 / 16.0 + 4e-3);
            clustered(&s, 16.0, e);
        }
        sf_flow_rate f;
        if (sf_flow_rate_measure(e, N, N, RHO, D, G, NULL, &f, NULL, 0) != SF_OK ||
            f.status != SF_FLOW_OK)
            fail();
        hit += fabs(f.particle_rate - truth) < f.particle_rate_se;
        hit_naive += fabs(f.particle_rate - truth) < f.particle_rate / sqrt(f.exits_in_window);
    }
    free(e);
    *naive = (double)hit_naive / reps;
    return (double)hit / reps;
}

static void test_error_bars_are_honest(void **state)
{
    (void)state;
    /* The 1-se interval should cover with probability P(|t_{B-1}| < 1) (0.63 for 5 batches);
     * the binomial sd over 1000 realisations is 0.015, allow 3 of them. */
    const int dof = sf_default_flow_def().batches - 1;
    const double expect = 2.0 * gsl_cdf_tdist_P(1.0, dof) - 1.0;
    double naive;
    const double c = coverage(0, 1000, &naive);
    if (!(fabs(c - expect) < 0.045)) {
        print_error("Poisson exits: coverage %.3f\n", c);
        fail();
    }
    /* Clustered exits: a Poisson error would cover far too rarely; batches must not. */
    const double cc = coverage(1, 1000, &naive);
    print_message("coverage of the 1-se interval: Poisson %.3f, clustered %.3f, expected %.3f "
                  "(Poisson-error coverage on clustered exits %.3f)\n",
                  c, cc, expect, naive);
    if (!(fabs(cc - expect) < 0.045) || !(naive < 0.45)) {
        print_error("clustered exits: coverage %.3f, Poisson-error coverage %.3f\n", cc, naive);
        fail();
    }
}

static void test_too_few_exits(void **state)
{
    (void)state;
    sf_exit_event e[N];
    double t[N];
    for (int i = 0; i < N; ++i)
        t[i] = 0.01 * i;
    fill(e, N, t);
    sf_flow_rate f;
    char msg[256] = "";
    /* A run that clogged after 1000 of 2000 grains never reaches exit 1400: the rate is that of
     * exits 200 to 1000, one every 0.01 s, and the window says so. */
    assert_int_equal(sf_flow_rate_measure(e, 1000, N, RHO, D, G, NULL, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_PARTIAL);
    assert_string_equal(sf_flow_status_name(f.status), "partial");
    assert_int_equal(f.exits_needed, 1400);
    assert_int_equal(f.rank_start, 200);
    assert_int_equal(f.rank_end, 1000);
    assert_int_equal(f.exits_in_window, 800);
    assert_true(f.t0 == t[199] && f.t1 == t[999]);
    assert_true(fabs(f.particle_rate - 800.0 / (t[999] - t[199])) < 1e-9 * f.particle_rate);
    assert_true(fabs(f.mass_rate - 800.0 * grain_mass / (t[999] - t[199])) < 1e-9 * f.mass_rate);
    assert_non_null(strstr(msg, "1000"));
    /* After 205 grains the window holds 5 exits, fewer than 2 per batch: not measured, and the
     * window claims only the 5 exits that happened. */
    assert_int_equal(sf_flow_rate_measure(e, 205, N, RHO, D, G, NULL, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_NOT_MEASURED);
    assert_string_equal(sf_flow_status_name(f.status), "not_measured");
    assert_true(isnan(f.mass_rate) && isnan(f.particle_rate) && isnan(f.t1));
    assert_int_equal(f.exits_in_window, 5);
    assert_non_null(strstr(msg, "1400"));
    /* Before the window starts: no exit in it. */
    assert_int_equal(sf_flow_rate_measure(e, 150, N, RHO, D, G, NULL, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_NOT_MEASURED);
    assert_int_equal(f.exits_in_window, 0);
    /* 15 grains: the window (exits 2 to 10) holds 8 exits, fewer than 2 per batch */
    assert_int_equal(sf_flow_rate_measure(e, 15, 15, RHO, D, G, NULL, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_NOT_MEASURED);
    assert_int_equal(sf_flow_rate_measure(NULL, 0, N, RHO, D, G, NULL, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_NOT_MEASURED);
    /* Names read back, and the name of earlier files. */
    sf_flow_status st;
    assert_int_equal(sf_flow_status_parse("partial", &st), SF_OK);
    assert_int_equal(st, SF_FLOW_PARTIAL);
    assert_int_equal(sf_flow_status_parse("too_few_exits", &st), SF_OK);
    assert_int_equal(st, SF_FLOW_NOT_MEASURED);
    assert_int_equal(sf_flow_status_parse("bogus", &st), SF_ERR_INVALID);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    sf_exit_event e[N];
    double t[N];
    for (int i = 0; i < N; ++i)
        t[i] = 0.01 * i;
    fill(e, N, t);
    sf_flow_rate f;
    char msg[256];
    sf_flow_def def = {.window_start = 0.7, .window_end = 0.1, .batches = 10};
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, &def, &f, msg, sizeof msg),
                     SF_ERR_INVALID);
    def = (sf_flow_def){.window_start = 0.1, .window_end = 1.5, .batches = 10};
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, &def, &f, msg, sizeof msg),
                     SF_ERR_INVALID);
    def = (sf_flow_def){.window_start = 0.1, .window_end = 0.7, .batches = 1};
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, &def, &f, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_int_equal(sf_flow_rate_measure(e, N, N, 0.0, D, G, NULL, &f, msg, sizeof msg),
                     SF_ERR_INVALID);
    e[500].t = e[400].t; /* out of order */
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, NULL, &f, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "time order"));
    e[500].t = NAN;
    assert_int_equal(sf_flow_rate_measure(e, N, N, RHO, D, G, NULL, &f, msg, sizeof msg),
                     SF_ERR_NONFINITE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_regular_exits),  cmocka_unit_test(test_custom_window),
        cmocka_unit_test(test_poisson_single), cmocka_unit_test(test_error_bars_are_honest),
        cmocka_unit_test(test_too_few_exits),  cmocka_unit_test(test_bad_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
