/* Statistics and fits: exact cases, closed forms, and error-bar coverage on synthetic data. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "siloflow/analysis.h"

#define assert_close(a, b, tol)                                                                    \
    do {                                                                                           \
        const double a_ = (a), b_ = (b), t_ = (tol);                                               \
        if (!(fabs(a_ - b_) <= t_)) {                                                              \
            print_error("%s = %.17g, %s = %.17g, differ by %.3g > %.3g\n", #a, a_, #b, b_,         \
                        fabs(a_ - b_), t_);                                                        \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

/* A small test generator of its own (splitmix64) and normal deviates by Box-Muller. */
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
static double normal(uint64_t *s)
{
    return sqrt(-2.0 * log(uniform(s))) * cos(2.0 * M_PI * uniform(s));
}

static void test_moments(void **state)
{
    (void)state;
    const double x[] = {2, 4, 4, 4, 5, 5, 7, 9};
    assert_close(sf_mean(x, 8), 5.0, 1e-15);
    assert_close(sf_variance(x, 8), 32.0 / 7.0, 1e-14);
    assert_close(sf_stderr_mean(x, 8), sqrt(32.0 / 7.0 / 8.0), 1e-14);
    assert_true(isnan(sf_mean(x, 0)));
    assert_true(isnan(sf_variance(x, 1)));
    assert_true(isnan(sf_stderr_mean(x, 1)));
}

/* Pooling groups from their sizes, means and errors gives the union's mean and error. */
static void test_pool_groups(void **state)
{
    (void)state;
    const double x[] = {3, 9, 4, 12, 7, 1, 30, 2, 5}; /* groups of 4, 1, 3, 0 and 1 values */
    const size_t sizes[] = {4, 1, 3, 0, 1};
    double n[5], m[5], se[5];
    size_t at = 0;
    for (int g = 0; g < 5; g++) {
        n[g] = (double)sizes[g];
        m[g] = sf_mean(x + at, sizes[g]);
        se[g] = sf_stderr_mean(x + at, sizes[g]);
        at += sizes[g];
    }
    double pm, pse;
    sf_pool_groups(n, m, se, 5, &pm, &pse);
    assert_true(fabs(pm - sf_mean(x, 9)) < 1e-12);
    assert_true(fabs(pse - sf_stderr_mean(x, 9)) < 1e-12);
    sf_pool_groups(n + 1, m + 1, se + 1, 1, &pm, &pse); /* one value */
    assert_true(pm == 7.0 && isnan(pse));
}

static void test_ols_exact_line(void **state)
{
    (void)state;
    double x[10], y[10];
    for (int i = 0; i < 10; ++i) {
        x[i] = i;
        y[i] = 2.0 + 3.0 * i;
    }
    sf_linfit f;
    assert_int_equal(sf_linfit_ols(x, y, 10, &f), SF_OK);
    assert_close(f.slope, 3.0, 1e-13);
    assert_close(f.intercept, 2.0, 1e-13);
    assert_close(f.slope_se, 0.0, 1e-13);
    assert_int_equal(f.dof, 8);
    assert_int_equal(sf_linfit_ols(x, y, 2, &f), SF_OK);
    assert_true(isnan(f.slope_se));
}

static void test_ols_against_closed_form(void **state)
{
    (void)state;
    const double x[] = {0.5, 1.0, 2.0, 3.5, 4.0, 6.0};
    const double y[] = {1.1, 1.9, 4.2, 6.8, 8.1, 12.3};
    const int n = 6;
    double sx = 0, sy = 0;
    for (int i = 0; i < n; ++i) {
        sx += x[i];
        sy += y[i];
    }
    const double mx = sx / n, my = sy / n;
    double sxx = 0, sxy = 0;
    for (int i = 0; i < n; ++i) {
        sxx += (x[i] - mx) * (x[i] - mx);
        sxy += (x[i] - mx) * (y[i] - my);
    }
    const double b = sxy / sxx, a = my - b * mx;
    double rss = 0;
    for (int i = 0; i < n; ++i)
        rss += (y[i] - a - b * x[i]) * (y[i] - a - b * x[i]);
    const double s2 = rss / (n - 2);
    sf_linfit f;
    assert_int_equal(sf_linfit_ols(x, y, n, &f), SF_OK);
    assert_close(f.slope, b, 1e-12);
    assert_close(f.intercept, a, 1e-12);
    assert_close(f.chi2, rss, 1e-12);
    assert_close(f.slope_se, sqrt(s2 / sxx), 1e-12);
    assert_close(f.intercept_se, sqrt(s2 * (1.0 / n + mx * mx / sxx)), 1e-12);
    assert_close(f.cov, -mx * s2 / sxx, 1e-12);
}

