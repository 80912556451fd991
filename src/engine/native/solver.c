/*
 * The soft-step contact solver of the native engine.
 *
 * One step of length dt is split into n substeps of h = dt / n. The manifolds found at the start
 * of the step stay fixed (normal, anchors); in each substep a point's separation is updated from
 * the bodies' displacement since the start of the step, linearised in the rotation:
 *   s = s0 + n . (dp_b - dp_a) + dq_b cross(r_b, n) - dq_a cross(r_a, n),
 * which is exact for translations and for disks. Overlap is removed by a soft constraint (a
 * spring of frequency contact_hz and damping ratio zeta expressed as bias, mass and impulse
 * scales), gaps are closed at most to contact, and an unbiased relax pass takes the push-out
 * velocity back out so that it adds no energy. docs/engine.md gives the equations.
 *
 * The contacts are coloured so that no two of one colour share a moving body; within a colour
 * the points are paired into two-lane constraints (nv_wide) solved together with SSE2 (or a
 * plain two-element fallback elsewhere). Pairing independent points gives exactly the result of
 * solving them one after the other, so the sweep is still a fixed-order Gauss-Seidel sweep.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"

#if defined(__SSE2__)
#include <emmintrin.h>
typedef __m128d v2;
static inline v2 ld(const double *p) { return _mm_loadu_pd(p); }
static inline void put(double *p, v2 a) { _mm_storeu_pd(p, a); }
static inline v2 mk(double lo, double hi) { return _mm_set_pd(hi, lo); }
static inline v2 splat(double a) { return _mm_set1_pd(a); }
static inline v2 add(v2 a, v2 b) { return _mm_add_pd(a, b); }
static inline v2 sub(v2 a, v2 b) { return _mm_sub_pd(a, b); }
static inline v2 mul(v2 a, v2 b) { return _mm_mul_pd(a, b); }
static inline v2 vmax(v2 a, v2 b) { return _mm_max_pd(a, b); } /* a > b ? a : b per lane */
static inline v2 vmin(v2 a, v2 b) { return _mm_min_pd(a, b); } /* a < b ? a : b per lane */
static inline v2 gt(v2 a, v2 b) { return _mm_cmpgt_pd(a, b); }
static inline v2 sel(v2 m, v2 a, v2 b) { return _mm_or_pd(_mm_and_pd(m, a), _mm_andnot_pd(m, b)); }
static inline double lo(v2 a) { return _mm_cvtsd_f64(a); }
static inline double hi(v2 a) { return _mm_cvtsd_f64(_mm_unpackhi_pd(a, a)); }
#else
typedef struct v2 {
    double x[2];
} v2;
static inline v2 ld(const double *p) { return (v2){{p[0], p[1]}}; }
static inline void put(double *p, v2 a) { p[0] = a.x[0], p[1] = a.x[1]; }
static inline v2 mk(double l, double h) { return (v2){{l, h}}; }
static inline v2 splat(double a) { return (v2){{a, a}}; }
static inline v2 add(v2 a, v2 b) { return (v2){{a.x[0] + b.x[0], a.x[1] + b.x[1]}}; }
static inline v2 sub(v2 a, v2 b) { return (v2){{a.x[0] - b.x[0], a.x[1] - b.x[1]}}; }
static inline v2 mul(v2 a, v2 b) { return (v2){{a.x[0] * b.x[0], a.x[1] * b.x[1]}}; }
static inline v2 vmax(v2 a, v2 b)
{
    return (v2){{a.x[0] > b.x[0] ? a.x[0] : b.x[0], a.x[1] > b.x[1] ? a.x[1] : b.x[1]}};
}
static inline v2 vmin(v2 a, v2 b)
{
    return (v2){{a.x[0] < b.x[0] ? a.x[0] : b.x[0], a.x[1] < b.x[1] ? a.x[1] : b.x[1]}};
}
/* masks as 1.0 / 0.0 */
static inline v2 gt(v2 a, v2 b) { return (v2){{a.x[0] > b.x[0], a.x[1] > b.x[1]}}; }
static inline v2 sel(v2 m, v2 a, v2 b)
{
    return (v2){{m.x[0] != 0.0 ? a.x[0] : b.x[0], m.x[1] != 0.0 ? a.x[1] : b.x[1]}};
}
static inline double lo(v2 a) { return a.x[0]; }
static inline double hi(v2 a) { return a.x[1]; }
#endif

