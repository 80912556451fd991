/*
 * siloflow paper: the studies behind Goldberg, Carlevaro and Pugnaloni's Table I and Figures 1
 * to 8, and the drawing of each item from study folders, beside the published values.
 *
 * The study files (the INI files of studies/paper, and a CI-sized variant in
 * studies/paper/quick) are compiled in. Every figure reads the table.csv and run folders of one or more study folders
 * (sf_study_table, study.h) and never runs anything; rows are picked by their content (shape,
 * size matching, friction, aperture), so any study folder holding the right conditions will do.
 * Nothing here prints; errors come back as negative sf_status codes with a message.
 *
 * Units: apertures in units of d; mass flow rates in kg/s, particle flow rates in grains/s;
 * wall times in s.
 */
#ifndef SILOFLOW_PAPER_H
#define SILOFLOW_PAPER_H

#include <stdbool.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* ---- studies -------------------------------------------------------------------------------- */

/** Number of paper studies ("fig1", "fig2", "fig3", "fig7", "fig8"), in the order they run. */
int sf_paper_study_count(void);
/** Name of study i, or NULL. */
const char *sf_paper_study_name(int i);
/** The INI text of a study (full or quick variant), or NULL for an unknown name. */
const char *sf_paper_study_ini(const char *name, bool quick);

/* ---- items ---------------------------------------------------------------------------------- */

/** The paper's items: Figures 1 to 8 carry their figure number, Table I comes last. */
typedef enum sf_paper_item_id {
    SF_PAPER_FIG1 = 1, /**< snapshots of disks, triangles, squares */
    SF_PAPER_FIG2,     /**< mass rate against D, every shape, Beverloo fits */
    SF_PAPER_FIG3,     /**< mass rate against D per shape, one curve per friction */
    SF_PAPER_FIG4,     /**< packing fraction maps */
    SF_PAPER_FIG5,     /**< velocity maps */
    SF_PAPER_FIG6,     /**< kinetic energy maps */
    SF_PAPER_FIG7,     /**< disks and triangles of four sizes */
    SF_PAPER_FIG8,     /**< particle rates by circumradius and by perimeter */
    SF_PAPER_TABLE1    /**< the Beverloo parameters per shape */
} sf_paper_item_id;
#define SF_PAPER_ITEM_COUNT 9

/** The i-th item (0 <= i < SF_PAPER_ITEM_COUNT) in the order they are drawn: Table I first (the
 * figures' fits are its rows), then the figures; 0 when out of range. */
int sf_paper_item_at(int i);

/** "fig1" ... "fig8", "table1"; NULL when out of range. */
const char *sf_paper_item_name(int item);
/** Parses an item name; SF_ERR_INVALID (status.h) for anything else. */
int sf_paper_item_parse(const char *name, int *item);
/** The names of the paper studies an item reads, NULL-terminated. */
const char *const *sf_paper_item_studies(int item);
/** One line describing the item, as the paper's caption does. */
const char *sf_paper_item_caption(int item);

/** Published Beverloo parameters of Table I (NAN for squares, which the paper could not fit). */
typedef struct sf_paper_published {
    const char *shape; /**< "disk", "triangle", ... as in table.csv */
    double C, k;
} sf_paper_published;
/** The five rows of Table I, disks first. */
const sf_paper_published *sf_paper_table1_published(int *count);
/** One sentence saying that the quick variant's Table I is not the paper's (for its report and
 * the command's output). */
const char *sf_paper_quick_note(void);

/** Which files to write. */
typedef struct sf_paper_draw_options {
    bool png; /**< ITEM.png */
    bool pdf; /**< ITEM.pdf */
    bool svg; /**< ITEM.svg */
} sf_paper_draw_options;

sf_paper_draw_options sf_paper_default_draw_options(void); /**< PNG and PDF */

/** What an item was drawn from, for the report. */
/** One curve an item drew: its condition and its look (sf_look of figures.h). */
#define SF_PAPER_MAX_SERIES 48
typedef struct sf_paper_series {
    char shape[16];      /**< grains.shape */
    char rule[16];       /**< grains.size_match */
    double friction;     /**< NAN: coloured by shape and rule (sf_look); else the friction that
                              colours it (the marker still tells the shape) */
    int style, marker, line;
} sf_paper_series;

