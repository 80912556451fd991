/* PNG snapshots of a silo with cairo: true grain shapes coloured by speed, walls, outlet. */
#include <cairo.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/fields.h"
#include "io/draw_internal.h"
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
    sf_io_view v;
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
    cairo_surface_t *surf;
    cairo_t *cr;
    const int rc0 =
        sf_io_canvas(width, height, path, "output.snapshot_scale", &surf, &cr, msg, msg_len);
    if (rc0 != SF_OK)
        return rc0;

    cairo_save(cr);
    cairo_rectangle(cr, 0, title_px, plot_w, plot_h);
    cairo_clip(cr);
    /* Walls, base and gate. */
    const double line_w = fmax(1.0, 0.15 * def.px_per_d);
    sf_io_draw_walls(cr, &v, w, line_w);
    /* Grains. */
    cairo_set_line_width(cr, fmax(0.5, 0.06 * def.px_per_d));
    for (int i = 0; i < n; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK || b.is_static)
            continue;
        double rgb[3];
        sf_snapshot_colour(hypot(b.velocity.x, b.velocity.y) / vmax, rgb);
        sf_io_body_path(cr, &v, &b);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        cairo_stroke(cr);
    }
    /* Outlet edges and the base line through the opening. */
    sf_io_draw_outlet(cr, &v, silo, line_w, def.px_per_d);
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

    int rc = sf_io_write_png(surf, path, msg, msg_len);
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
