/* CSV tables read back for drawing: every cell kept as text, numbers parsed on demand. */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "siloflow/status.h"
#include "siloflow/figures.h"
#include "siloflow/io.h"

struct sf_table {
    int ncols;
    char **names;
    int nrows, cap;
    char **cells; /* nrows * ncols, row-major */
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

static char *dup_str(const char *s)
{
    size_t n = strlen(s ? s : "");
    char *d = malloc(n + 1);
    if (d)
        memcpy(d, s ? s : "", n + 1);
    return d;
}

int sf_table_create(int ncols, const char *const *names, sf_table **out)
{
    if (!out)
        return SF_ERR_INVALID;
    *out = NULL;
    if (ncols < 1 || !names)
        return SF_ERR_INVALID;
    sf_table *t = calloc(1, sizeof *t);
    if (!t)
        return SF_ERR_NOMEM;
    t->names = calloc((size_t)ncols, sizeof *t->names);
    if (!t->names) {
        free(t);
        return SF_ERR_NOMEM;
    }
    t->ncols = ncols;
    for (int i = 0; i < ncols; i++) {
        t->names[i] = dup_str(names[i]);
        if (!t->names[i]) {
            sf_table_free(t);
            return SF_ERR_NOMEM;
        }
    }
    *out = t;
    return SF_OK;
}

void sf_table_free(sf_table *t)
{
    if (!t)
        return;
    for (int i = 0; i < t->ncols; i++)
        free(t->names ? t->names[i] : NULL);
    free(t->names);
    for (long i = 0; i < (long)t->nrows * t->ncols; i++)
        free(t->cells[i]);
    free(t->cells);
    free(t);
}

int sf_table_rows(const sf_table *t) { return t ? t->nrows : 0; }
int sf_table_cols(const sf_table *t) { return t ? t->ncols : 0; }

const char *sf_table_col_name(const sf_table *t, int col)
{
    if (!t || col < 0 || col >= t->ncols)
        return "";
    return t->names[col];
}

int sf_table_find(const sf_table *t, const char *name)
{
    if (!t || !name)
        return -1;
    for (int i = 0; i < t->ncols; i++)
        if (strcmp(t->names[i], name) == 0)
            return i;
    return -1;
}

const char *sf_table_cell(const sf_table *t, int row, int col)
{
    if (!t || row < 0 || row >= t->nrows || col < 0 || col >= t->ncols)
        return "";
    return t->cells[(long)row * t->ncols + col];
}

double sf_table_num(const sf_table *t, int row, int col)
{
    const char *s = sf_table_cell(t, row, col);
    while (*s == ' ')
        s++;
    if (*s == '\0')
        return NAN;
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s)
        return NAN;
    while (*end == ' ')
        end++;
    if (*end != '\0')
        return NAN;
    return v;
}

double sf_table_num_by(const sf_table *t, int row, const char *name)
{
    int c = sf_table_find(t, name);
    return c < 0 ? NAN : sf_table_num(t, row, c);
}

const char *sf_table_text_by(const sf_table *t, int row, const char *name)
{
    int c = sf_table_find(t, name);
    return c < 0 ? "" : sf_table_cell(t, row, c);
}

static int grow(sf_table *t)
{
    if (t->nrows < t->cap)
        return SF_OK;
    int cap = t->cap ? 2 * t->cap : 16;
    char **c = realloc(t->cells, (size_t)cap * (size_t)t->ncols * sizeof *c);
    if (!c)
        return SF_ERR_NOMEM;
    t->cells = c;
    t->cap = cap;
    return SF_OK;
}

int sf_table_add_row(sf_table *t, const char *const *cells)
{
    if (!t || !cells)
        return SF_ERR_INVALID;
    int rc = grow(t);
    if (rc != SF_OK)
        return rc;
    char **row = t->cells + (long)t->nrows * t->ncols;
    for (int i = 0; i < t->ncols; i++) {
        row[i] = dup_str(cells[i]);
        if (!row[i]) {
            for (int k = 0; k < i; k++)
                free(row[k]);
            return SF_ERR_NOMEM;
        }
    }
    t->nrows++;
    return SF_OK;
}

int sf_table_append(sf_table *dst, const sf_table *src)
{
    if (!dst || !src)
        return SF_ERR_INVALID;
    int *map = malloc((size_t)dst->ncols * sizeof *map);
    const char **row = malloc((size_t)dst->ncols * sizeof *row);
    if (!map || !row) {
        free(map);
        free(row);
        return SF_ERR_NOMEM;
    }
    for (int i = 0; i < dst->ncols; i++)
        map[i] = sf_table_find(src, dst->names[i]);
    int rc = SF_OK;
    for (int r = 0; r < src->nrows && rc == SF_OK; r++) {
        for (int i = 0; i < dst->ncols; i++)
            row[i] = map[i] < 0 ? "" : sf_table_cell(src, r, map[i]);
        rc = sf_table_add_row(dst, row);
    }
    free(map);
    free(row);
    return rc;
}

/* Splits one CSV record (which may span lines inside quotes) into cells. Returns the number of
 * cells, or -1 on an unterminated quote at end of file, -2 on allocation failure. */
typedef struct record {
    char **cells;
    int n, cap;
} record;

static void record_clear(record *r)
{
    for (int i = 0; i < r->n; i++)
        free(r->cells[i]);
    r->n = 0;
}

