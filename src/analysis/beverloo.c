/* The 2D Beverloo law fitted by weighted nonlinear least squares (GSL multifit_nlinear). */
#include "siloflow/beverloo.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include "siloflow/analysis.h"

const char *sf_beverloo_model_name(sf_beverloo_model model)
{
    return model == SF_BEVERLOO_FREE_EXPONENT ? "free_exponent" : "beverloo";
}

double sf_beverloo_eval(double C, double k, double exponent, double aperture)
{
    double u = aperture - k;
    return u > 0.0 ? C * pow(u, exponent) : 0.0;
}

typedef struct fit_data {
    const double *D, *Q;
    size_t n;
    int free_exponent;
} fit_data;

/* Residual model - data; GSL applies the weights. Below D = k the law is 0 with zero slope, which
 * only happens far from the start point and lets the trust region step back. */
static int fit_f(const gsl_vector *x, void *params, gsl_vector *f)
{
    const fit_data *d = params;
    double C = gsl_vector_get(x, 0), k = gsl_vector_get(x, 1);
    double b = d->free_exponent ? gsl_vector_get(x, 2) : 1.5;
    for (size_t i = 0; i < d->n; i++)
        gsl_vector_set(f, i, sf_beverloo_eval(C, k, b, d->D[i]) - d->Q[i]);
    return GSL_SUCCESS;
}

static int fit_df(const gsl_vector *x, void *params, gsl_matrix *J)
{
    const fit_data *d = params;
    double C = gsl_vector_get(x, 0), k = gsl_vector_get(x, 1);
    double b = d->free_exponent ? gsl_vector_get(x, 2) : 1.5;
    for (size_t i = 0; i < d->n; i++) {
        double u = d->D[i] - k;
        double ub = u > 0.0 ? pow(u, b) : 0.0;
        double ub1 = u > 0.0 ? pow(u, b - 1.0) : 0.0;
        gsl_matrix_set(J, i, 0, ub);
        gsl_matrix_set(J, i, 1, -C * b * ub1);
        if (d->free_exponent)
            gsl_matrix_set(J, i, 2, u > 0.0 ? C * ub * log(u) : 0.0);
    }
    return GSL_SUCCESS;
}

/* Weighted straight line y = a + s D through Q^(2/3): the exact linearisation of the fixed law,
 * so C = s^(3/2), k = -a/s. Errors propagate as sigma_y = (2/3) Q^(-1/3) sigma_Q. */
static int start_point(const double *D, const double *Q, const double *sQ, size_t n, double *C,
                       double *k)
{
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i = 0; i < n; i++) {
        double y = pow(Q[i], 2.0 / 3.0);
        double sy_i = (2.0 / 3.0) * pow(Q[i], -1.0 / 3.0) * sQ[i];
        double w = 1.0 / (sy_i * sy_i);
        sw += w;
        sx += w * D[i];
        sy += w * y;
        sxx += w * D[i] * D[i];
        sxy += w * D[i] * y;
    }
    double det = sw * sxx - sx * sx;
    if (!(fabs(det) > 0.0))
        return -1;
    double s = (sw * sxy - sx * sy) / det;
    double a = (sy - s * sx) / sw;
    if (!(s > 0.0))
        return -1;
    *C = pow(s, 1.5);
    *k = -a / s;
    return 0;
}

