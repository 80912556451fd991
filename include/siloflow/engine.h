/*
 * siloflow engine: rigid disks and convex polygons with frictional, nearly inelastic contacts.
 *
 * The engine knows nothing of silos, files or printing. A world is created for one back end
 * (the native soft-step solver, or Box2D 2.4.1 when it was found at build time); both offer
 * exactly this interface, so everything above can run on either.
 *
 * Units: SI throughout. Lengths in m, times in s, masses in kg, densities in kg/m^2 (2D),
 * angles in rad (counter-clockwise), velocities in m/s, angular velocities in rad/s,
 * impulses in N s.
 *
 * Errors: functions return SF_OK (0) or a negative sf_status (status.h); sf_world_error() gives the last
 * message of a world. Nothing here aborts or prints on bad input.
 *
 * No global mutable state: any number of worlds can live in one process. The same sequence of
 * calls gives a bit-identical state on the same binary.
 */
#ifndef SILOFLOW_ENGINE_H
#define SILOFLOW_ENGINE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct sf_vec2 {
    double x, y;
} sf_vec2;

/** Which implementation a world runs on. */
typedef enum sf_engine_kind {
    SF_ENGINE_NATIVE = 0, /**< the project's own soft-step contact solver */
    SF_ENGINE_BOX2D = 1   /**< Box2D 2.4.1 (reference); polygons limited to 8 vertices */
} sf_engine_kind;

/** Name of an engine ("native", "box2d"). */
const char *sf_engine_name(sf_engine_kind kind);
/** Parses an engine name; returns SF_OK or SF_ERR_INVALID. */
int sf_engine_parse(const char *name, sf_engine_kind *out);
/** True when the back end was compiled in. */
bool sf_engine_available(sf_engine_kind kind);

/**
 * World parameters. Start from sf_default_world_def() and change what you need.
 * Fields marked [native] or [box2d] are read by that back end only.
 */
typedef struct sf_world_def {
    sf_vec2 gravity;              /**< m/s^2; default (0, -9.81) */
    int substeps;                 /**< [native] soft-step substeps per step, >= 1 */
    int relax_iterations;         /**< [native] unbiased relax passes per substep, >= 0 */
    double contact_hz;            /**< [native] contact spring frequency, Hz, > 0 */
    double contact_damping;       /**< [native] contact damping ratio zeta, >= 0 */
    double max_push_speed;        /**< [native] cap on overlap push-out speed, m/s, > 0 */
    double restitution_threshold; /**< approach speed above which restitution applies, m/s, >= 0 */
    double speculative_distance;  /**< [native] gap below which contact points are kept, m, >= 0 */
    double polygon_radius;        /**< [native] rounding skin around polygons, m, >= 0 */
    int velocity_iterations;      /**< [box2d] velocity iterations per step, >= 1 */
    int position_iterations;      /**< [box2d] position iterations per step, >= 0 */
    double cell_size;             /**< [native] broad-phase grid cell, m; 0 = from the largest grain */
    bool sleep;                   /**< [native] let grains at rest sleep (docs/engine.md); default off */
    double sleep_speed;           /**< [native] a grain slower than this (|v| + |w| R) is at rest, m/s, > 0 */
    double sleep_time;            /**< [native] at rest this long, a grain falls asleep, s, > 0 */
    double reuse_distance;        /**< [native] a contact's manifold is reused from step to step
                                       while its points slip less than this relative to each
                                       other since it was computed, m; 0 = recompute every step */
    int threads;                  /**< [native] threads a step runs on, 1..SF_MAX_THREADS; results are
                                       bit-identical whatever the count; default 1 */
} sf_world_def;

/** Most threads a native world steps with. */
#define SF_MAX_THREADS 64

/** Defaults; see docs/engine.md for why each value was chosen. */
sf_world_def sf_default_world_def(void);

/** Shape of a body. Dynamic bodies are disks or polygons; static ones any of the four. */
typedef enum sf_shape_type {
    SF_SHAPE_DISK = 0,
    SF_SHAPE_POLYGON = 1, /**< convex, counter-clockwise, 3..SF_MAX_POLYGON_VERTICES vertices */
    SF_SHAPE_BOX = 2,     /**< static only: rectangle of half extents (hx, hy), rotated by angle */
    SF_SHAPE_SEGMENT = 3  /**< static only: segment from p1 to p2 (world coordinates) */
} sf_shape_type;

#define SF_MAX_POLYGON_VERTICES 64

/** Body identifier: unique within a world, never reused after removal. Negative is "none". */
typedef int32_t sf_body_id;

