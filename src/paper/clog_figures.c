/* The clogging paper's figures of avalanche statistics: size distributions n_s (semi-log),
 * quantities against the aperture (ln(<s> + 1) against D^2, J_50, side-to-side fraction, arch
 * size) and box plots of the arches, each a page of panels with the same series, pooled over
 * the runs of each condition. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/clog.h"
#include "siloflow/analysis.h"
#include "siloflow/avalanches.h"
#include "siloflow/status.h"

#define MAX_PANELS 4
#define MAX_SERIES 8
#define MAX_BINS 24

/* Everything one page holds while it is drawn. */
typedef struct page_state {
    const clog_figure_def *f;
    bool boxes;
    sf_plot_panel panels[MAX_PANELS];
    sf_plot_series series[MAX_PANELS][MAX_SERIES];
    sf_box_panel box_panels[MAX_PANELS];
    sf_box box[MAX_PANELS][MAX_SERIES];
    clog_pool pools[MAX_PANELS][MAX_SERIES]; /* kept for the box values */
    double x[MAX_PANELS][MAX_SERIES][CLOG_MAX_APERTURES];
    double y[MAX_PANELS][MAX_SERIES][CLOG_MAX_APERTURES];
    double e[MAX_PANELS][MAX_SERIES][CLOG_MAX_APERTURES];
    sf_size_bin bins[MAX_PANELS][MAX_SERIES][MAX_BINS];
    char title[MAX_PANELS][192];
    char label[MAX_PANELS][MAX_SERIES][160];
    char note[MAX_PANELS][512];
    char absent[512]; /* series with nothing to draw in some panel */
} page_state;

const char *clog_series_label(const clog_series_def *s)
{
    return s->label ? s->label : paper_shape_label(s->shape);
}

static bool is_box(clog_quantity q)
{
    return q == CLOG_ASPECT || q == CLOG_YCM;
}

/* Mean and standard error of the finite values. */
static double finite_mean(const double *v, int n, double *se)
{
    double *w = malloc((size_t)(n > 0 ? n : 1) * sizeof *w);
    size_t m = 0;
    for (int i = 0; w && i < n; i++)
        if (isfinite(v[i]))
            w[m++] = v[i];
    const double mean = m ? sf_mean(w, m) : NAN;
    *se = m > 1 ? sf_stderr_mean(w, m) : NAN;
    free(w);
    return mean;
}

/* The point of one condition for a quantity against D; NAN when undefined. */
static double value_of(clog_quantity q, const clog_pool *p, double *err)
{
    *err = NAN;
    if (p->n == 0)
        return NAN;
    sf_size_summary s;
    switch (q) {
    case CLOG_LN_MEAN:
        if (sf_size_summary_of(p->size, p->cens, (size_t)p->n, SF_AVALANCHE_J_N, &s) != SF_OK ||
            !isfinite(s.mean))
            return NAN;
        *err = s.mean_se / (s.mean + 1.0);
        return log(s.mean + 1.0);
    case CLOG_J50:
        if (sf_size_summary_of(p->size, p->cens, (size_t)p->n, SF_AVALANCHE_J_N, &s) != SF_OK)
            return NAN;
        *err = s.J_se;
        return s.J;
    case CLOG_SIDE:
        return finite_mean(p->side, p->n, err);
    case CLOG_ARCH_SIZE:
        return finite_mean(p->arch, p->n, err);
    default:
        return NAN;
    }
}

static void axis_labels(clog_quantity q, const char **x, const char **y)
{
    *x = "D/d";
    switch (q) {
    case CLOG_NS:
        *x = "s (grains)";
        *y = "n#ds#u";
        break;
    case CLOG_LN_MEAN:
        *x = "(D/d)#u2#d";
        *y = "ln(<s> + 1)";
        break;
    case CLOG_J50:
        *y = "J#d50#u";
        break;
    case CLOG_SIDE:
        *y = "side-to-side contact fraction";
        break;
    case CLOG_ARCH_SIZE:
        *y = "mean arch size (grains)";
        break;
    case CLOG_ASPECT:
        *y = "arch aspect ratio";
        break;
    case CLOG_YCM:
        *y = "arch y#dcm#u / d";
        break;
    }
}

