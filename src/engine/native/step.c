/*
 * The native engine's step pipeline and its back-end table:
 * body bounds -> broad phase and manifolds (once per step) -> soft-step solve -> checks.
 */
#define _GNU_SOURCE /* sincos */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "native.h"

/* Bodies from which a world with a pool steps on all its threads. */
enum { NV_PARALLEL_BODIES = 500 };

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void nv_tick(nv_world *w, enum nv_phase phase)
{
    const double t = now();
    w->profile.phase[phase] += t - w->tick;
    if (w->pool)
        w->profile.wait[phase] += nv_pool_take_wait(w->pool);
    w->tick = t;
}

static int native_create(const sf_world_def *def, void **impl, char *msg, size_t msg_len)
{
    nv_world *w = calloc(1, sizeof *w);
    if (!w) {
        snprintf(msg, msg_len, "out of memory creating a native world");
        return SF_ERR_NOMEM;
    }
    w->def = *def;
    w->threads = 1;
    if (def->threads > 1 && !(w->pool = nv_pool_create(def->threads))) {
        snprintf(msg, msg_len, "could not start %d threads for a native world", def->threads);
        free(w);
        return SF_ERR_NOMEM;
    }
    *impl = w;
    return SF_OK;
}

static void native_destroy(void *impl)
{
    nv_world *w = impl;
    if (!w)
        return;
    void *arrays[] = {w->id, w->type, w->is_static, w->px, w->py, w->angle, w->mass,
                      w->inertia, w->area, w->radius, w->friction, w->restitution, w->user,
                      w->half_extents, w->p1, w->p2, w->vert_off, w->vert_count, w->state,
                      w->cos_a, w->sin_a, w->margin, w->box, w->asleep, w->rest_time, w->imbalance, w->active, w->adj_start, w->adj, w->queue, w->local, w->local_n, w->world_v, w->world_n,
                      w->contacts, w->memos, w->prev, w->prev_memos, w->wide, w->extra, w->dead, w->new_index, w->color_order, w->body_colors, w->prev_head, w->prev_next, w->prev_b, w->index_scratch, w->grid.cell_start,
                      w->grid.entries, w->grid.fill, w->grid.tawake, w->grid.big, w->grid.small,
                      w->grid.cell_of_small, w->grid.sbox, w->grid.awake, w->grid.band, w->grid.row_band};
    for (size_t k = 0; k < sizeof arrays / sizeof arrays[0]; ++k)
        free(arrays[k]);
    nv_pool_destroy(w->pool);
    void *sb[] = {w->sb.chunk_start, w->sb.chunk_two, w->sb.group_q, w->sb.seg,
                  w->sb.member, w->sb.chunk_first, w->sb.chunk_owner, w->sb.cut,
                  w->sb.tcount};
    for (size_t k = 0; k < sizeof sb / sizeof sb[0]; ++k)
        free(sb[k]);
    for (int t = 0; t < SF_MAX_THREADS; ++t) {
        free(w->sb.used[t]);
        free(w->found[t].c);
        free(w->found[t].m);
    }
    free(w);
}

/*
 * Rotations, world vertices and bounding boxes for this step. A body's reach is half the
 * speculative distance plus how far it can move in the step, so a pair is kept whenever the two
 * could meet before the next narrow phase, however fast they move.
 */
static void prepare_bodies(void *arg, int t)
{
    nv_world *w = arg;
    const double dt = w->dt;
    const double half_spec = 0.5 * w->def.speculative_distance;
    const double skin = w->def.polygon_radius;
    const double g = hypot(w->def.gravity.x, w->def.gravity.y);
    int i0, i1;
    nv_split(w->n, t, w->threads, &i0, &i1);
    for (int i = i0; i < i1; ++i) {
        double *b = w->box + 4 * i;
        if (w->is_static[i]) {
            w->margin[i] = half_spec;
            const sf_vec2 *v = w->world_v + w->vert_off[i];
            double lx = INFINITY, ly = INFINITY, hx = -INFINITY, hy = -INFINITY;
            for (int k = 0; k < w->vert_count[i]; ++k) {
                lx = fmin(lx, v[k].x);
                ly = fmin(ly, v[k].y);
                hx = fmax(hx, v[k].x);
                hy = fmax(hy, v[k].y);
            }
            b[0] = lx - half_spec;
            b[1] = ly - half_spec;
            b[2] = hx + half_spec;
            b[3] = hy + half_spec;
            continue;
        }
        if (w->asleep[i])
            continue; /* held: vertices and box stay as they were when it fell asleep */
        const nv_state *s = &w->state[i];
        double r = w->radius[i];
        if (w->type[i] == SF_SHAPE_POLYGON) {
            sincos(w->angle[i], &w->sin_a[i], &w->cos_a[i]);
            nv_update_world_vertices(w, i);
            r += skin;
        }
        const double speed = sqrt(s->vx * s->vx + s->vy * s->vy) + fabs(s->w) * w->radius[i];
        const double m = half_spec + dt * (speed + g * dt);
        w->margin[i] = m;
        b[0] = w->px[i] - r - m;
        b[1] = w->py[i] - r - m;
        b[2] = w->px[i] + r + m;
        b[3] = w->py[i] + r + m;
    }
}

