/* siloflow plot: the paper's figures and Table I drawn from existing study folders. */
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cmd_paper.h"
#include "siloflow/figures.h"
#include "siloflow/io.h"
#include "siloflow/run.h"
#include "siloflow/status.h"

void sf_cmd_plot_help(FILE *out)
{
    fprintf(out,
            "usage: siloflow plot ITEM... --study DIR [--study DIR ...] --out DIR\n"
            "                     [--format png,pdf,svg] [--report]\n"
            "\n"
            "Draws items of Goldberg, Carlevaro and Pugnaloni's paper from study folders made\n"
            "by 'siloflow sweep' (their table.csv and runs/), without running anything.\n"
            "ITEM is fig1 ... fig8, table1, or all. Conditions are picked by content (shape,\n"
            "size matching, friction, aperture) from every folder given, so pass all the\n"
            "folders an item needs, e.g. for fig3 the mu = 0.5 study and the other frictions:\n"
            "\n"
            "  fig1        snapshot_mid.csv (else .png) of disk, triangle and square runs\n"
            "  fig2        same area, mu = 0.5, every shape, with Beverloo fits\n"
            "  fig3        same area, every friction, one panel per shape\n"
            "  fig4-fig6   fields.csv of disk and triangle runs, same area, mu = 0.5, D = 10 d\n"
            "  fig7        disks and triangles by circumradius, perimeter, area, side\n"
            "  fig8        particle rate, every shape by circumradius and by perimeter\n"
            "  table1      table1.csv: C, k per shape (same area, mu = 0.5) and the paper's\n"
            "\n"
            "options:\n"
            "  --study DIR   a study folder (repeatable)\n"
            "  --out DIR     where the files go (created)\n"
            "  --format F    comma list of png, pdf, svg (default png,pdf)\n"
            "  --report      also write report.md and report.html for the items drawn\n"
            "  -h, --help    this help\n"
            "\n"
            "Exit status: 0 every item drawn, 1 some item could not be drawn, 2 bad options.\n");
}

int sf_cli_parse_formats(const char *cmd, const char *list, sf_paper_draw_options *out)
{
    sf_paper_draw_options o = {false, false, false};
    char buf[64];
    if (!list || strlen(list) >= sizeof buf) {
        fprintf(stderr, "siloflow %s: --format needs a list of png, pdf, svg\n", cmd);
        return -1;
    }
    strcpy(buf, list);
    for (char *save = NULL, *tok = strtok_r(buf, ",", &save); tok;
         tok = strtok_r(NULL, ",", &save)) {
        sf_plot_format f;
        if (sf_plot_format_parse(tok, &f) != SF_OK) {
            fprintf(stderr, "siloflow %s: unknown format '%s' (allowed: png, pdf, svg)\n", cmd,
                    tok);
            return -1;
        }
        if (f == SF_PLOT_PNG)
            o.png = true;
        else if (f == SF_PLOT_PDF)
            o.pdf = true;
        else
            o.svg = true;
    }
    if (!o.png && !o.pdf && !o.svg) {
        fprintf(stderr, "siloflow %s: --format needs at least one of png, pdf, svg\n", cmd);
        return -1;
    }
    *out = o;
    return 0;
}

void sf_cli_print_item(FILE *out, const sf_paper_item_info *it)
{
    const char *name = it->name[0] ? it->name : sf_paper_item_name(it->item);
    if (it->avalanches > 0)
        fprintf(out, "%-7s %s  (%d conditions, %d runs, %d avalanches, %d censored)\n", name,
                it->files[0] ? it->files : "-", it->conditions, it->runs, it->avalanches,
                it->censored);
    else
        fprintf(out, "%-7s %s  (%d conditions, %d runs, %d clogged)\n", name,
                it->files[0] ? it->files : "-", it->conditions, it->runs, it->clogged);
    if (it->notes[0])
        fprintf(out, "        note: %s\n", it->notes);
}

int sf_cli_print_table1(FILE *out, const char *dir)
{
    char path[4096], msg[512];
    if (sf_path_join(path, sizeof path, dir, "table1.csv") != SF_OK)
        return -1;
    sf_table *t = NULL;
    if (sf_table_read(path, &t, msg, sizeof msg) != SF_OK)
        return -1;
    fprintf(out, "Table I (same area, mu = 0.5): this run | paper | ratio\n");
    fprintf(out, "  %-9s %17s %17s  %5s %5s  %6s %6s\n", "shape", "C", "k", "C", "k", "C", "k");
    for (int r = 0; r < sf_table_rows(t); r++) {
        char c[32] = "-", k[32] = "-";
        const char *cv = sf_table_text_by(t, r, "C"), *kv = sf_table_text_by(t, r, "k");
        if (cv[0])
            snprintf(c, sizeof c, "%s +- %s", cv, sf_table_text_by(t, r, "C_stderr"));
        if (kv[0])
            snprintf(k, sizeof k, "%s +- %s", kv, sf_table_text_by(t, r, "k_stderr"));
        const char *cp = sf_table_text_by(t, r, "C_paper"), *kp = sf_table_text_by(t, r, "k_paper");
        const char *cr = sf_table_text_by(t, r, "C_ratio"), *kr = sf_table_text_by(t, r, "k_ratio");
        fprintf(out, "  %-9s %17s %17s  %5s %5s  %6s %6s\n", sf_table_text_by(t, r, "shape"), c, k,
                cp[0] ? cp : "-", kp[0] ? kp : "-", cr[0] ? cr : "-", kr[0] ? kr : "-");
    }
    sf_table_free(t);
    return 0;
}

