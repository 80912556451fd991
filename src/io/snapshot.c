/* PNG snapshots of a silo with cairo: true grain shapes coloured by speed, walls, outlet. */
#include <cairo.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/fields.h"
#include "siloflow/io.h"

sf_snapshot_def sf_default_snapshot_def(void)
{
    sf_snapshot_def d;
    memset(&d, 0, sizeof d);
    d.px_per_d = 8.0;
    return d;
}

/* A perceptually ordered scale (dark blue, teal, green, yellow), interpolated linearly. */
void sf_snapshot_colour(double s, double rgb[3])
{
    static const double stops[6][3] = {{0.267, 0.005, 0.329}, {0.231, 0.318, 0.545},
                                       {0.129, 0.565, 0.553}, {0.153, 0.678, 0.506},
                                       {0.455, 0.820, 0.333}, {0.993, 0.906, 0.144}};
    if (!(s > 0.0))
        s = 0.0;
    if (s > 1.0)
        s = 1.0;
    double u = s * 5.0;
    int k = (int)u;
    if (k > 4)
        k = 4;
    double f = u - k;
    for (int c = 0; c < 3; c++)
        rgb[c] = stops[k][c] + f * (stops[k + 1][c] - stops[k][c]);
}

typedef struct view {
    double x0, y_top; /* world coordinates of the picture's top-left corner, m */
    double scale;     /* px per m */
    double ox, oy;    /* picture offset in the surface, px */
} view;

static void to_px(const view *v, double x, double y, double *px, double *py)
{
    *px = v->ox + (x - v->x0) * v->scale;
    *py = v->oy + (v->y_top - y) * v->scale;
}

static void body_path(cairo_t *cr, const view *v, const sf_body_view *b)
{
    double px, py;
    switch (b->type) {
    case SF_SHAPE_DISK:
        to_px(v, b->position.x, b->position.y, &px, &py);
        cairo_new_sub_path(cr);
        cairo_arc(cr, px, py, b->radius * v->scale, 0.0, 2.0 * M_PI);
        break;
    case SF_SHAPE_POLYGON:
    case SF_SHAPE_BOX: {
        double c = cos(b->angle), s = sin(b->angle);
        for (int i = 0; i < b->vertex_count; i++) {
            double lx = b->vertices[i].x, ly = b->vertices[i].y;
            to_px(v, b->position.x + c * lx - s * ly, b->position.y + s * lx + c * ly, &px, &py);
            if (i == 0)
                cairo_move_to(cr, px, py);
            else
                cairo_line_to(cr, px, py);
        }
        cairo_close_path(cr);
        break;
    }
    case SF_SHAPE_SEGMENT: {
        to_px(v, b->p1.x, b->p1.y, &px, &py);
        cairo_move_to(cr, px, py);
        to_px(v, b->p2.x, b->p2.y, &px, &py);
        cairo_line_to(cr, px, py);
        break;
    }
    }
}

