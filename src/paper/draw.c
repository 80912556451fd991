/* Drawing the paper's items from the merged conditions and runs of study folders. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "paper/paper_internal.h"
#include "siloflow/beverloo.h"
#include "siloflow/engine.h"

static void set_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

#define MAX_POINTS 256
#define MAX_SERIES 16

/* A curve being assembled: points sorted by aperture, the rows behind them, an optional fit. */
typedef struct curve {
    int n;
    double x[MAX_POINTS], y[MAX_POINTS], e[MAX_POINTS];
    char label[96];
    int style;
    bool fitted;
    sf_beverloo_result fit;
    double scale; /* kg/s per unit of dimensionless rate */
    double dq[MAX_POINTS], de[MAX_POINTS]; /* dimensionless rate and its error, NAN if absent */
    int rows, clogged_rows; /* conditions found, and those where every run clogged */
    int runs[MAX_POINTS], clogged[MAX_POINTS]; /* runs behind each point, and how many clogged */
} curve;

/* Rows used by an item (indices into data.rows), for the provenance. */
typedef struct used_rows {
    int n;
    int idx[4096];
} used_rows;

static void use_row(used_rows *u, int i)
{
    for (int k = 0; k < u->n; k++)
        if (u->idx[k] == i)
            return;
    if (u->n < (int)(sizeof u->idx / sizeof u->idx[0]))
        u->idx[u->n++] = i;
}

typedef enum rate_kind { RATE_MASS = 0, RATE_PARTICLE = 1 } rate_kind;

static bool near(double a, double b) { return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(b)); }

/* Gathers the points of one condition series. A NAN friction accepts any. */
static void gather(const paper_data *d, const char *shape, const char *match, double friction,
                   rate_kind kind, curve *c, used_rows *u)
{
    c->n = 0;
    c->rows = c->clogged_rows = 0;
    c->scale = NAN;
    for (int i = 0; i < d->row_count; i++) {
        const paper_row *r = &d->rows[i];
        if (strcmp(r->shape, shape) != 0 || !paper_same_match(shape, r->size_match, match))
            continue;
        if (isfinite(friction) && !near(r->friction, friction))
            continue;
        bool dup = false;
        for (int k = 0; k < c->n && !dup; k++)
            dup = near(c->x[k], r->aperture);
        if (dup)
            continue; /* a disk row under another size matching: the same grain */
        use_row(u, i);
        c->rows++;
        double y = kind == RATE_MASS ? r->mass_rate : r->particle_rate;
        double e = kind == RATE_MASS ? r->mass_rate_stderr : r->particle_rate_stderr;
        if (!isfinite(y)) {
            c->clogged_rows++;
            continue;
        }
        if (c->n >= MAX_POINTS)
            continue;
        int k = c->n++;
        while (k > 0 && c->x[k - 1] > r->aperture) {
            c->x[k] = c->x[k - 1];
            c->y[k] = c->y[k - 1];
            c->e[k] = c->e[k - 1];
            c->dq[k] = c->dq[k - 1];
            c->de[k] = c->de[k - 1];
            c->runs[k] = c->runs[k - 1];
            c->clogged[k] = c->clogged[k - 1];
            k--;
        }
        c->x[k] = r->aperture;
        c->y[k] = y;
        c->e[k] = e;
        c->dq[k] = r->rate_dimless;
        c->de[k] = r->rate_dimless_stderr;
        c->runs[k] = r->runs;
        c->clogged[k] = r->clogged;
        if (isfinite(r->rate_scale) && !isfinite(c->scale))
            c->scale = r->rate_scale;
    }
}

/* Beverloo fit of a mass-rate curve, in the dimensionless form the analysis layer takes.
 * Points need a standard error (the fit is weighted); why says what was missing. */
static bool fit_curve(curve *c, char *why, size_t why_len)
{
    c->fitted = false;
    double D[MAX_POINTS], q[MAX_POINTS], e[MAX_POINTS];
    int m = 0;
    for (int i = 0; i < c->n; i++) {
        double qi = c->dq[i], ei = c->de[i];
        /* Older tables without the dimensionless error: scale the dimensional one. */
        if (!isfinite(ei) && isfinite(qi) && qi > 0 && c->y[i] > 0)
            ei = c->e[i] * qi / c->y[i];
        if (!(isfinite(qi) && qi > 0 && isfinite(ei) && ei > 0))
            continue;
        D[m] = c->x[i];
        q[m] = qi;
        e[m] = ei;
        m++;
    }
    if (!isfinite(c->scale) || c->scale <= 0) {
        snprintf(why, why_len, "no fit: the table has no mass_rate_dimensionless");
        return false;
    }
    if (m < 3) {
        snprintf(why, why_len, "no fit: %d aperture(s) with a flow rate and its standard error, "
                               "3 needed",
                 m);
        return false;
    }
    char err[256] = "";
    if (sf_beverloo_fit(D, q, e, (size_t)m, SF_BEVERLOO_FIXED, &c->fit, err, sizeof err) != SF_OK) {
        snprintf(why, why_len, "no fit: %s", err);
        return false;
    }
    c->fitted = true;
    return true;
}

/* Notes on a curve that lacks points or a fit. */
static void note_curve(const curve *c, const char *why, char *notes, size_t len)
{
    if (c->rows == 0)
        paper_append(notes, len, "%s: no condition in the study folders. ", c->label);
    else if (c->n == 0)
        paper_append(notes, len, "%s: every run clogged at all %d aperture(s). ", c->label,
                     c->rows);
    else if (c->clogged_rows > 0)
        paper_append(notes, len, "%s: every run clogged at %d of %d aperture(s). ", c->label,
                     c->clogged_rows, c->rows);
    if (why && why[0] && c->n > 0)
        paper_append(notes, len, "%s: %s. ", c->label, why);
}

