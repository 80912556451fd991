/*
 * Sleeping of the native engine (sf_world_def.sleep): grains at rest are held where they are and
 * solved as if static, so that a pile at rest costs almost nothing per step.
 *
 * A dynamic body is at rest in a step when its speed |v| + |w| R (R its bounding radius) is below
 * sleep_speed, no body touching it moves faster than that, and no contact of it approached faster
 * than that at the start of the step. After sleep_time at rest it falls asleep, if the forces on
 * it balance (check_balance): its velocity is set to zero and it stops moving. Contacts between
 * bodies that do not move (asleep or static) are kept as they were, neither recomputed nor
 * solved; a sleeping body in contact with an awake one acts on it like a wall. It wakes when a
 * body touching it moves or meets it faster than sleep_speed, when the forces on it stop
 * balancing (a neighbour leans on it harder, a grain comes to rest on it, a support goes), when
 * a body it touches is removed (nv_flush_removals), when its state is set or on request
 * (nv_backend_wake); waking spreads through a pile one contact per step, as far as the motion
 * and the change of forces go. A sleeper released by a change of forces keeps its rest time (it
 * has not moved): it falls asleep again as soon as it is slow and balanced, while waking by
 * motion, by a change of the world or on request starts its rest anew.
 */
#define _GNU_SOURCE /* sincos */
#include <math.h>

#include "native.h"

void nv_wake(nv_world *w, int i)
{
    w->rest_time[i] = 0.0;
    if (!w->asleep[i])
        return;
    w->asleep[i] = 0;
    w->nsleeping--;
}

/*
 * Wakes the sources and every dynamic body connected to one of them through contacts: contacts
 * by body (both ends; contacts left without bodies by a removal, a < 0, are skipped), then a
 * breadth-first walk over dynamic bodies from all the sources at once, which wakes the union of
 * their piles. With more than one source, `src` is NULL and the sources are the bodies removed
 * but not yet compacted (w->dead).
 */
static void wake_from(nv_world *w, int src)
{
    const int n = w->n, nc = w->ncontacts;
    if (nv_grow_ints(&w->adj_start, &w->cap_adj_start, n + 1) != SF_OK ||
        nv_grow_ints(&w->adj, &w->cap_adj, 2 * nc) != SF_OK ||
        nv_grow_ints(&w->queue, &w->cap_queue, n) != SF_OK) {
        for (int k = 0; k < n; ++k) /* no room to walk: wake everything, which is always safe */
            nv_wake(w, k);
        return;
    }
    int *start = w->adj_start, *adj = w->adj, *queue = w->queue;
    uint64_t *seen = w->body_colors; /* colouring scratch, free between steps */
    for (int k = 0; k <= n; ++k)
        start[k] = 0;
    for (int c = 0; c < nc; ++c) {
        if (w->contacts[c].a < 0)
            continue;
        start[w->contacts[c].a + 1]++;
        start[w->contacts[c].b + 1]++;
    }
    for (int k = 0; k < n; ++k) {
        start[k + 1] += start[k];
        seen[k] = 0;
    }
    int *fill = queue; /* used as fill cursors first, then as the queue */
    for (int k = 0; k < n; ++k)
        fill[k] = start[k];
    for (int c = 0; c < nc; ++c) {
        const int a = w->contacts[c].a, b = w->contacts[c].b;
        if (a < 0)
            continue;
        adj[fill[a]++] = b;
        adj[fill[b]++] = a;
    }
    int head = 0, tail = 0;
    if (src >= 0) {
        queue[tail++] = src;
        seen[src] = 1;
    } else {
        for (int k = 0; k < n; ++k) {
            if (w->dead[k]) {
                queue[tail++] = k;
                seen[k] = 1;
            }
        }
    }
    while (head < tail) {
        const int j = queue[head++];
        nv_wake(w, j);
        for (int e = start[j]; e < start[j + 1]; ++e) {
            const int k = adj[e];
            if (!seen[k] && !w->is_static[k]) {
                seen[k] = 1;
                queue[tail++] = k;
            }
        }
    }
}

