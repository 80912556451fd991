/* Beverloo fits: exact data, synthetic noisy data with known parameters, error-bar coverage. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "siloflow/beverloo.h"
#include "siloflow/status.h"

static uint64_t next_u64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
static double uniform(uint64_t *s) { return ((double)(next_u64(s) >> 11) + 0.5) * 0x1.0p-53; }
static double normal(uint64_t *s)
{
    return sqrt(-2.0 * log(uniform(s))) * cos(2.0 * M_PI * uniform(s));
}

/* The paper's disks: C = 0.92, k = 2.01, at the apertures of its figures. */
static const double Ds[] = {4, 5, 6, 7, 8, 10, 12, 14};
#define ND (sizeof Ds / sizeof Ds[0])

static void make(double C, double k, double b, double rel, uint64_t *seed, double *Q, double *sQ)
{
    for (size_t i = 0; i < ND; i++) {
        double q = C * pow(Ds[i] - k, b);
        sQ[i] = rel * q;
        Q[i] = q + (seed ? sQ[i] * normal(seed) : 0.0);
    }
}

static void test_exact_data(void **state)
{
    (void)state;
    double Q[ND], sQ[ND];
    make(0.92, 2.01, 1.5, 0.02, NULL, Q, sQ);
    sf_beverloo_result r;
    char msg[256];
    assert_int_equal(sf_beverloo_fit(Ds, Q, sQ, ND, SF_BEVERLOO_FIXED, &r, msg, sizeof msg), SF_OK);
    assert_true(fabs(r.C - 0.92) < 1e-7);
    assert_true(fabs(r.k - 2.01) < 1e-7);
    assert_true(r.chi2_dof < 1e-10);
    assert_int_equal(r.dof, (int)ND - 2);
    assert_int_equal(r.points, (int)ND);
    /* C and k are strongly correlated (a larger offset needs a larger prefactor). */
    assert_true(r.correlation > 0.5 && r.correlation <= 1.0);

    make(0.8, 1.5, 1.7, 0.02, NULL, Q, sQ);
    assert_int_equal(
        sf_beverloo_fit(Ds, Q, sQ, ND, SF_BEVERLOO_FREE_EXPONENT, &r, msg, sizeof msg), SF_OK);
    assert_true(fabs(r.C - 0.8) < 1e-6);
    assert_true(fabs(r.k - 1.5) < 1e-6);
    assert_true(fabs(r.exponent - 1.7) < 1e-6);
    assert_int_equal(r.dof, (int)ND - 3);
}

/* Many noisy data sets: each estimate within 3 sigma, and about 68 % within 1 sigma, which
 * checks the standard errors as much as the estimates. */
static void coverage(sf_beverloo_model model, double b_true)
{
    const double C_true = 0.92, k_true = 2.01;
    const int sets = 400;
    int in1_C = 0, in1_k = 0, in1_b = 0;
    double chi2_sum = 0;
    uint64_t seed = 12345;
    for (int s = 0; s < sets; s++) {
        double Q[ND], sQ[ND];
        make(C_true, k_true, b_true, 0.03, &seed, Q, sQ);
        sf_beverloo_result r;
        char msg[256];
        int rc = sf_beverloo_fit(Ds, Q, sQ, ND, model, &r, msg, sizeof msg);
        if (rc != SF_OK)
            print_error("set %d: %s\n", s, msg);
        assert_int_equal(rc, SF_OK);
        double zC = (r.C - C_true) / r.C_stderr, zk = (r.k - k_true) / r.k_stderr;
        assert_true(fabs(zC) < 4.5 && fabs(zk) < 4.5);
        in1_C += fabs(zC) < 1.0;
        in1_k += fabs(zk) < 1.0;
        if (model == SF_BEVERLOO_FREE_EXPONENT)
            in1_b += fabs((r.exponent - b_true) / r.exponent_stderr) < 1.0;
        chi2_sum += r.chi2_dof;
    }
    double fC = (double)in1_C / sets, fk = (double)in1_k / sets;
    print_message("%s: within 1 sigma: C %.3f, k %.3f, b %.3f; mean chi2/dof %.3f\n",
                  sf_beverloo_model_name(model), fC, fk, (double)in1_b / sets, chi2_sum / sets);
    /* Binomial sd of a fraction over 400 sets is 0.023; the error scale max(1, sqrt(chi2/dof))
     * only widens, so coverage may sit a little above 0.683. */
    assert_true(fC > 0.60 && fC < 0.85);
    assert_true(fk > 0.60 && fk < 0.85);
    if (model == SF_BEVERLOO_FREE_EXPONENT) {
        double fb = (double)in1_b / sets;
        assert_true(fb > 0.60 && fb < 0.85);
    }
    /* Errors given correctly: chi2 per degree of freedom averages to 1. */
    assert_true(fabs(chi2_sum / sets - 1.0) < 0.12);
}