static void test_ols_slope_error_covers(void **state)
{
    (void)state;
    uint64_t s = 11;
    const int reps = 2000, n = 20;
    int covered = 0;
    double x[20], y[20];
    for (int r = 0; r < reps; ++r) {
        for (int i = 0; i < n; ++i) {
            x[i] = i;
            y[i] = 1.0 - 0.5 * i + 0.7 * normal(&s);
        }
        sf_linfit f;
        assert_int_equal(sf_linfit_ols(x, y, n, &f), SF_OK);
        covered += fabs(f.slope + 0.5) < f.slope_se;
    }
    /* P(|t_18| < 1) = 0.67; binomial sd over 2000 repeats 0.011 */
    const double c = (double)covered / reps;
    if (!(c > 0.62 && c < 0.72)) {
        print_error("coverage %.3f\n", c);
        fail();
    }
}

static void test_wls(void **state)
{
    (void)state;
    const double x[] = {1, 2, 3, 4, 5};
    const double y[] = {2.1, 3.9, 6.2, 7.8, 10.1};
    const double w[] = {1, 4, 1, 4, 1};
    double S = 0, Sx = 0, Sxx = 0;
    for (int i = 0; i < 5; ++i) {
        S += w[i];
        Sx += w[i] * x[i];
        Sxx += w[i] * x[i] * x[i];
    }
    const double det = S * Sxx - Sx * Sx;
    sf_linfit f;
    assert_int_equal(sf_linfit_wls(x, y, w, 5, false, &f), SF_OK);
    assert_close(f.slope_se, sqrt(S / det), 1e-12);
    assert_close(f.intercept_se, sqrt(Sxx / det), 1e-12);
    sf_linfit g;
    assert_int_equal(sf_linfit_wls(x, y, w, 5, true, &g), SF_OK);
    assert_close(g.slope_se, f.slope_se * sqrt(f.chi2 / 3.0), 1e-12);
    /* equal weights give the OLS line */
    const double ones[] = {1, 1, 1, 1, 1};
    sf_linfit o;
    assert_int_equal(sf_linfit_wls(x, y, ones, 5, true, &g), SF_OK);
    assert_int_equal(sf_linfit_ols(x, y, 5, &o), SF_OK);
    assert_close(g.slope, o.slope, 1e-12);
    assert_close(g.slope_se, o.slope_se, 1e-12);
    /* a zero weight drops a point */
    const double w0[] = {1, 1, 1, 1, 0};
    double y2[5] = {2.1, 3.9, 6.2, 7.8, 1000.0};
    assert_int_equal(sf_linfit_wls(x, y2, w0, 5, false, &g), SF_OK);
    assert_int_equal(sf_linfit_ols(x, y2, 4, &o), SF_OK);
    assert_close(g.slope, o.slope, 1e-12);
    assert_int_equal(g.dof, 2);
}

static void test_bad_input(void **state)
{
    (void)state;
    const double x[] = {1, 1, 1};
    const double y[] = {1, 2, 3};
    const double w[] = {1, -1, 1};
    const double nanv[] = {1, NAN, 3};
    const double zero[] = {0, 0, 0};
    const double xs[] = {1, 2, 3};
    sf_linfit f;
    sf_batch_result b;
    assert_int_equal(sf_linfit_ols(x, y, 3, &f), SF_ERR_INVALID);
    assert_int_equal(sf_linfit_ols(xs, y, 1, &f), SF_ERR_INVALID);
    assert_int_equal(sf_linfit_ols(xs, nanv, 3, &f), SF_ERR_NONFINITE);
    assert_int_equal(sf_linfit_wls(xs, y, w, 3, false, &f), SF_ERR_INVALID);
    assert_int_equal(sf_linfit_wls(xs, y, zero, 3, false, &f), SF_ERR_INVALID);
    assert_int_equal(sf_batch_means(y, 3, 1, &b), SF_ERR_INVALID);
    assert_int_equal(sf_batch_means(y, 3, 4, &b), SF_ERR_INVALID);
    assert_int_equal(sf_batch_means(nanv, 3, 2, &b), SF_ERR_NONFINITE);
    assert_int_equal(sf_ratio_batches(y, zero, 3, &b), SF_ERR_INVALID);
}

