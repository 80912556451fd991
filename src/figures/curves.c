/* Curve panels: markers with error bars, fit lines, legends, labelled axes. */
#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figures/page.h"
#include "siloflow/beverloo.h"
#include "siloflow/status.h"

/* Marker glyphs drawn as text, so the legend shows exactly what the panel shows. */
static const char *const glyphs[] = {"●", "▲", "■", "⬟", "⬢", "◆", "▼", "★"};
/* The same markers hollow: a point from a single run (no error bar). */
static const char *const open_glyphs[] = {"○", "△", "□", "⬠", "⬡", "◇", "▽", "☆"};
#define GLYPH_COUNT ((int)(sizeof glyphs / sizeof glyphs[0]))
/* A condition where every run clogged: a cross in its curve's colour on the x axis (no rate
 * was measured there), never a marker a point could also have. */
static const char *const CLOGGED_GLYPH = "×";
static const double CLOGGED_SIZE = 1.8; /* its size, of the text's (the markers are 1.1) */
/* Clogged marks: several at one x this far apart (a fraction of the x range); the row they
 * make reaches this far above the axis (a fraction of the y range). */
static const double MARK_LIFT = 0.045, MARK_SPREAD = 0.025;
/* The note's lowest line: this much above the marks (fraction of the y range). */
static const double NOTE_LIFT = 0.03;

static int style_color(int style)
{
    int s = style < 0 ? -style : style;
    return SF_COL_SERIES + s % SF_SERIES_COLORS;
}

static const char *style_glyph(int style)
{
    int s = style < 0 ? -style : style;
    return glyphs[s % GLYPH_COUNT];
}

static const char *series_glyph(const sf_plot_series *se)
{
    return style_glyph(se->marker > 0 ? se->marker - 1 : se->style);
}

static const char *series_open_glyph(const sf_plot_series *se)
{
    int s = se->marker > 0 ? se->marker - 1 : se->style;
    return open_glyphs[(s < 0 ? -s : s) % GLYPH_COUNT];
}

static int fit_line(const sf_plot_series *se)
{
    return se->line >= 1 && se->line <= 8 ? se->line : 1;
}

/* The note's lines in the lower right corner (rates grow to the right, the legend holds the
 * upper left), above the clogged marks along the x axis; `lift` is the fraction of the y range
 * the marks take. */
static void draw_note(const char *note, double xmin, double xmax, double ymin, double ymax,
                      double lift)
{
    const char *lines[8];
    size_t lens[8];
    int n = 0;
    for (const char *p = note; *p && n < 8;) {
        size_t l = strcspn(p, "\n");
        lines[n] = p;
        lens[n] = l;
        n++;
        p += l;
        if (*p == '\n')
            p++;
    }
    PLFLT def, ht;
    plgchr(&def, &ht);        /* character height, mm */
    PLFLT mx0, mx1, my0, my1; /* the subpage, mm */
    plgspa(&mx0, &mx1, &my0, &my1);
    PLFLT px0, px1, py0, py1; /* the viewport, normalised */
    plgvpd(&px0, &px1, &py0, &py1);
    /* One line in world units of y: 1.4 character heights of the viewport's height in mm. */
    double vp_mm = (py1 - py0) * (my1 - my0);
    double line = vp_mm > 0 ? 1.4 * ht / vp_mm * (ymax - ymin) : 0.05 * (ymax - ymin);
    double x = xmax - 0.02 * (xmax - xmin);
    double y = ymin + (lift + NOTE_LIFT) * (ymax - ymin) + 0.4 * line;
    for (int i = n - 1; i >= 0; i--) {
        char buf[512];
        snprintf(buf, sizeof buf, "%.*s", (int)lens[i], lines[i]);
        plptex(x, y, 1.0, 0.0, 1.0, buf);
        y += line;
    }
}

