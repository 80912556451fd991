/* Private: the paper's items as descriptors, and what every family of items shares (the curves
 * assembled from the merged conditions, Beverloo fits, notes, provenance, output files). */
#ifndef SILOFLOW_PAPER_ITEM_H
#define SILOFLOW_PAPER_ITEM_H

#include <stdbool.h>
#include <stddef.h>

#include "paper/paper_internal.h"
#include "siloflow/beverloo.h"

/* ---- the paper's condition ------------------------------------------------------------------ */

/* The condition every item starts from: same area, mu = 0.5, D = 10 d (fields, snapshots). */
#define PAPER_MATCH "area"
#define PAPER_FRICTION 0.5
#define PAPER_APERTURE 10.0
/* The lowest part of the silo shown by the field maps and the snapshots, units of d. */
#define PAPER_SHOWN_HEIGHT 40.0

/* The five shapes in the paper's order. */
#define PAPER_SHAPE_COUNT 5
extern const char *const paper_shapes[PAPER_SHAPE_COUNT];

/* ---- curves --------------------------------------------------------------------------------- */

#define PAPER_MAX_POINTS 256
#define PAPER_MAX_SERIES 16

typedef enum paper_rate { PAPER_RATE_MASS = 0, PAPER_RATE_PARTICLE = 1 } paper_rate;

/* A curve being assembled: points sorted by aperture, the rows behind them, an optional fit. */
typedef struct paper_curve {
    int n;
    double x[PAPER_MAX_POINTS], y[PAPER_MAX_POINTS], e[PAPER_MAX_POINTS];
    char label[96];
    int style;
    int marker; /* 0: the marker of style; k > 0: that of style k - 1 */
    int line;   /* the fit line's style */
    bool fitted;
    sf_beverloo_result fit;
    double scale;                                      /* kg/s per unit of dimensionless rate */
    double dq[PAPER_MAX_POINTS], de[PAPER_MAX_POINTS]; /* dimensionless rate, its error; NAN */
    int rows, clogged_rows; /* conditions found, and those where every run clogged */
    int runs[PAPER_MAX_POINTS], clogged[PAPER_MAX_POINTS]; /* runs behind each point, clogged */
    bool single[PAPER_MAX_POINTS]; /* the point comes from one unclogged run */
    int clogged_n;                 /* apertures where every run clogged */
    double clogged_x[PAPER_MAX_POINTS];
    int clogged_runs[PAPER_MAX_POINTS]; /* the runs there (all clogged) */
} paper_curve;

/* Rows used by an item (indices into data.rows), for the provenance. */
typedef struct paper_used {
    int n;
    int idx[4096];
} paper_used;

bool paper_near(double a, double b);
bool paper_file_exists(const char *path);

/* Gathers the points of one condition series. A NAN friction accepts any. */
void paper_gather(const paper_data *d, const char *shape, const char *match, double friction,
                  paper_rate rate, paper_curve *c, paper_used *u);
/* Beverloo fit of a mass-rate curve (the analysis layer's, dimensionless); why says what was
 * missing when there is none. */
bool paper_fit_curve(paper_curve *c, char *why, size_t why_len);
/* Notes on a curve that lacks points or a fit, under the name `label`. */
void paper_note_curve(const paper_curve *c, const char *label, const char *why, char *notes,
                      size_t len);

/* ---- looks ------------------------------------------------------------------------------------
 */

/* The look of a shape under a size rule: the figures layer's one table (sf_look), so that a
 * condition looks the same in every figure of every paper. */
sf_look paper_look(const char *shape, const char *match);
/* Notes a series drawn in info->series (friction NAN when the series has its sf_look). */
void paper_record_series(sf_paper_item_info *info, const char *shape, const char *match,
                         double friction, const sf_plot_series *s);
/* The colour of a friction on the ordered ramp (rank: its place among those drawn, for a
 * friction outside the paper's). */
int paper_friction_style(double friction, int rank);

/* ---- provenance and files ------------------------------------------------------------------- */

/* Fills the runs, seeds, engines and wall time of info from the runs given, or (runs NULL)
 * from those matching the rows used. */
void paper_provenance(const paper_data *d, const paper_used *u, const int *runs, int run_count,
                      sf_paper_item_info *info);

typedef int (*paper_page_fn)(const char *path, sf_plot_format fmt, void *user, char *msg,
                             size_t len);
/* Writes OUT/NAME.<ext> for every format asked for, listing each in info->files. */
int paper_write_formats(const char *out_dir, const char *name, const sf_paper_draw_options *o,
                        paper_page_fn fn, void *user, sf_paper_item_info *info, char *msg,
                        size_t len);
