/* siloflow fit: Beverloo fits of every series of a table. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cmd_study.h"
#include "siloflow/io.h"
#include "siloflow/study.h"

void sf_cmd_fit_help(FILE *out)
{
    fprintf(out,
            "usage: siloflow fit TABLE.csv [--out FILE|-] [--min-aperture D] [--min-runs N]\n"
            "\n"
            "Fits the 2D Beverloo law Q = C rho sqrt(g) (D - k d)^(3/2) to each series of a\n"
            "table made by 'siloflow sweep' or 'siloflow table' (rows sharing shape,\n"
            "size_match, friction and any other condition column), by weighted nonlinear least\n"
            "squares on the dimensionless rate with weights 1/stderr^2; then again with the\n"
            "exponent free. One CSV row per series and model: C, C_stderr, k, k_stderr,\n"
            "exponent, exponent_stderr, correlation (of C and k), chi2_dof, dof, the apertures\n"
            "used, and the reason when a series cannot be fitted (docs/outputs.md); and a\n"
            "table of the same fits for people on stdout.\n"
            "\n"
            "options:\n"
            "  --out FILE         write the CSV to FILE (atomically; default fit.csv in the\n"
            "                     table's folder); --out - writes it to stdout, without the\n"
            "                     table\n"
            "  --min-aperture D   leave out rows with aperture < D (units of d; default 0)\n"
            "  --min-runs N       leave out rows averaged over fewer than N runs (default 2)\n"
            "  -h, --help         this help\n"
            "\n"
            "Exit status: 0 written (even if some series could not be fitted), 1 the table\n"
            "cannot be read or the output written, 2 bad arguments.\n");
}

/* "0.931 +/- 0.021": the value to the decimal place of the error's second significant digit. */
static void value_pm(const char *v, const char *e, char *buf, size_t len)
{
    double x = strtod(v, NULL), dx = strtod(e, NULL);
    if (!(dx > 0.0) || !isfinite(dx)) {
        snprintf(buf, len, "%.4g", x);
        return;
    }
    int dec = 1 - (int)floor(log10(dx));
    if (dec < 0)
        dec = 0;
    if (dec > 10)
        dec = 10;
    snprintf(buf, len, "%.*f +/- %.*f", dec, x, dec, dx);
}

/* Splits a line of the fit CSV (never quoted) in place; returns the number of fields. */
static int split_fields(char *line, char **f, int max)
{
    int n = 0;
    for (char *p = line; n < max;) {
        f[n++] = p;
        char *c = strchr(p, ',');
        if (!c)
            break;
        *c = '\0';
        p = c + 1;
    }
    return n;
}

/* The fits as a table for people: one line per series and model. */
static void print_fit_table(FILE *out, const char *table, const char *csv)
{
    enum { MAXF = 64 };
    typedef struct {
        char *f[MAXF];      /* the CSV fields */
        int nf;
        char cell[MAXF][64]; /* what is printed */
    } line_t;
    char *text = strdup(csv);
    int lines = 1;
    for (const char *c = csv; *c; c++)
        lines += *c == '\n';
    line_t *L = calloc((size_t)lines, sizeof *L);
    if (!text || !L) {
        free(text);
        free(L);
        return;
    }
    int nr = 0;
    for (char *save = NULL, *line = strtok_r(text, "\n", &save); line && nr < lines;
         line = strtok_r(NULL, "\n", &save)) {
        L[nr].nf = split_fields(line, L[nr].f, MAXF);
        nr++;
    }
    int model = -1;
    for (int i = 0; nr > 0 && i < L[0].nf; i++)
        if (strcmp(L[0].f[i], "model") == 0)
            model = i;
    if (model < 0 || L[0].nf != model + 13) {
        free(text);
        free(L);
        return;
    }
    /* Cells: the series columns, model, points, C, k, exponent, chi2/dof (or the reason). */
    const int ncell = model + 6;
    int width[MAXF] = {0};
    static const char *const tail[] = {"model", "points", "C", "k", "exponent", "chi2/dof"};
    for (int r = 0; r < nr; r++) {
        char **f = L[r].f;
        if (L[r].nf != L[0].nf)
            continue;
        for (int c = 0; c < model; c++)
            snprintf(L[r].cell[c], sizeof L[r].cell[c], "%s", f[c]);
        if (r == 0) {
            for (int c = 0; c < 6; c++)
                snprintf(L[r].cell[model + c], sizeof L[r].cell[model + c], "%s", tail[c]);
        } else {
            const char *const *x = (const char *const *)f + model; /* model, points, apertures, C.. */
            snprintf(L[r].cell[model], sizeof L[r].cell[model], "%s", x[0]);
            snprintf(L[r].cell[model + 1], sizeof L[r].cell[model + 1], "%s", x[1]);
            if (x[3][0]) {
                value_pm(x[3], x[4], L[r].cell[model + 2], sizeof L[r].cell[model + 2]);
                value_pm(x[5], x[6], L[r].cell[model + 3], sizeof L[r].cell[model + 3]);
                if (strcmp(x[0], "beverloo") == 0)
                    snprintf(L[r].cell[model + 4], sizeof L[r].cell[model + 4], "1.5 (fixed)");
                else
                    value_pm(x[7], x[8], L[r].cell[model + 4], sizeof L[r].cell[model + 4]);
                snprintf(L[r].cell[model + 5], sizeof L[r].cell[model + 5], "%.3g",
                         strtod(x[10], NULL));
            } else {
                for (int c = 2; c < 6; c++)
                    L[r].cell[model + c][0] = '\0';
            }
        }
        for (int c = 0; c < ncell; c++) {
            int w = (int)strlen(L[r].cell[c]);
            if (w > width[c] && (L[r].f[model + 3][0] || r == 0 || c < model + 2))
                width[c] = w;
        }
    }
    fprintf(out, "Beverloo fits of %s: Q / (rho g^1/2 d^3/2) = C (D/d - k)^exponent\n", table);
    for (int r = 0; r < nr; r++) {
        if (L[r].nf != L[0].nf)
            continue;
        bool fitted = r == 0 || L[r].f[model + 3][0];
        int last = fitted ? ncell : model + 2;
        for (int c = 0; c < last; c++) {
            if (c == model + 1) /* points, right-aligned */
                fprintf(out, "%*s", width[c], L[r].cell[c]);
            else
                fprintf(out, "%-*s", c + 1 < last ? width[c] : 0, L[r].cell[c]);
            if (c + 1 < last)
                fputs("  ", out);
        }
        if (!fitted) {
            /* The reason, with the commas the CSV could not hold. */
            char *why = L[r].f[L[r].nf - 1];
            for (char *c = why; *c; c++)
                if (*c == ';')
                    *c = ',';
            if (strncmp(why, "beverloo fit", 12) == 0 && strstr(why, ": "))
                why = strstr(why, ": ") + 2; /* the table says which fit */
            fprintf(out, "  not fitted: %s", why);
        }
        fputc('\n', out);
    }
    free(text);
    free(L);
}