void nv_wake_connected(nv_world *w, int i) { wake_from(w, i); }

void nv_wake_removed(nv_world *w) { wake_from(w, -1); }

int nv_backend_wake(void *impl, sf_body_id id)
{
    nv_world *w = impl;
    w->moved_valid = 0;
    if (id < 0) {
        for (int i = 0; i < w->n; ++i)
            nv_wake(w, i);
        return SF_OK;
    }
    const int i = nv_find_index(w, id);
    if (i < 0)
        return SF_ERR_NOT_FOUND;
    nv_wake(w, i);
    return SF_OK;
}

void nv_backend_set_sleep(void *impl, bool on)
{
    nv_world *w = impl;
    if (on == w->def.sleep)
        return;
    w->moved_valid = 0;
    /* off: everything awake and nothing held; on: every rest time from zero (none was counted
     * while sleeping was off) */
    for (int i = 0; i < w->n; ++i)
        nv_wake(w, i);
    w->def.sleep = on;
}

int nv_backend_moved_bodies(const void *impl, const int **indices)
{
    const nv_world *w = impl;
    if (!w->moved_valid)
        return -1;
    *indices = w->active;
    return w->nactive;
}

int nv_backend_sleeping_count(const void *impl)
{
    /* Removals wake what rested on the removed bodies when they are applied: apply them first
     * (this changes only how the world stores its bodies, not what it holds). */
    if (((const nv_world *)impl)->wake_pending)
        nv_flush_removals((nv_world *)impl);
    return ((const nv_world *)impl)->nsleeping;
}

void nv_list_active(nv_world *w)
{
    int m = 0;
    for (int i = 0; i < w->n; ++i)
        if (!nv_still(w, i))
            w->active[m++] = i;
    w->nactive = m;
}

static double speed_of(const nv_world *w, int i)
{
    const nv_state *s = &w->state[i];
    return sqrt(s->vx * s->vx + s->vy * s->vy) + fabs(s->w) * w->radius[i];
}

/* Body i was disturbed by a neighbour: a sleeping one wakes, an awake one starts its rest anew. */
static void disturb(nv_world *w, int i)
{
    if (!w->is_static[i])
        nv_wake(w, i);
}

/*
 * A sleeper is held only while holding it changes nothing: while the step's contact impulses on
 * it and its weight balance. Each sleeping body, and each one about to fall asleep, sums the
 * impulses of all its contacts (kept ones with the impulses they had when they were last solved,
 * the others with what they carried this step) and gravity over the step. A sleeper wakes, and a
 * grain at rest does not fall asleep, when that net impulse would give it, free, a speed
 * |dv| + |dw| R of sleep_speed or more within the step: what the speed test would see if it
 * moved. So a sleeper wakes when a neighbour leans on it harder, when a grain comes to rest on it
 * (however slowly it arrived) and when a support goes away (its contact ends or stops pushing),
 * as a free grain would start moving. A sleeper released so keeps its rest time, so that it
 * sleeps again at the first step that finds it slow and balanced. Leaves in imbalance[3 i]
 * whether body i may sleep (1) or not (0).
 */
