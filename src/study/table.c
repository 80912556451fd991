/* DIR/table.csv: one row per condition, means over the runs that did not clog. */
#include "siloflow/study.h"

#include <cjson/cJSON.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <unistd.h>

#include "siloflow/analysis.h"
#include "siloflow/io.h"
#include "siloflow/run_record.h"
#include "siloflow/status.h"
#include "study_internal.h"

#define MAX_EXTRA 32

/* The quantities averaged per condition: numbers of the run record (run_record.h), each with
 * its standard error over the runs. The column is the record's key, prefixed with its section
 * outside "flow" ("outlet_v0"). A new column is one line here and one in docs/outputs.md. */
static const size_t quantity_offsets[] = {
    offsetof(sf_run_record, flow.mass_rate),
    offsetof(sf_run_record, flow.particle_rate),
    offsetof(sf_run_record, flow.mass_rate_dimensionless),
    offsetof(sf_run_record, outlet.v0),
    offsetof(sf_run_record, outlet.phi0),
};
#define NQ ((int)(sizeof quantity_offsets / sizeof quantity_offsets[0]))

typedef struct run_rec {
    char *key;                  /* grouping key: the column values joined by '\x1f' */
    char *cols[4 + MAX_EXTRA];  /* condition column values */
    uint64_t hash;
    int ncols; /* condition columns in use, for sorting */
    int complete, clogged, failed;
    int measured;               /* the flow window was measured whole (flow.status ok) */
    double q[NQ];               /* NaN when absent */
    bool aval;                  /* a run with a restart: its avalanches */
    sf_avalanche_stats av;
    double *sizes;              /* its avalanches.csv: sizes and censored flags, nav of each */
    bool *censored;
    int nav;
} run_rec;

typedef struct table {
    run_rec *r;
    int n, cap;
    char *extra[MAX_EXTRA];
    int nextra;
    sf_text problems;           /* "runs/NAME: why" lines of runs counted as failed */
    int nproblems;
} table;

/* The column name of quantity q. */
static void quantity_name(int q, char *buf, size_t len)
{
    buf[0] = '\0';
    for (int i = 0; i < sf_run_record_field_count(); i++) {
        const sf_record_field *f = sf_run_record_field_at(i);
        if (f->offset != quantity_offsets[q] || f->type != SF_RECORD_DOUBLE)
            continue;
        if (strcmp(f->section, "flow") == 0)
            snprintf(buf, len, "%s", f->key);
        else
            snprintf(buf, len, "%s_%s", f->section, f->key);
        return;
    }
}

/* One CSV field: quoted (RFC 4180) when it holds a comma, a quote or a line break. */
static void csv_field(sf_text *b, const char *sep, const char *v)
{
    if (strpbrk(v, ",\"\r\n") == NULL) {
        sf_text_printf(b, "%s%s", sep, v);
        return;
    }
    sf_text_printf(b, "%s\"", sep);
    for (const char *p = v; *p; p++)
        sf_text_printf(b, *p == '"' ? "\"\"" : "%c", *p);
    sf_text_printf(b, "\"");
}

static int add_extra(table *t, const char *key)
{
    for (int i = 0; i < t->nextra; i++)
        if (strcmp(t->extra[i], key) == 0)
            return 0;
    if (t->nextra == MAX_EXTRA || sf_study_is_condition_key(key) || strcmp(key, "run.seed") == 0)
        return 0;
    t->extra[t->nextra] = strdup(key);
    return t->extra[t->nextra] ? (t->nextra++, 0) : -1;
}

static cJSON *read_json(const char *dir, const char *name)
{
    char path[8192];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    char *text = sf_study_read_text(path, NULL);
    if (!text)
        return NULL;
    cJSON *root = cJSON_Parse(text);
    free(text);
    return root;
}

/* Numbers compare as numbers, everything else as text. */
static int cmp_value(const char *a, const char *b)
{
    char *ea, *eb;
    double x = strtod(a, &ea), y = strtod(b, &eb);
    if (*a && *b && !*ea && !*eb && x != y)
        return x < y ? -1 : 1;
    return strcmp(a, b);
}

