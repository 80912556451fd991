/* The rate-against-aperture items (Figures 2, 3, 7, 8): one page of curve panels, each curve a
 * condition series picked from the merged study tables, with Beverloo fits where asked. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/item.h"
#include "siloflow/status.h"

/* Layout, units of d on the D axis and fractions of the highest point on the rate axis. */
static const double FIT_LEFT = 0.7;     /* the fit line starts this far left of the first point */
static const double FIT_RIGHT = 0.5;    /* and ends this far right of the last */
static const double AXIS_PAD = 0.6;     /* shared D axes: room beside the outer points */
static const double HEADROOM = 1.1;     /* rate axes: the highest point (with its error) ... */
static const double LEGEND_ROOM = 0.06; /* ... plus this much per legend entry */

static const char *const QLABEL = "Q (kg/s)";
static const char *const QPLABEL = "Qp (grains/s)";
static const char *const DLABEL = "D/d";

static sf_plot_series to_series(const paper_curve *c, bool join)
{
    sf_plot_series s;
    memset(&s, 0, sizeof s);
    s.label = c->label;
    s.n = c->n;
    s.x = c->x;
    s.y = c->y;
    s.yerr = c->e;
    s.style = c->style;
    s.marker = c->marker;
    s.line = c->line;
    s.open = c->single;
    s.clogged_n = c->clogged_n;
    s.clogged_x = c->clogged_x;
    s.join = join && !c->fitted;
    if (c->fitted) {
        s.has_fit = true;
        s.fit_scale = c->fit.C * c->scale;
        s.fit_shift = c->fit.k;
        s.fit_exponent = 1.5;
        s.fit_x0 = c->n > 0 ? c->x[0] - FIT_LEFT : c->fit.k;
        s.fit_x1 = c->n > 0 ? c->x[c->n - 1] + FIT_RIGHT : c->fit.k + 1;
    }
    return s;
}

/* "every run clogged: squares, pentagons" for the curves of a panel that have no point. */
static void panel_note(const paper_curve *cs, int count, char *buf, size_t len)
{
    buf[0] = '\0';
    for (int i = 0; i < count; i++)
        if (cs[i].rows > 0 && cs[i].n == 0)
            paper_append(buf, len, "%s%s", buf[0] ? ", " : "every run clogged: ", cs[i].label);
        else if (cs[i].rows == 0)
            paper_append(buf, len, "%s%s", buf[0] ? ", " : "no data: ", cs[i].label);
}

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
    for (int k = 0; k < np; k++)
        for (int s = 0; s < p[k].series_count; s++)
            for (int i = 0; i < p[k].series[s].clogged_n; i++) {
                lo = fmin(lo, p[k].series[s].clogged_x[i]);
                hi = fmax(hi, p[k].series[s].clogged_x[i]);
            }
    if (!(hi >= lo))
        return;
    for (int k = 0; k < np; k++) {
        p[k].xmin = lo - AXIS_PAD;
        p[k].xmax = hi + AXIS_PAD;
    }
}

