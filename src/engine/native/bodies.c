/* Body storage of the native engine: dense arrays in id order, add, remove and views. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"

static int grow(void **p, size_t elem, int cap)
{
    void *q = realloc(*p, elem * (size_t)cap);
    if (!q)
        return SF_ERR_NOMEM;
    *p = q;
    return SF_OK;
}

int nv_grow_ints(int **p, int *cap, int need)
{
    if (need <= *cap)
        return SF_OK;
    int c = *cap ? *cap : 1024;
    while (c < need)
        c *= 2;
    int *q = realloc(*p, sizeof *q * (size_t)c);
    if (!q)
        return SF_ERR_NOMEM;
    *p = q;
    *cap = c;
    return SF_OK;
}

int nv_grow_doubles(double **p, int *cap, int need)
{
    if (need <= *cap)
        return SF_OK;
    int c = *cap ? *cap : 4096;
    while (c < need)
        c *= 2;
    double *q = realloc(*p, sizeof *q * (size_t)c);
    if (!q)
        return SF_ERR_NOMEM;
    *p = q;
    *cap = c;
    return SF_OK;
}

int nv_grow_bodies(nv_world *w, int need)
{
    if (need <= w->cap)
        return SF_OK;
    int cap = w->cap ? w->cap : 64;
    while (cap < need)
        cap *= 2;
#define G(field)                                                                                  \
    if (grow((void **)&w->field, sizeof *w->field, cap) != SF_OK)                                 \
        return SF_ERR_NOMEM;
    G(id) G(type) G(is_static) G(px) G(py) G(angle) G(mass) G(inertia) G(area) G(radius)
    G(friction) G(restitution) G(user) G(half_extents) G(p1) G(p2) G(vert_off) G(vert_count)
    G(state) G(cos_a) G(sin_a) G(margin) G(body_colors) G(dead) G(new_index) G(asleep) G(rest_time) G(active)
#undef G
    if (grow((void **)&w->box, 4 * sizeof *w->box, cap) != SF_OK ||
        grow((void **)&w->imbalance, 3 * sizeof *w->imbalance, cap) != SF_OK)
        return SF_ERR_NOMEM;
    w->cap = cap;
    return SF_OK;
}

static int grow_verts(nv_world *w, int need)
{
    if (need <= w->cap_verts)
        return SF_OK;
    int cap = w->cap_verts ? w->cap_verts : 256;
    while (cap < need)
        cap *= 2;
    if (grow((void **)&w->local, sizeof *w->local, cap) != SF_OK ||
        grow((void **)&w->world_v, sizeof *w->world_v, cap) != SF_OK ||
        grow((void **)&w->world_n, sizeof *w->world_n, cap) != SF_OK ||
        grow((void **)&w->local_n, sizeof *w->local_n, cap) != SF_OK)
        return SF_ERR_NOMEM;
    w->cap_verts = cap;
    return SF_OK;
}

int nv_find_index(const nv_world *w, sf_body_id id)
{
    int lo = 0, hi = w->n - 1;
    while (lo <= hi) {
        const int mid = lo + (hi - lo) / 2;
        if (w->id[mid] == id)
            return w->dead[mid] ? -1 : mid;
        if (w->id[mid] < id)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

void nv_update_world_vertices(nv_world *w, int i)
{
    const int off = w->vert_off[i], cnt = w->vert_count[i];
    if (cnt == 0)
        return;
    const double c = w->cos_a[i], s = w->sin_a[i], x = w->px[i], y = w->py[i];
    const sf_vec2 *l = w->local + off;
    sf_vec2 *v = w->world_v + off;
    if (w->type[i] == SF_SHAPE_SEGMENT) {
        v[0] = w->p1[i];
        v[1] = w->p2[i];
        nv_polygon_normals(v, cnt, w->world_n + off);
        return;
    }
    /* The edge normals turn with the body: rotating the unit normals found once when the body
     * was added spares a square root and two divisions per edge and step. */
    const sf_vec2 *ln = w->local_n + off;
    sf_vec2 *n = w->world_n + off;
    for (int k = 0; k < cnt; ++k) {
        v[k] = (sf_vec2){x + c * l[k].x - s * l[k].y, y + s * l[k].x + c * l[k].y};
        n[k] = (sf_vec2){c * ln[k].x - s * ln[k].y, s * ln[k].x + c * ln[k].y};
    }
}

