/* siloflow paper: runs (or resumes) every study of the paper, then draws every item. */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "cmd_paper.h"
#include "progress.h"
#include "siloflow/io.h"
#include "siloflow/run.h"
#include "siloflow/status.h"
#include "siloflow/study.h"

void sf_cmd_paper_help(FILE *out)
{
    fprintf(out,
            "usage: siloflow paper --out DIR [-j N] [--quick] [--format png,pdf,svg]\n"
            "                      [--draw-only] [--quiet] [--progress-every S]\n"
            "\n"
            "Reproduces Goldberg, Carlevaro and Pugnaloni's Table I and Figures 1 to 8: runs\n"
            "the paper's studies (built in; written to DIR/studies/ for reference) through the\n"
            "sweep runner into DIR/fig1, DIR/fig2, DIR/fig3, DIR/fig7, DIR/fig8, then draws\n"
            "DIR/fig1.png ... DIR/fig8.png (and PDF), DIR/table1.csv beside the published\n"
            "values, and DIR/report.html and DIR/report.md with the runs behind every item.\n"
            "\n"
            "Interrupted, the same command resumes: complete runs are never run again.\n"
            "\n"
            "options:\n"
            "  --out DIR     output folder (created)\n"
            "  -j, --jobs N  worker processes (default: every core)\n"
            "  --quick       the CI-sized variant: 300 grains, apertures 6, 8, 10 d, two\n"
            "                realisations, fewer frictions (minutes instead of hours)\n"
            "  --format F    comma list of png, pdf, svg (default png,pdf)\n"
            "  --draw-only   run nothing: draw from what DIR already holds\n"
            "  --quiet       no progress lines\n"
            "  --progress-every S\n"
            "                without a terminal, a progress line on stderr every S seconds\n"
            "                (default 10)\n"
            "  -h, --help    this help\n"
            "\n"
            "\n"
            "       siloflow paper clogging --out DIR [-j N] [--quick] [--format png,pdf,svg]\n"
            "                      [--draw-only] [--quiet] [--progress-every S]\n"
            "\n"
            "Reproduces Figures 1 to 9 of Goldberg, Carlevaro and Pugnaloni, \"Clogging in\n"
            "two-dimensions: effect of particle shape\" (J. Stat. Mech. 2018, 113201): runs the\n"
            "studies local, global and apothem (avalanches under local and global restarts,\n"
            "triangles matched by apothem) into DIR/local, DIR/global, DIR/apothem, then draws\n"
            "DIR/fig1.png ... DIR/fig9.png (and PDF) and DIR/report.html, DIR/report.md with the\n"
            "runs, avalanches and seeds behind every figure. --quick: 150 grains, three shapes,\n"
            "D = 2, 3, 4 d, 15 avalanches per condition (about half a minute of CPU).\n"
            "\n"
            "Exit status: 0 everything run and drawn, 1 some runs failed or some item could not\n"
            "be drawn, 2 bad options, 130 stopped by SIGINT, 143 by SIGTERM (the runs in\n"
            "flight are stopped at once and redone by the next call).\n");
}

/* The paper being reproduced: the flow-rate paper or the clogging paper. */
typedef struct paper_kind {
    int (*study_count)(void);
    const char *(*study_name)(int i);
    const char *(*study_ini)(const char *name, bool quick);
    int item_count;
    int (*item_at)(int i);
    const char *(*item_name)(int item);
    const char *const *(*item_studies)(int item);
    int (*draw)(int item, const char *const *dirs, int n, const char *out,
                const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg, size_t len);
    int (*report)(const char *out, const sf_paper_item_info *items, int n,
                  const sf_paper_report_meta *meta, char *msg, size_t len);
    const char *(*quick_note)(void);
    bool table1;
} paper_kind;

static int clog_item_at(int i)
{
    return i >= 0 && i < SF_CLOG_ITEM_COUNT ? i + 1 : 0;
}