static int record_push(record *r, const char *s, size_t len)
{
    if (r->n == r->cap) {
        int cap = r->cap ? 2 * r->cap : 16;
        char **c = realloc(r->cells, (size_t)cap * sizeof *c);
        if (!c)
            return -2;
        r->cells = c;
        r->cap = cap;
    }
    char *d = malloc(len + 1);
    if (!d)
        return -2;
    memcpy(d, s, len);
    d[len] = '\0';
    r->cells[r->n++] = d;
    return 0;
}

/* Reads the next record from f. Returns 1 when a record was read, 0 at end of file, negative on
 * error (-1 unterminated quote, -2 memory). Blank lines are skipped. */
static int read_record(FILE *f, record *r, long *line)
{
    record_clear(r);
    size_t cap = 256, len = 0;
    char *buf = malloc(cap);
    if (!buf)
        return -2;
    int c, any = 0, quoted = 0, in_quotes = 0, rc = 0;
    for (;;) {
        c = fgetc(f);
        if (c == EOF) {
            if (in_quotes) {
                rc = -1;
                break;
            }
            if (any || len > 0 || r->n > 0)
                rc = record_push(r, buf, len) == 0 ? 1 : -2;
            break;
        }
        any = 1;
        if (in_quotes) {
            if (c == '"') {
                int d = fgetc(f);
                if (d == '"') {
                    c = '"';
                } else {
                    in_quotes = 0;
                    if (d != EOF)
                        ungetc(d, f);
                    continue;
                }
            } else if (c == '\n') {
                (*line)++;
            }
        } else if (c == '"' && len == 0 && !quoted) {
            in_quotes = quoted = 1;
            continue;
        } else if (c == ',') {
            if (record_push(r, buf, len) != 0) {
                rc = -2;
                break;
            }
            len = 0;
            quoted = 0;
            continue;
        } else if (c == '\r') {
            continue;
        } else if (c == '\n') {
            (*line)++;
            if (len == 0 && r->n == 0 && !quoted) {
                any = 0; /* blank line */
                continue;
            }
            rc = record_push(r, buf, len) == 0 ? 1 : -2;
            break;
        }
        if (len + 1 >= cap) {
            cap *= 2;
            char *nb = realloc(buf, cap);
            if (!nb) {
                rc = -2;
                break;
            }
            buf = nb;
        }
        buf[len++] = (char)c;
    }
    free(buf);
    return rc;
}

int sf_table_read(const char *path, sf_table **out, char *msg, size_t msg_len)
{
    if (!out || !path) {
        set_msg(msg, msg_len, "sf_table_read: path and out are required");
        return SF_ERR_INVALID;
    }
    *out = NULL;
    FILE *f = fopen(path, "rb");
    if (!f) {
        set_msg(msg, msg_len, "%s: cannot open: %s", path, strerror(errno));
        return SF_ERR_IO;
    }
    record r = {0};
    long line = 0;
    int rc = read_record(f, &r, &line);
    if (rc <= 0) {
        set_msg(msg, msg_len, rc == 0 ? "%s: empty file (a header line was expected)"
                                      : "%s: unreadable header line",
                path);
        record_clear(&r);
        free(r.cells);
        fclose(f);
        return rc == -2 ? SF_ERR_NOMEM : SF_ERR_IO;
    }
    sf_table *t = NULL;
    rc = sf_table_create(r.n, (const char *const *)r.cells, &t);
    if (rc != SF_OK) {
        record_clear(&r);
        free(r.cells);
        fclose(f);
        set_msg(msg, msg_len, "%s: out of memory", path);
        return rc;
    }
    for (;;) {
        long start = line + 1;
        rc = read_record(f, &r, &line);
        if (rc == 0)
            break;
        if (rc < 0) {
            set_msg(msg, msg_len, rc == -1 ? "%s:%ld: unterminated quoted cell" : "%s: out of memory",
                    path, start);
            rc = rc == -1 ? SF_ERR_IO : SF_ERR_NOMEM;
            goto fail;
        }
        if (r.n != t->ncols) {
            set_msg(msg, msg_len, "%s:%ld: %d cells, but the header names %d columns", path, start,
                    r.n, t->ncols);
            rc = SF_ERR_IO;
            goto fail;
        }
        rc = sf_table_add_row(t, (const char *const *)r.cells);
        if (rc != SF_OK) {
            set_msg(msg, msg_len, "%s: out of memory", path);
            goto fail;
        }
    }
    record_clear(&r);
    free(r.cells);
    fclose(f);
    *out = t;
    return SF_OK;
fail:
    record_clear(&r);
    free(r.cells);
    fclose(f);
    sf_table_free(t);
    return rc;
}

static void write_cell(FILE *f, const char *s)
{
    if (strpbrk(s, ",\"\n\r") == NULL) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s, f);
    }
    fputc('"', f);
}

int sf_table_write(const sf_table *t, const char *path, char *msg, size_t msg_len)
{
    if (!t || !path) {
        set_msg(msg, msg_len, "sf_table_write: table and path are required");
        return SF_ERR_INVALID;
    }
    /* The io layer's atomic writer: a dot file beside the destination, created with the
     * umask applied as for any file the user creates, fsync'd and renamed into place. */
    sf_atomic_file *af;
    int rc = sf_atomic_open(path, &af, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    FILE *f = sf_atomic_stream(af);
    for (int i = 0; i < t->ncols; i++) {
        if (i)
            fputc(',', f);
        write_cell(f, t->names[i]);
    }
    fputc('\n', f);
    for (int r = 0; r < t->nrows; r++) {
        for (int i = 0; i < t->ncols; i++) {
            if (i)
                fputc(',', f);
            write_cell(f, sf_table_cell(t, r, i));
        }
        fputc('\n', f);
    }
    return sf_atomic_commit(af, msg, msg_len);
}