/* "no flow: squares, pentagons" for the curves of a panel that have no point. */
static void panel_note(const curve *cs, int count, char *buf, size_t len)
{
    buf[0] = '\0';
    for (int i = 0; i < count; i++)
        if (cs[i].rows > 0 && cs[i].n == 0)
            paper_append(buf, len, "%s%s", buf[0] ? ", " : "every run clogged: ", cs[i].label);
        else if (cs[i].rows == 0)
            paper_append(buf, len, "%s%s", buf[0] ? ", " : "no data: ", cs[i].label);
}

static sf_plot_series to_series(const curve *c, bool join)
{
    sf_plot_series s;
    memset(&s, 0, sizeof s);
    s.label = c->label;
    s.n = c->n;
    s.x = c->x;
    s.y = c->y;
    s.yerr = c->e;
    s.style = c->style;
    s.join = join && !c->fitted;
    if (c->fitted) {
        s.has_fit = true;
        s.fit_scale = c->fit.C * c->scale;
        s.fit_shift = c->fit.k;
        s.fit_exponent = 1.5;
        s.fit_x0 = c->n > 0 ? c->x[0] - 0.7 : c->fit.k;
        s.fit_x1 = c->n > 0 ? c->x[c->n - 1] + 0.5 : c->fit.k + 1;
    }
    return s;
}

static const char *const shapes[5] = {"disk", "triangle", "square", "pentagon", "hexagon"};

/* ---- provenance ----------------------------------------------------------------------------- */

static void add_word(char *list, size_t len, const char *w)
{
    if (!w || !w[0])
        return;
    /* whole-word membership test on a comma-separated list */
    size_t wl = strlen(w);
    for (const char *p = list; (p = strstr(p, w)) != NULL; p += wl) {
        bool start = p == list || p[-1] == ' ';
        bool end = p[wl] == '\0' || p[wl] == ',';
        if (start && end)
            return;
    }
    paper_append(list, len, "%s%s", list[0] ? ", " : "", w);
}

static int cmp_ull(const void *a, const void *b)
{
    unsigned long long x = *(const unsigned long long *)a, y = *(const unsigned long long *)b;
    return (x > y) - (x < y);
}

static void provenance(const paper_data *d, const used_rows *u, const int *runs, int run_count,
                       sf_paper_item_info *info)
{
    /* Runs are those given, or else those matching the rows used. */
    int cap = d->run_count > 0 ? d->run_count : 1;
    int *sel = malloc((size_t)cap * sizeof *sel);
    unsigned long long *seeds = malloc((size_t)cap * sizeof *seeds);
    if (!sel || !seeds) {
        free(sel);
        free(seeds);
        return;
    }
    int n = 0;
    if (runs) {
        for (int i = 0; i < run_count; i++)
            sel[n++] = runs[i];
    } else {
        for (int r = 0; r < d->run_count; r++)
            for (int k = 0; k < u->n; k++)
                if (d->runs[r].complete && paper_run_matches(&d->runs[r], &d->rows[u->idx[k]])) {
                    sel[n++] = r;
                    break;
                }
    }
    info->conditions = runs ? info->conditions : u->n;
    info->runs = 0;
    info->clogged = 0;
    if (n == 0) {
        /* Only a table: its counts are all there is. */
        for (int k = 0; k < u->n; k++) {
            info->runs += d->rows[u->idx[k]].runs;
            info->clogged += d->rows[u->idx[k]].clogged;
        }
        info->run_wall_time = NAN;
        free(sel);
        free(seeds);
        return;
    }
    double wall = 0;
    bool any_wall = false;
    for (int i = 0; i < n; i++) {
        const paper_run *r = &d->runs[sel[i]];
        info->runs++;
        info->clogged += r->clogged ? 1 : 0;
        seeds[i] = r->seed;
        add_word(info->engines, sizeof info->engines, r->engine);
        add_word(info->versions, sizeof info->versions, r->version);
        if (isfinite(r->wall_time)) {
            wall += r->wall_time;
            any_wall = true;
        }
    }
    info->run_wall_time = any_wall ? wall : NAN;
    qsort(seeds, (size_t)n, sizeof *seeds, cmp_ull);
    int distinct = 0;
    info->seeds[0] = '\0';
    for (int i = 0; i < n; i++) {
        if (i > 0 && seeds[i] == seeds[i - 1])
            continue;
        distinct++;
        if (distinct <= 3)
            paper_append(info->seeds, sizeof info->seeds, "%s%llu", distinct > 1 ? ", " : "",
                         seeds[i]);
    }
    if (distinct > 3)
        paper_append(info->seeds, sizeof info->seeds, ", ...");
    info->seed_count = distinct;
    info->seed_min = seeds[0];
    info->seed_max = seeds[n - 1];
    free(sel);
    free(seeds);
}

/* ---- output files --------------------------------------------------------------------------- */

typedef int (*page_fn)(const char *path, sf_plot_format fmt, void *user, char *msg, size_t len);

