/* Means, variances, batch means and straight-line fits on plain arrays. */
#include <math.h>
#include <stdlib.h>

#include <gsl/gsl_errno.h>
#include <gsl/gsl_fit.h>
#include <gsl/gsl_statistics_double.h>

#include "siloflow/analysis.h"

void sf_gsl_handler_off(void)
{
    static bool off = false;
    if (!off) {
        gsl_set_error_handler_off();
        off = true;
    }
}

static bool all_finite(const double *x, size_t n)
{
    for (size_t i = 0; i < n; ++i)
        if (!isfinite(x[i]))
            return false;
    return true;
}

double sf_mean(const double *x, size_t n)
{
    return n == 0 ? NAN : gsl_stats_mean(x, 1, n);
}

double sf_variance(const double *x, size_t n)
{
    return n < 2 ? NAN : gsl_stats_variance(x, 1, n);
}

double sf_stderr_mean(const double *x, size_t n)
{
    return n < 2 ? NAN : sqrt(sf_variance(x, n) / (double)n);
}

void sf_pool_groups(const double *n, const double *mean, const double *se, size_t k, double *m,
                    double *se_out)
{
    double N = 0.0, sum = 0.0;
    for (size_t i = 0; i < k; ++i)
        if (n[i] > 0.0 && isfinite(mean[i])) {
            N += n[i];
            sum += n[i] * mean[i];
        }
    *m = N > 0.0 ? sum / N : NAN;
    *se_out = NAN;
    if (!(N >= 2.0))
        return;
    /* within-group sums of squares from the groups' standard errors (var = se^2 n), plus the
     * spread of the group means about the pooled mean */
    double ss = 0.0;
    for (size_t i = 0; i < k; ++i) {
        if (!(n[i] > 0.0) || !isfinite(mean[i]))
            continue;
        const double var = n[i] >= 2.0 ? se[i] * se[i] * n[i] : 0.0;
        if (n[i] >= 2.0 && !isfinite(var))
            return;
        ss += (n[i] - 1.0) * var + n[i] * (mean[i] - *m) * (mean[i] - *m);
    }
    *se_out = sqrt(ss / (N - 1.0) / N);
}

static bool distinct_x(const double *x, const double *w, size_t n)
{
    size_t first = n;
    for (size_t i = 0; i < n; ++i) {
        if (w && !(w[i] > 0.0))
            continue;
        if (first == n)
            first = i;
        else if (x[i] != x[first])
            return true;
    }
    return false;
}

int sf_linfit_ols(const double *x, const double *y, size_t n, sf_linfit *out)
{
    if (!x || !y || !out || n < 2)
        return SF_ERR_INVALID;
    if (!all_finite(x, n) || !all_finite(y, n))
        return SF_ERR_NONFINITE;
    if (!distinct_x(x, NULL, n))
        return SF_ERR_INVALID;
    double c0, c1, c00, c01, c11, sumsq;
    gsl_fit_linear(x, 1, y, 1, n, &c0, &c1, &c00, &c01, &c11, &sumsq);
    out->intercept = c0;
    out->slope = c1;
    out->chi2 = sumsq;
    out->n = n;
    out->dof = (int)n - 2;
    if (n > 2) {
        out->intercept_se = sqrt(c00);
        out->slope_se = sqrt(c11);
        out->cov = c01;
    } else {
        out->intercept_se = out->slope_se = out->cov = NAN;
    }
    return SF_OK;
}

int sf_linfit_wls(const double *x, const double *y, const double *w, size_t n, bool scale_by_chi2,
                  sf_linfit *out)
{
    if (!x || !y || !w || !out || n < 2)
        return SF_ERR_INVALID;
    if (!all_finite(x, n) || !all_finite(y, n) || !all_finite(w, n))
        return SF_ERR_NONFINITE;
    for (size_t i = 0; i < n; ++i)
        if (w[i] < 0.0)
            return SF_ERR_INVALID;
    if (!distinct_x(x, w, n))
        return SF_ERR_INVALID; /* also rejects all-zero weights */
    double c0, c1, c00, c01, c11, chi2;
    gsl_fit_wlinear(x, 1, w, 1, y, 1, n, &c0, &c1, &c00, &c01, &c11, &chi2);
    size_t used = 0;
    for (size_t i = 0; i < n; ++i)
        used += w[i] > 0.0;
    out->intercept = c0;
    out->slope = c1;
    out->chi2 = chi2;
    out->n = used;
    out->dof = (int)used - 2;
    double scale = 1.0;
    if (scale_by_chi2)
        scale = out->dof > 0 ? chi2 / out->dof : NAN;
    out->intercept_se = sqrt(c00 * scale);
    out->slope_se = sqrt(c11 * scale);
    out->cov = c01 * scale;
    return SF_OK;
}

