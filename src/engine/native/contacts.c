/*
 * The contact list of the native engine: manifolds of the broad phase's pairs, warm started from
 * the previous step's impulses by matching feature ids, and the read-only contact views.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"

int nv_grow_clist(nv_clist *l, int need)
{
    if (need <= l->cap)
        return SF_OK;
    int cap = l->cap ? l->cap : 1024;
    while (cap < need)
        cap *= 2;
    nv_contact *q = realloc(l->c, sizeof *q * (size_t)cap);
    if (!q)
        return SF_ERR_NOMEM;
    l->c = q; /* (larger than cap until the memos have grown too) */
    nv_memo *m = realloc(l->m, sizeof *m * (size_t)cap);
    if (!m)
        return SF_ERR_NOMEM;
    l->m = m;
    l->cap = cap;
    return SF_OK;
}

/* Whether a contact of the last step is kept as it is in this one: between two bodies that do
 * not move (sleep.c). */
static int kept(const nv_world *w, const nv_contact *c)
{
    return c->a >= 0 && nv_still(w, c->a) && nv_still(w, c->b);
}

/*
 * The previous contacts are chained under a pair's first body, or its second when the first is
 * static, so that a wall's hundreds of contacts are not one chain that every lookup of a grain
 * against it walks: the pair (i, j) as (key, other).
 */
static inline void prev_order(const nv_world *w, int i, int j, int *key, int *other)
{
    const int swap = w->is_static[i] != 0;
    *key = swap ? j : i;
    *other = swap ? i : j;
}

/* Contact c of the last step as (key, other); 0 for one that lost a body to a removal
 * (a = -1), which is left out. */
static inline int prev_key(const nv_world *w, int c, int *a, int *b)
{
    if (w->prev[c].a < 0)
        return 0;
    prev_order(w, w->prev[c].a, w->prev[c].b, a, b);
    return 1;
}

/*
 * The chains of index_prev on all threads: thread t chains the contacts of its t-th of the list
 * by body (its own heads, and the tail of each chain), then, after a barrier, each thread joins
 * the chains of its share of the bodies in thread order. Contacts of a part precede those of the
 * next, so every chain lists its contacts in increasing order, as on one thread.
 */
typedef struct index_job {
    nv_world *w;
    int *head[SF_MAX_THREADS], *tail[SF_MAX_THREADS];
} index_job;

static void index_part(void *arg, int t)
{
    index_job *J = arg;
    nv_world *w = J->w;
    const int T = w->threads, n = w->n;
    int *head = J->head[t], *tail = J->tail[t], *next = w->prev_next;
    for (int i = 0; i < n; ++i)
        head[i] = -1;
    int c0, c1;
    nv_split(w->nprev, t, T, &c0, &c1);
    for (int c = c1 - 1; c >= c0; --c) {
        int a, b;
        if (c - NV_STREAM_AHEAD >= c0)
            __builtin_prefetch(&w->prev[c - NV_STREAM_AHEAD]);
        if (!prev_key(w, c, &a, &b))
            continue;
        w->prev_b[c] = b;
        if (head[a] < 0)
            tail[a] = c;
        next[c] = head[a];
        head[a] = c;
    }
    nv_sync(w);
    int i0, i1;
    nv_split(n, t, T, &i0, &i1);
    for (int i = i0; i < i1; ++i) {
        int first = -1, last = -1;
        for (int s = 0; s < T; ++s) {
            const int h = J->head[s][i];
            if (h < 0)
                continue;
            if (last < 0)
                first = h;
            else
                next[last] = h;
            last = J->tail[s][i];
        }
        w->prev_head[i] = first;
    }
}

/*
 * The previous contacts, indexed by their first moving body for the warm-start matching
 * (nv_collide_pair). Only contacts that are not kept are ever looked up: a pair is collided only
 * when one of its bodies moves.
 */
