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

/** The five numbers of a box plot (Tukey's) and the mean of a sample (NaN where undefined). */
typedef struct sf_box_summary {
    size_t n;           /**< finite values used (NaNs and infinities are skipped) */
    double q1, median, q3; /**< quartiles by linear interpolation between order statistics
                                (the sorted values x_0..x_{n-1}: quantile p at rank p (n - 1)) */
    double whisker_lo, whisker_hi; /**< the smallest and largest values within 1.5 IQR of the
                                        box (IQR = q3 - q1) */
    size_t outliers;    /**< values beyond the whiskers */
    double mean;
} sf_box_summary;

/** The box summary of the finite values of x. SF_ERR_NOMEM, or SF_OK (n = 0 gives NaNs). */
int sf_box_summary_of(const double *x, size_t n, sf_box_summary *out);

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

/* ---- size distributions of events with right censoring (e.g. avalanches) ------------------ */

/*
 * The sizes are non-negative integers held in doubles (grains per avalanche). An event may be
 * censored (an avalanche that ended by emptying the silo or at a time limit): its size c is a
 * lower bound, the true size is at least c. Censored flags may be NULL (none censored).
 *
 * Treatment of censored events (docs/model.md, "Avalanche statistics"):
 * - the size distribution n_s and the mean size use the uncensored events only; the censored
 *   ones are counted (sf_size_summary.censored) and left out, so both are conditional on the
 *   event having ended (in a clog);
 * - J_N, the fraction of events smaller than N, is the Kaplan-Meier estimate of P(s < N): an
 *   event censored at c stays at risk at every size up to and including c. Without censoring
 *   it is the plain fraction k / n with the binomial error sqrt(J (1 - J) / n) (Greenwood's
 *   formula reduces to it); with censoring only at sizes >= N it is k / n as well, the censored
 *   ones counted as not smaller.
 */

/** One bin of a size distribution: the integer sizes s with first <= s <= last. */
typedef struct sf_size_bin {
    double lo, hi;      /**< the bin's edges: it holds the sizes s with lo <= s < hi */
    double first, last; /**< the smallest and largest integer in it (NaN when it holds none) */
    double center;      /**< (first + last) / 2 (NaN when it holds none) */
    double width;       /**< integers in it, last - first + 1 (0 when none) */
    size_t count;       /**< uncensored events in it */
    double n_s;         /**< count / (total * width): the probability of one size in the bin
                             (NaN when width is 0 or total is 0) */
    double n_s_se;      /**< binomial error of n_s: sqrt(count (1 - count / total)) / (total
                             width) */
} sf_size_bin;

/**
 * Edges of `bins` bins from s_min to s_max (edges[0] = s_min, edges[bins] = s_max; bins + 1
 * values): of equal width, or with log_spaced in geometric progression (then s_min > 0).
 * Needs finite s_min < s_max, s_min >= 0, bins >= 1.
 */
int sf_size_edges(double s_min, double s_max, size_t bins, bool log_spaced, double *edges);

/**
 * The normalised size distribution n_s of the uncensored events over the bins [edges[k],
 * edges[k+1]) (edges strictly increasing, bins + 1 of them): out[k] for k < bins. The total of
 * the normalisation is every uncensored event, also those outside the bins, so that
 * sum_k n_s width = 1 when the bins cover every size. *outside (may be NULL) gets the uncensored
 * events outside the bins. Sizes must be finite non-negative integers (SF_ERR_INVALID
 * otherwise, SF_ERR_NONFINITE for NaN or infinite ones).
 */
int sf_size_distribution(const double *sizes, const bool *censored, size_t n, const double *edges,
                         size_t bins, sf_size_bin *out, size_t *outside);

/** Mean size and J_N of a set of events (NaN where undefined). */
typedef struct sf_size_summary {
    size_t count;       /**< events */
    size_t censored;    /**< of which censored */
    double mean;        /**< mean size of the uncensored events (NaN when none) */
    double mean_se;     /**< its standard error sqrt(var / m) (NaN for fewer than 2) */
    double N;           /**< the N of J_N */
    double J;           /**< Kaplan-Meier estimate of P(s < N) (NaN when undefined) */
    double J_se;        /**< Greenwood standard error of J; sqrt(J (1 - J) / n) without
                             censoring (NaN when undefined) */
} sf_size_summary;

/**
 * Mean size with its standard error and J_N (N > 0, finite) of n events (sizes as for
 * sf_size_distribution). Kaplan-Meier: at each uncensored size t < N, with r_t events of size
 * >= t (censored ones included) and d_t uncensored events of size t, the survival is multiplied
 * by 1 - d_t / r_t; J = 1 - S and Var J = S^2 sum d_t / (r_t (r_t - d_t)) (Greenwood; 0 once S
 * is 0). J is NaN when n == 0, or when the largest size is below N and a censored event has it
 * (the survival beyond it is unknown). SF_ERR_NOMEM when it cannot sort a copy.
 */
int sf_size_summary_of(const double *sizes, const bool *censored, size_t n, double N,
                       sf_size_summary *out);

#ifdef __cplusplus
}
#endif

#endif