static int cmp_rec(const void *pa, const void *pb)
{
    const run_rec *a = pa, *b = pb;
    for (int i = 0; i < a->ncols; i++) {
        int c = cmp_value(a->cols[i] ? a->cols[i] : "", b->cols[i] ? b->cols[i] : "");
        if (c)
            return c;
    }
    return 0;
}

static void free_table(table *t)
{
    for (int i = 0; i < t->n; i++) {
        free(t->r[i].key);
        free(t->r[i].sizes);
        free(t->r[i].censored);
        for (int c = 0; c < 4 + MAX_EXTRA; c++)
            free(t->r[i].cols[c]);
    }
    free(t->r);
    for (int i = 0; i < t->nextra; i++)
        free(t->extra[i]);
    free(t->problems.s);
}


/* Names a run counted as failed (or left out) for a reason the sweep did not record. */
static void problem(table *t, const char *name, const char *fmt, ...)
{
    char line[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line, sizeof line, fmt, ap);
    va_end(ap);
    sf_text_printf(&t->problems, "runs/%s: %s\n", name, line);
    t->nproblems++;
}

/* The configuration of a run from the copy in its summary.json (when its config.ini is lost). */
static int config_from_json(const cJSON *conf, sf_config *cfg, char *m, size_t len)
{
    sf_config_default(cfg);
    const cJSON *section, *item;
    cJSON_ArrayForEach(section, conf)
    {
        if (!cJSON_IsObject(section) || !section->string)
            return SF_ERR_INVALID;
        cJSON_ArrayForEach(item, section)
        {
            char key[128], value[64];
            if (!item->string)
                return SF_ERR_INVALID;
            snprintf(key, sizeof key, "%s.%s", section->string, item->string);
            if (cJSON_IsBool(item))
                snprintf(value, sizeof value, "%s", cJSON_IsTrue(item) ? "true" : "false");
            else if (cJSON_IsNumber(item) && item->valuedouble == floor(item->valuedouble) &&
                     fabs(item->valuedouble) < 1.8e19)
                snprintf(value, sizeof value, "%.0f", item->valuedouble); /* counts, seeds */
            else if (cJSON_IsNumber(item))
                sf_study_format_number(item->valuedouble, value, sizeof value);
            else if (cJSON_IsString(item))
                snprintf(value, sizeof value, "%s", item->valuestring);
            else
                return SF_ERR_INVALID;
            int rc = sf_config_set_value(cfg, key, value, "summary.json", m, len);
            if (rc != SF_OK)
                return rc;
        }
    }
    return sf_config_resolve(cfg, m, len);
}

static bool has_file(const char *dir, const char *name)
{
    char path[8192];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return access(path, F_OK) == 0;
}

/* Reads one run folder into t: complete runs, runs that failed (an error.txt) and runs whose
 * files are broken (counted as failed and named in t->problems). A folder without a result yet
 * (in flight or interrupted) is left out. */
