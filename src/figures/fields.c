/* Field maps from fields.csv: grids averaged over runs, drawn with equal aspect and a colour bar. */
#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figures/page.h"
#include "siloflow/status.h"

static const char *const field_names[SF_FIELD_COUNT] = {"phi", "vx", "vy", "kt", "kr"};

const char *sf_field_name(sf_field_kind k)
{
    return (k >= 0 && k < SF_FIELD_COUNT) ? field_names[k] : "?";
}

void sf_field_grid_free(sf_field_grid *g)
{
    if (!g)
        return;
    free(g->values);
    g->values = NULL;
    g->nx = g->ny = 0;
}

/* One fields.csv laid on its grid: the chosen field and the sample counts per cell. */
typedef struct raw_grid {
    int nx, ny;
    double x0, y0, cell;
    double *value, *samples;
} raw_grid;

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The smallest gap between sorted distinct values (the cell size), or 0. */
static double min_gap(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    double g = HUGE_VAL;
    for (int i = 1; i < n; i++) {
        double d = v[i] - v[i - 1];
        if (d > 1e-9 && d < g)
            g = d;
    }
    return isfinite(g) ? g : 0.0;
}

static int load_raw(const char *path, sf_field_kind kind, raw_grid *out, char *msg, size_t len)
{
    memset(out, 0, sizeof *out);
    sf_table *t = NULL;
    int rc = sf_table_read(path, &t, msg, len);
    if (rc != SF_OK)
        return rc;
    int cx = sf_table_find(t, "x"), cy = sf_table_find(t, "y");
    int cv = sf_table_find(t, sf_field_name(kind)), cs = sf_table_find(t, "samples");
    int n = sf_table_rows(t);
    if (cx < 0 || cy < 0 || cv < 0 || (kind != SF_FIELD_PHI && cs < 0)) {
        sf_page_msg(msg, len, "%s: columns x, y, %s%s are required", path, sf_field_name(kind),
                kind != SF_FIELD_PHI ? ", samples" : "");
        sf_table_free(t);
        return SF_ERR_IO;
    }
    if (n < 1) {
        sf_page_msg(msg, len, "%s: no cells", path);
        sf_table_free(t);
        return SF_ERR_IO;
    }
    double *xs = malloc((size_t)n * sizeof *xs), *ys = malloc((size_t)n * sizeof *ys);
    if (!xs || !ys) {
        free(xs);
        free(ys);
        sf_table_free(t);
        return SF_ERR_NOMEM;
    }
    for (int r = 0; r < n; r++) {
        xs[r] = sf_table_num(t, r, cx);
        ys[r] = sf_table_num(t, r, cy);
        if (!isfinite(xs[r]) || !isfinite(ys[r])) {
            sf_page_msg(msg, len, "%s:%d: cell centre is not a number", path, r + 2);
            free(xs);
            free(ys);
            sf_table_free(t);
            return SF_ERR_IO;
        }
    }
    double gx = min_gap(xs, n), gy = min_gap(ys, n);
    double cell = gx > 0 ? gx : gy;
    if (gx > 0 && gy > 0 && fabs(gx - gy) > 1e-6 * gx) {
        sf_page_msg(msg, len, "%s: cells are %g wide and %g high (square cells expected)", path, gx,
                gy);
        rc = SF_ERR_IO;
    }
    if (cell <= 0)
        cell = 1.0;
    double x0 = xs[0], y0 = ys[0];
    int nx = (int)lround((xs[n - 1] - x0) / cell) + 1;
    int ny = (int)lround((ys[n - 1] - y0) / cell) + 1;
    free(xs);
    free(ys);
    if (rc == SF_OK && ((long)nx * ny > 4000000 || nx < 1 || ny < 1)) {
        sf_page_msg(msg, len, "%s: a grid of %d x %d cells is not plausible", path, nx, ny);
        rc = SF_ERR_IO;
    }
    if (rc != SF_OK) {
        sf_table_free(t);
        return rc;
    }
    out->nx = nx;
    out->ny = ny;
    out->x0 = x0;
    out->y0 = y0;
    out->cell = cell;
    out->value = malloc((size_t)nx * ny * sizeof *out->value);
    out->samples = calloc((size_t)nx * ny, sizeof *out->samples);
    if (!out->value || !out->samples) {
        free(out->value);
        free(out->samples);
        sf_table_free(t);
        return SF_ERR_NOMEM;
    }
    for (long i = 0; i < (long)nx * ny; i++)
        out->value[i] = NAN;
    for (int r = 0; r < n; r++) {
        int i = (int)lround((sf_table_num(t, r, cx) - x0) / cell);
        int j = (int)lround((sf_table_num(t, r, cy) - y0) / cell);
        long k = (long)j * nx + i;
        out->value[k] = sf_table_num(t, r, cv);
        out->samples[k] = cs >= 0 ? sf_table_num(t, r, cs) : 1.0;
        if (!isfinite(out->samples[k]) || out->samples[k] < 0)
            out->samples[k] = 0;
    }
    sf_table_free(t);
    return SF_OK;
}

