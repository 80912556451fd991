/* Checks what `siloflow paper` leaves in DIR: every figure a valid, non-trivial PNG with its PDF,
 * table1.csv readable with its columns and five shapes, the report. With --clogging, what
 * `siloflow paper clogging` leaves: fig1 ... fig9 likewise, and a report that names every
 * figure with the runs, avalanches and seeds behind it. Prints one line per file. */
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "siloflow/figures.h"
#include "siloflow/status.h"

static int check_png(const char *dir, const char *name)
{
    char path[1024], msg[512];
    snprintf(path, sizeof path, "%s/%s.png", dir, name);
    sf_png_info in;
    if (sf_png_inspect(path, &in, msg, sizeof msg) != SF_OK) {
        printf("FAIL %s\n", msg);
        return 1;
    }
    int ok = in.width >= 300 && in.height >= 200 && in.distinct_colors > 20 &&
             in.nonwhite_fraction > 0.01 && in.nonwhite_fraction < 0.95;
    printf("%s %s.png %dx%d, %ld colours, %.1f %% drawn\n", ok ? "ok  " : "FAIL", name, in.width,
           in.height, in.distinct_colors, 100 * in.nonwhite_fraction);
    snprintf(path, sizeof path, "%s/%s.pdf", dir, name);
    FILE *f = fopen(path, "rb");
    char head[5] = "";
    if (!f || fread(head, 1, 4, f) != 4 || memcmp(head, "%PDF", 4) != 0) {
        printf("FAIL %s.pdf missing or not a PDF\n", name);
        ok = 0;
    }
    if (f)
        fclose(f);
    return ok ? 0 : 1;
}

/* The whole file, NUL-terminated (NULL when unreadable). */
static char *slurp(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 1 << 16, n = 0;
    char *s = malloc(cap);
    size_t got;
    while (s && (got = fread(s + n, 1, cap - n - 1, f)) > 0) {
        n += got;
        if (n + 1 == cap) {
            char *ns = realloc(s, cap *= 2);
            if (!ns) {
                free(s);
                s = NULL;
            }
            s = ns;
        }
    }
    fclose(f);
    if (s)
        s[n] = '\0';
    return s;
}

/* Occurrences of needle in s. */
static int count(const char *s, const char *needle)
{
    int n = 0;
    for (const char *p = s; (p = strstr(p, needle)) != NULL; p += strlen(needle))
        n++;
    return n;
}

static int check_clogging(const char *dir)
{
    int bad = 0;
    for (int i = 1; i <= 9; i++) {
        char name[8];
        snprintf(name, sizeof name, "fig%d", i);
        bad += check_png(dir, name);
    }
    const char *reports[2] = {"report.html", "report.md"};
    for (int i = 0; i < 2; i++) {
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, reports[i]);
        char *s = slurp(path);
        if (!s || strlen(s) < 2000) {
            printf("FAIL %s missing or short\n", reports[i]);
            bad++;
            free(s);
            continue;
        }
        /* every figure with its image, and the runs, avalanches and seeds of each */
        int figs = 0;
        for (int k = 1; k <= 9; k++) {
            char want[32];
            snprintf(want, sizeof want, "fig%d.png", k);
            figs += strstr(s, want) != NULL;
        }
        const int runs = count(s, "; runs: "), aval = count(s, "avalanches: "),
                  seeds = count(s, "seeds: "), none = count(s, "runs: 0;"),
                  nodraw = count(s, "Not drawn");
        const bool ok =
            figs == 9 && runs == 9 && aval == 9 && seeds == 9 && none == 0 && nodraw == 0;
        printf("%s %s: %d of 9 figures, %d run lines, %d avalanche lines, %d seed lines, %d "
               "empty, %d not drawn\n",
               ok ? "ok  " : "FAIL", reports[i], figs, runs, aval, seeds, none, nodraw);
        bad += !ok;
        free(s);
    }
    printf("%d passed, %d failed\n", bad ? 0 : 1, bad ? 1 : 0);
    return bad ? 1 : 0;
}

int main(int argc, char **argv)
{
    if (argc == 3 && strcmp(argv[1], "--clogging") == 0)
        return check_clogging(argv[2]);
    if (argc != 2) {
        fprintf(stderr, "usage: %s [--clogging] DIR\n", argv[0]);
        return 2;
    }
    int bad = 0;
    for (int i = 1; i <= 8; i++) {
        char name[8];
        snprintf(name, sizeof name, "fig%d", i);
        bad += check_png(argv[1], name);
    }
    char path[1024], msg[512];
    snprintf(path, sizeof path, "%s/table1.csv", argv[1]);
    sf_table *t = NULL;
    if (sf_table_read(path, &t, msg, sizeof msg) != SF_OK) {
        printf("FAIL %s\n", msg);
        bad++;
    } else {
        static const char *const cols[] = {"shape",   "C",       "C_stderr", "k",      "k_stderr",
                                           "C_paper", "k_paper", "C_ratio",  "k_ratio"};
        for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++)
            if (sf_table_find(t, cols[c]) < 0) {
                printf("FAIL table1.csv has no column %s\n", cols[c]);
                bad++;
            }
        if (sf_table_rows(t) != 5) {
            printf("FAIL table1.csv has %d rows, 5 expected\n", sf_table_rows(t));
            bad++;
        } else {
            printf("ok   table1.csv, disks C = %s k = %s\n", sf_table_text_by(t, 0, "C"),
                   sf_table_text_by(t, 0, "k"));
        }
        sf_table_free(t);
    }
    snprintf(path, sizeof path, "%s/table1_apertures.csv", argv[1]);
    t = NULL;
    if (sf_table_read(path, &t, msg, sizeof msg) != SF_OK) {
        printf("FAIL %s\n", msg);
        bad++;
    } else {
        static const char *const cols[] = {
            "shape", "aperture", "runs", "Q_dimless", "Q_dimless_stderr", "Q_paper", "Q_ratio"};
        for (size_t c = 0; c < sizeof cols / sizeof cols[0]; c++)
            if (sf_table_find(t, cols[c]) < 0) {
                printf("FAIL table1_apertures.csv has no column %s\n", cols[c]);
                bad++;
            }
        /* At least one aperture with a rate for disks, which never all clog at these sizes. */
        int disks = 0;
        for (int r = 0; r < sf_table_rows(t); r++)
            disks += strcmp(sf_table_text_by(t, r, "shape"), "disk") == 0 &&
                     sf_table_num_by(t, r, "Q_dimless") > 0;
        if (disks == 0) {
            printf("FAIL table1_apertures.csv has no disk rate\n");
            bad++;
        } else {
            printf("ok   table1_apertures.csv, %d rows\n", sf_table_rows(t));
        }
        sf_table_free(t);
    }
    const char *reports[2] = {"report.html", "report.md"};
    for (int i = 0; i < 2; i++) {
        snprintf(path, sizeof path, "%s/%s", argv[1], reports[i]);
        if (access(path, R_OK) != 0) {
            printf("FAIL %s missing\n", reports[i]);
            bad++;
        }
    }
    printf("%d passed, %d failed\n", bad ? 0 : 1, bad ? 1 : 0);
    return bad ? 1 : 0;
}
