/* Narrow phase of the native engine: manifolds of circles and rounded convex polygons. */
#include "collide.h"

#include <math.h>

static inline double dot(sf_vec2 a, sf_vec2 b) { return a.x * b.x + a.y * b.y; }
static inline sf_vec2 sub(sf_vec2 a, sf_vec2 b) { return (sf_vec2){a.x - b.x, a.y - b.y}; }
static inline sf_vec2 madd(sf_vec2 a, double s, sf_vec2 b)
{
    return (sf_vec2){a.x + s * b.x, a.y + s * b.y};
}

void nv_polygon_normals(const sf_vec2 *v, int count, sf_vec2 *normals)
{
    for (int i = 0; i < count; ++i) {
        const sf_vec2 e = sub(v[i + 1 < count ? i + 1 : 0], v[i]);
        const double len = sqrt(e.x * e.x + e.y * e.y);
        normals[i] = (sf_vec2){e.y / len, -e.x / len};
    }
}

/* Feature ids: bit 31 set when b's face is the reference, edge and vertex indices in the rest. */
#define ID_FLIP (1u << 31)
#define ID_VERTEX (1u << 30)

static void circles(const nv_shape *a, const nv_shape *b, double keep, nv_manifold *m)
{
    const sf_vec2 d = sub(b->center, a->center);
    const double dist = sqrt(dot(d, d));
    const double sep = dist - a->radius - b->radius;
    if (sep > keep)
        return;
    /* Concentric disks have no preferred direction; any fixed one keeps the result reproducible. */
    const sf_vec2 n = dist > 0.0 ? (sf_vec2){d.x / dist, d.y / dist} : (sf_vec2){0.0, 1.0};
    m->count = 1;
    m->normal = n;
    m->face = 0;
    m->gain[0] = 0.0;
    m->sep[0] = sep;
    m->point[0] = madd(a->center, a->radius + 0.5 * sep, n);
    m->id[0] = 0;
}

/* Polygon p against circle c; the normal points from p to c. */
static void polygon_circle(const nv_shape *p, const nv_shape *c, double keep, nv_manifold *m)
{
    const double rsum = p->radius + c->radius;
    const sf_vec2 x = c->center;
    int face = 0;
    double smax = -INFINITY;
    for (int i = 0; i < p->count; ++i) {
        const double s = dot(p->n[i], sub(x, p->v[i]));
        if (s > smax) {
            smax = s;
            face = i;
        }
    }
    if (smax - rsum > keep)
        return;
    const sf_vec2 v1 = p->v[face], v2 = p->v[face + 1 < p->count ? face + 1 : 0];
    sf_vec2 n = p->n[face];
    double sep = smax - rsum;
    sf_vec2 core = madd(x, -smax, n); /* closest point of the polygon's core */
    uint32_t id = (uint32_t)face;
    if (smax > 0.0) {
        int vertex = -1;
        if (dot(sub(x, v1), sub(v2, v1)) <= 0.0)
            vertex = face;
        else if (dot(sub(x, v2), sub(v1, v2)) <= 0.0)
            vertex = face + 1 < p->count ? face + 1 : 0;
        if (vertex >= 0) {
            const sf_vec2 d = sub(x, p->v[vertex]);
            const double dist = sqrt(dot(d, d));
            sep = dist - rsum;
            if (sep > keep)
                return;
            if (dist > 0.0)
                n = (sf_vec2){d.x / dist, d.y / dist};
            core = p->v[vertex];
            id = ID_VERTEX | (uint32_t)vertex;
        }
    }
    m->count = 1;
    m->normal = n;
    m->face = (id & ID_VERTEX) == 0;
    m->ref = 0;
    m->gain[0] = 0.0;
    m->sep[0] = sep;
    m->point[0] = madd(core, p->radius + 0.5 * sep, n);
    m->id[0] = id;
}

/* Least projection n . v over the vertices; unrolled for the common small counts (the order of
 * the comparisons is the same in every case). */
static inline __attribute__((always_inline)) double min_proj_n(sf_vec2 n, const sf_vec2 *v, int count)
{
    double s = INFINITY;
    for (int j = 0; j < count; ++j) {
        const double sj = n.x * v[j].x + n.y * v[j].y;
        s = sj < s ? sj : s;
    }
    return s;
}

static inline double min_proj(sf_vec2 n, const sf_vec2 *v, int count)
{
    switch (count) {
    case 3: return min_proj_n(n, v, 3);
    case 4: return min_proj_n(n, v, 4);
    case 5: return min_proj_n(n, v, 5);
    case 6: return min_proj_n(n, v, 6);
    default: return min_proj_n(n, v, count);
    }
}

/*
 * Largest separation of q from p over p's edge normals. Polygons of up to 8 sides test every
 * face: stopping once the pair is known to be apart (beyond `limit`) saved less than the
 * mispredicted exits cost. Larger ones stop there.
 */
