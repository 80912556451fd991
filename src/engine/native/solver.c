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

/*
 * The AVX2 path: two wides that share no moving body (next_free) are four lanes of one 256-bit
 * vector, lanes 0 and 1 from the first wide and 2 and 3 from the second. Every lane does the
 * operations of the two-lane path in the same order (no fused multiply-add), so the results are
 * the same bit for bit; only the instruction count changes. Chosen at run time from the CPU.
 */
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define NV_AVX2 1
#include <immintrin.h>
#define AVX2_FN static inline __attribute__((target("avx2"), always_inline))
typedef __m256d v4;
AVX2_FN v4 ld4(const double *p, const double *q)
{
    return _mm256_insertf128_pd(_mm256_castpd128_pd256(_mm_loadu_pd(p)), _mm_loadu_pd(q), 1);
}
AVX2_FN void put4(double *p, double *q, v4 a)
{
    _mm_storeu_pd(p, _mm256_castpd256_pd128(a));
    _mm_storeu_pd(q, _mm256_extractf128_pd(a, 1));
}
AVX2_FN v4 splat4(double a) { return _mm256_set1_pd(a); }
AVX2_FN v4 add4(v4 a, v4 b) { return _mm256_add_pd(a, b); }
AVX2_FN v4 sub4(v4 a, v4 b) { return _mm256_sub_pd(a, b); }
AVX2_FN v4 mul4(v4 a, v4 b) { return _mm256_mul_pd(a, b); }
AVX2_FN v4 max4(v4 a, v4 b) { return _mm256_max_pd(a, b); }
AVX2_FN v4 min4(v4 a, v4 b) { return _mm256_min_pd(a, b); }
AVX2_FN v4 gt4(v4 a, v4 b) { return _mm256_cmp_pd(a, b, _CMP_GT_OQ); }
AVX2_FN v4 sel4(v4 m, v4 a, v4 b) { return _mm256_or_pd(_mm256_and_pd(m, a), _mm256_andnot_pd(m, b)); }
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

enum {
    NV_COLORS = 64,
    /*
     * Up to this many contacts are coloured and solved as one chunk, in their order; a larger
     * world's contacts are coloured and solved band by band (the broad phase's bands of rows,
     * about NV_BAND_GRAINS grains each), so that the bodies one chunk touches stay in cache
     * while its colours are swept and the threads can sweep chunks at once (see schedule).
     */
    NV_CHUNK = 8192,
    /* A group is split among the threads only when each gets at least this many wides; smaller
     * groups in a row are swept by thread 0 alone, with one barrier after them all. */
    NV_MIN_SPLIT = 24,
    /*
     * The sweeps and the filling of the constraints read contacts and body records in the
     * colouring's order, which the hardware cannot foresee: those NV_AHEAD places on are asked
     * for in advance (a hint to the cache only, so the results are the same).
     */
    NV_AHEAD = 8
};

static int grow_constraints(nv_world *w, int points, int contacts, int chunks)
{
    /* Each colour's two point sets of each chunk may leave one lane empty: room for that too. */
    const int need = points / 2 + chunks * 2 * NV_COLORS + 2;
    nv_solver_buf *b = &w->sb;
    /* The order array holds every contact's place in its chunk's order, then its colour. */
    if (nv_grow_ints(&w->color_order, &b->cap_order, 2 * contacts + 1) != SF_OK ||
        nv_grow_ints(&b->member, &b->cap_member, contacts) != SF_OK ||
        nv_grow_ints(&b->chunk_first, &b->cap_chunk_first, chunks + 1) != SF_OK ||
        nv_grow_ints(&b->chunk_owner, &b->cap_chunk_owner, chunks) != SF_OK ||
        nv_grow_ints(&b->cut, &b->cap_cut, 3 * (w->threads + 1)) != SF_OK ||
        nv_grow_ints(&b->chunk_start, &b->cap_chunk_start, chunks * (NV_COLORS + 1)) != SF_OK ||
        nv_grow_ints(&b->chunk_two, &b->cap_chunk_two, chunks * NV_COLORS) != SF_OK ||
        nv_grow_ints(&b->group_q, &b->cap_group_q, chunks * 2 * NV_COLORS + 1) != SF_OK ||
        nv_grow_ints(&b->seg, &b->cap_seg, 4 * (chunks * 2 * NV_COLORS + 1)) != SF_OK)
        return SF_ERR_NOMEM;
    for (int t = 0; t < w->threads; ++t) {
        if (b->cap_used[t] >= w->n)
            continue;
        uint64_t *u = realloc(b->used[t], sizeof *u * (size_t)w->cap);
        if (!u)
            return SF_ERR_NOMEM;
        b->used[t] = u;
        b->cap_used[t] = w->cap;
    }
    if (need <= w->cap_wide)
        return SF_OK;
    int cap = w->cap_wide ? w->cap_wide : 512;
    while (cap < need)
        cap *= 2;
    nv_wide *c = realloc(w->wide, sizeof *c * (size_t)cap);
    if (!c)
        return SF_ERR_NOMEM;
    w->wide = c;
    nv_extra *e = realloc(w->extra, 2 * sizeof *e * (size_t)cap);
    if (!e)
        return SF_ERR_NOMEM;
    w->extra = e;
    w->cap_wide = cap;
    return SF_OK;
}

static int chunk_count(const nv_world *w) { return w->sb.nchunks; }

/*
 * Orders the contacts of chunk ch by a greedy colouring in which no two contacts of one colour
 * share a moving body; the last colour takes whatever does not fit in the others (its points are
 * never paired). Kept contacts (frozen) are left out. The chunk's colour starts go to
 * chunk_start (offsets from the chunk's first contact in color_order) and the number of its
 * contacts with two points per colour to chunk_two. `used` is the colouring thread's own.
 */
