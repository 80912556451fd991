/* Private: the clogging paper's items as descriptors, the avalanches of a condition pooled over
 * its runs, and the families that draw them (clog_figures.c, clog_snapshots.c). */
#ifndef SILOFLOW_PAPER_CLOG_H
#define SILOFLOW_PAPER_CLOG_H

#include <stdbool.h>
#include <stddef.h>

#include "paper/item.h"

/* The apertures the paper shows its size distributions and its arch boxes at, units of d: the
 * nearest aperture with runs is drawn (said in the panel titles). */
#define CLOG_NS_APERTURE 4.0
#define CLOG_BOX_APERTURE 4.5
/* Most apertures one series is drawn at. */
#define CLOG_MAX_APERTURES 64

/* ---- the avalanches of one condition -------------------------------------------------------- */

/* Every avalanche of the complete runs of one condition (shape, size rule, restart, aperture),
 * in run-name order. ycm in units of d; NAN where the arch was not measured. */
typedef struct clog_pool {
    int run_count;
    int *runs; /* indices into paper_data.runs */
    int n, censored;
    double *size;
    bool *cens;
    double *arch, *aspect, *ycm, *side;
} clog_pool;

/* Gathers a condition; a run whose avalanches.csv cannot be read is named in notes and left
 * out. SF_ERR_NOMEM or SF_OK (an empty pool when nothing matches). */
int clog_pool_gather(const paper_data *d, const char *shape, const char *match, const char *restart,
                     double aperture, clog_pool *p, char *notes, size_t notes_len);
void clog_pool_free(clog_pool *p);

/* The apertures of the condition's complete runs, increasing; returns how many (<= max). */
int clog_apertures(const paper_data *d, const char *shape, const char *match, const char *restart,
                   double *out, int max);
/* The aperture nearest to want among the condition's (the smaller on a tie); NAN when none. */
double clog_nearest_aperture(const paper_data *d, const char *shape, const char *match,
                             const char *restart, double want);

/* The runs and avalanches an item used, for its provenance. */
typedef struct clog_used {
    int conditions;
    int n, cap;
    int *runs;
    int avalanches, censored;
} clog_used;

/* Adds a pool's runs (each once) and avalanches. SF_ERR_NOMEM or SF_OK. */
int clog_use(clog_used *u, const clog_pool *p);
/* Fills info's runs, seeds, engines, wall time, avalanches. */
void clog_provenance(const paper_data *d, const clog_used *u, sf_paper_item_info *info);
void clog_used_free(clog_used *u);

/* ---- descriptors ---------------------------------------------------------------------------- */

typedef enum clog_quantity {
    CLOG_NS,        /* n_s at CLOG_NS_APERTURE, semi-log */
    CLOG_LN_MEAN,   /* ln(<s> + 1) against (D/d)^2 */
    CLOG_J50,       /* J_50 against D */
    CLOG_SIDE,      /* side-to-side contact fraction against D */
    CLOG_ARCH_SIZE, /* mean arch size against D */
    CLOG_ASPECT,    /* box plot of the arch aspect ratio at CLOG_BOX_APERTURE */
    CLOG_YCM        /* box plot of the arch's centre-of-mass height at CLOG_BOX_APERTURE */
} clog_quantity;

/* One series of every panel of a figure: NULL label is the shape's name. */
typedef struct clog_series_def {
    const char *shape, *match, *label;
} clog_series_def;

typedef struct clog_panel_def {
    const char *title; /* "(a) local restarts": the aperture is added where one is chosen */
    clog_quantity q;
    const char *restart;
} clog_panel_def;

/* A page of panels, every panel with the same series. Box panels and curve panels are not
 * mixed on one page. */
typedef struct clog_figure_def {
    sf_page page;
    int panel_count;
    const clog_panel_def *panels;
    int series_count;
    const clog_series_def *series; /* each in its look (paper_look: shape and size rule) */
} clog_figure_def;

typedef struct clog_item clog_item;
typedef int (*clog_draw_fn)(const clog_item *it, const paper_data *d, const char *out,
                            const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                            size_t len);

struct clog_item {
    paper_item_record rec; /* id 1 ... SF_CLOG_ITEM_COUNT; first, as in paper_item */
    clog_draw_fn draw;
    const clog_figure_def *fig; /* the series of fig1 (snapshots) too */
};

/* The families. */
int clog_draw_figure(const clog_item *it, const paper_data *d, const char *out,
                     const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                     size_t len);
int clog_draw_snapshots(const clog_item *it, const paper_data *d, const char *out,
                        const sf_paper_draw_options *o, sf_paper_item_info *info, char *msg,
                        size_t len);

/* Display name of a series ("disks", "triangles (same apothem)" as the descriptor says). */
const char *clog_series_label(const clog_series_def *s);

#endif