static cairo_status_t write_stream(void *closure, const unsigned char *data, unsigned int length)
{
    FILE *s = closure;
    return fwrite(data, 1, length, s) == length ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

int sf_snapshot_write_png(const sf_silo *silo, const sf_snapshot_def *def_in, const char *path,
                          char *msg, size_t msg_len)
{
    if (!silo || !path) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "snapshot: missing silo or path");
        return SF_ERR_INVALID;
    }
    const sf_snapshot_def def = def_in ? *def_in : sf_default_snapshot_def();
    const sf_silo_def *sd = sf_silo_get_def(silo);
    const sf_world *w = sf_silo_world(silo);
    const double d = sd->d;
    const double g = hypot(sd->world.gravity.x, sd->world.gravity.y);
    double vmax = def.speed_max > 0.0 ? def.speed_max : sqrt(g * sd->aperture * d);
    if (!(vmax > 0.0))
        vmax = 1.0;
    if (!(def.px_per_d >= 1.0 && def.px_per_d <= 100.0)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: snapshot scale %g px/d; allowed 1 to 100", path,
                     def.px_per_d);
        return SF_ERR_INVALID;
    }

    /* Picture extent: the whole width, from below the removal line to just above the pile. */
    const int n = sf_world_body_count(w);
    double y_high = 0.0;
    for (int i = 0; i < n; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) == SF_OK && !b.is_static &&
            b.position.y + b.radius > y_high)
            y_high = b.position.y + b.radius;
    }
    double y_top = def.y_max > 0.0 ? def.y_max * d : y_high + 3.0 * d;
    if (y_top > (sd->height + 3.0) * d)
        y_top = (sd->height + 3.0) * d;
    if (y_top < 5.0 * d)
        y_top = 5.0 * d;
    const double y_bottom = -(sd->removal_depth + 2.0) * d;
    const double margin = 1.0 * d;
    view v;
    v.scale = def.px_per_d / d;
    v.x0 = -0.5 * sd->width * d - margin;
    v.y_top = y_top;
    v.ox = 0.0;
    const double title_px = 22.0;
    v.oy = title_px;
    const double plot_w = (sd->width * d + 2.0 * margin) * v.scale;
    const double plot_h = (y_top - y_bottom) * v.scale;
    const double bar_w = 90.0;
    const int width = (int)ceil(plot_w + bar_w);
    const int height = (int)ceil(plot_h + title_px);
    if ((double)width * height > 4.0e8) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: picture of %d x %d px is too large; lower "
                                   "output.snapshot_scale", path, width, height);
        return SF_ERR_INVALID;
    }

    cairo_surface_t *surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height);
    if (cairo_surface_status(surf) != CAIRO_STATUS_SUCCESS) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: cannot create a %d x %d picture: %s", path, width, height,
                     cairo_status_to_string(cairo_surface_status(surf)));
        cairo_surface_destroy(surf);
        return SF_ERR_NOMEM;
    }
    cairo_t *cr = cairo_create(surf);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);

    cairo_save(cr);
    cairo_rectangle(cr, 0, title_px, plot_w, plot_h);
    cairo_clip(cr);
    /* Walls, base and gate. */
    const double line_w = fmax(1.0, 0.15 * def.px_per_d);
    for (int i = 0; i < n; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK || !b.is_static)
            continue;
        body_path(cr, &v, &b);
        cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
        if (b.type == SF_SHAPE_SEGMENT) {
            cairo_set_line_width(cr, 2.0 * line_w);
            cairo_stroke(cr);
        } else {
            cairo_fill(cr);
        }
    }
    /* Grains. */
    cairo_set_line_width(cr, fmax(0.5, 0.06 * def.px_per_d));
    for (int i = 0; i < n; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK || b.is_static)
            continue;
        double rgb[3];
        sf_snapshot_colour(hypot(b.velocity.x, b.velocity.y) / vmax, rgb);
        body_path(cr, &v, &b);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        cairo_stroke(cr);
    }
    /* Outlet edges and the base line through the opening. */
    double xl, xr, px, py, qx, qy;
    sf_silo_outlet(silo, &xl, &xr);
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_set_line_width(cr, line_w);
    const double dashes[] = {4.0};
    cairo_set_dash(cr, dashes, 1, 0.0);
    to_px(&v, xl, 0.0, &px, &py);
    to_px(&v, xr, 0.0, &qx, &qy);
    cairo_move_to(cr, px, py);
    cairo_line_to(cr, qx, qy);
    cairo_stroke(cr);
    cairo_set_dash(cr, NULL, 0, 0.0);
    for (int k = 0; k < 2; k++) {
        to_px(&v, k ? xr : xl, 0.0, &px, &py);
        cairo_move_to(cr, px, py - 0.8 * def.px_per_d);
        cairo_line_to(cr, px, py + 0.8 * def.px_per_d);
        cairo_stroke(cr);
    }
    cairo_restore(cr);

    /* Title. */
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 11.0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    if (def.title) {
        cairo_move_to(cr, 4.0, 15.0);
        cairo_show_text(cr, def.title);
    }
    /* Colour bar: speed in m/s, 0 at the bottom. */
    const double bx = plot_w + 12.0, bw = 16.0;
    const double bh = fmin(300.0, plot_h - 40.0 > 40.0 ? plot_h - 40.0 : 40.0);
    const double by = title_px + 10.0;
    for (int k = 0; k < (int)bh; k++) {
        double rgb[3];
        sf_snapshot_colour(1.0 - (k + 0.5) / bh, rgb);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_rectangle(cr, bx, by + k, bw, 1.0);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1.0);
    cairo_rectangle(cr, bx + 0.5, by + 0.5, bw, bh);
    cairo_stroke(cr);
    cairo_set_font_size(cr, 10.0);
    for (int k = 0; k <= 4; k++) {
        char label[32];
        snprintf(label, sizeof label, "%.3g", vmax * k / 4.0);
        double ty = by + bh * (1.0 - k / 4.0);
        cairo_move_to(cr, bx + bw, ty);
        cairo_line_to(cr, bx + bw + 4.0, ty);
        cairo_stroke(cr);
        cairo_move_to(cr, bx + bw + 6.0, ty + 3.5);
        cairo_show_text(cr, label);
    }
    cairo_move_to(cr, bx - 4.0, by + bh + 16.0);
    cairo_show_text(cr, "speed, m/s");
    cairo_destroy(cr);
    cairo_surface_flush(surf);

    sf_atomic_file *f;
    int rc = sf_atomic_open(path, &f, msg, msg_len);
    if (rc == SF_OK) {
        cairo_status_t st = cairo_surface_write_to_png_stream(surf, write_stream, sf_atomic_stream(f));
        if (st != CAIRO_STATUS_SUCCESS) {
            sf_atomic_abort(f);
            if (msg && msg_len)
                snprintf(msg, msg_len, "%s: PNG encoding failed: %s", path,
                         cairo_status_to_string(st));
            rc = SF_ERR_IO;
        } else {
            rc = sf_atomic_commit(f, msg, msg_len);
        }
    }
    cairo_surface_destroy(surf);
    return rc;
}

