/* siloflow table: rebuilds DIR/table.csv from the runs in DIR/runs. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "cmd_study.h"
#include "siloflow/study.h"

void sf_cmd_table_help(FILE *out)
{
    fprintf(out,
            "usage: siloflow table DIR\n"
            "\n"
            "Rebuilds DIR/table.csv from every complete run under DIR/runs (made by\n"
            "'siloflow sweep', locally or through Slurm): one row per condition with the\n"
            "number of runs, clogged and failed ones, and the mean and standard error of the\n"
            "flow rates over the runs that did not clog (docs/outputs.md).\n"
            "\n"
            "Exit status: 0 written, 1 it could not be written, 2 bad arguments.\n");
}

int sf_cmd_table(int argc, char **argv)
{
    const char *dir = NULL;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
            sf_cmd_table_help(stdout);
            return SF_EXIT_OK;
        }
        if (argv[i][0] == '-' && argv[i][1]) {
            fprintf(stderr, "siloflow table: unknown option '%s'\n", argv[i]);
            return SF_EXIT_USAGE;
        }
        if (dir) {
            fprintf(stderr, "siloflow table: one folder only (got '%s' and '%s')\n", dir, argv[i]);
            return SF_EXIT_USAGE;
        }
        dir = argv[i];
    }
    if (!dir) {
        fprintf(stderr, "siloflow table: no folder given\nRun 'siloflow table --help' for usage.\n");
        return SF_EXIT_USAGE;
    }
    char msg[2048];
    int rows = 0;
    sf_table_report rep;
    int rc = sf_study_table_report(dir, &rep, msg, sizeof msg);
    rows = rep.rows;
    /* Runs with broken files are named, never dropped in silence. */
    for (const char *p = rep.problems; p && *p;) {
        size_t n = strcspn(p, "\n");
        fprintf(stderr, "siloflow table: %.*s\n", (int)n, p);
        p += n + (p[n] == '\n');
    }
    int problems = rep.problem_runs;
    sf_table_report_free(&rep);
    if (rc != 0) {
        fprintf(stderr, "siloflow table: %s\n", msg);
        return SF_EXIT_FAILURE;
    }
    if (problems > 0)
        printf("%s/table.csv: %d condition(s); %d run(s) with broken files counted as failed "
               "(named above)\n",
               dir, rows, problems);
    else
        printf("%s/table.csv: %d condition(s)\n", dir, rows);
    return SF_EXIT_OK;
}
