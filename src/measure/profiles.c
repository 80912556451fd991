/* Velocity, packing-fraction and flux-density profiles across the outlet, with their fits. */
#include "siloflow/profiles.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/fields.h"
#include "siloflow/nlfit.h"
#include "body_state.h"
#include "siloflow/overlap.h"

struct sf_profiles {
    sf_profiles_def def;
    double d, x_left, x_right, top; /* m */
    double bin;                     /* m */
    int nb;
    long samples;
    double *area, *bin_area, *v, *vx, *mass;
    long *count, *exits;
    int have_exits;
    double window; /* s */
};

sf_profiles_def sf_default_profiles_def(void)
{
    /* One grain diameter of strip keeps the grains that are about to leave, and half-d bins
     * give 2 D / d points across the outlet for the fits. */
    sf_profiles_def def = {SF_PROFILES_DEFAULT_STRIP, SF_PROFILES_DEFAULT_BIN};
    return def;
}

static void put(char *msg, size_t len, const char *text)
{
    if (msg != NULL && len > 0)
        snprintf(msg, len, "%s", text);
}

int sf_profiles_create(const sf_profiles_def *def, double d, double x_left, double x_right,
                       sf_profiles **out, char *msg, size_t msg_len)
{
    if (out == NULL || def == NULL) {
        put(msg, msg_len, "sf_profiles_create: NULL argument");
        return SF_ERR_INVALID;
    }
    *out = NULL;
    if (!(def->strip > 0.0) || !isfinite(def->strip)) {
        if (msg)
            snprintf(msg, msg_len, "fields.strip = %g: must be a finite number > 0 (units of d)",
                     def->strip);
        return SF_ERR_INVALID;
    }
    if (!(def->bin > 0.0) || !isfinite(def->bin)) {
        if (msg)
            snprintf(msg, msg_len, "fields.bin = %g: must be a finite number > 0 (units of d)",
                     def->bin);
        return SF_ERR_INVALID;
    }
    if (!(d > 0.0) || !isfinite(d) || !isfinite(x_left) || !isfinite(x_right) ||
        !(x_right > x_left)) {
        put(msg, msg_len, "profiles: the outlet must be finite and non-empty, and d > 0");
        return SF_ERR_INVALID;
    }
    double fb = (x_right - x_left) / (def->bin * d);
    if (!(fb < 1e6)) {
        if (msg)
            snprintf(msg, msg_len, "fields.bin = %g: more than 10^6 bins across the outlet",
                     def->bin);
        return SF_ERR_INVALID;
    }
    int nb = (int)ceil(fb * (1.0 - 1e-12));
    if (nb < 1)
        nb = 1;
    sf_profiles *p = calloc(1, sizeof *p);
    if (p == NULL) {
        put(msg, msg_len, "profiles: out of memory");
        return SF_ERR_NOMEM;
    }
    p->def = *def;
    p->d = d;
    p->x_left = x_left;
    p->x_right = x_right;
    p->top = def->strip * d;
    p->bin = def->bin * d;
    p->nb = nb;
    size_t n = (size_t)nb;
    p->area = calloc(n, sizeof *p->area);
    p->bin_area = calloc(n, sizeof *p->bin_area);
    p->v = calloc(n, sizeof *p->v);
    p->vx = calloc(n, sizeof *p->vx);
    p->mass = calloc(n, sizeof *p->mass);
    p->count = calloc(n, sizeof *p->count);
    p->exits = calloc(n, sizeof *p->exits);
    if (!p->area || !p->bin_area || !p->v || !p->vx || !p->mass || !p->count || !p->exits) {
        sf_profiles_destroy(p);
        put(msg, msg_len, "profiles: out of memory");
        return SF_ERR_NOMEM;
    }
    for (int k = 0; k < nb; ++k)
        p->bin_area[k] = (fmin(x_left + (k + 1) * p->bin, x_right) - (x_left + k * p->bin)) * p->top;
    *out = p;
    return SF_OK;
}

