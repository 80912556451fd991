/*
 * siloflow analysis: statistics and straight-line fits on plain arrays of doubles.
 *
 * Nothing here knows of silos or engines; the functions only read their inputs. Functions that
 * return int give SF_OK (0) or a negative sf_status (status.h): SF_ERR_INVALID for too few
 * points or degenerate data, SF_ERR_NONFINITE for NaN or infinite input. Functions that return
 * a double give NaN when the quantity is undefined (too few values).
 */
#ifndef SILOFLOW_ANALYSIS_H
#define SILOFLOW_ANALYSIS_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * Turns GSL's default error handler (which aborts the process) off, once per process; GSL then
 * reports every error by its return code, which the functions here check. Every function of
 * this layer that calls GSL does it first, and entry points above (a run, the paper, a fit)
 * call it at their start, so the handler can never fire. Idempotent.
 */
void sf_gsl_handler_off(void);

/** Arithmetic mean; NaN for n == 0. */
double sf_mean(const double *x, size_t n);
/** Unbiased sample variance (divisor n - 1); NaN for n < 2. */
double sf_variance(const double *x, size_t n);
/** Standard error of the mean of independent values, sqrt(variance / n); NaN for n < 2. */
double sf_stderr_mean(const double *x, size_t n);

/**
 * The mean and its standard error of the union of k groups of values, from each group's size
 * n, mean and standard error of the mean (as sf_mean and sf_stderr_mean give them): exact for
 * the pooled sample (divisor N - 1). Groups with n = 0 or a NaN mean are skipped; NaN when
 * nothing is left (a NaN error below two values).
 */
void sf_pool_groups(const double *n, const double *mean, const double *se, size_t k, double *m,
                    double *se_out);

/** A straight-line fit y = intercept + slope x. */
typedef struct sf_linfit {
    double intercept, slope;
    double intercept_se, slope_se; /**< standard errors (NaN when there is no residual dof) */
    double cov;                    /**< covariance of intercept and slope */
    double chi2;                   /**< sum of (weighted) squared residuals */
    size_t n;                      /**< points used */
    int dof;                       /**< n - 2 */
} sf_linfit;

/**
 * Ordinary least squares. Standard errors from the residual variance chi2 / (n - 2), i.e. they
 * assume independent residuals of equal variance (NaN when n == 2). Needs n >= 2 and at least
 * two distinct x.
 */
int sf_linfit_ols(const double *x, const double *y, size_t n, sf_linfit *out);

/**
 * Weighted least squares with weights w = 1 / sigma^2 (w >= 0, some w > 0). The standard errors
 * take the sigmas as true (covariance (X^T W X)^-1); with scale_by_chi2 they are multiplied by
 * sqrt(chi2 / (n - 2)), for weights known only up to a common factor.
 */
int sf_linfit_wls(const double *x, const double *y, const double *w, size_t n, bool scale_by_chi2,
                  sf_linfit *out);

/** A mean with its batch-means standard error. */
typedef struct sf_batch_result {
    double mean; /**< the estimate */
    double se;   /**< its standard error */
    int batches; /**< batches used */
    int dof;     /**< batches - 1: use Student's t with this many degrees of freedom */
} sf_batch_result;

/**
 * Mean of a time-ordered, possibly correlated series with a batch-means standard error: the
 * series is cut into `batches` contiguous batches whose sizes differ by at most one; when each
 * batch is longer than the correlation time, the batch means are nearly independent and their
 * scatter gives the error of the overall mean (ratio form of sf_ratio_batches with the batch
 * sums over the batch sizes). Needs 2 <= batches <= n.
 */
int sf_batch_means(const double *x, size_t n, int batches, sf_batch_result *out);

/**
 * Ratio estimator R = sum(num) / sum(den) over nearly independent batches (e.g. counts or masses
 * over batch durations), with the linearised standard error
 *   se^2 = B / (B - 1) * sum_k (num_k - R den_k)^2 / (sum_k den_k)^2.
 * For equal den_k it is the usual batch-means error of the mean of num_k / den_k. Needs
 * batches >= 2 and sum(den) != 0.
 */
int sf_ratio_batches(const double *num, const double *den, size_t batches, sf_batch_result *out);

#ifdef __cplusplus
}
#endif

#endif
