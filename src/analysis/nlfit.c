/* Generic nonlinear least squares for one-variable models (GSL multifit_nlinear). */
#include "siloflow/nlfit.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>

#include "siloflow/analysis.h"

sf_nlfit_options sf_nlfit_default_options(void)
{
    sf_nlfit_options o = {200, 1e-10, 1e-10};
    return o;
}

typedef struct fit_ctx {
    const double *x, *y;
    size_t n, np;
    sf_nlfit_model model;
    void *user;
    int model_failed;
} fit_ctx;

static int eval_f(const gsl_vector *p, void *params, gsl_vector *f)
{
    fit_ctx *c = params;
    double q[SF_NLFIT_MAX_PARAMS];
    for (size_t k = 0; k < c->np; ++k)
        q[k] = gsl_vector_get(p, k);
    for (size_t i = 0; i < c->n; ++i) {
        double v = 0.0;
        if (c->model(c->x[i], q, c->user, &v, NULL) != 0 || !isfinite(v)) {
            c->model_failed = 1;
            return GSL_EDOM;
        }
        gsl_vector_set(f, i, v - c->y[i]);
    }
    return GSL_SUCCESS;
}

static int eval_df(const gsl_vector *p, void *params, gsl_matrix *J)
{
    fit_ctx *c = params;
    double q[SF_NLFIT_MAX_PARAMS], g[SF_NLFIT_MAX_PARAMS];
    for (size_t k = 0; k < c->np; ++k)
        q[k] = gsl_vector_get(p, k);
    for (size_t i = 0; i < c->n; ++i) {
        double v = 0.0;
        if (c->model(c->x[i], q, c->user, &v, g) != 0) {
            c->model_failed = 1;
            return GSL_EDOM;
        }
        for (size_t k = 0; k < c->np; ++k) {
            if (!isfinite(g[k])) {
                c->model_failed = 1;
                return GSL_EDOM;
            }
            gsl_matrix_set(J, i, k, g[k]);
        }
    }
    return GSL_SUCCESS;
}