static int fit_points(const sf_plot_series *s, int k, double *x, double *y)
{
    double a = s->fit_x0, b = s->fit_x1;
    if (!(b > a))
        return 0;
    if (a <= s->fit_shift)
        a = s->fit_shift;
    int n = 0;
    for (int i = 0; i < k; i++) {
        double xi = a + (b - a) * i / (k - 1);
        if (xi < s->fit_shift)
            continue;
        /* The analysis layer's law, scaled to the panel's unit. */
        double yi = sf_beverloo_eval(s->fit_scale, s->fit_shift, s->fit_exponent, xi);
        if (!isfinite(yi))
            continue;
        x[n] = xi;
        y[n] = yi;
        n++;
    }
    return n;
}

/* A y value in the panel's world units: log10(y) on a log axis (NaN for y <= 0, not drawn). */
static double wy(const sf_plot_panel *p, double y)
{
    if (!p->ylog)
        return y;
    return y > 0.0 ? log10(y) : NAN;
}

typedef struct range {
    double lo, hi;
} range;

static void widen(range *r, double v)
{
    if (!isfinite(v))
        return;
    if (v < r->lo)
        r->lo = v;
    if (v > r->hi)
        r->hi = v;
}

static void panel_limits(const sf_plot_panel *p, double *xmin, double *xmax, double *ymin,
                         double *ymax)
{
    range rx = {HUGE_VAL, -HUGE_VAL}, ry = {HUGE_VAL, -HUGE_VAL};
    double fx[200], fy[200];
    for (int s = 0; s < p->series_count; s++) {
        const sf_plot_series *se = &p->series[s];
        for (int i = 0; i < se->n; i++) {
            if (!isfinite(se->x[i]) || !isfinite(se->y[i]))
                continue;
            widen(&rx, se->x[i]);
            double e = (se->yerr && isfinite(se->yerr[i])) ? se->yerr[i] : 0.0;
            /* on a log axis a bar down to (nearly) zero would stretch the axis by decades: the
             * range holds the points and the bars' tops, the bars' bottoms are cut at it */
            if (!p->ylog)
                widen(&ry, se->y[i] - e);
            widen(&ry, wy(p, se->y[i] + e));
            widen(&ry, wy(p, se->y[i]));
        }
        for (int i = 0; i < se->clogged_n; i++)
            widen(&rx, se->clogged_x[i]);
        if (se->has_fit) {
            int n = fit_points(se, 200, fx, fy);
            for (int i = 0; i < n; i++) {
                widen(&rx, fx[i]);
                widen(&ry, wy(p, fy[i]));
            }
        }
    }
    if (!(rx.hi >= rx.lo)) {
        rx.lo = 0;
        rx.hi = 1;
    }
    if (!(ry.hi >= ry.lo)) {
        ry.lo = 0;
        ry.hi = 1;
    }
    double dx = rx.hi - rx.lo, dy = ry.hi - ry.lo;
    if (dx <= 0)
        dx = fabs(rx.lo) > 0 ? fabs(rx.lo) * 0.2 : 1.0;
    if (dy <= 0)
        dy = fabs(ry.lo) > 0 ? fabs(ry.lo) * 0.2 : 1.0;
    *xmin = isfinite(p->xmin) ? p->xmin : rx.lo - 0.06 * dx;
    *xmax = isfinite(p->xmax) ? p->xmax : rx.hi + 0.06 * dx;
    /* Rates are non-negative: start their axis at zero so curves compare by height (a log
     * axis has no zero: a margin below, in decades). */
    const bool zero = ry.lo >= 0 && !p->ylog;
    *ymin = isfinite(wy(p, p->ymin)) ? wy(p, p->ymin) : (zero ? 0.0 : ry.lo - 0.06 * dy);
    *ymax = isfinite(wy(p, p->ymax)) ? wy(p, p->ymax) : ry.hi + 0.08 * dy;
    if (!(*xmax > *xmin))
        *xmax = *xmin + 1;
    if (!(*ymax > *ymin))
        *ymax = *ymin + 1;
}

/* How many crosses stand at x (within a relative 1e-9), over every series of the panel. */
static int clogged_at(const sf_plot_panel *p, double x)
{
    int all = 0;
    for (int t = 0; t < p->series_count; t++)
        for (int q = 0; q < p->series[t].clogged_n; q++)
            all += fabs(p->series[t].clogged_x[q] - x) <= 1e-9 * fmax(1.0, fabs(x));
    return all;
}

