/*
 * siloflow output files: atomic writing, JSON documents, CSV tables and PNG snapshots.
 *
 * Every file is written to a temporary file in the destination's folder, flushed to disk and
 * renamed over the destination, so a reader (or a killed run) sees either the old file or the
 * complete new one, never a partial file. Functions return SF_OK or a negative sf_status
 * (status.h) with a message naming the file; nothing here prints.
 */
#ifndef SILOFLOW_IO_H
#define SILOFLOW_IO_H

#include <stddef.h>
#include <stdio.h>

#include <cjson/cJSON.h>

#include "siloflow/avalanches.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/* ---- atomic files -------------------------------------------------------------------------- */

typedef struct sf_atomic_file sf_atomic_file;

/** Opens a temporary file beside `path` ("DIR/.NAME.XXXXXX"); write through sf_atomic_stream. */
int sf_atomic_open(const char *path, sf_atomic_file **out, char *msg, size_t msg_len);
/** The stream to write to. */
FILE *sf_atomic_stream(sf_atomic_file *f);
/**
 * Flushes, fsyncs, closes and renames the temporary file to its destination, then fsyncs the
 * folder. Frees f whatever happens; on failure the temporary file is removed and the
 * destination is untouched.
 */
int sf_atomic_commit(sf_atomic_file *f, char *msg, size_t msg_len);
/**
 * The temporary file's name, for a writer that opens its file by name itself (PLplot): it writes
 * the whole file under this name and nothing through sf_atomic_stream, closes it, and then
 * sf_atomic_commit puts it in place (or sf_atomic_abort removes it).
 */
const char *sf_atomic_temp_path(const sf_atomic_file *f);
/** Discards the temporary file; the destination is untouched. Frees f (NULL is fine). */
void sf_atomic_abort(sf_atomic_file *f);
/** Writes len bytes atomically to path. */
int sf_atomic_write(const char *path, const void *data, size_t len, char *msg, size_t msg_len);
/**
 * Removes from `dir` the temporaries ("DIR/.NAME.XXXXXX") that a writer killed between
 * sf_atomic_open and sf_atomic_commit left beside DIR/NAME, for every NAME of the NULL-terminated
 * list `names`. Only a caller that holds the folder (no other writer can be mid-commit there)
 * may call it.
 */
int sf_atomic_clear_leftovers(const char *dir, const char *const *names, char *msg,
                              size_t msg_len);

/**
 * Creates a folder and its missing parents (mode 0777 less the umask); an existing folder is
 * fine, an existing non-folder is SF_ERR_IO.
 */
int sf_make_dirs(const char *path, char *msg, size_t msg_len);

/** Joins folder and name into buf ("DIR/NAME"); SF_ERR_INVALID when it does not fit. */
int sf_path_join(char *buf, size_t len, const char *dir, const char *name);

/* ---- JSON ---------------------------------------------------------------------------------- */

/**
 * Adds a number to a JSON object with the shortest text that reads back to exactly v (cJSON's
 * own printing keeps only 15 digits), or null when v is not finite. Returns the item or NULL.
 */
cJSON *sf_json_add_number(cJSON *object, const char *key, double v);
/** The same number as a free-standing item (to replace or put in an array). */
cJSON *sf_json_number(double v);

/** Writes a JSON document atomically, indented, with a final newline. */
int sf_json_write(const char *path, const cJSON *root, char *msg, size_t msg_len);

/* ---- CSV ----------------------------------------------------------------------------------- */

/**
 * Column names of exits.csv, in order: grain (index), t (s since opening), x (m from the
 * outlet centre), vx, vy (m/s), omega (rad/s), mass (kg).
 */
extern const char *const sf_exits_csv_columns[];
extern const int sf_exits_csv_column_count;

/**
 * Writes exit events as a plain CSV (header line, then one row per event, no comments).
 * Numbers are printed with 17 significant digits, so they read back bit for bit.
 */
int sf_csv_write_exits(const char *path, const sf_exit_event *events, int count, char *msg,
                       size_t msg_len);