/**
 * A body definition. Start from sf_default_body_def().
 *
 * Polygons are given in a local frame; the engine moves the local origin to the polygon's
 * centroid, and `position` is where the local frame's origin goes, so a polygon centred on its
 * local origin (any regular polygon built around 0) has its centroid at `position`. Positions
 * reported later are always the centroid.
 */
typedef struct sf_body_def {
    sf_shape_type type;
    bool is_static;        /**< static bodies never move; boxes and segments must be static */
    double radius;         /**< disk radius, m */
    int vertex_count;      /**< polygon vertex count */
    const sf_vec2 *vertices; /**< polygon vertices, local frame, m (copied) */
    sf_vec2 half_extents;  /**< box half width and half height, m */
    sf_vec2 p1, p2;        /**< segment end points, world frame, m */
    sf_vec2 position;      /**< m */
    double angle;          /**< rad */
    sf_vec2 velocity;      /**< m/s */
    double angular_velocity; /**< rad/s */
    double density;        /**< kg/m^2, > 0 for dynamic bodies */
    double friction;       /**< Coulomb coefficient, >= 0 */
    double restitution;    /**< in [0, 1] */
    uint64_t user_data;    /**< carried along for the caller */
} sf_body_def;

sf_body_def sf_default_body_def(void);

/**
 * Pair rules for two touching bodies: friction = sqrt(fa * fb), restitution = max(ea, eb),
 * as in Box2D. Static bodies carry their own friction and restitution.
 */
double sf_mix_friction(double fa, double fb);
double sf_mix_restitution(double ea, double eb);

/** Mass properties of a shape of given density (body frame at the centroid). */
typedef struct sf_mass_props {
    double mass;     /**< kg */
    sf_vec2 centroid; /**< centroid in the shape's input frame, m */
    double inertia;  /**< moment of inertia about the centroid, kg m^2 */
    double area;     /**< m^2 */
} sf_mass_props;

/** Exact mass properties of a disk or convex polygon; validates the shape like body creation. */
int sf_compute_mass(const sf_body_def *def, sf_mass_props *out, char *msg, size_t msg_len);

/** A read-only view of one body. Pointers stay valid until the next add/remove/step. */
typedef struct sf_body_view {
    sf_body_id id;
    sf_shape_type type;
    bool is_static;
    sf_vec2 position;        /**< centroid, m */
    double angle;            /**< rad */
    sf_vec2 velocity;        /**< of the centroid, m/s */
    double angular_velocity; /**< rad/s */
    double mass;             /**< kg (0 for static) */
    double inertia;          /**< kg m^2 about the centroid (0 for static) */
    double area;             /**< m^2 (0 for segments) */
    double radius;           /**< disk radius; for polygons the circumradius about the centroid */
    int vertex_count;        /**< polygons and boxes (4) */
    const sf_vec2 *vertices; /**< local frame about the centroid, m */
    sf_vec2 half_extents;    /**< boxes */
    sf_vec2 p1, p2;          /**< segments, world frame */
    double friction, restitution;
    uint64_t user_data;
    bool asleep;             /**< a sleeping grain: at rest, not simulated until woken */
} sf_body_view;

/** A read-only view of one touching (or speculative) pair. */
typedef struct sf_contact_view {
    sf_body_id body_a, body_b;
    int point_count;            /**< 1 or 2 */
    sf_vec2 normal;             /**< unit, from a to b */
    sf_vec2 points[2];          /**< world positions, m */
    double separation[2];       /**< negative when overlapping, m */
    double normal_impulse[2];   /**< accumulated over the last step, N s */
    double tangent_impulse[2];  /**< accumulated over the last step, N s */
} sf_contact_view;

typedef struct sf_world sf_world;

/**
 * Creates a world. On failure *out is NULL and msg (if given) explains why.
 * Box2D worlds return SF_ERR_UNSUPPORTED when the back end was not built.
 */
int sf_world_create(sf_engine_kind kind, const sf_world_def *def, sf_world **out, char *msg,
                    size_t msg_len);
void sf_world_destroy(sf_world *world);

sf_engine_kind sf_world_engine(const sf_world *world);
/** The last error message of this world ("" if none). */
const char *sf_world_error(const sf_world *world);

/** Adds a body between steps; *id receives its identifier. */
int sf_world_add_body(sf_world *world, const sf_body_def *def, sf_body_id *id);
/** Removes a body and every contact it had. */
int sf_world_remove_body(sf_world *world, sf_body_id id);

/**
 * Advances by dt > 0 seconds. Returns SF_ERR_NONFINITE (and keeps the world in that state) if
 * any body's state became non-finite; a world in that state refuses further steps.
 */
