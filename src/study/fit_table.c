/* Beverloo fits of every series of a table.csv. */
#include "siloflow/study.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/beverloo.h"
#include "siloflow/analysis.h"
#include "study_internal.h"

#define MAX_COLS 128

sf_fit_table_options sf_default_fit_table_options(void)
{
    sf_fit_table_options o = {0.0, 2};
    return o;
}

/* Splits a CSV line in place (no quoting: table.csv never needs it). */
static int split(char *line, char **cols, int max)
{
    int n = 0;
    line[strcspn(line, "\r\n")] = '\0';
    char *p = line;
    for (;;) {
        if (n == max)
            return -1;
        cols[n++] = p;
        char *c = strchr(p, ',');
        if (!c)
            break;
        *c = '\0';
        p = c + 1;
    }
    return n;
}

static int find(char **names, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (strcmp(names[i], name) == 0)
            return i;
    return -1;
}

static double num(const char *s)
{
    char *end;
    if (!s || !*s)
        return NAN;
    double v = strtod(s, &end);
    return *end ? NAN : v;
}

typedef struct row {
    char *key;    /* series key: series columns joined with ',' (as they are written) */
    double D, Q, sQ;
    int usable;
} row;

static void fit_series(sf_text *out, const char *key, const row *rows, int n, int first,
                       const sf_fit_table_options *o)
{
    double *D = malloc((size_t)n * sizeof *D), *Q = malloc((size_t)n * sizeof *Q),
           *sQ = malloc((size_t)n * sizeof *sQ);
    if (!D || !Q || !sQ) {
        out->oom = 1;
        free(D);
        free(Q);
        free(sQ);
        return;
    }
    int m = 0, in_series = 0;
    sf_text ap = {0};
    for (int i = first; i < n; i++) {
        if (strcmp(rows[i].key, key) != 0)
            continue;
        in_series++;
        if (!rows[i].usable || rows[i].D < o->min_aperture)
            continue;
        D[m] = rows[i].D;
        Q[m] = rows[i].Q;
        sQ[m] = rows[i].sQ;
        sf_text_printf(&ap, "%s%.10g", m ? ";" : "", rows[i].D);
        m++;
    }
    for (int model = 0; model < 2; model++) {
        sf_beverloo_result r;
        char msg[512] = "";
        int rc = sf_beverloo_fit(D, Q, sQ, (size_t)m, (sf_beverloo_model)model, &r, msg, sizeof msg);
        sf_text_printf(out, "%s,%s,%d,%s", key, sf_beverloo_model_name((sf_beverloo_model)model), m,
                  ap.s ? ap.s : "");
        if (rc == SF_OK) {
            sf_study_csv_number(out, r.C);
            sf_study_csv_number(out, r.C_stderr);
            sf_study_csv_number(out, r.k);
            sf_study_csv_number(out, r.k_stderr);
            sf_study_csv_number(out, r.exponent);
            sf_study_csv_number(out, r.exponent_stderr);
            sf_study_csv_number(out, r.correlation);
            sf_study_csv_number(out, r.chi2_dof);
            sf_text_printf(out, ",%d,\n", r.dof);
        } else {
            if (m < (model ? 4 : 3) && m < in_series) {
                char more[200];
                snprintf(more, sizeof more,
                         " (%d of the series' %d rows usable: a row needs a rate averaged over at "
                         "least %d runs that did not clog, with a standard error%s)",
                         m, in_series, o->min_runs,
                         o->min_aperture > 0 ? ", and an aperture >= --min-aperture" : "");
                strncat(msg, more, sizeof msg - strlen(msg) - 1);
            }
            /* The reason, without commas so the CSV stays plain. */
            for (char *c = msg; *c; c++)
                if (*c == ',' || *c == '\n')
                    *c = ';';
            sf_text_printf(out, ",,,,,,,,,,%s\n", msg);
        }
    }
    free(ap.s);
    free(D);
    free(Q);
    free(sQ);
}

