/* Atomic files: temporary file in the destination's folder, fsync, rename, fsync the folder. */
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <stdbool.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "siloflow/io.h"

struct sf_atomic_file {
    FILE *stream;
    char *path; /* destination */
    char *tmp;  /* temporary file beside it */
    char *dir;  /* folder of both, for the fsync that makes the rename durable */
};

static int fail(char *msg, size_t len, int status, const char *fmt, const char *path, int err)
{
    if (msg && len)
        snprintf(msg, len, fmt, path, strerror(err));
    return status;
}

static char *dup_str(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

int sf_path_join(char *buf, size_t len, const char *dir, const char *name)
{
    size_t dn = strlen(dir);
    int n;
    if (dn == 0)
        n = snprintf(buf, len, "%s", name);
    else if (dir[dn - 1] == '/')
        n = snprintf(buf, len, "%s%s", dir, name);
    else
        n = snprintf(buf, len, "%s/%s", dir, name);
    return n < 0 || (size_t)n >= len ? SF_ERR_INVALID : SF_OK;
}

static void free_file(sf_atomic_file *f)
{
    if (!f)
        return;
    free(f->path);
    free(f->tmp);
    free(f->dir);
    free(f);
}

int sf_atomic_open(const char *path, sf_atomic_file **out, char *msg, size_t msg_len)
{
    *out = NULL;
    if (!path || !path[0]) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "empty output path");
        return SF_ERR_INVALID;
    }
    sf_atomic_file *f = calloc(1, sizeof *f);
    if (!f)
        return SF_ERR_NOMEM;
    f->path = dup_str(path);
    const char *slash = strrchr(path, '/');
    size_t dn = slash ? (size_t)(slash - path) : 0;
    const char *base = slash ? slash + 1 : path;
    f->dir = malloc(dn + 2);
    f->tmp = malloc(strlen(path) + 16);  /* "/." + "." + 6 hex digits + NUL */
    if (!f->path || !f->dir || !f->tmp) {
        free_file(f);
        return SF_ERR_NOMEM;
    }
    if (slash) {
        memcpy(f->dir, path, dn ? dn : 1); /* "/name" lives in "/" */
        f->dir[dn ? dn : 1] = '\0';
    } else {
        strcpy(f->dir, ".");
    }
    /* A dot name, so a half-written file never looks like a result to a glob. The file is
     * made by open() with mode 0666, so the kernel applies the umask as for any file the user
     * creates (mkstemp would make it 0600, and reading the umask means changing it, which is
     * not safe while other threads create files). */
    int fd = -1, err = 0;
    struct timespec ts;
    clock_gettime(CLOCK_REALTIME, &ts);
    uint64_t salt = (uint64_t)ts.tv_nsec ^ ((uint64_t)ts.tv_sec << 30) ^ (uint64_t)(uintptr_t)f;
    for (int attempt = 0; attempt < 100 && fd < 0; attempt++) {
        salt = salt * 6364136223846793005ULL + 1442695040888963407ULL;
        sprintf(f->tmp, "%.*s%s.%s.%06llx", (int)dn, path, slash ? "/" : "", base,
                (unsigned long long)(salt >> 40));
        fd = open(f->tmp, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        err = errno;
        if (fd < 0 && err != EEXIST)
            break;
    }
    if (fd < 0) {
        int rc = fail(msg, msg_len, SF_ERR_IO, "%s: cannot create a file beside it: %s", path, err);
        free_file(f);
        return rc;
    }
    f->stream = fdopen(fd, "w");
    if (!f->stream) {
        err = errno;
        close(fd);
        unlink(f->tmp);
        free_file(f);
        return fail(msg, msg_len, SF_ERR_IO, "%s: %s", path, err);
    }
    *out = f;
    return SF_OK;
}

FILE *sf_atomic_stream(sf_atomic_file *f) { return f ? f->stream : NULL; }

const char *sf_atomic_temp_path(const sf_atomic_file *f) { return f ? f->tmp : NULL; }

void sf_atomic_abort(sf_atomic_file *f)
{
    if (!f)
        return;
    if (f->stream)
        fclose(f->stream);
    unlink(f->tmp);
    free_file(f);
}