static int write_formats(const char *out_dir, const char *name, const sf_paper_draw_options *o,
                         page_fn fn, void *user, sf_paper_item_info *info, char *msg, size_t len)
{
    const bool want[3] = {o->png, o->pdf, o->svg};
    for (int f = SF_PLOT_PNG; f <= SF_PLOT_SVG; f++) {
        if (!want[f])
            continue;
        char path[1200];
        snprintf(path, sizeof path, "%s/%s.%s", out_dir, name,
                 sf_plot_format_ext((sf_plot_format)f));
        int rc = fn(path, (sf_plot_format)f, user, msg, len);
        if (rc != SF_OK)
            return rc;
        paper_append(info->files, sizeof info->files, "%s%s.%s", info->files[0] ? " " : "", name,
                     sf_plot_format_ext((sf_plot_format)f));
    }
    return SF_OK;
}

typedef struct curves_job {
    sf_page page;
    const sf_plot_panel *panels;
    int panel_count;
} curves_job;

static int draw_curves_page(const char *path, sf_plot_format fmt, void *user, char *msg,
                            size_t len)
{
    curves_job *j = user;
    sf_page p = j->page;
    p.format = fmt;
    return sf_plot_curves(path, &p, j->panels, j->panel_count, msg, len);
}

static sf_plot_panel empty_panel(const char *title, const char *xl, const char *yl)
{
    sf_plot_panel p;
    memset(&p, 0, sizeof p);
    p.title = title;
    p.xlabel = xl;
    p.ylabel = yl;
    p.xmin = p.xmax = p.ymin = p.ymax = NAN;
    p.legend = true;
    return p;
}

/* ---- Figures 2, 3, 7, 8 ----------------------------------------------------------------------- */

static const char *const QLABEL = "Q (kg/s)";
static const char *const QPLABEL = "Qp (grains/s)";
static const char *const DLABEL = "D/d";

/* The aperture range of every curve of every panel, so panels share their D axis. */
static void shared_x(sf_plot_panel *p, int np)
{
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (int k = 0; k < np; k++)
        for (int s = 0; s < p[k].series_count; s++)
            for (int i = 0; i < p[k].series[s].n; i++) {
                lo = fmin(lo, p[k].series[s].x[i]);
                hi = fmax(hi, p[k].series[s].x[i]);
            }
    if (!(hi >= lo))
        return;
    for (int k = 0; k < np; k++) {
        p[k].xmin = lo - 0.6;
        p[k].xmax = hi + 0.6;
    }
}

/* Rates grow with D, so the upper left stays free for the legend given some headroom. */
static void headroom(sf_plot_panel *p, int np, bool shared)
{
    double all = 0;
    for (int k = 0; k < np; k++) {
        double top = 0;
        for (int s = 0; s < p[k].series_count; s++)
            for (int i = 0; i < p[k].series[s].n; i++) {
                const sf_plot_series *se = &p[k].series[s];
                double e = se->yerr && isfinite(se->yerr[i]) ? se->yerr[i] : 0;
                top = fmax(top, se->y[i] + e);
            }
        p[k].ymin = 0;
        p[k].ymax = top > 0 ? 1.1 * top + 0.06 * top * p[k].series_count : NAN;
        all = fmax(all, p[k].ymax);
    }
    if (shared && all > 0)
        for (int k = 0; k < np; k++)
            p[k].ymax = all;
}

