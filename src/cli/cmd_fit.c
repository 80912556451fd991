/* siloflow fit: Beverloo fits of every series of a table. */
#include <errno.h>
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
            "usage: siloflow fit TABLE.csv [--out FILE] [--min-aperture D] [--min-runs N]\n"
            "\n"
            "Fits the 2D Beverloo law Q = C rho sqrt(g) (D - k d)^(3/2) to each series of a\n"
            "table made by 'siloflow sweep' or 'siloflow table' (rows sharing shape,\n"
            "size_match, friction and any other condition column), by weighted nonlinear least\n"
            "squares on the dimensionless rate with weights 1/stderr^2; then again with the\n"
            "exponent free. One CSV row per series and model: C, C_stderr, k, k_stderr,\n"
            "exponent, exponent_stderr, correlation (of C and k), chi2_dof, dof, the apertures\n"
            "used, and the reason when a series cannot be fitted (docs/outputs.md).\n"
            "\n"
            "options:\n"
            "  --out FILE         write the CSV to FILE (atomically) instead of stdout\n"
            "  --min-aperture D   leave out rows with aperture < D (units of d; default 0)\n"
            "  --min-runs N       leave out rows averaged over fewer than N runs (default 2)\n"
            "  -h, --help         this help\n"
            "\n"
            "Exit status: 0 written (even if some series could not be fitted), 1 the table\n"
            "cannot be read or the output written, 2 bad arguments.\n");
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
            if (!next || errno || *end || end == next || v < 0 ||
                (a[6] == 'r' && (v != (int)v || v < 1 || v > 1e6))) {
                fprintf(stderr, "siloflow fit: %s needs a number >= %s, got '%s'\n", a,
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
    if (out) {
        rc = sf_atomic_write(out, csv, strlen(csv), msg, sizeof msg);
        free(csv);
        if (rc != 0) {
            fprintf(stderr, "siloflow fit: %s\n", msg);
            return SF_EXIT_FAILURE;
        }
        printf("%s: %d series\n", out, series);
        return SF_EXIT_OK;
    }
    fputs(csv, stdout);
    free(csv);
    return SF_EXIT_OK;
}
