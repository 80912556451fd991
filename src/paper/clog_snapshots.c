/* Figure 1 of the clogging paper: clogged silos of several shapes side by side, each the
 * picture its run saved of a clog (arches/clog_NNNN.png: the grains, the contact network and
 * the blocking arch; clog_io.h). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/clog.h"
#include "siloflow/status.h"

/* Clog pictures looked for in each run: clog_0000.png ...; silos side by side at most. */
#define MAX_SNAPSHOTS 8
#define CLOG_PICTURES_TRIED 100

/* The first saved clog picture of the condition's runs (run-name order); false when none. */
static bool find_picture(const paper_data *d, const clog_series_def *sd, const char *restart,
                         double aperture, char *path, size_t len, int *run)
{
    for (int r = 0; r < d->run_count; r++) {
        const paper_run *x = &d->runs[r];
        if (!x->complete || strcmp(x->shape, sd->shape) != 0 ||
            !paper_same_match(sd->shape, x->size_match, sd->match) ||
            strcmp(x->restart, restart) != 0 || !paper_near(x->aperture, aperture))
            continue;
        for (int c = 0; c < CLOG_PICTURES_TRIED; c++) {
            snprintf(path, len, "%s/arches/clog_%04d.png", x->dir, c);
            if (paper_file_exists(path)) {
                *run = r;
                return true;
            }
        }
    }
    return false;
}

int clog_draw_snapshots(const clog_item *it, const paper_data *d, const char *out,
                        const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                        size_t len)
{
    const clog_figure_def *f = it->fig;
    const char *restart = f->panels[0].restart;
    char paths[MAX_SNAPSHOTS][1200], captions[MAX_SNAPSHOTS][128];
    const char *images[MAX_SNAPSHOTS], *caps[MAX_SNAPSHOTS];
    int runs[MAX_SNAPSHOTS], n = 0;
    for (int s = 0; s < f->series_count && n < MAX_SNAPSHOTS; s++) {
        const clog_series_def *sd = &f->series[s];
        const double ap = clog_nearest_aperture(d, sd->shape, sd->match, restart, CLOG_NS_APERTURE);
        if (!isfinite(ap) ||
            !find_picture(d, sd, restart, ap, paths[n], sizeof paths[n], &runs[n])) {
            paper_append(info->notes, sizeof info->notes, "no saved clog of %s. ",
                         clog_series_label(sd));
            continue;
        }
        snprintf(captions[n], sizeof captions[n], "%s, D = %g d", clog_series_label(sd), ap);
        images[n] = paths[n];
        caps[n] = captions[n];
        n++;
    }
    info->conditions = n;
    if (n > 0) {
        clog_used u = {0};
        for (int i = 0; i < n; i++) {
            clog_pool one = {.run_count = 1,
                             .runs = &runs[i],
                             .n = d->runs[runs[i]].avalanches,
                             .censored = d->runs[runs[i]].censored};
            if (clog_use(&u, &one) != SF_OK) {
                clog_used_free(&u);
                return SF_ERR_NOMEM;
            }
        }
        clog_provenance(d, &u, info);
        clog_used_free(&u);
    } else {
        info->run_wall_time = NAN;
        paper_set_msg(msg, len,
                      "%s: no saved clog picture (arches/clog_NNNN.png, "
                      "arches.snapshots > 0) under %s restarts in the study folders",
                      it->rec.name, restart);
        return SF_ERR_INVALID;
    }
    sf_montage_def mdef = {700, NULL, NULL, 0.0, NULL};
    int rc = paper_write_montage(out, it->rec.name, images, caps, n, &mdef, o, info, msg, len);
    if (o->svg)
        paper_append(info->notes, sizeof info->notes,
                     "the clog pictures are PNG files: no SVG of this figure. ");
    return rc;
}
