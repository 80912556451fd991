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
 * the points fill four-lane constraints (nv_wide, single precision) solved together with SSE2 (or
 * a plain four-element fallback elsewhere, or when built with -DNV_PLAIN), two at a time on eight
 * AVX2 lanes where the processor has them. Solving independent points side by side gives exactly
 * the result of solving them one after the other, so the sweep is still a fixed-order
 * Gauss-Seidel sweep.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"

#if defined(__SSE2__) && !defined(NV_PLAIN)
#define NV_SSE2 1
#include <emmintrin.h>
#include <xmmintrin.h>
typedef __m128 vf;
static inline vf ldf(const float *p) { return _mm_loadu_ps(p); }
static inline void putf(float *p, vf a) { _mm_storeu_ps(p, a); }
static inline vf splatf(float a) { return _mm_set1_ps(a); }
static inline vf addf(vf a, vf b) { return _mm_add_ps(a, b); }
static inline vf subf(vf a, vf b) { return _mm_sub_ps(a, b); }
static inline vf mulf(vf a, vf b) { return _mm_mul_ps(a, b); }
static inline vf maxf(vf a, vf b) { return _mm_max_ps(a, b); } /* a > b ? a : b per lane */
static inline vf minf(vf a, vf b) { return _mm_min_ps(a, b); } /* a < b ? a : b per lane */
static inline vf gtf(vf a, vf b) { return _mm_cmpgt_ps(a, b); }
static inline vf self(vf m, vf a, vf b) { return _mm_or_ps(_mm_and_ps(m, a), _mm_andnot_ps(m, b)); }
static inline vf maskf(const int32_t *p) { return _mm_castsi128_ps(_mm_loadu_si128((const __m128i *)p)); }
#else
typedef struct {
    float x[4];
} vf;
#define VF_MAP(expr)                                                                              \
    vf r;                                                                                         \
    for (int i = 0; i < 4; ++i)                                                                   \
        r.x[i] = (expr);                                                                          \
    return r
static inline vf ldf(const float *p) { VF_MAP(p[i]); }
static inline void putf(float *p, vf a)
{
    for (int i = 0; i < 4; ++i)
        p[i] = a.x[i];
}
static inline vf splatf(float a) { VF_MAP(a); }
static inline vf addf(vf a, vf b) { VF_MAP(a.x[i] + b.x[i]); }
static inline vf subf(vf a, vf b) { VF_MAP(a.x[i] - b.x[i]); }
static inline vf mulf(vf a, vf b) { VF_MAP(a.x[i] * b.x[i]); }
static inline vf maxf(vf a, vf b) { VF_MAP(a.x[i] > b.x[i] ? a.x[i] : b.x[i]); }
static inline vf minf(vf a, vf b) { VF_MAP(a.x[i] < b.x[i] ? a.x[i] : b.x[i]); }
static inline vf gtf(vf a, vf b) { VF_MAP(a.x[i] > b.x[i] ? 1.0f : 0.0f); }
static inline vf self(vf m, vf a, vf b) { VF_MAP(m.x[i] != 0.0f ? a.x[i] : b.x[i]); }
static inline vf maskf(const int32_t *p) { VF_MAP(p[i] != 0 ? 1.0f : 0.0f); }
#undef VF_MAP
#endif

/*
 * The AVX2 path: two wides that share no moving body (next_free) are the eight lanes of one
 * 256-bit vector, lanes 0 to 3 from the first wide and 4 to 7 from the second. Every lane does
 * the operations of the four-lane path in the same order (no fused multiply-add), so the results
 * are the same bit for bit; only the instruction count changes. Chosen at run time from the CPU.
 */
#if defined(NV_SSE2) && defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#define NV_AVX2 1
#include <immintrin.h>
#define AVX2_FN static inline __attribute__((target("avx2"), always_inline))
typedef __m256 v8;
AVX2_FN v8 ld8(const float *p, const float *q)
{
    return _mm256_insertf128_ps(_mm256_castps128_ps256(_mm_loadu_ps(p)), _mm_loadu_ps(q), 1);
}
AVX2_FN void put8(float *p, float *q, v8 a)
{
    _mm_storeu_ps(p, _mm256_castps256_ps128(a));
    _mm_storeu_ps(q, _mm256_extractf128_ps(a, 1));
}
AVX2_FN v8 mask8(const int32_t *p, const int32_t *q)
{
    const __m128i lo = _mm_loadu_si128((const __m128i *)p), hi = _mm_loadu_si128((const __m128i *)q);
    return _mm256_castsi256_ps(_mm256_insertf128_si256(_mm256_castsi128_si256(lo), hi, 1));
}
AVX2_FN v8 splat8(float a) { return _mm256_set1_ps(a); }
AVX2_FN v8 add8(v8 a, v8 b) { return _mm256_add_ps(a, b); }
AVX2_FN v8 sub8(v8 a, v8 b) { return _mm256_sub_ps(a, b); }
AVX2_FN v8 mul8(v8 a, v8 b) { return _mm256_mul_ps(a, b); }
AVX2_FN v8 max8(v8 a, v8 b) { return _mm256_max_ps(a, b); }
AVX2_FN v8 min8(v8 a, v8 b) { return _mm256_min_ps(a, b); }
AVX2_FN v8 gt8(v8 a, v8 b) { return _mm256_cmp_ps(a, b, _CMP_GT_OQ); }
AVX2_FN v8 sel8(v8 m, v8 a, v8 b) { return _mm256_or_ps(_mm256_and_ps(m, a), _mm256_andnot_ps(m, b)); }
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

