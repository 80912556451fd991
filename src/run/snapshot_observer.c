/* The run's two pictures: the settled pile at opening, and the flow in the middle of the
 * measuring window. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run_internal.h"
#include "siloflow/io.h"

typedef struct snapshots {
    bool enabled;
    int mid_rank; /* exits at which the middle picture is taken */
    bool mid_done;
    sf_snapshot_def def;
} snapshots;

static int draw(snapshots *s, const sf_run_context *ctx, const char *name, const char *what,
                char *msg, size_t len)
{
    char path[4096], title[160];
    if (sf_path_join(path, sizeof path, ctx->out_dir, name) != SF_OK) {
        snprintf(msg, len, "output folder name too long");
        return SF_ERR_INVALID;
    }
    const double open = sf_silo_open_time(ctx->silo);
    snprintf(title, sizeof title, "%s, t = %.2f s, %d out", what,
             open >= 0.0 ? sf_silo_time(ctx->silo) - open : 0.0, sf_silo_exit_count(ctx->silo));
    s->def.title = title;
    int rc = sf_snapshot_write_png(ctx->silo, &s->def, path, msg, len);
    s->def.title = NULL;
    /* The flow picture's grains also as outlines, for figures drawn as vectors. */
    if (rc == SF_OK && strcmp(name, "snapshot_mid.png") == 0) {
        if (sf_path_join(path, sizeof path, ctx->out_dir, "snapshot_mid.csv") != SF_OK) {
            snprintf(msg, len, "output folder name too long");
            return SF_ERR_INVALID;
        }
        rc = sf_snapshot_write_grains(ctx->silo, path, msg, len);
    }
    return rc;
}

static int step(void *user, const sf_run_context *ctx, char *msg, size_t len)
{
    snapshots *s = user;
    if (!s->enabled)
        return SF_OK;
    if (ctx->just_opened) {
        int rc = draw(s, ctx, "snapshot_open.png", "opening", msg, len);
        if (rc != SF_OK)
            return rc;
    }
    if (!s->mid_done && sf_silo_phase(ctx->silo) != SF_PHASE_SETTLE &&
        sf_silo_exit_count(ctx->silo) >= s->mid_rank) {
        s->mid_done = true;
        return draw(s, ctx, "snapshot_mid.png", "mid-window", msg, len);
    }
    return SF_OK;
}

static int finish(void *user, const sf_run_context *ctx, sf_run_record *record, char *msg,
                  size_t len)
{
    snapshots *s = user;
    if (!s->enabled)
        return SF_OK;
    /* A run that stopped before the middle of its window (clogged) still gets the picture of
     * how it ended, under the same name, and the summary says when it was taken. */
    if (!s->mid_done) {
        s->mid_done = true;
        int rc = draw(s, ctx, "snapshot_mid.png", "end", msg, len);
        if (rc != SF_OK)
            return rc;
        snprintf(record->snapshot_mid, sizeof record->snapshot_mid, "end of run");
    } else {
        snprintf(record->snapshot_mid, sizeof record->snapshot_mid, "window middle");
    }
    return SF_OK;
}

static void destroy(void *user) { free(user); }

int sf_snapshot_observer_create(const sf_config *cfg, sf_run_observer *out, char *msg,
                                size_t msg_len)
{
    (void)msg;
    (void)msg_len;
    snapshots *s = calloc(1, sizeof *s);
    if (!s)
        return SF_ERR_NOMEM;
    s->enabled = cfg->snapshots;
    const double mid = 0.5 * (cfg->window_start + cfg->window_end);
    s->mid_rank = (int)ceil(mid * cfg->silo.grain_count);
    if (s->mid_rank < 1)
        s->mid_rank = 1;
    s->def = sf_default_snapshot_def();
    s->def.px_per_d = cfg->snapshot_scale;
    s->def.speed_max = cfg->snapshot_speed_max;
    memset(out, 0, sizeof *out);
    out->name = "snapshots";
    out->user = s;
    out->step = step;
    out->finish = finish;
    out->destroy = destroy;
    return SF_OK;
}
