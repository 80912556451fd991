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

/*
 * The one table of grain shapes and of size-matching rules. The configuration parser, the
 * printer (summary.json, study labels) and the validation read their names from here; a new
 * shape is one line here and its geometry in src/silo/grain.c (plus the engine's contact code
 * for a new body type).
 *
 * X(ENUM, name, sides): sides 0 = disk, n >= 3 = regular n-gon, -1 = a regular polygon whose
 * side count comes from grains.sides.
 */
#define SF_GRAIN_SHAPES(X)                                                                         \
    X(DISK, "disk", 0)                                                                             \
    X(TRIANGLE, "triangle", 3)                                                                     \
    X(SQUARE, "square", 4)                                                                         \
    X(PENTAGON, "pentagon", 5)                                                                     \
    X(HEXAGON, "hexagon", 6)                                                                       \
    X(HEPTAGON, "heptagon", 7)                                                                     \
    X(OCTAGON, "octagon", 8)                                                                       \
    X(POLYGON, "polygon", -1)

/* X(ENUM, name, description) in the order of sf_size_match. */
#define SF_SIZE_MATCHES(X)                                                                         \
    X(AREA, "area", "same area as the disk")                                                       \
    X(CIRCUMRADIUS, "circumradius", "circumradius d/2")                                            \
    X(PERIMETER, "perimeter", "same perimeter as the disk (pi d)")                                 \
    X(SIDE, "side", "side length d")                                                               \
    X(INRADIUS, "inradius", "inradius (apothem) d/2")

#define SF_X_SHAPE_ENUM(e, name, sides) SF_GRAIN_##e,
/** A shape of the table above, in table order ([grains.shape]). */
typedef enum sf_grain_shape { SF_GRAIN_SHAPES(SF_X_SHAPE_ENUM) SF_GRAIN_SHAPE_COUNT } sf_grain_shape;
#undef SF_X_SHAPE_ENUM

#define SF_X_MATCH_ENUM(e, name, text) SF_MATCH_##e,
/** How a polygon is matched in size to the reference disk of diameter d ([grains.size_match]). */
typedef enum sf_size_match { SF_SIZE_MATCHES(SF_X_MATCH_ENUM) SF_MATCH_COUNT } sf_size_match;
#undef SF_X_MATCH_ENUM

/** Shape names in table order, NULL-terminated (the allowed values of grains.shape). */
extern const char *const sf_grain_shape_names[];
/** Size-matching names in table order, NULL-terminated (the allowed values of
 * grains.size_match). */
extern const char *const sf_size_match_names[];

/** The shape's name ("unknown" outside the table). */
const char *sf_grain_shape_name(int shape);
/** Its side count: 0 for a disk, n for an n-gon, -1 for polygon (grains.sides) or unknown. */
int sf_grain_shape_sides(int shape);

/** "area", "circumradius", "perimeter", "side", "inradius" ("unknown" otherwise). */
const char *sf_size_match_name(sf_size_match m);
/** Parses those names (and "apothem" for inradius); SF_OK or SF_ERR_INVALID. */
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

/**
 * The regular n-gon (or disk, sides == 0) matched to a disk of diameter d (m): for a
 * circumradius R, area (n/2) R^2 sin(2 pi/n), side 2 R sin(pi/n), perimeter n side, inradius
 * R cos(pi/n). `match` is ignored for disks. Returns SF_ERR_INVALID for sides outside {0} u
 * [3, SF_MAX_POLYGON_VERTICES], a d that is not finite and positive, or an unknown match.
 */
int sf_grain_geometry_make(int sides, sf_size_match match, double d, sf_grain_geometry *out);

/**
 * Vertices of the grain's polygon about its centre, counter-clockwise, rotated by `angle` (rad);
 * angle 0 puts one side horizontal at the bottom. `out` holds g->sides points. Returns the
 * number written (0 for a disk).
 */
int sf_grain_polygon_vertices(const sf_grain_geometry *g, double angle, sf_vec2 *out);

/** The table's name of the shape with this many sides (0 = "disk"), else "polygon". */
const char *sf_grain_kind_name(int sides);