static int check_finite(const nv_world *w, char *msg, size_t msg_len)
{
    for (int i = 0; i < w->n; ++i) {
        const nv_state *s = &w->state[i];
        if (isfinite(w->px[i]) && isfinite(w->py[i]) && isfinite(w->angle[i]) && isfinite(s->vx) &&
            isfinite(s->vy) && isfinite(s->w))
            continue;
        snprintf(msg, msg_len,
                 "native step: body %d became non-finite (position (%g, %g), angle %g, "
                 "velocity (%g, %g), angular velocity %g)",
                 (int)w->id[i], w->px[i], w->py[i], w->angle[i], s->vx, s->vy, s->w);
        return SF_ERR_NONFINITE;
    }
    return SF_OK;
}

static int native_step(void *impl, double dt, char *msg, size_t msg_len)
{
    nv_world *w = impl;
    const double t0 = now();
    const unsigned bar0 = w->pool ? nv_pool_barriers(w->pool) : 0;
    w->profile = (sf_step_profile){0};
    w->tick = t0;
    /* Below a few hundred bodies a step is too short to share: the barriers would cost more
     * than they save. The result is the same either way. */
    w->threads = w->n >= NV_PARALLEL_BODIES ? nv_pool_threads(w->pool) : 1;
    /*
     * A quiet world: nothing was awake in the last step, nothing woke at its end and nothing
     * changed since. This step then repeats the last one exactly: the same kept contacts with
     * the same impulses, nothing to collide or solve, the same balance of every sleeper. Only
     * the steps' checks run.
     */
    const int quiet = w->quiet && w->moved_valid && dt == w->dt;
    w->quiet = 0;
    w->dt = dt;
    w->gravity_norm = hypot(w->def.gravity.x, w->def.gravity.y);
    w->h = dt / w->def.substeps;
    w->moved_valid = 0;
    int rc = quiet ? nv_keep_contacts(w) : nv_begin_contacts(w);
    nv_tick(w, NV_PH_CONTACTS);
    nv_list_active(w);
    nv_run(w, prepare_bodies, w); /* per body: split among the threads */
    nv_tick(w, NV_PH_BODIES);
    /* With nothing awake, every pair is between bodies that do not move: nothing to find. */
    if (rc == SF_OK && w->nactive > 0)
        rc = nv_find_pairs(w);
    if (rc != SF_OK) {
        snprintf(msg, msg_len, "native step: out of memory growing the contact buffers");
        return rc;
    }
    const double t1 = now();
    /* With nothing awake every contact is kept: nothing to solve. */
    if (w->nactive > 0) {
        rc = nv_solve(w, dt);
        if (rc != SF_OK) {
            snprintf(msg, msg_len, "native step: out of memory growing the constraint buffers");
            return rc;
        }
        nv_finish_contacts(w);
    }
    nv_tick(w, NV_PH_FINISH);
    const int asleep = w->nsleeping;
    if (w->def.sleep && !quiet)
        nv_update_sleep(w);
    w->quiet = w->def.sleep && w->nactive == 0 && w->nsleeping == asleep;
    const double t2 = now();
    w->last_h = w->h;
    rc = check_finite(w, msg, msg_len);
    nv_tick(w, NV_PH_SLEEP_CHECK);
    w->profile.collide = t1 - t0;
    w->profile.solve = t2 - t1;
    w->profile.total = t2 - t0;
    w->profile.barriers = w->pool ? (int)(nv_pool_barriers(w->pool) - bar0) : 0;
    w->moved_valid = rc == SF_OK;
    return rc;
}

static sf_step_profile native_profile(const void *impl) { return ((const nv_world *)impl)->profile; }

const sf_backend sf_native_backend = {
    .name = "native",
    .create = native_create,
    .destroy = native_destroy,
    .add_body = nv_backend_add_body,
    .remove_body = nv_backend_remove_body,
    .step = native_step,
    .body_count = nv_backend_body_count,
    .get_body = nv_backend_get_body,
    .find_body = nv_backend_find_body,
    .set_body_state = nv_backend_set_body_state,
    .contact_count = nv_backend_contact_count,
    .get_contact = nv_backend_get_contact,
    .profile = native_profile,
    .wake = nv_backend_wake,
    .sleeping_count = nv_backend_sleeping_count,
    .set_sleep = nv_backend_set_sleep,
    .get_motion = nv_backend_get_motion,
    .moved_bodies = nv_backend_moved_bodies,
};