static void test_batch_means_exact(void **state)
{
    (void)state;
    /* batches {1,2}, {3,4,5}: sizes 2 and 3 (k n / B boundaries), ratio form */
    const double x[] = {1, 2, 3, 4, 5};
    sf_batch_result b;
    assert_int_equal(sf_batch_means(x, 5, 2, &b), SF_OK);
    assert_close(b.mean, 3.0, 1e-15);
    /* num = {3, 12}, den = {2, 3}: residuals 3 - 6 = -3 and 12 - 9 = 3 */
    assert_close(b.se, sqrt(2.0 * 18.0) / 5.0, 1e-14);
    assert_int_equal(b.dof, 1);
    /* equal batches: the textbook batch-means error */
    const double z[] = {1, 3, 2, 6, 4, 4};
    assert_int_equal(sf_batch_means(z, 6, 3, &b), SF_OK);
    const double m[] = {2, 4, 4};
    assert_close(b.mean, sf_mean(m, 3), 1e-15);
    assert_close(b.se, sf_stderr_mean(m, 3), 1e-14);
}

static void test_batch_means_correlated_series(void **state)
{
    (void)state;
    /* AR(1) with phi = 0.9: the naive error is too small by sqrt((1+phi)/(1-phi)) = 4.4 */
    uint64_t s = 5;
    const int reps = 400, n = 10000, batches = 20;
    const double phi = 0.9;
    double *x = malloc(n * sizeof *x);
    int covered = 0, naive = 0;
    for (int r = 0; r < reps; ++r) {
        double v = normal(&s) / sqrt(1.0 - phi * phi);
        for (int i = 0; i < n; ++i) {
            v = phi * v + normal(&s);
            x[i] = 3.0 + v;
        }
        sf_batch_result b;
        assert_int_equal(sf_batch_means(x, n, batches, &b), SF_OK);
        covered += fabs(b.mean - 3.0) < b.se;
        naive += fabs(sf_mean(x, n) - 3.0) < sf_stderr_mean(x, n);
    }
    free(x);
    const double c = (double)covered / reps, cn = (double)naive / reps;
    /* P(|t_19| < 1) = 0.67, binomial sd 0.024 over 400 repeats */
    if (!(c > 0.58 && c < 0.76) || !(cn < 0.35)) {
        print_error("batch-means coverage %.3f, naive %.3f\n", c, cn);
        fail();
    }
}

/* Box summary: worked by hand on a sample with one far value and a NaN. */
static void test_box_summary(void **state)
{
    (void)state;
    const double x[] = {7, 3, 100, 1, NAN, 9, 2, 5, 4, 8, 6};
    sf_box_summary b;
    assert_int_equal(sf_box_summary_of(x, sizeof x / sizeof x[0], &b), SF_OK);
    assert_int_equal(b.n, 10);
    /* sorted 1..9, 100: ranks 2.25, 4.5, 6.75 */
    assert_close(b.q1, 3.25, 1e-12);
    assert_close(b.median, 5.5, 1e-12);
    assert_close(b.q3, 7.75, 1e-12);
    /* fences 3.25 - 6.75 and 7.75 + 6.75: 100 is out, 1 and 9 are the whiskers */
    assert_close(b.whisker_lo, 1.0, 0.0);
    assert_close(b.whisker_hi, 9.0, 0.0);
    assert_int_equal(b.outliers, 1);
    assert_close(b.mean, 14.5, 1e-12);

    const double one = 2.5;
    assert_int_equal(sf_box_summary_of(&one, 1, &b), SF_OK);
    assert_int_equal(b.n, 1);
    assert_close(b.q1, 2.5, 0.0);
    assert_close(b.q3, 2.5, 0.0);
    assert_close(b.whisker_lo, 2.5, 0.0);
    assert_int_equal(b.outliers, 0);

    const double none[] = {NAN, INFINITY};
    assert_int_equal(sf_box_summary_of(none, 2, &b), SF_OK);
    assert_int_equal(b.n, 0);
    assert_true(isnan(b.median) && isnan(b.q1) && isnan(b.whisker_hi) && isnan(b.mean));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_moments),
        cmocka_unit_test(test_pool_groups),
        cmocka_unit_test(test_ols_exact_line),
        cmocka_unit_test(test_ols_against_closed_form),
        cmocka_unit_test(test_ols_slope_error_covers),
        cmocka_unit_test(test_wls),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_box_summary),
        cmocka_unit_test(test_batch_means_exact),
        cmocka_unit_test(test_batch_means_correlated_series),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