/** What the protocol does after a clog ([protocol.restart]; docs/model.md). */
typedef enum sf_restart {
    SF_RESTART_NONE = 0,   /**< the run ends at the first clog (the flow-rate protocol) */
    SF_RESTART_LOCAL = 1,  /**< grains with a clear line to the outlet go on top; exits are
                                reinjected on top at once */
    SF_RESTART_GLOBAL = 2, /**< a new random fill, settled with the outlet closed, per
                                avalanche; no reinjection */
    SF_RESTART_COUNT
} sf_restart;
/** "none", "local", "global", NULL-terminated (the allowed values of protocol.restart). */
extern const char *const sf_restart_names[];

/** Marks walls, base and gate in sf_body_view.user_data; grains carry their index. */
#define SF_SILO_WALL_USER_DATA UINT64_MAX

/**
 * Everything that defines one discharge. Start from sf_default_silo_def().
 * The configuration key of each field is given in brackets; sf_silo_def_check names them.
 */
typedef struct sf_silo_def {
    /* geometry, in units of d */
    double d;        /**< [silo.d] reference disk diameter, m (1) */
    double width;    /**< [silo.width] inner width, d (20) */
    double height;   /**< [silo.height] height of the column the grains are placed in, d
                          (200); the walls rise 2 d above it */
    double aperture; /**< [silo.aperture] outlet width D, centred in the base, d (10) */
    /* grains */
    int grain_count;          /**< [grains.count] (2000) */
    int sides;                /**< [grains.shape, grains.sides] 0 = disk, else a regular polygon
                                   with this many sides (3..64; at most 8 on box2d) (0) */
    sf_size_match size_match; /**< [grains.size_match] (area) */
    double density;           /**< [grains.density] kg/m^2 (0.01) */
    double friction;          /**< [grains.friction] grain-grain Coulomb coefficient (0.5) */
    double restitution;       /**< [grains.restitution] (0.01) */
    double wall_friction;     /**< [walls.friction] walls, base and gate (0.5) */
    double wall_restitution;  /**< [walls.restitution] (0.01) */
    /* engine */
    sf_engine_kind engine; /**< [engine.name] (native) */
    sf_world_def world;    /**< [engine.*] engine parameters (sf_default_world_def()) */
    double dt;             /**< [engine.dt] time step, s; 0 means 0.025 sqrt(d/g) (0) */
    /* protocol */
    uint64_t seed;          /**< [run.seed] placement and orientations (1) */
    double settle_ke;       /**< [protocol.settle_ke] settled when the mean kinetic energy per
                                 grain (translation + rotation), in units of m g d with m one
                                 grain's mass, stays below this (1e-3) ... */
    double settle_hold;     /**< [protocol.settle_hold] ... for this long, s (1) */
    double settle_min_time; /**< [protocol.settle_min_time] never open before this, s (1) */
    double settle_max_time; /**< [protocol.settle_max_time] open anyway at this time, s
                                 (reported by sf_silo_settle_forced) (100) */
    double clog_timeout;    /**< [protocol.clog_timeout] clogged when nothing has left for
                                 this long, s (5) */
    double max_time;        /**< [protocol.max_time] time limit after the (first) opening, s;
                                 with a restart it bounds the whole run (1000) */
    double stop_fraction;   /**< [protocol.stop_fraction] completed when this fraction of
                                 the grains has left, in (0, 1] (0.9) */
    sf_restart restart;     /**< [protocol.restart] (none) */
    int clogs;              /**< [protocol.clogs] with a restart, the run ends once this many
                                 avalanches are recorded (100) */
    double removal_depth;   /**< [protocol.removal_depth] grains are removed when their centre
                                 is this far below the base, d; more than the base thickness
                                 (1 d) plus a grain's circumradius (5) */
} sf_silo_def;

/** The paper's setup (the defaults in brackets above); docs/model.md gives the reasons. */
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
    SF_END_COMPLETED = 1, /**< stop_fraction of the grains left */
    SF_END_CLOGGED = 2,   /**< nothing left for clog_timeout */
    SF_END_TIME_LIMIT = 3 /**< max_time reached while still flowing */
} sf_end_reason;

/** "settle", "discharge", "done". */
const char *sf_phase_name(sf_phase p);
const char *sf_end_reason_name(sf_end_reason r); /* "completed", "clogged", "time_limit" */