static void color_chunk(nv_world *w, int ch, uint64_t *used)
{
    const int m0 = w->sb.chunk_first[ch], m1 = w->sb.chunk_first[ch + 1];
    const int *member = w->sb.member;
    int *order = w->color_order + m0, *color = w->color_order + w->ncontacts;
    int *start = w->sb.chunk_start + ch * (NV_COLORS + 1), *two = w->sb.chunk_two + ch * NV_COLORS;
    for (int k = 0; k <= NV_COLORS; ++k)
        start[k] = 0;
    for (int k = 0; k < NV_COLORS; ++k)
        two[k] = 0;
    for (int m = m0; m < m1; ++m)
        used[w->contacts[member[m]].a] = used[w->contacts[member[m]].b] = 0;
    for (int m = m0; m < m1; ++m) {
        const int c = member[m];
        if (w->contacts[c].frozen) {
            color[c] = -1;
            continue;
        }
        const int a = w->contacts[c].a, b = w->contacts[c].b;
        const int sa = nv_still(w, a), sb = nv_still(w, b);
        const uint64_t ua = sa ? 0 : used[a], ub = sb ? 0 : used[b];
        const uint64_t free_bits = ~(ua | ub) & ~(1ull << (NV_COLORS - 1));
        int k = NV_COLORS - 1;
        if (free_bits) {
            k = __builtin_ctzll(free_bits);
            if (!sa)
                used[a] |= 1ull << k;
            if (!sb)
                used[b] |= 1ull << k;
        }
        color[c] = k;
        start[k + 1]++;
        two[k] += w->contacts[c].count == 2;
    }
    for (int k = 0; k < NV_COLORS; ++k)
        start[k + 1] += start[k];
    int fill[NV_COLORS];
    for (int k = 0; k < NV_COLORS; ++k)
        fill[k] = start[k];
    for (int m = m0; m < m1; ++m)
        if (color[member[m]] >= 0)
            order[fill[color[member[m]]]++] = member[m];
}

