/* Figure-1 snapshots drawn as vectors: grains read back from snapshot_mid.csv, coloured by
 * speed, the silo walls, a shared colour bar with round ticks and a length scale (cairo). */
#include <cairo-pdf.h>
#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figures/page.h"
#include "siloflow/engine.h"
#include "siloflow/figures.h"
#include "siloflow/io.h"

/* Layout in units of d (scaled to pixels or points at the end). */
static const double MARGIN = 1.0;       /* beside the silo walls, inside each panel */
static const double GAP = 1.5;          /* between panels */
static const double CAPTION = 3.0;      /* band above the panels for their captions */
static const double FOOT = 4.0;         /* band below the panels for the length scale */
static const double BAR = 7.0;          /* band right of the panels for the colour bar */
static const double FONT = 1.3;         /* caption font size */
static const double SMALL = 1.0;        /* colour bar and scale font size */
static const double WALL = 0.35;        /* wall line width */
static const double OUTLINE = 0.05;     /* grain outline width */
static const double PDF_PT_PER_D = 8.0; /* PDF points per d */
static const double TOP_ROOM = 2.0;     /* shown above the highest grain */

typedef struct loaded {
    sf_table *t;
    int cg, cs, cv, cx, cy, cr;
} loaded;

static int load(const char *path, loaded *l, char *msg, size_t len)
{
    memset(l, 0, sizeof *l);
    int rc = sf_table_read(path, &l->t, msg, len);
    if (rc != SF_OK)
        return rc;
    l->cg = sf_table_find(l->t, "grain");
    l->cs = sf_table_find(l->t, "sides");
    l->cv = sf_table_find(l->t, "speed");
    l->cx = sf_table_find(l->t, "x");
    l->cy = sf_table_find(l->t, "y");
    l->cr = sf_table_find(l->t, "r");
    if (l->cg < 0 || l->cs < 0 || l->cv < 0 || l->cx < 0 || l->cy < 0 || l->cr < 0) {
        sf_page_msg(msg, len, "%s: columns grain, sides, speed, x, y, r are required", path);
        sf_table_free(l->t);
        l->t = NULL;
        return SF_ERR_IO;
    }
    return SF_OK;
}

/* Panel k's left edge, units of d from the page's left. */
static double panel_x(const sf_grains_panel *p, int k)
{
    double x = GAP;
    for (int i = 0; i < k; i++)
        x += p[i].silo_width + 2 * MARGIN + GAP;
    return x;
}

static double panels_height(const sf_grains_panel *p, int count)
{
    double h = 0;
    for (int i = 0; i < count; i++)
        h = fmax(h, p[i].y_max - p[i].y_min);
    return h;
}

static void centred_text(cairo_t *cr, double x, double y, const char *s)
{
    cairo_text_extents_t te;
    cairo_text_extents(cr, s, &te);
    cairo_move_to(cr, x - 0.5 * te.width - te.x_bearing, y);
    cairo_show_text(cr, s);
}