static const paper_kind flow_paper = {sf_paper_study_count,
                                      sf_paper_study_name,
                                      sf_paper_study_ini,
                                      SF_PAPER_ITEM_COUNT,
                                      sf_paper_item_at,
                                      sf_paper_item_name,
                                      sf_paper_item_studies,
                                      sf_paper_draw,
                                      sf_paper_report,
                                      sf_paper_quick_note,
                                      true};
static const paper_kind clog_paper = {sf_clog_study_count,
                                      sf_clog_study_name,
                                      sf_clog_study_ini,
                                      SF_CLOG_ITEM_COUNT,
                                      clog_item_at,
                                      sf_clog_item_name,
                                      sf_clog_item_studies,
                                      sf_clog_draw,
                                      sf_clog_report,
                                      sf_clog_quick_note,
                                      false};
#define MAX_ITEMS                                                                                  \
    (SF_PAPER_ITEM_COUNT > SF_CLOG_ITEM_COUNT ? SF_PAPER_ITEM_COUNT : SF_CLOG_ITEM_COUNT)

/* Writes DIR/studies/NAME.ini unless it already holds the same text; *prev gets the text it
 * replaced (NULL if none; the caller frees it). */
static int write_study(const char *dir, const char *name, const char *text, char *path,
                       size_t path_len, char **prev, char *msg, size_t msg_len)
{
    *prev = NULL;
    char sdir[PATH_MAX];
    if (sf_path_join(sdir, sizeof sdir, dir, "studies") != SF_OK ||
        snprintf(path, path_len, "%s/%s.ini", sdir, name) >= (int)path_len) {
        snprintf(msg, msg_len, "%s: output folder name too long", dir);
        return SF_ERR_INVALID;
    }
    int rc = sf_make_dirs(sdir, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    FILE *f = fopen(path, "rb");
    if (f) {
        struct stat sb;
        char *old = fstat(fileno(f), &sb) == 0 && sb.st_size >= 0
                        ? malloc((size_t)sb.st_size + 1)
                        : NULL;
        const size_t got = old ? fread(old, 1, (size_t)sb.st_size, f) : 0;
        fclose(f);
        if (old) {
            old[got] = '\0';
            if (strcmp(old, text) == 0) {
                free(old);
                return SF_OK;
            }
        }
        *prev = old;
    }
    return sf_atomic_write(path, text, strlen(text), msg, msg_len);
}

/*
 * --draw-only on a study a sweep has not finished (stopped, or still running elsewhere): its
 * table.csv is missing, or from an earlier sweep, so the table is rebuilt from the runs that are
 * complete (as `siloflow table` does) and `note` says how many of the study's runs they are.
 * A finished study without a table gets one too. The study is the one the paper wrote into
 * DIR/studies/ when it ran (the built-in text when that file is missing).
 */
static void draw_only_table(const paper_kind *K, const char *out, const char *name,
                            const char *sdir, bool quick, char *note, size_t note_len)
{
    char path[PATH_MAX], spath[PATH_MAX], msg[1024];
    note[0] = '\0';
    sf_study *st = NULL;
    struct stat sb;
    if (sf_path_join(spath, sizeof spath, out, "studies") == SF_OK &&
        snprintf(path, sizeof path, "%s/%s.ini", spath, name) < (int)sizeof path &&
        stat(path, &sb) == 0) {
        if (sf_study_load(path, &st, msg, sizeof msg) != SF_OK)
            st = NULL;
    } else {
        const char *text = K->study_ini(name, quick);
        if (!text || sf_study_load_string(text, name, &st, msg, sizeof msg) != SF_OK)
            st = NULL;
    }
    if (!st)
        return;
    int complete = 0, failed = 0;
    const int total = sf_study_run_count(st);
    sf_study_count_runs(st, sdir, &complete, &failed);
    sf_study_free(st);
    const bool unfinished = complete + failed < total;
    char table[PATH_MAX];
    const bool has_table = sf_path_join(table, sizeof table, sdir, "table.csv") == SF_OK &&
                           stat(table, &sb) == 0;
    if (!unfinished && has_table)
        return;
    int rows = 0;
    if (sf_study_table(sdir, &rows, msg, sizeof msg) != SF_OK) {
        snprintf(note, note_len, "study %s: its table could not be rebuilt (%.300s). ", name, msg);
        return;
    }
    char failures[48] = "";
    if (failed)
        snprintf(failures, sizeof failures, " and %d failed", failed);
    if (unfinished)
        snprintf(note, note_len,
                 "study %s unfinished: %d of its %d runs complete%s, drawn from those "
                 "(the same command without --draw-only runs the rest). ",
                 name, complete, total, failures);
}

int sf_cmd_paper(int argc, char **argv)
{
    const char *out = NULL;
    int jobs = 0, quick = 0, draw_only = 0, quiet = 0;
    double progress_every = 0.0;
    sf_paper_draw_options opts = sf_paper_default_draw_options();
    const paper_kind *K = &flow_paper;
    int first = 1;
    if (argc > 1 && strcmp(argv[1], "clogging") == 0) {
        K = &clog_paper;
        first = 2;
    }
    for (int i = first; i < argc; i++) {
        const char *a = argv[i];
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            sf_cmd_paper_help(stdout);
            return SF_EXIT_OK;
        } else if (strcmp(a, "--out") == 0 || strcmp(a, "-o") == 0) {
            if (!next) {
                fprintf(stderr, "siloflow paper: %s needs a folder\n", a);
                return SF_EXIT_USAGE;
            }
            out = argv[++i];
        } else if (strcmp(a, "-j") == 0 || strcmp(a, "--jobs") == 0 ||
                   (strncmp(a, "-j", 2) == 0 && a[2])) {
            const char *v = a[2] && a[1] == 'j' ? a + 2 : next;
            char *end = NULL;
            errno = 0;
            long n = v ? strtol(v, &end, 10) : 0;
            if (!v || errno || *end || end == v || n < 1 || n > 4096) {
                fprintf(stderr, "siloflow paper: -j needs an integer 1..4096, got '%s'\n",
                        v ? v : "");
                return SF_EXIT_USAGE;
            }
            jobs = (int)n;
            if (v == next)
                i++;
        } else if (strcmp(a, "--quick") == 0) {
            quick = 1;
        } else if (strcmp(a, "--draw-only") == 0) {
            draw_only = 1;
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            quiet = 1;
        } else if (strcmp(a, "--progress-every") == 0) {
            if (!sf_progress_parse_every("paper", next, &progress_every))
                return SF_EXIT_USAGE;
            i++;
        } else if (strcmp(a, "--format") == 0) {
            if (!next) {
                fprintf(stderr, "siloflow paper: --format needs a value\n");
                return SF_EXIT_USAGE;
            }
            if (sf_cli_parse_formats("paper", argv[++i], &opts) != 0)
                return SF_EXIT_USAGE;
        } else {
            static const char *const names[] = {"--out",    "--jobs",          "--quick",
                                                "--format", "--draw-only",     "--quiet",
                                                "--help",   "--progress-every"};
            const char *near = a[0] == '-' ? sf_config_nearest(a, names, 8) : NULL;
            fprintf(stderr, "siloflow paper: unknown %s '%s'%s%s%s\n",
                    a[0] == '-' ? "option" : "argument", a, near ? " (did you mean '" : "",
                    near ? near : "", near ? "'?)" : "");
            return SF_EXIT_USAGE;
        }
    }
    if (!out) {
        fprintf(stderr, "siloflow paper: --out DIR is required\n"
                        "Run 'siloflow paper --help' for usage.\n");
        return SF_EXIT_USAGE;
    }
    char msg[8192];
    if (sf_make_dirs(out, msg, sizeof msg) != SF_OK) {
        fprintf(stderr, "siloflow paper: %s\n", msg);
        return SF_EXIT_USAGE;
    }
    double t0 = sf_progress_now();
    int run_failures = 0;

    if (!draw_only) {
        sf_cli_catch_stop(NULL);
        for (int s = 0; s < K->study_count(); s++) {
            const char *name = K->study_name(s);
            const char *text = K->study_ini(name, quick != 0);
            if (!text) {
                fprintf(stderr, "siloflow paper: study %s is not built in\n", name);
                return SF_EXIT_FAILURE;
            }
            char path[PATH_MAX], sdir[PATH_MAX];
            char *prev = NULL;
            if (write_study(out, name, text, path, sizeof path, &prev, msg, sizeof msg) != SF_OK ||
                sf_path_join(sdir, sizeof sdir, out, name) != SF_OK) {
                fprintf(stderr, "siloflow paper: %s\n", msg);
                free(prev);
                return SF_EXIT_USAGE;
            }
            sf_study *st = NULL;
            if (sf_study_load(path, &st, msg, sizeof msg) != SF_OK) {
                fprintf(stderr, "siloflow paper: %s\n", msg);
                free(prev);
                return SF_EXIT_FAILURE;
            }
            sf_sweep_options o = sf_default_sweep_options();
            if (jobs > 0)
                o.jobs = jobs;
            o.stop = &sf_cli_stop_signal;
            char what[64];
            snprintf(what, sizeof what, "paper: study %s", name);
            sf_sweep_meter meter = {.what = what};
            sf_progress_init(&meter.pr, quiet, progress_every);
            if (meter.pr.on) {
                o.progress = sf_progress_sweep;
                o.progress_user = &meter;
            }
            sf_sweep_progress res;
            memset(&res, 0, sizeof res);
            double ts = sf_progress_now();
            int rc = sf_sweep(st, sdir, &o, &res, msg, sizeof msg);
            sf_study_free(st);
            if (meter.pr.shown)
                fprintf(stderr, "\n"); /* the study's last bar stays on the screen */
            printf("study %-5s %4d runs (%d run now, %d already done, %d failed, %d clogged) in "
                   "%.1f s%s\n",
                   name, res.total, res.ran, res.skipped, res.failed, res.clogged,
                   sf_progress_now() - ts, sf_cli_stop_signal ? ", stopped" : "");
            if (rc == SF_ERR_INTERRUPTED || sf_cli_stop_signal) {
                const int sig = sf_cli_stopped_by();
                if (rc == SF_ERR_INTERRUPTED)
                    fprintf(stderr, "siloflow paper: %s: study %s %s; nothing drawn\n",
                            sf_cli_signal_name(sig), name, msg);
                else
                    fprintf(stderr, "siloflow paper: %s after study %s; nothing drawn: the same "
                                    "command goes on from there\n",
                            sf_cli_signal_name(sig), name);
                return 128 + sig;
            }
            if (rc != SF_OK && rc != SF_ERR_RUNS_FAILED) {
                /* Refused (the folder holds runs of another configuration, say) or its table
                 * could not be written: figures drawn now would show runs this study did not
                 * ask for, so nothing is, and the folder keeps the study file it had. */
                char rmsg[256] = "";
                if (prev && sf_atomic_write(path, prev, strlen(prev), rmsg, sizeof rmsg) != SF_OK)
                    fprintf(stderr, "siloflow paper: %s\n", rmsg);
                free(prev);
                fprintf(stderr, "siloflow paper: study %s: %s\nsiloflow paper: nothing drawn\n",
                        name, msg);
                return res.ran + res.failed > 0 ? SF_EXIT_FAILURE : SF_EXIT_USAGE;
            }
            free(prev);
            if (rc != SF_OK) {
                fprintf(stderr, "siloflow paper: study %s: %s\n", name, msg);
                run_failures += res.failed > 0 ? res.failed : 1;
            }
        }
    }

    /* --draw-only: each study's table checked (and rebuilt if unfinished) once, before the items
     * that share it are drawn. */
    enum { MAX_STUDIES = 8 };
    char study_notes[MAX_STUDIES][512];
    for (int s = 0; s < K->study_count() && s < MAX_STUDIES; s++) {
        char sdir[PATH_MAX];
        struct stat st;
        study_notes[s][0] = '\0';
        if (draw_only && sf_path_join(sdir, sizeof sdir, out, K->study_name(s)) == SF_OK &&
            stat(sdir, &st) == 0 && S_ISDIR(st.st_mode))
            draw_only_table(K, out, K->study_name(s), sdir, quick != 0, study_notes[s],
                            sizeof study_notes[s]);
    }

    /* Draw: Table I first, because the report reads it back. */
    sf_paper_item_info infos[MAX_ITEMS];
    int failed = 0;
    for (int oi = 0; oi < K->item_count; oi++) {
        int k = K->item_at(oi);
        const char *const *studies = K->item_studies(k);
        char bufs[8][PATH_MAX];
        const char *dirs[8];
        int nd = 0;
        char missing[256] = "", unfinished[1536] = "";
        for (int s = 0; studies[s] && nd < 8; s++) {
            struct stat st;
            if (sf_path_join(bufs[nd], sizeof bufs[nd], out, studies[s]) != SF_OK)
                continue;
            /* With --draw-only some studies may not have been run: draw from the others. */
            if (stat(bufs[nd], &st) != 0 || !S_ISDIR(st.st_mode)) {
                size_t n = strlen(missing);
                snprintf(missing + n, sizeof missing - n, "%s%s", n ? ", " : "", studies[s]);
                continue;
            }
            for (int t = 0; t < K->study_count() && t < MAX_STUDIES; t++)
                if (strcmp(K->study_name(t), studies[s]) == 0) {
                    size_t n = strlen(unfinished);
                    snprintf(unfinished + n, sizeof unfinished - n, "%.511s", study_notes[t]);
                }
            dirs[nd] = bufs[nd];
            nd++;
        }
        int rc;
        if (nd == 0) {
            memset(&infos[oi], 0, sizeof infos[oi]);
            infos[oi].item = k;
            snprintf(infos[oi].name, sizeof infos[oi].name, "%s", K->item_name(k));
            infos[oi].run_wall_time = NAN;
            snprintf(msg, sizeof msg, "%s: its studies (%s) have not been run", K->item_name(k),
                     missing);
            rc = SF_ERR_INVALID;
        } else {
            rc = K->draw(k, dirs, nd, out, &opts, &infos[oi], msg, sizeof msg);
        }
        if (missing[0]) {
            size_t n = strlen(infos[oi].notes);
            snprintf(infos[oi].notes + n, sizeof infos[oi].notes - n,
                     "not run yet: study %s, so its conditions are missing. ", missing);
        }
        if (unfinished[0]) {
            size_t n = strlen(infos[oi].notes);
            snprintf(infos[oi].notes + n, sizeof infos[oi].notes - n, "%s", unfinished);
        }
        if (rc != SF_OK) {
            /* Messages about one item already start with its name. */
            const char *name = K->item_name(k);
            bool named = strncmp(msg, name, strlen(name)) == 0 && msg[strlen(name)] == ':';
            fprintf(stderr, "siloflow paper: %s%s%s\n", named ? "" : name, named ? "" : ": ", msg);
            failed++;
        } else {
            sf_cli_print_item(stdout, &infos[oi]);
        }
    }
    if (K->table1)
        sf_cli_print_table1(stdout, out);
    if (quick)
        printf("  %s\n", K->quick_note());

    double wall = sf_progress_now() - t0;
    char command[1024] = "siloflow";
    for (int i = 0; i < argc; i++) {
        size_t n = strlen(command);
        snprintf(command + n, sizeof command - n, " %s", argv[i]);
    }
    int used_jobs = jobs > 0 ? jobs : sf_default_sweep_options().jobs;
    sf_paper_report_meta meta = {sf_version(), quick != 0, used_jobs, draw_only ? NAN : wall,
                                 command};
    if (K->report(out, infos, K->item_count, &meta, msg, sizeof msg) != SF_OK) {
        fprintf(stderr, "siloflow paper: %s\n", msg);
        return SF_EXIT_FAILURE;
    }
    printf("report: %s/report.html, %s/report.md (wall time %.1f s)\n", out, out, wall);
    return (failed || run_failures) ? SF_EXIT_FAILURE : SF_EXIT_OK;
}
