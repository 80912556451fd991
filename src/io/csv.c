/* CSV tables: a header line naming every column, then plain rows; no comment lines. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>

#include "siloflow/io.h"

const char *const sf_exits_csv_columns[] = {"grain", "t", "x", "vx", "vy", "omega", "mass"};
const int sf_exits_csv_column_count =
    (int)(sizeof sf_exits_csv_columns / sizeof sf_exits_csv_columns[0]);

static void write_header(FILE *s, const char *const *columns, int ncols)
{
    for (int j = 0; j < ncols; j++)
        fprintf(s, "%s%s", j ? "," : "", columns[j]);
    fputc('\n', s);
}

/* Checks the rows given, opens the file atomically and writes the header. */
static int open_rows(const char *path, int count, bool given, const char *what,
                     const char *const *columns, int ncols, sf_atomic_file **f, char *msg,
                     size_t msg_len)
{
    if (count < 0 || (count > 0 && !given)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: no %s to write", path, what);
        return SF_ERR_INVALID;
    }
    int rc = sf_atomic_open(path, f, msg, msg_len);
    if (rc == SF_OK)
        write_header(sf_atomic_stream(*f), columns, ncols);
    return rc;
}

int sf_csv_write_exits(const char *path, const sf_exit_event *ev, int count, char *msg,
                       size_t msg_len)
{
    sf_atomic_file *f;
    int rc = open_rows(path, count, ev != NULL, "events", sf_exits_csv_columns,
                       sf_exits_csv_column_count, &f, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    FILE *s = sf_atomic_stream(f);
    /* The row must follow sf_exits_csv_columns exactly; tests read the header back. */
    for (int i = 0; i < count; i++)
        fprintf(s, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", ev[i].grain, ev[i].t, ev[i].x,
                ev[i].vx, ev[i].vy, ev[i].omega, ev[i].mass);
    return sf_atomic_commit(f, msg, msg_len);
}

int sf_csv_write_table(const char *path, const char *const *columns, int ncols,
                       const double *values, int nrows, char *msg, size_t msg_len)
{
    if (ncols <= 0 || !columns || nrows < 0 || (nrows > 0 && !values)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: invalid table (%d columns, %d rows)", path, ncols, nrows);
        return SF_ERR_INVALID;
    }
    sf_atomic_file *f;
    int rc = sf_atomic_open(path, &f, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    FILE *s = sf_atomic_stream(f);
    write_header(s, columns, ncols);
    for (int i = 0; i < nrows; i++) {
        for (int j = 0; j < ncols; j++) {
            double v = values[(size_t)i * (size_t)ncols + (size_t)j];
            if (j)
                fputc(',', s);
            if (isfinite(v))
                fprintf(s, "%.17g", v);
        }
        fputc('\n', s);
    }
    return sf_atomic_commit(f, msg, msg_len);
}

const char *const sf_avalanches_csv_columns[] = {
    "index",    "size",     "start_time",        "end_time",
    "end",      "arch_size", "arch_aspect_ratio", "arch_ycm",
    "side_to_side_fraction", "last_exit_time", "restarted", "triggers"};
const int sf_avalanches_csv_column_count =
    (int)(sizeof sf_avalanches_csv_columns / sizeof sf_avalanches_csv_columns[0]);

/* A number, or an empty cell when not measured. */
static void cell(FILE *s, double v)
{
    fputc(',', s);
    if (isfinite(v))
        fprintf(s, "%.17g", v);
}

int sf_csv_write_avalanches(const char *path, const sf_avalanche *a, const sf_avalanche_arch *arch,
                            int count, char *msg, size_t msg_len)
{
    sf_atomic_file *f;
    int rc = open_rows(path, count, a != NULL, "avalanches", sf_avalanches_csv_columns,
                       sf_avalanches_csv_column_count, &f, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    FILE *s = sf_atomic_stream(f);
    for (int i = 0; i < count; i++) {
        const sf_avalanche_arch m = arch ? arch[i] : sf_avalanche_arch_none();
        fprintf(s, "%d,%d,%.17g,%.17g,%s", i, a[i].size, a[i].start_time, a[i].end_time,
                sf_avalanche_end_name(a[i].end));
        cell(s, m.size);
        cell(s, m.aspect_ratio);
        cell(s, m.ycm);
        cell(s, m.side_to_side);
        fprintf(s, ",%.17g,%d,%d\n", a[i].last_exit_time, a[i].restarted, a[i].triggers);
    }
    return sf_atomic_commit(f, msg, msg_len);
}

/* The end named by the first `len` characters of `text`; -1 when none. */
static int end_of_name(const char *text, size_t len)
{
    for (int e = SF_AVALANCHE_CLOGGED; e <= SF_AVALANCHE_TIME_LIMIT; e++) {
        const char *name = sf_avalanche_end_name((sf_avalanche_end)e);
        if (strlen(name) == len && strncmp(text, name, len) == 0)
            return e;
    }
    return -1;
}

/* Row `index` of avalanches.csv: its size and whether it was censored. */
static bool parse_avalanche_row(const char *line, int index, double *size, bool *censored)
{
    char *end;
    errno = 0;
    long i = strtol(line, &end, 10);
    if (end == line || *end != ',' || i != index)
        return false;
    const char *p = end + 1;
    long s = strtol(p, &end, 10);
    if (end == p || *end != ',' || s < 0 || s > INT_MAX || errno)
        return false;
    p = end + 1;
    for (int skip = 0; skip < 2; skip++) { /* start_time, end_time */
        p = strchr(p, ',');
        if (!p)
            return false;
        p++;
    }
    const int e = end_of_name(p, strcspn(p, ",\r\n"));
    if (e < 0)
        return false;
    *size = (double)s;
    *censored = e != SF_AVALANCHE_CLOGGED;
    return true;
}

int sf_csv_read_avalanche_sizes(const char *path, double **sizes, bool **censored, int *n,
                                char *msg, size_t msg_len)
{
    *sizes = NULL;
    *censored = NULL;
    *n = 0;
    FILE *f = fopen(path, "r");
    if (!f) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: cannot be read: %s", path, strerror(errno));
        return SF_ERR_IO;
    }
    char *line = NULL;
    size_t cap = 0;
    ssize_t got;
    int rc = SF_OK, rows = 0, room = 0;
    double *s = NULL;
    bool *c = NULL;
    char header[512] = "";
    for (int j = 0; j < sf_avalanches_csv_column_count; j++) {
        strncat(header, j ? "," : "", sizeof header - strlen(header) - 1);
        strncat(header, sf_avalanches_csv_columns[j], sizeof header - strlen(header) - 1);
    }
    if ((got = getline(&line, &cap, f)) < 0 || strncmp(line, header, strlen(header)) != 0 ||
        strspn(line + strlen(header), "\r\n") != strlen(line + strlen(header))) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s:1: expected the header %s", path, header);
        rc = SF_ERR_INVALID;
    }
    while (rc == SF_OK && (got = getline(&line, &cap, f)) >= 0) {
        if (rows == room) {
            room = room ? 2 * room : 256;
            double *s2 = realloc(s, (size_t)room * sizeof *s2);
            if (s2)
                s = s2;
            bool *c2 = realloc(c, (size_t)room * sizeof *c2);
            if (c2)
                c = c2;
            if (!s2 || !c2) {
                if (msg && msg_len)
                    snprintf(msg, msg_len, "%s: out of memory", path);
                rc = SF_ERR_NOMEM;
                break;
            }
        }
        if (!parse_avalanche_row(line, rows, &s[rows], &c[rows])) {
            if (msg && msg_len)
                snprintf(msg, msg_len,
                         "%s:%d: expected row %d: its index, a size (a whole number >= 0), two "
                         "times and an end (clogged, emptied or time_limit)",
                         path, rows + 2, rows);
            rc = SF_ERR_INVALID;
            break;
        }
        rows++;
    }
    if (rc == SF_OK && ferror(f)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: read error", path);
        rc = SF_ERR_IO;
    }
    free(line);
    fclose(f);
    if (rc != SF_OK || rows == 0) {
        free(s);
        free(c);
        return rc;
    }
    *sizes = s;
    *censored = c;
    *n = rows;
    return SF_OK;
}
