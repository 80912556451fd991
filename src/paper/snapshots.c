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
                      it->name);
        return SF_ERR_INVALID;
    }
    /* One colour bar for all when the pictures share their scale, else each keeps its own. */
    double vmax = d->runs[sel[0]].speed_max;
    bool shared = isfinite(vmax) && vmax > 0;
    for (int i = 1; i < n; i++)
        shared = shared && fabs(d->runs[sel[i]].speed_max - vmax) <= 1e-9 * vmax;
    sf_montage_def mdef = {def->height, keep, shared ? left : NULL, shared ? vmax : 0.0,
                           "speed (m/s)"};
    if (!shared)
        paper_append(info->notes, sizeof info->notes,
                     "the snapshots have different colour scales: each keeps its own bar. ");
    info->conditions = n;
    paper_provenance(d, NULL, sel, n, info);
    int rc = SF_OK;
    char path[1200];
    if (o->png) {
        snprintf(path, sizeof path, "%s/%s.png", out, it->name);
        rc = sf_png_montage(path, images, captions, n, &mdef, msg, len);
        if (rc == SF_OK)
            paper_append(info->files, sizeof info->files, "%s%s.png", info->files[0] ? " " : "",
                         it->name);
    }
    if (rc == SF_OK && o->pdf) {
        snprintf(path, sizeof path, "%s/%s.pdf", out, it->name);
        rc = sf_pdf_montage(path, images, captions, n, &mdef, msg, len);
        if (rc == SF_OK)
            paper_append(info->files, sizeof info->files, "%s%s.pdf", info->files[0] ? " " : "",
                         it->name);
    }
    if (rc == SF_OK && o->svg)
        paper_append(info->notes, sizeof info->notes, "%s is drawn as PNG and PDF only. ",
                     it->name);
    return rc;
}
