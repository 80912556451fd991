/* Random non-overlapping placement of identical grains in a rectangle (place.c). */
#ifndef SILOFLOW_SILO_PLACE_H
#define SILOFLOW_SILO_PLACE_H

#include "silo_internal.h"

typedef struct sf_place_spec {
    const sf_grain_geometry *geom;
    int count;
    double x_min, x_max, y_min, y_max; /* the box the shapes must lie in, m */
    double gap;      /* least distance between two shapes, m (0: touching allowed) */
    double wall_gap; /* least distance from the sides and the bottom of the box, m */
    uint64_t seed;
    long max_attempts; /* per grain */
    double unit;       /* the length d used to state sizes in messages, m (0: 1 m) */
} sf_place_spec;

/*
 * Places spec->count grains one after the other at uniformly random positions and angles,
 * rejecting any that would come closer than the gap to one already placed (exact tests, a cell
 * grid so each attempt looks at a few neighbours). Deterministic for a seed. Fills pos (centres)
 * and angle (rad, for sf_grain_polygon_vertices). SF_ERR_INVALID with a message naming
 * grains.count and the column when a grain finds no room after max_attempts.
 */
int sf_place_grains(const sf_place_spec *spec, sf_vec2 *pos, double *angle, char *msg,
                    size_t msg_len);

#endif