/** The same file written as it goes (a long run streams its exits): the header line, then rows
 * of count events, on a stream (of an sf_atomic_open file). */
void sf_csv_write_exits_header(FILE *stream);
void sf_csv_write_exit_rows(FILE *stream, const sf_exit_event *events, int count);

/** Columns of avalanches.csv, in order (docs/outputs.md). */
extern const char *const sf_avalanches_csv_columns[];
extern const int sf_avalanches_csv_column_count;
/** avalanches.csv, atomically: one row per avalanche; arch (may be NULL) gives the measured
 * columns, empty cells where not measured. */
int sf_csv_write_avalanches(const char *path, const sf_avalanche *a, const sf_avalanche_arch *arch,
                            int count, char *msg, size_t msg_len);
/**
 * Reads avalanches.csv back, every column: *a and *arch get malloc'd arrays of *count rows, the
 * arch columns NAN where the cell is empty (the caller frees both; NULL when *count is 0).
 * A file written before the last column (`triggers`) existed is read with one trigger per
 * avalanche. SF_ERR_IO when it cannot be read, SF_ERR_INVALID (with the line in msg) for a
 * header other than sf_avalanches_csv_columns (or it without `triggers`), a row with another number of cells, an index out of order, a
 * size that is not a non-negative integer, an unknown end or a cell that is not a number;
 * nothing is returned then.
 */
int sf_csv_read_avalanches(const char *path, sf_avalanche **a, sf_avalanche_arch **arch,
                           int *count, char *msg, size_t msg_len);

/**
 * Reads back the sizes of avalanches.csv as the analysis layer takes them: *n rows, (*sizes)[i]
 * the size of avalanche i and (*censored)[i] true when it did not end `clogged` (malloc'ed;
 * the caller frees both, NULL when *n is 0). Errors as sf_csv_read_avalanches.
 */
int sf_csv_read_avalanche_sizes(const char *path, double **sizes, bool **censored, int *n,
                                char *msg, size_t msg_len);

/**
 * Writes a numeric table: a header of ncols names, then nrows rows of ncols values taken
 * row-major from `values`. Non-finite values are written as empty fields.
 */
int sf_csv_write_table(const char *path, const char *const *columns, int ncols,
                       const double *values, int nrows, char *msg, size_t msg_len);

/* ---- snapshots ----------------------------------------------------------------------------- */

/** How a snapshot is drawn. Start from sf_default_snapshot_def(). */
typedef struct sf_snapshot_def {
    double px_per_d;   /**< pixels per reference diameter d (8) */
    double speed_max;  /**< speed at the top of the colour scale, m/s; 0 = sqrt(g D d) */
    double y_max;      /**< top of the picture above the base, units of d; 0 = highest grain + 3 */
    const char *title; /**< one line drawn at the top (may be NULL) */
} sf_snapshot_def;

sf_snapshot_def sf_default_snapshot_def(void);

/**
 * Draws the silo as it is now: every grain with its true shape (disk or polygon, at its angle)
 * filled with a colour for its speed, the walls and base, the outlet edges, and a colour bar
 * in m/s; writes a PNG atomically to path.
 */
int sf_snapshot_write_png(const sf_silo *silo, const sf_snapshot_def *def, const char *path,
                          char *msg, size_t msg_len);

/** Colour of a speed fraction s in [0, 1] (clamped) on the snapshot's scale, RGB in [0, 1]. */
void sf_snapshot_colour(double s, double rgb[3]);

/**
 * Writes the grains as they are now, for drawing them again as vectors (docs/outputs.md): a CSV
 * with columns grain, sides, speed, x, y, r. A disk is one row (its centre and radius); a
 * polygon one row per vertex (its world position, r empty), sides = its vertex count. Positions
 * and radii in units of d from the outlet's centre on the base, speeds in m/s. Atomic.
 */
int sf_snapshot_write_grains(const sf_silo *silo, const char *path, char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
