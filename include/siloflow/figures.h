/*
 * siloflow figures: CSV tables read back, curves with error bars and fits, field maps with colour
 * bars, image checks, and the HTML/Markdown report that gathers them.
 *
 * Everything here reads files that the other layers wrote (table.csv, fit CSV, fields.csv,
 * summary.json) and draws with PLplot (its cairo driver: PNG, PDF, SVG) or cairo directly. It
 * never runs a simulation and never prints; errors come back as negative sf_status codes with a
 * message naming the file, row or column at fault.
 *
 * PLplot keeps its streams in library-wide state: every drawing function opens its own stream
 * and closes it before returning, so figures can be drawn one after another in one process,
 * but not from several threads at once.
 *
 * Units: apertures and positions in units of the reference disk diameter d; flow rates as the
 * tables give them (kg/s, grains/s); image sizes in pixels (PNG) with vector formats scaled to
 * the same aspect.
 */
#ifndef SILOFLOW_FIGURES_H
#define SILOFLOW_FIGURES_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/analysis.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ------------------------------------------------------------------------------------------ */
/* CSV tables                                                                                   */

/** A CSV file with a header line, every cell kept as text. */
typedef struct sf_table sf_table;

/**
 * Reads a CSV file whose first line names the columns. Cells may be quoted ("a,b" and "" for a
 * quote). Rows with a different number of cells than the header are an error naming the line.
 */
int sf_table_read(const char *path, sf_table **out, char *msg, size_t msg_len);
/** An empty table with the given columns (to fill with sf_table_add_row). */
int sf_table_create(int ncols, const char *const *names, sf_table **out);
void sf_table_free(sf_table *t);

int sf_table_rows(const sf_table *t);
int sf_table_cols(const sf_table *t);
const char *sf_table_col_name(const sf_table *t, int col);
/** Index of the column with this name, or -1. */
int sf_table_find(const sf_table *t, const char *name);
/** The text of a cell ("" when row or col is out of range). */
const char *sf_table_cell(const sf_table *t, int row, int col);
/** The number in a cell; NaN when empty, not a number, or out of range. */
double sf_table_num(const sf_table *t, int row, int col);
/** Cell by column name; NaN when the column is missing. */
double sf_table_num_by(const sf_table *t, int row, const char *name);
const char *sf_table_text_by(const sf_table *t, int row, const char *name);

/** Appends one row of ncols cells (NULL cells are stored as ""). */
int sf_table_add_row(sf_table *t, const char *const *cells);
/**
 * Appends every row of src to dst, matching columns by name; columns of src that dst lacks are
 * dropped, and cells of dst columns that src lacks are left empty.
 */
int sf_table_append(sf_table *dst, const sf_table *src);
/** Writes the table atomically (temporary file then rename); quotes cells that need it. */
int sf_table_write(const sf_table *t, const char *path, char *msg, size_t msg_len);

/* ------------------------------------------------------------------------------------------ */
/* Curves                                                                                       */

typedef enum sf_plot_format {
    SF_PLOT_PNG = 0, /**< pngcairo */
    SF_PLOT_PDF = 1, /**< pdfcairo */
    SF_PLOT_SVG = 2  /**< svg */
} sf_plot_format;

/** File extension of a format without the dot ("png", "pdf", "svg"). */
const char *sf_plot_format_ext(sf_plot_format f);
/** Parses "png", "pdf" or "svg". */
int sf_plot_format_parse(const char *name, sf_plot_format *out);

/**
 * One curve: markers at (x, y) with optional symmetric error bars, optionally joined, and an
 * optional fit line y = scale * (x - shift)^exponent for x > shift, drawn over [fit_x0, fit_x1].
 */