/* A series with nothing to draw: named in the panel and in the item's notes. */
static void missing(page_state *st, int k, sf_paper_item_info *info, const char *what,
                    const clog_series_def *sd)
{
    paper_append(st->note[k], sizeof st->note[k], "%s%s: %s", st->note[k][0] ? "\n" : "", what,
                 clog_series_label(sd));
    (void)info;
    const char *label = clog_series_label(sd);
    if (!strstr(st->absent, label))
        paper_append(st->absent, sizeof st->absent, "%s%s", st->absent[0] ? ", " : "", label);
}

/* One curve panel of a quantity against D: every aperture the series has. */
static int build_curves(page_state *st, int k, const paper_data *d, clog_used *u,
                        sf_paper_item_info *info)
{
    const clog_figure_def *f = st->f;
    const clog_panel_def *pd = &f->panels[k];
    for (int s = 0; s < f->series_count; s++) {
        const clog_series_def *sd = &f->series[s];
        sf_plot_series *se = &st->series[k][s];
        double ap[CLOG_MAX_APERTURES];
        int na = clog_apertures(d, sd->shape, sd->match, pd->restart, ap, CLOG_MAX_APERTURES);
        for (int a = 0; a < na; a++) {
            clog_pool p;
            int rc = clog_pool_gather(d, sd->shape, sd->match, pd->restart, ap[a], &p, info->notes,
                                      sizeof info->notes);
            if (rc == SF_OK)
                rc = clog_use(u, &p);
            double err, v = rc == SF_OK ? value_of(pd->q, &p, &err) : NAN;
            clog_pool_free(&p);
            if (rc != SF_OK)
                return rc;
            if (!isfinite(v))
                continue;
            st->x[k][s][se->n] = pd->q == CLOG_LN_MEAN ? ap[a] * ap[a] : ap[a];
            st->y[k][s][se->n] = v;
            st->e[k][s][se->n] = err;
            se->n++;
        }
        se->x = st->x[k][s];
        se->y = st->y[k][s];
        se->yerr = st->e[k][s];
        se->join = true;
        if (se->n == 0)
            missing(st, k, info, "no runs", sd);
    }
    return SF_OK;
}

/* One panel of size distributions at the aperture nearest the paper's, on common bins. */
static int build_distributions(page_state *st, int k, const paper_data *d, clog_used *u,
                               sf_paper_item_info *info)
{
    const clog_figure_def *f = st->f;
    const clog_panel_def *pd = &f->panels[k];
    clog_pool *pools = st->pools[k];
    double used_ap[MAX_SERIES];
    double smax = 0.0;
    for (int s = 0; s < f->series_count; s++) {
        const clog_series_def *sd = &f->series[s];
        used_ap[s] = clog_nearest_aperture(d, sd->shape, sd->match, pd->restart, CLOG_NS_APERTURE);
        memset(&pools[s], 0, sizeof pools[s]);
        if (!isfinite(used_ap[s]))
            continue;
        int rc = clog_pool_gather(d, sd->shape, sd->match, pd->restart, used_ap[s], &pools[s],
                                  info->notes, sizeof info->notes);
        if (rc == SF_OK)
            rc = clog_use(u, &pools[s]);
        if (rc != SF_OK)
            return rc;
        for (int i = 0; i < pools[s].n; i++)
            if (!pools[s].cens[i])
                smax = fmax(smax, pools[s].size[i]);
    }
    /* One bin per size up to 24 sizes, else 24 equal bins from 0 past the largest size. */
    const double top = smax + 1.0;
    const size_t nb = top <= MAX_BINS ? (size_t)top : MAX_BINS;
    double edges[MAX_BINS + 1];
    if (sf_size_edges(0.0, top, nb, false, edges) != SF_OK)
        return SF_ERR_INVALID;
    double first = NAN;
    bool differ = false;
    for (int s = 0; s < f->series_count; s++) {
        const clog_series_def *sd = &f->series[s];
        sf_plot_series *se = &st->series[k][s];
        snprintf(st->label[k][s], sizeof st->label[k][s], "%s", clog_series_label(sd));
        if (pools[s].n - pools[s].censored <= 0) {
            missing(st, k, info, "no avalanches", sd);
            continue;
        }
        if (!isfinite(first))
            first = used_ap[s];
        else if (!paper_near(first, used_ap[s]))
            differ = true;
        int rc = sf_size_distribution(pools[s].size, pools[s].cens, (size_t)pools[s].n, edges, nb,
                                      st->bins[k][s], NULL);
        if (rc != SF_OK)
            return rc;
        sf_size_curve c = {st->label[k][s], se->style, st->bins[k][s], (int)nb, se->marker};
        sf_size_series(&c, st->x[k][s], st->y[k][s], st->e[k][s], se);
    }
    for (int s = 0; differ && s < f->series_count; s++)
        if (isfinite(used_ap[s]))
            paper_append(st->label[k][s], sizeof st->label[k][s], " (D = %g d)", used_ap[s]);
    if (isfinite(first) && !differ)
        paper_append(st->title[k], sizeof st->title[k], ", D = %g d", first);
    if (isfinite(first) && (differ || !paper_near(first, CLOG_NS_APERTURE)))
        paper_append(info->notes, sizeof info->notes,
                     "%s: n_s at the aperture nearest to the paper's D = %g d that has runs. ",
                     pd->title, CLOG_NS_APERTURE);
    st->panels[k].ylog = true;
    return SF_OK;
}