/* Rates grow with D, so the upper left stays free for the legend given some headroom. */
static void headroom(sf_plot_panel *p, int np, bool shared)
{
    double all = 0;
    for (int k = 0; k < np; k++) {
        double top = 0;
        bool clogged = false, open = false;
        for (int s = 0; s < p[k].series_count; s++) {
            const sf_plot_series *se = &p[k].series[s];
            for (int i = 0; i < se->n; i++) {
                double e = se->yerr && isfinite(se->yerr[i]) ? se->yerr[i] : 0;
                top = fmax(top, se->y[i] + e);
                open = open || (se->open && se->open[i]);
            }
            clogged = clogged || se->clogged_n > 0;
        }
        /* The legend: one entry per series, and one per kind of mark shown (crosses, open). */
        int entries = p[k].series_count + clogged + open;
        p[k].ymin = 0;
        p[k].ymax = top > 0 ? HEADROOM * top + LEGEND_ROOM * top * entries : NAN;
        all = fmax(all, p[k].ymax);
    }
    if (shared && all > 0)
        for (int k = 0; k < np; k++)
            p[k].ymax = all;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Every friction of the conditions the panels hold, sorted, so each keeps its style across
 * panels. */
static int frictions(const paper_data *d, const paper_curves_def *def, double *mu, int cap)
{
    int nm = 0;
    for (int r = 0; r < d->row_count; r++) {
        const paper_row *row = &d->rows[r];
        bool held = false;
        for (int k = 0; k < def->panel_count && !held; k++)
            held = strcmp(row->shape, def->panels[k].shape) == 0 &&
                   paper_same_match(row->shape, row->size_match, def->panels[k].match);
        if (!held)
            continue;
        bool seen = false;
        for (int k = 0; k < nm && !seen; k++)
            seen = paper_near(mu[k], row->friction);
        if (!seen && nm < cap)
            mu[nm++] = row->friction;
    }
    qsort(mu, (size_t)nm, sizeof *mu, cmp_double);
    return nm;
}

typedef struct curves_work {
    paper_curve c[PAPER_MAX_SERIES];
    sf_plot_series s[PAPER_MAX_SERIES];
    char title[64], note[300];
} curves_work;

typedef struct curves_job {
    sf_page page;
    const sf_plot_panel *panels;
    int panel_count;
} curves_job;

static int draw_page(const char *path, sf_plot_format fmt, void *user, char *msg, size_t len)
{
    curves_job *j = user;
    sf_page p = j->page;
    p.format = fmt;
    return sf_plot_curves(path, &p, j->panels, j->panel_count, msg, len);
}

/* What the caption says, gathered over the panels. */
typedef struct caption_facts {
    const char *fitted[PAPER_MAX_SERIES], *unfitted[PAPER_MAX_SERIES]; /* with points, a fit */
    int nfitted, nunfitted;
    bool clogged_marks, single_points;
    bool patterned_fits; /* a fit line of a size rule other than the same area */
} caption_facts;

/* "a, b and c" ("a; b and c" when a label has a comma of its own). */
static void append_list(char *buf, size_t len, const char *const *labels, int n)
{
    bool commas = false;
    for (int i = 0; i < n; i++)
        commas = commas || strchr(labels[i], ',') != NULL;
    for (int i = 0; i < n; i++)
        paper_append(buf, len, "%s%s",
                     i == 0       ? ""
                     : i == n - 1 ? " and "
                     : commas     ? "; "
                                  : ", ",
                     labels[i]);
}

/* The curves of one panel: the series drawn (points or clogged marks) in w->s; returns how
 * many have points. Notes go in the panel and in info. */
static int fill_panel(const paper_curves_def *def, const paper_panel_def *pd, const paper_data *d,
                      const double *mu, int nm, curves_work *w, int *series_out,
                      caption_facts *facts, sf_paper_item_info *info, paper_used *u)
{
    int ns = 0, with_points = 0;
    bool marks = false, singles = false;
    int count = def->by_friction ? nm : def->series_count;
    for (int i = 0; i < count; i++) {
        paper_curve *cv = &w->c[i];
        const char *shape = pd->shape, *match = pd->match;
        double friction = PAPER_FRICTION;
        const char *label = NULL;
        if (!def->by_friction) {
            const paper_series_def *sd = &def->series[i];
            shape = sd->shape ? sd->shape : shape;
            match = sd->match ? sd->match : match;
            label = sd->label;
        }
        /* The condition's look of every figure; a page of frictions colours by friction (the
         * marker still tells the shape). */
        const sf_look look = paper_look(shape, match);
        cv->marker = look.marker;
        cv->line = look.line;
        cv->style = look.style;
        if (def->by_friction) {
            friction = mu[i];
            cv->style = paper_friction_style(friction, i);
            snprintf(cv->label, sizeof cv->label, "μ = %g", friction);
        } else {
            snprintf(cv->label, sizeof cv->label, "%s",
                     label ? label : def->by_rule ? look.label : look.shape_label);
        }
        paper_gather(d, shape, match, friction, def->rate, cv, u);
        char why[300] = "";
        if (def->fit && cv->n > 0)
            paper_fit_curve(cv, why, sizeof why);
        if (def->by_friction) {
            if (cv->rows > 0 && cv->n == 0)
                paper_append(info->notes, sizeof info->notes, "%s, %s: every run clogged. ",
                             paper_shape_label(shape), cv->label);
        } else {
            char label[160];
            if (def->panel_count > 1 && pd->match)
                snprintf(label, sizeof label, "%.40s by %s", cv->label, pd->match);
            else
                snprintf(label, sizeof label, "%s", cv->label);
            paper_note_curve(cv, label, why, info->notes, sizeof info->notes);
        }
        if (cv->n > 0 || cv->clogged_n > 0) {
            w->s[ns] = to_series(cv, true);
            paper_record_series(info, shape, match, def->by_friction ? friction : NAN, &w->s[ns]);
            ns++;
        }
        with_points += cv->n > 0;
        marks = marks || cv->clogged_n > 0;
        for (int k = 0; k < cv->n; k++)
            singles = singles || cv->single[k];
        if (def->fit && cv->n > 0) {
            facts->patterned_fits = facts->patterned_fits || (cv->fitted && cv->line > 1);
            if (cv->fitted && facts->nfitted < PAPER_MAX_SERIES)
                facts->fitted[facts->nfitted++] = cv->label;
            else if (!cv->fitted && facts->nunfitted < PAPER_MAX_SERIES)
                facts->unfitted[facts->nunfitted++] = cv->label;
        }
    }
    facts->clogged_marks = facts->clogged_marks || marks;
    facts->single_points = facts->single_points || singles;
    *series_out = ns;
    w->note[0] = '\0';
    if (def->by_friction) {
        for (int k = 0; k < nm; k++)
            if (w->c[k].rows > 0 && w->c[k].n == 0)
                paper_append(w->note, sizeof w->note, "%s%g",
                             w->note[0] ? ", " : "every run clogged at μ = ", mu[k]);
        if (ns == 0 && !w->note[0])
            snprintf(w->note, sizeof w->note, "no data");
    } else {
        panel_note(w->c, count, w->note, sizeof w->note);
    }
    return with_points;
}

/* The caption from what was drawn: which curves got a fit, what the marks mean. */
static void build_caption(const paper_item *it, const double *mu, int nm, const caption_facts *f,
                          sf_paper_item_info *info)
{
    const paper_curves_def *def = it->curves;
    char *c = info->caption;
    const size_t len = sizeof info->caption;
    snprintf(c, len, "%s", it->rec.caption);
    if (def->by_friction) {
        paper_append(c, len, " Friction coefficients run: μ = ");
        for (int k = 0; k < nm; k++)
            paper_append(c, len, "%s%g", k == 0 ? "" : k == nm - 1 ? " and " : ", ", mu[k]);
        paper_append(c, len, ".");
    }
    paper_append(c, len, " Error bars: standard error over the runs that did not clog.");
    if (def->fit && f->nfitted > 0) {
        paper_append(c, len, " %s: fits of Q = C ρ √g (D − k d)^(3/2)%s",
                     f->patterned_fits ? "Thick lines" : "Solid lines",
                     def->by_rule ? "" : " (Table I)");
        if (f->nunfitted > 0) {
            paper_append(c, len, " for ");
            append_list(c, len, f->fitted, f->nfitted);
        }
        if (f->patterned_fits)
            paper_append(c, len, ", solid for disks and the same area, one dash pattern per other "
                                 "size rule");
        paper_append(c, len, ".");
    }
    if (f->nunfitted > 0) {
        paper_append(c, len, " Dashed lines join the points of ");
        append_list(c, len, f->unfitted, f->nunfitted);
        paper_append(c, len, " (too few apertures with an error bar for a fit).");
    } else if (!def->fit) {
        paper_append(c, len, " Dashed lines join the points.");
    }
    if (f->clogged_marks)
        paper_append(c, len,
                     " Crosses on the D axis: conditions where every run clogged (no rate).");
    if (f->single_points)
        paper_append(c, len,
                     " Open markers: points from a single unclogged run (no error bar).");
}

int paper_draw_curves(const paper_item *it, const paper_data *d, const char *out,
                      const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                      char *msg, size_t len)
{
    const paper_curves_def *def = it->curves;
    double mu[PAPER_MAX_SERIES];
    int nm = 0;
    if (def->by_friction) {
        nm = frictions(d, def, mu, PAPER_MAX_SERIES);
        if (nm == 0) {
            paper_set_msg(msg, len, "%s: no same-area condition in the study folders",
                          it->rec.name);
            return SF_ERR_INVALID;
        }
    }
    curves_work *w = calloc((size_t)def->panel_count, sizeof *w);
    sf_plot_panel *p = calloc((size_t)def->panel_count, sizeof *p);
    if (!w || !p) {
        free(w);
        free(p);
        return SF_ERR_NOMEM;
    }
    int total = 0;
    caption_facts facts;
    memset(&facts, 0, sizeof facts);
    for (int k = 0; k < def->panel_count; k++) {
        const paper_panel_def *pd = &def->panels[k];
        int ns = 0;
        total += fill_panel(def, pd, d, mu, nm, &w[k], &ns, &facts, info, u);
        const char *title = NULL;
        if (pd->title) {
            snprintf(w[k].title, sizeof w[k].title, "%s", pd->title);
            title = w[k].title;
        }
        p[k].title = title;
        p[k].xlabel = DLABEL;
        p[k].ylabel = def->rate == PAPER_RATE_MASS ? QLABEL : QPLABEL;
        p[k].xmin = p[k].xmax = p[k].ymin = p[k].ymax = NAN;
        p[k].legend = true;
        p[k].series = w[k].s;
        p[k].series_count = ns;
        p[k].note = w[k].note;
        /* What the crosses and the open markers mean, in the panel's legend. */
        p[k].clogged_legend = "all runs clogged";
        p[k].open_legend = "one run only";
    }
    int rc = SF_OK;
    if (total == 0) {
        paper_set_msg(msg, len, "%s: %s", it->rec.name, def->empty);
        rc = SF_ERR_INVALID;
    } else {
        if (def->shared_axes)
            shared_x(p, def->panel_count);
        headroom(p, def->panel_count, def->shared_axes);
        build_caption(it, mu, nm, &facts, info);
        curves_job j = {def->page, p, def->panel_count};
        rc = paper_write_formats(out, it->rec.name, o, draw_page, &j, info, msg, len);
    }
    free(w);
    free(p);
    return rc;
}