void paper_set_msg(char *msg, size_t len, const char *fmt, ...);
/* Pictures side by side (sf_png_montage, sf_pdf_montage) as OUT/NAME.png and .pdf, as asked
 * (no SVG), listing each in info->files (snapshots.c). */
int paper_write_montage(const char *out, const char *name, const char *const *images,
                        const char *const *captions, int n, const sf_montage_def *def,
                        const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                        size_t len);
/* The options an item is drawn with (the defaults for NULL, PNG when none is asked for), and
 * its info before drawing: the item, its name, no wall time (items.c). */
sf_paper_draw_options paper_draw_options_of(const sf_paper_draw_options *opts);
void paper_info_start(sf_paper_item_info *info, int item, const char *name);

/* ---- descriptors ---------------------------------------------------------------------------- */

/* One curve of a panel: NULL shape or match are the panel's. */
typedef struct paper_series_def {
    const char *shape, *match;
    const char *label; /* legend text; NULL: the shape's name */
} paper_series_def;

/* One panel: the condition it holds fixed (NULL: each series says). */
typedef struct paper_panel_def {
    const char *title;
    const char *shape, *match;
} paper_panel_def;

/* A page of rate curves against aperture. */
typedef struct paper_curves_def {
    sf_page page;
    paper_rate rate;
    bool fit;         /* a Beverloo fit per curve */
    bool by_friction; /* one curve per friction the studies ran (else the series below) */
    bool shared_axes; /* the panels share their D and rate ranges */
    bool by_rule;     /* the series compare size rules: coloured by rule (paper_rule_style) */
    int panel_count;
    const paper_panel_def *panels;
    int series_count;
    const paper_series_def *series;
    const char *empty; /* why the item fails when no curve has a point */
} paper_curves_def;

/* A page of field maps of disks and triangles, one or two quantities. */
typedef struct paper_fields_def {
    const char *page_title;
    int kind_count;
    sf_field_kind kinds[2];
    const char *bar[2];
    bool diverging[2];
} paper_fields_def;

/* Snapshots of several shapes side by side. */
typedef struct paper_snapshots_def {
    int shape_count;
    const char *shapes[3];
    int height; /* common height of the pictures, px */
} paper_snapshots_def;

/* What an item of either paper starts with: the public accessors (its name, the name parsed,
 * its studies, its caption) read only this. */
typedef struct paper_item_record {
    int id;
    const char *name;           /* "fig2": the file name and the CLI's word */
    const char *const *studies; /* the paper studies it reads, NULL-terminated */
    const char *caption;
} paper_item_record;

/* A table of `count` items `stride` bytes apart, each starting with its record. */
typedef struct paper_item_table {
    const void *items;
    int count;
    size_t stride;
} paper_item_table;

/* The record of item `id`, or NULL (common.c). */
const paper_item_record *paper_record_find(const paper_item_table *t, int id);
/* Its name (NULL for an unknown id), studies (an empty list) and caption (""). */
const char *paper_record_name(const paper_item_table *t, int id);
const char *const *paper_record_studies(const paper_item_table *t, int id);
const char *paper_record_caption(const paper_item_table *t, int id);
/* The id of the item called name: SF_OK, or SF_ERR_INVALID when none is. */
int paper_record_parse(const paper_item_table *t, const char *name, int *id);

/* The INI text of study `name` among a paper's count embedded study files (paper_studies.h),
 * in its quick or full variant; NULL when there is none. */
struct sf_paper_study_text;
const char *paper_study_text(const struct sf_paper_study_text *texts, int count, const char *name,
                             bool quick);

typedef struct paper_item paper_item;
typedef int (*paper_draw_fn)(const paper_item *it, const paper_data *d, const char *out,
                             const sf_paper_draw_options *o, sf_paper_item_info *info,
                             paper_used *u, char *msg, size_t len);

struct paper_item {
    paper_item_record rec; /* first, so a record found in the table is its item */
    paper_draw_fn draw;
    bool rows_provenance; /* its runs are those of the table rows it used */
    const paper_curves_def *curves;
    const paper_fields_def *fields;
    const paper_snapshots_def *snapshots;
};

/* The families. */
int paper_draw_curves(const paper_item *it, const paper_data *d, const char *out,
                      const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                      char *msg, size_t len);
int paper_draw_fields(const paper_item *it, const paper_data *d, const char *out,
                      const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                      char *msg, size_t len);
int paper_draw_snapshots(const paper_item *it, const paper_data *d, const char *out,
                         const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                         char *msg, size_t len);
int paper_draw_table1(const paper_item *it, const paper_data *d, const char *out,
                      const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                      char *msg, size_t len);

/* The descriptor of an item, or NULL. */
const paper_item *paper_item_find(int id);

#endif
