/*
 * The discharge protocol: build the silo, settle with the outlet closed, open, count exits,
 * remove grains below the base, and decide how the run ends.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "place.h"
#include "protocol.h"

int sf_silo_set_error(sf_silo *s, int status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(s->error, sizeof s->error, fmt, ap);
    va_end(ap);
    return status;
}

#define set_error sf_silo_set_error

static void put_msg(char *msg, size_t len, const char *text)
{
    if (msg && len > 0)
        snprintf(msg, len, "%s", text);
}

const char *sf_phase_name(sf_phase p)
{
    switch (p) {
    case SF_PHASE_SETTLE:
        return "settle";
    case SF_PHASE_DISCHARGE:
        return "discharge";
    case SF_PHASE_DONE:
        return "done";
    }
    return "unknown";
}

const char *sf_end_reason_name(sf_end_reason r)
{
    switch (r) {
    case SF_END_NONE:
        return "none";
    case SF_END_COMPLETED:
        return "completed";
    case SF_END_CLOGGED:
        return "clogged";
    case SF_END_TIME_LIMIT:
        return "time_limit";
    }
    return "unknown";
}

static int add_box(sf_silo *s, double xa, double xb, double ya, double yb, sf_body_id *id)
{
    sf_body_def b = sf_default_body_def();
    b.type = SF_SHAPE_BOX;
    b.is_static = true;
    b.half_extents = (sf_vec2){0.5 * (xb - xa), 0.5 * (yb - ya)};
    b.position = (sf_vec2){0.5 * (xa + xb), 0.5 * (ya + yb)};
    b.friction = s->def.wall_friction;
    b.restitution = s->def.wall_restitution;
    b.user_data = SF_SILO_WALL_USER_DATA;
    return sf_world_add_body(s->world, &b, id);
}

static int build(sf_silo *s, uint64_t seed, char *msg, size_t len)
{
    const sf_silo_def *def = &s->def;
    const double d = def->d, hw = 0.5 * def->width * d,
                 top = (def->height + SF_SILO_WALL_MARGIN) * d;
    const double tb = SF_SILO_BASE_THICKNESS * d, tw = SF_SILO_WALL_THICKNESS * d;
    char buf[400];
    /* The fill settles awake, whatever engine.sleep says: grains that fall asleep while the fill
     * settles stop compacting it, which changed the packing and the flow rate of triangles
     * (docs/engine.md, "Sleeping"). Sleeping starts when the outlet opens (sf_silo_open), so
     * the packing at the opening is the one without sleeping, bit for bit. */
    sf_world_def wd = def->world;
    wd.sleep = false;
    int rc = sf_world_create(def->engine, &wd, &s->world, buf, sizeof buf);
    if (rc != SF_OK) {
        snprintf(s->error, sizeof s->error, "engine.%s: %s", sf_engine_name(def->engine), buf);
        put_msg(msg, len, s->error);
        return rc;
    }
    /* Walls from the bottom of the base up past the column. While the outlet is closed the base
     * is one piece (the gate), so the filling and settling do not depend on the aperture at
     * all: no joint under the pile, and one settled packing serves every aperture
     * (sf_silo_hold_open, sf_silo_set_aperture). Opening replaces it by the two sides. */
    sf_body_id id;
    if ((rc = add_box(s, -hw - tw, -hw, -tb, top, &id)) != SF_OK ||
        (rc = add_box(s, hw, hw + tw, -tb, top, &id)) != SF_OK ||
        (rc = add_box(s, -hw, hw, -tb, 0.0, &s->gate)) != SF_OK) {
        snprintf(s->error, sizeof s->error, "building the silo walls: %s",
                 sf_world_error(s->world));
        put_msg(msg, len, s->error);
        return rc;
    }

    const int n = def->grain_count;
    sf_vec2 *pos = malloc((size_t)n * sizeof *pos);
    double *ang = malloc((size_t)n * sizeof *ang);
    if (!pos || !ang) {
        free(pos);
        free(ang);
        put_msg(msg, len, "out of memory");
        return SF_ERR_NOMEM;
    }
    const double skin = sf_grain_skin(&s->geom, def);
    const sf_place_spec spec = {.geom = &s->geom,
                                .count = n,
                                .x_min = -hw,
                                .x_max = hw,
                                .y_min = 0.0,
                                .y_max = def->height * d,
                                .gap = 2.0 * skin,
                                .wall_gap = skin,
                                .seed = seed,
                                .max_attempts = SF_SILO_PLACE_ATTEMPTS,
                                .unit = d};
    rc = sf_place_grains(&spec, pos, ang, s->error, sizeof s->error);
    if (rc == SF_OK) {
        sf_vec2 local[SF_MAX_POLYGON_VERTICES];
        sf_body_def b = sf_default_body_def();
        sf_grain_body_shape(&s->geom, &b, local);
        b.density = def->density;
        b.friction = def->friction;
        b.restitution = def->restitution;
        for (int i = 0; i < n && rc == SF_OK; ++i) {
            b.position = pos[i];
            b.angle = ang[i];
            b.user_data = (uint64_t)i;
            rc = sf_world_add_body(s->world, &b, &s->grains[i].id);
            if (rc != SF_OK)
                snprintf(s->error, sizeof s->error, "adding grain %d: %s", i,
                         sf_world_error(s->world));
            s->grains[i].p = pos[i];
        }
    }
    free(pos);
    free(ang);
    if (rc != SF_OK) {
        put_msg(msg, len, s->error);
        return rc;
    }
    s->in_world = n;
    sf_body_view view;
    rc = sf_world_find_body(s->world, s->grains[0].id, &view);
    if (rc != SF_OK) {
        set_error(s, rc, "reading grain 0 back from the engine");
        put_msg(msg, len, s->error);
        return rc;
    }
    s->mass = view.mass;
    return SF_OK;
}

