/* Size distributions, mean sizes and J_N with censoring: hand-computed cases and closed forms. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "sf_test.h"
#include "siloflow/analysis.h"

/* Geometric sizes P(s) = (1 - q) q^(s - 1), s >= 1: exponential tail, mean 1 / (1 - q). */
static double geometric(sf_test_rng *r, double q)
{
    const double u = 1.0 - sf_test_rng_uniform(r); /* (0, 1] */
    return 1.0 + floor(log(u) / log(q));
}
static double geometric_p(double q, double s)
{
    return (1.0 - q) * pow(q, s - 1.0);
}

static void test_edges(void **state)
{
    (void)state;
    double e[5];
    assert_int_equal(sf_size_edges(0.0, 8.0, 4, false, e), SF_OK);
    for (int k = 0; k <= 4; ++k)
        assert_near(e[k], 2.0 * k, 1e-15);
    assert_int_equal(sf_size_edges(1.0, 81.0, 4, true, e), SF_OK);
    for (int k = 0; k <= 4; ++k)
        assert_near(e[k], pow(3.0, k), 1e-12 * pow(3.0, k));
    assert_int_equal(sf_size_edges(0.0, 8.0, 4, true, e), SF_ERR_INVALID);
    assert_int_equal(sf_size_edges(3.0, 3.0, 4, false, e), SF_ERR_INVALID);
    assert_int_equal(sf_size_edges(0.0, 8.0, 0, false, e), SF_ERR_INVALID);
    assert_int_equal(sf_size_edges(0.0, INFINITY, 2, false, e), SF_ERR_NONFINITE);
}

static void test_distribution_by_hand(void **state)
{
    (void)state;
    /* 9 uncensored sizes (the censored 7 and 0 are left out), one of them (9) beyond the bins */
    const double s[] = {0, 1, 1, 2, 3, 3, 3, 7, 9, 0, 5};
    const bool c[] = {0, 0, 0, 0, 0, 0, 0, 1, 0, 1, 0};
    const double edges[] = {0, 2, 4, 8.5};
    sf_size_bin b[3];
    size_t outside = 99;
    assert_int_equal(sf_size_distribution(s, c, 11, edges, 3, b, &outside), SF_OK);
    assert_int_equal(outside, 1);
    const size_t count[] = {3, 4, 1};
    const double width[] = {2, 2, 5}, first[] = {0, 2, 4}, last[] = {1, 3, 8};
    for (int k = 0; k < 3; ++k) {
        assert_int_equal(b[k].count, count[k]);
        assert_near(b[k].width, width[k], 0.0);
        assert_near(b[k].first, first[k], 0.0);
        assert_near(b[k].last, last[k], 0.0);
        assert_near(b[k].center, 0.5 * (first[k] + last[k]), 0.0);
        const double p = count[k] / 9.0;
        assert_near(b[k].n_s, p / width[k], 1e-15);
        assert_near(b[k].n_s_se, sqrt(p * (1.0 - p) / 9.0) / width[k], 1e-15);
    }
    /* a bin holding no integer, and bins over nothing */
    const double thin[] = {2.2, 2.8, 3.5};
    assert_int_equal(sf_size_distribution(s, c, 11, thin, 2, b, NULL), SF_OK);
    assert_near(b[0].width, 0.0, 0.0);
    assert_true(isnan(b[0].n_s) && isnan(b[0].first));
    assert_int_equal(b[1].count, 3);
    assert_near(b[1].n_s, 3.0 / 9.0, 1e-15);
    assert_int_equal(sf_size_distribution(NULL, NULL, 0, edges, 3, b, &outside), SF_OK);
    assert_true(isnan(b[0].n_s));
    assert_int_equal(outside, 0);
}

static void test_distribution_rejects(void **state)
{
    (void)state;
    const double edges[] = {0, 2, 4}, back[] = {0, 4, 2};
    sf_size_bin b[2];
    const double half[] = {1, 2.5}, neg[] = {1, -1}, inf[] = {1, INFINITY};
    assert_int_equal(sf_size_distribution(half, NULL, 2, edges, 2, b, NULL), SF_ERR_INVALID);
    assert_int_equal(sf_size_distribution(neg, NULL, 2, edges, 2, b, NULL), SF_ERR_INVALID);
    assert_int_equal(sf_size_distribution(inf, NULL, 2, edges, 2, b, NULL), SF_ERR_NONFINITE);
    const double ok[] = {1, 2};
    assert_int_equal(sf_size_distribution(ok, NULL, 2, back, 2, b, NULL), SF_ERR_INVALID);
    sf_size_summary sum;
    assert_int_equal(sf_size_summary_of(half, NULL, 2, 50, &sum), SF_ERR_INVALID);
    assert_int_equal(sf_size_summary_of(ok, NULL, 2, 0, &sum), SF_ERR_INVALID);
    assert_int_equal(sf_size_summary_of(ok, NULL, 2, NAN, &sum), SF_ERR_NONFINITE);
}

