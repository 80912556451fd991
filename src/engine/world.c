/* The public world: input validation, ids and dispatch to a back end. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "backend.h"

struct sf_world {
    sf_engine_kind kind;
    const sf_backend *ops;
    void *impl;
    sf_body_id next_id;
    bool broken; /* state turned non-finite; further steps are refused */
    char error[256];
};

const char *sf_engine_name(sf_engine_kind kind)
{
    switch (kind) {
    case SF_ENGINE_NATIVE: return "native";
    case SF_ENGINE_BOX2D: return "box2d";
    }
    return "unknown";
}

int sf_engine_parse(const char *name, sf_engine_kind *out)
{
    if (name && strcmp(name, "native") == 0) {
        *out = SF_ENGINE_NATIVE;
        return SF_OK;
    }
    if (name && strcmp(name, "box2d") == 0) {
        *out = SF_ENGINE_BOX2D;
        return SF_OK;
    }
    return SF_ERR_INVALID;
}

bool sf_engine_available(sf_engine_kind kind)
{
    if (kind == SF_ENGINE_NATIVE)
        return true;
#ifdef SILOFLOW_HAVE_BOX2D
    if (kind == SF_ENGINE_BOX2D)
        return true;
#endif
    return false;
}

static const sf_backend *backend_of(sf_engine_kind kind)
{
    switch (kind) {
    case SF_ENGINE_NATIVE: return &sf_native_backend;
#ifdef SILOFLOW_HAVE_BOX2D
    case SF_ENGINE_BOX2D: return &sf_box2d_backend;
#else
    case SF_ENGINE_BOX2D: return NULL;
#endif
    }
    return NULL;
}

static int set_error(sf_world *w, int status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(w->error, sizeof w->error, fmt, ap);
    va_end(ap);
    return status;
}

static void put_msg(char *msg, size_t len, const char *text)
{
    if (msg && len > 0)
        snprintf(msg, len, "%s", text);
}

static int check_world_def(const sf_world_def *d, char *msg, size_t len)
{
    char buf[200];
#define REQUIRE(cond, ...)                                                                        \
    do {                                                                                          \
        if (!(cond)) {                                                                            \
            snprintf(buf, sizeof buf, __VA_ARGS__);                                               \
            put_msg(msg, len, buf);                                                               \
            return SF_ERR_INVALID;                                                                \
        }                                                                                         \
    } while (0)
    if (!isfinite(d->gravity.x) || !isfinite(d->gravity.y) || !isfinite(d->contact_hz) ||
        !isfinite(d->contact_damping) || !isfinite(d->max_push_speed) ||
        !isfinite(d->restitution_threshold) || !isfinite(d->speculative_distance) ||
        !isfinite(d->polygon_radius) || !isfinite(d->cell_size) ||
        !isfinite(d->sleep_speed) || !isfinite(d->sleep_time) || !isfinite(d->reuse_distance)) {
        put_msg(msg, len, "world parameters must be finite");
        return SF_ERR_NONFINITE;
    }
    REQUIRE(d->substeps >= 1 && d->substeps <= 1000, "substeps %d; allowed 1..1000", d->substeps);
    REQUIRE(d->relax_iterations >= 0 && d->relax_iterations <= 1000,
            "relax_iterations %d; allowed 0..1000", d->relax_iterations);
    REQUIRE(d->contact_hz > 0.0, "contact_hz %g; allowed > 0", d->contact_hz);
    REQUIRE(d->contact_damping >= 0.0, "contact_damping %g; allowed >= 0", d->contact_damping);
    REQUIRE(d->max_push_speed > 0.0, "max_push_speed %g; allowed > 0", d->max_push_speed);
    REQUIRE(d->restitution_threshold >= 0.0, "restitution_threshold %g; allowed >= 0",
            d->restitution_threshold);
    REQUIRE(d->speculative_distance >= 0.0, "speculative_distance %g; allowed >= 0",
            d->speculative_distance);
    REQUIRE(d->polygon_radius >= 0.0, "polygon_radius %g; allowed >= 0", d->polygon_radius);
    REQUIRE(d->velocity_iterations >= 1 && d->velocity_iterations <= 1000,
            "velocity_iterations %d; allowed 1..1000", d->velocity_iterations);
    REQUIRE(d->position_iterations >= 0 && d->position_iterations <= 1000,
            "position_iterations %d; allowed 0..1000", d->position_iterations);
    REQUIRE(d->cell_size >= 0.0, "cell_size %g; allowed >= 0 (0 = automatic)", d->cell_size);
    REQUIRE(d->sleep_speed > 0.0, "sleep_speed %g; allowed > 0", d->sleep_speed);
    REQUIRE(d->sleep_time > 0.0, "sleep_time %g; allowed > 0", d->sleep_time);
    REQUIRE(d->reuse_distance >= 0.0, "reuse_distance %g; allowed >= 0 (0 = off)",
            d->reuse_distance);
    REQUIRE(d->threads >= 1 && d->threads <= SF_MAX_THREADS, "threads %d; allowed 1..%d",
            d->threads, SF_MAX_THREADS);
#undef REQUIRE
    return SF_OK;
}