int sf_nlfit(const double *x, const double *y, const double *w, size_t n, size_t np,
             sf_nlfit_model model, void *ctx, const double *p0, const sf_nlfit_options *opt,
             sf_nlfit_result *out, char *msg, size_t msg_len)
{
    sf_gsl_handler_off();
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (x == NULL || y == NULL || model == NULL || p0 == NULL || out == NULL) {
        if (msg)
            snprintf(msg, msg_len, "nlfit: NULL argument");
        return SF_ERR_INVALID;
    }
    memset(out, 0, sizeof *out);
    if (np < 1 || np > SF_NLFIT_MAX_PARAMS || n <= np) {
        if (msg)
            snprintf(msg, msg_len, "nlfit: %zu points for %zu parameters; need 1..%d parameters "
                     "and more points than parameters", n, np, SF_NLFIT_MAX_PARAMS);
        return SF_ERR_INVALID;
    }
    sf_nlfit_options o = opt != NULL ? *opt : sf_nlfit_default_options();
    if (o.max_iterations < 1 || !(o.xtol > 0.0) || !(o.gtol > 0.0)) {
        if (msg)
            snprintf(msg, msg_len, "nlfit: options need max_iterations >= 1, xtol > 0, gtol > 0");
        return SF_ERR_INVALID;
    }
    for (size_t i = 0; i < n; ++i) {
        if (!isfinite(x[i]) || !isfinite(y[i]) || (w != NULL && !isfinite(w[i]))) {
            if (msg)
                snprintf(msg, msg_len, "nlfit: point %zu is not finite", i);
            return SF_ERR_NONFINITE;
        }
        if (w != NULL && !(w[i] > 0.0)) {
            if (msg)
                snprintf(msg, msg_len, "nlfit: weight %zu is %g; weights must be > 0", i, w[i]);
            return SF_ERR_INVALID;
        }
    }
    for (size_t k = 0; k < np; ++k)
        if (!isfinite(p0[k])) {
            if (msg)
                snprintf(msg, msg_len, "nlfit: start parameter %zu is not finite", k);
            return SF_ERR_NONFINITE;
        }

    fit_ctx c = {x, y, n, np, model, ctx, 0};
    gsl_multifit_nlinear_fdf fdf = {0};
    fdf.f = eval_f;
    fdf.df = eval_df;
    fdf.n = n;
    fdf.p = np;
    fdf.params = &c;
    gsl_multifit_nlinear_parameters par = gsl_multifit_nlinear_default_parameters();
    gsl_multifit_nlinear_workspace *ws =
        gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &par, n, np);
    gsl_vector *p = gsl_vector_alloc(np);
    gsl_vector *wt = gsl_vector_alloc(n);
    gsl_matrix *cov = gsl_matrix_alloc(np, np);
    int status = SF_OK;
    if (ws == NULL || p == NULL || wt == NULL || cov == NULL) {
        status = SF_ERR_NOMEM;
        if (msg)
            snprintf(msg, msg_len, "nlfit: out of memory");
        goto done;
    }
    for (size_t k = 0; k < np; ++k)
        gsl_vector_set(p, k, p0[k]);
    for (size_t i = 0; i < n; ++i)
        gsl_vector_set(wt, i, w != NULL ? w[i] : 1.0);
    /* Check the start point first: GSL would report a bad one through its error handler. */
    {
        double v = 0.0, g[SF_NLFIT_MAX_PARAMS];
        for (size_t i = 0; i < n; ++i)
            if (model(x[i], p0, ctx, &v, g) != 0 || !isfinite(v)) {
                status = SF_ERR_INVALID;
                if (msg)
                    snprintf(msg, msg_len, "nlfit: the model is undefined at the start point "
                             "(x = %g)", x[i]);
                goto done;
            }
    }
    if (gsl_multifit_nlinear_winit(p, wt, &fdf, ws) != GSL_SUCCESS) {
        status = SF_ERR_INVALID;
        if (msg)
            snprintf(msg, msg_len, "nlfit: the solver refused the start point");
        goto done;
    }
    int info = 0;
    int rc = gsl_multifit_nlinear_driver((size_t)o.max_iterations, o.xtol, o.gtol, 0.0, NULL,
                                         NULL, &info, ws);
    if (c.model_failed || (rc != GSL_SUCCESS && rc != GSL_ENOPROG)) {
        status = SF_ERR_NO_CONVERGENCE;
        if (msg)
            snprintf(msg, msg_len, "nlfit: %s", c.model_failed
                                                    ? "the fit left the model's domain"
                                                    : gsl_strerror(rc));
        goto done;
    }
    gsl_matrix *J = gsl_multifit_nlinear_jac(ws);
    if (gsl_multifit_nlinear_covar(J, 0.0, cov) != GSL_SUCCESS) {
        status = SF_ERR_NO_CONVERGENCE;
        if (msg)
            snprintf(msg, msg_len, "nlfit: singular covariance (parameters not determined)");
        goto done;
    }
    const gsl_vector *res = gsl_multifit_nlinear_residual(ws); /* weighted: sqrt(w) r */
    const gsl_vector *pf = gsl_multifit_nlinear_position(ws);
    double chi2 = 0.0;
    if (gsl_blas_ddot(res, res, &chi2) != GSL_SUCCESS || !isfinite(chi2)) {
        status = SF_ERR_NO_CONVERGENCE;
        if (msg)
            snprintf(msg, msg_len, "nlfit: the residuals are not finite");
        goto done;
    }
    double sw = 0.0, swy = 0.0;
    for (size_t i = 0; i < n; ++i) {
        double wi = w != NULL ? w[i] : 1.0;
        sw += wi;
        swy += wi * y[i];
    }
    double mean = swy / sw, sst = 0.0;
    for (size_t i = 0; i < n; ++i) {
        double wi = w != NULL ? w[i] : 1.0;
        sst += wi * (y[i] - mean) * (y[i] - mean);
    }
    double scale = sqrt(chi2 / (double)(n - np));
    out->np = (int)np;
    for (size_t k = 0; k < np; ++k) {
        out->p[k] = gsl_vector_get(pf, k);
        out->stderr_p[k] = scale * sqrt(gsl_matrix_get(cov, k, k));
    }
    out->chi2 = chi2;
    out->r2 = sst > 0.0 ? 1.0 - chi2 / sst : NAN;
    out->points = (int)n;
    out->iterations = (int)gsl_multifit_nlinear_niter(ws);
done:
    gsl_matrix_free(cov);
    gsl_vector_free(wt);
    gsl_vector_free(p);
    if (ws != NULL)
        gsl_multifit_nlinear_free(ws);
    return status;
}