static void check_balance(nv_world *w)
{
    double *f = w->imbalance;
    const double dt = w->dt, gx = w->def.gravity.x * dt, gy = w->def.gravity.y * dt;
    uint8_t *held = (uint8_t *)w->body_colors; /* asleep or about to fall asleep */
    int any = 0;
    for (int i = 0; i < w->n; ++i) {
        held[i] = w->asleep[i] || (!w->is_static[i] && w->rest_time[i] >= w->def.sleep_time);
        any |= held[i];
        f[3 * i] = w->mass[i] * gx;
        f[3 * i + 1] = w->mass[i] * gy;
        f[3 * i + 2] = 0.0;
    }
    if (!any)
        return;
    for (int c = 0; c < w->ncontacts; ++c) {
        const nv_contact *ct = &w->contacts[c];
        const int a = ct->a, b = ct->b;
        if (a < 0 || (!held[a] && !held[b]))
            continue;
        const double nx = ct->nx, ny = ct->ny, tx = ny, ty = -nx;
        for (int k = 0; k < ct->count; ++k) {
            const nv_point *p = &ct->p[k];
            /* the impulse on b; a receives its opposite */
            const double jx = p->total_normal * nx + p->total_tangent * tx;
            const double jy = p->total_normal * ny + p->total_tangent * ty;
            f[3 * b] += jx;
            f[3 * b + 1] += jy;
            f[3 * b + 2] += p->rbx * jy - p->rby * jx;
            f[3 * a] -= jx;
            f[3 * a + 1] -= jy;
            f[3 * a + 2] -= p->rax * jy - p->ray * jx;
        }
    }
    const double dv_max = w->def.sleep_speed;
    for (int i = 0; i < w->n; ++i) {
        if (!held[i])
            continue;
        const nv_state *s = &w->state[i];
        const double dv = sqrt(f[3 * i] * f[3 * i] + f[3 * i + 1] * f[3 * i + 1]) * s->inv_mass +
                          fabs(f[3 * i + 2]) * s->inv_inertia * w->radius[i];
        f[3 * i] = dv < dv_max;
        if (!f[3 * i] && w->asleep[i]) {
            w->asleep[i] = 0; /* released, its rest time kept */
            w->nsleeping--;
        }
    }
}

void nv_update_sleep(nv_world *w)
{
    const double v_rest = w->def.sleep_speed, dt = w->dt;
    double *speed = w->margin; /* the step's reach is no longer needed: reuse it for speeds */
    for (int i = 0; i < w->n; ++i)
        speed[i] = 0.0;
    for (int k = 0; k < w->nactive; ++k) {
        const int i = w->active[k];
        speed[i] = speed_of(w, i);
        w->rest_time[i] = speed[i] < v_rest ? w->rest_time[i] + dt : 0.0;
    }
    for (int c = 0; c < w->ncontacts; ++c) {
        const nv_contact *ct = &w->contacts[c];
        if (ct->frozen)
            continue;
        int fast = 0;
        for (int k = 0; k < ct->count; ++k)
            fast |= w->extra[ct->slot[k]].approach < -v_rest;
        if (fast || speed[ct->b] >= v_rest)
            disturb(w, ct->a);
        if (fast || speed[ct->a] >= v_rest)
            disturb(w, ct->b);
    }
    check_balance(w);
    const double half_spec = 0.5 * w->def.speculative_distance;
    for (int k = 0; k < w->nactive; ++k) {
        const int i = w->active[k];
        if (w->rest_time[i] < w->def.sleep_time || w->imbalance[3 * i] == 0.0)
            continue;
        w->asleep[i] = 1;
        w->nsleeping++;
        nv_state *s = &w->state[i];
        s->vx = s->vy = s->w = 0.0;
        s->dpx = s->dpy = s->dq = 0.0;
        /* Held from now on: its vertices and box are those of where it rests. */
        if (w->type[i] == SF_SHAPE_POLYGON) {
            sincos(w->angle[i], &w->sin_a[i], &w->cos_a[i]);
            nv_update_world_vertices(w, i);
        }
        const double r = w->radius[i] + (w->type[i] == SF_SHAPE_POLYGON ? w->def.polygon_radius : 0.0);
        double *b = w->box + 4 * i;
        w->margin[i] = half_spec;
        b[0] = w->px[i] - r - half_spec;
        b[1] = w->py[i] - r - half_spec;
        b[2] = w->px[i] + r + half_spec;
        b[3] = w->py[i] + r + half_spec;
    }
}