int sf_world_create(sf_engine_kind kind, const sf_world_def *def, sf_world **out, char *msg,
                    size_t msg_len)
{
    if (!out) {
        put_msg(msg, msg_len, "null output pointer");
        return SF_ERR_INVALID;
    }
    *out = NULL;
    const sf_backend *ops = backend_of(kind);
    if (!ops) {
        put_msg(msg, msg_len, kind == SF_ENGINE_BOX2D
                                  ? "the box2d engine was not built (install libbox2d-dev and rebuild)"
                                  : "unknown engine");
        return kind == SF_ENGINE_BOX2D ? SF_ERR_UNSUPPORTED : SF_ERR_INVALID;
    }
    const sf_world_def d = def ? *def : sf_default_world_def();
    int rc = check_world_def(&d, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_world *w = calloc(1, sizeof *w);
    if (!w) {
        put_msg(msg, msg_len, "out of memory");
        return SF_ERR_NOMEM;
    }
    w->kind = kind;
    w->ops = ops;
    rc = ops->create(&d, &w->impl, msg, msg_len);
    if (rc != SF_OK) {
        free(w);
        return rc;
    }
    *out = w;
    return SF_OK;
}

void sf_world_destroy(sf_world *w)
{
    if (!w)
        return;
    w->ops->destroy(w->impl);
    free(w);
}

sf_engine_kind sf_world_engine(const sf_world *w) { return w->kind; }
const char *sf_world_error(const sf_world *w) { return w->error; }

int sf_world_add_body(sf_world *w, const sf_body_def *def, sf_body_id *id)
{
    if (id)
        *id = -1;
    sf_valid_body vb;
    int rc = sf_validate_body(def, &vb, w->error, sizeof w->error);
    if (rc != SF_OK)
        return rc;
    if (w->next_id == INT32_MAX)
        return set_error(w, SF_ERR_INVALID, "body ids exhausted");
    const sf_body_id nid = w->next_id;
    rc = w->ops->add_body(w->impl, &vb, nid, w->error, sizeof w->error);
    if (rc != SF_OK)
        return rc;
    w->next_id++;
    if (id)
        *id = nid;
    return SF_OK;
}

int sf_world_remove_body(sf_world *w, sf_body_id id)
{
    const int rc = w->ops->remove_body(w->impl, id);
    if (rc != SF_OK)
        return set_error(w, rc, "no body with id %d", (int)id);
    return SF_OK;
}

int sf_world_step(sf_world *w, double dt)
{
    if (w->broken)
        return set_error(w, SF_ERR_NONFINITE,
                         "the world state is non-finite since an earlier step; refusing to step");
    if (!isfinite(dt))
        return set_error(w, SF_ERR_NONFINITE, "time step %g is not finite", dt);
    if (!(dt > 0.0))
        return set_error(w, SF_ERR_INVALID, "time step %g; allowed > 0", dt);
    const int rc = w->ops->step(w->impl, dt, w->error, sizeof w->error);
    if (rc == SF_ERR_NONFINITE)
        w->broken = true;
    return rc;
}

int sf_world_body_count(const sf_world *w) { return w->ops->body_count(w->impl); }

int sf_world_get_body(const sf_world *w, int index, sf_body_view *out)
{
    return w->ops->get_body(w->impl, index, out);
}

int sf_world_get_motion(const sf_world *w, int index, sf_body_motion *out)
{
    if (w->ops->get_motion)
        return w->ops->get_motion(w->impl, index, out);
    sf_body_view b;
    const int rc = w->ops->get_body(w->impl, index, &b);
    if (rc != SF_OK)
        return rc;
    *out = (sf_body_motion){.id = b.id,
                            .is_static = b.is_static,
                            .asleep = b.asleep,
                            .position = b.position,
                            .angle = b.angle,
                            .velocity = b.velocity,
                            .angular_velocity = b.angular_velocity,
                            .mass = b.mass,
                            .inertia = b.inertia,
                            .user_data = b.user_data};
    return SF_OK;
}

int sf_world_find_body(const sf_world *w, sf_body_id id, sf_body_view *out)
{
    return w->ops->find_body(w->impl, id, out);
}

int sf_world_set_body_state(sf_world *w, sf_body_id id, sf_vec2 p, double angle, sf_vec2 v,
                            double omega)
{
    if (!isfinite(p.x) || !isfinite(p.y) || !isfinite(angle) || !isfinite(v.x) || !isfinite(v.y) ||
        !isfinite(omega))
        return set_error(w, SF_ERR_NONFINITE, "body state is not finite");
    const int rc = w->ops->set_body_state(w->impl, id, p, angle, v, omega);
    if (rc == SF_ERR_NOT_FOUND)
        return set_error(w, rc, "no body with id %d", (int)id);
    if (rc == SF_ERR_INVALID)
        return set_error(w, rc, "body %d is static", (int)id);
    return rc;
}

int sf_world_wake_body(sf_world *w, sf_body_id id)
{
    if (id < 0)
        return set_error(w, SF_ERR_NOT_FOUND, "no body with id %d", (int)id);
    sf_body_view b;
    if (w->ops->find_body(w->impl, id, &b) != SF_OK)
        return set_error(w, SF_ERR_NOT_FOUND, "no body with id %d", (int)id);
    return w->ops->wake ? w->ops->wake(w->impl, id) : SF_OK;
}

void sf_world_wake_all(sf_world *w)
{
    if (w->ops->wake)
        w->ops->wake(w->impl, -1);
}

void sf_world_set_sleep(sf_world *w, bool on)
{
    if (w->ops->set_sleep)
        w->ops->set_sleep(w->impl, on);
}

int sf_world_moved_bodies(const sf_world *w, const int **indices)
{
    *indices = NULL;
    return w->ops->moved_bodies ? w->ops->moved_bodies(w->impl, indices) : -1;
}

int sf_world_sleeping_count(const sf_world *w)
{
    return w->ops->sleeping_count ? w->ops->sleeping_count(w->impl) : 0;
}

int sf_world_contact_count(const sf_world *w) { return w->ops->contact_count(w->impl); }

int sf_world_get_contact(const sf_world *w, int index, sf_contact_view *out)
{
    return w->ops->get_contact(w->impl, index, out);
}

static uint64_t fnv_bytes(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; ++i) {
        h ^= b[i];
        h *= 1099511628211ull;
    }
    return h;
}