static int index_prev(nv_world *w)
{
    if (nv_grow_ints(&w->prev_head, &w->cap_prev_head, w->n) != SF_OK ||
        nv_grow_ints(&w->prev_next, &w->cap_prev_next, w->nprev) != SF_OK ||
        nv_grow_ints(&w->prev_b, &w->cap_prev_b, w->nprev) != SF_OK)
        return SF_ERR_NOMEM;
    const int T = w->threads;
    if (T > 1) {
        if (nv_grow_ints(&w->index_scratch, &w->cap_index_scratch, (2 * T - 1) * w->n) != SF_OK)
            return SF_ERR_NOMEM;
        index_job J = {.w = w};
        J.head[0] = w->prev_head;
        for (int t = 1; t < T; ++t)
            J.head[t] = w->index_scratch + (size_t)(t - 1) * w->n;
        for (int t = 0; t < T; ++t)
            J.tail[t] = w->index_scratch + (size_t)(T - 1 + t) * w->n;
        nv_run(w, index_part, &J);
        return SF_OK;
    }
    for (int i = 0; i < w->n; ++i)
        w->prev_head[i] = -1;
    for (int c = w->nprev - 1; c >= 0; --c) {
        int a, b;
        if (c >= NV_STREAM_AHEAD)
            __builtin_prefetch(&w->prev[c - NV_STREAM_AHEAD]);
        if (!prev_key(w, c, &a, &b))
            continue;
        w->prev_b[c] = b;
        w->prev_next[c] = w->prev_head[a];
        w->prev_head[a] = c;
    }
    return SF_OK;
}

int nv_keep_contacts(nv_world *w)
{
    /* (No removal is pending in a quiet world: a removal changes the world.) */
    w->contact_holes = 0;
    w->nprev = 0;
    return SF_OK;
}

int nv_begin_contacts(nv_world *w)
{
    nv_flush_removals(w);
    w->contact_holes = 0;
    /*
     * The new list starts with the kept contacts, in their order, and the collided ones follow
     * (nv_find_pairs). Two ways give the same lists: swap the buffers and copy the kept contacts
     * into the new one, or leave the kept contacts where they are, moving the others out to the
     * previous list. The second copies the contacts that are not kept, so it is the cheaper one
     * when most are kept, as in a silo at rest, whose kept contacts are already at the head of
     * the list and are not moved at all.
     */
    int nkept = 0;
    if (w->nsleeping > 0)
        for (int c = 0; c < w->ncontacts; ++c)
            nkept += kept(w, &w->contacts[c]);
    if (2 * nkept <= w->ncontacts) {
        nv_contact *tmp = w->prev;
        nv_memo *tmp_memos = w->prev_memos;
        const int tcap = w->cap_prev;
        w->prev = w->contacts;
        w->prev_memos = w->memos;
        w->cap_prev = w->cap_contacts;
        w->nprev = w->ncontacts;
        w->contacts = tmp;
        w->memos = tmp_memos;
        w->cap_contacts = tcap;
        w->ncontacts = 0;
        if (nkept > 0) {
            nv_clist l = nv_contact_list(w);
            const int rc = nv_grow_clist(&l, nkept);
            nv_set_contact_list(w, &l);
            if (rc != SF_OK)
                return rc;
            for (int c = 0; c < w->nprev; ++c) {
                const nv_contact *p = &w->prev[c];
                if (!kept(w, p))
                    continue;
                w->memos[w->ncontacts] = w->prev_memos[c];
                w->contacts[w->ncontacts] = *p;
                w->contacts[w->ncontacts++].frozen = 1;
            }
        }
        return index_prev(w);
    }
    nv_clist l = {w->prev, w->prev_memos, 0, w->cap_prev, 0, 0, 0};
    const int rc = nv_grow_clist(&l, w->ncontacts - nkept);
    w->prev = l.c;
    w->prev_memos = l.m;
    w->cap_prev = l.cap;
    if (rc != SF_OK)
        return rc;
    int m = 0, np = 0;
    for (int c = 0; c < w->ncontacts; ++c) {
        nv_contact *p = &w->contacts[c];
        if (!kept(w, p)) {
            w->prev_memos[np] = w->memos[c];
            w->prev[np++] = *p;
            continue;
        }
        if (m != c) {
            w->contacts[m] = *p;
            w->memos[m] = w->memos[c];
        }
        if (!w->contacts[m].frozen)
            w->contacts[m].frozen = 1;
        m++;
    }
    w->ncontacts = m;
    w->nprev = np;
    return index_prev(w);
}

