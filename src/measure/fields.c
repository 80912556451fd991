/* Time-averaged cell fields with exact grain/cell overlap areas. */
#include "siloflow/fields.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include "body_state.h"
#include "siloflow/overlap.h"

#define SF_FIELDS_MAX_CELLS (1L << 24)

struct sf_fields {
    sf_fields_def def;
    sf_fields_grid grid;
    long samples;
    long calls;      /* sf_fields_observe() calls so far */
    double *area;    /* grain area per cell summed over samples, m^2 */
    double *cell_area; /* part of each cell inside the domain, m^2 */
    double *vx, *vy, *kt, *kr; /* sums over (grain, sample) pairs centred in the cell */
    long *count;
};

sf_fields_def sf_default_fields_def(void)
{
    /* Sampling every 10 steps (0.25 sqrt(d/g) at the default time step): a grain near the
     * outlet moves a fraction of d between samples, so samples are nearly independent, and
     * the sampling stays a small part of the step cost (docs/outputs.md gives the figure). */
    sf_fields_def def = {SF_FIELDS_DEFAULT_CELL, SF_FIELDS_DEFAULT_EVERY};
    return def;
}

static void set_msg(char *msg, size_t len, const char *text, double value)
{
    if (msg != NULL && len > 0)
        snprintf(msg, len, text, value);
}

int sf_fields_create(const sf_fields_def *def, double d, double x0, double x1, double y0,
                     double y1, sf_fields **out, char *msg, size_t msg_len)
{
    if (out == NULL || def == NULL) {
        set_msg(msg, msg_len, "sf_fields_create: NULL argument%.0f", 0.0);
        return SF_ERR_INVALID;
    }
    *out = NULL;
    if (!(def->cell > 0.0) || !isfinite(def->cell)) {
        set_msg(msg, msg_len, "fields.cell = %g: must be a finite number > 0 (units of d)",
                def->cell);
        return SF_ERR_INVALID;
    }
    if (def->every < 1) {
        set_msg(msg, msg_len, "fields.every = %.0f: must be an integer >= 1 (steps)",
                (double)def->every);
        return SF_ERR_INVALID;
    }
    if (!(d > 0.0) || !isfinite(d) || !isfinite(x0) || !isfinite(x1) || !isfinite(y0) ||
        !isfinite(y1) || !(x1 > x0) || !(y1 > y0)) {
        set_msg(msg, msg_len, "fields: the domain must be finite and non-empty, and d > 0%.0f",
                0.0);
        return SF_ERR_INVALID;
    }
    double h = def->cell * d;
    /* A relative slack so that a width of exactly k cells is k cells despite rounding. */
    double fx = (x1 - x0) / h, fy = (y1 - y0) / h;
    if (!(fx * fy < (double)SF_FIELDS_MAX_CELLS)) {
        set_msg(msg, msg_len,
                "fields.cell = %g: too small for the silo (more than 2^24 cells); allowed: a "
                "cell of at least a few hundredths of d",
                def->cell);
        return SF_ERR_INVALID;
    }
    int nx = (int)ceil(fx * (1.0 - 1e-12)), ny = (int)ceil(fy * (1.0 - 1e-12));
    if (nx < 1)
        nx = 1;
    if (ny < 1)
        ny = 1;
    sf_fields *f = calloc(1, sizeof *f);
    if (f == NULL) {
        set_msg(msg, msg_len, "fields: out of memory%.0f", 0.0);
        return SF_ERR_NOMEM;
    }
    size_t n = (size_t)nx * (size_t)ny;
    f->def = *def;
    f->grid = (sf_fields_grid){x0, y0, x1, y1, h, nx, ny, d};
    f->area = calloc(n, sizeof *f->area);
    f->cell_area = calloc(n, sizeof *f->cell_area);
    f->vx = calloc(n, sizeof *f->vx);
    f->vy = calloc(n, sizeof *f->vy);
    f->kt = calloc(n, sizeof *f->kt);
    f->kr = calloc(n, sizeof *f->kr);
    f->count = calloc(n, sizeof *f->count);
    if (!f->area || !f->cell_area || !f->vx || !f->vy || !f->kt || !f->kr || !f->count) {
        sf_fields_destroy(f);
        set_msg(msg, msg_len, "fields: out of memory%.0f", 0.0);
        return SF_ERR_NOMEM;
    }
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            double cx1 = fmin(x0 + (i + 1) * h, x1), cy1 = fmin(y0 + (j + 1) * h, y1);
            f->cell_area[(size_t)j * nx + i] = (cx1 - (x0 + i * h)) * (cy1 - (y0 + j * h));
        }
    *out = f;
    return SF_OK;
}

int sf_fields_create_for_silo(const sf_fields_def *def, const sf_silo_def *silo,
                              sf_fields **out, char *msg, size_t msg_len)
{
    if (silo == NULL) {
        if (out != NULL)
            *out = NULL;
        set_msg(msg, msg_len, "sf_fields_create_for_silo: NULL silo%.0f", 0.0);
        return SF_ERR_INVALID;
    }
    double half = 0.5 * silo->width * silo->d;
    return sf_fields_create(def, silo->d, -half, half, 0.0, silo->height * silo->d, out, msg,
                            msg_len);
}