static int read_run(table *t, const char *run_dir, const char *name)
{
    char path[8192];
    const bool has_ini = has_file(run_dir, "config.ini"), has_study = has_file(run_dir, "study.json");
    snprintf(path, sizeof path, "%s/summary.json", run_dir);
    sf_run_record record;
    char why[1024] = "";
    const int src = sf_run_record_read(path, &record, why, sizeof why);
    const bool has_summary = src != SF_ERR_NOT_FOUND;
    const bool has_error = has_file(run_dir, "error.txt");
    if ((!has_ini && !has_study && !has_summary) || (!has_summary && !has_error)) {
        sf_run_record_free(&record);
        return 0; /* not a run, or no result yet */
    }
    /* Why this run counts as failed although the sweep did not say so ("" when it is sound). */
    char reason[1400] = "";
    int failed = !has_summary;
    if (has_summary && src != SF_OK) {
        const char *w = strstr(why, "summary.json");
        snprintf(reason, sizeof reason, "%s", w ? w : why);
        failed = 1;
    }
    /* The sizes of a run with a restart, for the estimators that need them all. */
    double *sizes = NULL;
    bool *censored = NULL;
    int nav = 0;
    if (!failed && record.avalanches.present) {
        snprintf(path, sizeof path, "%s/avalanches.csv", run_dir);
        char m[1024];
        if (sf_csv_read_avalanche_sizes(path, &sizes, &censored, &nav, m, sizeof m) != SF_OK) {
            const char *w = strstr(m, "avalanches.csv");
            snprintf(reason, sizeof reason, "%s", w ? w : m);
            failed = 1;
        } else if (nav != record.avalanches.stats.count) {
            snprintf(reason, sizeof reason,
                     "avalanches.csv has %d avalanches, summary.json counts %d", nav,
                     record.avalanches.stats.count);
            failed = 1;
        }
    }
    snprintf(path, sizeof path, "%s/config.ini", run_dir);
    char *ini = sf_study_read_text(path, NULL);
    cJSON *study = read_json(run_dir, "study.json");
    if (!study) {
        snprintf(reason + strlen(reason), sizeof reason - strlen(reason), "%s%s",
                 reason[0] ? "; " : "",
                 has_study ? "study.json is not valid JSON" : "study.json is missing");
        failed = 1;
    }
    sf_config cfg;
    sf_config_default(&cfg);
    char m[1024] = "";
    int rc = ini ? sf_config_load_string(&cfg, ini, name, m, sizeof m) : SF_ERR_NOT_FOUND;
    if (rc == SF_OK)
        rc = sf_config_resolve(&cfg, m, sizeof m);
    if (rc != SF_OK) {
        snprintf(reason + strlen(reason), sizeof reason - strlen(reason), "%sconfig.ini %s",
                 reason[0] ? "; " : "", !ini ? "is missing" : m[0] ? m : "cannot be read");
        failed = 1;
        /* Its condition from the copy in summary.json, when that is sound. */
        char m2[512];
        if (src != SF_OK || !record.config ||
            config_from_json(record.config, &cfg, m2, sizeof m2) != SF_OK) {
            problem(t, name, "%s; its condition is unknown, so it is in no row", reason);
            free(ini);
            free(sizes);
            free(censored);
            cJSON_Delete(study);
            sf_run_record_free(&record);
            return 0;
        }
    }
    if (reason[0])
        problem(t, name, "%s: counted as failed", reason);
    uint64_t hash = sf_study_config_hash(ini ? ini : name);
    free(ini);
    const cJSON *varied = cJSON_GetObjectItemCaseSensitive(study, "varied");
    const cJSON *item;
    cJSON_ArrayForEach(item, varied)
    {
        if (cJSON_IsString(item) && add_extra(t, item->valuestring) != 0) {
            free(sizes);
            free(censored);
            cJSON_Delete(study);
            sf_run_record_free(&record);
            return SF_ERR_NOMEM;
        }
    }
    cJSON_Delete(study);
    if (t->n == t->cap) {
        int cap = t->cap ? 2 * t->cap : 64;
        run_rec *r = realloc(t->r, (size_t)cap * sizeof *r);
        if (!r) {
            free(sizes);
            free(censored);
            sf_run_record_free(&record);
            return SF_ERR_NOMEM;
        }
        t->r = r;
        t->cap = cap;
    }
    run_rec *rec = &t->r[t->n++];
    memset(rec, 0, sizeof *rec);
    rec->hash = hash;
    rec->failed = failed;
    rec->complete = !failed;
    rec->clogged = !failed && record.end == SF_END_CLOGGED;
    rec->measured = !failed && record.flow.status == SF_FLOW_OK;
    for (int q = 0; q < NQ; q++)
        rec->q[q] = failed ? NAN : *(const double *)((const char *)&record + quantity_offsets[q]);
    rec->aval = !failed && record.avalanches.present;
    rec->av = record.avalanches.stats;
    if (rec->aval) {
        rec->sizes = sizes;
        rec->censored = censored;
        rec->nav = nav;
    } else {
        free(sizes);
        free(censored);
    }
    sf_run_record_free(&record);
    /* The condition columns are filled once every run is read (the extra columns are the union
     * of all runs' varied keys); keep the configuration's values now. */
    char v[256];
    sf_study_shape_label(&cfg, v, sizeof v);
    rec->cols[0] = strdup(v);
    sf_study_key_text(&cfg, "grains.size_match", v, sizeof v);
    rec->cols[1] = strdup(v);
    sf_study_key_text(&cfg, "grains.friction", v, sizeof v);
    rec->cols[2] = strdup(v);
    sf_study_key_text(&cfg, "silo.aperture", v, sizeof v);
    rec->cols[3] = strdup(v);
    /* Every key's value, as "key=value\n" lines, for the extra columns. */
    sf_text all = {0};
    for (int i = 0; i < sf_config_key_count(); i++) {
        const sf_config_key *k = sf_config_key_at(i);
        char dotted[80];
        snprintf(dotted, sizeof dotted, "%s.%s", k->section, k->name);
        sf_study_key_text(&cfg, dotted, v, sizeof v);
        sf_text_printf(&all, "%s=%s\n", dotted, v);
    }
    rec->key = all.s; /* replaced by the grouping key later */
    if (all.oom || !rec->cols[0] || !rec->cols[1] || !rec->cols[2] || !rec->cols[3])
        return SF_ERR_NOMEM;
    return 0;
}