/* One silo: grains, walls and base, the outlet, a frame. (x0, ytop) is its top-left corner. */
static int draw_panel(cairo_t *cr, const sf_grains_panel *p, const loaded *l, double speed_max,
                      double x0, double ytop, char *msg, size_t len)
{
    const double w = p->silo_width + 2 * MARGIN, h = p->y_max - p->y_min;
    /* World (units of d, y up, 0 at the outlet's centre) to page. */
    const double ox = x0 + MARGIN + 0.5 * p->silo_width, oy = ytop + p->y_max;
    cairo_save(cr);
    cairo_rectangle(cr, x0, ytop, w, h);
    cairo_clip(cr);
    cairo_set_line_width(cr, OUTLINE);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    const int rows = sf_table_rows(l->t);
    for (int r = 0; r < rows;) {
        const int sides = (int)lround(sf_table_num(l->t, r, l->cs));
        const double grain = sf_table_num(l->t, r, l->cg);
        const double speed = sf_table_num(l->t, r, l->cv);
        const int n = sides == 0 ? 1 : sides;
        if (sides < 0 || sides > SF_MAX_POLYGON_VERTICES || r + n > rows) {
            cairo_restore(cr);
            sf_page_msg(msg, len, "%s:%d: %d sides (allowed 0 or 3..%d, one row per vertex)",
                    p->grains_csv, r + 2, sides, SF_MAX_POLYGON_VERTICES);
            return SF_ERR_IO;
        }
        for (int k = 1; k < n; k++)
            if (sf_table_num(l->t, r + k, l->cg) != grain) {
                cairo_restore(cr);
                sf_page_msg(msg, len, "%s:%d: grain %g has fewer than its %d vertex rows",
                        p->grains_csv, r + k + 2, grain, sides);
                return SF_ERR_IO;
            }
        cairo_new_path(cr);
        if (sides == 0) {
            cairo_arc(cr, ox + sf_table_num(l->t, r, l->cx), oy - sf_table_num(l->t, r, l->cy),
                      sf_table_num(l->t, r, l->cr), 0, 2 * M_PI);
        } else {
            for (int k = 0; k < n; k++) {
                double px = ox + sf_table_num(l->t, r + k, l->cx);
                double py = oy - sf_table_num(l->t, r + k, l->cy);
                if (k == 0)
                    cairo_move_to(cr, px, py);
                else
                    cairo_line_to(cr, px, py);
            }
            cairo_close_path(cr);
        }
        double rgb[3];
        sf_snapshot_colour(isfinite(speed) ? speed / speed_max : 0.0, rgb);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
        cairo_stroke(cr);
        r += n;
    }
    /* Walls and base, the outlet between them. */
    const double hw = 0.5 * p->silo_width, ha = 0.5 * p->aperture;
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_set_line_width(cr, WALL);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    cairo_move_to(cr, ox - hw - 0.5 * WALL, ytop);
    cairo_line_to(cr, ox - hw - 0.5 * WALL, oy + 0.5 * WALL);
    cairo_line_to(cr, ox - ha, oy + 0.5 * WALL);
    cairo_move_to(cr, ox + ha, oy + 0.5 * WALL);
    cairo_line_to(cr, ox + hw + 0.5 * WALL, oy + 0.5 * WALL);
    cairo_line_to(cr, ox + hw + 0.5 * WALL, ytop);
    cairo_stroke(cr);
    cairo_restore(cr);
    cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
    cairo_set_line_width(cr, 0.08);
    cairo_rectangle(cr, x0, ytop, w, h);
    cairo_stroke(cr);
    return SF_OK;
}

/* The speed scale from 0 to speed_max, ticks at round values. */
static void draw_bar(cairo_t *cr, double x, double ytop, double h, double speed_max,
                     const char *label)
{
    const double bw = 1.2;
    const int steps = 256;
    for (int k = 0; k < steps; k++) {
        double rgb[3];
        sf_snapshot_colour((k + 0.5) / steps, rgb);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_rectangle(cr, x, ytop + h * (1.0 - (double)(k + 1) / steps), bw, h / steps * 1.01);
        cairo_fill(cr);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 0.06);
    cairo_rectangle(cr, x, ytop, bw, h);
    cairo_stroke(cr);
    cairo_set_font_size(cr, SMALL);
    const double step = sf_page_round_step(speed_max, 5);
    for (int k = 0; k * step <= speed_max * (1 + 1e-9); k++) {
        double v = k * step, y = ytop + h * (1.0 - v / speed_max);
        char buf[32];
        snprintf(buf, sizeof buf, "%g", v);
        cairo_move_to(cr, x + bw, y);
        cairo_line_to(cr, x + bw + 0.4, y);
        cairo_stroke(cr);
        cairo_move_to(cr, x + bw + 0.6, y + 0.35 * SMALL);
        cairo_show_text(cr, buf);
    }
    if (label) {
        cairo_move_to(cr, x - 0.3, ytop - 0.8);
        cairo_show_text(cr, label);
    }
}

/* A bar `length` d long with its label, left end at (x, y). */
static void draw_scale(cairo_t *cr, double x, double y, double length)
{
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 0.15);
    cairo_move_to(cr, x, y);
    cairo_line_to(cr, x + length, y);
    cairo_move_to(cr, x, y - 0.4);
    cairo_line_to(cr, x, y + 0.4);
    cairo_move_to(cr, x + length, y - 0.4);
    cairo_line_to(cr, x + length, y + 0.4);
    cairo_stroke(cr);
    char buf[32];
    snprintf(buf, sizeof buf, "%g d", length);
    cairo_set_font_size(cr, SMALL);
    centred_text(cr, x + 0.5 * length, y + 1.5 * SMALL, buf);
}

static void page_size(const sf_grains_panel *p, int count, double *w, double *h)
{
    *w = panel_x(p, count) + BAR;
    *h = CAPTION + panels_height(p, count) + FOOT;
}

