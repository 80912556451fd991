/*
 * siloflow silo model: the flat-bottomed 2D silo of the paper, its grains and their size
 * matching rules, and the fill / settle / open / discharge protocol with exit counting and clog
 * detection. It drives an engine world (engine.h) and never prints or writes files.
 *
 * Units: lengths in the definition are in units of the reference disk diameter d (silo.d, in m);
 * everything the model reports (positions, times, velocities, masses) is SI.
 */
#ifndef SILOFLOW_SILO_H
#define SILOFLOW_SILO_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/engine.h"

#ifdef __cplusplus
extern "C" {
#endif

/** How a polygon is matched in size to the reference disk of diameter d. */
typedef enum sf_size_match {
    SF_MATCH_AREA = 0,         /**< same area as the disk */
    SF_MATCH_CIRCUMRADIUS = 1, /**< circumradius d/2 */
    SF_MATCH_PERIMETER = 2,    /**< same perimeter as the disk (pi d) */
    SF_MATCH_SIDE = 3,         /**< side length d */
    SF_MATCH_INRADIUS = 4      /**< inradius (apothem) d/2 */
} sf_size_match;

const char *sf_size_match_name(sf_size_match m);
int sf_size_match_parse(const char *name, sf_size_match *out);

/** Geometry of one grain, m and m^2. For disks (sides == 0) every radius is d/2. */
typedef struct sf_grain_geometry {
    int sides;           /**< 0 for a disk, else n >= 3 */
    double circumradius; /**< m */
    double inradius;     /**< apothem, m */
    double side;         /**< m (0 for a disk) */
    double perimeter;    /**< m */
    double area;         /**< m^2 */
} sf_grain_geometry;

/** The regular n-gon (or disk, sides == 0) matched to a disk of diameter d (m). */
int sf_grain_geometry_make(int sides, sf_size_match match, double d, sf_grain_geometry *out);

/** Everything that defines one discharge. Start from sf_default_silo_def(). */
typedef struct sf_silo_def {
    /* geometry, in units of d */
    double d;            /**< reference disk diameter, m (1) */
    double width;        /**< inner width (20) */
    double height;       /**< height of the column the grains are placed in (200) */
    double aperture;     /**< outlet width D, centred in the base (10) */
    /* grains */
    int grain_count;     /**< (2000) */
    int sides;           /**< 0 = disk, else regular polygon with this many sides (3..64) */
    sf_size_match size_match; /**< (area) */
    double density;      /**< kg/m^2 (0.01) */
    double friction;     /**< grain-grain Coulomb coefficient (0.5) */
    double restitution;  /**< (0.01) */
    double wall_friction;    /**< walls, base and gate (0.5) */
    double wall_restitution; /**< (0.01) */
    /* engine */
    sf_engine_kind engine; /**< (native) */
    sf_world_def world;    /**< engine parameters (sf_default_world_def()) */
    double dt;             /**< time step, s; 0 means 0.025 sqrt(d/g) */
    /* protocol */
    uint64_t seed;           /**< placement and orientations (1) */
    double settle_ke;        /**< settled when the mean kinetic energy per grain, in units of
                                  m g d, stays below this ... */
    double settle_hold;      /**< ... for this long, s */
    double settle_min_time;  /**< never open before this, s */
    double settle_max_time;  /**< open anyway after this, s (reported) */
    double clog_timeout;     /**< clogged when nothing has left for this long, s (5) */
    double max_time;         /**< discharge time limit after opening, s */
    double stop_fraction;    /**< completed when this fraction of the grains has left (0.9) */
    double removal_depth;    /**< grains are removed when their centre is this far below the
                                  base, units of d */
} sf_silo_def;

sf_silo_def sf_default_silo_def(void);

/** The resolved time step of a definition, s. */
double sf_silo_def_dt(const sf_silo_def *def);

/**
 * Checks a definition without building anything: ranges, an outlet narrower than the silo,
 * grains that can fit. Messages name the key as in the configuration ("silo.aperture").
 */
int sf_silo_def_check(const sf_silo_def *def, char *msg, size_t msg_len);

typedef enum sf_phase {
    SF_PHASE_SETTLE = 0,    /**< outlet closed, grains settling */
    SF_PHASE_DISCHARGE = 1, /**< outlet open */
    SF_PHASE_DONE = 2
} sf_phase;

typedef enum sf_end_reason {
    SF_END_NONE = 0,
    SF_END_COMPLETED = 1,  /**< stop_fraction of the grains left */
    SF_END_CLOGGED = 2,    /**< nothing left for clog_timeout */
    SF_END_TIME_LIMIT = 3  /**< max_time reached while still flowing */
} sf_end_reason;

const char *sf_phase_name(sf_phase p);
const char *sf_end_reason_name(sf_end_reason r); /* "completed", "clogged", "time_limit" */

/** One discharged grain, recorded when its centre crossed the base line inside the outlet. */
typedef struct sf_exit_event {
    int grain;          /**< grain index 0..grain_count-1 */
    double t;           /**< time since opening, s, interpolated to the crossing */
    double x;           /**< crossing abscissa from the outlet centre, m */
    double vx, vy;      /**< m/s */
    double omega;       /**< rad/s */
    double mass;        /**< kg */
} sf_exit_event;

typedef struct sf_silo sf_silo;

/** Builds the world, walls, gate and grains (random, non-overlapping, random orientations). */
int sf_silo_create(const sf_silo_def *def, sf_silo **out, char *msg, size_t msg_len);
void sf_silo_destroy(sf_silo *silo);

/** One engine step plus the protocol: settle test, opening, exit counting, removal, end. */
int sf_silo_step(sf_silo *silo);

const sf_silo_def *sf_silo_get_def(const sf_silo *silo);
const sf_grain_geometry *sf_silo_grain(const sf_silo *silo);
double sf_silo_grain_mass(const sf_silo *silo); /**< kg */
sf_phase sf_silo_phase(const sf_silo *silo);
sf_end_reason sf_silo_end_reason(const sf_silo *silo);
double sf_silo_time(const sf_silo *silo);           /**< since the start, s */
double sf_silo_open_time(const sf_silo *silo);      /**< when the outlet opened, s (-1 before) */
long sf_silo_steps(const sf_silo *silo);
long sf_silo_settle_steps(const sf_silo *silo);
double sf_silo_kinetic_energy(const sf_silo *silo); /**< of all grains in the world, J */
int sf_silo_exit_count(const sf_silo *silo);
const sf_exit_event *sf_silo_exits(const sf_silo *silo);
/** Grains whose centre left the silo anywhere but through the outlet (must stay 0). */
int sf_silo_escaped_count(const sf_silo *silo);
/** The engine world, read-only: grains carry their index in user_data; walls carry UINT64_MAX.
 * Coordinates: the base is y = 0, the inner walls are x = -width d/2 and x = +width d/2, the
 * outlet is centred on x = 0. */
const sf_world *sf_silo_world(const sf_silo *silo);
/** Outlet edges and base line in world coordinates, m: x from x_left to x_right at y = 0. */
void sf_silo_outlet(const sf_silo *silo, double *x_left, double *x_right);
/** The last error message. */
const char *sf_silo_error(const sf_silo *silo);

#ifdef __cplusplus
}
#endif

#endif
