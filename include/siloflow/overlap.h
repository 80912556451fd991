/*
 * siloflow overlap: exact areas of a grain inside an axis-aligned rectangle.
 *
 * These are the geometric kernels behind the packing-fraction fields: a convex polygon is
 * clipped against the rectangle (Sutherland-Hodgman, four half-planes) and its area taken by
 * the shoelace formula; a disk uses the closed form of the circle-segment integrals, so no
 * polygonal approximation of the disk ever enters a measurement.
 *
 * Units: whatever length unit the caller uses (the fields use m); areas in that unit squared.
 * Pure functions: no state, no allocation, no printing.
 */
#ifndef SILOFLOW_OVERLAP_H
#define SILOFLOW_OVERLAP_H

#include "siloflow/engine.h"

#ifdef __cplusplus
extern "C" {
#endif

/** An axis-aligned rectangle [x0, x1] x [y0, y1]; an empty one (x1 <= x0 or y1 <= y0) has no area. */
typedef struct sf_rect {
    double x0, y0, x1, y1;
} sf_rect;

/**
 * The largest vertex count sf_clip_convex_rect() can produce: each of the four half-planes
 * adds at most one vertex to a convex polygon.
 */
#define SF_CLIP_MAX_VERTICES (SF_MAX_POLYGON_VERTICES + 4)

/**
 * Clips a convex polygon (n >= 3 vertices, either orientation, n <= SF_MAX_POLYGON_VERTICES)
 * to a rectangle. Writes the clipped polygon to out (room for SF_CLIP_MAX_VERTICES) and returns
 * its vertex count: 0 when nothing is left, or -1 when n is out of range.
 */
int sf_clip_convex_rect(const sf_vec2 *in, int n, sf_rect r, sf_vec2 *out);

/**
 * Signed shoelace area of a simple polygon (positive when counter-clockwise), evaluated about
 * the first vertex so that far-from-origin coordinates lose no precision. 0 for n < 3.
 */
double sf_polygon_signed_area(const sf_vec2 *v, int n);

/**
 * Area of a convex polygon (either orientation) inside the rectangle. Returns 0 for an empty
 * rectangle, no overlap, or n out of [3, SF_MAX_POLYGON_VERTICES].
 */
double sf_overlap_polygon_rect(const sf_vec2 *v, int n, sf_rect r);

/**
 * Area of the disk of centre c and radius radius (>= 0) inside the rectangle, in closed form.
 * Exact up to rounding in every configuration: disk fully inside or outside, cut by one side,
 * by two sides, by a corner, or larger than the rectangle. Returns 0 for radius <= 0 or an
 * empty rectangle.
 */
double sf_overlap_disk_rect(sf_vec2 c, double radius, sf_rect r);

/** Most grid lines per axis the grid functions below take (62 cells a grain wide). */
#define SF_OVERLAP_GRID_MAX_LINES 64

/**
 * Areas of a disk in every cell of a rectilinear grid at once: nx increasing x lines xs and ny
 * increasing y lines ys (2..SF_OVERLAP_GRID_MAX_LINES each) make (nx - 1) x (ny - 1) cells;
 * areas[j * (nx - 1) + i] receives the area in [xs[i], xs[i+1]] x [ys[j], ys[j+1]]. The same
 * closed form as sf_overlap_disk_rect, with one transcendental evaluation per line instead of
 * several per cell. Returns 0, or -1 for bad arguments.
 */
int sf_overlap_disk_grid(sf_vec2 c, double radius, const double *xs, int nx, const double *ys,
                         int ny, double *areas);

/**
 * The same for a convex polygon (3..SF_MAX_POLYGON_VERTICES vertices, either orientation): the
 * polygon is split column by column, then each column piece row by row, one pass per line,
 * instead of clipping against every cell. Returns 0, or -1 for bad arguments.
 */
int sf_overlap_polygon_grid(const sf_vec2 *v, int n, const double *xs, int nx, const double *ys,
                            int ny, double *areas);

#ifdef __cplusplus
}
#endif

#endif