/* Room for `need` constraint records (and their per-point extras). */
static int grow_wides(nv_world *w, int need)
{
    if (need <= w->cap_wide)
        return SF_OK;
    int cap = w->cap_wide ? w->cap_wide : 512;
    while (cap < need)
        cap *= 2;
    nv_wide *c = realloc(w->wide, sizeof *c * (size_t)cap);
    if (!c)
        return SF_ERR_NOMEM;
    w->wide = c;
    nv_extra *e = realloc(w->extra, NV_LANES * sizeof *e * (size_t)cap);
    if (!e)
        return SF_ERR_NOMEM;
    w->extra = e;
    w->cap_wide = cap;
    return SF_OK;
}

/* The colouring's and the schedule's arrays; the constraint records are grown once they are
 * counted (prepare). */
static int grow_constraints(nv_world *w, int contacts, int chunks)
{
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
    for (int m = m0; m < m1; ++m) {
        if (m + NV_STREAM_AHEAD < m1)
            __builtin_prefetch(&w->contacts[member[m + NV_STREAM_AHEAD]]);
        used[w->contacts[member[m]].a] = used[w->contacts[member[m]].b] = 0;
    }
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

/* Fills lane `l` of wide `q` from point k of contact ct; held bodies write `sink`. The
 * constraint is computed in double precision and kept in single. */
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
    s->wall[l] = fa || fb ? -1 : 0;
    s->nx[l] = (float)nx;
    s->ny[l] = (float)ny;
    s->mu[l] = ct->friction;
    const double rna = p->rax * ny - p->ray * nx, rnb = p->rbx * ny - p->rby * nx;
    const double rta = p->rax * ty - p->ray * tx, rtb = p->rbx * ty - p->rby * tx;
    s->rna[l] = (float)rna;
    s->rnb[l] = (float)rnb;
    s->rta[l] = (float)rta;
    s->rtb[l] = (float)rtb;
    s->sep0[l] = (float)p->sep;
    const double ma = A->inv_mass, mb = B->inv_mass, ia = A->inv_inertia, ib = B->inv_inertia;
    const double kn = ma + mb + ia * rna * rna + ib * rnb * rnb;
    const double kt = ma + mb + ia * rta * rta + ib * rtb * rtb;
    s->nmass[l] = kn > 0.0 ? (float)(1.0 / kn) : 0.0f;
    s->tmass[l] = kt > 0.0 ? (float)(1.0 / kt) : 0.0f;
    s->ln[l] = p->normal_impulse;
    s->lt[l] = p->tangent_impulse;
    nv_extra *e = &w->extra[NV_LANES * q + l];
    e->approach = ((double)B->vx - A->vx) * nx + ((double)B->vy - A->vy) * ny + B->w * rnb - A->w * rna;
    e->restitution = ct->restitution;
    e->total_normal = 0.0;
    e->total_tangent = 0.0;
    ct->slot[k] = NV_LANES * q + l;
}