int sf_snapshot_write_grains(const sf_silo *silo, const char *path, char *msg, size_t msg_len)
{
    if (!silo || !path) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "grain outlines: missing silo or path");
        return SF_ERR_INVALID;
    }
    static const char *const cols[] = {"grain", "sides", "speed", "x", "y", "r"};
    enum { NCOL = 6 };
    const sf_silo_def *sd = sf_silo_get_def(silo);
    const sf_world *w = sf_silo_world(silo);
    const double d = sd->d;
    const int n = sf_world_body_count(w);
    /* Rows: one per disk, one per polygon vertex. */
    long rows = 0;
    for (int i = 0; i < n; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK || b.is_static)
            continue;
        rows += b.type == SF_SHAPE_DISK ? 1 : b.vertex_count;
    }
    double *v = malloc((size_t)(rows > 0 ? rows : 1) * NCOL * sizeof *v);
    if (!v) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: out of memory", path);
        return SF_ERR_NOMEM;
    }
    long r = 0;
    int grain = 0;
    for (int i = 0; i < n && r < rows; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK || b.is_static)
            continue;
        const double speed = hypot(b.velocity.x, b.velocity.y);
        if (b.type == SF_SHAPE_DISK) {
            double *row = v + r++ * NCOL;
            row[0] = grain, row[1] = 0, row[2] = speed;
            row[3] = b.position.x / d, row[4] = b.position.y / d, row[5] = b.radius / d;
        } else {
            sf_vec2 p[SF_MAX_POLYGON_VERTICES];
            int m = sf_body_world_vertices(&b, p);
            for (int k = 0; k < m && r < rows; k++) {
                double *row = v + r++ * NCOL;
                row[0] = grain, row[1] = m, row[2] = speed;
                row[3] = p[k].x / d, row[4] = p[k].y / d, row[5] = NAN;
            }
        }
        grain++;
    }
    int rc = sf_csv_write_table(path, cols, NCOL, v, (int)r, msg, msg_len);
    free(v);
    return rc;
}