static int collect(const char *dir, table *t, char *msg, size_t msg_len)
{
    char runs[4096];
    if (sf_path_join(runs, sizeof runs, dir, "runs") != SF_OK) {
        snprintf(msg, msg_len, "%s: path too long", dir);
        return SF_ERR_INVALID;
    }
    struct dirent **list = NULL;
    int n = scandir(runs, &list, NULL, alphasort);
    if (n < 0) {
        snprintf(msg, msg_len, "%s: cannot list the runs: %s", runs, strerror(errno));
        return SF_ERR_IO;
    }
    int rc = SF_OK;
    for (int i = 0; i < n; i++) {
        const char *name = list[i]->d_name;
        if (rc == SF_OK && name[0] != '.') {
            char run_dir[4400];
            snprintf(run_dir, sizeof run_dir, "%s/%s", runs, name);
            rc = read_run(t, run_dir, name);
        }
        free(list[i]);
    }
    free(list);
    if (rc)
        snprintf(msg, msg_len, "table: out of memory");
    return rc;
}

/* Sets the extra columns and the grouping key of every run. */
static int finish_keys(table *t)
{
    for (int i = 0; i < t->n; i++) {
        run_rec *r = &t->r[i];
        char *all = r->key;
        for (int e = 0; e < t->nextra; e++) {
            char pat[80];
            snprintf(pat, sizeof pat, "%s=", t->extra[e]);
            const char *p = all;
            const char *found = NULL;
            size_t pl = strlen(pat);
            while (p && *p) {
                if (strncmp(p, pat, pl) == 0) {
                    found = p + pl;
                    break;
                }
                p = strchr(p, '\n');
                p = p ? p + 1 : NULL;
            }
            size_t vl = found ? strcspn(found, "\n") : 0;
            r->cols[4 + e] = strndup(found ? found : "", vl);
            if (!r->cols[4 + e])
                return SF_ERR_NOMEM;
        }
        free(all);
        r->ncols = 4 + t->nextra;
        sf_text k = {0};
        for (int c = 0; c < 4 + t->nextra; c++)
            sf_text_printf(&k, "%s\x1f", r->cols[c]);
        r->key = k.s;
        if (k.oom)
            return SF_ERR_NOMEM;
    }
    return SF_OK;
}

/* The avalanche columns of one condition: its runs' avalanches pooled (avalanches.h), the
 * sizes by the estimators of summary.json over every avalanche of every run. */