int nv_backend_add_body(void *impl, const sf_valid_body *vb, sf_body_id id, char *msg,
                           size_t msg_len)
{
    nv_world *w = impl;
    const sf_body_def *d = &vb->def;
    w->moved_valid = 0;
    if (w->n > 0 && id <= w->id[w->n - 1]) {
        snprintf(msg, msg_len, "body id %d is not above the last one", (int)id);
        return SF_ERR_INVALID;
    }
    int nv = 0;
    if (d->type == SF_SHAPE_POLYGON || d->type == SF_SHAPE_BOX)
        nv = d->vertex_count;
    else if (d->type == SF_SHAPE_SEGMENT)
        nv = 2;
    if (nv_grow_bodies(w, w->n + 1) != SF_OK || grow_verts(w, w->nverts + nv) != SF_OK) {
        snprintf(msg, msg_len, "out of memory adding body %d", (int)id);
        return SF_ERR_NOMEM;
    }
    const int i = w->n;
    w->id[i] = id;
    w->type[i] = (uint8_t)d->type;
    w->is_static[i] = d->is_static ? 1 : 0;
    w->px[i] = d->position.x;
    w->py[i] = d->position.y;
    w->angle[i] = d->angle;
    w->mass[i] = vb->mass.mass;
    w->inertia[i] = vb->mass.inertia;
    w->area[i] = vb->mass.area;
    w->radius[i] = d->type == SF_SHAPE_DISK ? d->radius : vb->bounding_radius;
    w->friction[i] = d->friction;
    w->restitution[i] = d->restitution;
    w->user[i] = d->user_data;
    w->half_extents[i] = d->half_extents;
    w->p1[i] = d->p1;
    w->p2[i] = d->p2;
    w->vert_off[i] = w->nverts;
    w->vert_count[i] = nv;
    if (d->type == SF_SHAPE_SEGMENT) {
        const sf_vec2 c = d->position;
        w->local[w->nverts] = (sf_vec2){d->p1.x - c.x, d->p1.y - c.y};
        w->local[w->nverts + 1] = (sf_vec2){d->p2.x - c.x, d->p2.y - c.y};
    } else {
        for (int k = 0; k < nv; ++k)
            w->local[w->nverts + k] = vb->vertices[k];
        nv_polygon_normals(w->local + w->nverts, nv, w->local_n + w->nverts);
    }
    w->nverts += nv;
    nv_state *st = &w->state[i];
    memset(st, 0, sizeof *st);
    if (!d->is_static) {
        st->vx = d->velocity.x;
        st->vy = d->velocity.y;
        st->w = d->angular_velocity;
        st->inv_mass = 1.0 / vb->mass.mass;
        st->inv_inertia = 1.0 / vb->mass.inertia;
    }
    w->cos_a[i] = cos(d->angle);
    w->sin_a[i] = sin(d->angle);
    w->margin[i] = 0.0;
    w->asleep[i] = 0;
    w->dead[i] = 0;
    w->rest_time[i] = 0.0;
    w->n++;
    nv_update_world_vertices(w, i);
    return SF_OK;
}

/*
 * Removal marks the body and leaves it in the arrays: a silo removes its grains a few at a time
 * between steps, and shifting every array for each of them cost O(N) per grain. The arrays are
 * compacted once for all pending removals (compact_bodies) when the bodies are next used by
 * index (the next step, an index view, a contact view), so bodies stay in id order and the
 * result is the same as removing them one by one.
 */
int nv_backend_remove_body(void *impl, sf_body_id id)
{
    nv_world *w = impl;
    w->moved_valid = 0;
    const int k = nv_find_index(w, id);
    if (k < 0)
        return SF_ERR_NOT_FOUND;
    /* What rested on the body must not stay held where it was: its whole pile wakes when the
     * removal is applied (nv_flush_removals, before anything can see it), in one walk for all
     * the bodies removed since the last compaction. */
    if (w->nsleeping > 0)
        w->wake_pending = 1;
    w->nsleeping -= w->asleep[k];
    w->asleep[k] = 0;
    w->dead[k] = 1;
    w->ndead++;
    return SF_OK;
}