/* The largest spacing of the crosses (in x units) at which each group of crosses at one x,
 * side by side, stays clear of the next group: over every pair of distinct x values a and b,
 * half of each group's width (its count times the spacing) fits in 0.75 of |a - b|, which leaves a gap of at least a quarter of |a - b| between the groups. HUGE_VAL
 * when no two x values carry crosses. */
static double clogged_spread_limit(const sf_plot_panel *p)
{
    double limit = HUGE_VAL;
    for (int s = 0; s < p->series_count; s++)
        for (int i = 0; i < p->series[s].clogged_n; i++) {
            const double a = p->series[s].clogged_x[i];
            if (!isfinite(a))
                continue;
            const int na = clogged_at(p, a);
            for (int t = 0; t < p->series_count; t++)
                for (int q = 0; q < p->series[t].clogged_n; q++) {
                    const double b = p->series[t].clogged_x[q];
                    const double gap = fabs(b - a);
                    if (!isfinite(b) || gap <= 1e-9 * fmax(1.0, fabs(a)))
                        continue;
                    limit = fmin(limit, 1.5 * gap / (na + clogged_at(p, b)));
                }
        }
    return limit;
}

/* Over every curve, so no filled marker hides them: the single-run points (the open marker
 * of their curve, at their place) and the conditions where every run clogged (a cross in their
 * curve's colour on the x axis, side by side when several curves clogged at the same x). */
static void draw_marks(const sf_plot_panel *p, double xmin, double xmax, double ymin,
                       double ymax, double ts)
{
    /* The crosses stand on the axis, their centre 0.36 of their glyph's height above it (the
     * cross is about as tall as a lower-case letter), larger than the markers to be seen; those
     * at one x are a glyph height apart, or the range's MARK_SPREAD where that is wider. Where
     * the groups of neighbouring x values would then run into each other, every cross of the
     * panel shrinks (to no less than half) and moves closer, so that each group stays nearer to
     * its own x than to any other. */
    plschr(0.0, CLOGGED_SIZE * ts);
    PLFLT def, ht, mx0, mx1, my0, my1, px0, px1, py0, py1;
    plgchr(&def, &ht);
    plgspa(&mx0, &mx1, &my0, &my1);
    plgvpd(&px0, &px1, &py0, &py1);
    const double vp_h = (py1 - py0) * (my1 - my0), vp_w = (px1 - px0) * (mx1 - mx0);
    const double glyph = vp_w > 0 ? ht / vp_w * (xmax - xmin) : 0.0;
    double spread = fmin(fmax(MARK_SPREAD * (xmax - xmin), glyph), clogged_spread_limit(p));
    const double shrink = glyph > 0 ? fmin(1.0, fmax(0.5, spread / glyph)) : 1.0;
    spread = fmax(spread, shrink * glyph);
    const double size = CLOGGED_SIZE * shrink;
    const double stand =
        vp_h > 0 ? 0.36 * shrink * ht / vp_h * (ymax - ymin) : 0.02 * (ymax - ymin);
    for (int s = 0; s < p->series_count; s++) {
        const sf_plot_series *se = &p->series[s];
        plcol0(style_color(se->style));
        plschr(0.0, 1.1 * ts);
        for (int i = 0; se->open && i < se->n; i++) {
            double px = se->x[i], py = wy(p, se->y[i]);
            if (se->open[i] && isfinite(px) && isfinite(py))
                plstring(1, &px, &py, series_open_glyph(se));
        }
        plschr(0.0, size * ts);
        for (int i = 0; i < se->clogged_n; i++) {
            double px = se->clogged_x[i];
            if (!isfinite(px))
                continue;
            int before = 0, all = 0;
            for (int t = 0; t < p->series_count; t++)
                for (int q = 0; q < p->series[t].clogged_n; q++)
                    if (fabs(p->series[t].clogged_x[q] - px) <= 1e-9 * fmax(1.0, fabs(px))) {
                        before += t < s;
                        all++;
                    }
            double mx = px + (before - 0.5 * (all - 1)) * spread;
            double py = ymin + stand;
            plstring(1, &mx, &py, CLOGGED_GLYPH);
        }
    }
    plschr(0.0, ts);
}

