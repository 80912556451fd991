/*
 * What an interrupted run leaves in its folder, removed when a new run starts there: the io
 * layer's atomic temporaries (".exits.csv.1a2b3c", see src/io/atomic.c) of the run's outputs,
 * the frames of `--movie` (movie_frames/) and ffmpeg's partial file, and a movie.mp4 that
 * belongs to an earlier result. Runs as the first extra observer, whose begin is called only
 * after every check has passed and the earlier result (with --force) has been removed.
 */
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "cmd_paper.h"
#include "siloflow/io.h"

/* Outputs that are not in sf_run_output_files: the movie's. */
static const char *const movie_files[] = {"movie.mp4", NULL};

static bool is_output_name(const char *name, size_t n)
{
    for (int i = 0; sf_run_output_files[i]; i++)
        if (strlen(sf_run_output_files[i]) == n && strncmp(sf_run_output_files[i], name, n) == 0)
            return true;
    for (int i = 0; movie_files[i]; i++)
        if (strlen(movie_files[i]) == n && strncmp(movie_files[i], name, n) == 0)
            return true;
    return false;
}

/* ".NAME.HEX" with NAME an output and at least six hex digits: an atomic temporary. */
static bool is_temporary(const char *entry)
{
    if (entry[0] != '.')
        return false;
    const char *dot = strrchr(entry, '.');
    if (dot == entry)
        return false;
    size_t hex = strlen(dot + 1);
    if (hex < 6)
        return false;
    for (const char *p = dot + 1; *p; p++)
        if (!isxdigit((unsigned char)*p))
            return false;
    return is_output_name(entry + 1, (size_t)(dot - entry - 1));
}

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
    DIR *dp = opendir(dir);
    if (!dp)
        return SF_OK; /* nothing there yet */
    int rc = SF_OK;
    struct dirent *e;
    while (rc == SF_OK && (e = readdir(dp)) != NULL) {
        if (!is_temporary(e->d_name))
            continue;
        if (sf_path_join(path, sizeof path, dir, e->d_name) == SF_OK)
            rc = remove_path(path, msg, len);
    }
    closedir(dp);
    for (int i = 0; rc == SF_OK && movie_files[i]; i++) {
        char part[4200];
        if (sf_path_join(path, sizeof path, dir, movie_files[i]) != SF_OK)
            continue;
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
