/* The avalanches of one condition of the clogging paper, pooled over its complete runs from
 * their avalanches.csv (io layer's reader), and the provenance of an item. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/clog.h"
#include "siloflow/io.h"
#include "siloflow/status.h"

static bool run_in(const paper_run *r, const char *shape, const char *match, const char *restart)
{
    return r->complete && strcmp(r->shape, shape) == 0 &&
           paper_same_match(shape, r->size_match, match) && strcmp(r->restart, restart) == 0;
}

int clog_apertures(const paper_data *d, const char *shape, const char *match, const char *restart,
                   double *out, int max)
{
    int n = 0;
    for (int r = 0; r < d->run_count; r++) {
        const paper_run *run = &d->runs[r];
        if (!run_in(run, shape, match, restart))
            continue;
        bool seen = false;
        for (int k = 0; k < n && !seen; k++)
            seen = paper_near(out[k], run->aperture);
        if (seen || n >= max)
            continue;
        /* insertion in increasing order */
        int k = n++;
        while (k > 0 && out[k - 1] > run->aperture) {
            out[k] = out[k - 1];
            k--;
        }
        out[k] = run->aperture;
    }
    return n;
}

double clog_nearest_aperture(const paper_data *d, const char *shape, const char *match,
                             const char *restart, double want)
{
    double a[CLOG_MAX_APERTURES];
    int n = clog_apertures(d, shape, match, restart, a, CLOG_MAX_APERTURES);
    double best = NAN;
    for (int k = 0; k < n; k++)
        if (!isfinite(best) || fabs(a[k] - want) < fabs(best - want) - 1e-12)
            best = a[k];
    return best;
}

void clog_pool_free(clog_pool *p)
{
    if (!p)
        return;
    free(p->runs);
    free(p->size);
    free(p->cens);
    free(p->arch);
    free(p->aspect);
    free(p->ycm);
    free(p->side);
    memset(p, 0, sizeof *p);
}

/* Room for n more avalanches. */
static int grow(clog_pool *p, int n)
{
    const size_t m = (size_t)(p->n + n) + 1;
    double **cols[5] = {&p->size, &p->arch, &p->aspect, &p->ycm, &p->side};
    for (int c = 0; c < 5; c++) {
        double *v = realloc(*cols[c], m * sizeof *v);
        if (!v)
            return SF_ERR_NOMEM;
        *cols[c] = v;
    }
    bool *b = realloc(p->cens, m * sizeof *b);
    if (!b)
        return SF_ERR_NOMEM;
    p->cens = b;
    return SF_OK;
}

int clog_pool_gather(const paper_data *d, const char *shape, const char *match, const char *restart,
                     double aperture, clog_pool *p, char *notes, size_t notes_len)
{
    memset(p, 0, sizeof *p);
    p->runs = malloc((size_t)(d->run_count + 1) * sizeof *p->runs);
    if (!p->runs)
        return SF_ERR_NOMEM;
    for (int r = 0; r < d->run_count; r++) {
        const paper_run *run = &d->runs[r];
        if (!run_in(run, shape, match, restart) || !paper_near(run->aperture, aperture))
            continue;
        char path[1100], err[512];
        snprintf(path, sizeof path, "%s/avalanches.csv", run->dir);
        sf_avalanche *a = NULL;
        sf_avalanche_arch *m = NULL;
        int n = 0;
        if (sf_csv_read_avalanches(path, &a, &m, &n, err, sizeof err) != SF_OK) {
            paper_append(notes, notes_len, "left out: %s. ", err);
            continue;
        }
        if (grow(p, n) != SF_OK) {
            free(a);
            free(m);
            clog_pool_free(p);
            return SF_ERR_NOMEM;
        }
        const double dd = run->d > 0 ? run->d : 1.0;
        for (int i = 0; i < n; i++) {
            const int k = p->n++;
            p->size[k] = a[i].size;
            p->cens[k] = a[i].end != SF_AVALANCHE_CLOGGED;
            p->censored += p->cens[k];
            p->arch[k] = m[i].size;
            p->aspect[k] = m[i].aspect_ratio;
            p->ycm[k] = m[i].ycm / dd;
            p->side[k] = m[i].side_to_side;
        }
        free(a);
        free(m);
        p->runs[p->run_count++] = r;
    }
    return SF_OK;
}

int clog_use(clog_used *u, const clog_pool *p)
{
    if (p->run_count == 0)
        return SF_OK;
    /* A run belongs to one condition: a condition seen before has its first run seen. */
    for (int k = 0; k < u->n; k++)
        if (u->runs[k] == p->runs[0])
            return SF_OK;
    u->conditions++;
    u->avalanches += p->n;
    u->censored += p->censored;
    for (int i = 0; i < p->run_count; i++) {
        bool seen = false;
        for (int k = 0; k < u->n && !seen; k++)
            seen = u->runs[k] == p->runs[i];
        if (seen)
            continue;
        if (u->n == u->cap) {
            int cap = u->cap ? 2 * u->cap : 64;
            int *nr = realloc(u->runs, (size_t)cap * sizeof *nr);
            if (!nr)
                return SF_ERR_NOMEM;
            u->runs = nr;
            u->cap = cap;
        }
        u->runs[u->n++] = p->runs[i];
    }
    return SF_OK;
}

void clog_provenance(const paper_data *d, const clog_used *u, sf_paper_item_info *info)
{
    if (u->n > 0)
        paper_provenance(d, NULL, u->runs, u->n, info);
    else
        info->run_wall_time = NAN;
    info->conditions = u->conditions;
    info->avalanches = u->avalanches;
    info->censored = u->censored;
    /* A run with a restart ends completed or at its time limit, never "clogged". */
    info->clogged = 0;
}

void clog_used_free(clog_used *u)
{
    free(u->runs);
    memset(u, 0, sizeof *u);
}