int sf_field_average(const char *const *paths, int path_count, sf_field_kind kind,
                     sf_field_grid *out, char *msg, size_t msg_len)
{
    if (!out || !paths || path_count < 1 || kind < 0 || kind >= SF_FIELD_COUNT) {
        sf_page_msg(msg, msg_len, "field average: at least one fields.csv and a field are required");
        return SF_ERR_INVALID;
    }
    memset(out, 0, sizeof *out);
    double *sum = NULL, *weight = NULL;
    raw_grid first = {0};
    int rc = SF_OK;
    for (int f = 0; f < path_count && rc == SF_OK; f++) {
        raw_grid g;
        rc = load_raw(paths[f], kind, &g, msg, msg_len);
        if (rc != SF_OK)
            break;
        if (f == 0) {
            first = g;
            first.value = first.samples = NULL;
            sum = calloc((size_t)g.nx * g.ny, sizeof *sum);
            weight = calloc((size_t)g.nx * g.ny, sizeof *weight);
            if (!sum || !weight)
                rc = SF_ERR_NOMEM;
        } else if (g.nx != first.nx || g.ny != first.ny || fabs(g.x0 - first.x0) > 1e-9 ||
                   fabs(g.y0 - first.y0) > 1e-9 || fabs(g.cell - first.cell) > 1e-9) {
            sf_page_msg(msg, msg_len, "%s: its grid (%d x %d cells) differs from that of %s", paths[f],
                    g.nx, g.ny, paths[0]);
            rc = SF_ERR_INVALID;
        }
        for (long i = 0; rc == SF_OK && i < (long)g.nx * g.ny; i++) {
            double v = g.value[i];
            if (!isfinite(v))
                continue;
            double w = kind == SF_FIELD_PHI ? 1.0 : g.samples[i];
            if (w <= 0)
                continue;
            sum[i] += w * v;
            weight[i] += w;
        }
        free(g.value);
        free(g.samples);
    }
    if (rc != SF_OK) {
        free(sum);
        free(weight);
        return rc;
    }
    out->nx = first.nx;
    out->ny = first.ny;
    out->x0 = first.x0;
    out->y0 = first.y0;
    out->cell = first.cell;
    for (long i = 0; i < (long)first.nx * first.ny; i++)
        sum[i] = weight[i] > 0 ? sum[i] / weight[i] : NAN;
    out->values = sum;
    free(weight);
    return SF_OK;
}

void sf_field_range(const sf_field_grid *const *grids, int count, bool symmetric, double *lo,
                    double *hi)
{
    double a = HUGE_VAL, b = -HUGE_VAL;
    for (int g = 0; g < count; g++) {
        if (!grids[g] || !grids[g]->values)
            continue;
        for (long i = 0; i < (long)grids[g]->nx * grids[g]->ny; i++) {
            double v = grids[g]->values[i];
            if (!isfinite(v))
                continue;
            if (v < a)
                a = v;
            if (v > b)
                b = v;
        }
    }
    if (!(b >= a)) {
        a = 0;
        b = 1;
    }
    if (symmetric) {
        double m = fmax(fabs(a), fabs(b));
        a = -m;
        b = m;
    }
    if (!(b > a)) {
        double m = fabs(a) > 0 ? fabs(a) * 0.1 : 1.0;
        a -= m;
        b += m;
    }
    *lo = a;
    *hi = b;
}

