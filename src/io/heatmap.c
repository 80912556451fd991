/* Heat maps of the cell fields with cairo: one square per cell, colour bar, walls, axes. */
#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "siloflow/fields_io.h"
#include "siloflow/io.h"

const char *sf_heatmap_field_name(sf_heatmap_field kind)
{
    switch (kind) {
    case SF_HEATMAP_PHI:
        return "phi";
    case SF_HEATMAP_VX:
        return "vx";
    case SF_HEATMAP_VY:
        return "vy";
    case SF_HEATMAP_KT:
        return "kt";
    case SF_HEATMAP_KR:
        return "kr";
    }
    return "?";
}

static const char *field_label(sf_heatmap_field kind)
{
    switch (kind) {
    case SF_HEATMAP_PHI:
        return "packing fraction";
    case SF_HEATMAP_VX:
        return "vx, m/s";
    case SF_HEATMAP_VY:
        return "vy, m/s";
    case SF_HEATMAP_KT:
        return "translational kinetic energy, J";
    case SF_HEATMAP_KR:
        return "rotational kinetic energy, J";
    }
    return "";
}

sf_heatmap_def sf_default_heatmap_def(void)
{
    sf_heatmap_def d = {10.0, 0.0, 0.0, 0.0, NULL};
    return d;
}

static double cell_value(const sf_field_cell *c, sf_heatmap_field kind)
{
    switch (kind) {
    case SF_HEATMAP_PHI:
        return c->phi;
    case SF_HEATMAP_VX:
        return c->vx;
    case SF_HEATMAP_VY:
        return c->vy;
    case SF_HEATMAP_KT:
        return c->kt;
    case SF_HEATMAP_KR:
        return c->kr;
    }
    return NAN;
}

/* Blue, white, red: zero is white, so the sign of vx reads at a glance. */
static void diverging(double s, double rgb[3])
{
    static const double lo[3] = {0.230, 0.299, 0.754}, mid[3] = {0.97, 0.97, 0.97},
                        hi[3] = {0.706, 0.016, 0.150};
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    const double *a = s < 0.5 ? lo : mid, *b = s < 0.5 ? mid : hi;
    double t = s < 0.5 ? 2.0 * s : 2.0 * s - 1.0;
    for (int k = 0; k < 3; ++k)
        rgb[k] = a[k] + t * (b[k] - a[k]);
}

/* A step of 1, 2 or 5 times a power of ten giving about `want` intervals over span. */
static double nice_step(double span, int want)
{
    if (!(span > 0.0))
        return 1.0;
    double raw = span / want, p = pow(10.0, floor(log10(raw))), m = raw / p;
    return (m < 1.5 ? 1.0 : m < 3.5 ? 2.0 : m < 7.5 ? 5.0 : 10.0) * p;
}

static cairo_status_t write_stream(void *closure, const unsigned char *data, unsigned int length)
{
    return fwrite(data, 1, length, closure) == length ? CAIRO_STATUS_SUCCESS
                                                      : CAIRO_STATUS_WRITE_ERROR;
}

