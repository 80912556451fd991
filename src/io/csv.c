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

void sf_csv_write_exits_header(FILE *s)
{
    write_header(s, sf_exits_csv_columns, sf_exits_csv_column_count);
}

void sf_csv_write_exit_rows(FILE *s, const sf_exit_event *ev, int count)
{
    /* The row must follow sf_exits_csv_columns exactly; tests read the header back. */
    for (int i = 0; i < count; i++)
        fprintf(s, "%d,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", ev[i].grain, ev[i].t, ev[i].x,
                ev[i].vx, ev[i].vy, ev[i].omega, ev[i].mass);
}

int sf_csv_write_exits(const char *path, const sf_exit_event *ev, int count, char *msg,
                       size_t msg_len)
{
    sf_atomic_file *f;
    int rc = open_rows(path, count, ev != NULL, "events", sf_exits_csv_columns,
                       sf_exits_csv_column_count, &f, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_csv_write_exit_rows(sf_atomic_stream(f), ev, count);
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

/* The end named by `text`; -1 when none. */
static int end_of_name(const char *text)
{
    for (int e = SF_AVALANCHE_CLOGGED; e <= SF_AVALANCHE_TIME_LIMIT; e++)
        if (strcmp(text, sf_avalanche_end_name((sf_avalanche_end)e)) == 0)
            return e;
    return -1;
}

/* A whole number from min to INT_MAX filling the cell. */
static bool int_cell(const char *c, long min, long *v)
{
    char *end;
    errno = 0;
    *v = strtol(c, &end, 10);
    return end != c && *end == '\0' && !errno && *v >= min && *v <= INT_MAX;
}

/* A number filling the cell; an empty cell is NAN when allowed. */
static bool num_cell(const char *c, bool empty_ok, double *v)
{
    if (!*c) {
        *v = NAN;
        return empty_ok;
    }
    char *end;
    errno = 0;
    *v = strtod(c, &end);
    return end != c && *end == '\0' && !errno;
}

/* Row `index` of avalanches.csv (line without its end of line) of `cols` cells, split in place:
 * every column, or (files written before it existed) all but `triggers`, then 1. */
static bool parse_avalanche_row(char *line, int cols, int index, sf_avalanche *a,
                                sf_avalanche_arch *m)
{
    enum { COLS = 12 };
    char *cell[COLS];
    int n = 0;
    for (char *p = line;; n++) {
        if (n < COLS)
            cell[n] = p;
        char *comma = strchr(p, ',');
        if (!comma)
            break;
        *comma = '\0';
        p = comma + 1;
    }
    long idx, size, restarted, triggers;
    double arch[4];
    triggers = 1;
    if (n + 1 != cols || sf_avalanches_csv_column_count != COLS || !int_cell(cell[0], 0, &idx) ||
        idx != index || !int_cell(cell[1], 0, &size) || !num_cell(cell[2], false, &a->start_time) ||
        !num_cell(cell[3], false, &a->end_time) || !num_cell(cell[9], false, &a->last_exit_time) ||
        !int_cell(cell[10], 0, &restarted) || (cols == COLS && !int_cell(cell[11], 0, &triggers)))
        return false;
    const int e = end_of_name(cell[4]);
    if (e < 0)
        return false;
    for (int k = 0; k < 4; k++)
        if (!num_cell(cell[5 + k], true, &arch[k]))
            return false;
    a->size = (int)size;
    a->restarted = (int)restarted;
    a->triggers = (int)triggers;
    a->end = (sf_avalanche_end)e;
    *m = (sf_avalanche_arch){arch[0], arch[1], arch[2], arch[3]};
    return true;
}

int sf_csv_read_avalanches(const char *path, sf_avalanche **a_out, sf_avalanche_arch **arch_out,
                           int *n, char *msg, size_t msg_len)
{
    *a_out = NULL;
    *arch_out = NULL;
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
    sf_avalanche *a = NULL;
    sf_avalanche_arch *m = NULL;
    /* The header of every column, or of all but the last (`triggers`, added later). */
    char header[512] = "";
    size_t older = 0;
    for (int j = 0; j < sf_avalanches_csv_column_count; j++) {
        if (j == sf_avalanches_csv_column_count - 1)
            older = strlen(header);
        strncat(header, j ? "," : "", sizeof header - strlen(header) - 1);
        strncat(header, sf_avalanches_csv_columns[j], sizeof header - strlen(header) - 1);
    }
    int cols = sf_avalanches_csv_column_count;
    got = getline(&line, &cap, f);
    const size_t body = got > 0 ? strcspn(line, "\r\n") : 0;
    if (got > 0 && body == older && strncmp(line, header, older) == 0)
        cols--;
    else if (got < 0 || body != strlen(header) || strncmp(line, header, body) != 0 ||
             strspn(line + body, "\r\n") != strlen(line + body)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s:1: expected the header %s", path, header);
        rc = SF_ERR_INVALID;
    }
    while (rc == SF_OK && (got = getline(&line, &cap, f)) >= 0) {
        if (rows == room) {
            room = room ? 2 * room : 256;
            sf_avalanche *a2 = realloc(a, (size_t)room * sizeof *a2);
            if (a2)
                a = a2;
            sf_avalanche_arch *m2 = realloc(m, (size_t)room * sizeof *m2);
            if (m2)
                m = m2;
            if (!a2 || !m2) {
                if (msg && msg_len)
                    snprintf(msg, msg_len, "%s: out of memory", path);
                rc = SF_ERR_NOMEM;
                break;
            }
        }
        line[strcspn(line, "\r\n")] = '\0';
        if (!parse_avalanche_row(line, cols, rows, &a[rows], &m[rows])) {
            if (msg && msg_len)
                snprintf(msg, msg_len,
                         "%s:%d: expected row %d: its index, a size (a whole number >= 0), two "
                         "times, an end (clogged, emptied or time_limit), four arch numbers (or "
                         "empty cells), a time and two counts",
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
        free(a);
        free(m);
        return rc;
    }
    *a_out = a;
    *arch_out = m;
    *n = rows;
    return SF_OK;
}

int sf_csv_read_avalanche_sizes(const char *path, double **sizes, bool **censored, int *n,
                                char *msg, size_t msg_len)
{
    *sizes = NULL;
    *censored = NULL;
    *n = 0;
    sf_avalanche *a;
    sf_avalanche_arch *m;
    int rows;
    int rc = sf_csv_read_avalanches(path, &a, &m, &rows, msg, msg_len);
    if (rc != SF_OK || rows == 0)
        return rc;
    double *s = malloc((size_t)rows * sizeof *s);
    bool *c = malloc((size_t)rows * sizeof *c);
    if (!s || !c) {
        free(s);
        free(c);
        free(a);
        free(m);
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: out of memory", path);
        return SF_ERR_NOMEM;
    }
    for (int i = 0; i < rows; i++) {
        s[i] = (double)a[i].size;
        c[i] = a[i].end != SF_AVALANCHE_CLOGGED;
    }
    free(a);
    free(m);
    *sizes = s;
    *censored = c;
    *n = rows;
    return SF_OK;
}