typedef struct soft {
    double bias_rate, mass_scale, impulse_scale;
} soft;

static soft make_soft(double hz, double zeta, double h)
{
    const double omega = 2.0 * M_PI * hz;
    const double a1 = 2.0 * zeta + h * omega;
    const double a2 = h * omega * a1;
    const double a3 = 1.0 / (1.0 + a2);
    return (soft){omega / a1, a2 * a3, a3};
}

static inline double max2(double a, double b) { return a > b ? a : b; }
static inline double min2(double a, double b) { return a < b ? a : b; }

static int grow_constraints(nv_world *w, int points, int contacts)
{
    /* Each colour's two point sets may leave one lane empty: room for that too. */
    const int need = points / 2 + 2 * 64 + 2, need_order = 2 * contacts;
    if (need <= w->cap_wide && need_order <= 2 * w->cap_wide)
        return SF_OK;
    int cap = w->cap_wide ? w->cap_wide : 512;
    while (cap < need || 2 * cap < need_order)
        cap *= 2;
    nv_wide *c = realloc(w->wide, sizeof *c * (size_t)cap);
    if (!c)
        return SF_ERR_NOMEM;
    w->wide = c;
    nv_extra *e = realloc(w->extra, 2 * sizeof *e * (size_t)cap);
    if (!e)
        return SF_ERR_NOMEM;
    w->extra = e;
    int *o = realloc(w->color_order, 2 * sizeof *o * (size_t)cap);
    if (!o)
        return SF_ERR_NOMEM;
    w->color_order = o;
    w->cap_wide = cap;
    return SF_OK;
}

enum { NV_COLORS = 64 };

/*
 * Orders the contacts by a greedy colouring in which no two contacts of one colour share a moving
 * body; the last colour takes whatever does not fit in the others (its points are never paired).
 * Returns the colour starts in start[0..NV_COLORS].
 */
static void color_contacts(nv_world *w, int *order, int *start)
{
    int *color = order + w->ncontacts;
    uint64_t *used = w->body_colors;
    for (int k = 0; k <= NV_COLORS; ++k)
        start[k] = 0;
    for (int i = 0; i < w->n; ++i)
        used[i] = 0;
    for (int c = 0; c < w->ncontacts; ++c) {
        const int a = w->contacts[c].a, b = w->contacts[c].b;
        const uint64_t ua = w->is_static[a] ? 0 : used[a], ub = w->is_static[b] ? 0 : used[b];
        const uint64_t free_bits = ~(ua | ub) & ~(1ull << (NV_COLORS - 1));
        int k = NV_COLORS - 1;
        if (free_bits) {
            k = __builtin_ctzll(free_bits);
            if (!w->is_static[a])
                used[a] |= 1ull << k;
            if (!w->is_static[b])
                used[b] |= 1ull << k;
        }
        color[c] = k;
        start[k + 1]++;
    }
    for (int k = 0; k < NV_COLORS; ++k)
        start[k + 1] += start[k];
    int fill[NV_COLORS];
    for (int k = 0; k < NV_COLORS; ++k)
        fill[k] = start[k];
    for (int c = 0; c < w->ncontacts; ++c)
        order[fill[color[c]]++] = c;
}