static void draw_panel(const sf_page *page, int k, const sf_plot_panel *p)
{
    const double ts = page->text_scale > 0 ? page->text_scale : 1.0;
    double cx, cy;
    sf_page_panel_viewport(page, k, 4.5, &cx, &cy);
    double xmin, xmax, ymin, ymax;
    panel_limits(p, &xmin, &xmax, &ymin, &ymax);
    plwind(xmin, xmax, ymin, ymax);
    plcol0(SF_COL_BLACK);
    plwidth(1.0);
    plbox("bcnst", 0.0, 0, p->ylog ? "bcnstvl" : "bcnstv", 0.0, 0);
    if (p->xlabel)
        plmtex("b", 3.0, 0.5, 0.5, p->xlabel);
    if (p->ylabel)
        plmtex("l", 5.5, 0.5, 0.5, p->ylabel);
    if (p->title)
        plmtex("t", 1.0, 0.5, 0.5, p->title);

    double fx[200], fy[200];
    for (int s = 0; s < p->series_count; s++) {
        const sf_plot_series *se = &p->series[s];
        plcol0(style_color(se->style));
        if (se->has_fit) {
            int n = fit_points(se, 200, fx, fy), nf = 0;
            for (int i = 0; i < n; i++)
                if (isfinite(wy(p, fy[i]))) {
                    fx[nf] = fx[i];
                    fy[nf++] = wy(p, fy[i]);
                }
            n = nf;
            plwidth(2.0);
            pllsty(fit_line(se));
            if (n > 1)
                plline(n, fx, fy);
            pllsty(1);
        }
        if (se->n <= 0)
            continue;
        double *xs = malloc((size_t)se->n * sizeof *xs);
        double *ys = malloc((size_t)se->n * sizeof *ys);
        double *lo = malloc((size_t)se->n * sizeof *lo);
        double *hi = malloc((size_t)se->n * sizeof *hi);
        if (!xs || !ys || !lo || !hi) {
            free(xs);
            free(ys);
            free(lo);
            free(hi);
            continue;
        }
        int m = 0, me = 0;
        for (int i = 0; i < se->n; i++) {
            if (!isfinite(se->x[i]) || !isfinite(wy(p, se->y[i])))
                continue;
            xs[m] = se->x[i];
            ys[m] = wy(p, se->y[i]);
            m++;
        }
        if (se->join && m > 1) {
            plwidth(1.0);
            pllsty(2);
            plline(m, xs, ys);
            pllsty(1);
        }
        if (se->yerr) {
            for (int i = 0; i < se->n; i++) {
                if (!isfinite(se->x[i]) || !isfinite(wy(p, se->y[i])) || !isfinite(se->yerr[i]))
                    continue;
                xs[me] = se->x[i];
                /* on a log axis a bar reaching zero or below the panel runs to its bottom */
                const double l = wy(p, se->y[i] - se->yerr[i]);
                lo[me] = isfinite(l) && l > ymin ? l : ymin;
                hi[me] = wy(p, se->y[i] + se->yerr[i]);
                me++;
            }
            plwidth(1.2);
            if (me > 0)
                plerry(me, xs, lo, hi);
            m = 0;
            for (int i = 0; i < se->n; i++) {
                if (!isfinite(se->x[i]) || !isfinite(wy(p, se->y[i])))
                    continue;
                xs[m] = se->x[i];
                m++;
            }
        }
        plschr(0.0, 1.1 * ts);
        for (int i = 0, k = 0; i < se->n; i++) {
            if (!isfinite(se->x[i]) || !isfinite(wy(p, se->y[i])))
                continue;
            double px = xs[k++], py = wy(p, se->y[i]);
            if (!(se->open && se->open[i]))
                plstring(1, &px, &py, series_glyph(se));
        }
        plschr(0.0, ts);
        free(xs);
        free(ys);
        free(lo);
        free(hi);
    }
    draw_marks(p, xmin, xmax, ymin, ymax, ts);
    plwidth(1.0);
    plcol0(SF_COL_BLACK);
    if (p->note && p->note[0]) {
        bool empty = true;
        for (int s = 0; s < p->series_count && empty; s++)
            empty = p->series[s].n == 0 && !p->series[s].has_fit && p->series[s].clogged_n == 0;
        plschr(0.0, 0.75 * ts);
        if (empty)
            plptex(0.5 * (xmin + xmax), 0.5 * (ymin + ymax), 1.0, 0.0, 0.5, p->note);
        else {
            /* Above the row of clogged marks, when there are any. */
            bool marks = false;
            for (int s = 0; s < p->series_count; s++)
                marks = marks || p->series[s].clogged_n > 0;
            double lift = marks ? 2.0 * MARK_LIFT : 0.0;
            draw_note(p->note, xmin, xmax, ymin, ymax, lift);
        }
        plschr(0.0, ts);
    }

    if (!p->legend)
        return;
    /* Upper left; on a log axis (a decaying distribution) upper right, away from the data. */
    /* The open markers explain themselves in the legend, when the panel has any. */
    bool any_clogged = false, any_open = false;
    for (int s = 0; s < p->series_count; s++) {
        any_clogged = any_clogged || p->series[s].clogged_n > 0;
        for (int i = 0; p->series[s].open && i < p->series[s].n; i++)
            any_open = any_open || p->series[s].open[i];
    }
    const char *extra[2], *extra_sym[2];
    int ne = 0;
    if (any_clogged && p->clogged_legend) {
        extra_sym[ne] = CLOGGED_GLYPH;
        extra[ne++] = p->clogged_legend;
    }
    if (any_open && p->open_legend) {
        extra_sym[ne] = open_glyphs[0];
        extra[ne++] = p->open_legend;
    }
    int nl = ne;
    for (int s = 0; s < p->series_count; s++)
        if (p->series[s].label)
            nl++;
    if (nl == 0)
        return;
    PLINT *opt = calloc((size_t)nl, sizeof *opt), *tcol = calloc((size_t)nl, sizeof *tcol);
    PLINT *lcol = calloc((size_t)nl, sizeof *lcol), *lsty = calloc((size_t)nl, sizeof *lsty);
    PLINT *scol = calloc((size_t)nl, sizeof *scol), *snum = calloc((size_t)nl, sizeof *snum);
    PLFLT *lw = calloc((size_t)nl, sizeof *lw), *ss = calloc((size_t)nl, sizeof *ss);
    const char **text = calloc((size_t)nl, sizeof *text), **sym = calloc((size_t)nl, sizeof *sym);
    if (opt && tcol && lcol && lsty && scol && snum && lw && ss && text && sym) {
        int j = 0;
        for (int s = 0; s < p->series_count; s++) {
            const sf_plot_series *se = &p->series[s];
            if (!se->label)
                continue;
            opt[j] =
                ((se->n > 0 || se->clogged_n > 0) ? PL_LEGEND_SYMBOL : 0) |
                ((se->has_fit || se->join || (se->n == 0 && se->clogged_n == 0)) ? PL_LEGEND_LINE
                                                                                 : 0);
            if (opt[j] == 0)
                opt[j] = PL_LEGEND_NONE;
            tcol[j] = SF_COL_BLACK;
            lcol[j] = scol[j] = style_color(se->style);
            lsty[j] = se->has_fit ? fit_line(se) : 2;
            lw[j] = se->has_fit ? 2.0 : 1.0;
            ss[j] = 1.1 * ts;
            snum[j] = 1;
            text[j] = se->label;
            sym[j] = series_glyph(se);
            j++;
        }
        for (int e = 0; e < ne; e++, j++) {
            opt[j] = PL_LEGEND_SYMBOL;
            tcol[j] = SF_COL_BLACK;
            lcol[j] = scol[j] = SF_COL_GREY;
            lsty[j] = 1;
            lw[j] = 1.0;
            ss[j] = (extra_sym[e] == CLOGGED_GLYPH ? CLOGGED_SIZE : 1.1) * ts;
            snum[j] = 1;
            text[j] = extra[e];
            sym[j] = extra_sym[e];
        }
        PLFLT lwid, lhei;
        pllegend(&lwid, &lhei, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
                 (p->ylog ? PL_POSITION_RIGHT : PL_POSITION_LEFT) | PL_POSITION_TOP | PL_POSITION_INSIDE, 0.02, 0.02, 0.08,
                 SF_COL_WHITE, SF_COL_GREY, 1, 0, 0, nl, opt, 0.8, 0.85 * ts, 1.8, 0.0, tcol, text,
                 NULL, NULL, NULL, NULL, lcol, lsty, lw, scol, ss, snum, sym);
    }
    free(opt);
    free(tcol);
    free(lcol);
    free(lsty);
    free(scol);
    free(snum);
    free(lw);
    free(ss);
    free(text);
    free(sym);
}