int sf_profiles_create_for_silo(const sf_profiles_def *def, const sf_silo *silo,
                                sf_profiles **out, char *msg, size_t msg_len)
{
    if (silo == NULL) {
        if (out)
            *out = NULL;
        put(msg, msg_len, "sf_profiles_create_for_silo: NULL silo");
        return SF_ERR_INVALID;
    }
    double xl = 0.0, xr = 0.0;
    sf_silo_outlet(silo, &xl, &xr);
    return sf_profiles_create(def, sf_silo_get_def(silo)->d, xl, xr, out, msg, msg_len);
}

void sf_profiles_destroy(sf_profiles *p)
{
    if (p == NULL)
        return;
    free(p->area);
    free(p->bin_area);
    free(p->v);
    free(p->vx);
    free(p->mass);
    free(p->count);
    free(p->exits);
    free(p);
}

static sf_rect bin_rect(const sf_profiles *p, int k)
{
    sf_rect r = {p->x_left + k * p->bin, 0.0, fmin(p->x_left + (k + 1) * p->bin, p->x_right),
                 p->top};
    return r;
}

static int bin_of(const sf_profiles *p, double x)
{
    if (x < p->x_left || x > p->x_right)
        return -1;
    int k = (int)floor((x - p->x_left) / p->bin);
    return k >= p->nb ? p->nb - 1 : k;
}

static void add_grain(sf_profiles *p, const sf_body_view *b)
{
    if (b->is_static || b->user_data == UINT64_MAX)
        return;
    sf_vec2 v[SF_MAX_POLYGON_VERTICES];
    int n = 0;
    double reach = b->radius; /* circumradius for polygons */
    if (b->type == SF_SHAPE_POLYGON) {
        n = sf_body_world_vertices(b, v);
        if (n < 3)
            return;
    } else if (b->type != SF_SHAPE_DISK) {
        return;
    }
    double cx = b->position.x, cy = b->position.y;
    /* Most grains are far from the strip: reject them on the circumcircle alone. */
    if (cy - reach >= p->top || cy + reach <= 0.0 || cx + reach <= p->x_left ||
        cx - reach >= p->x_right)
        return;
    int k0 = bin_of(p, fmax(cx - reach, p->x_left)), k1 = bin_of(p, fmin(cx + reach, p->x_right));
    for (int k = k0; k >= 0 && k <= k1; ++k) {
        sf_rect r = bin_rect(p, k);
        p->area[k] += n > 0 ? sf_overlap_polygon_rect(v, n, r)
                            : sf_overlap_disk_rect(b->position, b->radius, r);
    }
    if (cy >= 0.0 && cy <= p->top) {
        int k = bin_of(p, cx);
        if (k >= 0) {
            p->v[k] += -b->velocity.y;
            p->vx[k] += b->velocity.x;
            p->count[k] += 1;
        }
    }
}

int sf_profiles_sample_bodies(sf_profiles *p, const sf_body_view *bodies, int n)
{
    if (p == NULL || n < 0 || (bodies == NULL && n > 0))
        return SF_ERR_INVALID;
    for (int k = 0; k < n; ++k)
        if (!bodies[k].is_static && !sf_body_state_finite(&bodies[k]))
            return SF_ERR_NONFINITE;
    for (int k = 0; k < n; ++k)
        add_grain(p, &bodies[k]);
    p->samples += 1;
    return SF_OK;
}

int sf_profiles_sample(sf_profiles *p, const sf_world *world)
{
    if (p == NULL || world == NULL)
        return SF_ERR_INVALID;
    int n = sf_world_body_count(world);
    sf_body_view b;
    for (int k = 0; k < n; ++k) {
        int st = sf_world_get_body(world, k, &b);
        if (st != SF_OK)
            return st;
        if (!b.is_static && !sf_body_state_finite(&b))
            return SF_ERR_NONFINITE;
    }
    for (int k = 0; k < n; ++k) {
        sf_world_get_body(world, k, &b);
        add_grain(p, &b);
    }
    p->samples += 1;
    return SF_OK;
}

long sf_profiles_samples(const sf_profiles *p)
{
    return p != NULL ? p->samples : 0;
}