/* Widens [lo, hi] a little, to multiples of a fine round step, and picks the colour bar's
 * ticks at a coarser one. */
static void round_range(double *lo, double *hi, double *tick)
{
    double fine = sf_page_round_step(*hi - *lo, 10);
    *lo = floor(*lo / fine + 1e-9) * fine;
    *hi = ceil(*hi / fine - 1e-9) * fine;
    *tick = sf_page_round_step(*hi - *lo, 5);
}

static void set_colormap(bool diverging, double lo, double hi)
{
    if (diverging) {
        /* Blue below zero, white at zero, red above; a one-sided range takes its half. */
        const PLFLT blue[3] = {0.02, 0.19, 0.58}, white[3] = {0.97, 0.97, 0.97},
                    red[3] = {0.70, 0.02, 0.15};
        PLFLT pos[3], r[3], g[3], b[3];
        int n = 0;
        double zero = hi > lo ? -lo / (hi - lo) : 0.5;
        if (zero > 0.0) {
            pos[n] = 0.0, r[n] = blue[0], g[n] = blue[1], b[n] = blue[2], n++;
        }
        pos[n] = fmin(fmax(zero, 0.0), 1.0), r[n] = white[0], g[n] = white[1], b[n] = white[2];
        n++;
        if (zero < 1.0) {
            pos[n] = 1.0, r[n] = red[0], g[n] = red[1], b[n] = red[2], n++;
        }
        plscmap1n(256);
        plscmap1l(1, n, pos, r, g, b, NULL);
    } else {
        /* A perceptually ordered dark-blue to yellow ramp (viridis-like end points). */
        PLFLT pos[5] = {0.0, 0.25, 0.5, 0.75, 1.0};
        PLFLT r[5] = {0.27, 0.23, 0.13, 0.37, 0.99};
        PLFLT g[5] = {0.00, 0.32, 0.57, 0.79, 0.91};
        PLFLT b[5] = {0.33, 0.55, 0.55, 0.38, 0.14};
        plscmap1n(256);
        plscmap1l(1, 5, pos, r, g, b, NULL);
    }
}

/* The part of a panel's grid shown: world box and the rows j0 .. j1 - 1 (rows < 1: none). */
typedef struct shown {
    double wx0, wx1, wy0, wy1;
    int j0, j1;
} shown;

static shown shown_part(const sf_field_panel *p)
{
    const sf_field_grid *g = p->grid;
    shown v;
    v.wx0 = g->x0 - 0.5 * g->cell;
    v.wx1 = g->x0 + (g->nx - 0.5) * g->cell;
    double gy0 = g->y0 - 0.5 * g->cell, gy1 = g->y0 + (g->ny - 0.5) * g->cell;
    double wy0 = isfinite(p->ymin) ? fmax(p->ymin, gy0) : gy0;
    double wy1 = isfinite(p->ymax) ? fmin(p->ymax, gy1) : gy1;
    if (!(wy1 > wy0)) {
        wy0 = gy0;
        wy1 = gy1;
    }
    /* Rows shown: those whose cells overlap [wy0, wy1]. */
    v.j0 = (int)floor((wy0 - gy0) / g->cell + 1e-9);
    v.j1 = (int)ceil((wy1 - gy0) / g->cell - 1e-9);
    if (v.j0 < 0)
        v.j0 = 0;
    if (v.j1 > g->ny)
        v.j1 = g->ny;
    v.wy0 = gy0 + v.j0 * g->cell;
    v.wy1 = gy0 + v.j1 * g->cell;
    return v;
}

/* Sets the viewport of panel k to its map (equal aspect, room for the axes and the colour bar)
 * and returns the height of the room it had, in normalised device units. */