/* An empty lane: reads the zero body, writes the sink, has no mass and so no impulse. */
static void empty_lane(nv_world *w, int q, int l, int sink)
{
    nv_wide *s = &w->wide[q];
    s->ra[l] = s->rb[l] = w->n + 1;
    s->wa[l] = s->wb[l] = sink;
    s->wall[l] = 0;
    s->nx[l] = 1.0f;
    s->ny[l] = 0.0f;
    s->mu[l] = s->rna[l] = s->rnb[l] = s->rta[l] = s->rtb[l] = s->sep0[l] = 0.0f;
    s->nmass[l] = s->tmass[l] = s->ln[l] = s->lt[l] = 0.0f;
    memset(&w->extra[NV_LANES * q + l], 0, sizeof w->extra[0]);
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
 * points, fill the wides lane by lane; the overflow colour has one point per wide. */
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
                if (lane == NV_LANES - 1 || !pairable) {
                    while (++lane < NV_LANES)
                        empty_lane(w, q, lane, sink);
                    q++;
                    lane = 0;
                } else {
                    lane++;
                }
            }
            if (lane > 0) {
                for (; lane < NV_LANES; ++lane)
                    empty_lane(w, q, lane, sink);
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
                q += k < NV_COLORS - 1 ? (points + NV_LANES - 1) / NV_LANES : points;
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
 * Sorting the contacts into chunks on the world's threads: each thread counts the contacts per
 * chunk of its own range of contacts, then places them, so that each chunk lists
 * its contacts in contact order (a stable counting sort, whatever the number of threads).
 */
typedef struct chunks_job {
    nv_world *w;
    int even, bands;
} chunks_job;

static void chunks_count(void *arg, int t)
{
    chunks_job *J = arg;
    nv_world *w = J->w;
    nv_solver_buf *b = &w->sb;
    const int nc = w->ncontacts, nch = b->nchunks;
    int c0, c1;
    nv_split(nc, t, w->threads, &c0, &c1);
    int *chunk = w->color_order + nc; /* scratch until the colouring */
    int *count = b->tcount + t * nch;
    for (int ch = 0; ch < nch; ++ch)
        count[ch] = 0;
    if (!b->phases)
        return;
    for (int c = c0; c < c1; ++c) {
        if (c + NV_STREAM_AHEAD < c1)
            __builtin_prefetch(&w->contacts[c + NV_STREAM_AHEAD]);
        chunk[c] = chunk_of(w, &w->contacts[c], J->even, J->bands);
        if (chunk[c] >= 0)
            count[chunk[c]]++;
    }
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

/* The contacts of each chunk (member, in contact order). */
static int make_chunks(nv_world *w)
{
    nv_solver_buf *b = &w->sb;
    const int nc = w->ncontacts, T = w->threads;
    /* One chunk up to NV_CHUNK contacts (or with nothing awake: no bands this step). */
    b->phases = nc > NV_CHUNK && w->nactive > 0 && w->grid.nbands > 1;
    const int bands = b->phases ? w->grid.nbands : 0;
    b->nchunks = b->phases ? bands + 1 : 1;
    const int nch = b->nchunks;
    if (grow_constraints(w, nc, nch) != SF_OK ||
        nv_grow_ints(&b->tcount, &b->cap_tcount, T * nch) != SF_OK)
        return SF_ERR_NOMEM;
    chunks_job J = {.w = w, .even = (bands + 1) / 2, .bands = bands};
    nv_run(w, chunks_count, &J);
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
    /* Counted now that the colours are known (the overflow colour's wides hold one point each). */
    if (grow_wides(w, w->nwide + 1) != SF_OK)
        return SF_ERR_NOMEM;
    nv_tick(w, NV_PH_SCHEDULE);
    nv_run(w, fill_job, w);
    nv_tick(w, NV_PH_FILL);
    return SF_OK;
}

/* Velocities and inverse masses of one side (a or b) of a wide constraint, its four lanes. */
typedef struct side {
    vf vx, vy, w, im, ii;
} side;

/* Displacements of one side's bodies since the start of the step. */
typedef struct disp {
    vf dx, dy, dq;
} disp;

/*
 * The records of the four bodies r[0..3] (nv_state: vx, vy, w, inv_mass, then inv_inertia,
 * dpx, dpy, dq) read as rows and transposed, so that one vector holds one field of the lanes.
 */
static inline void gather_side(const nv_state *st, const int *r, side *a, disp *d)
{
#ifdef NV_SSE2
    vf r0 = _mm_loadu_ps(&st[r[0]].vx), r1 = _mm_loadu_ps(&st[r[1]].vx);
    vf r2 = _mm_loadu_ps(&st[r[2]].vx), r3 = _mm_loadu_ps(&st[r[3]].vx);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    a->vx = r0, a->vy = r1, a->w = r2, a->im = r3;
    r0 = _mm_loadu_ps(&st[r[0]].inv_inertia), r1 = _mm_loadu_ps(&st[r[1]].inv_inertia);
    r2 = _mm_loadu_ps(&st[r[2]].inv_inertia), r3 = _mm_loadu_ps(&st[r[3]].inv_inertia);
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    a->ii = r0;
    if (d)
        d->dx = r1, d->dy = r2, d->dq = r3;
#else
    for (int l = 0; l < 4; ++l) {
        const nv_state *p = &st[r[l]];
        a->vx.x[l] = p->vx, a->vy.x[l] = p->vy, a->w.x[l] = p->w;
        a->im.x[l] = p->inv_mass, a->ii.x[l] = p->inv_inertia;
        if (d)
            d->dx.x[l] = p->dpx, d->dy.x[l] = p->dpy, d->dq.x[l] = p->dq;
    }
#endif
}

/* Writes vx, vy, w and inv_mass (unchanged: as read) of the four bodies r[0..3], in lane order. */
static inline void scatter_side(nv_state *st, const int *r, const side *a)
{
#ifdef NV_SSE2
    vf r0 = a->vx, r1 = a->vy, r2 = a->w, r3 = a->im;
    _MM_TRANSPOSE4_PS(r0, r1, r2, r3);
    _mm_storeu_ps(&st[r[0]].vx, r0);
    _mm_storeu_ps(&st[r[1]].vx, r1);
    _mm_storeu_ps(&st[r[2]].vx, r2);
    _mm_storeu_ps(&st[r[3]].vx, r3);
#else
    for (int l = 0; l < 4; ++l) {
        nv_state *p = &st[r[l]];
        p->vx = a->vx.x[l], p->vy = a->vy.x[l], p->w = a->w.x[l], p->inv_mass = a->im.x[l];
    }
#endif
}

/* Applies impulse magnitude imp along (dx, dy) with lever arms ra, rb, in the order of a point
 * update: (m imp) d. */
static inline void apply_along(side *a, side *b, vf imp, vf dx, vf dy, vf ra, vf rb)
{
    const vf ia = mulf(a->im, imp), ib = mulf(b->im, imp);
    const vf ja = mulf(a->ii, imp), jb = mulf(b->ii, imp);
    a->vx = subf(a->vx, mulf(ia, dx));
    a->vy = subf(a->vy, mulf(ia, dy));
    a->w = subf(a->w, mulf(ja, ra));
    b->vx = addf(b->vx, mulf(ib, dx));
    b->vy = addf(b->vy, mulf(ib, dy));
    b->w = addf(b->w, mulf(jb, rb));
}

/* The impulses carried over (ln along the normal, lt along the tangent) applied to one wide. */
static inline void warm_one(nv_state *st, const nv_wide *s)
{
    side a, b;
    gather_side(st, s->ra, &a, NULL);
    gather_side(st, s->rb, &b, NULL);
    const vf ln = ldf(s->ln), lt = ldf(s->lt), nx = ldf(s->nx), ny = ldf(s->ny);
    const vf Px = addf(mulf(ln, nx), mulf(lt, ny)), Py = subf(mulf(ln, ny), mulf(lt, nx));
    const vf la = addf(mulf(ln, ldf(s->rna)), mulf(lt, ldf(s->rta)));
    const vf lb = addf(mulf(ln, ldf(s->rnb)), mulf(lt, ldf(s->rtb)));
    a.vx = subf(a.vx, mulf(a.im, Px));
    a.vy = subf(a.vy, mulf(a.im, Py));
    a.w = subf(a.w, mulf(a.ii, la));
    b.vx = addf(b.vx, mulf(b.im, Px));
    b.vy = addf(b.vy, mulf(b.im, Py));
    b.w = addf(b.w, mulf(b.ii, lb));
    scatter_side(st, s->wa, &a);
    scatter_side(st, s->wb, &b);
}

/* The body records of the wides NV_AHEAD places on, asked for in advance. */
static inline void prefetch_bodies(const nv_world *w, int q, int q1)
{
    if (q + NV_AHEAD + 1 >= q1)
        return;
    const nv_wide *s = &w->wide[q + NV_AHEAD];
    for (int r = 0; r < 2; ++r, ++s)
        for (int l = 0; l < NV_LANES; ++l) {
            __builtin_prefetch(w->state + s->ra[l], 1);
            __builtin_prefetch(w->state + s->rb[l], 1);
        }
}

/* The step's totals of wides q..last: each substep's impulses are added once they are whole. */
static inline void add_totals(nv_world *w, int q, int last)
{
    for (int r = q; r <= last; ++r) {
        nv_extra *x = &w->extra[NV_LANES * r];
        const nv_wide *s = &w->wide[r];
        for (int l = 0; l < NV_LANES; ++l) {
            x[l].total_normal += s->ln[l];
            x[l].total_tangent += s->lt[l];
        }
    }
}

/*
 * Applies the impulses carried over from the previous substep (or step). Those impulses are the
 * whole impulse the previous substep delivered, so they are also summed here into the step's
 * totals (with_totals), the last substep's being added after the loop.
 *
 * Two wide constraints that share no moving body (next_free) are loaded, solved and stored side
 * by side on the eight-lane path; the result is that of one after the other.
 */
#ifdef NV_AVX2
__attribute__((target("avx2"))) static void warm_pair8(nv_state *st, nv_wide *s, nv_wide *t);
#endif

static void warm_start(nv_world *w, int q0, int q1, int with_totals)
{
#ifdef NV_AVX2
    const int eight = w->lanes == 8;
#endif
    nv_state *st = w->state;
    for (int q = q0; q < q1; ++q) {
        nv_wide *s = &w->wide[q];
        prefetch_bodies(w, q, q1);
#ifdef NV_AVX2
        if (s->next_free && eight) {
            warm_pair8(st, s, s + 1);
        } else
#endif
        {
            warm_one(st, s);
            if (s->next_free)
                warm_one(st, s + 1);
        }
        const int last = q + s->next_free;
        if (with_totals)
            add_totals(w, q, last);
        q = last;
    }
}

typedef struct solve_params {
    float ih, neg_push;
    float br_d, ms_d, is_d, br_f, ms_f, is_f;
    int use_bias;
} solve_params;

/* The normal constraint of the four lanes (soft when biased and overlapping, speculative when
 * apart), then Coulomb friction. */
static inline void solve_one(nv_state *st, nv_wide *s, const solve_params *P)
{
    side a, b;
    disp da, db;
    gather_side(st, s->ra, &a, &da);
    gather_side(st, s->rb, &b, &db);
    const vf zero = splatf(0.0f), one = splatf(1.0f);
    const vf nx = ldf(s->nx), ny = ldf(s->ny), rna = ldf(s->rna), rnb = ldf(s->rnb);
    const vf ddx = subf(db.dx, da.dx), ddy = subf(db.dy, da.dy);
    const vf sep = subf(addf(addf(addf(ldf(s->sep0), mulf(nx, ddx)), mulf(ny, ddy)), mulf(db.dq, rnb)),
                        mulf(da.dq, rna));
    const vf apart = gtf(sep, zero);
    vf bias, mscale, iscale;
    if (P->use_bias) {
        const vf wall = maskf(s->wall);
        const vf push = maxf(mulf(self(wall, splatf(P->br_f), splatf(P->br_d)), sep), splatf(P->neg_push));
        bias = self(apart, mulf(sep, splatf(P->ih)), push);
        mscale = self(apart, one, self(wall, splatf(P->ms_f), splatf(P->ms_d)));
        iscale = self(apart, zero, self(wall, splatf(P->is_f), splatf(P->is_d)));
    } else {
        bias = self(apart, mulf(sep, splatf(P->ih)), zero);
        mscale = one;
        iscale = zero;
    }
    const vf vn = subf(addf(addf(mulf(subf(b.vx, a.vx), nx), mulf(subf(b.vy, a.vy), ny)),
                            mulf(b.w, rnb)),
                       mulf(a.w, rna));
    const vf ln0 = ldf(s->ln);
    vf imp = subf(mulf(subf(zero, mulf(ldf(s->nmass), mscale)), addf(vn, bias)), mulf(iscale, ln0));
    const vf ln = maxf(addf(ln0, imp), zero);
    imp = subf(ln, ln0);
    putf(s->ln, ln);
    apply_along(&a, &b, imp, nx, ny, rna, rnb);

    const vf tx = ny, ty = subf(zero, nx), rta = ldf(s->rta), rtb = ldf(s->rtb);
    const vf vt = subf(addf(addf(mulf(subf(b.vx, a.vx), tx), mulf(subf(b.vy, a.vy), ty)),
                            mulf(b.w, rtb)),
                       mulf(a.w, rta));
    const vf lim = mulf(ldf(s->mu), ln), lt0 = ldf(s->lt);
    const vf lt = minf(maxf(subf(lt0, mulf(ldf(s->tmass), vt)), subf(zero, lim)), lim);
    const vf it = subf(lt, lt0);
    putf(s->lt, lt);
    apply_along(&a, &b, it, tx, ty, rta, rtb);
    scatter_side(st, s->wa, &a);
    scatter_side(st, s->wb, &b);
}

static solve_params make_params(const nv_world *w, double inv_h, soft dyn, soft fix, int use_bias)
{
    return (solve_params){(float)inv_h,           (float)-w->def.max_push_speed,
                          (float)dyn.bias_rate,   (float)dyn.mass_scale,
                          (float)dyn.impulse_scale, (float)fix.bias_rate,
                          (float)fix.mass_scale,  (float)fix.impulse_scale,
                          use_bias};
}

#ifdef NV_AVX2
/* Velocities and inverse masses of one side of two wides, eight lanes, and their displacements. */
typedef struct side8 {
    v8 vx, vy, w, im, ii;
} side8;

typedef struct disp8 {
    v8 dx, dy, dq;
} disp8;

/*
 * The records of eight bodies, p[0..3] then q[0..3], read as rows of eight and transposed, so
 * that one vector holds one field of the eight lanes.
 */
AVX2_FN void gather8(const nv_state *st, const int *p, const int *q, side8 *a, disp8 *d)
{
    const v8 R0 = _mm256_loadu_ps(&st[p[0]].vx), R1 = _mm256_loadu_ps(&st[p[1]].vx);
    const v8 R2 = _mm256_loadu_ps(&st[p[2]].vx), R3 = _mm256_loadu_ps(&st[p[3]].vx);
    const v8 R4 = _mm256_loadu_ps(&st[q[0]].vx), R5 = _mm256_loadu_ps(&st[q[1]].vx);
    const v8 R6 = _mm256_loadu_ps(&st[q[2]].vx), R7 = _mm256_loadu_ps(&st[q[3]].vx);
    const v8 t0 = _mm256_unpacklo_ps(R0, R1), t1 = _mm256_unpackhi_ps(R0, R1);
    const v8 t2 = _mm256_unpacklo_ps(R2, R3), t3 = _mm256_unpackhi_ps(R2, R3);
    const v8 t4 = _mm256_unpacklo_ps(R4, R5), t5 = _mm256_unpackhi_ps(R4, R5);
    const v8 t6 = _mm256_unpacklo_ps(R6, R7), t7 = _mm256_unpackhi_ps(R6, R7);
    const v8 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
    const v8 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
    const v8 u4 = _mm256_shuffle_ps(t4, t6, 0x44), u5 = _mm256_shuffle_ps(t4, t6, 0xEE);
    const v8 u6 = _mm256_shuffle_ps(t5, t7, 0x44), u7 = _mm256_shuffle_ps(t5, t7, 0xEE);
    a->vx = _mm256_permute2f128_ps(u0, u4, 0x20);
    a->vy = _mm256_permute2f128_ps(u1, u5, 0x20);
    a->w = _mm256_permute2f128_ps(u2, u6, 0x20);
    a->im = _mm256_permute2f128_ps(u3, u7, 0x20);
    a->ii = _mm256_permute2f128_ps(u0, u4, 0x31);
    if (d) {
        d->dx = _mm256_permute2f128_ps(u1, u5, 0x31);
        d->dy = _mm256_permute2f128_ps(u2, u6, 0x31);
        d->dq = _mm256_permute2f128_ps(u3, u7, 0x31);
    }
}

/* Writes vx, vy, w and inv_mass (unchanged: as read) of the eight bodies, in lane order. */
AVX2_FN void scatter8(nv_state *st, const int *p, const int *q, const side8 *a)
{
    const v8 t0 = _mm256_unpacklo_ps(a->vx, a->vy), t1 = _mm256_unpackhi_ps(a->vx, a->vy);
    const v8 t2 = _mm256_unpacklo_ps(a->w, a->im), t3 = _mm256_unpackhi_ps(a->w, a->im);
    const v8 r0 = _mm256_shuffle_ps(t0, t2, 0x44), r1 = _mm256_shuffle_ps(t0, t2, 0xEE);
    const v8 r2 = _mm256_shuffle_ps(t1, t3, 0x44), r3 = _mm256_shuffle_ps(t1, t3, 0xEE);
    _mm_storeu_ps(&st[p[0]].vx, _mm256_castps256_ps128(r0));
    _mm_storeu_ps(&st[p[1]].vx, _mm256_castps256_ps128(r1));
    _mm_storeu_ps(&st[p[2]].vx, _mm256_castps256_ps128(r2));
    _mm_storeu_ps(&st[p[3]].vx, _mm256_castps256_ps128(r3));
    _mm_storeu_ps(&st[q[0]].vx, _mm256_extractf128_ps(r0, 1));
    _mm_storeu_ps(&st[q[1]].vx, _mm256_extractf128_ps(r1, 1));
    _mm_storeu_ps(&st[q[2]].vx, _mm256_extractf128_ps(r2, 1));
    _mm_storeu_ps(&st[q[3]].vx, _mm256_extractf128_ps(r3, 1));
}

#define LD8(f) ld8(s->f, t->f)

AVX2_FN void apply_along8(side8 *a, side8 *b, v8 imp, v8 dx, v8 dy, v8 ra, v8 rb)
{
    const v8 ia = mul8(a->im, imp), ib = mul8(b->im, imp);
    const v8 ja = mul8(a->ii, imp), jb = mul8(b->ii, imp);
    a->vx = sub8(a->vx, mul8(ia, dx));
    a->vy = sub8(a->vy, mul8(ia, dy));
    a->w = sub8(a->w, mul8(ja, ra));
    b->vx = add8(b->vx, mul8(ib, dx));
    b->vy = add8(b->vy, mul8(ib, dy));
    b->w = add8(b->w, mul8(jb, rb));
}

/* warm_one of s and t. */
__attribute__((target("avx2"))) static void warm_pair8(nv_state *st, nv_wide *s, nv_wide *t)
{
    side8 a, b;
    gather8(st, s->ra, t->ra, &a, NULL);
    gather8(st, s->rb, t->rb, &b, NULL);
    const v8 ln = LD8(ln), lt = LD8(lt), nx = LD8(nx), ny = LD8(ny);
    const v8 Px = add8(mul8(ln, nx), mul8(lt, ny)), Py = sub8(mul8(ln, ny), mul8(lt, nx));
    const v8 la = add8(mul8(ln, LD8(rna)), mul8(lt, LD8(rta)));
    const v8 lb = add8(mul8(ln, LD8(rnb)), mul8(lt, LD8(rtb)));
    a.vx = sub8(a.vx, mul8(a.im, Px));
    a.vy = sub8(a.vy, mul8(a.im, Py));
    a.w = sub8(a.w, mul8(a.ii, la));
    b.vx = add8(b.vx, mul8(b.im, Px));
    b.vy = add8(b.vy, mul8(b.im, Py));
    b.w = add8(b.w, mul8(b.ii, lb));
    scatter8(st, s->wa, t->wa, &a);
    scatter8(st, s->wb, t->wb, &b);
}

/* solve_one of s and t. */
__attribute__((target("avx2"))) static void solve_pair8(nv_state *st, nv_wide *s, nv_wide *t,
                                                       const solve_params *P)
{
    side8 a, b;
    disp8 da, db;
    gather8(st, s->ra, t->ra, &a, &da);
    gather8(st, s->rb, t->rb, &b, &db);
    const v8 zero = splat8(0.0f), one = splat8(1.0f);
    const v8 nx = LD8(nx), ny = LD8(ny), rna = LD8(rna), rnb = LD8(rnb);
    const v8 ddx = sub8(db.dx, da.dx), ddy = sub8(db.dy, da.dy);
    const v8 sep = sub8(add8(add8(add8(LD8(sep0), mul8(nx, ddx)), mul8(ny, ddy)), mul8(db.dq, rnb)),
                        mul8(da.dq, rna));
    const v8 apart = gt8(sep, zero);
    v8 bias, mscale, iscale;
    if (P->use_bias) {
        const v8 wall = mask8(s->wall, t->wall);
        const v8 push = max8(mul8(sel8(wall, splat8(P->br_f), splat8(P->br_d)), sep), splat8(P->neg_push));
        bias = sel8(apart, mul8(sep, splat8(P->ih)), push);
        mscale = sel8(apart, one, sel8(wall, splat8(P->ms_f), splat8(P->ms_d)));
        iscale = sel8(apart, zero, sel8(wall, splat8(P->is_f), splat8(P->is_d)));
    } else {
        bias = sel8(apart, mul8(sep, splat8(P->ih)), zero);
        mscale = one;
        iscale = zero;
    }
    const v8 vn = sub8(add8(add8(mul8(sub8(b.vx, a.vx), nx), mul8(sub8(b.vy, a.vy), ny)),
                            mul8(b.w, rnb)),
                       mul8(a.w, rna));
    const v8 ln0 = LD8(ln);
    v8 imp = sub8(mul8(sub8(zero, mul8(LD8(nmass), mscale)), add8(vn, bias)), mul8(iscale, ln0));
    const v8 ln = max8(add8(ln0, imp), zero);
    imp = sub8(ln, ln0);
    put8(s->ln, t->ln, ln);
    apply_along8(&a, &b, imp, nx, ny, rna, rnb);

    const v8 tx = ny, ty = sub8(zero, nx), rta = LD8(rta), rtb = LD8(rtb);
    const v8 vt = sub8(add8(add8(mul8(sub8(b.vx, a.vx), tx), mul8(sub8(b.vy, a.vy), ty)),
                            mul8(b.w, rtb)),
                       mul8(a.w, rta));
    const v8 lim = mul8(LD8(mu), ln), lt0 = LD8(lt);
    const v8 lt = min8(max8(sub8(lt0, mul8(LD8(tmass), vt)), sub8(zero, lim)), lim);
    const v8 it = sub8(lt, lt0);
    put8(s->lt, t->lt, lt);
    apply_along8(&a, &b, it, tx, ty, rta, rtb);
    scatter8(st, s->wa, t->wa, &a);
    scatter8(st, s->wb, t->wb, &b);
}
#undef LD8
#endif

static int lanes_forced;

int nv_solver_lanes(int force)
{
    if (force == 4 || force == 0)
        lanes_forced = force;
#ifdef NV_AVX2
    if (force == 8 && __builtin_cpu_supports("avx2"))
        lanes_forced = 8;
    if (lanes_forced)
        return lanes_forced;
    return __builtin_cpu_supports("avx2") ? 8 : 4;
#else
    return 4;
#endif
}

/* One Gauss-Seidel pass over the constraints q0..q1-1 in their fixed order (pairs as in
 * warm_start). */
static void solve(nv_world *w, int q0, int q1, const solve_params *P)
{
#ifdef NV_AVX2
    const int eight = w->lanes == 8;
#endif
    nv_state *st = w->state;
    for (int q = q0; q < q1; ++q) {
        nv_wide *s = &w->wide[q];
        prefetch_bodies(w, q, q1);
#ifdef NV_AVX2
        if (s->next_free && eight) {
            solve_pair8(st, s, s + 1, P);
            ++q;
            continue;
        }
#endif
        solve_one(st, s, P);
        if (s->next_free) {
            solve_one(st, s + 1, P);
            ++q;
        }
    }
}

/* Aim for -e times the approach speed where the bodies met faster than the threshold. */
static void restitution(nv_world *w, int q0, int q1)
{
    const double threshold = w->def.restitution_threshold;
    for (int q = q0; q < q1; ++q) {
        nv_wide *s = &w->wide[q];
        for (int l = 0; l < NV_LANES; ++l) {
            nv_extra *x = &w->extra[NV_LANES * q + l];
            const double e = x->restitution;
            if (e == 0.0 || x->approach > -threshold || x->total_normal == 0.0)
                continue;
            const nv_state *A = w->state + s->ra[l], *B = w->state + s->rb[l];
            nv_state *WA = w->state + s->wa[l], *WB = w->state + s->wb[l];
            const double nx = s->nx[l], ny = s->ny[l], rna = s->rna[l], rnb = s->rnb[l];
            const double vn = ((double)B->vx - A->vx) * nx + ((double)B->vy - A->vy) * ny +
                              B->w * rnb - A->w * rna;
            double imp = -s->nmass[l] * (vn + e * x->approach);
            const double ln = max2(s->ln[l] + imp, 0.0);
            imp = ln - s->ln[l];
            s->ln[l] = (float)ln;
            x->total_normal += imp;
            const double vax = A->vx - A->inv_mass * imp * nx, vay = A->vy - A->inv_mass * imp * ny;
            const double wa = A->w - A->inv_inertia * imp * rna;
            const double vbx = B->vx + B->inv_mass * imp * nx, vby = B->vy + B->inv_mass * imp * ny;
            const double wb = B->w + B->inv_inertia * imp * rnb;
            WA->vx = (float)vax, WA->vy = (float)vay, WA->w = (float)wa;
            WB->vx = (float)vbx, WB->vy = (float)vby, WB->w = (float)wb;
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
    const float hgx = (float)(h * gx), hgy = (float)(h * gy);
    for (int k = k0; k < k1; ++k)
        st[act[k]].dpx = st[act[k]].dpy = st[act[k]].dq = 0.0f;
    for (int s = 0; s < w->def.substeps; ++s) {
        for (int k = k0; k < k1; ++k) {
            const int i = act[k];
            st[i].vx += hgx;
            st[i].vy += hgy;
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
            st[i].dpx += (float)dx;
            st[i].dpy += (float)dy;
            st[i].dq += (float)da;
        }
        nv_sync(w);
        for (int r = 0; r < w->def.relax_iterations; ++r)
            sweep(w, t, SOLVE, &J->relax);
    }
    int q0, q1;
    nv_split(w->nwide, t, w->threads, &q0, &q1);
    if (q1 > q0)
        add_totals(w, q0, q1 - 1);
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
        /* The contacts are read in order, their constraints in colour order: ask for the
         * contacts two spans ahead, and for the constraints of the one a span ahead. */
        if (c + 2 * NV_STREAM_AHEAD < c1)
            nv_prefetch_contact(&w->contacts[c + 2 * NV_STREAM_AHEAD], 1);
        if (c + NV_STREAM_AHEAD < c1) {
            const nv_contact *n = &w->contacts[c + NV_STREAM_AHEAD];
            for (int k = 0; k < n->count && !n->frozen; ++k) {
                __builtin_prefetch(&w->wide[n->slot[k] / NV_LANES].ln[n->slot[k] % NV_LANES]);
                __builtin_prefetch(&w->extra[n->slot[k]]);
            }
        }
        if (ct->frozen)
            continue; /* kept as it was when its bodies stopped */
        const nv_state *A = &st[ct->a], *B = &st[ct->b];
        const double ddx = (double)B->dpx - A->dpx, ddy = (double)B->dpy - A->dpy;
        for (int k = 0; k < ct->count; ++k) {
            nv_point *p = &ct->p[k];
            const int slot = ct->slot[k], q = slot / NV_LANES, l = slot % NV_LANES;
            const nv_wide *s = &w->wide[q];
            const nv_extra *x = &w->extra[slot];
            p->normal_impulse = s->ln[l];
            p->tangent_impulse = s->lt[l];
            p->total_normal = x->total_normal;
            p->total_tangent = x->total_tangent;
            const double rna = p->rax * ct->ny - p->ray * ct->nx, rnb = p->rbx * ct->ny - p->rby * ct->nx;
            p->sep += ct->nx * ddx + ct->ny * ddy + B->dq * rnb - A->dq * rna;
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