int sf_profiles_set_exits(sf_profiles *p, const sf_exit_event *events, int n, double t0,
                          double t1)
{
    if (p == NULL || n < 0 || (events == NULL && n > 0) || !(t1 > t0) || !isfinite(t0) ||
        !isfinite(t1))
        return SF_ERR_INVALID;
    memset(p->mass, 0, (size_t)p->nb * sizeof *p->mass);
    memset(p->exits, 0, (size_t)p->nb * sizeof *p->exits);
    /* Exit abscissae are measured from the outlet centre. */
    double centre = 0.5 * (p->x_left + p->x_right);
    for (int i = 0; i < n; ++i) {
        if (!(events[i].t >= t0 && events[i].t < t1))
            continue;
        int k = bin_of(p, centre + events[i].x);
        if (k < 0)
            continue;
        p->mass[k] += events[i].mass;
        p->exits[k] += 1;
    }
    p->window = t1 - t0;
    p->have_exits = 1;
    return SF_OK;
}

int sf_profiles_bin_count(const sf_profiles *p)
{
    return p != NULL ? p->nb : 0;
}

double sf_profiles_aperture(const sf_profiles *p)
{
    return p != NULL ? p->x_right - p->x_left : 0.0;
}

double sf_profiles_aperture_d(const sf_profiles *p)
{
    return p != NULL ? (p->x_right - p->x_left) / p->d : 0.0;
}

int sf_profiles_bin(const sf_profiles *p, int k, sf_profile_bin *out)
{
    if (p == NULL || out == NULL || k < 0 || k >= p->nb)
        return SF_ERR_INVALID;
    sf_rect r = bin_rect(p, k);
    double centre = 0.5 * (p->x_left + p->x_right);
    out->x = (0.5 * (r.x0 + r.x1) - centre) / p->d;
    out->phi = p->samples > 0 ? p->area[k] / ((double)p->samples * p->bin_area[k]) : 0.0;
    out->count = p->count[k];
    out->v = p->count[k] > 0 ? p->v[k] / (double)p->count[k] : NAN;
    out->vx = p->count[k] > 0 ? p->vx[k] / (double)p->count[k] : NAN;
    out->exits = p->exits[k];
    out->flux = p->have_exits ? p->mass[k] / ((r.x1 - r.x0) * p->window) : NAN;
    return SF_OK;
}

double sf_profile_velocity_model(double v0, double aperture_d, double x)
{
    double u = 2.0 * x / aperture_d, q = 1.0 - u * u;
    return q > 0.0 ? v0 * sqrt(q) : 0.0;
}

double sf_profile_phi_model(double phi0, double nu, double aperture_d, double x)
{
    double u = 2.0 * x / aperture_d, q = 1.0 - u * u;
    return q > 0.0 ? phi0 * pow(q, 1.0 / nu) : 0.0;
}

/* Models in x (units of d) with ctx = the aperture in units of d. The phi form is fitted in
 * (phi0, a = 1/nu), which stays finite for a flat profile (nu -> infinity). */
static int velocity_form(double x, const double *p, void *ctx, double *f, double *grad)
{
    double D = *(const double *)ctx, u = 2.0 * x / D, q = 1.0 - u * u;
    if (!(q > 0.0))
        return 1;
    double s = sqrt(q);
    *f = p[0] * s;
    if (grad)
        grad[0] = s;
    return 0;
}

static int phi_form(double x, const double *p, void *ctx, double *f, double *grad)
{
    double D = *(const double *)ctx, u = 2.0 * x / D, q = 1.0 - u * u;
    if (!(q > 0.0))
        return 1;
    double lq = log(q), e = exp(p[1] * lq);
    *f = p[0] * e;
    if (grad) {
        grad[0] = e;
        grad[1] = p[0] * e * lq;
    }
    return 0;
}