static int pool_avalanches(sf_text *b, const table *t, const int *use, int nseen)
{
    double an[nseen > 0 ? nseen : 1], am[nseen > 0 ? nseen : 1], ase[nseen > 0 ? nseen : 1];
    int k = 0, arches = 0, total = 0;
    double sts = 0.0;
    for (int u = 0; u < nseen; u++) {
        const run_rec *rec = &t->r[use[u]];
        if (rec->aval)
            total += rec->nav;
    }
    double *sizes = malloc(((size_t)total + 1) * sizeof *sizes);
    bool *censored = malloc(((size_t)total + 1) * sizeof *censored);
    if (!sizes || !censored) {
        free(sizes);
        free(censored);
        return SF_ERR_NOMEM;
    }
    int n = 0;
    for (int u = 0; u < nseen; u++) {
        const run_rec *rec = &t->r[use[u]];
        if (!rec->aval)
            continue;
        const sf_avalanche_stats *a = &rec->av;
        for (int i = 0; i < rec->nav; i++, n++) {
            sizes[n] = rec->sizes[i];
            censored[n] = rec->censored[i];
        }
        an[k] = a->arches;
        am[k] = a->arch_size_mean;
        ase[k] = a->arch_size_stderr;
        k++;
        if (a->arches > 0 && isfinite(a->side_to_side_mean)) {
            arches += a->arches;
            sts += a->side_to_side_mean * a->arches;
        }
    }
    sf_avalanche_stats st;
    int rc = k > 0 ? sf_avalanche_size_stats(sizes, censored, n, &st) : SF_OK;
    free(sizes);
    free(censored);
    if (rc != SF_OK)
        return rc;
    if (k == 0) {
        sf_text_printf(b, ",,,,,,,");
        return SF_OK;
    }
    double arch, arch_se;
    sf_pool_groups(an, am, ase, (size_t)k, &arch, &arch_se);
    sf_text_printf(b, ",%d", st.count);
    sf_study_csv_number(b, st.mean_size);
    sf_study_csv_number(b, st.mean_size_stderr);
    sf_study_csv_number(b, st.J50);
    sf_study_csv_number(b, st.J50_stderr);
    sf_study_csv_number(b, arch);
    sf_study_csv_number(b, arches > 0 ? sts / arches : NAN);
    return SF_OK;
}

static char *render(table *t, int *rows)
{
    qsort(t->r, (size_t)t->n, sizeof *t->r, cmp_rec);
    sf_text b = {0};
    sf_text_printf(&b, "shape,size_match,friction,aperture");
    for (int e = 0; e < t->nextra; e++)
        csv_field(&b, ",", t->extra[e]);
    sf_text_printf(&b, ",runs,clogged,failed,averaged");
    for (int q = 0; q < NQ; q++) {
        char name[96];
        quantity_name(q, name, sizeof name);
        sf_text_printf(&b, ",%s,%s_stderr", name, name);
    }
    bool restarts = false;
    for (int i = 0; i < t->n; i++)
        restarts = restarts || t->r[i].aval;
    if (restarts)
        sf_text_printf(&b, ",avalanches,mean_avalanche,mean_avalanche_stderr,J50,J50_stderr,arch_size,"
                           "side_to_side");
    sf_text_printf(&b, "\n");
    int *use = malloc(((size_t)t->n + 1) * sizeof *use);
    double *vals = malloc(((size_t)t->n + 1) * sizeof *vals);
    if (!use || !vals) {
        free(use);
        free(vals);
        free(b.s);
        return NULL;
    }
    int nrows = 0;
    for (int i = 0; i < t->n;) {
        int j = i;
        while (j < t->n && strcmp(t->r[j].key, t->r[i].key) == 0)
            j++;
        /* Folders with the same resolved configuration (seed included) are one run: a study
         * edit that renames folders must not count a realisation twice. */
        int nseen = 0;
        int runs = 0, clogged = 0, failed = 0, avg = 0;
        for (int pass = 0; pass < 2; pass++) {
            for (int r = i; r < j; r++) {
                const run_rec *rec = &t->r[r];
                /* Complete runs first, so a failed copy never hides a complete one. */
                if ((pass == 0) != (rec->complete != 0))
                    continue;
                int dup = 0;
                for (int s2 = 0; s2 < nseen && !dup; s2++)
                    dup = t->r[use[s2]].hash == rec->hash;
                if (dup)
                    continue;
                use[nseen++] = r;
                if (rec->failed)
                    failed++;
                else if (rec->clogged)
                    runs++, clogged++;
                else
                    runs++, avg += rec->measured;
            }
        }
        /* Means and standard errors over the runs that measured their whole window (clogged
         * runs are counted, not averaged, as in the paper). */
        double mean[NQ], se[NQ];
        for (int q = 0; q < NQ; q++) {
            size_t cnt = 0;
            for (int u = 0; u < nseen; u++) {
                const run_rec *rec = &t->r[use[u]];
                if (rec->complete && !rec->clogged && rec->measured && isfinite(rec->q[q]))
                    vals[cnt++] = rec->q[q];
            }
            mean[q] = sf_mean(vals, cnt);
            se[q] = sf_stderr_mean(vals, cnt);
        }
        for (int c = 0; c < 4 + t->nextra; c++)
            csv_field(&b, c ? "," : "", t->r[i].cols[c]);
        sf_text_printf(&b, ",%d,%d,%d,%d", runs, clogged, failed, avg);
        for (int q = 0; q < NQ; q++) {
            sf_study_csv_number(&b, mean[q]);
            sf_study_csv_number(&b, se[q]);
        }
        if (restarts && pool_avalanches(&b, t, use, nseen) != SF_OK)
            b.oom = 1;
        sf_text_printf(&b, "\n");
        nrows++;
        i = j;
    }
    free(use);
    free(vals);
    if (b.oom) {
        free(b.s);
        return NULL;
    }
    *rows = nrows;
    return b.s;
}