int sf_cmd_fit(int argc, char **argv)
{
    const char *table = NULL, *out = NULL;
    sf_fit_table_options o = sf_default_fit_table_options();
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            sf_cmd_fit_help(stdout);
            return SF_EXIT_OK;
        } else if (strcmp(a, "--out") == 0 || strcmp(a, "-o") == 0) {
            if (!next) {
                fprintf(stderr, "siloflow fit: %s needs a file\n", a);
                return SF_EXIT_USAGE;
            }
            out = argv[++i];
        } else if (strcmp(a, "--min-aperture") == 0 || strcmp(a, "--min-runs") == 0) {
            char *end;
            errno = 0;
            double v = next ? strtod(next, &end) : 0;
            if (!next || errno || *end || end == next || !isfinite(v) || v < 0 ||
                (a[6] == 'r' && (v != (int)v || v < 1 || v > 1e6))) {
                fprintf(stderr, "siloflow fit: %s needs a finite number >= %s, got '%s'\n", a,
                        a[6] == 'r' ? "1 (an integer)" : "0", next ? next : "");
                return SF_EXIT_USAGE;
            }
            if (a[6] == 'r')
                o.min_runs = (int)v;
            else
                o.min_aperture = v;
            i++;
        } else if (a[0] == '-' && a[1]) {
            fprintf(stderr, "siloflow fit: unknown option '%s' (options: --out, --min-aperture, "
                            "--min-runs)\n",
                    a);
            return SF_EXIT_USAGE;
        } else if (!table) {
            table = a;
        } else {
            fprintf(stderr, "siloflow fit: one table only (got '%s' and '%s')\n", table, a);
            return SF_EXIT_USAGE;
        }
    }
    if (!table) {
        fprintf(stderr, "siloflow fit: no table given\nRun 'siloflow fit --help' for usage.\n");
        return SF_EXIT_USAGE;
    }
    char msg[2048];
    char *csv = NULL;
    int series = 0;
    int rc = sf_study_fit_table(table, &o, &csv, &series, msg, sizeof msg);
    if (rc != 0) {
        fprintf(stderr, "siloflow fit: %s\n", msg);
        return SF_EXIT_FAILURE;
    }
    if (out && strcmp(out, "-") == 0) {
        fputs(csv, stdout);
        free(csv);
        return SF_EXIT_OK;
    }
    /* By default the CSV goes beside the table, as fit.csv. */
    char def[PATH_MAX];
    if (!out) {
        const char *slash = strrchr(table, '/');
        int n = slash ? snprintf(def, sizeof def, "%.*s/fit.csv", (int)(slash - table), table)
                      : snprintf(def, sizeof def, "fit.csv");
        if (n < 0 || (size_t)n >= sizeof def) {
            fprintf(stderr, "siloflow fit: %s: path too long for fit.csv beside it; use --out\n",
                    table);
            free(csv);
            return SF_EXIT_USAGE;
        }
        out = def;
    }
    rc = sf_atomic_write(out, csv, strlen(csv), msg, sizeof msg);
    if (rc != 0) {
        free(csv);
        fprintf(stderr, "siloflow fit: %s\n", msg);
        return SF_EXIT_FAILURE;
    }
    print_fit_table(stdout, table, csv);
    free(csv);
    printf("%s: %d series, two models each (columns: docs/outputs.md)\n", out, series);
    return SF_EXIT_OK;
}