int sf_cmd_plot(int argc, char **argv)
{
    const char *out = NULL;
    const char *dirs[64];
    int ndirs = 0, report = 0;
    bool want[SF_PAPER_ITEM_COUNT + 1] = {false};
    int nitems = 0;
    sf_paper_draw_options opts = sf_paper_default_draw_options();
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            sf_cmd_plot_help(stdout);
            return SF_EXIT_OK;
        } else if (strcmp(a, "--study") == 0 || strcmp(a, "--out") == 0 || strcmp(a, "-o") == 0 ||
                   strcmp(a, "--format") == 0) {
            if (!next) {
                fprintf(stderr, "siloflow plot: %s needs a value\n", a);
                return SF_EXIT_USAGE;
            }
            i++;
            if (strcmp(a, "--study") == 0) {
                if (ndirs == 64) {
                    fprintf(stderr, "siloflow plot: at most 64 study folders\n");
                    return SF_EXIT_USAGE;
                }
                dirs[ndirs++] = next;
            } else if (strcmp(a, "--format") == 0) {
                if (sf_cli_parse_formats("plot", next, &opts) != 0)
                    return SF_EXIT_USAGE;
            } else {
                out = next;
            }
        } else if (strcmp(a, "--report") == 0) {
            report = 1;
        } else if (a[0] == '-') {
            static const char *const names[] = {"--study", "--out", "--format", "--report",
                                                "--help"};
            const char *near = sf_config_nearest(a, names, 5);
            fprintf(stderr, "siloflow plot: unknown option '%s'%s%s%s\n", a,
                    near ? " (did you mean '" : "", near ? near : "", near ? "'?)" : "");
            return SF_EXIT_USAGE;
        } else if (strcmp(a, "all") == 0) {
            for (int k = 1; k <= SF_PAPER_ITEM_COUNT; k++)
                want[k] = true;
            nitems = SF_PAPER_ITEM_COUNT;
        } else {
            int item;
            if (sf_paper_item_parse(a, &item) != SF_OK) {
                const char *names[SF_PAPER_ITEM_COUNT + 1];
                for (int k = 1; k <= SF_PAPER_ITEM_COUNT; k++)
                    names[k - 1] = sf_paper_item_name(k);
                names[SF_PAPER_ITEM_COUNT] = "all";
                const char *near = sf_config_nearest(a, names, SF_PAPER_ITEM_COUNT + 1);
                fprintf(stderr,
                        "siloflow plot: unknown item '%s'%s%s%s (allowed: fig1 ... fig8, "
                        "table1, all)\n",
                        a, near ? " (did you mean '" : "", near ? near : "", near ? "'?)" : "");
                return SF_EXIT_USAGE;
            }
            if (!want[item])
                nitems++;
            want[item] = true;
        }
    }
    if (nitems == 0) {
        fprintf(stderr, "siloflow plot: no item given (fig1 ... fig8, table1, all)\n"
                        "Run 'siloflow plot --help' for usage.\n");
        return SF_EXIT_USAGE;
    }
    if (ndirs == 0 || !out) {
        fprintf(stderr, "siloflow plot: --study DIR and --out DIR are required\n");
        return SF_EXIT_USAGE;
    }
    char msg[2048];
    if (sf_make_dirs(out, msg, sizeof msg) != SF_OK) {
        fprintf(stderr, "siloflow plot: %s\n", msg);
        return SF_EXIT_USAGE;
    }
    sf_paper_item_info infos[SF_PAPER_ITEM_COUNT];
    int ninfo = 0, failed = 0;
    /* Table I first: the report reads it back. */
    for (int oi = 0; oi < SF_PAPER_ITEM_COUNT; oi++) {
        int k = sf_paper_item_at(oi);
        if (!want[k])
            continue;
        sf_paper_item_info info;
        int rc = sf_paper_draw(k, dirs, ndirs, out, &opts, &info, msg, sizeof msg);
        if (rc != SF_OK) {
            /* Messages about one item already start with its name. */
            const char *name = sf_paper_item_name(k);
            bool named = strncmp(msg, name, strlen(name)) == 0 && msg[strlen(name)] == ':';
            fprintf(stderr, "siloflow plot: %s%s%s\n", named ? "" : name, named ? "" : ": ", msg);
            failed++;
        } else {
            sf_cli_print_item(stdout, &info);
        }
        infos[ninfo++] = info;
    }
    if (want[SF_PAPER_TABLE1])
        sf_cli_print_table1(stdout, out);
    if (report) {
        sf_paper_report_meta meta = {sf_version(), false, 0, NAN, NULL};
        if (sf_paper_report(out, infos, ninfo, &meta, msg, sizeof msg) != SF_OK) {
            fprintf(stderr, "siloflow plot: %s\n", msg);
            return SF_EXIT_FAILURE;
        }
        printf("report: %s/report.html, %s/report.md\n", out, out);
    }
    return failed ? SF_EXIT_FAILURE : SF_EXIT_OK;
}