static double max_separation(const nv_shape *p, const nv_shape *q, double limit, int *edge)
{
    double best = -INFINITY;
    int best_i = 0;
    /* Selects instead of branches: which face wins is close to random across pairs. */
    for (int i = 0; i < p->count; ++i) {
        /* The deepest vertex along -n is found on n . x alone; the face's offset comes off once. */
        const sf_vec2 n = p->n[i];
        const double s = min_proj(n, q->v, q->count) - (n.x * p->v[i].x + n.y * p->v[i].y);
        best_i = s > best ? i : best_i;
        best = s > best ? s : best;
        if (p->count > 8 && best > limit)
            break;
    }
    *edge = best_i;
    return best;
}

static void polygons(const nv_shape *a, const nv_shape *b, double keep, nv_manifold *m)
{
    const double rsum = a->radius + b->radius;
    const double limit = keep + rsum;
    int ea, eb;
    const double sa = max_separation(a, b, limit, &ea);
    if (sa > limit)
        return;
    const double sb = max_separation(b, a, limit, &eb);
    if (sb > limit)
        return;
    /*
     * Prefer a's face unless b's is clearly better, so that nearly parallel faces do not swap
     * roles from step to step and lose their warm start.
     */
    const sf_vec2 ea0 = sub(a->v[1], a->v[0]);
    const double gain = sb - sa; /* flip when gain > 5e-4 |ea0|, compared in squares */
    const int flip = gain > 0.0 && gain * gain > 2.5e-7 * dot(ea0, ea0);
    const nv_shape *ref = flip ? b : a, *inc = flip ? a : b;
    const int e = flip ? eb : ea;
    const sf_vec2 n = ref->n[e];
    const sf_vec2 v1 = ref->v[e], v2 = ref->v[e + 1 < ref->count ? e + 1 : 0];

    int j = 0;
    double dmin = INFINITY;
    for (int k = 0; k < inc->count; ++k) {
        const double d = dot(inc->n[k], n);
        if (d < dmin) {
            dmin = d;
            j = k;
        }
    }
    const int j2 = j + 1 < inc->count ? j + 1 : 0;
    const sf_vec2 w1 = inc->v[j], w2 = inc->v[j2];

    /* Clip the incident edge w1 + lambda (w2 - w1) to the slab between the reference edge's ends. */
    const sf_vec2 t = sub(v2, v1);
    const double len2 = dot(t, t);
    const double a1 = dot(t, sub(w1, v1)), a2 = dot(t, sub(w2, v1));
    double lo = 0.0, hi = 1.0;
    const double da = a2 - a1;
    if (da != 0.0) {
        double l0 = (0.0 - a1) / da, l1 = (len2 - a1) / da;
        if (l0 > l1) {
            const double tmp = l0;
            l0 = l1;
            l1 = tmp;
        }
        lo = fmax(lo, l0);
        hi = fmin(hi, l1);
    } else if (a1 < 0.0 || a1 > len2) {
        lo = 1.0, hi = 0.0;
    }
    const double rref = ref->radius, rinc = inc->radius;
    const uint32_t base = (flip ? ID_FLIP : 0u) | ((uint32_t)e << 16) | ((uint32_t)j << 8);
    m->normal = flip ? (sf_vec2){-n.x, -n.y} : n;
    m->count = 0;
    m->face = 1;
    m->ref = flip;
    if (lo > hi) {
        /* The edges do not overlap along the face (corner against corner): keep the deepest vertex. */
        const sf_vec2 w = dot(n, sub(w1, v1)) <= dot(n, sub(w2, v1)) ? w1 : w2;
        const double sc = dot(n, sub(w, v1));
        if (sc - rsum > keep)
            return;
        /* Corners near each other: which features are closest changes as they slide. */
        m->face = 0;
        m->gain[0] = 0.0;
        m->count = 1;
        m->sep[0] = sc - rsum;
        m->point[0] = madd(w, 0.5 * (rref - sc - rinc), n);
        m->id[0] = base | ID_VERTEX;
        return;
    }
    const double lam[2] = {lo, hi};
    const int np = hi > lo ? 2 : 1;
    /* A point clipped at the reference face's end is no fixed point of the incident edge: it
     * moves along that edge as the faces slide, its separation by `gain` times the slide. */
    const sf_vec2 ei = sub(w2, w1);
    const double along = fabs(dot(t, ei)), across = fabs(t.x * ei.y - t.y * ei.x);
    const double slide_gain = along > 0.0 ? across / along : INFINITY;
    for (int k = 0; k < np; ++k) {
        const sf_vec2 p = madd(w1, lam[k], ei);
        const double sc = dot(n, sub(p, v1));
        const double s = sc - rsum;
        if (s > keep)
            continue;
        const int c = m->count++;
        m->sep[c] = s;
        m->point[c] = madd(p, 0.5 * (rref - sc - rinc), n);
        m->id[c] = base | (uint32_t)k;
        m->gain[c] = lam[k] == 0.0 || lam[k] == 1.0 ? 0.0 : slide_gain;
    }
}