static int fig2(const paper_data *d, const char *out, const sf_paper_draw_options *o,
                sf_paper_item_info *info, used_rows *u, char *msg, size_t len)
{
    curve *c = calloc(5, sizeof *c);
    if (!c)
        return SF_ERR_NOMEM;
    sf_plot_series s[5];
    int ns = 0;
    for (int i = 0; i < 5; i++) {
        curve *cv = &c[i];
        snprintf(cv->label, sizeof cv->label, "%s", paper_shape_label(shapes[i]));
        cv->style = i;
        gather(d, shapes[i], "area", 0.5, RATE_MASS, cv, u);
        char why[300] = "";
        if (cv->n > 0)
            fit_curve(cv, why, sizeof why);
        note_curve(cv, why, info->notes, sizeof info->notes);
        if (cv->n > 0)
            s[ns++] = to_series(cv, true);
    }
    if (ns == 0) {
        free(c);
        set_msg(msg, len, "fig2: no flowing condition with size_match = area, friction = 0.5 in "
                          "the study folders");
        return SF_ERR_INVALID;
    }
    char note[200];
    panel_note(c, 5, note, sizeof note);
    sf_plot_panel p = empty_panel(NULL, DLABEL, QLABEL);
    p.series = s;
    p.series_count = ns;
    p.note = note;
    headroom(&p, 1, false);
    curves_job j = {{SF_PLOT_PNG, 1000, 750, 1, 1, "Same area (mass), μ = 0.5", 0}, &p, 1};
    int rc = write_formats(out, "fig2", o, draw_curves_page, &j, info, msg, len);
    free(c);
    return rc;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int fig3(const paper_data *d, const char *out, const sf_paper_draw_options *o,
                sf_paper_item_info *info, used_rows *u, char *msg, size_t len)
{
    typedef struct fig3_work {
        curve c[5][MAX_SERIES];
        sf_plot_series s[5][MAX_SERIES];
        char titles[5][64], notes[5][200];
    } fig3_work;
    fig3_work *w = calloc(1, sizeof *w);
    if (!w)
        return SF_ERR_NOMEM;
    curve (*c)[MAX_SERIES] = w->c;
    sf_plot_series (*s)[MAX_SERIES] = w->s;
    char (*titles)[64] = w->titles, (*notes)[200] = w->notes;
    sf_plot_panel p[5];
    double mu[MAX_SERIES];
    int nm = 0;
    /* Every friction of the same-area conditions, so each keeps its style across panels. */
    for (int r = 0; r < d->row_count; r++) {
        const paper_row *row = &d->rows[r];
        if (paper_shape_order(row->shape) > 4 ||
            !paper_same_match(row->shape, row->size_match, "area"))
            continue;
        bool seen = false;
        for (int k = 0; k < nm && !seen; k++)
            seen = near(mu[k], row->friction);
        if (!seen && nm < MAX_SERIES)
            mu[nm++] = row->friction;
    }
    if (nm == 0) {
        free(w);
        set_msg(msg, len, "fig3: no same-area condition in the study folders");
        return SF_ERR_INVALID;
    }
    qsort(mu, (size_t)nm, sizeof *mu, cmp_double);
    int any = 0;
    for (int i = 0; i < 5; i++) {
        int ns = 0;
        for (int k = 0; k < nm; k++) {
            curve *cv = &c[i][k];
            snprintf(cv->label, sizeof cv->label, "μ = %g", mu[k]);
            cv->style = k;
            gather(d, shapes[i], "area", mu[k], RATE_MASS, cv, u);
            if (cv->n > 0)
                s[i][ns++] = to_series(cv, true);
            if (cv->rows > 0 && cv->n == 0)
                paper_append(info->notes, sizeof info->notes, "%s, %s: every run clogged. ",
                             paper_shape_label(shapes[i]), cv->label);
        }
        any += ns;
        snprintf(titles[i], sizeof titles[i], "%s", paper_shape_label(shapes[i]));
        notes[i][0] = '\0';
        for (int k = 0; k < nm; k++)
            if (c[i][k].rows > 0 && c[i][k].n == 0)
                paper_append(notes[i], sizeof notes[i], "%s%g",
                             notes[i][0] ? ", " : "every run clogged at μ = ", mu[k]);
        if (ns == 0 && !notes[i][0])
            snprintf(notes[i], sizeof notes[i], "no data");
        p[i] = empty_panel(titles[i], DLABEL, QLABEL);
        p[i].series = s[i];
        p[i].series_count = ns;
        p[i].note = notes[i];
    }
    if (any == 0) {
        free(w);
        set_msg(msg, len, "fig3: every same-area run clogged");
        return SF_ERR_INVALID;
    }
    shared_x(p, 5);
    headroom(p, 5, true);
    curves_job j = {{SF_PLOT_PNG, 1650, 1050, 3, 2, "Same area (mass): friction coefficient μ",
                     0.6},
                    p, 5};
    int rc = write_formats(out, "fig3", o, draw_curves_page, &j, info, msg, len);
    free(w);
    return rc;
}

static const char *const match_words[4][2] = {{"circumradius", "same circumradius"},
                                              {"perimeter", "same perimeter"},
                                              {"area", "same area"},
                                              {"side", "side = d"}};

static int fig7(const paper_data *d, const char *out, const sf_paper_draw_options *o,
                sf_paper_item_info *info, used_rows *u, char *msg, size_t len)
{
    curve *c = calloc(5, sizeof *c);
    if (!c)
        return SF_ERR_NOMEM;
    sf_plot_series s[5];
    int ns = 0;
    for (int i = 0; i < 5; i++) {
        curve *cv = &c[i];
        const char *shape = i == 0 ? "disk" : "triangle";
        const char *match = i == 0 ? "area" : match_words[i - 1][0];
        if (i == 0)
            snprintf(cv->label, sizeof cv->label, "disks");
        else
            snprintf(cv->label, sizeof cv->label, "triangles, %s", match_words[i - 1][1]);
        cv->style = i;
        gather(d, shape, match, 0.5, RATE_MASS, cv, u);
        char why[300] = "";
        if (cv->n > 0)
            fit_curve(cv, why, sizeof why);
        note_curve(cv, why, info->notes, sizeof info->notes);
        if (cv->n > 0) {
            s[ns] = to_series(cv, true);
            /* Every triangle curve keeps the triangle marker; colours tell the sizes apart. */
            s[ns].marker = i == 0 ? 1 : 2;
            ns++;
        }
    }
    if (ns == 0) {
        free(c);
        set_msg(msg, len, "fig7: no flowing disk or triangle condition at friction 0.5");
        return SF_ERR_INVALID;
    }
    char note[300];
    panel_note(c, 5, note, sizeof note);
    sf_plot_panel p = empty_panel(NULL, DLABEL, QLABEL);
    p.series = s;
    p.series_count = ns;
    p.note = note;
    headroom(&p, 1, false);
    curves_job j = {{SF_PLOT_PNG, 1000, 750, 1, 1, "Disks and triangles of four sizes, μ = 0.5", 0},
                    &p, 1};
    int rc = write_formats(out, "fig7", o, draw_curves_page, &j, info, msg, len);
    free(c);
    return rc;
}

static int fig8(const paper_data *d, const char *out, const sf_paper_draw_options *o,
                sf_paper_item_info *info, used_rows *u, char *msg, size_t len)
{
    curve (*c)[5] = calloc(2, sizeof *c);
    curve *tmp = calloc(1, sizeof *tmp);
    if (!c || !tmp) {
        free(c);
        free(tmp);
        return SF_ERR_NOMEM;
    }
    sf_plot_series s[2][5];
    sf_plot_panel p[2];
    char notes[2][200];
    const char *matches[2] = {"circumradius", "perimeter"};
    const char *titles[2] = {"(a) same circumradius", "(b) same perimeter"};
    int total = 0;
    for (int k = 0; k < 2; k++) {
        int ns = 0;
        for (int i = 0; i < 5; i++) {
            curve *cv = &c[k][i];
            snprintf(cv->label, sizeof cv->label, "%s", paper_shape_label(shapes[i]));
            cv->style = i;
            gather(d, shapes[i], matches[k], 0.5, RATE_PARTICLE, cv, u);
            if (cv->rows == 0 || cv->n == 0 || cv->clogged_rows > 0) {
                *tmp = *cv;
                snprintf(tmp->label, sizeof tmp->label, "%.40s by %s", cv->label, matches[k]);
                note_curve(tmp, NULL, info->notes, sizeof info->notes);
            }
            if (cv->n > 0)
                s[k][ns++] = to_series(cv, true);
        }
        panel_note(c[k], 5, notes[k], sizeof notes[k]);
        p[k] = empty_panel(titles[k], DLABEL, QPLABEL);
        p[k].series = s[k];
        p[k].series_count = ns;
        p[k].note = notes[k];
        total += ns;
    }
    free(tmp);
    if (total == 0) {
        free(c);
        set_msg(msg, len, "fig8: no flowing circumradius or perimeter condition at friction 0.5");
        return SF_ERR_INVALID;
    }
    shared_x(p, 2);
    headroom(p, 2, true);
    curves_job j = {{SF_PLOT_PNG, 1600, 700, 2, 1, "Particle flow rate, μ = 0.5", 0}, p, 2};
    int rc = write_formats(out, "fig8", o, draw_curves_page, &j, info, msg, len);
    free(c);
    return rc;
}

/* ---- Table I ---------------------------------------------------------------------------------- */

static void fmt_num(char *buf, size_t len, double v, const char *fmt)
{
    if (isfinite(v))
        snprintf(buf, len, fmt, v);
    else
        buf[0] = '\0';
}

/* Writes OUT/NAME and lists it among the item's files. */
static int write_table(const sf_table *t, const char *out, const char *name,
                       sf_paper_item_info *info, char *msg, size_t len)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", out, name);
    int rc = sf_table_write(t, path, msg, len);
    if (rc == SF_OK)
        paper_append(info->files, sizeof info->files, "%s%s", info->files[0] ? " " : "", name);
    return rc;
}

