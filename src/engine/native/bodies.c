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
    G(state) G(cos_a) G(sin_a) G(margin) G(body_colors) G(remap) G(asleep) G(rest_time) G(active)
#undef G
    if (grow((void **)&w->box, 4 * sizeof *w->box, cap) != SF_OK)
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
            return mid;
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
    w->rest_time[i] = 0.0;
    w->n++;
    nv_update_world_vertices(w, i);
    return SF_OK;
}

int nv_backend_remove_body(void *impl, sf_body_id id)
{
    nv_world *w = impl;
    const int k = nv_find_index(w, id);
    if (k < 0)
        return SF_ERR_NOT_FOUND;
    if (w->nsleeping > 0) {
        /* What rested on the body must not stay held where it was: wake its whole pile now. */
        nv_flush_removals(w);
        nv_wake_connected(w, k);
    }
    const int tail = w->n - k - 1;
    w->nsleeping -= w->asleep[k];
    const int off = w->vert_off[k], removed = w->vert_count[k];
#define SHIFT(field) memmove(w->field + k, w->field + k + 1, (size_t)tail * sizeof *w->field)
    SHIFT(id); SHIFT(type); SHIFT(is_static); SHIFT(px); SHIFT(py); SHIFT(angle); SHIFT(mass);
    SHIFT(inertia); SHIFT(area); SHIFT(radius); SHIFT(friction); SHIFT(restitution); SHIFT(user);
    SHIFT(half_extents); SHIFT(p1); SHIFT(p2); SHIFT(vert_count); SHIFT(state); SHIFT(cos_a);
    SHIFT(sin_a); SHIFT(margin); SHIFT(asleep); SHIFT(rest_time);
#undef SHIFT
    /* Boxes of sleeping bodies are kept from step to step. */
    memmove(w->box + 4 * k, w->box + 4 * (k + 1), 4 * (size_t)tail * sizeof *w->box);
    memmove(w->vert_off + k, w->vert_off + k + 1, (size_t)tail * sizeof *w->vert_off);
    if (removed > 0) {
        const int rest = w->nverts - off - removed;
        memmove(w->local + off, w->local + off + removed, (size_t)rest * sizeof *w->local);
        memmove(w->world_v + off, w->world_v + off + removed, (size_t)rest * sizeof *w->world_v);
        memmove(w->world_n + off, w->world_n + off + removed, (size_t)rest * sizeof *w->world_n);
        memmove(w->local_n + off, w->local_n + off + removed, (size_t)rest * sizeof *w->local_n);
        w->nverts -= removed;
        for (int i = k; i < w->n - 1; ++i)
            w->vert_off[i] -= removed;
    }
    w->n--;
    /*
     * The contacts still name bodies by their index before this removal. Rather than rewrite
     * the contact list for every grain that leaves, keep a map from the indices the contacts use
     * to the current ones (-1: removed) and apply it once, when the contacts are next used.
     */
    if (!w->remap_dirty) {
        for (int i = 0; i <= w->n; ++i)
            w->remap[i] = i;
        w->remap_n = w->n + 1;
        w->remap_dirty = 1;
    }
    for (int i = 0; i < w->remap_n; ++i) {
        if (w->remap[i] == k)
            w->remap[i] = -1;
        else if (w->remap[i] > k)
            w->remap[i]--;
    }
    return SF_OK;
}

void nv_flush_removals(nv_world *w)
{
    if (!w->remap_dirty)
        return;
    int m = 0;
    for (int c = 0; c < w->ncontacts; ++c) {
        nv_contact *ct = &w->contacts[c];
        const int a = w->remap[ct->a], b = w->remap[ct->b];
        if (a < 0 || b < 0)
            continue;
        if (m != c)
            w->contacts[m] = *ct;
        w->contacts[m].a = a;
        w->contacts[m].b = b;
        m++;
    }
    w->ncontacts = m;
    w->remap_dirty = 0;
}

int nv_backend_body_count(const void *impl) { return ((const nv_world *)impl)->n; }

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

int nv_backend_get_body(const void *impl, int index, sf_body_view *out)
{
    const nv_world *w = impl;
    if (index < 0 || index >= w->n || !out)
        return SF_ERR_INVALID;
    fill_view(w, index, out);
    return SF_OK;
}

int nv_backend_find_body(const void *impl, sf_body_id id, sf_body_view *out)
{
    const nv_world *w = impl;
    const int i = nv_find_index(w, id);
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
    const int i = nv_find_index(w, id);
    if (i < 0)
        return SF_ERR_NOT_FOUND;
    if (w->is_static[i])
        return SF_ERR_INVALID;
    w->px[i] = p.x;
    w->py[i] = p.y;
    w->angle[i] = angle;
    w->state[i].vx = v.x;
    w->state[i].vy = v.y;
    w->state[i].w = omega;
    /* A body set elsewhere moves, and what touched it loses a neighbour: wake its pile. */
    nv_wake(w, i);
    if (w->nsleeping > 0) {
        nv_flush_removals(w);
        nv_wake_connected(w, i);
    }
    return SF_OK;
}

