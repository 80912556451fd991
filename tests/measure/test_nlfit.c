/* Generic nonlinear least squares against closed-form weighted linear regression. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include <math.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_vector.h>

#include "siloflow/status.h"
#include "siloflow/nlfit.h"

static int line(double x, const double *p, void *ctx, double *f, double *grad)
{
    (void)ctx;
    *f = p[0] + p[1] * x;
    if (grad) {
        grad[0] = 1.0;
        grad[1] = x;
    }
    return 0;
}

static int decay(double x, const double *p, void *ctx, double *f, double *grad)
{
    (void)ctx;
    double e = exp(-p[1] * x);
    *f = p[0] * e + p[2];
    if (grad) {
        grad[0] = e;
        grad[1] = -p[0] * x * e;
        grad[2] = 1.0;
    }
    return 0;
}

/* A straight line is a nonlinear model too: the fit must agree with the normal equations,
 * including the standard errors sqrt(chi2/dof (X^T W X)^-1). */
static void matches_weighted_line(void **state)
{
    (void)state;
    const size_t n = 9;
    double x[9], y[9], w[9];
    for (size_t i = 0; i < n; ++i) {
        x[i] = 0.5 * (double)i;
        y[i] = 1.3 - 0.7 * x[i] + 0.05 * sin(3.0 * (double)i); /* deterministic scatter */
        w[i] = 1.0 + 0.3 * (double)(i % 3);
    }
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i = 0; i < n; ++i) {
        sw += w[i];
        sx += w[i] * x[i];
        sy += w[i] * y[i];
        sxx += w[i] * x[i] * x[i];
        sxy += w[i] * x[i] * y[i];
    }
    double det = sw * sxx - sx * sx, b = (sw * sxy - sx * sy) / det, a = (sy - b * sx) / sw;
    double chi2 = 0, ybar = sy / sw, sst = 0;
    for (size_t i = 0; i < n; ++i) {
        double r = y[i] - a - b * x[i];
        chi2 += w[i] * r * r;
        sst += w[i] * (y[i] - ybar) * (y[i] - ybar);
    }
    double s2 = chi2 / (double)(n - 2);
    double sa = sqrt(s2 * sxx / det), sb = sqrt(s2 * sw / det);
    sf_nlfit_result r;
    char msg[200];
    const double p0[2] = {0.0, 0.0};
    assert_int_equal(sf_nlfit(x, y, w, n, 2, line, NULL, p0, NULL, &r, msg, sizeof msg), SF_OK);
    assert_true(fabs(r.p[0] - a) < 1e-10 && fabs(r.p[1] - b) < 1e-10);
    assert_true(fabs(r.stderr_p[0] - sa) < 1e-8 * sa && fabs(r.stderr_p[1] - sb) < 1e-8 * sb);
    assert_true(fabs(r.chi2 - chi2) < 1e-12);
    assert_true(fabs(r.r2 - (1.0 - chi2 / sst)) < 1e-12);
    assert_int_equal(r.points, 9);
}

static void recovers_exact_decay(void **state)
{
    (void)state;
    double x[20], y[20];
    for (int i = 0; i < 20; ++i) {
        x[i] = 0.25 * i;
        y[i] = 2.5 * exp(-1.3 * x[i]) + 0.4;
    }
    const double p0[3] = {1.0, 0.5, 0.0};
    sf_nlfit_result r;
    assert_int_equal(sf_nlfit(x, y, NULL, 20, 3, decay, NULL, p0, NULL, &r, NULL, 0), SF_OK);
    assert_true(fabs(r.p[0] - 2.5) < 1e-8 && fabs(r.p[1] - 1.3) < 1e-8 && fabs(r.p[2] - 0.4) < 1e-8);
    assert_true(r.r2 > 1.0 - 1e-14);
}

static void rejects_bad_input(void **state)
{
    (void)state;
    double x[3] = {0, 1, 2}, y[3] = {1, 2, 3}, w[3] = {1, 0, 1};
    const double p0[2] = {0, 0};
    sf_nlfit_result r;
    char msg[200];
    assert_int_equal(sf_nlfit(x, y, NULL, 2, 2, line, NULL, p0, NULL, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_int_equal(sf_nlfit(x, y, w, 3, 2, line, NULL, p0, NULL, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "weight"));
    y[1] = NAN;
    assert_int_equal(sf_nlfit(x, y, NULL, 3, 2, line, NULL, p0, NULL, &r, msg, sizeof msg),
                     SF_ERR_NONFINITE);
    assert_int_equal(sf_nlfit(x, y, NULL, 3, 0, line, NULL, p0, NULL, &r, msg, sizeof msg),
                     SF_ERR_INVALID);
}

/* A fit stopped before it converges is told apart from bad input. */
static void reports_no_convergence(void **state)
{
    (void)state;
    double x[20], y[20];
    for (int i = 0; i < 20; ++i) {
        x[i] = 0.25 * i;
        y[i] = 2.5 * exp(-1.3 * x[i]) + 0.4;
    }
    const double p0[3] = {1.0, 0.5, 0.0};
    sf_nlfit_options o = sf_nlfit_default_options();
    o.max_iterations = 1;
    sf_nlfit_result r;
    char msg[200];
    assert_int_equal(sf_nlfit(x, y, NULL, 20, 3, decay, NULL, p0, &o, &r, msg, sizeof msg),
                     SF_ERR_NO_CONVERGENCE);
    assert_true(msg[0] != '\0');
}

/* After any fit GSL reports errors by status: its default handler, which aborts the process,
 * is off (this program never turns it off itself). */
static void gsl_handler_is_off(void **state)
{
    (void)state;
    double x[3] = {0, 1, 2}, y[3] = {1, 2, 3};
    const double p0[2] = {0, 0};
    sf_nlfit_result r;
    assert_int_equal(sf_nlfit(x, y, NULL, 3, 2, line, NULL, p0, NULL, &r, NULL, 0), SF_OK);
    /* Vectors of different lengths are a GSL error: it aborts under the default handler. */
    gsl_vector *a = gsl_vector_calloc(2), *b = gsl_vector_calloc(3);
    assert_non_null(a);
    assert_non_null(b);
    double dot = 0.0;
    assert_int_equal(gsl_blas_ddot(a, b, &dot), GSL_EBADLEN);
    gsl_vector_free(a);
    gsl_vector_free(b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(matches_weighted_line),
        cmocka_unit_test(recovers_exact_decay),
        cmocka_unit_test(rejects_bad_input),
        cmocka_unit_test(reports_no_convergence),
        cmocka_unit_test(gsl_handler_is_off),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