/* A geometric sample against its closed form, with linear and log bins; normalisation. */
static void test_distribution_geometric(void **state)
{
    (void)state;
    enum { n = 20000 };
    const double q = 0.9;
    double *s = malloc(n * sizeof *s);
    assert_non_null(s);
    sf_test_rng r = sf_test_rng_seed(12);
    for (int i = 0; i < n; ++i)
        s[i] = geometric(&r, q);
    for (int log_spaced = 0; log_spaced <= 1; ++log_spaced) {
        enum { bins = 12 };
        double e[bins + 1];
        assert_int_equal(sf_size_edges(1.0, 60.0, bins, log_spaced, e), SF_OK);
        sf_size_bin b[bins];
        size_t outside;
        assert_int_equal(sf_size_distribution(s, NULL, n, e, bins, b, &outside), SF_OK);
        double mass = 0.0, chi2 = 0.0;
        int used = 0;
        for (int k = 0; k < bins; ++k) {
            if (b[k].width == 0.0)
                continue;
            mass += b[k].n_s * b[k].width;
            double p = 0.0; /* the exact probability of the bin */
            for (double t = b[k].first; t <= b[k].last; t += 1.0)
                p += geometric_p(q, t);
            const double exact = p / b[k].width;
            const double se = sqrt(p * (1.0 - p) / n) / b[k].width; /* from the exact p */
            const double z = (b[k].n_s - exact) / se;
            assert_true(fabs(z) < 4.5);
            chi2 += z * z;
            used++;
        }
        /* beyond 59 the tail is q^59 */
        assert_near(mass + (double)outside / n, 1.0, 1e-12);
        assert_near((double)outside / n, pow(q, 59.0), 5.0 * sqrt(pow(q, 59.0) / n));
        /* the bins together: chi2 of `used` nearly independent terms well within its spread */
        assert_true(chi2 < used + 5.0 * sqrt(2.0 * used));
    }
    free(s);
}

static void test_summary_uncensored(void **state)
{
    (void)state;
    const double s[] = {3, 70, 12, 50, 49, 1, 200, 8};
    sf_size_summary m;
    assert_int_equal(sf_size_summary_of(s, NULL, 8, 50, &m), SF_OK);
    assert_int_equal(m.count, 8);
    assert_int_equal(m.censored, 0);
    const double mean = 393.0 / 8.0;
    double ss = 0.0;
    for (int i = 0; i < 8; ++i)
        ss += (s[i] - mean) * (s[i] - mean);
    assert_near(m.mean, mean, 1e-12);
    assert_near(m.mean_se, sqrt(ss / 7.0 / 8.0), 1e-12);
    /* 5 of 8 below 50: binomial */
    assert_near(m.J, 5.0 / 8.0, 1e-15);
    assert_near(m.J_se, sqrt(5.0 / 8.0 * 3.0 / 8.0 / 8.0), 1e-15);
    assert_near(m.N, 50.0, 0.0);
    /* every one below N: J = 1 exactly, error 0 */
    assert_int_equal(sf_size_summary_of(s, NULL, 8, 1000, &m), SF_OK);
    assert_near(m.J, 1.0, 0.0);
    assert_near(m.J_se, 0.0, 0.0);
    /* none below N */
    assert_int_equal(sf_size_summary_of(s, NULL, 8, 1, &m), SF_OK);
    assert_near(m.J, 0.0, 0.0);
    assert_near(m.J_se, 0.0, 0.0);
    /* one event: a mean without error */
    assert_int_equal(sf_size_summary_of(s, NULL, 1, 50, &m), SF_OK);
    assert_near(m.mean, 3.0, 0.0);
    assert_true(isnan(m.mean_se));
    assert_int_equal(sf_size_summary_of(NULL, NULL, 0, 50, &m), SF_OK);
    assert_true(isnan(m.mean) && isnan(m.J) && isnan(m.J_se));
}

