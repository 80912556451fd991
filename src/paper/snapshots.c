/* The snapshot item (Figure 1): one mid-discharge picture per shape, the lowest part of each
 * silo side by side, with one speed colour bar when the pictures share their scale. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "paper/item.h"
#include "siloflow/status.h"

/* How well a run fits the figure: a flowing run of the paper's condition first. */
static int preference(const paper_run *run, const char *shape)
{
    return (!run->clogged ? 8 : 0) +
           (paper_same_match(shape, run->size_match, PAPER_MATCH) ? 4 : 0) +
           (paper_near(run->friction, PAPER_FRICTION) ? 2 : 0) +
           (paper_near(run->aperture, PAPER_APERTURE) ? 1 : 0);
}

static int best_run(const paper_data *d, const char *shape)
{
    int best = -1, bscore = -1;
    for (int r = 0; r < d->run_count; r++) {
        const paper_run *run = &d->runs[r];
        char p[1100];
        snprintf(p, sizeof p, "%s/snapshot_mid.png", run->dir);
        if (strcmp(run->shape, shape) != 0 || !paper_file_exists(p))
            continue;
        int score = preference(run, shape);
        if (score > bscore) {
            best = r;
            bscore = score;
        }
    }
    return best;
}

/* The figure's resolution and length scale. */
static const double PX_PER_D = 24.0;     /* PNG: 24 px per d, over 1600 px for three silos */
static const double SCALE_LENGTH = 10.0; /* d */
static const int SHOWN_BELOW = 2;        /* d shown below the removal line */

/* The caption: what is shown, the condition of the runs, the scales. */
static void caption(const paper_item *it, const paper_data *d, const int *sel, int n, bool vector,
                    sf_paper_item_info *info)
{
    char *c = info->caption;
    const size_t len = sizeof info->caption;
    snprintf(c, len, "%s", it->rec.caption);
    bool same = true;
    for (int i = 1; i < n; i++)
        same = same && paper_near(d->runs[sel[i]].aperture, d->runs[sel[0]].aperture) &&
               paper_near(d->runs[sel[i]].friction, d->runs[sel[0]].friction);
    if (same)
        paper_append(c, len, " D = %g d, μ = %g.", d->runs[sel[0]].aperture,
                     d->runs[sel[0]].friction);
    else
        for (int i = 0; i < n; i++)
            paper_append(c, len, " %s: D = %g d, μ = %g.", paper_shape_label(d->runs[sel[i]].shape),
                         d->runs[sel[i]].aperture, d->runs[sel[i]].friction);
    for (int i = 0; i < n; i++)
        if (d->runs[sel[i]].clogged)
            paper_append(c, len, " The %s run shown clogged (no flowing run has a snapshot).",
                         paper_shape_label(d->runs[sel[i]].shape));
    if (vector)
        paper_append(c, len, " One speed scale for all; the bar under the first silo is %g d.",
                     SCALE_LENGTH);
}

static int vector_figure(const paper_item *it, const paper_data *d, const int *sel,
                         const char *const *captions, int n, const char *out,
                         const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                         size_t len)
{
    char csv[3][1100];
    sf_grains_panel panels[3];
    double vmax = 0;
    bool shared = true;
    for (int i = 0; i < n; i++) {
        const paper_run *run = &d->runs[sel[i]];
        snprintf(csv[i], sizeof csv[i], "%s/snapshot_mid.csv", run->dir);
        panels[i] = (sf_grains_panel){csv[i],
                                      captions[i],
                                      run->width,
                                      run->aperture,
                                      -(run->removal_depth + SHOWN_BELOW),
                                      PAPER_SHOWN_HEIGHT};
        shared = shared && (i == 0 || fabs(run->speed_max - vmax) <= 1e-9 * vmax);
        vmax = fmax(vmax, isfinite(run->speed_max) ? run->speed_max : 0);
    }
    if (!(vmax > 0)) {
        /* The snapshots' default: sqrt(g D d), with g = 9.81 m/s^2 and d = 1 m. */
        for (int i = 0; i < n; i++)
            vmax = fmax(vmax, sqrt(9.81 * d->runs[sel[i]].aperture));
    }
    if (!shared)
        paper_append(info->notes, sizeof info->notes,
                     "the snapshots had different colour scales: drawn on the largest, %.3g m/s. ",
                     vmax);
    caption(it, d, sel, n, true, info);
    sf_grains_page page = {SF_PLOT_PNG, PX_PER_D, vmax, "speed (m/s)", SCALE_LENGTH};
    const bool want[2] = {o->png, o->pdf};
    const sf_plot_format fmt[2] = {SF_PLOT_PNG, SF_PLOT_PDF};
    for (int f = 0; f < 2; f++) {
        if (!want[f])
            continue;
        char path[1200];
        snprintf(path, sizeof path, "%s/%s.%s", out, it->rec.name, sf_plot_format_ext(fmt[f]));
        page.format = fmt[f];
        int rc = sf_plot_grains(path, &page, panels, n, msg, len);
        if (rc != SF_OK)
            return rc;
        paper_append(info->files, sizeof info->files, "%s%s.%s", info->files[0] ? " " : "",
                     it->rec.name, sf_plot_format_ext(fmt[f]));
    }
    return SF_OK;
}