/* Fills lane `l` of wide `q` from point k of contact ct. */
static void fill_lane(nv_world *w, nv_contact *ct, int k, int q, int l)
{
    const nv_state *A = &w->state[ct->a], *B = &w->state[ct->b];
    const nv_point *p = &ct->p[k];
    nv_wide *s = &w->wide[q];
    const double nx = ct->nx, ny = ct->ny, tx = ny, ty = -nx;
    const int sink = w->n;
    const int fa = w->is_static[ct->a], fb = w->is_static[ct->b];
    s->ra[l] = ct->a;
    s->rb[l] = ct->b;
    s->wa[l] = fa ? sink : ct->a;
    s->wb[l] = fb ? sink : ct->b;
    s->wall[l] = (fa || fb) ? 1.0 : 0.0;
    s->nx[l] = nx;
    s->ny[l] = ny;
    s->mu[l] = ct->friction;
    const double rna = p->rax * ny - p->ray * nx, rnb = p->rbx * ny - p->rby * nx;
    const double rta = p->rax * ty - p->ray * tx, rtb = p->rbx * ty - p->rby * tx;
    s->rna[l] = rna;
    s->rnb[l] = rnb;
    s->rta[l] = rta;
    s->rtb[l] = rtb;
    s->sep0[l] = p->sep0;
    const double ma = A->inv_mass, mb = B->inv_mass, ia = A->inv_inertia, ib = B->inv_inertia;
    const double kn = ma + mb + ia * rna * rna + ib * rnb * rnb;
    const double kt = ma + mb + ia * rta * rta + ib * rtb * rtb;
    s->nmass[l] = kn > 0.0 ? 1.0 / kn : 0.0;
    s->tmass[l] = kt > 0.0 ? 1.0 / kt : 0.0;
    s->ln[l] = p->normal_impulse;
    s->lt[l] = p->tangent_impulse;
    nv_extra *e = &w->extra[2 * q + l];
    e->approach = (B->vx - A->vx) * nx + (B->vy - A->vy) * ny + B->w * rnb - A->w * rna;
    e->restitution = ct->restitution;
    e->total_normal = 0.0;
    e->total_tangent = 0.0;
    ct->slot[k] = 2 * q + l;
}

/* An empty lane: reads the zero body, writes the sink, has no mass and so no impulse. */
static void empty_lane(nv_world *w, int q, int l)
{
    nv_wide *s = &w->wide[q];
    const int sink = w->n, zero = w->n + 1;
    s->ra[l] = s->rb[l] = zero;
    s->wa[l] = s->wb[l] = sink;
    s->wall[l] = 0.0;
    s->nx[l] = 1.0;
    s->ny[l] = 0.0;
    s->mu[l] = s->rna[l] = s->rnb[l] = s->rta[l] = s->rtb[l] = s->sep0[l] = 0.0;
    s->nmass[l] = s->tmass[l] = s->ln[l] = s->lt[l] = 0.0;
    memset(&w->extra[2 * q + l], 0, sizeof w->extra[0]);
}

/*
 * Constraints from the manifolds. Within each colour the first points of its contacts, then the
 * second points, are paired lane by lane; the overflow colour is not paired.
 */
static int prepare(nv_world *w)
{
    int points = 0;
    for (int c = 0; c < w->ncontacts; ++c)
        points += w->contacts[c].count;
    if (grow_constraints(w, points, w->ncontacts) != SF_OK || nv_grow_bodies(w, w->n + 2) != SF_OK)
        return SF_ERR_NOMEM;
    memset(&w->state[w->n], 0, 2 * sizeof w->state[0]);
    int start[NV_COLORS + 1];
    int *order = w->color_order;
    color_contacts(w, order, start);
    int q = 0;
    for (int k = 0; k < NV_COLORS; ++k) {
        const int pairable = k < NV_COLORS - 1;
        for (int pt = 0; pt < 2; ++pt) {
            int lane = 0;
            for (int o = start[k]; o < start[k + 1]; ++o) {
                nv_contact *ct = &w->contacts[order[o]];
                if (ct->count <= pt)
                    continue;
                fill_lane(w, ct, pt, q, lane);
                if (lane == 1 || !pairable) {
                    if (lane == 0)
                        empty_lane(w, q, 1);
                    q++;
                    lane = 0;
                } else {
                    lane = 1;
                }
            }
            if (lane == 1) {
                empty_lane(w, q, 1);
                q++;
            }
        }
    }
    w->nwide = q;
    return SF_OK;
}

typedef struct lanes {
    nv_state *ra0, *ra1, *rb0, *rb1; /* read */
    nv_state *wa0, *wa1, *wb0, *wb1; /* write */
} lanes;

static inline lanes lanes_of(nv_state *st, const nv_wide *s)
{
    return (lanes){&st[s->ra[0]], &st[s->ra[1]], &st[s->rb[0]], &st[s->rb[1]],
                   &st[s->wa[0]], &st[s->wa[1]], &st[s->wb[0]], &st[s->wb[1]]};
}

/*
 * Applies the impulses carried over from the previous substep (or step). Those impulses are the
 * whole impulse the previous substep delivered, so they are also summed here into the step's
 * totals (with_totals), the last substep's being added after the loop.
 */