int sf_fields_write_heatmap(const sf_fields *f, sf_heatmap_field kind, const sf_heatmap_def *def_in,
                            const char *path, char *msg, size_t msg_len)
{
    if (f == NULL || path == NULL || (int)kind < 0 || (int)kind >= SF_HEATMAP_FIELD_COUNT) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "heat map: missing fields or path, or unknown field");
        return SF_ERR_INVALID;
    }
    const sf_heatmap_def def = def_in ? *def_in : sf_default_heatmap_def();
    if (!(def.px_per_d >= 2.0 && def.px_per_d <= 100.0) || !(def.y_max >= 0.0)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: heat map scale %g px/d (allowed 2 to 100), top %g d "
                     "(allowed >= 0)", path, def.px_per_d, def.y_max);
        return SF_ERR_INVALID;
    }
    const sf_fields_grid *g = sf_fields_get_grid(f);
    const double d = g->d;

    /* Rows to draw and the colour range. */
    int top_row = -1;
    double lo = INFINITY, hi = -INFINITY;
    for (int j = 0; j < g->ny; ++j)
        for (int i = 0; i < g->nx; ++i) {
            sf_field_cell c;
            sf_fields_cell(f, i, j, &c);
            if (c.phi > 0.0)
                top_row = j;
            double v = cell_value(&c, kind);
            if (isfinite(v)) {
                lo = fmin(lo, v);
                hi = fmax(hi, v);
            }
        }
    double y_top = def.y_max > 0.0 ? def.y_max * d
                                   : (top_row >= 0 ? fmin(g->y0 + (top_row + 2) * g->cell, g->y1)
                                                   : g->y1) - g->y0;
    y_top = fmin(y_top, g->y1 - g->y0);
    bool symmetric = kind == SF_HEATMAP_VX;
    if (!isfinite(lo)) {
        lo = 0.0;
        hi = 1.0;
    }
    if (kind == SF_HEATMAP_PHI || kind == SF_HEATMAP_KT || kind == SF_HEATMAP_KR)
        lo = fmin(lo, 0.0);
    if (symmetric) {
        double m = fmax(fabs(lo), fabs(hi));
        lo = -m;
        hi = m;
    }
    if (!(hi > lo))
        hi = lo + (lo != 0.0 ? fabs(lo) : 1.0);

    const double px = def.px_per_d;
    const double map_w = (g->x1 - g->x0) / d * px, map_h = y_top / d * px;
    const double ml = 48.0, mt = 30.0, mb = 40.0, bar_gap = 18.0, bar_w = 16.0, mr = 80.0;
    const int W = (int)ceil(ml + map_w + bar_gap + bar_w + mr);
    const int H = (int)ceil(mt + fmax(map_h, 120.0) + mb);
    if ((double)W * H > 4.0e7) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: heat map of %d x %d pixels is too large; lower the scale",
                     path, W, H);
        return SF_ERR_INVALID;
    }
    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
    cairo_t *cr = cairo_create(surf);
    if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
        cairo_destroy(cr);
        cairo_surface_destroy(surf);
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: cannot make a %d x %d picture", path, W, H);
        return SF_ERR_NOMEM;
    }
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    /* map coordinates: x, y in m -> pixels, y up */
#define PX(x) (ml + ((x) - g->x0) / d * px)
#define PY(y) (mt + map_h - ((y) - g->y0) / d * px)

    cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
    for (int j = 0; j < g->ny; ++j) {
        double cy0 = g->y0 + j * g->cell;
        if (cy0 >= g->y0 + y_top)
            break;
        double cy1 = fmin(fmin(cy0 + g->cell, g->y1), g->y0 + y_top);
        for (int i = 0; i < g->nx; ++i) {
            sf_field_cell c;
            sf_fields_cell(f, i, j, &c);
            double v = cell_value(&c, kind), rgb[3] = {0.85, 0.85, 0.85};
            if (isfinite(v)) {
                double s = (v - lo) / (hi - lo);
                if (symmetric)
                    diverging(s, rgb);
                else
                    sf_snapshot_colour(s, rgb);
            }
            double cx0 = g->x0 + i * g->cell, cx1 = fmin(cx0 + g->cell, g->x1);
            double a = floor(PX(cx0)), b = floor(PX(cx1)), t = floor(PY(cy1)), u = floor(PY(cy0));
            cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
            cairo_rectangle(cr, a, t, b - a, u - t);
            cairo_fill(cr);
        }
    }
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);

    /* Walls and base with the outlet gap. */
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 2.5);
    cairo_move_to(cr, PX(g->x0), PY(g->y0 + y_top));
    cairo_line_to(cr, PX(g->x0), PY(g->y0));
    if (def.outlet_right > def.outlet_left) {
        cairo_line_to(cr, PX(fmax(def.outlet_left, g->x0)), PY(g->y0));
        cairo_move_to(cr, PX(fmin(def.outlet_right, g->x1)), PY(g->y0));
    }
    cairo_line_to(cr, PX(g->x1), PY(g->y0));
    cairo_line_to(cr, PX(g->x1), PY(g->y0 + y_top));
    cairo_stroke(cr);

    /* Axes in units of d. */
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 10.0);
    cairo_set_line_width(cr, 1.0);
    char label[64];
    cairo_text_extents_t te;
    double xs = nice_step((g->x1 - g->x0) / d, 4);
    for (double t = ceil(g->x0 / d / xs) * xs; t <= g->x1 / d + 1e-9; t += xs) {
        double X = PX(t * d);
        cairo_move_to(cr, X, PY(g->y0) + 2.0);
        cairo_line_to(cr, X, PY(g->y0) + 6.0);
        cairo_stroke(cr);
        snprintf(label, sizeof label, "%g", fabs(t) < 1e-12 ? 0.0 : t);
        cairo_text_extents(cr, label, &te);
        cairo_move_to(cr, X - te.width / 2 - te.x_bearing, PY(g->y0) + 18.0);
        cairo_show_text(cr, label);
    }
    cairo_move_to(cr, ml + map_w / 2 - 12.0, PY(g->y0) + 32.0);
    cairo_show_text(cr, "x / d");
    double ys = nice_step(y_top / d, map_h > 400.0 ? 8 : 4);
    for (double t = ceil(g->y0 / d / ys) * ys; t <= (g->y0 + y_top) / d + 1e-9; t += ys) {
        double Y = PY(t * d);
        cairo_move_to(cr, ml - 6.0, Y);
        cairo_line_to(cr, ml - 2.0, Y);
        cairo_stroke(cr);
        snprintf(label, sizeof label, "%g", fabs(t) < 1e-12 ? 0.0 : t);
        cairo_text_extents(cr, label, &te);
        cairo_move_to(cr, ml - 8.0 - te.width - te.x_bearing, Y + 3.5);
        cairo_show_text(cr, label);
    }
    cairo_save(cr);
    cairo_move_to(cr, 12.0, mt + map_h / 2 + 12.0);
    cairo_rotate(cr, -M_PI / 2);
    cairo_show_text(cr, "y / d");
    cairo_restore(cr);

    /* Title. */
    cairo_set_font_size(cr, 12.0);
    snprintf(label, sizeof label, "%s (%ld samples)", field_label(kind), sf_fields_samples(f));
    cairo_move_to(cr, 6.0, 18.0);
    cairo_show_text(cr, def.title ? def.title : label);

    /* Colour bar with ticks at round values. */
    const double bx = ml + map_w + bar_gap, by = mt;
    const double bh = fmin(fmax(map_h, 120.0), 320.0);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
    for (int k = 0; k < (int)bh; ++k) {
        double rgb[3], s = 1.0 - (k + 0.5) / bh;
        if (symmetric)
            diverging(s, rgb);
        else
            sf_snapshot_colour(s, rgb);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_rectangle(cr, bx, by + k, bar_w, 1.0);
        cairo_fill(cr);
    }
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_rectangle(cr, bx + 0.5, by + 0.5, bar_w, bh);
    cairo_stroke(cr);
    cairo_set_font_size(cr, 10.0);
    double vs = nice_step(hi - lo, 5);
    for (double t = ceil(lo / vs) * vs; t <= hi + 1e-9 * vs; t += vs) {
        double Y = by + bh * (1.0 - (t - lo) / (hi - lo));
        cairo_move_to(cr, bx + bar_w, Y);
        cairo_line_to(cr, bx + bar_w + 4.0, Y);
        cairo_stroke(cr);
        snprintf(label, sizeof label, "%.3g", fabs(t) < 1e-9 * vs ? 0.0 : t);
        cairo_move_to(cr, bx + bar_w + 6.0, Y + 3.5);
        cairo_show_text(cr, label);
    }
#undef PX
#undef PY
    cairo_destroy(cr);
    cairo_surface_flush(surf);

    sf_atomic_file *af = NULL;
    int rc = sf_atomic_open(path, &af, msg, msg_len);
    if (rc == SF_OK) {
        cairo_status_t st =
            cairo_surface_write_to_png_stream(surf, write_stream, sf_atomic_stream(af));
        if (st != CAIRO_STATUS_SUCCESS) {
            sf_atomic_abort(af);
            if (msg && msg_len)
                snprintf(msg, msg_len, "%s: PNG encoding failed: %s", path,
                         cairo_status_to_string(st));
            rc = SF_ERR_IO;
        } else {
            rc = sf_atomic_commit(af, msg, msg_len);
        }
    }
    cairo_surface_destroy(surf);
    return rc;
}