void nv_collide(const nv_shape *a, const nv_shape *b, double keep, nv_manifold *m)
{
    m->count = 0;
    m->circle = 0;
    if (a->kind == NV_CIRCLE && b->kind == NV_CIRCLE) {
        circles(a, b, keep, m);
    } else if (a->kind == NV_POLY && b->kind == NV_CIRCLE) {
        polygon_circle(a, b, keep, m);
        m->circle = 2;
    } else if (a->kind == NV_CIRCLE) {
        polygon_circle(b, a, keep, m);
        m->normal = (sf_vec2){-m->normal.x, -m->normal.y};
        m->ref = 1;
        m->circle = 1;
    } else {
        polygons(a, b, keep, m);
    }
}

static inline sf_vec2 to_world(const nv_pose *f, const float *l)
{
    const double x = l[0], y = l[1];
    return (sf_vec2){f->x + f->c * x - f->s * y, f->y + f->s * x + f->c * y};
}

static inline void to_local(const nv_pose *f, sf_vec2 p, float *l)
{
    const double dx = p.x - f->x, dy = p.y - f->y;
    l[0] = (float)(f->c * dx + f->s * dy);
    l[1] = (float)(-f->s * dx + f->c * dy);
}

void nv_memo_keep(const nv_manifold *m, const nv_pose *a, const nv_pose *b, double keep,
                  nv_memo *memo)
{
    memo->count = 0;
    if (!m->face || m->count == 0)
        return;
    const nv_pose *f = m->ref ? b : a;
    memo->ref = (uint8_t)m->ref;
    memo->nx = (float)(f->c * m->normal.x + f->s * m->normal.y);
    memo->ny = (float)(-f->s * m->normal.x + f->c * m->normal.y);
    memo->rel_angle = b->angle - a->angle;
    memo->keep = (float)keep;
    memo->circle = (uint8_t)m->circle;
    for (int k = 0; k < m->count; ++k) {
        const double h = 0.5 * m->sep[k];
        to_local(a, madd(m->point[k], -h, m->normal), memo->qa[k]);
        to_local(b, madd(m->point[k], h, m->normal), memo->qb[k]);
        /* A circle's surface point is the one facing the face, wherever the face has turned:
         * kept as its distance from the centre. */
        float *q = m->circle == 1 ? memo->qa[k] : m->circle == 2 ? memo->qb[k] : NULL;
        if (q) {
            q[0] = (float)sqrt((double)q[0] * q[0] + (double)q[1] * q[1]);
            q[1] = 0.0f;
        }
        memo->id[k] = m->id[k];
        memo->gain[k] = (float)m->gain[k];
    }
    memo->count = (uint8_t)m->count;
}

int nv_memo_reuse(const nv_memo *memo, const nv_pose *a, const nv_pose *b, double lever,
                  double keep, double tol, double spec, nv_manifold *m, double *slip_out)
{
    if (memo->count == 0)
        return 0;
    const nv_pose *f = memo->ref ? b : a;
    const double turn = fabs(b->angle - a->angle - memo->rel_angle) * lever;
    const double lx = memo->nx, ly = memo->ny;
    const sf_vec2 n = {f->c * lx - f->s * ly, f->s * lx + f->c * ly};
    double worst = 0.0, moved = 0.0;
    int ok = 1;
    for (int k = 0; k < memo->count; ++k) {
        const sf_vec2 qa = memo->circle == 1 ? madd((sf_vec2){a->x, a->y}, memo->qa[k][0], n)
                                             : to_world(a, memo->qa[k]);
        const sf_vec2 qb = memo->circle == 2 ? madd((sf_vec2){b->x, b->y}, -memo->qb[k][0], n)
                                             : to_world(b, memo->qb[k]);
        const sf_vec2 d = sub(qb, qa);
        const double sep = dot(n, d), across = fabs(n.x * d.y - n.y * d.x);
        const double gain = memo->gain[k];
        const double slip = (across + turn) * (1.0 + gain);
        worst = slip > worst ? slip : worst;
        moved = across + turn > moved ? across + turn : moved;
        ok &= sep <= keep;
        m->sep[k] = sep;
        m->point[k] = (sf_vec2){0.5 * (qa.x + qb.x), 0.5 * (qa.y + qb.y)};
        m->id[k] = memo->id[k];
        m->gain[k] = gain;
    }
    if (slip_out)
        *slip_out = worst;
    /* A feature left out (farther than the computation's reach) must stay farther than this
     * step's reach less the speculative distance. */
    if (!ok || !(worst <= tol) || !(moved <= (double)memo->keep - keep + spec))
        return 0;
    m->count = memo->count;
    m->normal = n;
    m->face = 1;
    m->ref = memo->ref;
    return 1;
}