typedef struct sf_plot_series {
    const char *label;    /**< legend text (UTF-8), NULL for no legend entry */
    int n;                /**< number of points (may be 0 when only the fit is drawn) */
    const double *x;
    const double *y;
    const double *yerr;   /**< NULL for no error bars; NaN entries are skipped */
    int style;            /**< picks colour and marker; the same index gives the same look:
                               0-7 the Okabe-Ito colours (black, vermillion, blue, green, pink,
                               orange, sky blue, grey) with the markers ● ▲ ■ ⬟ ⬢ ◆ ▼ ★; from
                               SF_PLOT_RAMP on, SF_PLOT_RAMP_COUNT colours of an ordered ramp
                               (dark to light) for an ordered quantity */
    bool join;            /**< draw a dashed line through the points */
    bool has_fit;
    double fit_scale, fit_shift, fit_exponent;
    double fit_x0, fit_x1;
    int marker;           /**< 0: the marker of `style`; k > 0: the marker of style k - 1 (so
                               curves can share a marker and differ by colour) */
    const bool *open;     /**< per point, may be NULL: drawn as the open (hollow) marker, e.g. a
                               point from a single run, which has no error bar; over every
                               curve, so no filled marker hides it */
    int clogged_n;        /**< x values where the condition has no y (every run clogged): */
    const double *clogged_x; /**< drawn as crosses (×) in the series' colour standing on the x
                                  axis, side by side when several series share an x (closer and
                                  smaller where neighbouring groups would meet); never left
                                  out, never mistaken for an open marker */
    int line;             /**< PLplot line style of the fit line (1-8); 0: solid */
} sf_plot_series;

/** The first style of the ordered colour ramp, and how many colours it has. */
#define SF_PLOT_RAMP 8
#define SF_PLOT_RAMP_COUNT 5

/** Values of sf_plot_series.marker: the markers ● ▲ ■ ⬟ ⬢ ◆ ▼ ★. */
enum {
    SF_MARKER_DISK = 1,
    SF_MARKER_TRIANGLE = 2,
    SF_MARKER_SQUARE = 3,
    SF_MARKER_PENTAGON = 4,
    SF_MARKER_HEXAGON = 5,
    SF_MARKER_DIAMOND = 6,
    SF_MARKER_DOWN = 7,
    SF_MARKER_STAR = 8
};

/**
 * The look of a grain shape under a size rule, one for every figure: the same (shape, rule)
 * always gets the same colour, marker and fit line, and two different ones never share all
 * three. The marker tells the shape (● disks, ▲ triangles, ■ squares, ⬟ pentagons, ⬢ hexagons,
 * ◆ heptagons, ★ octagons, ▼ polygons of grains.sides sides). The same area (the paper's rule)
 * gives each shape its own Okabe-Ito colour and a solid fit line; each other rule moves every
 * polygon to another colour and dash pattern, so that a figure of one rule tells the shapes
 * apart by colour and a figure comparing the rules of one shape tells the rules apart by colour
 * and line. Disks look the same under every rule (every rule gives the disk itself).
 */
typedef struct sf_look {
    int style;           /**< sf_plot_series.style (its colour) */
    int marker;          /**< sf_plot_series.marker (SF_MARKER_*) */
    int line;            /**< sf_plot_series.line (the fit line) */
    const char *shape_label; /**< "triangles" (static text) */
    const char *rule_label;  /**< "same circumradius", "side = d"; "" for disks (static) */
    char label[56];      /**< "triangles, same circumradius"; "disks" */
} sf_look;

/** The look of shape (sf_grain_shape) under rule (sf_size_match); grey ▼ outside the table. */
sf_look sf_look_of(int shape, int rule);
/**
 * The look by names ("triangle", "circumradius"; a NULL or empty rule is the same area). Unknown
 * names are SF_ERR_INVALID, with the look outside the table in *out.
 */
int sf_look_find(const char *shape, const char *rule, sf_look *out);
/** Sets the style, marker and line of a series. */
void sf_look_apply(const sf_look *l, sf_plot_series *s);
/** Same colour, marker and line. */
bool sf_look_same(const sf_look *a, const sf_look *b);