int sf_ratio_batches(const double *num, const double *den, size_t batches, sf_batch_result *out)
{
    if (!num || !den || !out || batches < 2)
        return SF_ERR_INVALID;
    if (!all_finite(num, batches) || !all_finite(den, batches))
        return SF_ERR_NONFINITE;
    double sn = 0.0, sd = 0.0;
    for (size_t k = 0; k < batches; ++k) {
        sn += num[k];
        sd += den[k];
    }
    if (sd == 0.0)
        return SF_ERR_INVALID;
    const double r = sn / sd;
    double ss = 0.0;
    for (size_t k = 0; k < batches; ++k) {
        const double e = num[k] - r * den[k];
        ss += e * e;
    }
    const double b = (double)batches;
    out->mean = r;
    out->se = sqrt(b / (b - 1.0) * ss) / fabs(sd);
    out->batches = (int)batches;
    out->dof = (int)batches - 1;
    return SF_OK;
}

int sf_batch_means(const double *x, size_t n, int batches, sf_batch_result *out)
{
    if (!x || !out || batches < 2 || (size_t)batches > n)
        return SF_ERR_INVALID;
    if (!all_finite(x, n))
        return SF_ERR_NONFINITE;
    double *sums = malloc(2 * (size_t)batches * sizeof *sums);
    if (!sums)
        return SF_ERR_NOMEM;
    double *sizes = sums + batches;
    for (int k = 0; k < batches; ++k) {
        /* batch k holds indices [k n / B, (k + 1) n / B): sizes differ by at most one */
        const size_t lo = (size_t)k * n / (size_t)batches;
        const size_t hi = (size_t)(k + 1) * n / (size_t)batches;
        double s = 0.0;
        for (size_t i = lo; i < hi; ++i)
            s += x[i];
        sums[k] = s;
        sizes[k] = (double)(hi - lo);
    }
    const int rc = sf_ratio_batches(sums, sizes, (size_t)batches, out);
    free(sums);
    return rc;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int sf_box_summary_of(const double *x, size_t n, sf_box_summary *out)
{
    sf_box_summary b = {.n = 0,
                        .q1 = NAN,
                        .median = NAN,
                        .q3 = NAN,
                        .whisker_lo = NAN,
                        .whisker_hi = NAN,
                        .outliers = 0,
                        .mean = NAN};
    double *v = malloc((n ? n : 1) * sizeof *v);
    if (!v)
        return SF_ERR_NOMEM;
    for (size_t i = 0; i < n; i++)
        if (x && isfinite(x[i]))
            v[b.n++] = x[i];
    if (b.n > 0) {
        qsort(v, b.n, sizeof *v, cmp_double);
        b.q1 = gsl_stats_quantile_from_sorted_data(v, 1, b.n, 0.25);
        b.median = gsl_stats_quantile_from_sorted_data(v, 1, b.n, 0.5);
        b.q3 = gsl_stats_quantile_from_sorted_data(v, 1, b.n, 0.75);
        const double iqr = b.q3 - b.q1, lo = b.q1 - 1.5 * iqr, hi = b.q3 + 1.5 * iqr;
        b.whisker_lo = b.q1;
        b.whisker_hi = b.q3;
        for (size_t i = 0; i < b.n; i++) {
            if (v[i] < lo || v[i] > hi) {
                b.outliers++;
                continue;
            }
            if (v[i] < b.whisker_lo)
                b.whisker_lo = v[i];
            if (v[i] > b.whisker_hi)
                b.whisker_hi = v[i];
        }
        b.mean = sf_mean(v, b.n);
    }
    free(v);
    if (out)
        *out = b;
    return SF_OK;
}
