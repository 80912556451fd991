/*
 * The avalanches of a run with a restart (protocol.restart = local or global): at each clog,
 * while the silo is still as the clog left it (the protocol restarts it only at the next step),
 * the arch measurements of the first arches.snapshots clogs; at the end avalanches.csv and the
 * "avalanches" object of summary.json. A run without a restart writes neither.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run_internal.h"
#include "siloflow/avalanches.h"
#include "siloflow/clog_io.h"
#include "siloflow/contacts.h"
#include "siloflow/io.h"
#include "siloflow/run_record.h"

typedef struct avalanche_obs {
    int snapshots;           /* arches.snapshots */
    int saved;               /* clogs saved so far */
    int seen;                /* avalanches already looked at */
    sf_avalanche_arch *arch; /* one per avalanche */
    int cap;
} avalanche_obs;

static int grow(avalanche_obs *o, int n, char *msg, size_t len)
{
    if (n <= o->cap)
        return SF_OK;
    int cap = o->cap ? 2 * o->cap : 64;
    while (cap < n)
        cap *= 2;
    sf_avalanche_arch *a = realloc(o->arch, (size_t)cap * sizeof *a);
    if (!a) {
        snprintf(msg, len, "out of memory recording %d avalanches", cap);
        return SF_ERR_NOMEM;
    }
    o->arch = a;
    o->cap = cap;
    return SF_OK;
}

static int step(void *user, const sf_run_context *ctx, char *msg, size_t len)
{
    avalanche_obs *o = user;
    const int n = sf_silo_avalanche_count(ctx->silo);
    if (n == o->seen)
        return SF_OK;
    int rc = grow(o, n, msg, len);
    if (rc != SF_OK)
        return rc;
    const sf_avalanche *a = sf_silo_avalanches(ctx->silo);
    for (int i = o->seen; i < n && rc == SF_OK; i++) {
        o->arch[i] = sf_avalanche_arch_none();
        /* The silo is still as the clog left it: the restart comes at the next step. */
        if (a[i].end != SF_AVALANCHE_CLOGGED || ctx->silo == NULL)
            continue;
        sf_clog_record rec;
        rc = sf_clog_measure(ctx->silo, NULL, &rec, msg, len);
        if (rc == SF_OK) {
            o->arch[i].side_to_side = rec.net.side_to_side_fraction;
            if (o->saved < o->snapshots) {
                if (rec.arch.found) {
                    o->arch[i].size = rec.arch.size;
                    o->arch[i].aspect_ratio = rec.arch.aspect_ratio;
                    o->arch[i].ycm = rec.arch.y_cm;
                }
                char dir[4096];
                if (sf_path_join(dir, sizeof dir, ctx->out_dir, "arches") != SF_OK) {
                    snprintf(msg, len, "output folder name too long");
                    rc = SF_ERR_INVALID;
                } else {
                    rc = sf_clog_save(ctx->silo, &rec, dir, i, NULL, msg, len);
                }
                o->saved++;
            }
        }
        sf_clog_record_free(&rec);
    }
    o->seen = n;
    return rc;
}

static int finish(void *user, const sf_run_context *ctx, sf_run_record *record, char *msg,
                  size_t len)
{
    avalanche_obs *o = user;
    int rc = step(user, ctx, msg, len);
    if (rc != SF_OK)
        return rc;
    const int n = sf_silo_avalanche_count(ctx->silo);
    const sf_avalanche *a = sf_silo_avalanches(ctx->silo);
    char path[4096];
    if (sf_path_join(path, sizeof path, ctx->out_dir, "avalanches.csv") != SF_OK) {
        snprintf(msg, len, "output folder name too long");
        return SF_ERR_INVALID;
    }
    if ((rc = sf_csv_write_avalanches(path, a, o->arch, n, msg, len)) != SF_OK)
        return rc;
    if ((rc = sf_avalanche_stats_of(a, o->arch, n, &record->avalanches.stats)) != SF_OK) {
        snprintf(msg, len, "out of memory");
        return rc;
    }
    record->avalanches.present = true;
    return SF_OK;
}

static void destroy(void *user)
{
    avalanche_obs *o = user;
    if (o)
        free(o->arch);
    free(o);
}

int sf_avalanche_observer_create(const sf_config *cfg, sf_run_observer *out, char *msg,
                                 size_t msg_len)
{
    memset(out, 0, sizeof *out);
    out->name = "avalanches";
    if (cfg->silo.restart == SF_RESTART_NONE)
        return SF_OK; /* nothing to record: the run ends at its first clog */
    avalanche_obs *o = calloc(1, sizeof *o);
    if (!o) {
        snprintf(msg, msg_len, "out of memory");
        return SF_ERR_NOMEM;
    }
    o->snapshots = cfg->arch_snapshots;
    out->user = o;
    out->step = step;
    out->finish = finish;
    out->destroy = destroy;
    return SF_OK;
}
