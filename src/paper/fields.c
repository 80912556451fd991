/* The field items (Figures 4 to 6): maps of disks and triangles averaged over the unclogged
 * runs of the paper's condition, one colour range per quantity shared by the two shapes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/item.h"
#include "siloflow/status.h"

/* A signed quantity whose values of one sign stay below this share of its largest magnitude is
 * drawn on a one-sided scale. */
static const double ONE_SIDED = 0.05;

/* Shown above the highest cell with grains, units of d; a packing fraction below this is no
 * grain there. */
static const double ABOVE_GRAINS = 2.0, PHI_TRACE = 0.05;

/* The two shapes compared. */
static const char *const pair_shapes[2] = {"disk", "triangle"};

/* Page layout: pixels per panel column, page height, text size (four panels, or fewer). */
static const int PANEL_WIDTH = 430;
static const int HEIGHT_FOUR = 720, HEIGHT_FEW = 760; /* for the full PAPER_SHOWN_HEIGHT */
static const double TEXT_FOUR = 0.7, TEXT_FEW = 0.9;

static bool field_run(const paper_run *run, const char *shape)
{
    char p[1100];
    snprintf(p, sizeof p, "%s/fields.csv", run->dir);
    return strcmp(run->shape, shape) == 0 &&
           paper_same_match(shape, run->size_match, PAPER_MATCH) &&
           paper_near(run->friction, PAPER_FRICTION) && run->complete && !run->clogged &&
           paper_file_exists(p);
}

/* Runs behind the field maps of one shape: the paper's condition, not clogged, with fields.csv,
 * at the aperture closest to PAPER_APERTURE that has any. */
static int field_runs(const paper_data *d, const char *shape, double *aperture, int *sel, int cap)
{
    double best = NAN;
    for (int r = 0; r < d->run_count; r++) {
        const paper_run *run = &d->runs[r];
        if (!field_run(run, shape))
            continue;
        if (!isfinite(best) || fabs(run->aperture - PAPER_APERTURE) < fabs(best - PAPER_APERTURE))
            best = run->aperture;
    }
    int n = 0;
    if (!isfinite(best))
        return 0;
    for (int r = 0; r < d->run_count && n < cap; r++)
        if (paper_near(d->runs[r].aperture, best) && field_run(&d->runs[r], shape))
            sel[n++] = r;
    *aperture = best;
    return n;
}

typedef struct fields_job {
    sf_page page;
    sf_field_panel panels[4];
    int panel_count;
} fields_job;

static int draw_page(const char *path, sf_plot_format fmt, void *user, char *msg, size_t len)
{
    fields_job *j = user;
    sf_page p = j->page;
    p.format = fmt;
    return sf_plot_fields(path, &p, j->panels, j->panel_count, msg, len);
}

/* The colour range of the cells shown (the lowest PAPER_SHOWN_HEIGHT), so the dilated zone above
 * the outlet stands out rather than the empty top of the silo. */
static void shown_range(const sf_field_grid *const *gs, int ng, bool diverging, bool from_zero,
                        double ymax_shown, double *lo_out, double *hi_out)
{
    double lo = HUGE_VAL, hi = -HUGE_VAL;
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
        sf_field_range(gs, ng, diverging, &lo, &hi);
    else if (diverging) {
        /* A quantity that keeps one sign in the cells shown (vy: the flow goes down) gets a
         * one-sided scale, else one symmetric about zero. */
        double m = fmax(fabs(lo), fabs(hi));
        if (hi <= ONE_SIDED * m)
            hi = 0;
        else if (lo >= -ONE_SIDED * m)
            lo = 0;
        else {
            hi = m;
            lo = -m;
        }
    } else if (from_zero) {
        lo = 0; /* energies: from rest */
    }
    *lo_out = lo;
    *hi_out = hi;
}

/* The height the grains fill: the top of the highest cell with a value (a packing fraction above
 * a trace), units of d. */
