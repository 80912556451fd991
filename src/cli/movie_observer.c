/* `siloflow run --movie`: a run observer drawing the discharge as movie.mp4 in the run folder,
 * one frame per 1/25 s of simulated time, so the movie plays in real time. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cmd_paper.h"
#include "siloflow/engine.h"
#include "siloflow/figures.h"
#include "siloflow/io.h"

#define MOVIE_FPS 25.0
/* Two minutes of film at most: a longer discharge is filmed up to there. */
#define MOVIE_MAX_FRAMES 3000

typedef struct movie_obs {
    sf_movie *movie;
    double next_t;   /* simulated time of the next frame, s */
    double interval; /* s between frames */
    double px_per_d;
    char frames_dir[4096]; /* movie_frames/ once opened */
} movie_obs;

static int begin(void *user, const sf_run_context *ctx, char *msg, size_t len)
{
    (void)user;
    (void)ctx;
    return sf_movie_check_encoder(msg, len);
}

static int step(void *user, const sf_run_context *ctx, char *msg, size_t len)
{
    movie_obs *o = user;
    if (sf_silo_phase(ctx->silo) == SF_PHASE_SETTLE)
        return SF_OK;
    double t = sf_silo_time(ctx->silo) - sf_silo_open_time(ctx->silo);
    if (!o->movie) {
        /* Frames keep the height of the pile at opening, so the picture does not jump. */
        const sf_world *w = sf_silo_world(ctx->silo);
        const sf_silo_def *def = sf_silo_get_def(ctx->silo);
        double top = 0;
        for (int i = 0; i < sf_world_body_count(w); i++) {
            sf_body_view b;
            if (sf_world_get_body(w, i, &b) == SF_OK && !b.is_static)
                top = fmax(top, b.position.y + b.radius);
        }
        char dir[4096];
        if (sf_path_join(dir, sizeof dir, ctx->out_dir, "movie_frames") != SF_OK) {
            snprintf(msg, len, "output folder name too long");
            return SF_ERR_INVALID;
        }
        snprintf(o->frames_dir, sizeof o->frames_dir, "%s", dir);
        int rc = sf_movie_open(dir, o->px_per_d, top / def->d + 3.0, 0.0, &o->movie, msg, len);
        if (rc != SF_OK)
            return rc;
        o->next_t = 0;
        o->interval = 1.0 / MOVIE_FPS;
    }
    if (t + 1e-12 < o->next_t || sf_movie_frames(o->movie) >= MOVIE_MAX_FRAMES)
        return SF_OK;
    char title[128];
    snprintf(title, sizeof title, "t = %.2f s after opening, %d grains out", t,
             sf_silo_exit_count(ctx->silo));
    o->next_t += o->interval;
    return sf_movie_add_frame(o->movie, ctx->silo, title, msg, len);
}

static int finish(void *user, const sf_run_context *ctx, sf_run_record *record, char *msg,
                  size_t len)
{
    movie_obs *o = user;
    if (!o->movie)
        return SF_OK; /* never opened: nothing to film */
    char path[4096];
    if (sf_path_join(path, sizeof path, ctx->out_dir, "movie.mp4") != SF_OK) {
        snprintf(msg, len, "output folder name too long");
        return SF_ERR_INVALID;
    }
    int frames = sf_movie_frames(o->movie);
    int rc = sf_movie_encode(o->movie, path, MOVIE_FPS, msg, len);
    /* Ctrl-C reaches ffmpeg too (one process group), which then fails: that is the stop the
     * user asked for, not a failure of the run. */
    if (rc != SF_OK && sf_cli_stop_requested()) {
        snprintf(msg, len, "interrupted while encoding movie.mp4; no summary.json was written");
        return SF_ERR_INTERRUPTED;
    }
    if (rc != SF_OK)
        return rc;
    sf_run_record_movie *m = &record->movie;
    m->present = true;
    snprintf(m->file, sizeof m->file, "movie.mp4");
    m->frames = frames;
    m->fps = MOVIE_FPS;
    m->frame_interval = o->interval;
    return SF_OK;
}

static void destroy(void *user)
{
    movie_obs *o = user;
    if (!o)
        return;
    sf_movie_close(o->movie);
    /* An encoding cut short leaves ffmpeg's log, which keeps the frames folder from going. */
    if (o->frames_dir[0]) {
        char log[4200];
        snprintf(log, sizeof log, "%s/ffmpeg.log", o->frames_dir);
        unlink(log);
        rmdir(o->frames_dir);
    }
    free(o);
}

int sf_cli_movie_observer(const sf_config *cfg, sf_run_observer *out, char *msg, size_t len)
{
    (void)msg;
    (void)len;
    movie_obs *o = calloc(1, sizeof *o);
    if (!o)
        return SF_ERR_NOMEM;
    o->px_per_d = cfg->snapshot_scale > 0 ? cfg->snapshot_scale : 6.0;
    memset(out, 0, sizeof *out);
    out->name = "movie";
    out->user = o;
    out->begin = begin;
    out->step = step;
    out->finish = finish;
    out->destroy = destroy;
    return SF_OK;
}
