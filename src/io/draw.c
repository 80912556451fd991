/* Drawing helpers shared by the io layer's pictures. */
#include <cairo.h>
#include <math.h>
#include <stdio.h>

#include "io/draw_internal.h"
#include "siloflow/io.h"

void sf_io_to_px(const sf_io_view *v, double x, double y, double *px, double *py)
{
    *px = v->ox + (x - v->x0) * v->scale;
    *py = v->oy + (v->y_top - y) * v->scale;
}

void sf_io_body_path(cairo_t *cr, const sf_io_view *v, const sf_body_view *b)
{
    double px, py;
    switch (b->type) {
    case SF_SHAPE_DISK:
        sf_io_to_px(v, b->position.x, b->position.y, &px, &py);
        cairo_new_sub_path(cr);
        cairo_arc(cr, px, py, b->radius * v->scale, 0.0, 2.0 * M_PI);
        break;
    case SF_SHAPE_POLYGON:
    case SF_SHAPE_BOX: {
        double c = cos(b->angle), s = sin(b->angle);
        for (int i = 0; i < b->vertex_count; i++) {
            double lx = b->vertices[i].x, ly = b->vertices[i].y;
            sf_io_to_px(v, b->position.x + c * lx - s * ly, b->position.y + s * lx + c * ly, &px,
                        &py);
            if (i == 0)
                cairo_move_to(cr, px, py);
            else
                cairo_line_to(cr, px, py);
        }
        cairo_close_path(cr);
        break;
    }
    case SF_SHAPE_SEGMENT: {
        sf_io_to_px(v, b->p1.x, b->p1.y, &px, &py);
        cairo_move_to(cr, px, py);
        sf_io_to_px(v, b->p2.x, b->p2.y, &px, &py);
        cairo_line_to(cr, px, py);
        break;
    }
    }
}

void sf_io_draw_walls(cairo_t *cr, const sf_io_view *v, const sf_world *w, double line_w)
{
    const int n = sf_world_body_count(w);
    for (int i = 0; i < n; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK || !b.is_static)
            continue;
        sf_io_body_path(cr, v, &b);
        cairo_set_source_rgb(cr, 0.35, 0.35, 0.35);
        if (b.type == SF_SHAPE_SEGMENT) {
            cairo_set_line_width(cr, 2.0 * line_w);
            cairo_stroke(cr);
        } else {
            cairo_fill(cr);
        }
    }
}

void sf_io_draw_outlet(cairo_t *cr, const sf_io_view *v, const sf_silo *silo, double line_w,
                       double px_per_d)
{
    double xl, xr, px, py, qx, qy;
    sf_silo_outlet(silo, &xl, &xr);
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_set_line_width(cr, line_w);
    const double dashes[] = {4.0};
    cairo_set_dash(cr, dashes, 1, 0.0);
    sf_io_to_px(v, xl, 0.0, &px, &py);
    sf_io_to_px(v, xr, 0.0, &qx, &qy);
    cairo_move_to(cr, px, py);
    cairo_line_to(cr, qx, qy);
    cairo_stroke(cr);
    cairo_set_dash(cr, NULL, 0, 0.0);
    for (int k = 0; k < 2; k++) {
        sf_io_to_px(v, k ? xr : xl, 0.0, &px, &py);
        cairo_move_to(cr, px, py - 0.8 * px_per_d);
        cairo_line_to(cr, px, py + 0.8 * px_per_d);
        cairo_stroke(cr);
    }
}

int sf_io_canvas(int width, int height, const char *path, const char *hint,
                 cairo_surface_t **surf_out, cairo_t **cr_out, char *msg, size_t msg_len)
{
    *surf_out = NULL;
    *cr_out = NULL;
    if ((double)width * height > 4.0e8) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: picture of %d x %d px is too large; lower %s", path, width,
                     height, hint);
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
    *surf_out = surf;
    *cr_out = cr;
    return SF_OK;
}

static cairo_status_t write_stream(void *closure, const unsigned char *data, unsigned int length)
{
    FILE *s = closure;
    return fwrite(data, 1, length, s) == length ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

int sf_io_write_png(cairo_surface_t *surf, const char *path, char *msg, size_t msg_len)
{
    sf_atomic_file *f;
    int rc = sf_atomic_open(path, &f, msg, msg_len);
    if (rc == SF_OK) {
        cairo_status_t st =
            cairo_surface_write_to_png_stream(surf, write_stream, sf_atomic_stream(f));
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
    return rc;
}