static void warm_start(nv_world *w, int with_totals)
{
    nv_state *st = w->state;
    for (int q = 0; q < w->nwide; ++q) {
        const nv_wide *s = &w->wide[q];
        const lanes L = lanes_of(st, s);
        const v2 ln = ld(s->ln), lt = ld(s->lt), nx = ld(s->nx), ny = ld(s->ny);
        const v2 Px = add(mul(ln, nx), mul(lt, ny)), Py = sub(mul(ln, ny), mul(lt, nx));
        const v2 ma = mk(L.ra0->inv_mass, L.ra1->inv_mass), mb = mk(L.rb0->inv_mass, L.rb1->inv_mass);
        const v2 ia = mk(L.ra0->inv_inertia, L.ra1->inv_inertia);
        const v2 ib = mk(L.rb0->inv_inertia, L.rb1->inv_inertia);
        const v2 vax = sub(mk(L.ra0->vx, L.ra1->vx), mul(ma, Px));
        const v2 vay = sub(mk(L.ra0->vy, L.ra1->vy), mul(ma, Py));
        const v2 wa = sub(mk(L.ra0->w, L.ra1->w),
                          mul(ia, add(mul(ln, ld(s->rna)), mul(lt, ld(s->rta)))));
        const v2 vbx = add(mk(L.rb0->vx, L.rb1->vx), mul(mb, Px));
        const v2 vby = add(mk(L.rb0->vy, L.rb1->vy), mul(mb, Py));
        const v2 wb = add(mk(L.rb0->w, L.rb1->w),
                          mul(ib, add(mul(ln, ld(s->rnb)), mul(lt, ld(s->rtb)))));
        L.wa0->vx = lo(vax), L.wa0->vy = lo(vay), L.wa0->w = lo(wa);
        L.wa1->vx = hi(vax), L.wa1->vy = hi(vay), L.wa1->w = hi(wa);
        L.wb0->vx = lo(vbx), L.wb0->vy = lo(vby), L.wb0->w = lo(wb);
        L.wb1->vx = hi(vbx), L.wb1->vy = hi(vby), L.wb1->w = hi(wb);
        if (with_totals) {
            nv_extra *x = &w->extra[2 * q];
            x[0].total_normal += s->ln[0];
            x[0].total_tangent += s->lt[0];
            x[1].total_normal += s->ln[1];
            x[1].total_tangent += s->lt[1];
        }
    }
}

/*
 * One Gauss-Seidel pass over all constraints in their fixed order: the normal constraint of each
 * point (soft when biased and overlapping, speculative when apart), then Coulomb friction.
 */