/** One discharged grain, recorded when its centre crossed the base line inside the outlet. */
typedef struct sf_exit_event {
    int grain;     /**< grain index 0..grain_count-1 */
    double t;      /**< time since opening, s, interpolated to the crossing */
    double x;      /**< crossing abscissa from the outlet centre, m */
    double vx, vy; /**< m/s */
    double omega;  /**< rad/s */
    double mass;   /**< kg */
} sf_exit_event;

/** How an avalanche ended. */
typedef enum sf_avalanche_end {
    SF_AVALANCHE_CLOGGED = 0,   /**< protocol.clog_timeout without an exit */
    SF_AVALANCHE_EMPTIED = 1,   /**< global restart: stop_fraction of the fill left without a
                                     clog (censored) */
    SF_AVALANCHE_TIME_LIMIT = 2 /**< protocol.max_time reached while flowing (censored) */
} sf_avalanche_end;
/** "clogged", "emptied", "time_limit". */
const char *sf_avalanche_end_name(sf_avalanche_end e);

/** One avalanche of a run with a restart: the grains out between a trigger and the next clog. */
typedef struct sf_avalanche {
    int size;              /**< grains out through the outlet */
    double start_time;     /**< the trigger (opening or restart), s since the first opening */
    double end_time;       /**< when it was declared over, s since the first opening */
    double last_exit_time; /**< its last exit (start_time when none), s since the first opening */
    int restarted;         /**< grains the local restarts that triggered it moved (0 otherwise) */
    int triggers;          /**< its triggers: 1, plus (local) the restarts that let no grain out */
    sf_avalanche_end end;
} sf_avalanche;

typedef struct sf_silo sf_silo;

/**
 * Checks the definition, builds the engine world with the walls, base and gate, and places the
 * grains (random, non-overlapping, random orientations; docs/model.md). On failure *out is NULL
 * and msg names the configuration key (or the engine parameter) at fault.
 */
int sf_silo_create(const sf_silo_def *def, sf_silo **out, char *msg, size_t msg_len);
/** Frees the silo and its world (NULL is allowed). */
void sf_silo_destroy(sf_silo *silo);

/**
 * One engine step of sf_silo_dt() plus the protocol:
 * - SETTLE: the outlet opens (the gate is removed) at the first step with time >=
 *   settle_min_time at which the mean kinetic energy per grain has stayed below
 *   settle_ke m g d for at least settle_hold; or at settle_max_time regardless
 *   (sf_silo_settle_forced() then tells).
 * - DISCHARGE: a grain is discharged when its centre crosses y = 0 downwards between the outlet
 *   edges; it is counted once, whatever it does afterwards, with the crossing interpolated
 *   linearly within the step. A centre that crosses the base line elsewhere, crosses it while
 *   the gate is closed, or passes a wall is counted as escaped. Grains whose centre is more than
 *   removal_depth d below the base are removed from the world.
 * - The run ends (phase DONE) as completed when sf_silo_target_exits() grains have left, as
 *   clogged when nothing has left for clog_timeout (since the last exit, or since opening), or
 *   at max_time after opening. A clogged run is a result: the status is SF_OK.
 * Returns SF_OK, or the engine's error with a message (sticky: later calls return it again);
 * SF_ERR_INVALID once the run has ended.
 */
int sf_silo_step(sf_silo *silo);

/** Opens the outlet now (removes the gate), skipping the settling criterion. */
int sf_silo_open(sf_silo *silo);

/**
 * With hold set, the step that meets the settling criterion (or reaches settle_max_time) does
 * not open the outlet: sf_silo_held() becomes true and the opening waits for sf_silo_open() or
 * the next sf_silo_step(), which opens first. The outcome is bit-identical to not holding; in
 * between, the settled silo can be copied (fork) and each copy given its own aperture.
 */
void sf_silo_hold_open(sf_silo *silo, bool hold);
/** True while a settled silo waits to open (see sf_silo_hold_open). */
bool sf_silo_held(const sf_silo *silo);
/**
 * Changes the outlet width D (units of d) before opening. The closed base is one piece, so the
 * filling and settling never depend on D: a silo settled for one aperture, given another, is
 * exactly the silo a fresh run with that aperture would have at opening. SF_ERR_INVALID after
 * opening or for a D that sf_silo_def_check refuses (message via sf_silo_error).
 */
