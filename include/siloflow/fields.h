/*
 * siloflow fields: time-averaged coarse-grained fields on a grid of square cells over the silo.
 *
 * Per cell, over all samples taken:
 *   phi  packing fraction: the exact area of every grain inside the cell (polygons clipped
 *        against the cell, disks by the closed form of overlap.h), summed over grains and
 *        averaged over samples, divided by the part of the cell inside the grid's domain;
 *   vx, vy, kt = m v^2 / 2, kr = I w^2 / 2: averaged over every (grain, sample) pair whose
 *        grain centre lies in the cell, with the number of such pairs kept alongside.
 * So a grain straddling cells shares its area between them exactly, while its velocity and
 * energies go to the cell of its centre. A cell no grain ever touched has phi exactly 0.
 *
 * The accumulator is a read-only observer: it reads body views (engine.h) and keeps its own
 * sums. Grains are the dynamic bodies; static bodies and bodies whose user_data is UINT64_MAX
 * (the silo's walls) are skipped. Summation follows the engine's dense body order, so the same
 * run gives bit-identical fields.
 *
 * Units: the grid is defined in m; reported cell centres are in units of d (the reference disk
 * diameter given at creation); velocities m/s, energies J.
 */
#ifndef SILOFLOW_FIELDS_H
#define SILOFLOW_FIELDS_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/engine.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Defaults of sf_fields_def (also the configuration's defaults). */
#define SF_FIELDS_DEFAULT_CELL 1.0
#define SF_FIELDS_DEFAULT_EVERY 10

/** Sampling choices. Start from sf_default_fields_def(). */
typedef struct sf_fields_def {
    double cell; /**< side of the square cells, units of d, > 0 (SF_FIELDS_DEFAULT_CELL: 1,
                      as in the paper) */
    int every;   /**< sf_fields_observe() samples one step in this many, >= 1
                      (SF_FIELDS_DEFAULT_EVERY: 10) */
} sf_fields_def;

sf_fields_def sf_default_fields_def(void);

/** The grid: nx columns by ny rows of side `cell`, lower-left corner (x0, y0), all in m. Cells
 * of the last column and row may stick out of the domain [x0, x1] x [y0, y1]; only their part
 * inside it counts as their area. */
typedef struct sf_fields_grid {
    double x0, y0, x1, y1; /**< domain, m */
    double cell;           /**< m */
    int nx, ny;
    double d;              /**< reference length for reported positions, m */
} sf_fields_grid;

/** One cell's averages. */
typedef struct sf_field_cell {
    double x, y;   /**< centre of the (unclipped) cell, units of d */
    double phi;    /**< packing fraction, 0..1 (up to rounding and engine overlaps) */
    double vx, vy; /**< mean velocity of the grains centred here, m/s; NaN when count == 0 */
    double kt;     /**< mean translational kinetic energy per grain, J; NaN when count == 0 */
    double kr;     /**< mean rotational kinetic energy per grain, J; NaN when count == 0 */
    long count;    /**< (grain, sample) pairs behind vx, vy, kt, kr */
} sf_field_cell;

typedef struct sf_fields sf_fields;

/**
 * A grid over the domain [x0, x1] x [y0, y1] (m) with cells of def->cell * d. Fails with
 * SF_ERR_INVALID (message names "fields.cell" or "fields.every") on bad values, or more than
 * 2^24 cells.
 */
int sf_fields_create(const sf_fields_def *def, double d, double x0, double x1, double y0,
                     double y1, sf_fields **out, char *msg, size_t msg_len);

/**
 * A grid over the inside of a silo: x from -width d/2 to width d/2, y from the base (0) to
 * height d.
 */
int sf_fields_create_for_silo(const sf_fields_def *def, const sf_silo_def *silo,
                              sf_fields **out, char *msg, size_t msg_len);

void sf_fields_destroy(sf_fields *f);

/** The grid (valid while f lives). */
const sf_fields_grid *sf_fields_get_grid(const sf_fields *f);

/**
 * Called once per step: samples the world on the first call and then every def.every calls.
 * Returns 1 when it sampled, 0 when it did not, or a negative sf_status.
 */
int sf_fields_observe(sf_fields *f, const sf_world *world);

/** Takes one sample of every grain of the world now. SF_ERR_NONFINITE leaves the sums as
 * they were. */
int sf_fields_sample(sf_fields *f, const sf_world *world);

/** Takes one sample from n body views (static ones and walls skipped as above). */
int sf_fields_sample_bodies(sf_fields *f, const sf_body_view *bodies, int n);

/** Number of samples taken. */
long sf_fields_samples(const sf_fields *f);

/** The averages of cell (i, j), column i from the left, row j from the bottom. */
int sf_fields_cell(const sf_fields *f, int i, int j, sf_field_cell *out);

/**
 * Grain area inside cell (i, j) summed over all samples, m^2 (the numerator of phi). Over all
 * cells this adds up to the sampled grain area that lies inside the domain.
 */
double sf_fields_area_sum(const sf_fields *f, int i, int j);

/**
 * Area inside the grid's domain of any disk or convex polygon body (world frame), spread over
 * the cells: adds to sums[j * nx + i] the area in cell (i, j). The kernel behind the samples,
 * public for checks. Returns SF_OK or SF_ERR_INVALID (shape not a disk or polygon).
 */
int sf_fields_spread_area(const sf_fields *f, const sf_body_view *body, double *sums);

/**
 * World-frame vertices of a polygon or box view: position + R(angle) * local vertex. Writes
 * up to SF_MAX_POLYGON_VERTICES vertices and returns their count (0 for disks, segments).
 */
int sf_body_world_vertices(const sf_body_view *body, sf_vec2 *out);

#ifdef __cplusplus
}
#endif

#endif