void sf_fields_destroy(sf_fields *f)
{
    if (f == NULL)
        return;
    free(f->area);
    free(f->cell_area);
    free(f->vx);
    free(f->vy);
    free(f->kt);
    free(f->kr);
    free(f->count);
    free(f);
}

const sf_fields_grid *sf_fields_get_grid(const sf_fields *f)
{
    return f != NULL ? &f->grid : NULL;
}

long sf_fields_samples(const sf_fields *f)
{
    return f != NULL ? f->samples : 0;
}

int sf_body_world_vertices(const sf_body_view *b, sf_vec2 *out)
{
    if (b == NULL || out == NULL)
        return 0;
    double c = cos(b->angle), s = sin(b->angle);
    if (b->type == SF_SHAPE_BOX && b->vertices == NULL) {
        const double hx = b->half_extents.x, hy = b->half_extents.y;
        const sf_vec2 loc[4] = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
        for (int k = 0; k < 4; ++k)
            out[k] = (sf_vec2){b->position.x + c * loc[k].x - s * loc[k].y,
                               b->position.y + s * loc[k].x + c * loc[k].y};
        return 4;
    }
    if ((b->type != SF_SHAPE_POLYGON && b->type != SF_SHAPE_BOX) || b->vertices == NULL ||
        b->vertex_count < 3 || b->vertex_count > SF_MAX_POLYGON_VERTICES)
        return 0;
    for (int k = 0; k < b->vertex_count; ++k) {
        sf_vec2 v = b->vertices[k];
        out[k] = (sf_vec2){b->position.x + c * v.x - s * v.y, b->position.y + s * v.x + c * v.y};
    }
    return b->vertex_count;
}

/* Column or row range [*lo, *hi] of the cells that the interval [a, b] touches; false when
 * it misses the grid. */
static bool cell_range(double a, double b, double origin, double h, int n, int *lo, int *hi)
{
    double u0 = floor((a - origin) / h), u1 = floor((b - origin) / h);
    if (u1 < 0.0 || u0 > (double)(n - 1))
        return false;
    *lo = u0 < 0.0 ? 0 : (int)u0;
    *hi = u1 > (double)(n - 1) ? n - 1 : (int)u1;
    return true;
}

static sf_rect cell_rect(const sf_fields_grid *g, int i, int j)
{
    sf_rect r;
    r.x0 = g->x0 + i * g->cell;
    r.y0 = g->y0 + j * g->cell;
    r.x1 = fmin(g->x0 + (i + 1) * g->cell, g->x1);
    r.y1 = fmin(g->y0 + (j + 1) * g->cell, g->y1);
    return r;
}

int sf_fields_spread_area(const sf_fields *f, const sf_body_view *b, double *sums)
{
    if (f == NULL || b == NULL || sums == NULL)
        return SF_ERR_INVALID;
    const sf_fields_grid *g = &f->grid;
    sf_vec2 v[SF_MAX_POLYGON_VERTICES];
    int n = 0;
    double bx0, bx1, by0, by1;
    if (b->type == SF_SHAPE_DISK) {
        bx0 = b->position.x - b->radius;
        bx1 = b->position.x + b->radius;
        by0 = b->position.y - b->radius;
        by1 = b->position.y + b->radius;
    } else {
        n = sf_body_world_vertices(b, v);
        if (n < 3)
            return SF_ERR_INVALID;
        bx0 = bx1 = v[0].x;
        by0 = by1 = v[0].y;
        for (int k = 1; k < n; ++k) {
            bx0 = fmin(bx0, v[k].x);
            bx1 = fmax(bx1, v[k].x);
            by0 = fmin(by0, v[k].y);
            by1 = fmax(by1, v[k].y);
        }
    }
    int i0, i1, j0, j1;
    if (!cell_range(bx0, bx1, g->x0, g->cell, g->nx, &i0, &i1) ||
        !cell_range(by0, by1, g->y0, g->cell, g->ny, &j0, &j1))
        return SF_OK;
    int nxl = i1 - i0 + 2, nyl = j1 - j0 + 2;
    if (nxl <= SF_OVERLAP_GRID_MAX_LINES && nyl <= SF_OVERLAP_GRID_MAX_LINES) {
        /* All the grain's cells at once; lines clipped to the domain like cell_rect(). */
        double xs[SF_OVERLAP_GRID_MAX_LINES], ys[SF_OVERLAP_GRID_MAX_LINES];
        double a[(SF_OVERLAP_GRID_MAX_LINES - 1) * (SF_OVERLAP_GRID_MAX_LINES - 1)];
        for (int k = 0; k < nxl; ++k)
            xs[k] = fmin(g->x0 + (i0 + k) * g->cell, g->x1);
        for (int k = 0; k < nyl; ++k)
            ys[k] = fmin(g->y0 + (j0 + k) * g->cell, g->y1);
        int st = b->type == SF_SHAPE_DISK
                     ? sf_overlap_disk_grid(b->position, b->radius, xs, nxl, ys, nyl, a)
                     : sf_overlap_polygon_grid(v, n, xs, nxl, ys, nyl, a);
        if (st != 0)
            return SF_ERR_INVALID;
        for (int j = j0; j <= j1; ++j)
            for (int i = i0; i <= i1; ++i)
                sums[(size_t)j * g->nx + i] += a[(size_t)(j - j0) * (nxl - 1) + (i - i0)];
        return SF_OK;
    }
    /* A grain many cells wide: cell by cell. */
    for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
            sf_rect r = cell_rect(g, i, j);
            double a = b->type == SF_SHAPE_DISK ? sf_overlap_disk_rect(b->position, b->radius, r)
                                                : sf_overlap_polygon_rect(v, n, r);
            sums[(size_t)j * g->nx + i] += a;
        }
    return SF_OK;
}