int sf_silo_set_aperture(sf_silo *silo, double aperture);

/**
 * Moves a grain (centre, angle, velocity, angular velocity; SI) between steps and restarts its
 * crossing test from there: the move itself never counts as crossing the base line.
 * SF_ERR_NOT_FOUND for a grain already removed.
 */
int sf_silo_set_grain_state(sf_silo *silo, int grain, sf_vec2 position, double angle,
                            sf_vec2 velocity, double angular_velocity);

const sf_silo_def *sf_silo_get_def(const sf_silo *silo);
const sf_grain_geometry *sf_silo_grain(const sf_silo *silo);
double sf_silo_grain_mass(const sf_silo *silo); /**< kg */
double sf_silo_dt(const sf_silo *silo);         /**< the time step used, s */
/** True when the outlet opened at settle_max_time without the criterion being met. */
bool sf_silo_settle_forced(const sf_silo *silo);
/** Exits that complete the run: ceil(stop_fraction grain_count). */
int sf_silo_target_exits(const sf_silo *silo);
/** Grains still in the engine world (not yet removed below the base). */
int sf_silo_grains_in_world(const sf_silo *silo);
/** The engine body of a grain, or -1 once removed (or for an index out of range). */
sf_body_id sf_silo_grain_body(const sf_silo *silo, int grain);
sf_phase sf_silo_phase(const sf_silo *silo);
sf_end_reason sf_silo_end_reason(const sf_silo *silo);
double sf_silo_time(const sf_silo *silo);      /**< since the start, s */
double sf_silo_open_time(const sf_silo *silo); /**< when the outlet opened, s (-1 before) */
long sf_silo_steps(const sf_silo *silo);
long sf_silo_settle_steps(const sf_silo *silo);
double sf_silo_kinetic_energy(const sf_silo *silo); /**< of all grains in the world, J */
int sf_silo_exit_count(const sf_silo *silo);
/**
 * The exits so far by rank (so sorted by time) from the first: sf_silo_exits_in_order() of
 * them. That is every exit (sf_silo_exit_count()) unless sf_silo_release_exits() let the silo
 * drop some; then the first grain_count, which hold every rank a flow window can use.
 */
const sf_exit_event *sf_silo_exits(const sf_silo *silo);
int sf_silo_exits_in_order(const sf_silo *silo);
/** Exit of rank 0 .. sf_silo_exit_count() - 1, or NULL when it was dropped (or out of range). */
const sf_exit_event *sf_silo_exit_at(const sf_silo *silo, int rank);
/**
 * The caller has taken what it needs of the exits of rank below upto (written them out): the
 * silo may drop those beyond the first grain_count, so that a long run with a restart holds a
 * bounded number of exits (every exit of every avalanche otherwise). Exits a local restart has
 * still to put back on top are kept; the silo drops in chunks of 1024 or more.
 */
void sf_silo_release_exits(sf_silo *silo, int upto);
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

/** Avalanches recorded so far (restart local or global; none records none). */
int sf_silo_avalanche_count(const sf_silo *silo);
const sf_avalanche *sf_silo_avalanches(const sf_silo *silo);

/**
 * The grains in the silo (centre above the base) whose centre-to-outlet-centre segment
 * crosses no other grain in the silo (exact shape tests): what a local restart moves. Writes up
 * to max indices in increasing order to out; returns how many there are.
 */
int sf_silo_clear_line_grains(const sf_silo *silo, int *out, int max);

/**
 * The free surface, m: the top of the highest layer 1 d thick whose grains (by centre) cover at
 * least 0.4 of its area, counting only the grains held by the walls or the base through
 * touching contacts of the last step (not grains in flight); 0 for an empty silo.
 */
double sf_silo_free_surface(const sf_silo *silo);

/**
 * Reinjection: moves the given grains (still in the world) to random positions without overlap
 * in a band above the free surface, with random orientations and zero velocity, and restarts
 * their crossing test there (docs/model.md gives the band). Deterministic for the run's seed.
 */
int sf_silo_reinject(sf_silo *silo, const int *grains, int n);

#ifdef __cplusplus
}
#endif

#endif