/* The last step's contact of bodies a < b: its index in prev, or -1. */
static int find_prev(const nv_world *w, int a, int b)
{
    int i, j;
    prev_order(w, a, b, &i, &j);
    for (int c = w->prev_head[i]; c >= 0; c = w->prev_next[c])
        if (w->prev_b[c] == j)
            return c;
    return -1;
}

/* A body's pose for the manifold reuse: a polygon's (or a wall's) frame turns with it, a disk's
 * does not (a disk is the same shape at every angle). */
static inline nv_pose body_pose(const nv_world *w, int i)
{
    if (w->type[i] == SF_SHAPE_DISK)
        return (nv_pose){w->px[i], w->py[i], 1.0, 0.0, 0.0};
    return (nv_pose){w->px[i], w->py[i], w->cos_a[i], w->sin_a[i], w->angle[i]};
}

/*
 * The last step's manifold of the pair, moved with its bodies (at poses pa, pb), when that is as
 * good as a new one (nv_memo_reuse): while its points slipped by at most reuse_distance and no
 * feature within twice the smaller body's radius of them (the reach of a face) can have come
 * within this step's reach. Points keep their feature ids, so the warm start carries on.
 */
static int reuse(const nv_world *w, const nv_memo *old, int a, int b, const nv_pose *pa,
                 const nv_pose *pb, double keep, nv_manifold *m)
{
    const double lever = 2.0 * (w->radius[a] < w->radius[b] ? w->radius[a] : w->radius[b]);
    return nv_memo_reuse(old, pa, pb, lever, keep, w->def.reuse_distance,
                         w->def.speculative_distance, m, NULL);
}

