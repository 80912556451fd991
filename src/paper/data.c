/* The conditions (table.csv) and runs (runs/<name>/) of study folders, merged. */
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "paper/paper_internal.h"
#include "siloflow/config.h"
#include "siloflow/engine.h"
#include "siloflow/run_record.h"
#include "siloflow/status.h"

static void set_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

void paper_append(char *buf, size_t len, const char *fmt, ...)
{
    size_t n = strlen(buf);
    if (n + 1 >= len)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf + n, len - n, fmt, ap);
    va_end(ap);
}

const char *paper_shape_label(const char *shape)
{
    sf_look l;
    return sf_look_find(shape, NULL, &l) == SF_OK ? l.shape_label : shape;
}

bool paper_same_match(const char *shape, const char *row_match, const char *want_match)
{
    if (strcmp(shape, "disk") == 0)
        return true;
    return strcmp(row_match, want_match) == 0;
}

static bool near(double a, double b) { return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(b)); }

bool paper_run_matches(const paper_run *run, const paper_row *row)
{
    return strcmp(run->shape, row->shape) == 0 &&
           (strcmp(run->shape, "disk") == 0 || strcmp(run->size_match, row->size_match) == 0) &&
           near(run->friction, row->friction) && near(run->aperture, row->aperture);
}

void paper_data_free(paper_data *d)
{
    if (!d)
        return;
    free(d->rows);
    free(d->runs);
    memset(d, 0, sizeof *d);
}

static void copy_text(char *dst, size_t len, const char *src)
{
    snprintf(dst, len, "%s", src ? src : "");
}

static int add_rows(paper_data *d, const sf_table *t)
{
    int n = sf_table_rows(t);
    paper_row *rows = realloc(d->rows, (size_t)(d->row_count + n + 1) * sizeof *rows);
    if (!rows)
        return SF_ERR_NOMEM;
    d->rows = rows;
    for (int r = 0; r < n; r++) {
        paper_row row;
        memset(&row, 0, sizeof row);
        copy_text(row.shape, sizeof row.shape, sf_table_text_by(t, r, "shape"));
        copy_text(row.size_match, sizeof row.size_match, sf_table_text_by(t, r, "size_match"));
        row.friction = sf_table_num_by(t, r, "friction");
        row.aperture = sf_table_num_by(t, r, "aperture");
        double runs = sf_table_num_by(t, r, "runs"), clogged = sf_table_num_by(t, r, "clogged");
        row.runs = isfinite(runs) ? (int)runs : 0;
        row.clogged = isfinite(clogged) ? (int)clogged : 0;
        row.mass_rate = sf_table_num_by(t, r, "mass_rate");
        row.mass_rate_stderr = sf_table_num_by(t, r, "mass_rate_stderr");
        row.particle_rate = sf_table_num_by(t, r, "particle_rate");
        row.particle_rate_stderr = sf_table_num_by(t, r, "particle_rate_stderr");
        double dimless = sf_table_num_by(t, r, "mass_rate_dimensionless");
        row.rate_dimless = dimless;
        row.rate_dimless_stderr = sf_table_num_by(t, r, "mass_rate_dimensionless_stderr");
        row.rate_scale = (isfinite(dimless) && dimless > 0 && isfinite(row.mass_rate))
                             ? row.mass_rate / dimless
                             : NAN;
        if (!row.shape[0] || !isfinite(row.friction) || !isfinite(row.aperture))
            continue;
        bool dup = false;
        for (int i = 0; i < d->row_count && !dup; i++) {
            const paper_row *o = &d->rows[i];
            dup = strcmp(o->shape, row.shape) == 0 && strcmp(o->size_match, row.size_match) == 0 &&
                  near(o->friction, row.friction) && near(o->aperture, row.aperture);
        }
        if (!dup)
            d->rows[d->row_count++] = row;
    }
    return SF_OK;
}

