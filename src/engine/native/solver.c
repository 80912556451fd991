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
 */
#include <math.h>
#include <stdlib.h>

#include "native.h"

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

static int grow_constraints(nv_world *w, int need)
{
    if (need <= w->cap_cons)
        return SF_OK;
    int cap = w->cap_cons ? w->cap_cons : 1024;
    while (cap < need)
        cap *= 2;
    nv_constraint *c = realloc(w->cons, sizeof *c * (size_t)cap);
    if (!c)
        return SF_ERR_NOMEM;
    w->cons = c;
    nv_extra *e = realloc(w->extra, sizeof *e * (size_t)cap);
    if (!e)
        return SF_ERR_NOMEM;
    w->extra = e;
    int *o = realloc(w->color_order, 2 * sizeof *o * (size_t)cap);
    if (!o)
        return SF_ERR_NOMEM;
    w->color_order = o;
    w->cap_cons = cap;
    return SF_OK;
}

enum { NV_COLORS = 64 };

/*
 * Orders the contacts by a greedy colouring in which no two contacts of one colour share a moving
 * body. The solver is a sequential Gauss-Seidel sweep either way, but neighbouring constraints
 * that touch different bodies do not wait for each other's results, so the processor overlaps
 * them. The last colour takes whatever does not fit in the others.
 */
static void color_contacts(nv_world *w, int *order)
{
    int *color = order + w->ncontacts;
    int start[NV_COLORS + 1] = {0};
    uint64_t *used = w->body_colors;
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
    /* start[] now holds each colour's first slot; fill in contact order (stable). */
    for (int c = 0; c < w->ncontacts; ++c)
        order[start[color[c]]++] = c;
}

/* Constraints from the manifolds: anchors as cross products, effective masses, approach speed. */
static int prepare(nv_world *w)
{
    int total = 0;
    for (int c = 0; c < w->ncontacts; ++c)
        total += w->contacts[c].count;
    if (grow_constraints(w, total > w->ncontacts ? total : w->ncontacts) != SF_OK)
        return SF_ERR_NOMEM;
    int *order = w->color_order;
    color_contacts(w, order);
    const nv_state *st = w->state;
    int q = 0;
    for (int o = 0; o < w->ncontacts; ++o) {
        nv_contact *ct = &w->contacts[order[o]];
        const nv_state *A = &st[ct->a], *B = &st[ct->b];
        const double nx = ct->nx, ny = ct->ny, tx = ny, ty = -nx;
        const double ma = A->inv_mass, mb = B->inv_mass, ia = A->inv_inertia, ib = B->inv_inertia;
        ct->first = q;
        for (int k = 0; k < ct->count; ++k, ++q) {
            const nv_point *p = &ct->p[k];
            nv_constraint *s = &w->cons[q];
            s->a = ct->a;
            s->b = ct->b;
            s->fixed_a = w->is_static[ct->a];
            s->fixed_b = w->is_static[ct->b];
            s->nx = nx;
            s->ny = ny;
            s->mu = ct->friction;
            s->rna = p->rax * ny - p->ray * nx;
            s->rnb = p->rbx * ny - p->rby * nx;
            s->rta = p->rax * ty - p->ray * tx;
            s->rtb = p->rbx * ty - p->rby * tx;
            s->sep0 = p->sep0;
            const double kn = ma + mb + ia * s->rna * s->rna + ib * s->rnb * s->rnb;
            const double kt = ma + mb + ia * s->rta * s->rta + ib * s->rtb * s->rtb;
            s->normal_mass = kn > 0.0 ? 1.0 / kn : 0.0;
            s->tangent_mass = kt > 0.0 ? 1.0 / kt : 0.0;
            s->normal_impulse = p->normal_impulse;
            s->tangent_impulse = p->tangent_impulse;
            nv_extra *e = &w->extra[q];
            e->approach =
                (B->vx - A->vx) * nx + (B->vy - A->vy) * ny + B->w * s->rnb - A->w * s->rna;
            e->restitution = ct->restitution;
            e->total_normal = 0.0;
            e->total_tangent = 0.0;
        }
    }
    w->ncons = q;
    return SF_OK;
}

/*
 * Applies the impulses carried over from the previous substep (or step). Those impulses are the
 * whole impulse the previous substep delivered, so they are also summed here into the step's
 * totals (with_totals), the last substep's being added after the loop.
 */
static void warm_start(nv_world *w, int with_totals)
{
    nv_state *st = w->state;
    nv_constraint *cs = w->cons;
    nv_extra *ex = w->extra;
    const int nc = w->ncons;
    for (int q = 0; q < nc; ++q) {
        const nv_constraint *s = &cs[q];
        nv_state *A = &st[s->a], *B = &st[s->b];
        const double ln = s->normal_impulse, lt = s->tangent_impulse;
        const double Px = ln * s->nx + lt * s->ny, Py = ln * s->ny - lt * s->nx;
        /* Static bodies are never written, so constraints on one wall do not chain. */
        if (!s->fixed_a) {
            A->vx -= A->inv_mass * Px;
            A->vy -= A->inv_mass * Py;
            A->w -= A->inv_inertia * (ln * s->rna + lt * s->rta);
        }
        if (!s->fixed_b) {
            B->vx += B->inv_mass * Px;
            B->vy += B->inv_mass * Py;
            B->w += B->inv_inertia * (ln * s->rnb + lt * s->rtb);
        }
        if (with_totals) {
            ex[q].total_normal += ln;
            ex[q].total_tangent += lt;
        }
    }
}