/* One panel of box plots of an arch descriptor at the aperture nearest the paper's. */
static int build_boxes(page_state *st, int k, const paper_data *d, clog_used *u,
                       sf_paper_item_info *info)
{
    const clog_figure_def *f = st->f;
    const clog_panel_def *pd = &f->panels[k];
    double first = NAN;
    bool differ = false;
    for (int s = 0; s < f->series_count; s++) {
        const clog_series_def *sd = &f->series[s];
        clog_pool *p = &st->pools[k][s];
        memset(p, 0, sizeof *p);
        const double ap =
            clog_nearest_aperture(d, sd->shape, sd->match, pd->restart, CLOG_BOX_APERTURE);
        snprintf(st->label[k][s], sizeof st->label[k][s], "%s", clog_series_label(sd));
        sf_box *b = &st->box[k][s];
        b->label = st->label[k][s];
        b->style = paper_look(sd->shape, sd->match).style;
        if (!isfinite(ap)) {
            missing(st, k, info, "no runs", sd);
            continue;
        }
        int rc = clog_pool_gather(d, sd->shape, sd->match, pd->restart, ap, p, info->notes,
                                  sizeof info->notes);
        if (rc == SF_OK)
            rc = clog_use(u, p);
        if (rc != SF_OK)
            return rc;
        b->values = pd->q == CLOG_ASPECT ? p->aspect : p->ycm;
        b->n = p->n;
        if (!isfinite(first))
            first = ap;
        else if (!paper_near(first, ap))
            differ = true;
        if (differ)
            paper_append(st->label[k][s], sizeof st->label[k][s], " (D = %g)", ap);
    }
    if (isfinite(first) && !differ)
        paper_append(st->title[k], sizeof st->title[k], ", D = %g d", first);
    if (isfinite(first) && (differ || !paper_near(first, CLOG_BOX_APERTURE)))
        paper_append(info->notes, sizeof info->notes,
                     "%s: arches at the aperture nearest to the paper's D = %g d that has runs. ",
                     pd->title, CLOG_BOX_APERTURE);
    sf_box_panel *bp = &st->box_panels[k];
    const char *xl;
    axis_labels(pd->q, &xl, &bp->ylabel);
    bp->title = st->title[k];
    bp->box_count = f->series_count;
    bp->boxes = st->box[k];
    bp->ymin = bp->ymax = NAN;
    bp->note = st->note[k][0] ? st->note[k] : NULL;
    return SF_OK;
}

