/*
 * What an interrupted `run --movie` leaves in its folder, removed when a new run starts there:
 * the frames (movie_frames/), ffmpeg's partial file, and a movie.mp4 that belongs to an earlier
 * result (the run layer removes its own outputs and their temporaries). Runs as the first extra
 * observer, whose begin is called only after every check has passed and the earlier result
 * (with --force) has been removed.
 */
#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cmd_paper.h"
#include "siloflow/io.h"

static int remove_path(const char *path, char *msg, size_t len)
{
    if (unlink(path) == 0 || errno == ENOENT)
        return SF_OK;
    snprintf(msg, len, "%s: cannot remove what an earlier run left: %s", path, strerror(errno));
    return SF_ERR_IO;
}

int sf_cli_clear_litter(const char *dir, char *msg, size_t len)
{
    char path[4096];
    DIR *dp;
    struct dirent *e;
    int rc = SF_OK;
    if (sf_path_join(path, sizeof path, dir, "movie.mp4") == SF_OK) {
        char part[4200];
        snprintf(part, sizeof part, "%s.part.mp4", path);
        rc = remove_path(path, msg, len);
        if (rc == SF_OK)
            rc = remove_path(part, msg, len);
    }
    /* movie_frames/: the frames and ffmpeg's log, nothing else (a folder the user filled is
     * left as it is). */
    char frames[4096];
    if (rc == SF_OK && sf_path_join(frames, sizeof frames, dir, "movie_frames") == SF_OK &&
        (dp = opendir(frames)) != NULL) {
        while (rc == SF_OK && (e = readdir(dp)) != NULL) {
            if (strncmp(e->d_name, "frame_", 6) != 0 && strcmp(e->d_name, "ffmpeg.log") != 0)
                continue;
            if (sf_path_join(path, sizeof path, frames, e->d_name) == SF_OK)
                rc = remove_path(path, msg, len);
        }
        closedir(dp);
        if (rc == SF_OK)
            rmdir(frames);
    }
    return rc;
}

static int begin(void *user, const sf_run_context *ctx, char *msg, size_t len)
{
    (void)user;
    return sf_cli_clear_litter(ctx->out_dir, msg, len);
}

int sf_cli_litter_observer(const sf_config *cfg, sf_run_observer *out, char *msg, size_t len)
{
    (void)cfg;
    (void)msg;
    (void)len;
    memset(out, 0, sizeof *out);
    out->name = "litter";
    out->begin = begin;
    return SF_OK;
}