/* Kaplan-Meier and Greenwood by hand. */
static void test_summary_kaplan_meier(void **state)
{
    (void)state;
    const double s[] = {6, 3, 5, 1, 3, 2};
    const bool c[] = {0, 0, 1, 0, 0, 1};
    sf_size_summary m;
    assert_int_equal(sf_size_summary_of(s, c, 6, 5, &m), SF_OK);
    assert_int_equal(m.censored, 2);
    /* at 1: 6 at risk, 1 ends (S = 5/6); at 3: 4 at risk, 2 end (S = 5/12) */
    const double S = 5.0 / 12.0;
    assert_near(m.J, 1.0 - S, 1e-15);
    assert_near(m.J_se, S * sqrt(1.0 / 30.0 + 2.0 / 8.0), 1e-15);
    assert_near(m.mean, (6.0 + 3 + 1 + 3) / 4.0, 1e-15);
    /* the 5 uncensored instead: it is not below N, J is the same */
    const bool c2[] = {0, 0, 0, 0, 0, 1};
    assert_int_equal(sf_size_summary_of(s, c2, 6, 5, &m), SF_OK);
    assert_near(m.J, 1.0 - S, 1e-15);
    assert_near(m.J_se, S * sqrt(1.0 / 30.0 + 2.0 / 8.0), 1e-15);
    /* a tie: an event censored at 3 is still at risk at 3 (its size is at least 3) */
    const bool c3[] = {0, 1, 0, 0, 0, 0};
    assert_int_equal(sf_size_summary_of(s, c3, 6, 5, &m), SF_OK);
    assert_near(m.J, 1.0 - 5.0 / 6.0 * 4.0 / 5.0 * 3.0 / 4.0, 1e-15);
    /* censoring only at sizes >= N: the plain fraction k / n, the censored ones not smaller */
    const double t[] = {1, 4, 60, 80, 2, 55};
    const bool ct[] = {0, 0, 1, 1, 0, 0};
    assert_int_equal(sf_size_summary_of(t, ct, 6, 50, &m), SF_OK);
    assert_near(m.J, 3.0 / 6.0, 1e-15);
    assert_near(m.J_se, sqrt(0.5 * 0.5 / 6.0), 1e-15);
    /* the largest censored below N: unknown; the largest uncensored below N: J = 1 */
    const bool clast[] = {1, 0, 0, 0, 0, 0};
    assert_int_equal(sf_size_summary_of(s, clast, 6, 50, &m), SF_OK);
    assert_true(isnan(m.J) && isnan(m.J_se));
    assert_int_equal(sf_size_summary_of(s, c, 6, 50, &m), SF_OK);
    assert_near(m.J, 1.0, 0.0);
    assert_near(m.J_se, 0.0, 0.0);
}

/*
 * Geometric sizes censored at an independent geometric size: Kaplan-Meier recovers the closed
 * form P(s < N) = 1 - q^(N - 1) within its Greenwood errors, at about the nominal coverage,
 * while the fraction among the uncensored ones alone is far off.
 */
static void test_summary_censored_coverage(void **state)
{
    (void)state;
    enum { n = 400, reps = 300 };
    const double q = 0.96, qc = 0.97, N = 30.0;
    const double exact = 1.0 - pow(q, N - 1.0);
    double s[n];
    bool c[n];
    sf_test_rng r = sf_test_rng_seed(7);
    int covered = 0, naive_far = 0;
    for (int rep = 0; rep < reps; ++rep) {
        size_t small_uncensored = 0, uncensored = 0;
        for (int i = 0; i < n; ++i) {
            const double size = geometric(&r, q), cut = geometric(&r, qc);
            c[i] = cut < size; /* stopped at cut grains, its true size larger */
            s[i] = c[i] ? cut : size;
            uncensored += !c[i];
            small_uncensored += !c[i] && size < N;
        }
        sf_size_summary m;
        assert_int_equal(sf_size_summary_of(s, c, n, N, &m), SF_OK);
        assert_true(m.censored > n / 4);
        assert_true(isfinite(m.J) && m.J_se > 0.0);
        assert_true(fabs(m.J - exact) < 5.0 * m.J_se);
        covered += fabs(m.J - exact) < 1.96 * m.J_se;
        const double naive = (double)small_uncensored / (double)uncensored;
        naive_far += fabs(naive - exact) > 3.0 * m.J_se;
    }
    const double coverage = (double)covered / reps;
    print_message("Kaplan-Meier J_%g: 95%% coverage %.3f, naive fraction > 3 errors off in %d of %d\n",
                  N, coverage, naive_far, reps);
    assert_true(coverage > 0.91 && coverage < 0.985);
    assert_true(naive_far > reps * 9 / 10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_edges),
        cmocka_unit_test(test_distribution_by_hand),
        cmocka_unit_test(test_distribution_rejects),
        cmocka_unit_test(test_distribution_geometric),
        cmocka_unit_test(test_summary_uncensored),
        cmocka_unit_test(test_summary_kaplan_meier),
        cmocka_unit_test(test_summary_censored_coverage),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
