/* Discharge movies: frames drawn by the snapshot renderer, encoded by the ffmpeg program. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "siloflow/status.h"
#include "siloflow/figures.h"
#include "siloflow/io.h"

struct sf_movie {
    char dir[1024];
    sf_snapshot_def def;
    int frames;
};

static void set_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

/* The full path of a program found on PATH, or "" when it is not there. */
static void find_program(const char *name, char *out, size_t len)
{
    out[0] = '\0';
    const char *path = getenv("PATH");
    if (!path || !*path)
        path = "/usr/local/bin:/usr/bin:/bin";
    while (*path) {
        size_t n = strcspn(path, ":");
        if (n > 0 && n + strlen(name) + 2 < len) {
            snprintf(out, len, "%.*s/%s", (int)n, path, name);
            if (access(out, X_OK) == 0)
                return;
        }
        path += n;
        if (*path == ':')
            path++;
    }
    out[0] = '\0';
}

int sf_movie_check_encoder(char *msg, size_t msg_len)
{
    char prog[1024];
    find_program("ffmpeg", prog, sizeof prog);
    if (!prog[0]) {
        set_msg(msg, msg_len, "--movie needs the ffmpeg program, which is not on the PATH "
                              "(Debian: apt-get install ffmpeg, or scripts/setup.sh)");
        return SF_ERR_UNSUPPORTED;
    }
    return SF_OK;
}

static void remove_frames(const char *dir)
{
    DIR *dp = opendir(dir);
    if (!dp)
        return;
    struct dirent *e;
    char path[1400];
    while ((e = readdir(dp)) != NULL) {
        if (strncmp(e->d_name, "frame_", 6) != 0)
            continue;
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        unlink(path);
    }
    closedir(dp);
}

int sf_movie_open(const char *frames_dir, double px_per_d, double y_max, double speed_max,
                  sf_movie **out, char *msg, size_t msg_len)
{
    if (!out || !frames_dir || strlen(frames_dir) >= sizeof((sf_movie *)0)->dir) {
        set_msg(msg, msg_len, "movie: a frames folder (shorter than 1024 bytes) is required");
        return SF_ERR_INVALID;
    }
    *out = NULL;
    if (!(px_per_d >= 1.0 && px_per_d <= 100.0) || !(y_max >= 0.0) || !(speed_max >= 0.0)) {
        set_msg(msg, msg_len, "movie: scale %g px/d (allowed 1..100), y_max %g d and speed_max "
                              "%g m/s (allowed >= 0)",
                px_per_d, y_max, speed_max);
        return SF_ERR_INVALID;
    }
    int rc = sf_make_dirs(frames_dir, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_movie *m = calloc(1, sizeof *m);
    if (!m)
        return SF_ERR_NOMEM;
    snprintf(m->dir, sizeof m->dir, "%s", frames_dir);
    m->def = sf_default_snapshot_def();
    m->def.px_per_d = px_per_d;
    m->def.y_max = y_max;
    m->def.speed_max = speed_max;
    remove_frames(m->dir);
    *out = m;
    return SF_OK;
}

int sf_movie_frames(const sf_movie *m) { return m ? m->frames : 0; }

int sf_movie_add_frame(sf_movie *m, const sf_silo *silo, const char *title, char *msg,
                       size_t msg_len)
{
    if (!m || !silo)
        return SF_ERR_INVALID;
    if (m->frames >= 999999) {
        set_msg(msg, msg_len, "movie: more than 999999 frames");
        return SF_ERR_INVALID;
    }
    char path[1100];
    snprintf(path, sizeof path, "%s/frame_%06d.png", m->dir, m->frames);
    m->def.title = title;
    int rc = sf_snapshot_write_png(silo, &m->def, path, msg, msg_len);
    m->def.title = NULL;
    if (rc == SF_OK)
        m->frames++;
    return rc;
}

/* The last non-empty line of a small text file, for error messages. */
static void last_line(const char *path, char *out, size_t len)
{
    out[0] = '\0';
    FILE *f = fopen(path, "r");
    if (!f)
        return;
    char line[512];
    while (fgets(line, sizeof line, f)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (line[0])
            snprintf(out, len, "%s", line);
    }
    fclose(f);
}

int sf_movie_encode(sf_movie *m, const char *path, double fps, char *msg, size_t msg_len)
{
    if (!m || !path || !(fps > 0 && fps <= 240)) {
        set_msg(msg, msg_len, "movie: an output path and 0 < fps <= 240 are required");
        return SF_ERR_INVALID;
    }
    if (m->frames < 1) {
        set_msg(msg, msg_len, "movie %s: no frame was drawn", path);
        return SF_ERR_INVALID;
    }
    char prog[1024];
    find_program("ffmpeg", prog, sizeof prog);
    if (!prog[0])
        return sf_movie_check_encoder(msg, msg_len);
    char pattern[1100], tmp[1100], log[1100], rate[32];
    snprintf(pattern, sizeof pattern, "%s/frame_%%06d.png", m->dir);
    snprintf(log, sizeof log, "%s/ffmpeg.log", m->dir);
    /* ffmpeg picks the container from the extension, so the temporary name keeps ".mp4". */
    snprintf(tmp, sizeof tmp, "%s.part.mp4", path);
    snprintf(rate, sizeof rate, "%g", fps);
    pid_t pid = fork();
    if (pid < 0) {
        set_msg(msg, msg_len, "movie %s: fork: %s", path, strerror(errno));
        return SF_ERR_IO;
    }
    if (pid == 0) {
        int fd = open(log, O_WRONLY | O_CREAT | O_TRUNC, 0666);
        int null = open("/dev/null", O_RDONLY);
        if (fd >= 0) {
            dup2(fd, STDOUT_FILENO);
            dup2(fd, STDERR_FILENO);
        }
        if (null >= 0)
            dup2(null, STDIN_FILENO);
        /* H.264 in yuv420p wants even sizes: pad the frames by at most a pixel. */
        execl(prog, "ffmpeg", "-nostdin", "-y", "-loglevel", "error", "-framerate", rate, "-i",
              pattern, "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2:0:0:white", "-c:v", "libx264",
              "-pix_fmt", "yuv420p", "-movflags", "+faststart", tmp, (char *)NULL);
        _exit(127);
    }
    int status = 0;
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            set_msg(msg, msg_len, "movie %s: waiting for ffmpeg: %s", path, strerror(errno));
            return SF_ERR_IO;
        }
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        char why[512];
        last_line(log, why, sizeof why);
        set_msg(msg, msg_len, "movie %s: ffmpeg failed (status %d)%s%s", path,
                WIFEXITED(status) ? WEXITSTATUS(status) : -1, why[0] ? ": " : "", why);
        unlink(tmp);
        return SF_ERR_IO;
    }
    if (rename(tmp, path) != 0) {
        set_msg(msg, msg_len, "movie %s: %s", path, strerror(errno));
        unlink(tmp);
        return SF_ERR_IO;
    }
    remove_frames(m->dir);
    unlink(log);
    rmdir(m->dir);
    return SF_OK;
}

void sf_movie_close(sf_movie *m)
{
    if (!m)
        return;
    remove_frames(m->dir);
    rmdir(m->dir);
    free(m);
}