uint64_t sf_world_state_hash(const sf_world *w)
{
    uint64_t h = 1469598103934665603ull;
    const int n = sf_world_body_count(w);
    for (int i = 0; i < n; ++i) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK)
            continue;
        const double s[6] = {b.position.x, b.position.y, b.angle, b.velocity.x, b.velocity.y,
                             b.angular_velocity};
        h = fnv_bytes(h, &b.id, sizeof b.id);
        h = fnv_bytes(h, s, sizeof s);
    }
    return h;
}

sf_step_profile sf_world_profile(const sf_world *w) { return w->ops->profile(w->impl); }

const char *sf_profile_phase_name(int k)
{
    static const char *const names[SF_PROFILE_PHASES] = {
        "contacts", "bodies", "grid", "pairs", "merge", "walls",
        "color", "schedule", "fill", "substeps", "finish", "sleep_check"};
    return k >= 0 && k < SF_PROFILE_PHASES ? names[k] : "?";
}

sf_body_def sf_default_body_def(void)
{
    sf_body_def d;
    memset(&d, 0, sizeof d);
    d.type = SF_SHAPE_DISK;
    d.radius = 0.5;
    d.density = 1.0;
    d.friction = 0.5;
    d.restitution = 0.0;
    return d;
}

sf_world_def sf_default_world_def(void)
{
    /* Chosen by measurement on the standard silo scene: docs/engine.md gives the figures. */
    sf_world_def d;
    memset(&d, 0, sizeof d);
    d.gravity = (sf_vec2){0.0, -9.81};
    d.substeps = 5;
    d.relax_iterations = 1;
    d.contact_hz = 150.0;
    d.contact_damping = 10.0;
    d.max_push_speed = 3.0;
    d.restitution_threshold = 1.0;
    d.speculative_distance = 0.02;
    d.polygon_radius = 0.01;
    d.velocity_iterations = 20;
    d.position_iterations = 8;
    d.cell_size = 0.0;
    d.sleep = false;
    d.sleep_speed = 0.01;
    d.sleep_time = 0.5;
    d.reuse_distance = 0.005;
    d.threads = 1;
    return d;
}