static int draw_page(cairo_t *cr, const sf_grains_page *page, const sf_grains_panel *p, int count,
                     const loaded *l, char *msg, size_t len)
{
    double w, h;
    page_size(p, count, &w, &h);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    const double ph = panels_height(p, count);
    for (int k = 0; k < count; k++) {
        const double x0 = panel_x(p, k), pw = p[k].silo_width + 2 * MARGIN;
        const double ytop = CAPTION + ph - (p[k].y_max - p[k].y_min);
        int rc = draw_panel(cr, &p[k], &l[k], page->speed_max, x0, ytop, msg, len);
        if (rc != SF_OK)
            return rc;
        if (p[k].caption) {
            cairo_set_source_rgb(cr, 0, 0, 0);
            cairo_set_font_size(cr, FONT);
            centred_text(cr, x0 + 0.5 * pw, CAPTION - 0.9, p[k].caption);
        }
    }
    draw_bar(cr, panel_x(p, count) + 0.5, CAPTION + 0.15 * ph, 0.7 * ph, page->speed_max,
             page->bar_label);
    if (page->scale_length > 0)
        draw_scale(cr, panel_x(p, 0) + MARGIN, CAPTION + ph + 1.2, page->scale_length);
    return SF_OK;
}

int sf_plot_grains(const char *path, const sf_grains_page *page, const sf_grains_panel *panels,
                   int count, char *msg, size_t msg_len)
{
    if (!path || !page || !panels || count < 1 || count > 8 ||
        (page->format != SF_PLOT_PNG && page->format != SF_PLOT_PDF) || !(page->speed_max > 0) ||
        !(page->px_per_d >= 1 && page->px_per_d <= 100)) {
        sf_page_msg(msg, msg_len,
                "grain figure %s: 1 to 8 panels, PNG or PDF, a speed scale > 0 and 1 to 100 "
                "px per d are required",
                path ? path : "?");
        return SF_ERR_INVALID;
    }
    for (int k = 0; k < count; k++)
        if (!panels[k].grains_csv || !(panels[k].silo_width > 0) ||
            !(panels[k].y_max > panels[k].y_min)) {
            sf_page_msg(msg, msg_len,
                    "grain figure %s: panel %d needs a grain file, a width and a "
                    "height range",
                    path, k);
            return SF_ERR_INVALID;
        }
    loaded *l = calloc((size_t)count, sizeof *l);
    if (!l)
        return SF_ERR_NOMEM;
    int rc = SF_OK;
    for (int k = 0; k < count && rc == SF_OK; k++)
        rc = load(panels[k].grains_csv, &l[k], msg, msg_len);
    /* The panels' heights: at most y_max, down to 2 d above the highest grain of all. */
    sf_grains_panel *fit = calloc((size_t)count, sizeof *fit);
    if (!fit)
        rc = SF_ERR_NOMEM;
    double top = 0;
    for (int k = 0; k < count && rc == SF_OK; k++)
        for (int r = 0; r < sf_table_rows(l[k].t); r++) {
            double rr = sf_table_num(l[k].t, r, l[k].cr);
            top = fmax(top, sf_table_num(l[k].t, r, l[k].cy) + (isfinite(rr) ? rr : 0));
        }
    for (int k = 0; k < count && rc == SF_OK; k++) {
        fit[k] = panels[k];
        if (top + TOP_ROOM < fit[k].y_max)
            fit[k].y_max = fmax(top + TOP_ROOM, fit[k].y_min + 1);
    }
    sf_atomic_file *file = NULL;
    if (rc == SF_OK)
        rc = sf_atomic_open(path, &file, msg, msg_len);
    if (rc == SF_OK) {
        double w, h;
        page_size(fit, count, &w, &h);
        const double s = page->format == SF_PLOT_PNG ? page->px_per_d : PDF_PT_PER_D;
        cairo_surface_t *surf =
            page->format == SF_PLOT_PNG
                ? cairo_image_surface_create(CAIRO_FORMAT_RGB24, (int)ceil(s * w), (int)ceil(s * h))
                : cairo_pdf_surface_create_for_stream(sf_page_cairo_write, sf_atomic_stream(file), s * w,
                                                      s * h);
        cairo_t *cr = cairo_create(surf);
        cairo_scale(cr, s, s);
        rc = draw_page(cr, page, fit, count, l, msg, msg_len);
        cairo_destroy(cr);
        cairo_status_t st;
        if (page->format == SF_PLOT_PNG) {
            st = rc == SF_OK
                     ? cairo_surface_write_to_png_stream(surf, sf_page_cairo_write, sf_atomic_stream(file))
                     : CAIRO_STATUS_SUCCESS;
        } else {
            cairo_surface_finish(surf);
            st = cairo_surface_status(surf);
        }
        cairo_surface_destroy(surf);
        if (rc == SF_OK && st != CAIRO_STATUS_SUCCESS) {
            sf_page_msg(msg, msg_len, "%s: cannot write: %s", path, cairo_status_to_string(st));
            rc = SF_ERR_IO;
        }
        if (rc == SF_OK)
            rc = sf_atomic_commit(file, msg, msg_len);
        else
            sf_atomic_abort(file);
    }
    free(fit);
    for (int k = 0; k < count; k++)
        sf_table_free(l[k].t);
    free(l);
    return rc;
}