/*
 * One Gauss-Seidel pass over all points in their fixed order: the normal constraint of each
 * point (soft when biased and overlapping, speculative when apart), then Coulomb friction.
 */
static void solve(nv_world *w, double inv_h, soft dyn, soft fix, int use_bias)
{
    nv_state *st = w->state;
    nv_constraint *cs = w->cons;
    const int nc = w->ncons;
    const double max_push = w->def.max_push_speed;
    for (int q = 0; q < nc; ++q) {
        nv_constraint *s = &cs[q];
        nv_state *A = &st[s->a], *B = &st[s->b];
        const double nx = s->nx, ny = s->ny;
        const double ma = A->inv_mass, mb = B->inv_mass, ia = A->inv_inertia, ib = B->inv_inertia;
        double vax = A->vx, vay = A->vy, wa = A->w, vbx = B->vx, vby = B->vy, wb = B->w;
        const double sep = s->sep0 + nx * (B->dpx - A->dpx) + ny * (B->dpy - A->dpy) +
                           B->dq * s->rnb - A->dq * s->rna;
        double bias = 0.0, mscale = 1.0, iscale = 0.0;
        if (sep > 0.0) {
            bias = sep * inv_h;
        } else if (use_bias) {
            const soft sf = (s->fixed_a | s->fixed_b) ? fix : dyn;
            bias = max2(sf.bias_rate * sep, -max_push);
            mscale = sf.mass_scale;
            iscale = sf.impulse_scale;
        }
        const double vn = (vbx - vax) * nx + (vby - vay) * ny + wb * s->rnb - wa * s->rna;
        double imp = -s->normal_mass * mscale * (vn + bias) - iscale * s->normal_impulse;
        const double ln = max2(s->normal_impulse + imp, 0.0);
        imp = ln - s->normal_impulse;
        s->normal_impulse = ln;
        vax -= ma * imp * nx;
        vay -= ma * imp * ny;
        wa -= ia * imp * s->rna;
        vbx += mb * imp * nx;
        vby += mb * imp * ny;
        wb += ib * imp * s->rnb;

        const double tx = ny, ty = -nx;
        const double vt = (vbx - vax) * tx + (vby - vay) * ty + wb * s->rtb - wa * s->rta;
        const double lim = s->mu * ln;
        const double lt = min2(max2(s->tangent_impulse - s->tangent_mass * vt, -lim), lim);
        const double it = lt - s->tangent_impulse;
        s->tangent_impulse = lt;
        vax -= ma * it * tx;
        vay -= ma * it * ty;
        wa -= ia * it * s->rta;
        vbx += mb * it * tx;
        vby += mb * it * ty;
        wb += ib * it * s->rtb;
        if (!s->fixed_a) {
            A->vx = vax;
            A->vy = vay;
            A->w = wa;
        }
        if (!s->fixed_b) {
            B->vx = vbx;
            B->vy = vby;
            B->w = wb;
        }
    }
}

/* Aim for -e times the approach speed where the bodies met faster than the threshold. */
static void restitution(nv_world *w)
{
    nv_state *st = w->state;
    const double threshold = w->def.restitution_threshold;
    for (int q = 0; q < w->ncons; ++q) {
        nv_constraint *s = &w->cons[q];
        nv_extra *x = &w->extra[q];
        const double e = x->restitution;
        if (e == 0.0 || x->approach > -threshold || x->total_normal == 0.0)
            continue;
        nv_state *A = &st[s->a], *B = &st[s->b];
        const double nx = s->nx, ny = s->ny;
        const double vn = (B->vx - A->vx) * nx + (B->vy - A->vy) * ny + B->w * s->rnb - A->w * s->rna;
        double imp = -s->normal_mass * (vn + e * x->approach);
        const double ln = max2(s->normal_impulse + imp, 0.0);
        imp = ln - s->normal_impulse;
        s->normal_impulse = ln;
        x->total_normal += imp;
        if (!s->fixed_a) {
            A->vx -= A->inv_mass * imp * nx;
            A->vy -= A->inv_mass * imp * ny;
            A->w -= A->inv_inertia * imp * s->rna;
        }
        if (!s->fixed_b) {
            B->vx += B->inv_mass * imp * nx;
            B->vy += B->inv_mass * imp * ny;
            B->w += B->inv_inertia * imp * s->rnb;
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
    nv_state *st = w->state;
    const int nb = w->n;
    if (prepare(w) != SF_OK)
        return SF_ERR_NOMEM;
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
    for (int q = 0; q < w->ncons; ++q) {
        w->extra[q].total_normal += w->cons[q].normal_impulse;
        w->extra[q].total_tangent += w->cons[q].tangent_impulse;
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
            const nv_constraint *s = &w->cons[ct->first + k];
            const nv_extra *x = &w->extra[ct->first + k];
            p->normal_impulse = s->normal_impulse;
            p->tangent_impulse = s->tangent_impulse;
            p->total_normal = x->total_normal;
            p->total_tangent = x->total_tangent;
            p->sep = p->sep0 + ct->nx * ddx + ct->ny * ddy + B->dq * s->rnb - A->dq * s->rna;
            const double ax = w->px[ct->a] + p->rax - A->dq * p->ray;
            const double ay = w->py[ct->a] + p->ray + A->dq * p->rax;
            const double bx = w->px[ct->b] + p->rbx - B->dq * p->rby;
            const double by = w->py[ct->b] + p->rby + B->dq * p->rbx;
            p->px = 0.5 * (ax + bx);
            p->py = 0.5 * (ay + by);
        }
    }
}
