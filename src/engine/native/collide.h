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
    double gain[2];     /**< how fast a point's separation changes as the faces slide, per unit
                             slide: 0 for a point fixed to a feature, |tan| of the angle between
                             the faces for one clipped at a face's end */
    int face;           /**< 1: the normal is a face normal of one shape, the other's points lie on
                             it (polygon against polygon, a circle against a polygon's face); 0: it
                             joins a circle's centre to a point (circle pairs, polygon corners) */
    int ref;            /**< with face: 0 when the face is a's, 1 when it is b's */
    int circle;         /**< 1 when a is a circle against b's polygon, 2 when b is, else 0 */
} nv_manifold;

/** Where a shape is: its centroid and its frame's rotation (a circle's frame does not turn). */
typedef struct nv_pose {
    double x, y;  /**< m */
    double c, s;  /**< cosine and sine of the frame's angle */
    double angle; /**< rad; 0 for a circle */
} nv_pose;

/**
 * A face manifold kept for reuse (nv_memo_reuse): per point the two shapes' surface points, each
 * fixed in its own shape's frame, that lay on the normal at the manifold's point when it was
 * computed; the normal fixed in the frame of the shape whose face it is; the shapes' relative
 * angle and the reach of that computation. The local vectors are single precision (a few 1e-8 m
 * on a grain, about 1e-5 m at 100 m from a wall's centre).
 */
typedef struct nv_memo {
    double rel_angle;         /**< angle of b less that of a, rad */
    float qa[2][2], qb[2][2]; /**< surface points in a's and b's frames, m */
    float nx, ny;             /**< normal in the frame of the face's shape */
    float keep;               /**< the reach of the computation, m */
    float gain[2];            /**< the points' gain (nv_manifold) */
    uint32_t id[2];
    uint8_t count;            /**< 0: nothing kept (not a face manifold) */
    uint8_t ref;              /**< whose face: 0 a, 1 b */
    uint8_t circle;           /**< which shape is a circle (nv_manifold); its "surface point"
                                   is then its radius, the point facing the face */
} nv_memo;

/** Keeps face manifold m (computed with reach keep at poses a, b) in `memo`; memo->count is 0
 *  for a manifold that is not a face one. */
void nv_memo_keep(const nv_manifold *m, const nv_pose *a, const nv_pose *b, double keep,
                  nv_memo *memo);

/**
 * The kept manifold moved with its shapes to poses a, b, into `m` (same points, in the same
 * order, with their ids), when it stands for the exact one: returns 1 then, and 0 when the
 * manifold must be computed afresh. A point's `slip` is how far its two surface points moved
 * apart across the normal plus the shapes' turn relative to each other times `lever`, times
 * 1 + its gain. The manifold stands while every
 * point stays within reach `keep`, every slip is at most `tol`, and no feature within `lever` of
 * a point can have come closer by more than the reach computed with less this one's plus
 * `spec` (the speculative distance): slide plus turn times lever at most keep0 - keep + spec,
 * so that a feature left out then cannot touch within this step. *slip_out gets the largest
 * slip when not NULL.
 */
int nv_memo_reuse(const nv_memo *memo, const nv_pose *a, const nv_pose *b, double lever,
                  double keep, double tol, double spec, nv_manifold *m, double *slip_out);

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