static void solve(nv_world *w, double inv_h, soft dyn, soft fix, int use_bias)
{
    nv_state *st = w->state;
    const v2 zero = splat(0.0), one = splat(1.0), ih = splat(inv_h);
    const v2 neg_push = splat(-w->def.max_push_speed);
    const v2 br_d = splat(dyn.bias_rate), ms_d = splat(dyn.mass_scale), is_d = splat(dyn.impulse_scale);
    const v2 br_f = splat(fix.bias_rate), ms_f = splat(fix.mass_scale), is_f = splat(fix.impulse_scale);
    for (int q = 0; q < w->nwide; ++q) {
        nv_wide *s = &w->wide[q];
        const lanes L = lanes_of(st, s);
        const v2 nx = ld(s->nx), ny = ld(s->ny), rna = ld(s->rna), rnb = ld(s->rnb);
        const v2 ma = mk(L.ra0->inv_mass, L.ra1->inv_mass), mb = mk(L.rb0->inv_mass, L.rb1->inv_mass);
        const v2 ia = mk(L.ra0->inv_inertia, L.ra1->inv_inertia);
        const v2 ib = mk(L.rb0->inv_inertia, L.rb1->inv_inertia);
        v2 vax = mk(L.ra0->vx, L.ra1->vx), vay = mk(L.ra0->vy, L.ra1->vy), wa = mk(L.ra0->w, L.ra1->w);
        v2 vbx = mk(L.rb0->vx, L.rb1->vx), vby = mk(L.rb0->vy, L.rb1->vy), wb = mk(L.rb0->w, L.rb1->w);
        const v2 ddx = sub(mk(L.rb0->dpx, L.rb1->dpx), mk(L.ra0->dpx, L.ra1->dpx));
        const v2 ddy = sub(mk(L.rb0->dpy, L.rb1->dpy), mk(L.ra0->dpy, L.ra1->dpy));
        const v2 dqa = mk(L.ra0->dq, L.ra1->dq), dqb = mk(L.rb0->dq, L.rb1->dq);
        const v2 sep = sub(add(add(add(ld(s->sep0), mul(nx, ddx)), mul(ny, ddy)), mul(dqb, rnb)),
                           mul(dqa, rna));
        const v2 apart = gt(sep, zero);
        v2 bias, mscale, iscale;
        if (use_bias) {
            const v2 wall = gt(ld(s->wall), zero);
            const v2 push = vmax(mul(sel(wall, br_f, br_d), sep), neg_push);
            bias = sel(apart, mul(sep, ih), push);
            mscale = sel(apart, one, sel(wall, ms_f, ms_d));
            iscale = sel(apart, zero, sel(wall, is_f, is_d));
        } else {
            bias = sel(apart, mul(sep, ih), zero);
            mscale = one;
            iscale = zero;
        }
        const v2 vn = sub(add(add(mul(sub(vbx, vax), nx), mul(sub(vby, vay), ny)), mul(wb, rnb)),
                          mul(wa, rna));
        const v2 ln0 = ld(s->ln);
        v2 imp = sub(mul(sub(zero, mul(ld(s->nmass), mscale)), add(vn, bias)), mul(iscale, ln0));
        const v2 ln = vmax(add(ln0, imp), zero);
        imp = sub(ln, ln0);
        put(s->ln, ln);
        vax = sub(vax, mul(mul(ma, imp), nx));
        vay = sub(vay, mul(mul(ma, imp), ny));
        wa = sub(wa, mul(mul(ia, imp), rna));
        vbx = add(vbx, mul(mul(mb, imp), nx));
        vby = add(vby, mul(mul(mb, imp), ny));
        wb = add(wb, mul(mul(ib, imp), rnb));

        const v2 tx = ny, ty = sub(zero, nx), rta = ld(s->rta), rtb = ld(s->rtb);
        const v2 vt = sub(add(add(mul(sub(vbx, vax), tx), mul(sub(vby, vay), ty)), mul(wb, rtb)),
                          mul(wa, rta));
        const v2 lim = mul(ld(s->mu), ln), lt0 = ld(s->lt);
        const v2 lt = vmin(vmax(sub(lt0, mul(ld(s->tmass), vt)), sub(zero, lim)), lim);
        const v2 it = sub(lt, lt0);
        put(s->lt, lt);
        vax = sub(vax, mul(mul(ma, it), tx));
        vay = sub(vay, mul(mul(ma, it), ty));
        wa = sub(wa, mul(mul(ia, it), rta));
        vbx = add(vbx, mul(mul(mb, it), tx));
        vby = add(vby, mul(mul(mb, it), ty));
        wb = add(wb, mul(mul(ib, it), rtb));
        L.wa0->vx = lo(vax), L.wa0->vy = lo(vay), L.wa0->w = lo(wa);
        L.wa1->vx = hi(vax), L.wa1->vy = hi(vay), L.wa1->w = hi(wa);
        L.wb0->vx = lo(vbx), L.wb0->vy = lo(vby), L.wb0->w = lo(wb);
        L.wb1->vx = hi(vbx), L.wb1->vy = hi(vby), L.wb1->w = hi(wb);
    }
}

/* Aim for -e times the approach speed where the bodies met faster than the threshold. */
static void restitution(nv_world *w)
{
    nv_state *st = w->state;
    const double threshold = w->def.restitution_threshold;
    for (int q = 0; q < w->nwide; ++q) {
        nv_wide *s = &w->wide[q];
        for (int l = 0; l < 2; ++l) {
            nv_extra *x = &w->extra[2 * q + l];
            const double e = x->restitution;
            if (e == 0.0 || x->approach > -threshold || x->total_normal == 0.0)
                continue;
            const nv_state *A = &st[s->ra[l]], *B = &st[s->rb[l]];
            nv_state *WA = &st[s->wa[l]], *WB = &st[s->wb[l]];
            const double nx = s->nx[l], ny = s->ny[l], rna = s->rna[l], rnb = s->rnb[l];
            const double vn = (B->vx - A->vx) * nx + (B->vy - A->vy) * ny + B->w * rnb - A->w * rna;
            double imp = -s->nmass[l] * (vn + e * x->approach);
            const double ln = max2(s->ln[l] + imp, 0.0);
            imp = ln - s->ln[l];
            s->ln[l] = ln;
            x->total_normal += imp;
            const double vax = A->vx - A->inv_mass * imp * nx, vay = A->vy - A->inv_mass * imp * ny;
            const double wa = A->w - A->inv_inertia * imp * rna;
            const double vbx = B->vx + B->inv_mass * imp * nx, vby = B->vy + B->inv_mass * imp * ny;
            const double wb = B->w + B->inv_inertia * imp * rnb;
            WA->vx = vax, WA->vy = vay, WA->w = wa;
            WB->vx = vbx, WB->vy = vby, WB->w = wb;
        }
    }
}