int nv_collide_pair(const nv_world *w, nv_clist *out, int a, int b)
{
    /*
     * How close the pair must be to be kept: the speculative distance plus how far the two can
     * approach each other within the step. Grains share gravity, so only their relative motion
     * counts (bounded by the L1 norm, which needs no square root); a wall does not fall, so
     * against it gravity adds its part. Grains falling together thus get no long reach.
     */
    if (nv_still(w, a) && nv_still(w, b))
        return SF_OK; /* neither moves: a kept contact, if they touch */
    const nv_state *A = &w->state[a], *B = &w->state[b];
    const double dt = w->dt;
    double rel = fabs(B->vx - A->vx) + fabs(B->vy - A->vy) + fabs(A->w) * w->radius[a] +
                 fabs(B->w) * w->radius[b];
    if (w->is_static[a] || w->is_static[b])
        rel += w->gravity_norm * dt;
    const double keep = w->def.speculative_distance + dt * rel;
    /* Bounding circles first: most candidate pairs of a dense pile end here. */
    const double dx = w->px[b] - w->px[a], dy = w->py[b] - w->py[a];
    const double reach = w->radius[a] + w->radius[b] + 2.0 * w->def.polygon_radius + keep;
    if (dx * dx + dy * dy > reach * reach && !w->is_static[a] && !w->is_static[b])
        return SF_OK;
    /* Manifolds are kept for reuse only with a polygon or a wall in the pair (a disk pair's is
     * as cheap to compute as to move); other contacts leave their memo untouched, unread. Such
     * a pair looks up its last contact before the narrow phase, to try its kept manifold; the
     * others only once the narrow phase has found a manifold to warm start. */
    const int memo = w->def.reuse_distance > 0.0 && (w->type[a] | w->type[b]) != SF_SHAPE_DISK;
    const int looked_up = memo && w->nprev > 0;
    int oi = looked_up ? find_prev(w, a, b) : -1;
    nv_pose pa = {0}, pb = {0};
    if (memo) {
        pa = body_pose(w, a);
        pb = body_pose(w, b);
    }
    nv_manifold m;
    const nv_memo *old_memo = oi >= 0 ? &w->prev_memos[oi] : NULL;
    const int reused =
        old_memo && old_memo->count > 0 && reuse(w, old_memo, a, b, &pa, &pb, keep, &m);
    out->reused += reused;
    out->computed += !reused;
    if (!reused) {
        nv_shape sa, sb;
        nv_body_shape(w, a, &sa);
        nv_body_shape(w, b, &sb);
        nv_collide(&sa, &sb, keep, &m);
        if (m.count == 0)
            return SF_OK;
        if (!looked_up && w->nprev > 0)
            oi = find_prev(w, a, b);
    }
    const nv_contact *old = oi >= 0 ? &w->prev[oi] : NULL;
    /* The previous contacts come in about the order of this step's: ask for those a little
     * further on. */
    if (old && oi + NV_STREAM_AHEAD < w->nprev)
        nv_prefetch_contact(&w->prev[oi + NV_STREAM_AHEAD], 0);
    if (nv_grow_clist(out, out->n + 1) != SF_OK)
        return SF_ERR_NOMEM;
    nv_contact *c = &out->c[out->n++];
    c->frozen = 0;
    c->a = a;
    c->b = b;
    c->count = (uint8_t)m.count;
    c->nx = m.normal.x;
    c->ny = m.normal.y;
    c->friction = (float)sf_mix_friction(w->friction[a], w->friction[b]);
    c->restitution = sf_mix_restitution(w->restitution[a], w->restitution[b]);
    if (reused) {
        out->m[out->n - 1] = *old_memo;
        out->memos_set = 1;
    } else if (memo) {
        nv_memo_keep(&m, &pa, &pb, keep, &out->m[out->n - 1]);
        out->memos_set = 1;
    }
    /* Impulses are per substep: rescale them if the substep changed since the last step. */
    const double scale = w->last_h > 0.0 ? w->h / w->last_h : 0.0;
    for (int k = 0; k < m.count; ++k) {
        nv_point *p = &c->p[k];
        p->normal_impulse = p->tangent_impulse = 0.0f;
        p->total_normal = p->total_tangent = 0.0;
        p->rax = m.point[k].x - w->px[a];
        p->ray = m.point[k].y - w->py[a];
        p->rbx = m.point[k].x - w->px[b];
        p->rby = m.point[k].y - w->py[b];
        p->sep = m.sep[k];
        p->px = m.point[k].x;
        p->py = m.point[k].y;
        p->id = m.id[k];
        if (old) {
            for (int j = 0; j < old->count; ++j) {
                if (old->p[j].id == m.id[k]) {
                    p->normal_impulse = (float)(scale * old->p[j].normal_impulse);
                    p->tangent_impulse = (float)(scale * old->p[j].tangent_impulse);
                    break;
                }
            }
        }
    }
    return SF_OK;
}

/*
 * The views apply pending removals first. That changes only how the world stores its contacts,
 * not what any view shows, so the const interface holds.
 */
int nv_backend_contact_count(const void *impl)
{
    nv_pack_contacts((nv_world *)impl);
    return ((const nv_world *)impl)->ncontacts;
}

int nv_backend_get_contact(const void *impl, int index, sf_contact_view *out)
{
    nv_pack_contacts((nv_world *)impl);
    const nv_world *w = impl;
    if (index < 0 || index >= w->ncontacts || !out)
        return SF_ERR_INVALID;
    const nv_contact *c = &w->contacts[index];
    memset(out, 0, sizeof *out);
    out->body_a = w->id[c->a];
    out->body_b = w->id[c->b];
    out->point_count = c->count;
    out->normal = (sf_vec2){c->nx, c->ny};
    for (int k = 0; k < c->count; ++k) {
        out->points[k] = (sf_vec2){c->p[k].px, c->p[k].py};
        out->separation[k] = c->p[k].sep;
        out->normal_impulse[k] = c->p[k].total_normal;
        out->tangent_impulse[k] = c->p[k].total_tangent;
    }
    return SF_OK;
}