/** One panel of curves. Axis limits that are NaN are chosen from the data. */
typedef struct sf_plot_panel {
    const char *title;   /**< above the panel, may be NULL */
    const char *xlabel;  /**< quantity and unit, e.g. "D/d" */
    const char *ylabel;  /**< e.g. "Q (kg/s)" */
    int series_count;
    const sf_plot_series *series;
    double xmin, xmax, ymin, ymax;
    bool legend;         /**< legend in the upper left corner (upper right with ylog) */
    const char *note;    /**< small text in the lower right corner, above the clogged marks
                              (centred in an empty panel), may be NULL; '\n' separates lines */
    const char *clogged_legend; /**< legend text of the clogged marks (a grey cross), shown
                                     when a series has any; NULL for none */
    const char *open_legend;    /**< legend text of the open markers of points (a grey open
                                     circle), likewise */
    bool ylog;           /**< logarithmic y axis (e.g. a size distribution n_s, whose exponential
                              tail is then straight): points with y <= 0 are not drawn, the automatic
                              range holds the points and the tops of their error bars, bars that
                              reach below it run to the bottom; ymin and ymax stay in data units;
                              the legend goes to the upper right */
} sf_plot_panel;

/** Page of a figure: size in pixels (PNG) and a panel grid filled row by row. */
typedef struct sf_page {
    sf_plot_format format;
    int width, height;  /**< pixels, >= 100 */
    int cols, rows;     /**< panel grid, >= 1 */
    const char *title;  /**< page title, may be NULL */
    double text_scale;  /**< character size relative to the default; 0 = 1 */
} sf_page;

/** Draws a page of curve panels (panel_count <= cols * rows) into path. */
int sf_plot_curves(const char *path, const sf_page *page, const sf_plot_panel *panels,
                   int panel_count, char *msg, size_t msg_len);

/** One size distribution of a panel of sf_plot_size_distributions. */
typedef struct sf_size_curve {
    const char *label;        /**< legend text, NULL for none */
    int style;                /**< as sf_plot_series.style (one look per shape) */
    const sf_size_bin *bins;  /**< from sf_size_distribution (analysis.h) */
    int bin_count;
    int marker;               /**< as sf_plot_series.marker (0: that of style) */
} sf_size_curve;

/**
 * Size distributions n_s on a semi-log panel (log n_s against s, so an exponential tail is a
 * straight line): each curve's bins at their centres with their binomial error bars, joined;
 * empty bins (n_s = 0, no logarithm) and bins holding no integer are left out. The panel's
 * series, ylog and labels ("s (grains)", "n_s" unless given) are filled from the curves; the
 * rest of *panel (title, limits, legend, note) is used as given.
 */
int sf_plot_size_distributions(const char *path, const sf_page *page, const sf_plot_panel *panel,
                               const sf_size_curve *curves, int curve_count, char *msg,
                               size_t msg_len);

/** One size distribution as a curve of a ylog panel (for pages that mix it with other panels):
 * the bins sf_plot_size_distributions draws (centres, n_s, binomial errors; empty bins left
 * out) into x, y, e (room for c->bin_count each), label, style and join set. */
void sf_size_series(const sf_size_curve *c, double *x, double *y, double *e,
                    sf_plot_series *out);

/** One box of a box plot: a sample drawn as Tukey's box (sf_box_summary_of, analysis.h). */
typedef struct sf_box {
    const char *label;    /**< under the box (UTF-8), may be NULL */
    int style;            /**< its colour, as sf_plot_series.style */
    const double *values; /**< the sample; non-finite entries are skipped */
    int n;
} sf_box;

/** A panel of boxes side by side; limits that are NaN are chosen from the data. */
typedef struct sf_box_panel {
    const char *title;  /**< above the panel, may be NULL */
    const char *ylabel; /**< the quantity and its unit */
    int box_count;
    const sf_box *boxes;
    double ymin, ymax;
    const char *note;   /**< small text in the upper right corner, may be NULL */
} sf_box_panel;