static int draw_page(const char *path, sf_plot_format fmt, void *user, char *msg, size_t len)
{
    page_state *st = user;
    sf_page page = st->f->page;
    page.format = fmt;
    return st->boxes ? sf_plot_boxes(path, &page, st->box_panels, st->f->panel_count, msg, len)
                     : sf_plot_curves(path, &page, st->panels, st->f->panel_count, msg, len);
}

int clog_draw_figure(const clog_item *it, const paper_data *d, const char *out,
                     const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                     size_t len)
{
    const clog_figure_def *f = it->fig;
    if (f->panel_count > MAX_PANELS || f->series_count > MAX_SERIES) {
        paper_set_msg(msg, len, "%s: %d panels, %d series (at most %d, %d)", it->rec.name,
                      f->panel_count, f->series_count, MAX_PANELS, MAX_SERIES);
        return SF_ERR_INVALID;
    }
    page_state *st = calloc(1, sizeof *st);
    if (!st)
        return SF_ERR_NOMEM;
    st->f = f;
    st->boxes = is_box(f->panels[0].q);
    clog_used u = {0};
    int rc = SF_OK;
    for (int k = 0; k < f->panel_count && rc == SF_OK; k++) {
        const clog_panel_def *pd = &f->panels[k];
        snprintf(st->title[k], sizeof st->title[k], "%s", pd->title);
        sf_plot_panel *p = &st->panels[k];
        p->xmin = p->xmax = p->ymin = p->ymax = NAN;
        p->legend = true;
        axis_labels(pd->q, &p->xlabel, &p->ylabel);
        if (pd->q == CLOG_J50) {
            /* a fraction: the whole range, room for the points at 1 */
            p->ymin = 0.0;
            p->ymax = 1.08;
        }
        for (int s = 0; s < f->series_count; s++) {
            const clog_series_def *sd = &f->series[s];
            sf_plot_series *se = &st->series[k][s];
            const sf_look look = paper_look(sd->shape, sd->match);
            sf_look_apply(&look, se);
            se->label = clog_series_label(sd);
        }
        if (is_box(pd->q))
            rc = build_boxes(st, k, d, &u, info);
        else if (pd->q == CLOG_NS)
            rc = build_distributions(st, k, d, &u, info);
        else
            rc = build_curves(st, k, d, &u, info);
        p->title = st->title[k];
        p->series = st->series[k];
        p->note = st->note[k][0] ? st->note[k] : NULL;
        /* Series with nothing to draw are left out of the panel and its legend (the note
         * names them). */
        for (int s = 0; s < f->series_count; s++)
            if (st->series[k][s].n > 0) {
                if (!is_box(pd->q))
                    paper_record_series(info, f->series[s].shape, f->series[s].match, NAN,
                                        &st->series[k][s]);
                st->series[k][p->series_count++] = st->series[k][s];
            }
        sf_box_panel *bp = &st->box_panels[k];
        int kept = 0;
        for (int s = 0; s < bp->box_count; s++)
            if (st->box[k][s].n > 0)
                st->box[k][kept++] = st->box[k][s];
        if (kept > 0)
            bp->box_count = kept;
    }
    if (st->absent[0])
        paper_append(info->notes, sizeof info->notes,
                     "not drawn where the study folders have no runs or avalanches of them (the "
                     "panels say where): %s. ",
                     st->absent);
    if (rc == SF_OK && u.avalanches == 0) {
        paper_set_msg(msg, len, "%s: no avalanches of its conditions in the study folders",
                      it->rec.name);
        rc = SF_ERR_INVALID;
    }
    if (rc == SF_OK) {
        if (u.censored > 0)
            paper_append(info->notes, sizeof info->notes,
                         "%d of the %d avalanches are censored (the silo emptied or the time "
                         "limit came first): left out of n_s, <s>, the arch means; kept at risk "
                         "in J_50 (Kaplan-Meier). ",
                         u.censored, u.avalanches);
        rc = paper_write_formats(out, it->rec.name, o, draw_page, st, info, msg, len);
    }
    clog_provenance(d, &u, info);
    clog_used_free(&u);
    for (int k = 0; k < MAX_PANELS; k++)
        for (int s = 0; s < MAX_SERIES; s++)
            clog_pool_free(&st->pools[k][s]);
    free(st);
    return rc;
}