int sf_profiles_fit(const sf_profiles *p, sf_outlet_fit *out, char *msg, size_t msg_len)
{
    if (msg != NULL && msg_len > 0)
        msg[0] = '\0';
    if (p == NULL || out == NULL)
        return SF_ERR_INVALID;
    out->v0 = out->v0_stderr = out->velocity_r2 = NAN;
    out->phi0 = out->phi0_stderr = out->nu = out->nu_stderr = out->phi_r2 = NAN;
    out->velocity_ok = out->phi_ok = 0;
    out->points_velocity = out->points_phi = 0;
    int nb = p->nb;
    double *xv = malloc((size_t)nb * sizeof *xv), *yv = malloc((size_t)nb * sizeof *yv);
    double *xp = malloc((size_t)nb * sizeof *xp), *yp = malloc((size_t)nb * sizeof *yp);
    if (!xv || !yv || !xp || !yp) {
        free(xv);
        free(yv);
        free(xp);
        free(yp);
        put(msg, msg_len, "profiles: out of memory");
        return SF_ERR_NOMEM;
    }
    size_t nv = 0, np = 0;
    double vmax = 0.0, phimax = 0.0;
    for (int k = 0; k < nb; ++k) {
        sf_profile_bin b;
        sf_profiles_bin(p, k, &b);
        if (b.count > 0) {
            xv[nv] = b.x;
            yv[nv++] = b.v;
            vmax = fmax(vmax, b.v);
        }
        if (p->samples > 0) {
            xp[np] = b.x;
            yp[np++] = b.phi;
            phimax = fmax(phimax, b.phi);
        }
    }
    double D = (p->x_right - p->x_left) / p->d;
    char part[160] = "";
    sf_nlfit_result r;
    double p0v[1] = {vmax > 0.0 ? vmax : 1.0};
    int st = sf_nlfit(xv, yv, NULL, nv, 1, velocity_form, &D, p0v, NULL, &r, part, sizeof part);
    out->points_velocity = (int)nv;
    if (st == SF_OK) {
        out->v0 = r.p[0];
        out->v0_stderr = r.stderr_p[0];
        out->velocity_r2 = r.r2;
        out->velocity_ok = 1;
    } else if (msg) {
        snprintf(msg, msg_len, "outlet velocity fit: %s", part);
    }
    double p0p[2] = {phimax > 0.0 ? phimax : 0.5, 0.5};
    st = sf_nlfit(xp, yp, NULL, np, 2, phi_form, &D, p0p, NULL, &r, part, sizeof part);
    out->points_phi = (int)np;
    /* The fit is in a = 1/nu. A packing fraction that does not fall towards the edges (a <= 0:
     * nu negative or infinite), or an a whose one-sigma interval reaches 0 (nu unbounded above),
     * is no profile of the form phi0 (1 - (2x/D)^2)^(1/nu): the fit is reported as failed. */
    if (st == SF_OK && !(r.p[1] > 0.0 && r.p[1] - r.stderr_p[1] > 0.0)) {
        st = SF_ERR_INVALID;
        if (r.p[1] + r.stderr_p[1] < 0.0)
            snprintf(part, sizeof part,
                     "nu = %.3g is negative (1/nu = %.3g +/- %.2g): the packing fraction rises "
                     "towards the edges of the outlet",
                     1.0 / r.p[1], r.p[1], r.stderr_p[1]);
        else
            snprintf(part, sizeof part,
                     "nu is unbounded (1/nu = %.3g +/- %.2g reaches 0): the profile is flat "
                     "within its scatter",
                     r.p[1], r.stderr_p[1]);
    }
    if (st == SF_OK) {
        out->phi0 = r.p[0];
        out->phi0_stderr = r.stderr_p[0];
        double a = r.p[1];
        out->nu = 1.0 / a;
        /* delta(1/a) = delta(a) / a^2 */
        out->nu_stderr = r.stderr_p[1] / (a * a);
        out->phi_r2 = r.r2;
        out->phi_ok = 1;
    } else if (msg) {
        size_t used = strlen(msg);
        snprintf(msg + used, msg_len - used, "%soutlet packing-fraction fit: %s",
                 used ? "; " : "", part);
    }
    free(xv);
    free(yv);
    free(xp);
    free(yp);
    return SF_OK;
}