/**
 * Draws a page of box plots (panel_count <= cols * rows): per box the quartiles as a box, the
 * median as a thick line, whiskers to the furthest values within 1.5 IQR, the values beyond as
 * open circles, the mean as a diamond, and under it its label and its number of values ("no
 * data" for an empty sample).
 */
int sf_plot_boxes(const char *path, const sf_page *page, const sf_box_panel *panels,
                  int panel_count, char *msg, size_t msg_len);

/* ------------------------------------------------------------------------------------------ */
/* Fields                                                                                       */

/**
 * A regular grid of cell values, as read from fields.csv: nx * ny values, row-major from the
 * bottom row (value of cell (i, j) at values[j * nx + i]), cell centres at
 * (x0 + i * cell, y0 + j * cell) in units of d. Cells without data hold NaN.
 */
typedef struct sf_field_grid {
    int nx, ny;
    double x0, y0, cell;
    double *values;
} sf_field_grid;

/** The columns of fields.csv, in file order after x and y. */
typedef enum sf_field_kind {
    SF_FIELD_PHI = 0, /**< packing fraction */
    SF_FIELD_VX = 1,  /**< m/s */
    SF_FIELD_VY = 2,  /**< m/s */
    SF_FIELD_KT = 3,  /**< J */
    SF_FIELD_KR = 4,  /**< J */
    SF_FIELD_COUNT = 5
} sf_field_kind;

/** Column name in fields.csv ("phi", "vx", ...). */
const char *sf_field_name(sf_field_kind k);

/**
 * Averages one field over several fields.csv files of the same grid: phi by plain mean over the
 * files (each already a time average over the whole grid), the per-grain quantities weighted by
 * each file's `samples` column. A cell without samples in every file is NaN (phi keeps its
 * value). Files whose grids differ are an error.
 */
int sf_field_average(const char *const *paths, int path_count, sf_field_kind kind,
                     sf_field_grid *out, char *msg, size_t msg_len);
void sf_field_grid_free(sf_field_grid *g);

/** A field panel: the silo walls are drawn from width and aperture (units of d). */
typedef struct sf_field_panel {
    const char *title;
    const char *bar_label;   /**< colour bar quantity and unit, e.g. "vy (m/s)" */
    const sf_field_grid *grid;
    double vmin, vmax;       /**< colour range; NaN = from the data (shared if the caller wants).
                                  It is widened to round values, the colour bar's ticks on them */
    bool diverging;          /**< blue-white-red about zero (velocities), else a sequential map;
                                  a range on one side of zero takes that half (white at zero) */
    double silo_width;       /**< inner width, units of d; <= 0 draws no walls */
    double aperture;         /**< outlet width, units of d */
    double ymin, ymax;       /**< shown height range, units of d (NaN = whole grid) */
} sf_field_panel;

/** Draws a page of field maps with equal aspect and a colour bar beside each. */
int sf_plot_fields(const char *path, const sf_page *page, const sf_field_panel *panels,
                   int panel_count, char *msg, size_t msg_len);

/** Colour range [lo, hi] covering the finite values of several grids; 0, 1 when none. */
void sf_field_range(const sf_field_grid *const *grids, int count, bool symmetric, double *lo,
                    double *hi);

/* ------------------------------------------------------------------------------------------ */
/* Images                                                                                       */

/** What a PNG holds, for checks: size and how many distinct colours its pixels have. */
typedef struct sf_png_info {
    int width, height;
    long distinct_colors; /**< counted up to 4096 */
    double nonwhite_fraction; /**< share of pixels that are not near white */
} sf_png_info;

/** Reads a PNG file (signature checked) and describes it. */
int sf_png_inspect(const char *path, sf_png_info *out, char *msg, size_t msg_len);

/** How a montage is laid out. */
typedef struct sf_montage_def {
    int max_height;         /**< common height of the images after scaling, pixels (>= 50) */
    const int *keep_bottom; /**< per image: keep only the lowest rows (0 = all); may be NULL */
    const int *keep_left;   /**< per image: keep only the leftmost columns (0 = all); may be NULL */
    double bar_max;         /**< > 0: a colour bar of the snapshot speed scale (io.h) from 0 to
                                 this, m/s, beside the images */
    const char *bar_label;  /**< under the colour bar, e.g. "speed (m/s)" */
} sf_montage_def;

