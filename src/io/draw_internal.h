/* Drawing helpers shared by the io layer's pictures (cairo): world-to-pixel view, true body
 * shapes, walls and outlet, atomic PNG writing. Internal to src/io. */
#ifndef SILOFLOW_IO_DRAW_INTERNAL_H
#define SILOFLOW_IO_DRAW_INTERNAL_H

#include <cairo.h>
#include <stddef.h>

#include "siloflow/silo.h"

typedef struct sf_io_view {
    double x0, y_top; /* world coordinates of the picture's top-left corner, m */
    double scale;     /* px per m */
    double ox, oy;    /* picture offset in the surface, px */
} sf_io_view;

void sf_io_to_px(const sf_io_view *v, double x, double y, double *px, double *py);
/** The path of a body's true shape (disk, polygon, box or segment). */
void sf_io_body_path(cairo_t *cr, const sf_io_view *v, const sf_body_view *b);
/** Fills every static body (walls, base, gate) in grey. */
void sf_io_draw_walls(cairo_t *cr, const sf_io_view *v, const sf_world *w, double line_w);
/** The outlet: a dashed red line across it and a tick at each edge. */
void sf_io_draw_outlet(cairo_t *cr, const sf_io_view *v, const sf_silo *silo, double line_w,
                       double px_per_d);
/**
 * A white RGB picture of width x height px for path: SF_ERR_INVALID when it exceeds 4e8 px (the
 * message ends with `hint`, what to lower), SF_ERR_NOMEM when cairo cannot make it.
 */
int sf_io_canvas(int width, int height, const char *path, const char *hint,
                 cairo_surface_t **surf, cairo_t **cr, char *msg, size_t msg_len);
/** Writes the surface as a PNG atomically to path. */
int sf_io_write_png(cairo_surface_t *surf, const char *path, char *msg, size_t msg_len);

#endif