/* Fills lane `l` of wide `q` from point k of contact ct; held bodies write `sink`. */
static void fill_lane(nv_world *w, nv_contact *ct, int k, int q, int l, int sink)
{
    const nv_state *A = &w->state[ct->a], *B = &w->state[ct->b];
    const nv_point *p = &ct->p[k];
    nv_wide *s = &w->wide[q];
    const double nx = ct->nx, ny = ct->ny, tx = ny, ty = -nx;
    /*
     * A sleeping body is held where it is: nothing is applied to it (its side writes the sink).
     * The contact keeps the spring and the effective mass it had with both bodies free, so the
     * awake body rests at the same overlap as before its neighbour fell asleep: a pile does not
     * shift when part of it sleeps.
     */
    const int fa = w->is_static[ct->a], fb = w->is_static[ct->b];
    const int ha = fa | w->asleep[ct->a], hb = fb | w->asleep[ct->b];
    const int zero = w->n + 1;
    s->ra[l] = ha ? zero : ct->a;
    s->rb[l] = hb ? zero : ct->b;
    s->wa[l] = ha ? sink : ct->a;
    s->wb[l] = hb ? sink : ct->b;
    s->wall[l] = (uint8_t)(fa || fb);
    s->nx[l] = nx;
    s->ny[l] = ny;
    s->mu[l] = ct->friction;
    const double rna = p->rax * ny - p->ray * nx, rnb = p->rbx * ny - p->rby * nx;
    const double rta = p->rax * ty - p->ray * tx, rtb = p->rbx * ty - p->rby * tx;
    s->rna[l] = rna;
    s->rnb[l] = rnb;
    s->rta[l] = rta;
    s->rtb[l] = rtb;
    s->sep0[l] = p->sep;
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
static void empty_lane(nv_world *w, int q, int l, int sink)
{
    nv_wide *s = &w->wide[q];
    s->ra[l] = s->rb[l] = w->n + 1;
    s->wa[l] = s->wb[l] = sink;
    s->wall[l] = 0;
    s->nx[l] = 1.0;
    s->ny[l] = 0.0;
    s->mu[l] = s->rna[l] = s->rnb[l] = s->rta[l] = s->rtb[l] = s->sep0[l] = 0.0;
    s->nmass[l] = s->tmass[l] = s->ln[l] = s->lt[l] = 0.0;
    memset(&w->extra[2 * q + l], 0, sizeof w->extra[0]);
}

/*
 * The sink of thread t: thread 0 writes slot n (after the bodies; n + 1 is the zero body that
 * empty lanes read), thread t > 0 slot n + 1 + t. Each thread writes only its own sink, so
 * sweeping constraints on walls in parallel writes no memory twice.
 */
static int sink_of(const nv_world *w, int t) { return t == 0 ? w->n : w->n + 1 + t; }

/* Segment kinds: swept by thread 0 alone, split evenly, or in the threads' own chunks. */
enum { SEG_ONE, SEG_SPLIT, SEG_OWNED };

/* The wides [lo, hi) that thread t sweeps of segment [q0, q1): split at even offsets, so that
 * the side-by-side pairs (next_free) stay with one thread, or at the cuts between the threads'
 * chunks (seg[3]: where the segment's cuts start in sb.cut). */
static void seg_range(const nv_world *w, const int *seg, int t, int *lo, int *hi)
{
    const int q0 = seg[0], q1 = seg[1];
    if (seg[2] == SEG_ONE) {
        *lo = q0;
        *hi = t == 0 ? q1 : q0;
        return;
    }
    if (seg[2] == SEG_OWNED) {
        *lo = w->sb.cut[seg[3] + t];
        *hi = w->sb.cut[seg[3] + t + 1];
        return;
    }
    int u0, u1;
    nv_split((q1 - q0 + 1) / 2, t, w->threads, &u0, &u1);
    *lo = q0 + 2 * u0;
    *hi = q0 + 2 * u1 < q1 ? q0 + 2 * u1 : q1;
}

static inline int group_split(const nv_world *w, int k, int q0, int q1)
{
    return w->threads > 1 && w->sb.phases == 0 && k < NV_COLORS - 1 &&
           q1 - q0 >= NV_MIN_SPLIT * w->threads;
}

/* Lanes of chunk ch: within each colour the first points of its contacts, then the second
 * points, are paired lane by lane; the overflow colour is not paired. */
static void fill_chunk(nv_world *w, int ch)
{
    const int *order = w->color_order + w->sb.chunk_first[ch];
    const int *start = w->sb.chunk_start + ch * (NV_COLORS + 1);
    for (int k = 0; k < NV_COLORS; ++k) {
        const int pairable = k < NV_COLORS - 1;
        for (int pt = 0; pt < 2; ++pt) {
            const int g = (ch * NV_COLORS + k) * 2 + pt;
            const int q0 = w->sb.group_q[g], q1 = w->sb.group_q[g + 1];
            int q = q0, lane = 0;
            /* the thread that sweeps wide q, whose sink its held sides write */
            const int seg[4] = {q0, q1, group_split(w, k, q0, q1), 0};
            int t = w->sb.chunk_owner[ch], lo, hi;
            seg_range(w, seg, 0, &lo, &hi);
            int sink = sink_of(w, t);
            for (int o = start[k]; o < start[k + 1]; ++o) {
                nv_contact *ct = &w->contacts[order[o]];
                if (o + NV_AHEAD < start[k + 1]) /* read in colour order: ask ahead */
                    for (int b = 0; b < (int)sizeof *ct; b += 64)
                        __builtin_prefetch((const char *)&w->contacts[order[o + NV_AHEAD]] + b);
                if (ct->count <= pt)
                    continue;
                while (q >= hi && t + 1 < w->threads) {
                    seg_range(w, seg, ++t, &lo, &hi);
                    sink = sink_of(w, t);
                }
                fill_lane(w, ct, pt, q, lane, sink);
                if (lane == 1 || !pairable) {
                    if (lane == 0)
                        empty_lane(w, q, 1, sink);
                    q++;
                    lane = 0;
                } else {
                    lane = 1;
                }
            }
            if (lane == 1) {
                empty_lane(w, q, 1, sink);
                q++;
            }
            /* The wides of one colour and point share no moving body: pair them up. */
            for (int r = q0; r < q; ++r)
                w->wide[r].next_free = 0;
            if (pairable)
                for (int r = q0; r + 1 < q; r += 2)
                    w->wide[r].next_free = 1;
        }
    }
}

/* The chunks [lo, hi) that thread t colours and fills: runs of whole chunks holding about as many
 * contacts each (chunks differ in size: bands, the leftover chunk). */
static void chunk_range(const nv_world *w, int t, int *lo, int *hi)
{
    const int *first = w->sb.chunk_first, nch = chunk_count(w);
    const long long total = first[nch];
    int r[2];
    for (int k = 0; k < 2; ++k) {
        const long long want = total * (t + k) / w->threads;
        int ch = 0;
        while (ch < nch && first[ch] < want)
            ++ch;
        r[k] = t + k == w->threads ? nch : ch;
    }
    *lo = r[0];
    *hi = r[1];
}

static void color_job(void *arg, int t)
{
    nv_world *w = arg;
    int lo, hi;
    chunk_range(w, t, &lo, &hi);
    for (int ch = lo; ch < hi; ++ch)
        color_chunk(w, ch, w->sb.used[t]);
}

static void fill_job(void *arg, int t)
{
    nv_world *w = arg;
    int lo, hi;
    chunk_range(w, t, &lo, &hi);
    for (int ch = lo; ch < hi; ++ch)
        fill_chunk(w, ch);
}

/* Appends segment [q0, q1) of `kind` (cuts from sb.cut + cut); a SEG_ONE after a SEG_ONE
 * extends it. */
static void add_segment(nv_solver_buf *b, int q0, int q1, int kind, int cut)
{
    if (q1 == q0)
        return;
    int *last = b->nseg > 0 ? b->seg + 4 * (b->nseg - 1) : NULL;
    if (kind == SEG_ONE && last && last[2] == SEG_ONE) {
        last[1] = q1;
        return;
    }
    int *sg = b->seg + 4 * b->nseg++;
    sg[0] = q0;
    sg[1] = q1;
    sg[2] = kind;
    sg[3] = cut;
}

/*
 * The chunks [ch0, ch1) of one phase (their contacts share no moving body from one chunk to
 * another) as one segment in which each thread sweeps a run of whole chunks, the runs cut where
 * the wides before them come closest to an equal share; the owners go to chunk_owner.
 */
static void owned_segment(nv_world *w, int ch0, int ch1, int cut)
{
    nv_solver_buf *b = &w->sb;
    const int T = w->threads;
    const int *gq = b->group_q; /* chunk ch starts at wide gq[ch * 2 * NV_COLORS] */
#define CQ(ch) ((long long)gq[(ch) * 2 * NV_COLORS])
    const int q0 = (int)CQ(ch0), q1 = (int)CQ(ch1);
    int ch = ch0;
    b->cut[cut] = q0;
    for (int t = 0; t < T; ++t) {
        const long long want = q0 + (long long)(q1 - q0) * (t + 1) / T;
        int end = ch;
        if (t == T - 1)
            end = ch1;
        while (end < ch1 && llabs(CQ(end + 1) - want) < llabs(CQ(end) - want))
            ++end;
        for (; ch < end; ++ch)
            b->chunk_owner[ch] = t;
        b->cut[cut + t + 1] = (int)CQ(ch);
    }
#undef CQ
    b->cut[cut + T] = q1;
    add_segment(b, q0, q1, SEG_OWNED, cut);
}

/*
 * Where each group's wides go (group_q), and the segments of a sweep. With one chunk, a group
 * large enough is split among the threads; smaller ones in a row, and everything with one
 * thread, are swept by thread 0 in one segment. With bands, the sweep is the chunks of the even
 * bands, then of the odd bands, then the leftover chunk; the chunks of one parity share no moving
 * body, so each thread sweeps its own run of them without waiting (one barrier per parity).
 */
static void schedule(nv_world *w)
{
    nv_solver_buf *b = &w->sb;
    const int chunks = chunk_count(w);
    int q = 0, g = 0;
    b->nseg = 0;
    for (int ch = 0; ch < chunks; ++ch)
        b->chunk_owner[ch] = 0;
    for (int ch = 0; ch < chunks; ++ch) {
        const int *start = b->chunk_start + ch * (NV_COLORS + 1), *two = b->chunk_two + ch * NV_COLORS;
        for (int k = 0; k < NV_COLORS; ++k) {
            for (int pt = 0; pt < 2; ++pt, ++g) {
                const int points = pt ? two[k] : start[k + 1] - start[k];
                const int q0 = q;
                b->group_q[g] = q0;
                q += k < NV_COLORS - 1 ? (points + 1) / 2 : points;
                if (!b->phases)
                    add_segment(b, q0, q, group_split(w, k, q0, q) ? SEG_SPLIT : SEG_ONE, 0);
            }
        }
    }
    b->group_q[g] = q;
    w->nwide = q;
    if (b->phases) {
        const int bands = chunks - 1, even = (bands + 1) / 2, T = w->threads;
        if (T == 1) {
            add_segment(b, 0, q, SEG_ONE, 0);
        } else {
            owned_segment(w, 0, even, 0);
            owned_segment(w, even, bands, T + 1);
            add_segment(b, b->group_q[bands * 2 * NV_COLORS], q, SEG_ONE, 0);
        }
    }
}

/*
 * The chunk of contact ct with bands: the band of its moving bodies, or of the lower of two
 * neighbouring bands, the even bands' chunks first (band k is chunk k / 2), then the odd ones'
 * (even + k / 2); contacts whose bodies are bands further apart (a fast grain's) go to the last,
 * leftover chunk. -1 for a contact that is not solved.
 */
static int chunk_of(const nv_world *w, const nv_contact *ct, int even, int bands)
{
    if (ct->frozen)
        return -1;
    const int *band = w->grid.band;
    int ba = nv_still(w, ct->a) ? -1 : band[ct->a], bb = nv_still(w, ct->b) ? -1 : band[ct->b];
    ba = ba < 0 ? bb : ba;
    bb = bb < 0 ? ba : bb;
    const int lo = ba < bb ? ba : bb, hi = ba < bb ? bb : ba;
    if (hi - lo > 1)
        return bands;
    return lo % 2 == 0 ? lo / 2 : even + lo / 2;
}

/*
 * Sorting the contacts into chunks on the world's threads: each thread counts the points and the
 * contacts per chunk of its own range of contacts, then places them, so that each chunk lists
 * its contacts in contact order (a stable counting sort, whatever the number of threads).
 */
typedef struct chunks_job {
    nv_world *w;
    int even, bands;
    int points[SF_MAX_THREADS];
} chunks_job;

static void chunks_count(void *arg, int t)
{
    chunks_job *J = arg;
    nv_world *w = J->w;
    nv_solver_buf *b = &w->sb;
    const int nc = w->ncontacts, nch = b->nchunks;
    int c0, c1, points = 0;
    nv_split(nc, t, w->threads, &c0, &c1);
    int *chunk = w->color_order + nc; /* scratch until the colouring */
    int *count = b->tcount + t * nch;
    for (int ch = 0; ch < nch; ++ch)
        count[ch] = 0;
    for (int c = c0; c < c1; ++c) {
        const nv_contact *ct = &w->contacts[c];
        points += ct->frozen ? 0 : ct->count;
        if (b->phases) {
            chunk[c] = chunk_of(w, ct, J->even, J->bands);
            if (chunk[c] >= 0)
                count[chunk[c]]++;
        }
    }
    J->points[t] = points;
}

static void chunks_place(void *arg, int t)
{
    chunks_job *J = arg;
    nv_world *w = J->w;
    nv_solver_buf *b = &w->sb;
    const int nc = w->ncontacts;
    int c0, c1;
    nv_split(nc, t, w->threads, &c0, &c1);
    int *member = b->member;
    if (!b->phases) {
        for (int c = c0; c < c1; ++c)
            member[c] = c;
        return;
    }
    const int *chunk = w->color_order + nc;
    int *next = b->tcount + t * b->nchunks; /* this thread's place in each chunk */
    for (int c = c0; c < c1; ++c)
        if (chunk[c] >= 0)
            member[next[chunk[c]]++] = c;
}

/* The contacts of each chunk (member, in contact order) and the constraint records' room. */
static int make_chunks(nv_world *w)
{
    nv_solver_buf *b = &w->sb;
    const int nc = w->ncontacts, T = w->threads;
    /* One chunk up to NV_CHUNK contacts (or with nothing awake: no bands this step). */
    b->phases = nc > NV_CHUNK && w->nactive > 0 && w->grid.nbands > 1;
    const int bands = b->phases ? w->grid.nbands : 0;
    b->nchunks = b->phases ? bands + 1 : 1;
    const int nch = b->nchunks;
    if (grow_constraints(w, 0, nc, nch) != SF_OK ||
        nv_grow_ints(&b->tcount, &b->cap_tcount, T * nch) != SF_OK)
        return SF_ERR_NOMEM;
    chunks_job J = {.w = w, .even = (bands + 1) / 2, .bands = bands};
    nv_run(w, chunks_count, &J);
    int points = 0;
    for (int t = 0; t < T; ++t)
        points += J.points[t];
    /* Where each chunk starts, and where each thread's contacts of it go. */
    int *first = b->chunk_first, at = 0;
    for (int ch = 0; ch < nch; ++ch) {
        first[ch] = at;
        for (int t = 0; t < T; ++t) {
            const int k = b->tcount[t * nch + ch];
            b->tcount[t * nch + ch] = b->phases ? at : 0;
            at += k;
        }
    }
    first[nch] = b->phases ? at : nc;
    if (grow_constraints(w, points, nc, nch) != SF_OK)
        return SF_ERR_NOMEM;
    nv_run(w, chunks_place, &J);
    return SF_OK;
}

/* Constraints from the manifolds, coloured and filled chunk by chunk on the world's threads. */
static int prepare(nv_world *w)
{
    if (nv_grow_bodies(w, w->n + 1 + w->threads) != SF_OK || make_chunks(w) != SF_OK)
        return SF_ERR_NOMEM;
    memset(&w->state[w->n], 0, (size_t)(1 + w->threads) * sizeof w->state[0]);
    nv_run(w, color_job, w);
    nv_tick(w, NV_PH_COLOR);
    schedule(w);
    nv_tick(w, NV_PH_SCHEDULE);
    nv_run(w, fill_job, w);
    nv_tick(w, NV_PH_FILL);
    return SF_OK;
}

/* Velocities and inverse masses of one side (a or b) of a wide constraint, lanes 0 and 1. */
typedef struct side {
    v2 vx, vy, w, im, ii;
} side;

static inline void gather1(const nv_state *p, const nv_state *q, side *a)
{
    a->vx = mk(p->vx, q->vx);
    a->vy = mk(p->vy, q->vy);
    a->w = mk(p->w, q->w);
    a->im = mk(p->inv_mass, q->inv_mass);
    a->ii = mk(p->inv_inertia, q->inv_inertia);
}

static inline void gather(const nv_state *st, const nv_wide *s, side *a, side *b)
{
    gather1(st + s->ra[0], st + s->ra[1], a);
    gather1(st + s->rb[0], st + s->rb[1], b);
}

static inline void scatter1(nv_state *p, nv_state *q, const side *a)
{
    p->vx = lo(a->vx), p->vy = lo(a->vy), p->w = lo(a->w);
    q->vx = hi(a->vx), q->vy = hi(a->vy), q->w = hi(a->w);
}

static inline void scatter(nv_state *st, const nv_wide *s, const side *a, const side *b)
{
    scatter1(st + s->wa[0], st + s->wa[1], a);
    scatter1(st + s->wb[0], st + s->wb[1], b);
}

/* The lanes where one body is static, as a mask. */
static inline v2 wall_mask(const nv_wide *s)
{
#if defined(__SSE2__)
    return _mm_castsi128_pd(_mm_set_epi64x(-(long long)s->wall[1], -(long long)s->wall[0]));
#else
    return mk(s->wall[0], s->wall[1]);
#endif
}

/* Applies impulse (Px, Py) with angular parts (la, lb) to the two sides. */
static inline void apply(side *a, side *b, v2 Px, v2 Py, v2 la, v2 lb)
{
    const v2 ma = a->im, mb = b->im;
    a->vx = sub(a->vx, mul(ma, Px));
    a->vy = sub(a->vy, mul(ma, Py));
    a->w = sub(a->w, mul(a->ii, la));
    b->vx = add(b->vx, mul(mb, Px));
    b->vy = add(b->vy, mul(mb, Py));
    b->w = add(b->w, mul(b->ii, lb));
}

/* Applies impulse magnitude imp along (dx, dy) with lever arms ra, rb, in the order of a point
 * update: (m imp) d. */
static inline void apply_along(side *a, side *b, v2 imp, v2 dx, v2 dy, v2 ra, v2 rb)
{
    const v2 ia = mul(a->im, imp), ib = mul(b->im, imp);
    const v2 ja = mul(a->ii, imp), jb = mul(b->ii, imp);
    a->vx = sub(a->vx, mul(ia, dx));
    a->vy = sub(a->vy, mul(ia, dy));
    a->w = sub(a->w, mul(ja, ra));
    b->vx = add(b->vx, mul(ib, dx));
    b->vy = add(b->vy, mul(ib, dy));
    b->w = add(b->w, mul(jb, rb));
}

static inline void warm_one(nv_wide *s, side *a, side *b)
{
    const v2 ln = ld(s->ln), lt = ld(s->lt), nx = ld(s->nx), ny = ld(s->ny);
    const v2 Px = add(mul(ln, nx), mul(lt, ny)), Py = sub(mul(ln, ny), mul(lt, nx));
    apply(a, b, Px, Py, add(mul(ln, ld(s->rna)), mul(lt, ld(s->rta))),
          add(mul(ln, ld(s->rnb)), mul(lt, ld(s->rtb))));
}

/* The body records of the wide NV_AHEAD places on (and its neighbour), asked for in advance. */
static inline void prefetch_bodies(const nv_world *w, int q, int q1)
{
    if (q + NV_AHEAD + 1 >= q1)
        return;
    const nv_wide *s = &w->wide[q + NV_AHEAD];
    for (int r = 0; r < 2; ++r, ++s)
        for (int l = 0; l < 2; ++l) {
            __builtin_prefetch(w->state + s->ra[l], 1);
            __builtin_prefetch(w->state + s->rb[l], 1);
        }
}

/*
 * Applies the impulses carried over from the previous substep (or step). Those impulses are the
 * whole impulse the previous substep delivered, so they are also summed here into the step's
 * totals (with_totals), the last substep's being added after the loop.
 *
 * Two wide constraints that share no moving body (next_free) are loaded, solved and stored side
 * by side, so that their dependency chains overlap; the result is that of one after the other.
 */
#ifdef NV_AVX2
__attribute__((target("avx2"))) static void warm_pair4(nv_state *st, nv_wide *s, nv_wide *t);
#endif

static void warm_start(nv_world *w, int q0, int q1, int with_totals)
{
#ifdef NV_AVX2
    const int four = w->lanes == 4;
#endif
    nv_state *st = w->state;
    for (int q = q0; q < q1; ++q) {
        nv_wide *s = &w->wide[q];
        side a0, b0;
        prefetch_bodies(w, q, q1);
#ifdef NV_AVX2
        if (s->next_free && four) {
            warm_pair4(st, s, s + 1);
        } else
#endif
        if (s->next_free) {
            nv_wide *t = s + 1;
            side a1, b1;
            gather(st, s, &a0, &b0);
            gather(st, t, &a1, &b1);
            warm_one(s, &a0, &b0);
            warm_one(t, &a1, &b1);
            scatter(st, s, &a0, &b0);
            scatter(st, t, &a1, &b1);
        } else {
            gather(st, s, &a0, &b0);
            warm_one(s, &a0, &b0);
            scatter(st, s, &a0, &b0);
        }
        const int last = q + s->next_free;
        if (with_totals) {
            for (int r = q; r <= last; ++r) {
                nv_extra *x = &w->extra[2 * r];
                x[0].total_normal += w->wide[r].ln[0];
                x[0].total_tangent += w->wide[r].lt[0];
                x[1].total_normal += w->wide[r].ln[1];
                x[1].total_tangent += w->wide[r].lt[1];
            }
        }
        q = last;
    }
}

typedef struct solve_params {
    v2 ih, neg_push;
    v2 br_d, ms_d, is_d, br_f, ms_f, is_f;
    int use_bias;
} solve_params;

/* The normal constraint of both lanes (soft when biased and overlapping, speculative when
 * apart), then Coulomb friction. */
static inline void solve_one(const nv_state *st, nv_wide *s, side *a, side *b,
                             const solve_params *P)
{
    const v2 zero = splat(0.0), one = splat(1.0);
    const v2 nx = ld(s->nx), ny = ld(s->ny), rna = ld(s->rna), rnb = ld(s->rnb);
    const nv_state *A0 = st + s->ra[0], *A1 = st + s->ra[1], *B0 = st + s->rb[0], *B1 = st + s->rb[1];
    const v2 ddx = sub(mk(B0->dpx, B1->dpx), mk(A0->dpx, A1->dpx));
    const v2 ddy = sub(mk(B0->dpy, B1->dpy), mk(A0->dpy, A1->dpy));
    const v2 dqa = mk(A0->dq, A1->dq), dqb = mk(B0->dq, B1->dq);
    const v2 sep = sub(add(add(add(ld(s->sep0), mul(nx, ddx)), mul(ny, ddy)), mul(dqb, rnb)),
                       mul(dqa, rna));
    const v2 apart = gt(sep, zero);
    v2 bias, mscale, iscale;
    if (P->use_bias) {
        const v2 wall = wall_mask(s);
        const v2 push = vmax(mul(sel(wall, P->br_f, P->br_d), sep), P->neg_push);
        bias = sel(apart, mul(sep, P->ih), push);
        mscale = sel(apart, one, sel(wall, P->ms_f, P->ms_d));
        iscale = sel(apart, zero, sel(wall, P->is_f, P->is_d));
    } else {
        bias = sel(apart, mul(sep, P->ih), zero);
        mscale = one;
        iscale = zero;
    }
    const v2 vn = sub(add(add(mul(sub(b->vx, a->vx), nx), mul(sub(b->vy, a->vy), ny)),
                          mul(b->w, rnb)),
                      mul(a->w, rna));
    const v2 ln0 = ld(s->ln);
    v2 imp = sub(mul(sub(zero, mul(ld(s->nmass), mscale)), add(vn, bias)), mul(iscale, ln0));
    const v2 ln = vmax(add(ln0, imp), zero);
    imp = sub(ln, ln0);
    put(s->ln, ln);
    apply_along(a, b, imp, nx, ny, rna, rnb);

    const v2 tx = ny, ty = sub(zero, nx), rta = ld(s->rta), rtb = ld(s->rtb);
    const v2 vt = sub(add(add(mul(sub(b->vx, a->vx), tx), mul(sub(b->vy, a->vy), ty)),
                          mul(b->w, rtb)),
                      mul(a->w, rta));
    const v2 lim = mul(ld(s->mu), ln), lt0 = ld(s->lt);
    const v2 lt = vmin(vmax(sub(lt0, mul(ld(s->tmass), vt)), sub(zero, lim)), lim);
    const v2 it = sub(lt, lt0);
    put(s->lt, lt);
    apply_along(a, b, it, tx, ty, rta, rtb);
}

static solve_params make_params(const nv_world *w, double inv_h, soft dyn, soft fix, int use_bias)
{
    return (solve_params){splat(inv_h), splat(-w->def.max_push_speed),
                          splat(dyn.bias_rate), splat(dyn.mass_scale), splat(dyn.impulse_scale),
                          splat(fix.bias_rate), splat(fix.mass_scale), splat(fix.impulse_scale),
                          use_bias};
}

#ifdef NV_AVX2
/*
 * Four bodies' records (nv_state: vx, vy, w, inv_mass, then inv_inertia, dpx, dpy, dq) are read
 * as rows of four and transposed, so that one vector holds one field of the four lanes.
 */
AVX2_FN void transpose4(v4 r0, v4 r1, v4 r2, v4 r3, v4 *c0, v4 *c1, v4 *c2, v4 *c3)
{
    const v4 t0 = _mm256_unpacklo_pd(r0, r1), t1 = _mm256_unpackhi_pd(r0, r1);
    const v4 t2 = _mm256_unpacklo_pd(r2, r3), t3 = _mm256_unpackhi_pd(r2, r3);
    *c0 = _mm256_permute2f128_pd(t0, t2, 0x20);
    *c1 = _mm256_permute2f128_pd(t1, t3, 0x20);
    *c2 = _mm256_permute2f128_pd(t0, t2, 0x31);
    *c3 = _mm256_permute2f128_pd(t1, t3, 0x31);
}

/* The records of four bodies, slots p[0..1] and q[0..1] of st. */
typedef struct rec4 {
    nv_state *r[4];
} rec4;

AVX2_FN rec4 recs4(nv_state *st, const int *p, const int *q)
{
    return (rec4){{st + p[0], st + p[1], st + q[0], st + q[1]}};
}

/* vx, vy, w (and inv_mass, kept for the store) of the four bodies. */
AVX2_FN void load_vel4(const rec4 *R, v4 *vx, v4 *vy, v4 *w, v4 *im)
{
    transpose4(_mm256_loadu_pd(&R->r[0]->vx), _mm256_loadu_pd(&R->r[1]->vx),
               _mm256_loadu_pd(&R->r[2]->vx), _mm256_loadu_pd(&R->r[3]->vx), vx, vy, w, im);
}

/* inv_inertia, dpx, dpy, dq of the four bodies. */
AVX2_FN void load_disp4(const rec4 *R, v4 *ii, v4 *dx, v4 *dy, v4 *dq)
{
    transpose4(_mm256_loadu_pd(&R->r[0]->inv_inertia), _mm256_loadu_pd(&R->r[1]->inv_inertia),
               _mm256_loadu_pd(&R->r[2]->inv_inertia), _mm256_loadu_pd(&R->r[3]->inv_inertia), ii,
               dx, dy, dq);
}

/* inv_inertia alone of the four bodies. */
AVX2_FN v4 load_ii4(const rec4 *R)
{
    return _mm256_set_pd(R->r[3]->inv_inertia, R->r[2]->inv_inertia, R->r[1]->inv_inertia,
                         R->r[0]->inv_inertia);
}

/* Writes vx, vy, w and inv_mass (unchanged: as read) of the four bodies, in lane order. */
AVX2_FN void store_vel4(const rec4 *R, v4 vx, v4 vy, v4 w, v4 im)
{
    const v4 t0 = _mm256_permute2f128_pd(vx, w, 0x20), t2 = _mm256_permute2f128_pd(vx, w, 0x31);
    const v4 t1 = _mm256_permute2f128_pd(vy, im, 0x20), t3 = _mm256_permute2f128_pd(vy, im, 0x31);
    _mm256_storeu_pd(&R->r[0]->vx, _mm256_unpacklo_pd(t0, t1));
    _mm256_storeu_pd(&R->r[1]->vx, _mm256_unpackhi_pd(t0, t1));
    _mm256_storeu_pd(&R->r[2]->vx, _mm256_unpacklo_pd(t2, t3));
    _mm256_storeu_pd(&R->r[3]->vx, _mm256_unpackhi_pd(t2, t3));
}

/* Velocities and inverse masses of one side of two wides, four lanes. */
typedef struct side4 {
    v4 vx, vy, w, im, ii;
} side4;

/*
 * The writes of scatter(s) and scatter(t). Two lanes write one record only when both write a
 * sink, which nothing reads; a record written is one read (or the sink), so the inverse mass
 * stored back is its own.
 */
AVX2_FN void scatter4(nv_state *st, const nv_wide *s, const nv_wide *t, const side4 *a,
                      const side4 *b)
{
    const rec4 WA = recs4(st, s->wa, t->wa), WB = recs4(st, s->wb, t->wb);
    store_vel4(&WA, a->vx, a->vy, a->w, a->im);
    store_vel4(&WB, b->vx, b->vy, b->w, b->im);
}

#define LD4(f) ld4(s->f, t->f)

AVX2_FN void apply_along4(side4 *a, side4 *b, v4 imp, v4 dx, v4 dy, v4 ra, v4 rb)
{
    const v4 ia = mul4(a->im, imp), ib = mul4(b->im, imp);
    const v4 ja = mul4(a->ii, imp), jb = mul4(b->ii, imp);
    a->vx = sub4(a->vx, mul4(ia, dx));
    a->vy = sub4(a->vy, mul4(ia, dy));
    a->w = sub4(a->w, mul4(ja, ra));
    b->vx = add4(b->vx, mul4(ib, dx));
    b->vy = add4(b->vy, mul4(ib, dy));
    b->w = add4(b->w, mul4(jb, rb));
}

/* warm_one of s and t (apply of the two-lane path, term by term). */
__attribute__((target("avx2"))) static void warm_pair4(nv_state *st, nv_wide *s, nv_wide *t)
{
    side4 a, b;
    const rec4 RA = recs4(st, s->ra, t->ra), RB = recs4(st, s->rb, t->rb);
    load_vel4(&RA, &a.vx, &a.vy, &a.w, &a.im);
    load_vel4(&RB, &b.vx, &b.vy, &b.w, &b.im);
    const v4 ln = LD4(ln), lt = LD4(lt), nx = LD4(nx), ny = LD4(ny);
    const v4 Px = add4(mul4(ln, nx), mul4(lt, ny)), Py = sub4(mul4(ln, ny), mul4(lt, nx));
    const v4 la = add4(mul4(ln, LD4(rna)), mul4(lt, LD4(rta)));
    const v4 lb = add4(mul4(ln, LD4(rnb)), mul4(lt, LD4(rtb)));
    const v4 ma = a.im, mb = b.im;
    a.vx = sub4(a.vx, mul4(ma, Px));
    a.vy = sub4(a.vy, mul4(ma, Py));
    a.w = sub4(a.w, mul4(load_ii4(&RA), la));
    b.vx = add4(b.vx, mul4(mb, Px));
    b.vy = add4(b.vy, mul4(mb, Py));
    b.w = add4(b.w, mul4(load_ii4(&RB), lb));
    scatter4(st, s, t, &a, &b);
}

typedef struct solve_params4 {
    v4 ih, neg_push;
    v4 br_d, ms_d, is_d, br_f, ms_f, is_f;
    int use_bias;
} solve_params4;

/* The lanes of s and t where one body is static, as a mask. */
AVX2_FN v4 wall_mask4(const nv_wide *s, const nv_wide *t)
{
    return _mm256_castsi256_pd(_mm256_set_epi64x(-(long long)t->wall[1], -(long long)t->wall[0],
                                                 -(long long)s->wall[1], -(long long)s->wall[0]));
}

/* solve_one of s and t. */
__attribute__((target("avx2"))) static void solve_pair4(nv_state *st, nv_wide *s, nv_wide *t,
                                                       const solve_params4 *P)
{
    side4 a, b;
    const rec4 RA = recs4(st, s->ra, t->ra), RB = recs4(st, s->rb, t->rb);
    load_vel4(&RA, &a.vx, &a.vy, &a.w, &a.im);
    load_vel4(&RB, &b.vx, &b.vy, &b.w, &b.im);
    const v4 zero = splat4(0.0), one = splat4(1.0);
    const v4 nx = LD4(nx), ny = LD4(ny), rna = LD4(rna), rnb = LD4(rnb);
    v4 dxa, dya, dqa, dxb, dyb, dqb;
    load_disp4(&RA, &a.ii, &dxa, &dya, &dqa);
    load_disp4(&RB, &b.ii, &dxb, &dyb, &dqb);
    const v4 ddx = sub4(dxb, dxa), ddy = sub4(dyb, dya);
    const v4 sep = sub4(add4(add4(add4(LD4(sep0), mul4(nx, ddx)), mul4(ny, ddy)), mul4(dqb, rnb)),
                        mul4(dqa, rna));
    const v4 apart = gt4(sep, zero);
    v4 bias, mscale, iscale;
    if (P->use_bias) {
        const v4 wall = wall_mask4(s, t);
        const v4 push = max4(mul4(sel4(wall, P->br_f, P->br_d), sep), P->neg_push);
        bias = sel4(apart, mul4(sep, P->ih), push);
        mscale = sel4(apart, one, sel4(wall, P->ms_f, P->ms_d));
        iscale = sel4(apart, zero, sel4(wall, P->is_f, P->is_d));
    } else {
        bias = sel4(apart, mul4(sep, P->ih), zero);
        mscale = one;
        iscale = zero;
    }
    const v4 vn = sub4(add4(add4(mul4(sub4(b.vx, a.vx), nx), mul4(sub4(b.vy, a.vy), ny)),
                            mul4(b.w, rnb)),
                       mul4(a.w, rna));
    const v4 ln0 = LD4(ln);
    v4 imp = sub4(mul4(sub4(zero, mul4(LD4(nmass), mscale)), add4(vn, bias)), mul4(iscale, ln0));
    const v4 ln = max4(add4(ln0, imp), zero);
    imp = sub4(ln, ln0);
    put4(s->ln, t->ln, ln);
    apply_along4(&a, &b, imp, nx, ny, rna, rnb);

    const v4 tx = ny, ty = sub4(zero, nx), rta = LD4(rta), rtb = LD4(rtb);
    const v4 vt = sub4(add4(add4(mul4(sub4(b.vx, a.vx), tx), mul4(sub4(b.vy, a.vy), ty)),
                            mul4(b.w, rtb)),
                       mul4(a.w, rta));
    const v4 lim = mul4(LD4(mu), ln), lt0 = LD4(lt);
    const v4 lt = min4(max4(sub4(lt0, mul4(LD4(tmass), vt)), sub4(zero, lim)), lim);
    const v4 it = sub4(lt, lt0);
    put4(s->lt, t->lt, lt);
    apply_along4(&a, &b, it, tx, ty, rta, rtb);
    scatter4(st, s, t, &a, &b);
}

/* solve() on the constraints q0..q1-1 with the side-by-side pairs on four lanes. */
__attribute__((target("avx2"))) static void solve4(nv_world *w, int q0, int q1,
                                                  const solve_params *P)
{
#define WIDEN(x) _mm256_set_m128d(P->x, P->x)
    const solve_params4 P4 = {WIDEN(ih),   WIDEN(neg_push), WIDEN(br_d), WIDEN(ms_d),
                              WIDEN(is_d), WIDEN(br_f),     WIDEN(ms_f), WIDEN(is_f),
                              P->use_bias};
#undef WIDEN
    nv_state *st = w->state;
    for (int q = q0; q < q1; ++q) {
        nv_wide *s = &w->wide[q];
        prefetch_bodies(w, q, q1);
        if (s->next_free) {
            solve_pair4(st, s, s + 1, &P4);
            ++q;
        } else {
            side a0, b0;
            gather(st, s, &a0, &b0);
            solve_one(st, s, &a0, &b0, P);
            scatter(st, s, &a0, &b0);
        }
    }
}
#endif

static int lanes_forced;

int nv_solver_lanes(int force)
{
    if (force == 2 || force == 0)
        lanes_forced = force;
#ifdef NV_AVX2
    if (force == 4 && __builtin_cpu_supports("avx2"))
        lanes_forced = 4;
    if (lanes_forced)
        return lanes_forced;
    return __builtin_cpu_supports("avx2") ? 4 : 2;
#else
    return 2;
#endif
}

/* One Gauss-Seidel pass over the constraints q0..q1-1 in their fixed order (pairs as in
 * warm_start). */
static void solve(nv_world *w, int q0, int q1, const solve_params *P)
{
#ifdef NV_AVX2
    if (w->lanes == 4) {
        solve4(w, q0, q1, P);
        return;
    }
#endif
    nv_state *st = w->state;
    for (int q = q0; q < q1; ++q) {
        nv_wide *s = &w->wide[q];
        side a0, b0;
        prefetch_bodies(w, q, q1);
        if (s->next_free) {
            nv_wide *t = s + 1;
            side a1, b1;
            gather(st, s, &a0, &b0);
            gather(st, t, &a1, &b1);
            solve_one(st, s, &a0, &b0, P);
            solve_one(st, t, &a1, &b1, P);
            scatter(st, s, &a0, &b0);
            scatter(st, t, &a1, &b1);
            ++q;
        } else {
            gather(st, s, &a0, &b0);
            solve_one(st, s, &a0, &b0, P);
            scatter(st, s, &a0, &b0);
        }
    }
}

/* Aim for -e times the approach speed where the bodies met faster than the threshold. */
static void restitution(nv_world *w, int q0, int q1)
{
    const double threshold = w->def.restitution_threshold;
    for (int q = q0; q < q1; ++q) {
        nv_wide *s = &w->wide[q];
        for (int l = 0; l < 2; ++l) {
            nv_extra *x = &w->extra[2 * q + l];
            const double e = x->restitution;
            if (e == 0.0 || x->approach > -threshold || x->total_normal == 0.0)
                continue;
            const nv_state *A = w->state + s->ra[l], *B = w->state + s->rb[l];
            nv_state *WA = w->state + s->wa[l], *WB = w->state + s->wb[l];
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

enum sweep_kind { WARM, WARM_TOTALS, SOLVE, RESTITUTION };

/*
 * One sweep of every constraint by thread t: segment by segment, each followed by a barrier,
 * so that a group starts only when everything before it in the order is done. Within a split
 * segment the wides share no moving body, so the split does not change the result.
 */
static void sweep(nv_world *w, int t, enum sweep_kind kind, const solve_params *P)
{
    const int *seg = w->sb.seg;
    for (int k = 0; k < w->sb.nseg; ++k, seg += 4) {
        int lo, hi;
        seg_range(w, seg, t, &lo, &hi);
        if (kind == SOLVE)
            solve(w, lo, hi, P);
        else if (kind == RESTITUTION)
            restitution(w, lo, hi);
        else
            warm_start(w, lo, hi, kind == WARM_TOTALS);
        nv_sync(w);
    }
}

typedef struct substep_job {
    nv_world *w;
    double h;
    solve_params biased, relax;
} substep_job;

/* The substeps on thread t: bodies split evenly by index, constraints by segment. */
static void substeps(void *arg, int t)
{
    const substep_job *J = arg;
    nv_world *w = J->w;
    const double h = J->h, gx = w->def.gravity.x, gy = w->def.gravity.y;
    nv_state *st = w->state;
    /* Only the awake dynamic bodies move; the others keep zero displacement. */
    const int *act = w->active;
    int k0, k1;
    nv_split(w->nactive, t, w->threads, &k0, &k1);
    for (int k = k0; k < k1; ++k)
        st[act[k]].dpx = st[act[k]].dpy = st[act[k]].dq = 0.0;
    for (int s = 0; s < w->def.substeps; ++s) {
        for (int k = k0; k < k1; ++k) {
            const int i = act[k];
            st[i].vx += h * gx;
            st[i].vy += h * gy;
        }
        nv_sync(w);
        sweep(w, t, s > 0 ? WARM_TOTALS : WARM, NULL);
        sweep(w, t, SOLVE, &J->biased);
        for (int k = k0; k < k1; ++k) {
            const int i = act[k];
            const double dx = h * st[i].vx, dy = h * st[i].vy, da = h * st[i].w;
            w->px[i] += dx;
            w->py[i] += dy;
            w->angle[i] += da;
            st[i].dpx += dx;
            st[i].dpy += dy;
            st[i].dq += da;
        }
        nv_sync(w);
        for (int r = 0; r < w->def.relax_iterations; ++r)
            sweep(w, t, SOLVE, &J->relax);
    }
    int q0, q1;
    nv_split(w->nwide, t, w->threads, &q0, &q1);
    for (int q = q0; q < q1; ++q) {
        for (int l = 0; l < 2; ++l) {
            w->extra[2 * q + l].total_normal += w->wide[q].ln[l];
            w->extra[2 * q + l].total_tangent += w->wide[q].lt[l];
        }
    }
    nv_sync(w);
    sweep(w, t, RESTITUTION, NULL);
}

int nv_solve(nv_world *w, double dt)
{
    const int n = w->def.substeps;
    const double h = dt / n, inv_h = 1.0 / h;
    /* A spring faster than a quarter of the substep rate is not resolved by the integrator. */
    const double hz = min2(w->def.contact_hz, 0.25 * inv_h);
    const soft dyn = make_soft(hz, w->def.contact_damping, h);
    /* Against a wall only one body moves, so the same overlap is held by a stiffer spring. */
    const soft fix = make_soft(min2(2.0 * hz, 0.25 * inv_h), w->def.contact_damping, h);
    if (prepare(w) != SF_OK)
        return SF_ERR_NOMEM;
    if (w->lanes == 0)
        w->lanes = nv_solver_lanes(-1);
    substep_job job = {w, h, make_params(w, inv_h, dyn, fix, 1), make_params(w, inv_h, dyn, fix, 0)};
    nv_run(w, substeps, &job);
    nv_tick(w, NV_PH_SUBSTEPS);
    return SF_OK;
}

/* Copies impulses back to the manifolds and moves their points and separations to the step's end. */
static void finish_job(void *arg, int t)
{
    nv_world *w = arg;
    const nv_state *st = w->state;
    int c0, c1;
    nv_split(w->ncontacts, t, w->threads, &c0, &c1);
    for (int c = c0; c < c1; ++c) {
        nv_contact *ct = &w->contacts[c];
        if (ct->frozen)
            continue; /* kept as it was when its bodies stopped */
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
            p->sep = s->sep0[l] + ct->nx * ddx + ct->ny * ddy + B->dq * s->rnb[l] - A->dq * s->rna[l];
            const double ax = w->px[ct->a] + p->rax - A->dq * p->ray;
            const double ay = w->py[ct->a] + p->ray + A->dq * p->rax;
            const double bx = w->px[ct->b] + p->rbx - B->dq * p->rby;
            const double by = w->py[ct->b] + p->rby + B->dq * p->rbx;
            p->px = 0.5 * (ax + bx);
            p->py = 0.5 * (ay + by);
        }
    }
}

void nv_finish_contacts(nv_world *w) { nv_run(w, finish_job, w); }
