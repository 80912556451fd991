/*
 * siloflow analysis: the two-dimensional Beverloo law fitted to flow rates against aperture.
 *
 *   Q / (rho sqrt(g) d^(3/2)) = C (D/d - k)^b,   b = 3/2 (Beverloo) or free.
 *
 * Inputs are plain arrays in reduced units: apertures D/d and dimensionless mass flow rates with
 * their standard errors. The fit is weighted nonlinear least squares (GSL multifit_nlinear,
 * Levenberg-Marquardt) with weights 1/stderr^2. Nothing here prints or touches files.
 */
#ifndef SILOFLOW_BEVERLOO_H
#define SILOFLOW_BEVERLOO_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Which law is fitted. */
typedef enum sf_beverloo_model {
    SF_BEVERLOO_FIXED = 0,        /**< exponent fixed at 3/2: parameters C, k */
    SF_BEVERLOO_FREE_EXPONENT = 1 /**< exponent fitted too: parameters C, k, b */
} sf_beverloo_model;

/** "beverloo" or "free_exponent". */
const char *sf_beverloo_model_name(sf_beverloo_model model);

/** Result of one fit. Standard errors are one sigma. */
typedef struct sf_beverloo_result {
    sf_beverloo_model model;
    double C, C_stderr;               /**< prefactor (dimensionless) */
    double k, k_stderr;               /**< aperture offset, units of d */
    double exponent, exponent_stderr; /**< 1.5 and 0 for SF_BEVERLOO_FIXED */
    double correlation;               /**< correlation coefficient of C and k estimates */
    double chi2;                      /**< sum of squared weighted residuals */
    int dof;                          /**< points minus parameters, >= 1 */
    double chi2_dof;                  /**< chi2 / dof */
    double error_scale;  /**< factor applied to the covariance's standard errors:
                              max(1, sqrt(chi2_dof)), so scatter beyond the given errors widens
                              them and never narrows them */
    int points;          /**< number of points fitted */
    int iterations;      /**< solver iterations */
} sf_beverloo_result;

/**
 * Fits the law to n points: aperture[i] (D/d), rate[i] (dimensionless mass flow rate, > 0) and
 * stderr[i] (> 0). Needs at least 3 points with 3 distinct apertures (4 for the free exponent).
 * The starting point comes from a weighted straight-line fit of rate^(2/3) against D, so no
 * guess is needed. Returns 0 or a negative sf_status (status.h): SF_ERR_INVALID for bad input,
 * SF_ERR_NO_CONVERGENCE for a fit that does not converge or has no usable optimum, with the
 * reason in msg.
 */
int sf_beverloo_fit(const double *aperture, const double *rate, const double *stderr_rate, size_t n,
                    sf_beverloo_model model, sf_beverloo_result *out, char *msg, size_t msg_len);

/** The law itself: C (D - k)^b for D > k, else 0. */
double sf_beverloo_eval(double C, double k, double exponent, double aperture);

#ifdef __cplusplus
}
#endif

#endif