static double filled_height(const sf_field_grid *grids, const sf_field_kind *kinds, int n)
{
    double top = 0;
    for (int g = 0; g < n; g++) {
        const bool phi = kinds[g] == SF_FIELD_PHI;
        for (int jy = 0; jy < grids[g].ny; jy++)
            for (int ix = 0; ix < grids[g].nx; ix++) {
                double v = grids[g].values[(long)jy * grids[g].nx + ix];
                if (isfinite(v) && (!phi || v > PHI_TRACE))
                    top = fmax(top, grids[g].y0 + (jy + 0.5) * grids[g].cell);
            }
    }
    return top;
}

/* Averages one quantity over the runs sel of a shape. */
static int average(const paper_data *d, const int *sel, int n, sf_field_kind kind,
                   sf_field_grid *grid, char *msg, size_t len)
{
    const char **paths = malloc((size_t)n * sizeof *paths);
    char(*buf)[1100] = malloc((size_t)n * sizeof *buf);
    if (!paths || !buf) {
        free(paths);
        free(buf);
        return SF_ERR_NOMEM;
    }
    for (int i = 0; i < n; i++) {
        snprintf(buf[i], sizeof buf[i], "%s/fields.csv", d->runs[sel[i]].dir);
        paths[i] = buf[i];
    }
    int rc = sf_field_average(paths, n, kind, grid, msg, len);
    free(paths);
    free(buf);
    return rc;
}

