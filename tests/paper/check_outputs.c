/* Checks what `siloflow paper` leaves in DIR: every figure a valid, non-trivial PNG with its PDF,
 * table1.csv readable with its columns and five shapes, the report. Prints one line per file. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "siloflow/status.h"
#include "siloflow/figures.h"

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

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s DIR\n", argv[0]);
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
        static const char *const cols[] = {"shape", "aperture", "runs", "Q_dimless",
                                           "Q_dimless_stderr", "Q_paper", "Q_ratio"};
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