static double map_viewport(const sf_page *page, int k, const shown *v)
{
    double x0, x1, y0, y1, cx, cy;
    sf_page_cell(page, k, &x0, &x1, &y0, &y1);
    sf_page_char_ndc(&cx, &cy);
    /* PLplot's characters scale with the page, so narrow cells could leave no room at all:
     * keep the margins within half the cell. */
    if (16.0 * cx > 0.5 * (x1 - x0))
        cx = 0.5 * (x1 - x0) / 16.0;
    if (7.5 * cy > 0.5 * (y1 - y0))
        cy = 0.5 * (y1 - y0) / 7.5;
    /* Leave room on the right for the colour bar and its numbers. */
    plvpor(x0 + 5.0 * cx, x1 - 11.0 * cx, y0 + 4.0 * cy, y1 - 3.5 * cy);
    plvpas(x0 + 5.0 * cx, x1 - 11.0 * cx, y0 + 4.0 * cy, y1 - 3.5 * cy,
           (v->wy1 - v->wy0) / (v->wx1 - v->wx0));
    return (y1 - 3.5 * cy) - (y0 + 4.0 * cy);
}

static int draw_field(const sf_page *page, int k, const sf_field_panel *p)
{
    const sf_field_grid *g = p->grid;
    const shown v = shown_part(p);
    const double wx0 = v.wx0, wx1 = v.wx1, wy0 = v.wy0, wy1 = v.wy1;
    const int j0 = v.j0, rows = v.j1 - v.j0;
    if (rows < 1)
        return SF_ERR_INVALID;

    double lo = p->vmin, hi = p->vmax, tick = 0.0;
    if (!isfinite(lo) || !isfinite(hi) || !(hi > lo)) {
        const sf_field_grid *gs[1] = {g};
        sf_field_range(gs, 1, p->diverging, &lo, &hi);
    }
    round_range(&lo, &hi, &tick);

    map_viewport(page, k, &v);
    plwind(wx0, wx1, wy0, wy1);

    /* Cells without data show as light grey. */
    plcol0(SF_COL_LIGHT);
    PLFLT bx[4] = {wx0, wx1, wx1, wx0}, by[4] = {wy0, wy0, wy1, wy1};
    plfill(4, bx, by);

    PLFLT **img = NULL;
    plAlloc2dGrid(&img, g->nx, rows);
    if (!img)
        return SF_ERR_NOMEM;
    /* plimagefr leaves out values outside [lo, hi]: that is how missing cells stay grey. */
    double below = lo - (hi - lo) - 1.0;
    for (int i = 0; i < g->nx; i++)
        for (int j = 0; j < rows; j++) {
            double v = g->values[(long)(j + j0) * g->nx + i];
            if (!isfinite(v))
                v = below;
            else if (v < lo)
                v = lo;
            else if (v > hi)
                v = hi;
            img[i][j] = v;
        }
    set_colormap(p->diverging, lo, hi);
    plimagefr((PLFLT_MATRIX)img, g->nx, rows, wx0, wx1, wy0, wy1, lo, hi, lo, hi, NULL, NULL);
    plFree2dGrid(img, g->nx, rows);

    if (p->silo_width > 0) {
        double hw = 0.5 * p->silo_width, ha = 0.5 * fmax(p->aperture, 0.0);
        plcol0(SF_COL_BLACK);
        plwidth(3.0);
        PLFLT lx[3] = {-hw, -hw, -ha}, ly[3] = {wy1, 0.0, 0.0};
        plline(3, lx, ly);
        PLFLT rx[3] = {hw, hw, ha}, ry[3] = {wy1, 0.0, 0.0};
        plline(3, rx, ry);
        plwidth(1.0);
    }
    plcol0(SF_COL_BLACK);
    plbox("bcnst", 0.0, 0, "bcnstv", 0.0, 0);
    plmtex("b", 2.8, 0.5, 0.5, "x/d");
    plmtex("l", 3.2, 0.5, 0.5, "y/d");
    if (p->title)
        plmtex("t", 1.0, 0.5, 0.5, p->title);

    PLINT label_opts[1] = {PL_COLORBAR_LABEL_TOP};
    const char *labels[1] = {p->bar_label ? p->bar_label : ""};
    const char *axis_opts[1] = {"bcvtm"};
    PLFLT ticks[1] = {tick};
    PLINT sub_ticks[1] = {0};
    PLINT n_values[1] = {2};
    PLFLT vals[2] = {lo, hi};
    const PLFLT *values[1] = {vals};
    PLFLT cw, ch;
    /* Plain numbers on the bar ("0.015", not "1.5" under a "(x10^-2)" that PLplot would set
     * over the top tick and shift the bar down by): up to 7 characters a number. */
    PLINT digmax = 0, digits = 0;
    plgyax(&digmax, &digits);
    plsyax(7, 0);
    plcolorbar(&cw, &ch, PL_COLORBAR_IMAGE, PL_POSITION_RIGHT | PL_POSITION_OUTSIDE |
                   PL_POSITION_VIEWPORT, 0.04, 0.0, 0.06, 0.85, SF_COL_WHITE, SF_COL_BLACK, 1,
               0.0, 0.0, 0, 0.0, 1, label_opts, labels, 1, axis_opts, ticks, sub_ticks, n_values,
               (PLFLT_MATRIX)values);
    plsyax(digmax, 0);
    return SF_OK;
}