int nv_solve(nv_world *w, double dt)
{
    const int n = w->def.substeps;
    const double h = dt / n, inv_h = 1.0 / h;
    const double gx = w->def.gravity.x, gy = w->def.gravity.y;
    /* A spring faster than a quarter of the substep rate is not resolved by the integrator. */
    const double hz = min2(w->def.contact_hz, 0.25 * inv_h);
    const soft dyn = make_soft(hz, w->def.contact_damping, h);
    /* Against a wall only one body moves, so the same overlap is held by a stiffer spring. */
    const soft fix = make_soft(min2(2.0 * hz, 0.25 * inv_h), w->def.contact_damping, h);
    if (prepare(w) != SF_OK)
        return SF_ERR_NOMEM;
    nv_state *st = w->state;
    const int nb = w->n;
    for (int i = 0; i < nb; ++i)
        st[i].dpx = st[i].dpy = st[i].dq = 0.0;
    for (int s = 0; s < n; ++s) {
        for (int i = 0; i < nb; ++i) {
            if (w->is_static[i])
                continue;
            st[i].vx += h * gx;
            st[i].vy += h * gy;
        }
        warm_start(w, s > 0);
        solve(w, inv_h, dyn, fix, 1);
        for (int i = 0; i < nb; ++i) {
            if (w->is_static[i])
                continue;
            const double dx = h * st[i].vx, dy = h * st[i].vy, da = h * st[i].w;
            w->px[i] += dx;
            w->py[i] += dy;
            w->angle[i] += da;
            st[i].dpx += dx;
            st[i].dpy += dy;
            st[i].dq += da;
        }
        for (int r = 0; r < w->def.relax_iterations; ++r)
            solve(w, inv_h, dyn, fix, 0);
    }
    for (int q = 0; q < w->nwide; ++q) {
        for (int l = 0; l < 2; ++l) {
            w->extra[2 * q + l].total_normal += w->wide[q].ln[l];
            w->extra[2 * q + l].total_tangent += w->wide[q].lt[l];
        }
    }
    restitution(w);
    return SF_OK;
}

/* Copies impulses back to the manifolds and moves their points and separations to the step's end. */
void nv_finish_contacts(nv_world *w)
{
    const nv_state *st = w->state;
    for (int c = 0; c < w->ncontacts; ++c) {
        nv_contact *ct = &w->contacts[c];
        const nv_state *A = &st[ct->a], *B = &st[ct->b];
        const double ddx = B->dpx - A->dpx, ddy = B->dpy - A->dpy;
        for (int k = 0; k < ct->count; ++k) {
            nv_point *p = &ct->p[k];
            const int slot = ct->slot[k], q = slot >> 1, l = slot & 1;
            const nv_wide *s = &w->wide[q];
            const nv_extra *x = &w->extra[slot];
            p->normal_impulse = s->ln[l];
            p->tangent_impulse = s->lt[l];
            p->total_normal = x->total_normal;
            p->total_tangent = x->total_tangent;
            p->sep = p->sep0 + ct->nx * ddx + ct->ny * ddy + B->dq * s->rnb[l] - A->dq * s->rna[l];
            const double ax = w->px[ct->a] + p->rax - A->dq * p->ray;
            const double ay = w->py[ct->a] + p->ray + A->dq * p->rax;
            const double bx = w->px[ct->b] + p->rbx - B->dq * p->rby;
            const double by = w->py[ct->b] + p->rby + B->dq * p->rbx;
            p->px = 0.5 * (ax + bx);
            p->py = 0.5 * (ay + by);
        }
    }
}