int sf_plot_curves(const char *path, const sf_page *page, const sf_plot_panel *panels,
                   int panel_count, char *msg, size_t msg_len)
{
    if (!panels || panel_count < 1 || !page || panel_count > page->cols * page->rows) {
        sf_page_msg(msg, msg_len, "figure %s: %d panels for a %dx%d grid", path ? path : "?",
                panel_count, page ? page->cols : 0, page ? page->rows : 0);
        return SF_ERR_INVALID;
    }
    for (int k = 0; k < panel_count; k++)
        for (int s = 0; s < panels[k].series_count; s++) {
            const sf_plot_series *se = &panels[k].series[s];
            if (se->n < 0 || (se->n > 0 && (!se->x || !se->y))) {
                sf_page_msg(msg, msg_len, "figure %s: panel %d series %d has no data arrays", path, k,
                        s);
                return SF_ERR_INVALID;
            }
        }
    int rc = sf_page_open(path, page, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    for (int k = 0; k < panel_count; k++)
        draw_panel(page, k, &panels[k]);
    return sf_page_close(path, msg, msg_len);
}

void sf_size_series(const sf_size_curve *c, double *x, double *y, double *e,
                    sf_plot_series *out)
{
    memset(out, 0, sizeof *out);
    out->label = c->label;
    out->style = c->style;
    out->marker = c->marker;
    out->join = true;
    out->x = x;
    out->y = y;
    out->yerr = e;
    for (int k = 0; k < c->bin_count; k++) {
        const sf_size_bin *b = &c->bins[k];
        if (!(b->width > 0.0) || !(b->n_s > 0.0))
            continue;
        x[out->n] = b->center;
        y[out->n] = b->n_s;
        e[out->n] = b->n_s_se;
        out->n++;
    }
}

int sf_plot_size_distributions(const char *path, const sf_page *page, const sf_plot_panel *panel,
                               const sf_size_curve *curves, int curve_count, char *msg,
                               size_t msg_len)
{
    if (!panel || curve_count < 0 || (curve_count > 0 && !curves)) {
        sf_page_msg(msg, msg_len, "figure %s: no panel or curves", path ? path : "?");
        return SF_ERR_INVALID;
    }
    size_t points = 0;
    for (int c = 0; c < curve_count; c++) {
        if (curves[c].bin_count < 0 || (curves[c].bin_count > 0 && !curves[c].bins)) {
            sf_page_msg(msg, msg_len, "figure %s: size distribution %d has no bins", path, c);
            return SF_ERR_INVALID;
        }
        points += (size_t)curves[c].bin_count;
    }
    sf_plot_series *series = calloc((size_t)curve_count + 1, sizeof *series);
    double *buf = malloc((3 * points + 1) * sizeof *buf);
    if (!series || !buf) {
        free(series);
        free(buf);
        sf_page_msg(msg, msg_len, "figure %s: out of memory", path ? path : "?");
        return SF_ERR_NOMEM;
    }
    double *x = buf, *y = buf + points, *e = buf + 2 * points;
    size_t used = 0;
    for (int c = 0; c < curve_count; c++) {
        sf_size_series(&curves[c], x + used, y + used, e + used, &series[c]);
        used += (size_t)series[c].n;
    }
    sf_plot_panel p = *panel;
    p.series = series;
    p.series_count = curve_count;
    p.ylog = true;
    if (!p.xlabel)
        p.xlabel = "s (grains)";
    if (!p.ylabel)
        p.ylabel = "n#ds#u";
    const int rc = sf_plot_curves(path, page, &p, 1, msg, msg_len);
    free(series);
    free(buf);
    return rc;
}