static int table1(const paper_data *d, const char *out, sf_paper_item_info *info, used_rows *u,
                  char *msg, size_t len)
{
    static const char *const cols[] = {"shape",   "C",       "C_stderr", "k",
                                       "k_stderr", "chi2_dof", "points",  "C_paper",
                                       "k_paper", "C_ratio", "k_ratio", "note"};
    /* Beside the fitted C and k (strongly correlated over a narrow range of D), the measured
     * rate at each aperture against the published curve shows where the two actually differ. */
    static const char *const by_cols[] = {"shape",   "aperture",         "runs",    "clogged",
                                          "Q_dimless", "Q_dimless_stderr", "Q_paper", "Q_ratio"};
    sf_table *t = NULL, *by = NULL;
    int rc = sf_table_create(12, cols, &t);
    if (rc == SF_OK)
        rc = sf_table_create(8, by_cols, &by);
    if (rc != SF_OK) {
        sf_table_free(t);
        set_msg(msg, len, "table1: out of memory");
        return rc;
    }
    int count = 0, any = 0;
    const sf_paper_published *pub = sf_paper_table1_published(&count);
    for (int i = 0; i < count; i++) {
        curve cv;
        memset(&cv, 0, sizeof cv);
        snprintf(cv.label, sizeof cv.label, "%s", paper_shape_label(pub[i].shape));
        gather(d, pub[i].shape, "area", 0.5, RATE_MASS, &cv, u);
        char note[512] = "";
        if (cv.rows == 0)
            snprintf(note, sizeof note, "no condition in the study folders");
        else if (cv.n == 0)
            snprintf(note, sizeof note, "every run clogged at all %d aperture(s)", cv.rows);
        else {
            any++;
            fit_curve(&cv, note, sizeof note);
            if (cv.fitted && cv.clogged_rows > 0)
                snprintf(note, sizeof note, "every run clogged at %d of %d aperture(s)",
                         cv.clogged_rows, cv.rows);
        }
        char f[11][32];
        for (int k = 0; k < 11; k++)
            f[k][0] = '\0';
        if (cv.fitted) {
            fmt_num(f[0], 32, cv.fit.C, "%.4f");
            fmt_num(f[1], 32, cv.fit.C_stderr, "%.4f");
            fmt_num(f[2], 32, cv.fit.k, "%.4f");
            fmt_num(f[3], 32, cv.fit.k_stderr, "%.4f");
            fmt_num(f[4], 32, cv.fit.chi2_dof, "%.3f");
            snprintf(f[5], 32, "%d", cv.fit.points);
            fmt_num(f[8], 32, cv.fit.C / pub[i].C, "%.3f");
            fmt_num(f[9], 32, cv.fit.k / pub[i].k, "%.3f");
        }
        fmt_num(f[6], 32, pub[i].C, "%.2f");
        fmt_num(f[7], 32, pub[i].k, "%.2f");
        if (note[0])
            paper_append(info->notes, sizeof info->notes, "%s: %s. ", cv.label, note);
        const char *row[12] = {pub[i].shape, f[0], f[1], f[2], f[3], f[4], f[5],
                               f[6],         f[7], f[8], f[9], note};
        rc = sf_table_add_row(t, row);
        if (rc != SF_OK)
            break;
        for (int j = 0; j < cv.n && rc == SF_OK; j++) {
            if (!isfinite(cv.dq[j]))
                continue;
            char g[7][32];
            const double D = cv.x[j];
            const double qp = isfinite(pub[i].C) && isfinite(pub[i].k) && D > pub[i].k
                                  ? pub[i].C * pow(D - pub[i].k, 1.5)
                                  : NAN;
            fmt_num(g[0], 32, D, "%g");
            snprintf(g[1], 32, "%d", cv.runs[j]);
            snprintf(g[2], 32, "%d", cv.clogged[j]);
            fmt_num(g[3], 32, cv.dq[j], "%.4f");
            fmt_num(g[4], 32, cv.de[j], "%.4f");
            fmt_num(g[5], 32, qp, "%.4f");
            fmt_num(g[6], 32, cv.dq[j] / qp, "%.3f");
            const char *brow[8] = {pub[i].shape, g[0], g[1], g[2], g[3], g[4], g[5], g[6]};
            rc = sf_table_add_row(by, brow);
        }
        if (rc != SF_OK)
            break;
    }
    if (rc == SF_OK && any == 0) {
        set_msg(msg, len, "table1: no same-area condition at friction 0.5 in the study folders");
        rc = SF_ERR_INVALID;
    }
    if (rc == SF_OK)
        rc = write_table(t, out, "table1.csv", info, msg, len);
    if (rc == SF_OK)
        rc = write_table(by, out, "table1_apertures.csv", info, msg, len);
    sf_table_free(t);
    sf_table_free(by);
    return rc;
}