/* A run is complete when its summary.json reads back as a whole run record. */
static void read_summary(paper_run *run, const char *path)
{
    sf_run_record rec;
    if (sf_run_record_read(path, &rec, NULL, 0) != SF_OK)
        return;
    run->complete = true;
    run->clogged = rec.end == SF_END_CLOGGED;
    run->wall_time = rec.wall_seconds;
    copy_text(run->version, sizeof run->version, rec.version);
    if (rec.avalanches.present) {
        run->avalanches = rec.avalanches.stats.count;
        run->censored = rec.avalanches.stats.censored;
    }
    if (rec.engine[0])
        copy_text(run->engine, sizeof run->engine, rec.engine);
    sf_run_record_free(&rec);
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int add_runs(paper_data *d, const char *dir)
{
    char runs_dir[1024];
    snprintf(runs_dir, sizeof runs_dir, "%s/runs", dir);
    DIR *dp = opendir(runs_dir);
    if (!dp)
        return SF_OK;
    char **names = NULL;
    int n = 0, cap = 0;
    struct dirent *e;
    while ((e = readdir(dp)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            char **nn = realloc(names, (size_t)cap * sizeof *nn);
            if (!nn)
                break;
            names = nn;
        }
        names[n] = malloc(strlen(e->d_name) + 1);
        if (!names[n])
            break;
        strcpy(names[n], e->d_name);
        n++;
    }
    closedir(dp);
    /* Name order, so the report and averages do not depend on the file system. */
    if (n > 1)
        qsort(names, (size_t)n, sizeof *names, cmp_name);
    paper_run *runs = realloc(d->runs, (size_t)(d->run_count + n + 1) * sizeof *runs);
    if (!runs) {
        for (int i = 0; i < n; i++)
            free(names[i]);
        free(names);
        return SF_ERR_NOMEM;
    }
    d->runs = runs;
    for (int i = 0; i < n; i++) {
        paper_run run;
        memset(&run, 0, sizeof run);
        run.wall_time = NAN;
        int w = snprintf(run.dir, sizeof run.dir, "%s/%s", runs_dir, names[i]);
        free(names[i]);
        if (w < 0 || (size_t)w >= sizeof run.dir)
            continue;
        char path[1100];
        snprintf(path, sizeof path, "%s/config.ini", run.dir);
        sf_config c;
        sf_config_default(&c);
        char err[512];
        if (sf_config_load_file(&c, path, err, sizeof err) != SF_OK)
            continue;
        copy_text(run.shape, sizeof run.shape, sf_grain_shape_name(c.shape));
        copy_text(run.size_match, sizeof run.size_match,
                  sf_size_match_name((sf_size_match)c.size_match));
        run.friction = c.silo.friction;
        run.aperture = c.silo.aperture;
        run.seed = (unsigned long long)c.silo.seed;
        copy_text(run.engine, sizeof run.engine, sf_engine_name((sf_engine_kind)c.engine));
        run.removal_depth = c.silo.removal_depth;
        run.snapshot_scale = c.snapshot_scale;
        run.width = c.silo.width;
        run.d = c.silo.d;
        copy_text(run.restart, sizeof run.restart,
                  c.restart >= 0 && c.restart <= SF_RESTART_GLOBAL ? sf_restart_names[c.restart]
                                                                   : "");
        /* As the snapshot renderer chooses it (io.h). */
        run.speed_max = c.snapshot_speed_max > 0 ? c.snapshot_speed_max
                                                 : sqrt(c.gravity * c.silo.aperture * c.silo.d);
        snprintf(path, sizeof path, "%s/summary.json", run.dir);
        read_summary(&run, path);
        d->runs[d->run_count++] = run;
    }
    free(names);
    return SF_OK;
}

int paper_data_load(const char *const *dirs, int dir_count, paper_data *out, char *msg,
                    size_t msg_len)
{
    memset(out, 0, sizeof *out);
    if (!dirs || dir_count < 1) {
        set_msg(msg, msg_len, "no study folder given");
        return SF_ERR_INVALID;
    }
    for (int i = 0; i < dir_count; i++) {
        struct stat st;
        if (stat(dirs[i], &st) != 0 || !S_ISDIR(st.st_mode)) {
            set_msg(msg, msg_len, "%s: not a study folder (%s)", dirs[i],
                    errno ? strerror(errno) : "not a folder");
            paper_data_free(out);
            return SF_ERR_IO;
        }
        char path[1100];
        snprintf(path, sizeof path, "%s/table.csv", dirs[i]);
        sf_table *t = NULL;
        int rc = SF_OK;
        if (stat(path, &st) == 0) {
            rc = sf_table_read(path, &t, msg, msg_len);
            if (rc == SF_OK) {
                if (sf_table_find(t, "shape") < 0 || sf_table_find(t, "aperture") < 0 ||
                    sf_table_find(t, "mass_rate") < 0) {
                    set_msg(msg, msg_len, "%s: columns shape, aperture and mass_rate are required",
                            path);
                    rc = SF_ERR_IO;
                } else {
                    rc = add_rows(out, t);
                }
            }
            sf_table_free(t);
        }
        if (rc == SF_OK)
            rc = add_runs(out, dirs[i]);
        if (rc != SF_OK) {
            paper_data_free(out);
            return rc;
        }
    }
    return SF_OK;
}