int sf_study_table(const char *dir, int *rows, char *msg, size_t msg_len)
{
    sf_table_report rep;
    int rc = sf_study_table_report(dir, &rep, msg, msg_len);
    if (rows)
        *rows = rep.rows;
    sf_table_report_free(&rep);
    return rc;
}

void sf_table_report_free(sf_table_report *rep)
{
    if (!rep)
        return;
    free(rep->problems);
    memset(rep, 0, sizeof *rep);
}

int sf_study_table_report(const char *dir, sf_table_report *rep, char *msg, size_t msg_len)
{
    memset(rep, 0, sizeof *rep);
    char dummy[1];
    if (!msg || !msg_len) {
        msg = dummy;
        msg_len = sizeof dummy;
    }
    msg[0] = '\0';
    if (!dir)
        return SF_ERR_INVALID;
    char lock_path[4096], out[4096];
    if (sf_path_join(lock_path, sizeof lock_path, dir, ".table.lock") != SF_OK ||
        sf_path_join(out, sizeof out, dir, "table.csv") != SF_OK) {
        snprintf(msg, msg_len, "%s: path too long", dir);
        return SF_ERR_INVALID;
    }
    /* Whoever takes the lock last reads the most runs: concurrent sweeps leave the newest. */
    int fd = open(lock_path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) {
        snprintf(msg, msg_len, "%s: cannot open: %s", lock_path, strerror(errno));
        return SF_ERR_IO;
    }
    while (flock(fd, LOCK_EX) != 0 && errno == EINTR) {
    }
    /* Under the lock no other writer of table.csv can be mid-commit: what a killed one left
     * beside it goes. */
    static const char *const outputs[] = {"table.csv", NULL};
    table t = {0};
    int rc = sf_atomic_clear_leftovers(dir, outputs, msg, msg_len);
    if (rc == SF_OK)
        rc = collect(dir, &t, msg, msg_len);
    if (rc == SF_OK && finish_keys(&t) != SF_OK) {
        snprintf(msg, msg_len, "table: out of memory");
        rc = SF_ERR_NOMEM;
    }
    int nrows = 0;
    char *text = NULL;
    if (rc == SF_OK) {
        text = render(&t, &nrows);
        if (!text) {
            snprintf(msg, msg_len, "table: out of memory");
            rc = SF_ERR_NOMEM;
        }
    }
    if (rc == SF_OK)
        rc = sf_atomic_write(out, text, strlen(text), msg, msg_len);
    free(text);
    rep->rows = nrows;
    rep->problem_runs = t.nproblems;
    rep->problems = t.problems.s; /* owned by the report now */
    t.problems.s = NULL;
    free_table(&t);
    close(fd);
    return rc;
}
