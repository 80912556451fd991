/* CSV tables: a header line naming every column, then plain rows; no comment lines. */
#include <math.h>
#include <string.h>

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
    "side_to_side_fraction", "last_exit_time", "restarted"};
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
        fprintf(s, ",%.17g,%d\n", a[i].last_exit_time, a[i].restarted);
    }
    return sf_atomic_commit(f, msg, msg_len);
}
