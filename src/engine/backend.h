/*
 * The contract between the public world (world.c) and an engine back end.
 *
 * world.c validates every input (finite numbers, sizes, convexity, winding, dt), computes mass
 * properties, recentres polygons on their centroid and assigns body ids; a back end receives
 * only valid input and never sees a raw user definition.
 */
#ifndef SILOFLOW_ENGINE_BACKEND_H
#define SILOFLOW_ENGINE_BACKEND_H

#include "siloflow/engine.h"

#ifdef __cplusplus
extern "C" {
#endif

/**
 * A validated body: the definition with polygon vertices relative to the centroid, `position`
 * already the centroid, boxes given as 4 vertices about their centre, and mass properties.
 */
typedef struct sf_valid_body {
    sf_body_def def;      /**< def.vertices points at `vertices` below */
    sf_vec2 vertices[SF_MAX_POLYGON_VERTICES];
    sf_mass_props mass;   /**< zero mass and inertia for static bodies */
    double bounding_radius; /**< farthest point of the shape from its centroid, m */
} sf_valid_body;

typedef struct sf_backend {
    const char *name;
    int (*create)(const sf_world_def *def, void **impl, char *msg, size_t msg_len);
    void (*destroy)(void *impl);
    int (*add_body)(void *impl, const sf_valid_body *body, sf_body_id id, char *msg, size_t msg_len);
    int (*remove_body)(void *impl, sf_body_id id);
    /* dt is validated; returns SF_ERR_NONFINITE if the state became non-finite. */
    int (*step)(void *impl, double dt, char *msg, size_t msg_len);
    int (*body_count)(const void *impl);
    int (*get_body)(const void *impl, int index, sf_body_view *out);
    int (*find_body)(const void *impl, sf_body_id id, sf_body_view *out);
    int (*set_body_state)(void *impl, sf_body_id id, sf_vec2 p, double angle, sf_vec2 v, double w);
    int (*contact_count)(const void *impl);
    int (*get_contact)(const void *impl, int index, sf_contact_view *out);
    sf_step_profile (*profile)(const void *impl);
    /* Optional (NULL: no sleeping). id < 0 wakes every body; returns SF_ERR_NOT_FOUND for an
     * unknown id. */
    int (*wake)(void *impl, sf_body_id id);
    int (*sleeping_count)(const void *impl);
    /* Optional (NULL: sleeping stays off). Turning sleeping off wakes every body. */
    void (*set_sleep)(void *impl, bool on);
    /* Optional (NULL: read through get_body). */
    int (*get_motion)(const void *impl, int index, sf_body_motion *out);
    /* Optional (NULL: -1, any body may have moved). See sf_world_moved_bodies. */
    int (*moved_bodies)(const void *impl, const int **indices);
} sf_backend;

extern const sf_backend sf_native_backend;
#ifdef SILOFLOW_HAVE_BOX2D
extern const sf_backend sf_box2d_backend;
#endif

/** Validates a definition and fills a sf_valid_body (shape.c). */
int sf_validate_body(const sf_body_def *def, sf_valid_body *out, char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