int sf_study_fit_table(const char *table_path, const sf_fit_table_options *opts, char **csv,
                       int *series, char *msg, size_t msg_len)
{
    sf_gsl_handler_off();
    char dummy[1];
    if (!msg || !msg_len) {
        msg = dummy;
        msg_len = sizeof dummy;
    }
    msg[0] = '\0';
    if (!table_path || !csv)
        return SF_ERR_INVALID;
    *csv = NULL;
    sf_fit_table_options o = opts ? *opts : sf_default_fit_table_options();
    char *text = sf_study_read_text(table_path, NULL);
    if (!text) {
        snprintf(msg, msg_len, "%s: cannot read the table: %s", table_path, strerror(errno));
        return SF_ERR_IO;
    }
    char *save = NULL;
    char *line = strtok_r(text, "\n", &save);
    char *head[MAX_COLS];
    int nh = line ? split(line, head, MAX_COLS) : 0;
    if (nh < 0) {
        snprintf(msg, msg_len, "%s:1: the header has more than %d columns", table_path,
                 MAX_COLS);
        free(text);
        return SF_ERR_INVALID;
    }
    if (nh == 0) {
        snprintf(msg, msg_len,
                 "%s: the file is empty; a table made by siloflow sweep or table starts with a "
                 "header line of column names",
                 table_path);
        free(text);
        return SF_ERR_INVALID;
    }
    int c_ap = find(head, nh, "aperture"), c_q = find(head, nh, "mass_rate_dimensionless"),
        c_sq = find(head, nh, "mass_rate_dimensionless_stderr"), c_m = find(head, nh, "mass_rate"),
        c_sm = find(head, nh, "mass_rate_stderr"), c_runs = find(head, nh, "runs"),
        c_avg = find(head, nh, "averaged");
    const char *need[] = {"shape", "size_match", "friction", "aperture", "mass_rate_dimensionless"};
    for (size_t i = 0; i < sizeof need / sizeof need[0]; i++)
        if (find(head, nh, need[i]) < 0) {
            snprintf(msg, msg_len,
                     "%s: the header has no column '%s'; a fit needs shape, size_match, friction, "
                     "aperture and mass_rate_dimensionless (a table made by siloflow sweep or "
                     "table)",
                     table_path, need[i]);
            free(text);
            return SF_ERR_INVALID;
        }
    if (c_sq < 0 && (c_m < 0 || c_sm < 0)) {
        snprintf(msg, msg_len,
                 "%s: no column 'mass_rate_dimensionless_stderr' (nor mass_rate and "
                 "mass_rate_stderr to scale)",
                 table_path);
        free(text);
        return SF_ERR_INVALID;
    }
    /* Series columns: the conditions before `runs`, except the aperture. */
    int key_cols[MAX_COLS], nk = 0;
    int last = c_runs >= 0 ? c_runs : nh;
    for (int i = 0; i < last; i++)
        if (i != c_ap)
            key_cols[nk++] = i;
    if (c_runs < 0) {
        nk = 0;
        key_cols[nk++] = find(head, nh, "shape");
        key_cols[nk++] = find(head, nh, "size_match");
        key_cols[nk++] = find(head, nh, "friction");
    }

    sf_text out = {0};
    for (int i = 0; i < nk; i++)
        sf_text_printf(&out, "%s%s", i ? "," : "", head[key_cols[i]]);
    sf_text_printf(&out, ",model,points,apertures,C,C_stderr,k,k_stderr,exponent,exponent_stderr,"
                    "correlation,chi2_dof,dof,error\n");

    row *rows = NULL;
    int nr = 0, cap = 0, lineno = 1, rc = SF_OK;
    while ((line = strtok_r(NULL, "\n", &save)) != NULL) {
        lineno++;
        char *cols[MAX_COLS];
        int nc = split(line, cols, MAX_COLS);
        if (nc == 1 && cols[0][0] == '\0')
            continue;
        if (nc != nh) {
            snprintf(msg, msg_len, "%s:%d: %d fields, but the header names %d columns",
                     table_path, lineno, nc, nh);
            rc = SF_ERR_INVALID;
            break;
        }
        if (nr == cap) {
            cap = cap ? 2 * cap : 64;
            row *r = realloc(rows, (size_t)cap * sizeof *r);
            if (!r) {
                rc = SF_ERR_NOMEM;
                break;
            }
            rows = r;
        }
        row *r = &rows[nr++];
        sf_text k = {0};
        for (int i = 0; i < nk; i++)
            sf_text_printf(&k, "%s%s", i ? "," : "", cols[key_cols[i]]);
        r->key = k.s ? k.s : strdup("");
        r->D = num(cols[c_ap]);
        r->Q = num(cols[c_q]);
        if (c_sq >= 0) {
            r->sQ = num(cols[c_sq]);
        } else {
            double m = num(cols[c_m]);
            r->sQ = num(cols[c_sm]) * r->Q / m;
        }
        double avg = c_avg >= 0 ? num(cols[c_avg]) : (double)o.min_runs;
        r->usable = isfinite(r->D) && isfinite(r->Q) && r->Q > 0 && isfinite(r->sQ) && r->sQ > 0 &&
                    avg >= o.min_runs;
    }
    int nseries = 0;
    if (rc == SF_OK) {
        for (int i = 0; i < nr; i++) {
            int seen = 0;
            for (int j = 0; j < i && !seen; j++)
                seen = strcmp(rows[j].key, rows[i].key) == 0;
            if (seen)
                continue;
            fit_series(&out, rows[i].key, rows, nr, i, &o);
            nseries++;
        }
    }
    for (int i = 0; i < nr; i++)
        free(rows[i].key);
    free(rows);
    free(text);
    if (rc == SF_OK && out.oom)
        rc = SF_ERR_NOMEM;
    if (rc == SF_ERR_NOMEM)
        snprintf(msg, msg_len, "fit: out of memory");
    if (rc) {
        free(out.s);
        return rc;
    }
    *csv = out.s;
    if (series)
        *series = nseries;
    return SF_OK;
}
