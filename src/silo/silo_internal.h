/* Constants and helpers shared by the silo model's files. */
#ifndef SILOFLOW_SILO_INTERNAL_H
#define SILOFLOW_SILO_INTERNAL_H

#include <stdint.h>

#include "siloflow/silo.h"

/* Thickness of the base and gate boxes and of the side walls, d. Thick enough that no grain can
 * cross them in one step (a grain falling from the top of a 200 d column moves < 0.5 d/step). */
#define SF_SILO_BASE_THICKNESS 1.0
#define SF_SILO_WALL_THICKNESS 2.0
/* How far the walls rise above the column, d. */
#define SF_SILO_WALL_MARGIN 2.0
/* Highest covered fraction accepted for random placement (see sf_silo_def_check). */
#define SF_SILO_MAX_FILL 0.55
#define SF_SILO_MAX_GRAINS 10000000
/* Attempts per grain before placement gives up. */
#define SF_SILO_PLACE_ATTEMPTS 100000
#define SF_SILO_DEFAULT_SETTLE_KE 1e-3
/* Reinjection band (docs/model.md): it starts this far above the free surface, d, is this high
 * at first, d, and rises by its height when a grain finds no room after the attempts. */
#define SF_SILO_REINJECT_GAP 1.0
#define SF_SILO_REINJECT_BAND 4.0
#define SF_SILO_REINJECT_ATTEMPTS 2000
#define SF_SILO_REINJECT_RAISES 20
/* Least covered fraction of a 1 d layer that counts as part of the column (the free surface). */
#define SF_SILO_SURFACE_FRACTION 0.4

double sf_gravity_magnitude(const sf_silo_def *def);

/* Deterministic PRNG (xoshiro256** seeded through splitmix64): no global state. */
typedef struct sf_rng {
    uint64_t s[4];
} sf_rng;

void sf_rng_seed(sf_rng *r, uint64_t seed);
uint64_t sf_rng_next(sf_rng *r);
/* Uniform in [0, 1) with 53 random bits. */
double sf_rng_uniform(sf_rng *r);

/* Exact overlap tests for placement. Polygons are given in world coordinates, counter-clockwise.
 * They return true when the shapes are closer than `gap` (overlap when gap == 0). */
bool sf_disks_closer(sf_vec2 a, double ra, sf_vec2 b, double rb, double gap);
bool sf_polygons_closer(const sf_vec2 *a, int na, const sf_vec2 *b, int nb, double gap);
bool sf_disk_polygon_closer(sf_vec2 c, double r, const sf_vec2 *p, int n, double gap);

/* ---- the grain's shape (grain.c) ---- */

/* True when the segment a-b meets the grain at (c, angle) (exact shape test). */
bool sf_grain_segment_meets(const sf_grain_geometry *g, sf_vec2 c, double angle, sf_vec2 a,
                            sf_vec2 b);

/* Skin the engine puts around the grain (0 for disks; Box2D rounds polygons by 0.01 m). */
double sf_grain_skin(const sf_grain_geometry *g, const sf_silo_def *def);
/* Fills the shape fields of an engine body (type, radius, vertices); local holds
 * SF_MAX_POLYGON_VERTICES points and must outlive b. */
void sf_grain_body_shape(const sf_grain_geometry *g, sf_body_def *b, sf_vec2 *local);
/* The outline in world coordinates, centre c, turned by angle; the number of points (0 for a
 * disk). */
int sf_grain_outline(const sf_grain_geometry *g, sf_vec2 c, double angle, sf_vec2 *out);
/* The bounding box of the grain turned by angle, as offsets from its centre. */
void sf_grain_bounds(const sf_grain_geometry *g, double angle, sf_vec2 *lo, sf_vec2 *hi);
/* True when two grains of this geometry are closer than gap (exact for gap 0). */
bool sf_grains_closer(const sf_grain_geometry *g, sf_vec2 pa, double aa, sf_vec2 pb, double ab,
                      double gap);

#endif