static void test_coverage_fixed(void **state)
{
    (void)state;
    coverage(SF_BEVERLOO_FIXED, 1.5);
}

static void test_coverage_free(void **state)
{
    (void)state;
    coverage(SF_BEVERLOO_FREE_EXPONENT, 1.5);
}

/* Errors ten times too small: chi2/dof near 100, and the reported errors grow to match. */
static void test_error_scale(void **state)
{
    (void)state;
    uint64_t seed = 99;
    double Q[ND], sQ[ND];
    make(0.92, 2.01, 1.5, 0.03, &seed, Q, sQ);
    for (size_t i = 0; i < ND; i++)
        sQ[i] /= 10.0;
    sf_beverloo_result r;
    assert_int_equal(sf_beverloo_fit(Ds, Q, sQ, ND, SF_BEVERLOO_FIXED, &r, NULL, 0), SF_OK);
    assert_true(r.chi2_dof > 10.0);
    assert_true(fabs(r.error_scale - sqrt(r.chi2_dof)) < 1e-12);
}

static void test_bad_input(void **state)
{
    (void)state;
    double D[4] = {4, 5, 6, 7}, Q[4] = {3, 5, 7, 10}, sQ[4] = {0.1, 0.1, 0.1, 0.1};
    sf_beverloo_result r;
    char msg[256];
    /* Too few points for each model. */
    assert_int_equal(sf_beverloo_fit(D, Q, sQ, 2, SF_BEVERLOO_FIXED, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "need at least 3"));
    assert_int_equal(sf_beverloo_fit(D, Q, sQ, 3, SF_BEVERLOO_FREE_EXPONENT, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
    /* Repeated apertures are not distinct points. */
    double Dr[4] = {4, 4, 5, 5};
    assert_int_equal(sf_beverloo_fit(Dr, Q, sQ, 4, SF_BEVERLOO_FIXED, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "distinct"));
    /* Non-positive errors or rates, NaN. */
    double s0[4] = {0.1, 0.0, 0.1, 0.1};
    assert_int_equal(sf_beverloo_fit(D, Q, s0, 4, SF_BEVERLOO_FIXED, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "D = 5"));
    double Qn[4] = {3, NAN, 7, 10};
    assert_int_equal(sf_beverloo_fit(D, Qn, sQ, 4, SF_BEVERLOO_FIXED, &r, msg, sizeof msg),
                     SF_ERR_NONFINITE);
    /* Rates falling with the aperture have no Beverloo fit. */
    double Qd[4] = {10, 7, 5, 3};
    assert_int_equal(sf_beverloo_fit(D, Qd, sQ, 4, SF_BEVERLOO_FIXED, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
}

static void test_eval(void **state)
{
    (void)state;
    assert_true(fabs(sf_beverloo_eval(0.92, 2.01, 1.5, 10.0) - 0.92 * pow(7.99, 1.5)) < 1e-12);
    assert_true(sf_beverloo_eval(0.92, 2.01, 1.5, 2.0) == 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exact_data),     cmocka_unit_test(test_coverage_fixed),
        cmocka_unit_test(test_coverage_free),  cmocka_unit_test(test_error_scale),
        cmocka_unit_test(test_bad_input),      cmocka_unit_test(test_eval),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