/* Moves the bodies [i0, i1) to index m, with their vertices to vertex offset voff. */
static void move_run(nv_world *w, int i0, int i1, int m, int voff)
{
    if (i0 == m || i0 >= i1)
        return;
    const size_t k = (size_t)(i1 - i0);
#define MOVE(field) memmove(w->field + m, w->field + i0, k * sizeof *w->field)
    MOVE(id); MOVE(type); MOVE(is_static); MOVE(px); MOVE(py); MOVE(angle); MOVE(mass);
    MOVE(inertia); MOVE(area); MOVE(radius); MOVE(friction); MOVE(restitution); MOVE(user);
    MOVE(half_extents); MOVE(p1); MOVE(p2); MOVE(vert_count); MOVE(state); MOVE(cos_a);
    MOVE(sin_a); MOVE(margin); MOVE(asleep); MOVE(rest_time); MOVE(dead);
#undef MOVE
    /* Boxes of sleeping bodies are kept from step to step. */
    memmove(w->box + 4 * m, w->box + 4 * i0, 4 * k * sizeof *w->box);
    /* The vertices of consecutive bodies are consecutive (bodies are added in id order). */
    const int off = w->vert_off[i0];
    const int end = w->vert_off[i1 - 1] + w->vert_count[m + (int)k - 1];
    if (off != voff && end > off) {
        const size_t nv = (size_t)(end - off);
        memmove(w->local + voff, w->local + off, nv * sizeof *w->local);
        memmove(w->world_v + voff, w->world_v + off, nv * sizeof *w->world_v);
        memmove(w->world_n + voff, w->world_n + off, nv * sizeof *w->world_n);
        memmove(w->local_n + voff, w->local_n + off, nv * sizeof *w->local_n);
    }
    for (int i = i0; i < i1; ++i)
        w->vert_off[m + i - i0] = w->vert_off[i] - off + voff;
}

/*
 * Drops the dead bodies from every array, moving each run of live bodies between two dead ones
 * once, and records where every body went (new_index, -1 if removed).
 */
static void compact_bodies(nv_world *w)
{
    const int n = w->n;
    int *to = w->new_index;
    int m = 0, voff = 0, run = 0, run_m = 0, run_voff = 0;
    for (int i = 0; i < n; ++i) {
        if (w->dead[i]) {
            move_run(w, run, i, run_m, run_voff);
            to[i] = -1;
            run = i + 1;
            run_m = m;
            run_voff = voff;
            continue;
        }
        to[i] = m++;
        voff += w->vert_count[i];
    }
    move_run(w, run, n, run_m, run_voff);
    w->nverts = voff;
    w->n = m;
    w->ndead = 0;
}

void nv_flush_removals(nv_world *w)
{
    if (w->ndead == 0)
        return;
    if (w->wake_pending) {
        nv_wake_removed(w);
        w->wake_pending = 0;
    }
    compact_bodies(w);
    /* The contacts named bodies by their index before the compaction: rename them in place, and
     * mark those of removed bodies (moving the others up would copy the whole list). */
    const int *to = w->new_index;
    for (int c = 0; c < w->ncontacts; ++c) {
        nv_contact *ct = &w->contacts[c];
        if (ct->a < 0)
            continue;
        const int a = to[ct->a], b = to[ct->b];
        if (a < 0 || b < 0) {
            ct->a = ct->b = -1;
            w->contact_holes = 1;
        } else {
            ct->a = a;
            ct->b = b;
        }
    }
}

void nv_pack_contacts(nv_world *w)
{
    nv_flush_removals(w);
    if (!w->contact_holes)
        return;
    int m = 0;
    for (int c = 0; c < w->ncontacts; ++c) {
        if (w->contacts[c].a < 0)
            continue;
        if (m != c) {
            w->contacts[m] = w->contacts[c];
            w->memos[m] = w->memos[c];
        }
        m++;
    }
    w->ncontacts = m;
    w->contact_holes = 0;
}