/* ---- Figures 4 to 6: fields ------------------------------------------------------------------ */

static bool file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

/* Runs behind the field maps of one shape: same area, mu = 0.5, not clogged, with fields.csv,
 * at the aperture closest to 10 d that has any. */
static int field_runs(const paper_data *d, const char *shape, double *aperture, int *sel,
                      int cap)
{
    double best = NAN;
    for (int r = 0; r < d->run_count; r++) {
        const paper_run *run = &d->runs[r];
        char p[1100];
        snprintf(p, sizeof p, "%s/fields.csv", run->dir);
        if (strcmp(run->shape, shape) != 0 || !paper_same_match(shape, run->size_match, "area") ||
            !near(run->friction, 0.5) || !run->complete || run->clogged || !file_exists(p))
            continue;
        if (!isfinite(best) || fabs(run->aperture - 10) < fabs(best - 10))
            best = run->aperture;
    }
    int n = 0;
    if (!isfinite(best))
        return 0;
    for (int r = 0; r < d->run_count && n < cap; r++) {
        const paper_run *run = &d->runs[r];
        char p[1100];
        snprintf(p, sizeof p, "%s/fields.csv", run->dir);
        if (strcmp(run->shape, shape) == 0 && paper_same_match(shape, run->size_match, "area") &&
            near(run->friction, 0.5) && near(run->aperture, best) && run->complete &&
            !run->clogged && file_exists(p))
            sel[n++] = r;
    }
    *aperture = best;
    return n;
}

typedef struct fields_job {
    sf_page page;
    sf_field_panel panels[4];
    int panel_count;
} fields_job;

static int draw_fields_page(const char *path, sf_plot_format fmt, void *user, char *msg,
                            size_t len)
{
    fields_job *j = user;
    sf_page p = j->page;
    p.format = fmt;
    return sf_plot_fields(path, &p, j->panels, j->panel_count, msg, len);
}

