/*
 * Contact manifolds between two convex shapes in world coordinates (native engine).
 *
 * Every shape is either a circle or a rounded convex polygon: dynamic polygons carry the rounding
 * skin, static boxes are 4-gons and segments 2-gons, both with radius 0. A manifold holds up to
 * two points with a shared normal pointing from shape a to shape b; each point lies midway between
 * the two surfaces and has a feature id that stays the same while the same pair of features
 * touches, so impulses can be carried from one step to the next.
 */
#ifndef SILOFLOW_NATIVE_COLLIDE_H
#define SILOFLOW_NATIVE_COLLIDE_H

#include <stdint.h>

#include "siloflow/engine.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { NV_CIRCLE = 0, NV_POLY = 1 };

/** A shape placed in the world. */
typedef struct nv_shape {
    int kind;        /**< NV_CIRCLE or NV_POLY */
    sf_vec2 center;  /**< circle centre, or polygon centroid (only used for the bounding test), m */
    double radius;   /**< circle radius, or polygon rounding skin, m */
    int count;       /**< polygon vertex count, 2..SF_MAX_POLYGON_VERTICES (2 is a segment) */
    const sf_vec2 *v; /**< polygon vertices, world frame, counter-clockwise, m */
    const sf_vec2 *n; /**< outward unit normal of edge v[i] -> v[i+1] */
} nv_shape;

typedef struct nv_manifold {
    int count;          /**< 0, 1 or 2 */
    sf_vec2 normal;     /**< unit, from a to b */
    sf_vec2 point[2];   /**< midway between the surfaces, m */
    double sep[2];      /**< surface separation along the normal, negative when overlapping, m */
    uint32_t id[2];     /**< feature ids */
} nv_manifold;

/**
 * Manifold of a against b, keeping points whose separation is below `keep` (m). Points farther
 * apart are dropped; count is 0 when nothing is within reach.
 */
void nv_collide(const nv_shape *a, const nv_shape *b, double keep, nv_manifold *m);

/** Outward unit edge normals of a counter-clockwise polygon (2 vertices: both sides of a segment). */
void nv_polygon_normals(const sf_vec2 *v, int count, sf_vec2 *normals);

#ifdef __cplusplus
}
#endif

#endif