typedef struct sf_paper_item_info {
    int item;
    char name[16];       /**< "fig2", "table1" (set by the draw functions) */
    int conditions;      /**< table rows (or run groups) used */
    int runs;            /**< runs behind those rows */
    int clogged;         /**< of them, clogged (left out of the means) */
    int seed_count;      /**< distinct seeds among the runs */
    unsigned long long seed_min, seed_max;
    char seeds[160];     /**< a few seeds, as text */
    char engines[64];    /**< engine names found, comma-separated */
    char versions[64];   /**< program versions found, comma-separated */
    double run_wall_time; /**< sum of the runs' wall times, s (NAN when not recorded) */
    int avalanches;      /**< clogging paper: avalanches behind the item (0 otherwise) */
    int censored;        /**< of them, censored (emptied or time_limit) */
    char files[256];     /**< files written, space-separated, relative to the output folder */
    char notes[1024];    /**< what could not be drawn or fitted, and why */
    char caption[1024];  /**< the caption, built from what was drawn (empty: the item's own,
                              sf_paper_item_caption) */
    int series_count;    /**< curves drawn (every panel), up to SF_PAPER_MAX_SERIES kept: */
    sf_paper_series series[SF_PAPER_MAX_SERIES];
} sf_paper_item_info;

/**
 * Draws one item from study folders into out_dir (which must exist): ITEM.png / .pdf / .svg, or
 * for Table I table1.csv. Missing conditions leave gaps that are named in info->notes; an item
 * with nothing at all to draw is SF_ERR_INVALID. info may be NULL.
 */
int sf_paper_draw(int item, const char *const *study_dirs, int dir_count, const char *out_dir,
                  const sf_paper_draw_options *opts, sf_paper_item_info *info, char *msg,
                  size_t msg_len);

/** What the report says about the whole reproduction. */
typedef struct sf_paper_report_meta {
    const char *version;   /**< program version */
    bool quick;            /**< the CI-sized variant */
    int jobs;              /**< worker processes */
    double wall_time;      /**< wall time of the studies and drawing, s (NAN if unknown) */
    const char *command;   /**< the command line that made it, may be NULL */
} sf_paper_report_meta;

/**
 * Writes out_dir/report.md and out_dir/report.html: every item's image (PNG), Table I with the
 * published values and ratios (read back from table1.csv), and per item the runs behind it.
 */
int sf_paper_report(const char *out_dir, const sf_paper_item_info *items, int item_count,
                    const sf_paper_report_meta *meta, char *msg, size_t msg_len);

/* ---- the clogging paper ------------------------------------------------------------------ */

/*
 * Goldberg, Carlevaro and Pugnaloni, "Clogging in two-dimensions: effect of particle shape",
 * J. Stat. Mech. (2018) 113201: avalanche statistics under local and global restarts
 * (protocol.restart) and the blocking arches. Its studies are compiled in as well (from
 * studies/paper-clogging); its items read the runs' summary.json, avalanches.csv and arches/
 * (never table.csv), pooling the avalanches of every run of a condition.
 */

/** Number of clogging-paper studies ("local", "global", "apothem"), in the order they run. */
int sf_clog_study_count(void);
const char *sf_clog_study_name(int i);
/** The INI text of a study (full or quick), or NULL for an unknown name. */
const char *sf_clog_study_ini(const char *name, bool quick);

/** The clogging paper's figures, numbered as their files (fig1 ... fig9). */
#define SF_CLOG_ITEM_COUNT 9
/** "fig1" ... "fig9", NULL when out of range (1 ... SF_CLOG_ITEM_COUNT). */
const char *sf_clog_item_name(int item);
int sf_clog_item_parse(const char *name, int *item);
/** The names of the studies an item reads, NULL-terminated. */
const char *const *sf_clog_item_studies(int item);
const char *sf_clog_item_caption(int item);
/** One sentence saying that the quick variant's numbers are not the paper's. */
const char *sf_clog_quick_note(void);

/** Draws one clogging-paper item from study folders into out_dir, as sf_paper_draw. */
int sf_clog_draw(int item, const char *const *study_dirs, int dir_count, const char *out_dir,
                 const sf_paper_draw_options *opts, sf_paper_item_info *info, char *msg,
                 size_t msg_len);

/** Writes out_dir/report.md and report.html of the clogging paper: every figure, and per
 * figure the runs, avalanches, seeds and wall time behind it. */
int sf_clog_report(const char *out_dir, const sf_paper_item_info *items, int item_count,
                   const sf_paper_report_meta *meta, char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