int paper_draw_fields(const paper_item *it, const paper_data *d, const char *out,
                      const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                      char *msg, size_t len)
{
    (void)u;
    const paper_fields_def *def = it->fields;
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
        nsel[s] = field_runs(d, pair_shapes[s], &ap[s], sel[s], cap);
        if (nsel[s] == 0)
            paper_append(info->notes, sizeof info->notes,
                         "%s: no complete unclogged same-area run at mu = 0.5 with fields.csv. ",
                         paper_shape_label(pair_shapes[s]));
        else if (!paper_near(ap[s], PAPER_APERTURE))
            paper_append(info->notes, sizeof info->notes, "%s: fields at D = %g d (no D = 10 d). ",
                         paper_shape_label(pair_shapes[s]), ap[s]);
    }
    if (nsel[0] + nsel[1] == 0) {
        paper_set_msg(msg, len,
                      "%s: no run with fields.csv for disks or triangles (same area, mu = 0.5)",
                      it->rec.name);
        rc = SF_ERR_INVALID;
        goto done;
    }
    fields_job j;
    memset(&j, 0, sizeof j);
    bool one_sided[2] = {false, false};
    char titles[4][96];
    const char *letters = "abcd";
    int np = 0;
    double width = 20;
    for (int s = 0; s < 2; s++)
        if (nsel[s] > 0)
            width = d->runs[sel[s][0]].width;
    int first[2] = {0, 0};
    sf_field_kind panel_kind[4];
    for (int k = 0; k < def->kind_count; k++) {
        first[k] = np;
        for (int s = 0; s < 2; s++) {
            if (nsel[s] == 0)
                continue;
            rc = average(d, sel[s], nsel[s], def->kinds[k], &grids[np], msg, len);
            if (rc != SF_OK)
                goto done;
            if (paper_near(ap[s], PAPER_APERTURE))
                snprintf(titles[np], sizeof titles[np], "(%c) %s", letters[np],
                         paper_shape_label(pair_shapes[s]));
            else
                snprintf(titles[np], sizeof titles[np], "(%c) %s, D = %g d", letters[np],
                         paper_shape_label(pair_shapes[s]), ap[s]);
            sf_field_panel *fp = &j.panels[np];
            fp->title = titles[np];
            fp->bar_label = def->bar[k];
            fp->grid = &grids[np];
            fp->diverging = def->diverging[k];
            fp->silo_width = width;
            fp->aperture = ap[s];
            fp->ymin = NAN;
            panel_kind[np] = def->kinds[k];
            np++;
        }
    }
    /* The lowest PAPER_SHOWN_HEIGHT of the silo, or less when the grains fill less of it. */
    const double ymax_shown = fmin(fmin(2.0 * width, PAPER_SHOWN_HEIGHT),
                                   filled_height(grids, panel_kind, np) + ABOVE_GRAINS);
    for (int k = 0; k < def->kind_count; k++) {
        const int last = k + 1 < def->kind_count ? first[k + 1] : np;
        const sf_field_grid *gs[2];
        int ng = 0;
        for (int i = first[k]; i < last; i++) {
            j.panels[i].ymax = ymax_shown;
            gs[ng++] = &grids[i];
        }
        /* Shared colour range for the pair, so disks and triangles compare by colour. */
        double lo, hi;
        shown_range(gs, ng, def->diverging[k], def->kinds[k] != SF_FIELD_PHI, ymax_shown, &lo, &hi);
        for (int i = first[k]; i < last; i++) {
            j.panels[i].vmin = lo;
            j.panels[i].vmax = hi;
        }
        one_sided[k] = def->diverging[k] && (lo == 0 || hi == 0);
    }
    j.panel_count = np;
    j.page.format = SF_PLOT_PNG;
    j.page.cols = np;
    j.page.rows = 1;
    j.page.width = np * PANEL_WIDTH;
    /* A lower shown height gets a lower page: the maps keep their scale, the margins theirs. */
    const int full = np > 2 ? HEIGHT_FOUR : HEIGHT_FEW, margins = full / 3;
    j.page.height = margins + (int)lround((full - margins) * ymax_shown /
                                          fmin(2.0 * width, PAPER_SHOWN_HEIGHT));
    j.page.text_scale = np > 2 ? TEXT_FOUR : TEXT_FEW;
    j.page.title = def->page_title;
    for (int s = 0; s < 2; s++)
        for (int i = 0; i < nsel[s]; i++)
            all[nsel[0] * s + i] = sel[s][i];
    info->conditions = (nsel[0] > 0) + (nsel[1] > 0);
    /* The caption says where and from what the maps were averaged. */
    snprintf(info->caption, sizeof info->caption, "%s", it->rec.caption);
    if (nsel[0] > 0 && nsel[1] > 0 && paper_near(ap[0], ap[1]))
        paper_append(info->caption, sizeof info->caption, " D = %g d.", ap[0]);
    else
        for (int s = 0; s < 2; s++)
            if (nsel[s] > 0)
                paper_append(info->caption, sizeof info->caption, " %s: D = %g d.",
                             paper_shape_label(pair_shapes[s]), ap[s]);
    paper_append(info->caption, sizeof info->caption,
                 " Averaged over %d disk and %d triangle runs that did not clog. Shown: 0 to %g d "
                 "above the base.",
                 nsel[0], nsel[1], ymax_shown);
    if (def->kinds[0] != SF_FIELD_PHI)
        paper_append(info->caption, sizeof info->caption, " Grey: cells no grain centre visited.");
    for (int k = 0; k < def->kind_count; k++)
        if (one_sided[k])
            paper_append(info->caption, sizeof info->caption,
                         " %s keeps one sign in the cells shown: a one-sided scale (the few "
                         "cells of the other sign, below %.0f %% of the largest magnitude, show "
                         "as zero).",
                         sf_field_name(def->kinds[k]), 100 * ONE_SIDED);
    paper_provenance(d, NULL, all, nsel[0] + nsel[1], info);
    rc = paper_write_formats(out, it->rec.name, o, draw_page, &j, info, msg, len);
done:
    for (int i = 0; i < 4; i++)
        sf_field_grid_free(&grids[i]);
    free(sel[0]);
    free(sel[1]);
    free(all);
    if (rc == SF_ERR_NOMEM)
        paper_set_msg(msg, len, "%s: out of memory", it->rec.name);
    return rc;
}