int sf_world_step(sf_world *world, double dt);

/** Number of bodies (static and dynamic) and access by dense index 0..count-1. */
int sf_world_body_count(const sf_world *world);
int sf_world_get_body(const sf_world *world, int index, sf_body_view *out);
/** Access by id. */
int sf_world_find_body(const sf_world *world, sf_body_id id, sf_body_view *out);

/** The part of a body's view that changes as it moves, with what identifies it. */
typedef struct sf_body_motion {
    sf_body_id id;
    bool is_static;
    bool asleep;
    sf_vec2 position;        /**< centroid, m */
    double angle;            /**< rad */
    sf_vec2 velocity;        /**< of the centroid, m/s */
    double angular_velocity; /**< rad/s */
    double mass;             /**< kg (0 for static) */
    double inertia;          /**< kg m^2 about the centroid (0 for static) */
    uint64_t user_data;
} sf_body_motion;
/**
 * The motion of the body at a dense index (as sf_world_get_body, the same values): a cheaper
 * read for callers that follow every body after every step.
 */
int sf_world_get_motion(const sf_world *world, int index, sf_body_motion *out);

/** Sets a dynamic body's state (position of the centroid, angle, velocities). */
int sf_world_set_body_state(sf_world *world, sf_body_id id, sf_vec2 position, double angle,
                            sf_vec2 velocity, double angular_velocity);

/**
 * Sleeping (native engine, sf_world_def.sleep). A sleeping grain is held where it is and costs
 * almost nothing per step. The engine wakes it by itself when a moving grain touches it, when a
 * body it touches is removed and when its state is set (which also wakes what it touches);
 * callers that change the world in another way wake what they changed. Without sleeping, and on
 * Box2D (whose sleeping stays off), these do nothing.
 */
/** Wakes one body (static bodies and awake ones are left as they are). */
int sf_world_wake_body(sf_world *world, sf_body_id id);
/** Wakes every body. */
void sf_world_wake_all(sf_world *world);
/** Number of sleeping bodies. */
int sf_world_sleeping_count(const sf_world *world);
/**
 * Turns sleeping on or off from the next step on (sf_world_def.sleep at creation). Turning it
 * off wakes every body; turning it on starts every grain's rest time from zero. Until a world's
 * sleeping is first turned on its steps are those of a world without sleeping, bit for bit.
 */
void sf_world_set_sleep(sf_world *world, bool on);
/**
 * The bodies that may have moved in the last step: their indices (as for sf_world_get_body), in
 * increasing order, are put in *indices and their number returned. Every other body kept its
 * position and velocity through that step (it is static, or was held asleep; a sleeper woken at
 * the step's end is still at rest). Returns -1 when any body may have moved: on back ends that
 * do not tell (Box2D), before the first step, and once the world has changed since the step
 * (a body added, removed, set or woken, sleeping turned on or off). The array is valid until the
 * world next changes.
 */
int sf_world_moved_bodies(const sf_world *world, const int **indices);

/** Contacts found by the last step (touching or within the speculative distance). */
int sf_world_contact_count(const sf_world *world);
int sf_world_get_contact(const sf_world *world, int index, sf_contact_view *out);

/** FNV-1a hash of the bit patterns of every body's state, in id order. */
uint64_t sf_world_state_hash(const sf_world *world);

/** Parts of a native step timed on their own (sf_step_profile.phase, sf_profile_phase_name). */
#define SF_PROFILE_PHASES 12

/** Time spent in the phases of the last step, s (0 where a back end does not measure). */
typedef struct sf_step_profile {
    double collide, solve, total;
    /** Wall time of each part of the step (native engine; sf_profile_phase_name names them). */
    double phase[SF_PROFILE_PHASES];
    /** Time the threads spent waiting at barriers within each part, summed over the threads;
     * measured only in builds configured with SILOFLOW_PHASE_TIMES (0 otherwise). */
    double wait[SF_PROFILE_PHASES];
    /** Barriers of all threads passed in the step (native engine with threads, else 0). */
    int barriers;
    /** Contact manifolds of the step's pairs computed by the narrow phase, and moved from the
     * last step instead (reuse_distance; native engine, else 0). */
    int manifolds_computed, manifolds_reused;
} sf_step_profile;
sf_step_profile sf_world_profile(const sf_world *world);
/** Short name of part k of sf_step_profile.phase ("?" outside 0 .. SF_PROFILE_PHASES - 1). */
const char *sf_profile_phase_name(int k);

#ifdef __cplusplus
}
#endif

#endif