/* The page height (pixels, at most the page's) at which the maps of a page fill the height of
 * their cells: maps narrower than tall cells left bands of white above and below. Measured on
 * streams of the page's device and size writing nowhere (PLplot's characters, and so the
 * margins, follow the page size, hence a few rounds). */
static int fitted_height(const sf_page *page, const sf_field_panel *panels, int panel_count)
{
    const double ts = page->text_scale > 0 ? page->text_scale : 1.0;
    int h = page->height;
    for (int round = 0; round < 4; round++) {
        PLINT strm = -1;
        plmkstrm(&strm);
        if (strm < 0)
            return h;
        plsdev("pngcairo");
        plsfnam("/dev/null");
        plspage(0.0, 0.0, page->width, h, 0, 0);
        plinit();
        pladv(0);
        plschr(0.0, ts);
        double slack = 1.0;
        for (int k = 0; k < panel_count; k++) {
            const shown v = shown_part(&panels[k]);
            const double room = map_viewport(page, k, &v);
            PLFLT vx0, vx1, vy0, vy1;
            plgvpd(&vx0, &vx1, &vy0, &vy1);
            slack = fmin(slack, room - (vy1 - vy0));
        }
        /* Every row of cells gives up the slack of its panels (the page title keeps its band). */
        double x0, x1, y0, y1;
        sf_page_cell(page, 0, &x0, &x1, &y0, &y1);
        plend1();
        const int cut = (int)floor(slack * h * page->rows / y1);
        if (cut < 4 || h - cut < 100)
            break;
        h -= cut;
    }
    return h;
}

int sf_plot_fields(const char *path, const sf_page *page_in, const sf_field_panel *panels,
                   int panel_count, char *msg, size_t msg_len)
{
    const sf_page *page = page_in;
    if (!panels || panel_count < 1 || !page || panel_count > page->cols * page->rows) {
        sf_page_msg(msg, msg_len, "figure %s: %d panels for a %dx%d grid", path ? path : "?",
                panel_count, page ? page->cols : 0, page ? page->rows : 0);
        return SF_ERR_INVALID;
    }
    for (int k = 0; k < panel_count; k++) {
        const sf_field_grid *g = panels[k].grid;
        if (!g || !g->values || g->nx < 1 || g->ny < 1 || !(g->cell > 0)) {
            sf_page_msg(msg, msg_len, "figure %s: panel %d has no field grid", path, k);
            return SF_ERR_INVALID;
        }
    }
    sf_page fit = *page;
    if (fit.width >= 100 && fit.height >= 100 && fit.width <= 20000 && fit.height <= 20000)
        fit.height = fitted_height(page, panels, panel_count);
    page = &fit;
    int rc = sf_page_open(path, page, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    for (int k = 0; k < panel_count && rc == SF_OK; k++) {
        rc = draw_field(page, k, &panels[k]);
        if (rc != SF_OK)
            sf_page_msg(msg, msg_len, "figure %s: panel %d shows no rows of its grid", path, k);
    }
    if (rc != SF_OK) {
        sf_page_discard();
        return rc;
    }
    return sf_page_close(path, msg, msg_len);
}