int sf_atomic_commit(sf_atomic_file *f, char *msg, size_t msg_len)
{
    if (!f)
        return SF_ERR_INVALID;
    int err = 0;
    if (ferror(f->stream) || fflush(f->stream) != 0)
        err = errno ? errno : EIO;
    if (!err && fsync(fileno(f->stream)) != 0)
        err = errno;
    if (fclose(f->stream) != 0 && !err)
        err = errno;
    f->stream = NULL;
    if (err) {
        unlink(f->tmp);
        int rc = fail(msg, msg_len, SF_ERR_IO, "%s: write failed: %s", f->path, err);
        free_file(f);
        return rc;
    }
    if (rename(f->tmp, f->path) != 0) {
        err = errno;
        unlink(f->tmp);
        int rc = fail(msg, msg_len, SF_ERR_IO, "%s: cannot rename into place: %s", f->path, err);
        free_file(f);
        return rc;
    }
    int dfd = open(f->dir, O_RDONLY | O_DIRECTORY);
    if (dfd >= 0) {
        /* Some file systems refuse fsync on a folder; the file itself is already durable. */
        (void)fsync(dfd);
        close(dfd);
    }
    free_file(f);
    return SF_OK;
}

int sf_atomic_write(const char *path, const void *data, size_t len, char *msg, size_t msg_len)
{
    sf_atomic_file *f;
    int rc = sf_atomic_open(path, &f, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    if (len > 0 && fwrite(data, 1, len, f->stream) != len) {
        int err = errno;
        sf_atomic_abort(f);
        return fail(msg, msg_len, SF_ERR_IO, "%s: write failed: %s", path, err);
    }
    return sf_atomic_commit(f, msg, msg_len);
}

int sf_make_dirs(const char *path, char *msg, size_t msg_len)
{
    if (!path || !path[0]) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "empty folder name");
        return SF_ERR_INVALID;
    }
    char *p = dup_str(path);
    if (!p)
        return SF_ERR_NOMEM;
    int rc = SF_OK;
    for (char *s = p + 1;; s++) {
        char saved = *s;
        if (saved != '/' && saved != '\0')
            continue;
        *s = '\0';
        if (mkdir(p, 0777) != 0 && errno != EEXIST) {
            rc = fail(msg, msg_len, SF_ERR_IO, "%s: cannot create the folder: %s", p, errno);
            break;
        }
        struct stat st;
        if (stat(p, &st) != 0 || !S_ISDIR(st.st_mode)) {
            rc = SF_ERR_IO;
            if (msg && msg_len)
                snprintf(msg, msg_len, "%s: exists and is not a folder", p);
            break;
        }
        *s = saved;
        if (saved == '\0')
            break;
    }
    free(p);
    return rc;
}

/* ".NAME.HEX" with NAME one of names and at least six hex digits: the temporary that
 * sf_atomic_open makes beside DIR/NAME. */
static bool is_leftover(const char *entry, const char *const *names)
{
    if (entry[0] != '.')
        return false;
    const char *dot = strrchr(entry, '.');
    if (dot == entry || strlen(dot + 1) < 6)
        return false;
    for (const char *p = dot + 1; *p; p++)
        if (!isxdigit((unsigned char)*p))
            return false;
    const size_t n = (size_t)(dot - entry - 1);
    for (int i = 0; names[i]; i++)
        if (strlen(names[i]) == n && strncmp(names[i], entry + 1, n) == 0)
            return true;
    return false;
}

int sf_atomic_clear_leftovers(const char *dir, const char *const *names, char *msg,
                              size_t msg_len)
{
    DIR *dp = opendir(dir);
    if (!dp)
        return fail(msg, msg_len, SF_ERR_IO, "%s: cannot read the folder: %s", dir, errno);
    int rc = SF_OK;
    struct dirent *e;
    char path[4096];
    while (rc == SF_OK && (e = readdir(dp)) != NULL) {
        if (!is_leftover(e->d_name, names) ||
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name) >= (int)sizeof path)
            continue;
        if (unlink(path) != 0 && errno != ENOENT)
            rc = fail(msg, msg_len, SF_ERR_IO, "%s: cannot remove what a killed writer left: %s",
                      path, errno);
    }
    closedir(dp);
    return rc;
}
