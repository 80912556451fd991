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

#include "siloflow/status.h"
#include "siloflow/io.h"
#include "study_internal.h"

#define MAX_EXTRA 32
#define NQ 3 /* mass_rate, particle_rate, mass_rate_dimensionless */

typedef struct run_rec {
    char *key;                  /* grouping key: the column values joined by '\x1f' */
    char *cols[4 + MAX_EXTRA];  /* condition column values */
    uint64_t hash;
    int ncols; /* condition columns in use, for sorting */
    int complete, clogged, failed;
    double q[NQ];               /* NaN when absent */
} run_rec;

typedef struct table {
    run_rec *r;
    int n, cap;
    char *extra[MAX_EXTRA];
    int nextra;
} table;

static const char *const quantity_keys[NQ] = {"mass_rate", "particle_rate",
                                              "mass_rate_dimensionless"};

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

static double json_number(const cJSON *obj, const char *name)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, name);
    return cJSON_IsNumber(v) && isfinite(v->valuedouble) ? v->valuedouble : NAN;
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
        for (int c = 0; c < 4 + MAX_EXTRA; c++)
            free(t->r[i].cols[c]);
    }
    free(t->r);
    for (int i = 0; i < t->nextra; i++)
        free(t->extra[i]);
}

/* ",x" with 10 significant digits, or "," for a value that is not finite. */
void sf_study_csv_number(sf_text *b, double x)
{
    if (isfinite(x))
        sf_text_printf(b, ",%.10g", x);
    else
        sf_text_printf(b, ",");
}

/* Reads one run folder into t (complete or failed runs; anything else is ignored). */
static int read_run(table *t, const char *run_dir, const char *name)
{
    char path[8192];
    snprintf(path, sizeof path, "%s/config.ini", run_dir);
    char *ini = sf_study_read_text(path, NULL);
    cJSON *study = read_json(run_dir, "study.json");
    if (!ini || !study) {
        free(ini);
        cJSON_Delete(study);
        return 0; /* not a run of a sweep */
    }
    cJSON *summary = read_json(run_dir, "summary.json");
    const cJSON *status = cJSON_GetObjectItemCaseSensitive(summary, "status");
    snprintf(path, sizeof path, "%s/error.txt", run_dir);
    int failed = !cJSON_IsString(status) && access(path, F_OK) == 0;
    if (!cJSON_IsString(status) && !failed) {
        free(ini);
        cJSON_Delete(study);
        cJSON_Delete(summary);
        return 0; /* in flight or interrupted */
    }
    sf_config cfg;
    sf_config_default(&cfg);
    char m[1024];
    int rc = sf_config_load_string(&cfg, ini, name, m, sizeof m);
    if (rc == SF_OK)
        rc = sf_config_resolve(&cfg, m, sizeof m);
    uint64_t hash = sf_study_config_hash(ini);
    free(ini);
    if (rc != SF_OK) {
        cJSON_Delete(study);
        cJSON_Delete(summary);
        return 0; /* a configuration this version cannot read: leave it out */
    }
    const cJSON *varied = cJSON_GetObjectItemCaseSensitive(study, "varied");
    const cJSON *item;
    cJSON_ArrayForEach(item, varied)
    {
        if (cJSON_IsString(item) && add_extra(t, item->valuestring) != 0) {
            cJSON_Delete(study);
            cJSON_Delete(summary);
            return SF_ERR_NOMEM;
        }
    }
    cJSON_Delete(study);
    if (t->n == t->cap) {
        int cap = t->cap ? 2 * t->cap : 64;
        run_rec *r = realloc(t->r, (size_t)cap * sizeof *r);
        if (!r) {
            cJSON_Delete(summary);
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
    rec->clogged = !failed && strcmp(status->valuestring, "clogged") == 0;
    const cJSON *flow = cJSON_GetObjectItemCaseSensitive(summary, "flow");
    for (int q = 0; q < NQ; q++)
        rec->q[q] = failed ? NAN : json_number(flow, quantity_keys[q]);
    cJSON_Delete(summary);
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

static char *render(table *t, int *rows)
{
    qsort(t->r, (size_t)t->n, sizeof *t->r, cmp_rec);
    sf_text b = {0};
    sf_text_printf(&b, "shape,size_match,friction,aperture");
    for (int e = 0; e < t->nextra; e++)
        sf_text_printf(&b, ",%s", t->extra[e]);
    sf_text_printf(&b, ",runs,clogged,failed,averaged");
    for (int q = 0; q < NQ; q++)
        sf_text_printf(&b, ",%s,%s_stderr", quantity_keys[q], quantity_keys[q]);
    sf_text_printf(&b, "\n");
    int *use = malloc(((size_t)t->n + 1) * sizeof *use);
    if (!use) {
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
                    runs++, avg++;
            }
        }
        double mean[NQ], se[NQ];
        for (int q = 0; q < NQ; q++) {
            double sum = 0.0;
            int cnt = 0;
            for (int u = 0; u < nseen; u++) {
                const run_rec *rec = &t->r[use[u]];
                if (rec->complete && !rec->clogged && isfinite(rec->q[q]))
                    sum += rec->q[q], cnt++;
            }
            mean[q] = cnt ? sum / cnt : NAN;
            double ss = 0.0;
            for (int u = 0; u < nseen; u++) {
                const run_rec *rec = &t->r[use[u]];
                if (rec->complete && !rec->clogged && isfinite(rec->q[q]))
                    ss += (rec->q[q] - mean[q]) * (rec->q[q] - mean[q]);
            }
            se[q] = cnt >= 2 ? sqrt(ss / (cnt - 1) / cnt) : NAN;
        }
        for (int c = 0; c < 4 + t->nextra; c++)
            sf_text_printf(&b, "%s%s", c ? "," : "", t->r[i].cols[c]);
        sf_text_printf(&b, ",%d,%d,%d,%d", runs, clogged, failed, avg);
        for (int q = 0; q < NQ; q++) {
            sf_study_csv_number(&b, mean[q]);
            sf_study_csv_number(&b, se[q]);
        }
        sf_text_printf(&b, "\n");
        nrows++;
        i = j;
    }
    free(use);
    if (b.oom) {
        free(b.s);
        return NULL;
    }
    *rows = nrows;
    return b.s;
}

int sf_study_table(const char *dir, int *rows, char *msg, size_t msg_len)
{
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
    table t = {0};
    int rc = collect(dir, &t, msg, msg_len);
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
    free_table(&t);
    close(fd);
    if (rows)
        *rows = nrows;
    return rc;
}