static bool is_grain(const sf_body_view *b)
{
    return !b->is_static && b->user_data != UINT64_MAX &&
           (b->type == SF_SHAPE_DISK || b->type == SF_SHAPE_POLYGON);
}

static void add_grain(sf_fields *f, const sf_body_view *b)
{
    const sf_fields_grid *g = &f->grid;
    (void)sf_fields_spread_area(f, b, f->area);
    double u = floor((b->position.x - g->x0) / g->cell), w = floor((b->position.y - g->y0) / g->cell);
    if (u < 0.0 || w < 0.0 || u >= g->nx || w >= g->ny || b->position.x > g->x1 ||
        b->position.y > g->y1)
        return;
    size_t k = (size_t)w * g->nx + (size_t)u;
    double vx = b->velocity.x, vy = b->velocity.y, om = b->angular_velocity;
    f->vx[k] += vx;
    f->vy[k] += vy;
    f->kt[k] += 0.5 * b->mass * (vx * vx + vy * vy);
    f->kr[k] += 0.5 * b->inertia * om * om;
    f->count[k] += 1;
}

int sf_fields_sample_bodies(sf_fields *f, const sf_body_view *bodies, int n)
{
    if (f == NULL || (bodies == NULL && n > 0) || n < 0)
        return SF_ERR_INVALID;
    for (int k = 0; k < n; ++k)
        if (is_grain(&bodies[k]) && !sf_body_state_finite(&bodies[k]))
            return SF_ERR_NONFINITE;
    for (int k = 0; k < n; ++k)
        if (is_grain(&bodies[k]))
            add_grain(f, &bodies[k]);
    f->samples += 1;
    return SF_OK;
}

int sf_fields_sample(sf_fields *f, const sf_world *world)
{
    if (f == NULL || world == NULL)
        return SF_ERR_INVALID;
    int n = sf_world_body_count(world);
    sf_body_view b;
    for (int k = 0; k < n; ++k) {
        int st = sf_world_get_body(world, k, &b);
        if (st != SF_OK)
            return st;
        if (is_grain(&b) && !sf_body_state_finite(&b))
            return SF_ERR_NONFINITE;
    }
    for (int k = 0; k < n; ++k) {
        sf_world_get_body(world, k, &b);
        if (is_grain(&b))
            add_grain(f, &b);
    }
    f->samples += 1;
    return SF_OK;
}

int sf_fields_observe(sf_fields *f, const sf_world *world)
{
    if (f == NULL || world == NULL)
        return SF_ERR_INVALID;
    long call = f->calls++;
    if (call % f->def.every != 0)
        return 0;
    int st = sf_fields_sample(f, world);
    return st == SF_OK ? 1 : st;
}

int sf_fields_cell(const sf_fields *f, int i, int j, sf_field_cell *out)
{
    if (f == NULL || out == NULL || i < 0 || j < 0 || i >= f->grid.nx || j >= f->grid.ny)
        return SF_ERR_INVALID;
    const sf_fields_grid *g = &f->grid;
    size_t k = (size_t)j * g->nx + i;
    out->x = (g->x0 + (i + 0.5) * g->cell) / g->d;
    out->y = (g->y0 + (j + 0.5) * g->cell) / g->d;
    out->phi = f->samples > 0 ? f->area[k] / ((double)f->samples * f->cell_area[k]) : 0.0;
    long c = f->count[k];
    out->count = c;
    if (c > 0) {
        out->vx = f->vx[k] / (double)c;
        out->vy = f->vy[k] / (double)c;
        out->kt = f->kt[k] / (double)c;
        out->kr = f->kr[k] / (double)c;
    } else {
        out->vx = out->vy = out->kt = out->kr = NAN;
    }
    return SF_OK;
}

double sf_fields_area_sum(const sf_fields *f, int i, int j)
{
    if (f == NULL || i < 0 || j < 0 || i >= f->grid.nx || j >= f->grid.ny)
        return 0.0;
    return f->area[(size_t)j * f->grid.nx + i];
}