/* Runs without snapshot_mid.csv: their pictures side by side. */
static int raster_figure(const paper_item *it, const paper_data *d, const int *sel,
                         const char *const *images, const char *const *captions, int *keep,
                         int *left, int n, const char *out, const sf_paper_draw_options *o,
                         sf_paper_item_info *info, char *msg, size_t len)
{
    /* One colour bar for all when the pictures share their scale, else each keeps its own. */
    double vmax = d->runs[sel[0]].speed_max;
    bool shared = isfinite(vmax) && vmax > 0;
    for (int i = 1; i < n; i++)
        shared = shared && fabs(d->runs[sel[i]].speed_max - vmax) <= 1e-9 * vmax;
    sf_montage_def mdef = {it->snapshots->height, keep, shared ? left : NULL, shared ? vmax : 0.0,
                           "speed (m/s)"};
    if (!shared)
        paper_append(info->notes, sizeof info->notes,
                     "the snapshots have different colour scales: each keeps its own bar. ");
    paper_append(info->notes, sizeof info->notes,
                 "the runs have no snapshot_mid.csv (older runs): drawn from their pictures. ");
    caption(it, d, sel, n, false, info);
    return paper_write_montage(out, it->rec.name, images, captions, n, &mdef, o, info, msg, len);
}

int paper_write_montage(const char *out, const char *name, const char *const *images,
                        const char *const *captions, int n, const sf_montage_def *def,
                        const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                        size_t len)
{
    int rc = SF_OK;
    char path[1200];
    if (o->png) {
        snprintf(path, sizeof path, "%s/%s.png", out, name);
        rc = sf_png_montage(path, images, captions, n, def, msg, len);
        if (rc == SF_OK)
            paper_append(info->files, sizeof info->files, "%s%s.png", info->files[0] ? " " : "",
                         name);
    }
    if (rc == SF_OK && o->pdf) {
        snprintf(path, sizeof path, "%s/%s.pdf", out, name);
        rc = sf_pdf_montage(path, images, captions, n, def, msg, len);
        if (rc == SF_OK)
            paper_append(info->files, sizeof info->files, "%s%s.pdf", info->files[0] ? " " : "",
                         name);
    }
    return rc;
}

int paper_draw_snapshots(const paper_item *it, const paper_data *d, const char *out,
                         const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                         char *msg, size_t len)
{
    (void)u;
    const paper_snapshots_def *def = it->snapshots;
    char paths[3][1100];
    const char *images[3], *captions[3];
    int keep[3], left[3], sel[3], n = 0;
    for (int s = 0; s < def->shape_count; s++) {
        const char *shape = def->shapes[s];
        int best = best_run(d, shape);
        if (best < 0) {
            paper_append(info->notes, sizeof info->notes, "%s: no run with snapshot_mid.png. ",
                         paper_shape_label(shape));
            continue;
        }
        const paper_run *run = &d->runs[best];
        if (run->clogged)
            paper_append(info->notes, sizeof info->notes,
                         "%s: no flowing run has a snapshot; the one shown clogged. ",
                         paper_shape_label(shape));
        snprintf(paths[n], sizeof paths[n], "%s/snapshot_mid.png", run->dir);
        images[n] = paths[n];
        captions[n] = paper_shape_label(shape);
        /* The lowest part above the base and the drop below it (see the snapshot's layout). */
        double scale = run->snapshot_scale > 0 ? run->snapshot_scale : 8.0;
        keep[n] = (int)lround(scale * (PAPER_SHOWN_HEIGHT + run->removal_depth + 2.0));
        /* The picture without its colour bar: the width and a margin of 1 d each side. */
        left[n] = (int)ceil(scale * (run->width + 2.0));
        sel[n] = best;
        n++;
    }
    if (n == 0) {
        paper_set_msg(msg, len,
                      "%s: no disk, triangle or square run with snapshot_mid.png "
                      "(output.snapshots = true)",
                      it->rec.name);
        return SF_ERR_INVALID;
    }
    info->conditions = n;
    paper_provenance(d, NULL, sel, n, info);
    /* Vector grains when every run has its outlines, else the pictures themselves. */
    bool vector = true;
    for (int i = 0; i < n; i++) {
        char p[1100];
        snprintf(p, sizeof p, "%s/snapshot_mid.csv", d->runs[sel[i]].dir);
        vector = vector && paper_file_exists(p);
    }
    int rc =
        vector ? vector_figure(it, d, sel, captions, n, out, o, info, msg, len)
               : raster_figure(it, d, sel, images, captions, keep, left, n, out, o, info, msg, len);
    if (rc == SF_OK && o->svg)
        paper_append(info->notes, sizeof info->notes, "%s is drawn as PNG and PDF only. ",
                     it->rec.name);
    return rc;
}