int sf_silo_create(const sf_silo_def *def, sf_silo **out, char *msg, size_t msg_len)
{
    if (!out) {
        put_msg(msg, msg_len, "null output pointer");
        return SF_ERR_INVALID;
    }
    *out = NULL;
    int rc = sf_silo_def_check(def, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_silo *s = calloc(1, sizeof *s);
    if (!s) {
        put_msg(msg, msg_len, "out of memory");
        return SF_ERR_NOMEM;
    }
    s->def = *def;
    s->protocol = sf_protocol_for(def);
    sf_grain_geometry_make(def->sides, def->size_match, def->d, &s->geom);
    s->dt = sf_silo_def_dt(def);
    s->g = sf_gravity_magnitude(def);
    s->half_width = 0.5 * def->width * def->d;
    s->x_left = -0.5 * def->aperture * def->d;
    s->x_right = 0.5 * def->aperture * def->d;
    s->phase = SF_PHASE_SETTLE;
    s->open_time = -1.0;
    s->below_since = -1.0;
    s->gate = -1;
    const int n = def->grain_count;
    /* ceil without floating surprises: the smallest count whose fraction reaches stop_fraction */
    s->target = (int)ceil(def->stop_fraction * n - 1e-9 * n);
    if (s->target < 1)
        s->target = 1;
    if (s->target > n)
        s->target = n;
    s->grains = calloc((size_t)n, sizeof *s->grains);
    s->exits = calloc((size_t)n, sizeof *s->exits);
    s->exit_capacity = n;
    s->exit_tail = n;
    /* Reinjection draws from its own stream of the run's seed ("Reinject"). */
    sf_rng_seed(&s->rng, def->seed ^ 0x5265696e6a656374ull);
    s->pending = calloc((size_t)n, sizeof *s->pending);
    s->doomed = calloc((size_t)n, sizeof *s->doomed);
    if (!s->grains || !s->exits || !s->pending || !s->doomed) {
        sf_silo_destroy(s);
        put_msg(msg, msg_len, "out of memory");
        return SF_ERR_NOMEM;
    }
    for (int i = 0; i < n; ++i)
        s->grains[i].id = -1;
    rc = build(s, def->seed, msg, msg_len);
    if (rc != SF_OK) {
        sf_silo_destroy(s);
        return rc;
    }
    *out = s;
    return SF_OK;
}

void sf_silo_destroy(sf_silo *s)
{
    if (!s)
        return;
    sf_world_destroy(s->world);
    free(s->grains);
    free(s->exits);
    free(s->avalanches);
    free(s->pending);
    free(s->doomed);
    free(s);
}

int sf_silo_open(sf_silo *s)
{
    if (s->phase != SF_PHASE_SETTLE)
        return set_error(s, SF_ERR_INVALID, "the outlet is already open (phase %s)",
                         sf_phase_name(s->phase));
    int rc = sf_world_remove_body(s->world, s->gate);
    if (rc != SF_OK)
        return set_error(s, rc, "removing the gate: %s", sf_world_error(s->world));
    s->gate = -1;
    const double d = s->def.d, hw = s->half_width, tb = SF_SILO_BASE_THICKNESS * d,
                 tw = SF_SILO_WALL_THICKNESS * d;
    sf_body_id id;
    if ((rc = add_box(s, -hw - tw, s->x_left, -tb, 0.0, &id)) != SF_OK ||
        (rc = add_box(s, s->x_right, hw + tw, -tb, 0.0, &id)) != SF_OK)
        return set_error(s, rc, "building the base beside the outlet: %s",
                         sf_world_error(s->world));
    s->held = false;
    s->phase = SF_PHASE_DISCHARGE;
    if (s->def.world.sleep)
        sf_world_set_sleep(s->world, true);
    if (s->open_time < 0.0)
        s->open_time = s->time;
    s->opened_at = s->time;
    s->exits_at_open = s->exit_count;
    s->last_exit_time = s->time;
    return SF_OK;
}

/* Exits in the array: the head (ranks below grain_count) and the tail held after it. */
static int exits_held(const sf_silo *s)
{
    const int head = s->def.grain_count;
    return s->exit_count <= head ? s->exit_count : head + (s->exit_count - s->exit_tail);
}

static int cmp_exit(const void *a, const void *b)
{
    const sf_exit_event *x = a, *y = b;
    if (x->t != y->t)
        return x->t < y->t ? -1 : 1;
    return (x->grain > y->grain) - (x->grain < y->grain);
}

/*
 * Follows every grain over the last step: crossings of the base line, escapes, removal. Only the
 * bodies the engine says may have moved are read: the others (grains held asleep) kept their
 * position and a zero velocity, as they had when last read, and add nothing to the energy.
 */
static int observe(sf_silo *s, double t_prev)
{
    const sf_silo_def *def = &s->def;
    const int *moved = NULL;
    const int nmoved = sf_world_moved_bodies(s->world, &moved);
    const int nb = nmoved >= 0 ? nmoved : sf_world_body_count(s->world);
    const double depth = -def->removal_depth * def->d;
    const bool open = s->phase == SF_PHASE_DISCHARGE;
    int npending = 0, ndoomed = 0;
    double ke = 0.0;
    for (int j = 0; j < nb; ++j) {
        const int k = nmoved >= 0 ? moved[j] : j;
        sf_body_motion b;
        if (sf_world_get_motion(s->world, k, &b) != SF_OK || b.is_static ||
            b.user_data >= (uint64_t)def->grain_count)
            continue;
        const int i = (int)b.user_data;
        grain *gr = &s->grains[i];
        ke += 0.5 * b.mass * (b.velocity.x * b.velocity.x + b.velocity.y * b.velocity.y) +
              0.5 * b.inertia * b.angular_velocity * b.angular_velocity;
        const sf_vec2 p = b.position;
        if (gr->state == GRAIN_IN) {
            if (gr->p.y >= 0.0 && p.y < 0.0) {
                const double f = gr->p.y / (gr->p.y - p.y);
                const double xc = gr->p.x + f * (p.x - gr->p.x);
                if (open && xc >= s->x_left && xc <= s->x_right) {
                    sf_exit_event *e = &s->pending[npending++];
                    e->grain = i;
                    e->t = t_prev + f * s->dt - s->open_time;
                    e->x = xc;
                    e->vx = gr->v.x + f * (b.velocity.x - gr->v.x);
                    e->vy = gr->v.y + f * (b.velocity.y - gr->v.y);
                    e->omega = gr->omega + f * (b.angular_velocity - gr->omega);
                    e->mass = b.mass;
                    gr->state = GRAIN_EXITED;
                } else {
                    /* through the base beside the outlet, or through the closed gate */
                    gr->state = GRAIN_ESCAPED;
                    s->escaped_count++;
                }
            } else if (p.x < -s->half_width || p.x > s->half_width) {
                gr->state = GRAIN_ESCAPED;
                s->escaped_count++;
            }
        }
        gr->p = p;
        gr->v = b.velocity;
        gr->omega = b.angular_velocity;
        if (p.y < depth)
            s->doomed[ndoomed++] = b.id;
    }
    s->ke = ke;
    const int held = exits_held(s);
    if (npending > 0 && held + npending > s->exit_capacity) {
        int cap = 2 * s->exit_capacity;
        if (cap < held + npending)
            cap = held + npending;
        sf_exit_event *grown = realloc(s->exits, (size_t)cap * sizeof *grown);
        if (!grown)
            return set_error(s, SF_ERR_NOMEM, "out of memory recording %d exits", cap);
        s->exits = grown;
        s->exit_capacity = cap;
    }
    if (npending > 0) {
        qsort(s->pending, (size_t)npending, sizeof *s->pending, cmp_exit);
        memcpy(s->exits + held, s->pending, (size_t)npending * sizeof *s->pending);
        s->exit_count += npending;
        s->last_exit_time = s->open_time + s->pending[npending - 1].t;
        s->last_exit_t = s->pending[npending - 1].t;
    }
    for (int k = 0; k < ndoomed; ++k) {
        sf_body_view b;
        int rc = sf_world_find_body(s->world, s->doomed[k], &b);
        if (rc == SF_OK)
            rc = sf_world_remove_body(s->world, s->doomed[k]);
        if (rc != SF_OK)
            return set_error(s, rc, "removing grain body %d: %s", (int)s->doomed[k],
                             sf_world_error(s->world));
        s->grains[b.user_data].id = -1;
        s->in_world--;
    }
    return SF_OK;
}

int sf_silo_iterate(sf_silo *s)
{
    const double t_prev = s->time;
    int rc = sf_world_step(s->world, s->dt);
    if (rc != SF_OK) {
        s->failed = rc;
        return set_error(s, rc, "engine %s failed at step %ld (t = %.6g s, %s): %s",
                         sf_engine_name(s->def.engine), s->steps + 1, t_prev + s->dt,
                         sf_phase_name(s->phase), sf_world_error(s->world));
    }
    s->steps++;
    if (s->phase == SF_PHASE_SETTLE)
        s->settle_steps++;
    /* A product, not a running sum, so that times are exact multiples of dt. */
    s->time = (double)s->steps * s->dt;
    rc = observe(s, t_prev);
    if (rc != SF_OK)
        s->failed = rc;
    return rc;
}

int sf_silo_step(sf_silo *s)
{
    if (s->failed)
        return s->failed;
    if (s->phase == SF_PHASE_DONE)
        return set_error(s, SF_ERR_INVALID, "the discharge has already ended (%s)",
                         sf_end_reason_name(s->end));
    int rc;
    /* A held opening happens now, exactly where an unheld one would have happened: after the
     * step that met the criterion, before the next. */
    if (s->held && (rc = sf_silo_open(s)) != SF_OK) {
        s->failed = rc;
        return rc;
    }
    if (s->protocol->act && (rc = s->protocol->act(s)) != SF_OK) {
        s->failed = rc;
        return rc;
    }
    if ((rc = sf_silo_iterate(s)) != SF_OK)
        return rc;
    if ((rc = s->protocol->test(s)) != SF_OK)
        s->failed = rc;
    return rc;
}

void sf_silo_hold_open(sf_silo *s, bool hold)
{
    s->hold_open = hold;
}
bool sf_silo_held(const sf_silo *s)
{
    return s->held;
}

int sf_silo_set_aperture(sf_silo *s, double aperture)
{
    if (s->phase != SF_PHASE_SETTLE)
        return set_error(s, SF_ERR_INVALID, "silo.aperture can change only before opening");
    sf_silo_def def = s->def;
    def.aperture = aperture;
    char msg[sizeof s->error];
    const int rc = sf_silo_def_check(&def, msg, sizeof msg);
    if (rc != SF_OK)
        return set_error(s, rc, "%s", msg);
    /* The closed base is one piece, so nothing in the world depends on the aperture yet. */
    s->def.aperture = aperture;
    s->x_left = -0.5 * aperture * def.d;
    s->x_right = 0.5 * aperture * def.d;
    return SF_OK;
}

int sf_silo_set_grain_state(sf_silo *s, int grain_index, sf_vec2 position, double angle,
                            sf_vec2 velocity, double angular_velocity)
{
    if (grain_index < 0 || grain_index >= s->def.grain_count)
        return set_error(s, SF_ERR_INVALID, "grain %d; allowed 0..%d", grain_index,
                         s->def.grain_count - 1);
    grain *gr = &s->grains[grain_index];
    if (gr->id < 0)
        return set_error(s, SF_ERR_NOT_FOUND, "grain %d has been removed", grain_index);
    const int rc =
        sf_world_set_body_state(s->world, gr->id, position, angle, velocity, angular_velocity);
    if (rc != SF_OK)
        return set_error(s, rc, "setting grain %d: %s", grain_index, sf_world_error(s->world));
    /* The move is not a motion across the base line: start the crossing test from here. */
    gr->p = position;
    gr->v = velocity;
    gr->omega = angular_velocity;
    return SF_OK;
}

const sf_silo_def *sf_silo_get_def(const sf_silo *s)
{
    return &s->def;
}
const sf_grain_geometry *sf_silo_grain(const sf_silo *s)
{
    return &s->geom;
}
double sf_silo_grain_mass(const sf_silo *s)
{
    return s->mass;
}
double sf_silo_dt(const sf_silo *s)
{
    return s->dt;
}
sf_phase sf_silo_phase(const sf_silo *s)
{
    return s->phase;
}
sf_end_reason sf_silo_end_reason(const sf_silo *s)
{
    return s->end;
}
double sf_silo_time(const sf_silo *s)
{
    return s->time;
}
double sf_silo_open_time(const sf_silo *s)
{
    return s->open_time;
}
bool sf_silo_settle_forced(const sf_silo *s)
{
    return s->settle_forced;
}
long sf_silo_steps(const sf_silo *s)
{
    return s->steps;
}
long sf_silo_settle_steps(const sf_silo *s)
{
    return s->settle_steps;
}
double sf_silo_kinetic_energy(const sf_silo *s)
{
    return s->ke;
}
int sf_silo_exit_count(const sf_silo *s)
{
    return s->exit_count;
}
int sf_silo_target_exits(const sf_silo *s)
{
    return s->target;
}
const sf_exit_event *sf_silo_exits(const sf_silo *s)
{
    return s->exits;
}
int sf_silo_exits_in_order(const sf_silo *s)
{
    const int head = s->def.grain_count;
    return s->exit_tail == head || s->exit_count < head ? s->exit_count : head;
}
const sf_exit_event *sf_silo_exit_at(const sf_silo *s, int rank)
{
    const int head = s->def.grain_count;
    if (rank < 0 || rank >= s->exit_count)
        return NULL;
    if (rank < head)
        return &s->exits[rank];
    return rank >= s->exit_tail ? &s->exits[head + (rank - s->exit_tail)] : NULL;
}
void sf_silo_release_exits(sf_silo *s, int upto)
{
    const int head = s->def.grain_count;
    if (upto > s->reinjected_upto && s->def.restart == SF_RESTART_LOCAL)
        upto = s->reinjected_upto; /* still to go back on top */
    if (upto > s->exit_count)
        upto = s->exit_count;
    /* Drop in chunks: a memmove of what is left for every 1024 exits released. */
    if (upto - s->exit_tail < 1024)
        return;
    const int keep = s->exit_count - upto;
    memmove(s->exits + head, s->exits + head + (upto - s->exit_tail),
            (size_t)keep * sizeof *s->exits);
    s->exit_tail = upto;
}
int sf_silo_escaped_count(const sf_silo *s)
{
    return s->escaped_count;
}
int sf_silo_grains_in_world(const sf_silo *s)
{
    return s->in_world;
}
const sf_world *sf_silo_world(const sf_silo *s)
{
    return s->world;
}
const char *sf_silo_error(const sf_silo *s)
{
    return s->error;
}

sf_body_id sf_silo_grain_body(const sf_silo *s, int grain_index)
{
    if (grain_index < 0 || grain_index >= s->def.grain_count)
        return -1;
    return s->grains[grain_index].id;
}

void sf_silo_outlet(const sf_silo *s, double *x_left, double *x_right)
{
    if (x_left)
        *x_left = s->x_left;
    if (x_right)
        *x_right = s->x_right;
}

/* ---- actions the protocols take (protocol.h) and their queries -------------------------- */

const char *const sf_restart_names[] = {"none", "local", "global", NULL};

const char *sf_avalanche_end_name(sf_avalanche_end e)
{
    switch (e) {
    case SF_AVALANCHE_CLOGGED:
        return "clogged";
    case SF_AVALANCHE_EMPTIED:
        return "emptied";
    case SF_AVALANCHE_TIME_LIMIT:
        return "time_limit";
    }
    return "unknown";
}

int sf_silo_avalanche_count(const sf_silo *s)
{
    return s->avalanche_count;
}
const sf_avalanche *sf_silo_avalanches(const sf_silo *s)
{
    return s->avalanches;
}

int sf_silo_record_avalanche(sf_silo *s, sf_avalanche_end end)
{
    if (s->avalanche_count == s->avalanche_capacity) {
        const int cap = s->avalanche_capacity ? 2 * s->avalanche_capacity : 64;
        sf_avalanche *grown = realloc(s->avalanches, (size_t)cap * sizeof *grown);
        if (!grown)
            return set_error(s, SF_ERR_NOMEM, "out of memory recording %d avalanches", cap);
        s->avalanches = grown;
        s->avalanche_capacity = cap;
    }
    const int size = s->exit_count - s->avalanche_exits0;
    sf_avalanche *a = &s->avalanches[s->avalanche_count++];
    memset(a, 0, sizeof *a); /* padding too: records compare byte for byte */
    a->size = size;
    a->start_time = s->avalanche_t0 - s->open_time;
    a->end_time = s->time - s->open_time;
    a->last_exit_time = size > 0 ? s->last_exit_t : a->start_time;
    a->restarted = s->restarted;
    a->triggers = s->triggers;
    a->end = end;
    s->flowing = false;
    return SF_OK;
}

int sf_silo_refill(sf_silo *s)
{
    /* The k-th refill's placement seed, drawn from the run's seed. */
    sf_rng r;
    sf_rng_seed(&r, s->def.seed + 0x9e3779b97f4a7c15ull * (uint64_t)(++s->refills));
    const uint64_t seed = sf_rng_next(&r);
    sf_world_destroy(s->world);
    s->world = NULL;
    s->gate = -1;
    for (int i = 0; i < s->def.grain_count; ++i)
        s->grains[i] = (grain){.id = -1};
    s->in_world = 0;
    char msg[sizeof s->error];
    int rc = build(s, seed, msg, sizeof msg);
    if (rc != SF_OK)
        return set_error(s, rc, "refill %d: %s", s->refills, msg);
    s->phase = SF_PHASE_SETTLE;
    s->held = false;
    s->below_since = -1.0;
    s->settle_start = s->time;
    return SF_OK;
}

/* A grain of the silo as an obstacle: centre and angle from the engine. */
typedef struct placed {
    sf_vec2 p;
    double angle;
} placed;

static bool grain_pose(const sf_silo *s, int i, placed *out)
{
    const grain *gr = &s->grains[i];
    sf_body_view b;
    if (gr->id < 0 || gr->state != GRAIN_IN || sf_world_find_body(s->world, gr->id, &b) != SF_OK)
        return false;
    out->p = b.position;
    out->angle = b.angle;
    return true;
}

int sf_silo_clear_line_grains(const sf_silo *s, int *out, int max)
{
    const int n = s->def.grain_count;
    placed *pose = malloc((size_t)n * sizeof *pose);
    bool *in = calloc((size_t)n, sizeof *in);
    int found = 0;
    if (pose && in) {
        for (int i = 0; i < n; ++i)
            in[i] = grain_pose(s, i, &pose[i]) && pose[i].p.y > 0.0;
        const sf_vec2 outlet = {0.5 * (s->x_left + s->x_right), 0.0};
        for (int i = 0; i < n; ++i) {
            if (!in[i])
                continue;
            bool clear = true;
            for (int j = 0; j < n && clear; ++j)
                if (j != i && in[j] &&
                    sf_grain_segment_meets(&s->geom, pose[j].p, pose[j].angle, pose[i].p, outlet))
                    clear = false;
            if (clear) {
                if (found < max)
                    out[found] = i;
                found++;
            }
        }
    } else {
        found = -1;
    }
    free(pose);
    free(in);
    return found;
}

static int uf_find(int *parent, int i)
{
    while (parent[i] != i) {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    return i;
}

/*
 * Marks the grains held by the walls or the base: those joined to a static body by a chain of
 * touching contacts (separation <= 0) of the last step. Grains in flight (reinjected grains
 * falling onto the column, grains bouncing off it) are not held. Returns false when out of
 * memory.
 */
static bool held_grains(const sf_silo *s, bool *held)
{
    const int n = s->def.grain_count;
    int max_id = 0;
    for (int i = 0; i < n; ++i)
        if (s->grains[i].id > max_id)
            max_id = (int)s->grains[i].id;
    int *parent = malloc((size_t)(n + 1) * sizeof *parent); /* node n: the walls and base */
    int *node = malloc((size_t)(max_id + 1) * sizeof *node); /* body id -> grain, else n */
    if (!parent || !node) {
        free(parent);
        free(node);
        return false;
    }
    for (int i = 0; i <= n; ++i)
        parent[i] = i;
    for (int k = 0; k <= max_id; ++k)
        node[k] = n;
    for (int i = 0; i < n; ++i)
        if (s->grains[i].id >= 0)
            node[s->grains[i].id] = i;
    const int nc = sf_world_contact_count(s->world);
    for (int k = 0; k < nc; ++k) {
        sf_contact_view c;
        if (sf_world_get_contact(s->world, k, &c) != SF_OK || c.point_count < 1)
            continue;
        double smin = c.separation[0];
        for (int p = 1; p < c.point_count; ++p)
            smin = fmin(smin, c.separation[p]);
        if (!(smin <= 0.0))
            continue;
        /* the walls, the base and the gate are not grains: they join node n */
        const int ia = c.body_a >= 0 && c.body_a <= max_id ? node[c.body_a] : n;
        const int ib = c.body_b >= 0 && c.body_b <= max_id ? node[c.body_b] : n;
        const int ra = uf_find(parent, ia), rb = uf_find(parent, ib);
        if (ra != rb)
            parent[ra < rb ? ra : rb] = ra < rb ? rb : ra; /* the larger index: n stays a root */
    }
    const int ground = uf_find(parent, n);
    for (int i = 0; i < n; ++i)
        held[i] = uf_find(parent, i) == ground;
    free(parent);
    free(node);
    return true;
}

double sf_silo_free_surface(const sf_silo *s)
{
    const double d = s->def.d, top = (s->def.height + SF_SILO_WALL_MARGIN) * d;
    const int layers = (int)ceil(top / d) + 1;
    const int n = s->def.grain_count;
    int *count = calloc((size_t)layers, sizeof *count);
    bool *held = malloc((size_t)(n > 0 ? n : 1) * sizeof *held);
    if (!count || !held || !held_grains(s, held)) {
        free(count);
        free(held);
        return top;
    }
    int highest = -1;
    for (int i = 0; i < n; ++i) {
        const grain *gr = &s->grains[i];
        if (gr->id < 0 || gr->state != GRAIN_IN || gr->p.y < 0.0 || !held[i])
            continue;
        int k = (int)floor(gr->p.y / d);
        if (k >= layers)
            k = layers - 1;
        count[k]++;
    }
    const double layer_area = 2.0 * s->half_width * d;
    for (int k = 0; k < layers; ++k)
        if (count[k] * s->geom.area >= SF_SILO_SURFACE_FRACTION * layer_area)
            highest = k;
    free(count);
    free(held);
    return highest < 0 ? 0.0 : (highest + 1) * d;
}

int sf_silo_reinject(sf_silo *s, const int *which, int count)
{
    const int n = s->def.grain_count;
    if (count <= 0)
        return SF_OK;
    for (int k = 0; k < count; ++k)
        if (which[k] < 0 || which[k] >= n || s->grains[which[k]].id < 0)
            return set_error(s, SF_ERR_INVALID, "reinjecting grain %d: not in the world",
                             which[k]);
    const double d = s->def.d, R = s->geom.circumradius, skin = sf_grain_skin(&s->geom, &s->def);
    const double gap = 2.0 * skin, hw = s->half_width;
    double lo = sf_silo_free_surface(s) + SF_SILO_REINJECT_GAP * d;
    double hi = lo + SF_SILO_REINJECT_BAND * d;
    bool *moving = calloc((size_t)n, sizeof *moving);
    placed *obst = malloc((size_t)(n + count) * sizeof *obst);
    if (!moving || !obst) {
        free(moving);
        free(obst);
        return set_error(s, SF_ERR_NOMEM, "out of memory reinjecting %d grains", count);
    }
    for (int k = 0; k < count; ++k)
        moving[which[k]] = true;
    /* Obstacles: the grains that stay, wherever they could touch the band (it only rises). */
    int nobst = 0;
    for (int i = 0; i < n; ++i) {
        placed p;
        if (!moving[i] && grain_pose(s, i, &p) && p.p.y + 2.0 * R + gap >= lo)
            obst[nobst++] = p;
    }
    /* Grains go in whole below the top of the walls: above it they would fall out of the silo. */
    const double wall_top = (s->def.height + SF_SILO_WALL_MARGIN) * d, lo0 = lo;
    int rc = SF_OK;
    for (int k = 0; k < count && rc == SF_OK; ++k) {
        bool done = false;
        for (int raise = 0; raise <= SF_SILO_REINJECT_RAISES && !done && lo < wall_top;
             ++raise) {
            for (int attempt = 0; attempt < SF_SILO_REINJECT_ATTEMPTS && !done; ++attempt) {
                const double a = 2.0 * M_PI * sf_rng_uniform(&s->rng);
                const double ux = sf_rng_uniform(&s->rng), uy = sf_rng_uniform(&s->rng);
                sf_vec2 blo, bhi;
                sf_grain_bounds(&s->geom, a, &blo, &bhi);
                const double cx_lo = -hw + skin - blo.x, cx_hi = hw - skin - bhi.x;
                const double cy_lo = lo - blo.y, cy_hi = fmin(hi, wall_top) - bhi.y;
                if (!(cx_hi > cx_lo) || !(cy_hi > cy_lo))
                    continue;
                const sf_vec2 c = {cx_lo + ux * (cx_hi - cx_lo), cy_lo + uy * (cy_hi - cy_lo)};
                bool clash = false;
                for (int j = 0; j < nobst && !clash; ++j)
                    clash = sf_grains_closer(&s->geom, c, a, obst[j].p, obst[j].angle, gap);
                if (clash)
                    continue;
                grain *gr = &s->grains[which[k]];
                rc = sf_world_set_body_state(s->world, gr->id, c, a, (sf_vec2){0.0, 0.0}, 0.0);
                if (rc != SF_OK) {
                    rc = set_error(s, rc, "reinjecting grain %d: %s", which[k],
                                   sf_world_error(s->world));
                    break;
                }
                gr->p = c;
                gr->v = (sf_vec2){0.0, 0.0};
                gr->omega = 0.0;
                gr->state = GRAIN_IN;
                obst[nobst++] = (placed){c, a};
                done = true;
            }
            if (!done && rc == SF_OK) { /* no room: the band moves up by its height */
                lo = hi;
                hi = lo + SF_SILO_REINJECT_BAND * d;
            }
        }
        if (!done && rc == SF_OK && hi >= wall_top)
            rc = set_error(s, SF_ERR_INVALID,
                           "reinjection found no room for grain %d between %.4g d above the base "
                           "(1 d above the free surface) and the top of the walls at %.4g d "
                           "(silo.height %g d + %g d): the column stands too high in this silo "
                           "for local restarts; raise silo.height or lower grains.count",
                           which[k], lo0 / d, wall_top / d, s->def.height, SF_SILO_WALL_MARGIN);
        else if (!done && rc == SF_OK)
            rc = set_error(s, SF_ERR_INVALID,
                           "reinjection found no room for grain %d up to %.4g d above the base",
                           which[k], hi / d);
    }
    free(moving);
    free(obst);
    return rc;
}