int sf_beverloo_fit(const double *aperture, const double *rate, const double *stderr_rate, size_t n,
                    sf_beverloo_model model, sf_beverloo_result *out, char *msg, size_t msg_len)
{
    sf_gsl_handler_off();
    if (msg && msg_len)
        msg[0] = '\0';
    if (!aperture || !rate || !stderr_rate || !out) {
        if (msg)
            snprintf(msg, msg_len, "beverloo fit: null argument");
        return SF_ERR_INVALID;
    }
    memset(out, 0, sizeof *out);
    int free_exp = model == SF_BEVERLOO_FREE_EXPONENT;
    size_t p = free_exp ? 3 : 2;
    if (n < p + 1) {
        if (msg)
            snprintf(msg, msg_len,
                     "beverloo fit: %zu point%s, need at least %zu for the %s model (%zu "
                     "parameters and one degree of freedom to judge the fit)",
                     n, n == 1 ? "" : "s", p + 1, sf_beverloo_model_name(model), p);
        return SF_ERR_INVALID;
    }
    size_t distinct = 0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(aperture[i]) || !isfinite(rate[i]) || !isfinite(stderr_rate[i])) {
            if (msg)
                snprintf(msg, msg_len,
                         "beverloo fit: the point at D = %g has a rate or an error bar that is not "
                         "a finite number",
                         aperture[i]);
            return SF_ERR_NONFINITE;
        }
        if (!(rate[i] > 0.0) || !(stderr_rate[i] > 0.0)) {
            if (msg)
                snprintf(msg, msg_len,
                         "beverloo fit: the point at D = %g has rate %g and standard error %g; a "
                         "point needs a rate > 0 and an error bar > 0 (its weight is "
                         "1/error^2)",
                         aperture[i], rate[i], stderr_rate[i]);
            return SF_ERR_INVALID;
        }
        int seen = 0;
        for (size_t j = 0; j < i; j++)
            seen |= aperture[j] == aperture[i];
        distinct += !seen;
    }
    if (distinct < p + 1) {
        if (msg)
            snprintf(msg, msg_len,
                     "beverloo fit: %zu distinct apertures, need at least %zu (points at the same "
                     "aperture do not tell how the rate grows with it)",
                     distinct, p + 1);
        return SF_ERR_INVALID;
    }

    double C0, k0;
    if (start_point(aperture, rate, stderr_rate, n, &C0, &k0) != 0) {
        if (msg)
            snprintf(msg, msg_len,
                     "beverloo fit: the rates do not grow with the aperture, so no law "
                     "C (D - k)^b with C > 0 fits them");
        return SF_ERR_INVALID;
    }
    double Dmin = aperture[0];
    for (size_t i = 1; i < n; i++)
        Dmin = fmin(Dmin, aperture[i]);
    /* Keep the start inside the region where every point has D > k. */
    if (!(k0 < Dmin))
        k0 = Dmin - 0.5;

    int status = SF_OK;
    fit_data data = {aperture, rate, n, free_exp};
    gsl_multifit_nlinear_fdf fdf = {0};
    fdf.f = fit_f;
    fdf.df = fit_df;
    fdf.n = n;
    fdf.p = p;
    fdf.params = &data;

    gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
    gsl_multifit_nlinear_workspace *w =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, n, p);
    gsl_vector *x = gsl_vector_alloc(p);
    gsl_vector *wt = gsl_vector_alloc(n);
    gsl_matrix *cov = gsl_matrix_alloc(p, p);
    if (!w || !x || !wt || !cov) {
        status = SF_ERR_NOMEM;
        if (msg)
            snprintf(msg, msg_len, "beverloo fit: out of memory");
        goto done;
    }
    gsl_vector_set(x, 0, C0);
    gsl_vector_set(x, 1, k0);
    if (free_exp)
        gsl_vector_set(x, 2, 1.5);
    for (size_t i = 0; i < n; i++)
        gsl_vector_set(wt, i, 1.0 / (stderr_rate[i] * stderr_rate[i]));

    if (gsl_multifit_nlinear_winit(x, wt, &fdf, w) != GSL_SUCCESS) {
        status = SF_ERR_INVALID;
        if (msg)
            snprintf(msg, msg_len, "beverloo fit (%s): the solver refused the start point",
                     sf_beverloo_model_name(model));
        goto done;
    }
    int info = 0;
    int rc = gsl_multifit_nlinear_driver(500, 1e-12, 1e-12, 0.0, NULL, NULL, &info, w);
    if (rc != GSL_SUCCESS) {
        status = SF_ERR_NO_CONVERGENCE;
        if (msg)
            snprintf(msg, msg_len,
                     "beverloo fit (%s): the least-squares solver found no optimum in 500 "
                     "iterations (GSL: %s)",
                     sf_beverloo_model_name(model), gsl_strerror(rc));
        goto done;
    }
    gsl_matrix *J = gsl_multifit_nlinear_jac(w);
    if (gsl_multifit_nlinear_covar(J, 0.0, cov) != GSL_SUCCESS) {
        status = SF_ERR_NO_CONVERGENCE;
        if (msg)
            snprintf(msg, msg_len,
                     "beverloo fit (%s): the points do not pin the parameters down separately "
                     "(singular covariance), so they have no error bars",
                     sf_beverloo_model_name(model));
        goto done;
    }
    const gsl_vector *res = gsl_multifit_nlinear_residual(w);
    double chi2 = 0.0;
    if (gsl_blas_ddot(res, res, &chi2) != GSL_SUCCESS || !isfinite(chi2)) {
        status = SF_ERR_NO_CONVERGENCE;
        if (msg)
            snprintf(msg, msg_len, "beverloo fit (%s): the residuals are not finite",
                     sf_beverloo_model_name(model));
        goto done;
    }
    const gsl_vector *xf = gsl_multifit_nlinear_position(w);

    out->model = model;
    out->points = (int)n;
    out->dof = (int)(n - p);
    out->chi2 = chi2;
    out->chi2_dof = chi2 / out->dof;
    out->error_scale = fmax(1.0, sqrt(out->chi2_dof));
    out->iterations = (int)gsl_multifit_nlinear_niter(w);
    out->C = gsl_vector_get(xf, 0);
    out->k = gsl_vector_get(xf, 1);
    out->exponent = free_exp ? gsl_vector_get(xf, 2) : 1.5;
    double vC = gsl_matrix_get(cov, 0, 0), vk = gsl_matrix_get(cov, 1, 1);
    out->C_stderr = out->error_scale * sqrt(vC);
    out->k_stderr = out->error_scale * sqrt(vk);
    out->exponent_stderr = free_exp ? out->error_scale * sqrt(gsl_matrix_get(cov, 2, 2)) : 0.0;
    out->correlation = gsl_matrix_get(cov, 0, 1) / sqrt(vC * vk);
    if (!isfinite(out->C) || !isfinite(out->k) || !isfinite(out->C_stderr) ||
        !isfinite(out->k_stderr) || !isfinite(out->exponent_stderr) || !(out->k < Dmin)) {
        status = SF_ERR_NO_CONVERGENCE;
        if (msg) {
            if (!isfinite(out->C) || !isfinite(out->k))
                snprintf(msg, msg_len,
                         "beverloo fit (%s): the solver ended at C = %g, k = %g, not finite "
                         "numbers",
                         sf_beverloo_model_name(model), out->C, out->k);
            else if (!(out->k < Dmin))
                snprintf(msg, msg_len,
                         "beverloo fit (%s): the best fit puts k = %g at or above the smallest "
                         "aperture D = %g, where (D - k) would be <= 0: not a physical law",
                         sf_beverloo_model_name(model), out->k, Dmin);
            else
                snprintf(msg, msg_len,
                         "beverloo fit (%s): the best fit (C = %g, k = %g) has error bars that are "
                         "not finite numbers",
                         sf_beverloo_model_name(model), out->C, out->k);
        }
    }
done:
    if (w)
        gsl_multifit_nlinear_free(w);
    gsl_vector_free(x);
    gsl_vector_free(wt);
    gsl_matrix_free(cov);
    return status;
}