static int fields_fig(int item, const paper_data *d, const char *out,
                      const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                      size_t len)
{
    const char *two[2] = {"disk", "triangle"};
    int *sel[2] = {NULL, NULL};
    int nsel[2] = {0, 0};
    double ap[2] = {NAN, NAN};
    int cap = d->run_count > 0 ? d->run_count : 1;
    int rc = SF_OK;
    sf_field_grid grids[4];
    memset(grids, 0, sizeof grids);
    sel[0] = malloc((size_t)cap * sizeof(int));
    sel[1] = malloc((size_t)cap * sizeof(int));
    int *all = malloc((size_t)2 * cap * sizeof(int));
    if (!sel[0] || !sel[1] || !all) {
        rc = SF_ERR_NOMEM;
        goto done;
    }
    for (int s = 0; s < 2; s++) {
        nsel[s] = field_runs(d, two[s], &ap[s], sel[s], cap);
        if (nsel[s] == 0)
            paper_append(info->notes, sizeof info->notes,
                         "%s: no complete unclogged same-area run at mu = 0.5 with fields.csv. ",
                         paper_shape_label(two[s]));
        else if (!near(ap[s], 10))
            paper_append(info->notes, sizeof info->notes, "%s: fields at D = %g d (no D = 10 d). ",
                         paper_shape_label(two[s]), ap[s]);
    }
    if (nsel[0] + nsel[1] == 0) {
        set_msg(msg, len, "%s: no run with fields.csv for disks or triangles (same area, mu = 0.5)",
                sf_paper_item_name(item));
        rc = SF_ERR_INVALID;
        goto done;
    }
    sf_field_kind kinds[2];
    int nk;
    const char *bar[2];
    bool diverging[2];
    if (item == 4) {
        nk = 1;
        kinds[0] = SF_FIELD_PHI;
        bar[0] = "φ";
        diverging[0] = false;
    } else if (item == 5) {
        nk = 2;
        kinds[0] = SF_FIELD_VX;
        kinds[1] = SF_FIELD_VY;
        bar[0] = "vx (m/s)";
        bar[1] = "vy (m/s)";
        diverging[0] = diverging[1] = true;
    } else {
        nk = 2;
        kinds[0] = SF_FIELD_KT;
        kinds[1] = SF_FIELD_KR;
        bar[0] = "kt (J)";
        bar[1] = "kr (J)";
        diverging[0] = diverging[1] = false;
    }
    fields_job j;
    memset(&j, 0, sizeof j);
    char titles[4][96];
    const char *letters = "abcd";
    int np = 0;
    double width = 20;
    for (int s = 0; s < 2; s++)
        if (nsel[s] > 0)
            width = d->runs[sel[s][0]].width;
    for (int k = 0; k < nk; k++) {
        const sf_field_grid *pair[2] = {NULL, NULL};
        int first = np;
        for (int s = 0; s < 2; s++) {
            if (nsel[s] == 0)
                continue;
            const char **paths = malloc((size_t)nsel[s] * sizeof *paths);
            char (*buf)[1100] = malloc((size_t)nsel[s] * sizeof *buf);
            if (!paths || !buf) {
                free(paths);
                free(buf);
                rc = SF_ERR_NOMEM;
                goto done;
            }
            for (int i = 0; i < nsel[s]; i++) {
                snprintf(buf[i], sizeof buf[i], "%s/fields.csv", d->runs[sel[s][i]].dir);
                paths[i] = buf[i];
            }
            rc = sf_field_average(paths, nsel[s], kinds[k], &grids[np], msg, len);
            free(paths);
            free(buf);
            if (rc != SF_OK)
                goto done;
            pair[s] = &grids[np];
            if (near(ap[s], 10))
                snprintf(titles[np], sizeof titles[np], "(%c) %s", letters[np],
                         paper_shape_label(two[s]));
            else
                snprintf(titles[np], sizeof titles[np], "(%c) %s, D = %g d", letters[np],
                         paper_shape_label(two[s]), ap[s]);
            sf_field_panel *fp = &j.panels[np];
            fp->title = titles[np];
            fp->bar_label = bar[k];
            fp->grid = &grids[np];
            fp->diverging = diverging[k];
            fp->silo_width = width;
            fp->aperture = ap[s];
            fp->ymin = NAN;
            fp->ymax = fmin(2.0 * width, 40.0);
            np++;
        }
        /* Shared colour range for the pair, so disks and triangles compare by colour. */
        double lo, hi;
        const sf_field_grid *gs[2];
        int ng = 0;
        for (int s = 0; s < 2; s++)
            if (pair[s])
                gs[ng++] = pair[s];
        /* The colour range of the cells shown (the lowest 40 d), so the dilated zone above
         * the outlet stands out rather than the empty top of the silo. */
        double ymax_shown = fmin(2.0 * width, 40.0);
        lo = HUGE_VAL;
        hi = -HUGE_VAL;
        for (int gi = 0; gi < ng; gi++)
            for (int jy = 0; jy < gs[gi]->ny; jy++) {
                if (gs[gi]->y0 + jy * gs[gi]->cell > ymax_shown)
                    break;
                for (int ix = 0; ix < gs[gi]->nx; ix++) {
                    double v = gs[gi]->values[(long)jy * gs[gi]->nx + ix];
                    if (isfinite(v)) {
                        lo = fmin(lo, v);
                        hi = fmax(hi, v);
                    }
                }
            }
        if (!(hi > lo))
            sf_field_range(gs, ng, diverging[k], &lo, &hi);
        else if (diverging[k]) {
            hi = fmax(fabs(lo), fabs(hi));
            lo = -hi;
        } else if (kinds[k] != SF_FIELD_PHI) {
            lo = 0; /* energies: from rest */
        }
        for (int i = first; i < np; i++) {
            j.panels[i].vmin = lo;
            j.panels[i].vmax = hi;
        }
    }
    j.panel_count = np;
    j.page.format = SF_PLOT_PNG;
    j.page.cols = np;
    j.page.rows = 1;
    j.page.width = np * 430;
    j.page.height = np > 2 ? 720 : 760;
    j.page.text_scale = np > 2 ? 0.7 : 0.9;
    j.page.title = item == 4   ? "Packing fraction, same area, μ = 0.5"
                   : item == 5 ? "Mean velocity, same area, μ = 0.5"
                               : "Mean kinetic energy per grain, same area, μ = 0.5";
    for (int s = 0; s < 2; s++)
        for (int i = 0; i < nsel[s]; i++)
            all[nsel[0] * s + i] = sel[s][i];
    info->conditions = (nsel[0] > 0) + (nsel[1] > 0);
    provenance(d, NULL, all, nsel[0] + nsel[1], info);
    rc = write_formats(out, sf_paper_item_name(item), o, draw_fields_page, &j, info, msg, len);
done:
    for (int i = 0; i < 4; i++)
        sf_field_grid_free(&grids[i]);
    free(sel[0]);
    free(sel[1]);
    free(all);
    if (rc == SF_ERR_NOMEM)
        set_msg(msg, len, "%s: out of memory", sf_paper_item_name(item));
    return rc;
}

/* ---- Figure 1: snapshots ---------------------------------------------------------------------- */

