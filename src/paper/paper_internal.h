/* Private: the rows and runs the paper's items are drawn from. */
#ifndef SILOFLOW_PAPER_INTERNAL_H
#define SILOFLOW_PAPER_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/figures.h"
#include "siloflow/paper.h"

/* One condition of the merged tables. Rates are NAN when every run clogged. */
typedef struct paper_row {
    char shape[32];
    char size_match[32];
    double friction;
    double aperture;     /* units of d */
    int runs, clogged;
    double mass_rate, mass_rate_stderr;         /* kg/s */
    double rate_dimless, rate_dimless_stderr;   /* Q / (rho sqrt(g) d^(3/2)) */
    double particle_rate, particle_rate_stderr; /* grains/s */
    double rate_scale;   /* rho sqrt(g) d^(3/2), kg/s: mass_rate / mass_rate_dimensionless */
} paper_row;

/* One run folder. */
typedef struct paper_run {
    char dir[1024];      /* DIR/runs/NAME */
    char shape[32];
    char size_match[32];
    double friction, aperture;
    unsigned long long seed;
    char engine[16];
    char version[32];
    bool complete, clogged;
    double wall_time;    /* s, NAN when not recorded */
    double removal_depth, snapshot_scale; /* d, px/d */
    double width;        /* silo width, d */
    double speed_max;    /* top of the snapshots' colour scale, m/s */
    double d;            /* reference diameter, m */
    char restart[8];     /* protocol.restart: "none", "local", "global" */
    int avalanches;      /* recorded (summary.json avalanches.count; 0 without a restart) */
    int censored;        /* of them, emptied or time_limit */
} paper_run;

typedef struct paper_data {
    paper_row *rows;
    int row_count;
    paper_run *runs;
    int run_count;
} paper_data;

/* Reads DIR/table.csv and DIR/runs/<*>/ of every folder (missing tables are skipped; a folder
 * with neither is an error). Rows of the same condition from several folders are kept once. */
int paper_data_load(const char *const *dirs, int dir_count, paper_data *out, char *msg,
                    size_t msg_len);
void paper_data_free(paper_data *d);

/* Condition test: a disk matches any size_match (every rule gives the same grain). */
bool paper_same_match(const char *shape, const char *row_match, const char *want_match);
bool paper_run_matches(const paper_run *run, const paper_row *row);

/* Shape display names ("disks", "triangles", ... from the looks table of figures.h; other names
 * as given). */
const char *paper_shape_label(const char *shape);

/* Appends text to a bounded buffer (space- or comma-separated lists, notes). */
void paper_append(char *buf, size_t len, const char *fmt, ...);

#endif
