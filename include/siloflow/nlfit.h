/*
 * siloflow analysis: generic nonlinear least squares y ~ f(x; p) on plain arrays.
 *
 * A thin layer over GSL multifit_nlinear (trust region, Levenberg-Marquardt) for models of one
 * variable with a handful of parameters and an analytic gradient. It reports the fitted
 * parameters, their standard errors and the coefficient of determination, and never prints.
 */
#ifndef SILOFLOW_NLFIT_H
#define SILOFLOW_NLFIT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Most parameters a model may have. */
#define SF_NLFIT_MAX_PARAMS 8

/**
 * A model: writes f(x; p) to *f and, when grad is not NULL, df/dp_k to grad[k] (k < np).
 * Returns 0, or nonzero when p is outside the model's domain at this x (the fit then fails).
 */
typedef int (*sf_nlfit_model)(double x, const double *p, void *ctx, double *f, double *grad);

/** Options. Start from sf_nlfit_default_options(). */
typedef struct sf_nlfit_options {
    int max_iterations; /**< >= 1 (200) */
    double xtol;        /**< relative step tolerance (1e-10) */
    double gtol;        /**< gradient tolerance (1e-10) */
} sf_nlfit_options;

sf_nlfit_options sf_nlfit_default_options(void);

typedef struct sf_nlfit_result {
    int np;                            /**< number of parameters */
    double p[SF_NLFIT_MAX_PARAMS];     /**< fitted parameters */
    double stderr_p[SF_NLFIT_MAX_PARAMS]; /**< one-sigma standard errors: from the covariance,
                                           scaled by sqrt(chi2 / dof) (dof = n - np) */
    double chi2;      /**< sum of squared weighted residuals */
    double r2;        /**< 1 - SS_res / SS_tot (weighted, about the weighted mean of y); NaN
                           when all y are equal */
    int points;       /**< n */
    int iterations;   /**< solver iterations */
} sf_nlfit_result;

/**
 * Fits np parameters (1..SF_NLFIT_MAX_PARAMS) starting from p0 to n > np points (x[i], y[i])
 * with weights w[i] > 0 (NULL = all 1). Returns 0 or a negative sf_status (status.h):
 * SF_ERR_INVALID for bad arguments or a model undefined at the start point,
 * SF_ERR_NO_CONVERGENCE for a fit that does not converge, leaves the model's domain or leaves its
 * parameters undetermined, SF_ERR_NONFINITE for non-finite data, SF_ERR_NOMEM; msg says which.
 */
int sf_nlfit(const double *x, const double *y, const double *w, size_t n, size_t np,
             sf_nlfit_model model, void *ctx, const double *p0, const sf_nlfit_options *opt,
             sf_nlfit_result *out, char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