static int fig1(const paper_data *d, const char *out, const sf_paper_draw_options *o,
                sf_paper_item_info *info, char *msg, size_t len)
{
    const char *three[3] = {"disk", "triangle", "square"};
    char paths[3][1100];
    const char *images[3], *captions[3];
    int keep[3], left[3], sel[3], n = 0;
    for (int s = 0; s < 3; s++) {
        int best = -1;
        for (int r = 0; r < d->run_count; r++) {
            const paper_run *run = &d->runs[r];
            char p[1100];
            snprintf(p, sizeof p, "%s/snapshot_mid.png", run->dir);
            if (strcmp(run->shape, three[s]) != 0 || !file_exists(p))
                continue;
            /* Prefer a flowing run of the paper's condition: same area, mu = 0.5, D = 10 d. */
            int score = (!run->clogged ? 8 : 0) +
                        (paper_same_match(three[s], run->size_match, "area") ? 4 : 0) +
                        (near(run->friction, 0.5) ? 2 : 0) + (near(run->aperture, 10) ? 1 : 0);
            int bscore = -1;
            if (best >= 0) {
                const paper_run *b = &d->runs[best];
                bscore = (!b->clogged ? 8 : 0) +
                         (paper_same_match(three[s], b->size_match, "area") ? 4 : 0) +
                         (near(b->friction, 0.5) ? 2 : 0) + (near(b->aperture, 10) ? 1 : 0);
            }
            if (score > bscore)
                best = r;
        }
        if (best < 0) {
            paper_append(info->notes, sizeof info->notes, "%s: no run with snapshot_mid.png. ",
                         paper_shape_label(three[s]));
            continue;
        }
        const paper_run *run = &d->runs[best];
        if (run->clogged)
            paper_append(info->notes, sizeof info->notes,
                         "%s: no flowing run has a snapshot; the one shown clogged. ",
                         paper_shape_label(three[s]));
        snprintf(paths[n], sizeof paths[n], "%s/snapshot_mid.png", run->dir);
        images[n] = paths[n];
        captions[n] = paper_shape_label(three[s]);
        /* The lowest 40 d above the base and the drop below it (see the snapshot's layout). */
        double scale = run->snapshot_scale > 0 ? run->snapshot_scale : 8.0;
        keep[n] = (int)lround(scale * (40.0 + run->removal_depth + 2.0));
        /* The picture without its colour bar: the width and a margin of 1 d each side. */
        left[n] = (int)ceil(scale * (run->width + 2.0));
        sel[n] = best;
        n++;
    }
    if (n == 0) {
        set_msg(msg, len, "fig1: no disk, triangle or square run with snapshot_mid.png "
                          "(output.snapshots = true)");
        return SF_ERR_INVALID;
    }
    /* One colour bar for all when the pictures share their scale, else each keeps its own. */
    double vmax = d->runs[sel[0]].speed_max;
    bool shared = isfinite(vmax) && vmax > 0;
    for (int i = 1; i < n; i++)
        shared = shared && fabs(d->runs[sel[i]].speed_max - vmax) <= 1e-9 * vmax;
    sf_montage_def mdef = {900, keep, shared ? left : NULL, shared ? vmax : 0.0, "speed (m/s)"};
    if (!shared)
        paper_append(info->notes, sizeof info->notes,
                     "the snapshots have different colour scales: each keeps its own bar. ");
    info->conditions = n;
    provenance(d, NULL, sel, n, info);
    int rc = SF_OK;
    char path[1200];
    if (o->png) {
        snprintf(path, sizeof path, "%s/fig1.png", out);
        rc = sf_png_montage(path, images, captions, n, &mdef, msg, len);
        if (rc == SF_OK)
            paper_append(info->files, sizeof info->files, "%sfig1.png", info->files[0] ? " " : "");
    }
    if (rc == SF_OK && o->pdf) {
        snprintf(path, sizeof path, "%s/fig1.pdf", out);
        rc = sf_pdf_montage(path, images, captions, n, &mdef, msg, len);
        if (rc == SF_OK)
            paper_append(info->files, sizeof info->files, "%sfig1.pdf", info->files[0] ? " " : "");
    }
    if (rc == SF_OK && o->svg)
        paper_append(info->notes, sizeof info->notes, "fig1 is drawn as PNG and PDF only. ");
    return rc;
}

/* ---- entry ------------------------------------------------------------------------------------ */

int sf_paper_draw(int item, const char *const *study_dirs, int dir_count, const char *out_dir,
                  const sf_paper_draw_options *opts, sf_paper_item_info *info_out, char *msg,
                  size_t msg_len)
{
    if (item < 1 || item > SF_PAPER_ITEM_COUNT || !out_dir) {
        set_msg(msg, msg_len, "paper: item %d (allowed 1..%d) and an output folder", item,
                SF_PAPER_ITEM_COUNT);
        return SF_ERR_INVALID;
    }
    sf_paper_draw_options o = opts ? *opts : sf_paper_default_draw_options();
    if (!o.png && !o.pdf && !o.svg)
        o.png = true;
    sf_paper_item_info info;
    memset(&info, 0, sizeof info);
    info.item = item;
    info.run_wall_time = NAN;
    paper_data d;
    int rc = paper_data_load(study_dirs, dir_count, &d, msg, msg_len);
    if (rc != SF_OK) {
        if (info_out)
            *info_out = info;
        return rc;
    }
    used_rows *u = calloc(1, sizeof *u);
    if (!u) {
        paper_data_free(&d);
        return SF_ERR_NOMEM;
    }
    switch (item) {
    case 1: rc = fig1(&d, out_dir, &o, &info, msg, msg_len); break;
    case 2: rc = fig2(&d, out_dir, &o, &info, u, msg, msg_len); break;
    case 3: rc = fig3(&d, out_dir, &o, &info, u, msg, msg_len); break;
    case 4:
    case 5:
    case 6: rc = fields_fig(item, &d, out_dir, &o, &info, msg, msg_len); break;
    case 7: rc = fig7(&d, out_dir, &o, &info, u, msg, msg_len); break;
    case 8: rc = fig8(&d, out_dir, &o, &info, u, msg, msg_len); break;
    case SF_PAPER_TABLE1: rc = table1(&d, out_dir, &info, u, msg, msg_len); break;
    }
    if (item == 2 || item == 3 || item == 7 || item == 8 || item == SF_PAPER_TABLE1)
        provenance(&d, u, NULL, 0, &info);
    free(u);
    paper_data_free(&d);
    if (info_out)
        *info_out = info;
    return rc;
}