int nv_backend_body_count(const void *impl)
{
    const nv_world *w = impl;
    return w->n - w->ndead;
}

static void fill_view(const nv_world *w, int i, sf_body_view *out)
{
    memset(out, 0, sizeof *out);
    out->id = w->id[i];
    out->type = (sf_shape_type)w->type[i];
    out->is_static = w->is_static[i] != 0;
    out->position = (sf_vec2){w->px[i], w->py[i]};
    out->angle = w->angle[i];
    out->velocity = (sf_vec2){w->state[i].vx, w->state[i].vy};
    out->angular_velocity = w->state[i].w;
    out->mass = w->mass[i];
    out->inertia = w->inertia[i];
    out->area = w->area[i];
    out->radius = w->radius[i];
    if (w->type[i] == SF_SHAPE_POLYGON || w->type[i] == SF_SHAPE_BOX) {
        out->vertex_count = w->vert_count[i];
        out->vertices = w->local + w->vert_off[i];
    }
    out->half_extents = w->half_extents[i];
    out->p1 = w->p1[i];
    out->p2 = w->p2[i];
    out->friction = w->friction[i];
    out->restitution = w->restitution[i];
    out->user_data = w->user[i];
    out->asleep = w->asleep[i] != 0;
}

/*
 * The world for a view of the body at a dense index, or NULL for an index out of range or no
 * output. Index views see the bodies compacted: pending removals are applied first, which
 * changes only how the world stores them, so the const interface holds.
 */
static const nv_world *indexed(const void *impl, int index, const void *out)
{
    if (((const nv_world *)impl)->ndead > 0)
        nv_flush_removals((nv_world *)impl);
    const nv_world *w = impl;
    return index < 0 || index >= w->n || !out ? NULL : w;
}

int nv_backend_get_motion(const void *impl, int index, sf_body_motion *out)
{
    const nv_world *w = indexed(impl, index, out);
    if (!w)
        return SF_ERR_INVALID;
    const nv_state *s = &w->state[index];
    *out = (sf_body_motion){.id = w->id[index],
                            .is_static = w->is_static[index] != 0,
                            .asleep = w->asleep[index] != 0,
                            .position = {w->px[index], w->py[index]},
                            .angle = w->angle[index],
                            .velocity = {s->vx, s->vy},
                            .angular_velocity = s->w,
                            .mass = w->mass[index],
                            .inertia = w->inertia[index],
                            .user_data = w->user[index]};
    return SF_OK;
}

int nv_backend_get_body(const void *impl, int index, sf_body_view *out)
{
    const nv_world *w = indexed(impl, index, out);
    if (!w)
        return SF_ERR_INVALID;
    fill_view(w, index, out);
    return SF_OK;
}

int nv_backend_find_body(const void *impl, sf_body_id id, sf_body_view *out)
{
    const nv_world *w = impl;
    int i = nv_find_index(w, id);
    if (i >= 0 && w->asleep[i] && w->wake_pending) {
        /* It may be woken by a removal not yet applied: apply it (see nv_backend_sleeping_count). */
        nv_flush_removals((nv_world *)impl);
        i = nv_find_index(w, id);
    }
    if (i < 0)
        return SF_ERR_NOT_FOUND;
    if (!out)
        return SF_ERR_INVALID;
    fill_view(w, i, out);
    return SF_OK;
}

int nv_backend_set_body_state(void *impl, sf_body_id id, sf_vec2 p, double angle, sf_vec2 v,
                                 double omega)
{
    nv_world *w = impl;
    nv_pack_contacts(w);
    const int i = nv_find_index(w, id);
    if (i < 0)
        return SF_ERR_NOT_FOUND;
    if (w->is_static[i])
        return SF_ERR_INVALID;
    w->moved_valid = 0;
    w->px[i] = p.x;
    w->py[i] = p.y;
    w->angle[i] = angle;
    w->state[i].vx = v.x;
    w->state[i].vy = v.y;
    w->state[i].w = omega;
    /* A body set elsewhere moves, and what touched it loses a neighbour: wake its pile. */
    nv_wake(w, i);
    if (w->nsleeping > 0)
        nv_wake_connected(w, i);
    return SF_OK;
}