/**
 * Places PNG images side by side in one PNG, each under its caption (cairo), cropped as def
 * says and scaled to a common height. Missing images are an error naming the file.
 */
int sf_png_montage(const char *path, const char *const *images, const char *const *captions,
                   int count, const sf_montage_def *def, char *msg, size_t msg_len);
/** The same montage as a one-page PDF (vector captions, embedded images). */
int sf_pdf_montage(const char *path, const char *const *images, const char *const *captions,
                   int count, const sf_montage_def *def, char *msg, size_t msg_len);

/* ------------------------------------------------------------------------------------------ */
/* Grains as vectors                                                                            */

/** One silo of a grain figure: the grains of a snapshot_mid.csv (io.h) and the walls. */
typedef struct sf_grains_panel {
    const char *grains_csv; /**< sf_snapshot_write_grains' file */
    const char *caption;    /**< above the panel, may be NULL */
    double silo_width;      /**< inner width, units of d */
    double aperture;        /**< outlet width, units of d */
    double y_min, y_max;    /**< height range shown, units of d (y_min < 0: below the base);
                                 y_max comes down to 2 d above the highest grain of the page */
} sf_grains_panel;

/** The page: panels side by side under their captions, one speed colour bar (ticks at round
 * values), a length scale under the first panel. */
typedef struct sf_grains_page {
    sf_plot_format format; /**< SF_PLOT_PNG (raster) or SF_PLOT_PDF (vector) */
    double px_per_d;       /**< PNG resolution, pixels per d (1..100) */
    double speed_max;      /**< top of the colour scale, m/s */
    const char *bar_label; /**< above the colour bar, e.g. "speed (m/s)" */
    double scale_length;   /**< length of the scale bar, units of d (0: none) */
} sf_grains_page;

/** Draws the grains of every panel as filled outlines into path (PNG or PDF). */
int sf_plot_grains(const char *path, const sf_grains_page *page, const sf_grains_panel *panels,
                   int count, char *msg, size_t msg_len);

/* ------------------------------------------------------------------------------------------ */
/* Movies                                                                                       */

/** A movie being made: PNG frames of the silo (the snapshot renderer of io.h) in a folder,
 * encoded at the end by the ffmpeg program. */
typedef struct sf_movie sf_movie;

/**
 * SF_OK when the ffmpeg program is on the PATH; else SF_ERR_UNSUPPORTED with a message saying
 * how to install it.
 */
int sf_movie_check_encoder(char *msg, size_t msg_len);

/**
 * Starts a movie whose frames go to frames_dir (created; emptied of earlier frames). Frames are
 * px_per_d pixels per d and show the silo up to y_max (units of d) with the snapshot colour
 * scale topped at speed_max (m/s, 0 = sqrt(g D d)).
 */
int sf_movie_open(const char *frames_dir, double px_per_d, double y_max, double speed_max,
                  sf_movie **out, char *msg, size_t msg_len);
/** Draws the silo as it is now as the next frame, titled with `title` (may be NULL). */
int sf_movie_add_frame(sf_movie *m, const sf_silo *silo, const char *title, char *msg,
                       size_t msg_len);
/** Frames drawn so far. */
int sf_movie_frames(const sf_movie *m);
/**
 * Encodes the frames at fps frames per second into path (H.264 in MP4, written atomically),
 * with ffmpeg's messages in frames_dir/ffmpeg.log; then removes the frames. At least one frame
 * is needed.
 */
int sf_movie_encode(sf_movie *m, const char *path, double fps, char *msg, size_t msg_len);
/** Frees the movie and removes whatever frames are left. NULL is fine. */
void sf_movie_close(sf_movie *m);

#ifdef __cplusplus
}
#endif

#endif
