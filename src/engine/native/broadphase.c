/*
 * Broad phase of the native engine: a uniform cell grid rebuilt every step.
 *
 * Grains whose bounding box fits in a cell are binned by their centre (counting sort, so a cell
 * lists its grains in index order) and tested against their own cell and the forward half of the
 * neighbouring cells, so each pair is seen once and the order of pairs depends only on positions
 * and indices: O(N) for grains of one size. Walls and unusually fast grains are "large" and test
 * the grains of every cell their box can reach.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "native.h"

static inline int cell_of(double x, double lo, double inv_c, int n)
{
    /* Truncation is floor here because negative values are clamped first. */
    const double f = (x - lo) * inv_c;
    if (!(f > 0.0))
        return 0;
    if (f >= (double)(n - 1))
        return n - 1;
    return (int)f;
}

static inline int overlap(const double *p, const double *q)
{
    /* One branch instead of four: the outcome is close to random in a dense pile. */
    return (p[0] <= q[2]) & (q[0] <= p[2]) & (p[1] <= q[3]) & (q[1] <= p[3]);
}

/*
 * Binned grains are stored in cell order as SB doubles each: the box, then the centre and a
 * reach radius R (below), so that the pair loops read memory in sequence.
 */
enum { SB = 8 };

/*
 * The bounding-circle test of nv_collide_pair, done here on data in cell order so that most
 * rejected candidates never touch the bodies' scattered state. R_i = r_i + skin + spec / 2 +
 * dt (|vx_i| + |vy_i| + |w_i| r_i), so R_a + R_b bounds nv_collide_pair's reach for two moving
 * grains (the L1 norm of a difference is at most the sum of the norms); the small relative slack
 * covers rounding, so a pair rejected here is one nv_collide_pair would reject too.
 */
static inline int circles_apart(const double *p, const double *q)
{
    const double dx = q[4] - p[4], dy = q[5] - p[5];
    const double r = (p[6] + q[6]) * (1.0 + 1e-9);
    return dx * dx + dy * dy > r * r;
}

/* Both tests in one branch: which pairs pass is close to random in a dense pile. */
static inline int near(const double *p, const double *q)
{
    return overlap(p, q) & !circles_apart(p, q);
}

static inline int pair(const nv_world *w, nv_clist *out, int i, int j)
{
    return i < j ? nv_collide_pair(w, out, i, j) : nv_collide_pair(w, out, j, i);
}

/* The binned grains as the pair loops read them. */
typedef struct grid_view {
    const nv_world *w;
    int nx, ny, nbig, nsmall;
    const int *start, *e, *awake, *big;
    const double *sb, *box;
    double lox, loy, c, inv_c, half; /* half: half the cell before any coarsening */
} grid_view;

/*
 * Candidates that pass `near` are gathered without a branch (whether a candidate passes is close
 * to random in a dense pile, so a branch on it is mispredicted half the time) and then handed to
 * the narrow phase in the order they were found, which is the order of testing them one by one.
 */
enum { NV_PENDING = 256 };

typedef struct pending {
    int n;
    int a[NV_PENDING], b[NV_PENDING];
} pending;

/* The binned grains of slots q0..q1-1 against the one of slot p: the pairs that pass `near`
 * are appended to pd (every candidate is written, and only those that pass are counted). */
static inline void gather_near(const double *sb, const int *e, int p, int q0, int q1, pending *pd)
{
    const double *bp = sb + SB * p;
    const int ep = e[p];
    int n = pd->n;
    for (int q = q0; q < q1; ++q) {
        pd->a[n] = ep;
        pd->b[n] = e[q];
        n += near(bp, sb + SB * q);
    }
    pd->n = n;
}

/* Hands the gathered pairs to the narrow phase, lower index first in each. */
static inline int flush(const nv_world *w, nv_clist *out, pending *pd)
{
    for (int k = 0; k < pd->n; ++k) {
        const int rc = pair(w, out, pd->a[k], pd->b[k]);
        if (rc != SF_OK)
            return rc;
    }
    pd->n = 0;
    return SF_OK;
}

/* Grains against grains in the cell rows cy0..cy1-1: own cell, then the forward half of the
 * neighbours (which may be in the next row), appended to `out` in cell order. */
static int grain_pairs(const grid_view *v, int cy0, int cy1, nv_clist *out)
{
    static const int off[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    const nv_world *w = v->w;
    const int nx = v->nx, ny = v->ny, *start = v->start, *e = v->e, *awake = v->awake;
    const double *sb = v->sb;
    pending pd;
    pd.n = 0;
    int rc = SF_OK;
    /* Room for one more row of candidates, or flush first (a cell fuller than the buffer is
     * taken a part at a time). */
#define ROOM(count)                                                                               \
    do {                                                                                          \
        if (pd.n + (count) > NV_PENDING && (rc = flush(w, out, &pd)) != SF_OK)                   \
            return rc;                                                                            \
    } while (0)
    for (int cy = cy0; cy < cy1; ++cy) {
        for (int cx = 0; cx < nx; ++cx) {
            const int k = cy * nx + cx, s0 = start[k], s1 = start[k + 1];
            if (s0 == s1)
                continue;
            /* Pairs of sleeping grains are kept contacts (sleep.c): cells of sleepers only are
             * tested against their neighbours only when those hold awake grains. */
            const int asleep_here = awake[k] == 0;
            for (int p = s0; p < s1 && !asleep_here; ++p) {
                for (int q0 = p + 1; q0 < s1; q0 += NV_PENDING) {
                    const int q1 = q0 + NV_PENDING < s1 ? q0 + NV_PENDING : s1;
                    ROOM(q1 - q0);
                    gather_near(sb, e, p, q0, q1, &pd);
                }
            }
            for (int d = 0; d < 4; ++d) {
                const int x = cx + off[d][0], y = cy + off[d][1];
                if (x < 0 || x >= nx || y >= ny || (asleep_here && awake[y * nx + x] == 0))
                    continue;
                const int t0 = start[y * nx + x], t1 = start[y * nx + x + 1];
                for (int p = s0; p < s1; ++p) {
                    for (int q0 = t0; q0 < t1; q0 += NV_PENDING) {
                        const int q1 = q0 + NV_PENDING < t1 ? q0 + NV_PENDING : t1;
                        ROOM(q1 - q0);
                        gather_near(sb, e, p, q0, q1, &pd);
                    }
                }
            }
        }
    }
#undef ROOM
    return flush(w, out, &pd);
}

/*
 * The grain pairs on the world's threads: thread t takes the t-th of the cell rows split so that
 * each part holds about as many grains, and collects its contacts in a list of its own (thread 0
 * straight into the world's); the lists are then put one after the other, so the contacts come
 * in exactly the order of one thread.
 */
typedef struct pairs_job {
    grid_view v;
    nv_world *w;
    int row[SF_MAX_THREADS + 1];
    nv_clist out[SF_MAX_THREADS];
    int rc[SF_MAX_THREADS];
    int base[SF_MAX_THREADS + 1];
} pairs_job;

static void pairs_part(void *arg, int t)
{
    pairs_job *J = arg;
    J->rc[t] = grain_pairs(&J->v, J->row[t], J->row[t + 1], &J->out[t]);
}

/* Copies the lists of threads 1.. behind thread 0's, each thread an equal part of the whole. */
static void pairs_copy(void *arg, int t)
{
    pairs_job *J = arg;
    const int T = J->w->threads, first = J->base[1];
    int lo, hi;
    nv_split(J->base[T] - first, t, T, &lo, &hi);
    lo += first;
    hi += first;
    for (int s = 1; s < T; ++s) {
        const int a = lo > J->base[s] ? lo : J->base[s], b = hi < J->base[s + 1] ? hi : J->base[s + 1];
        if (a < b) {
            memcpy(J->w->contacts + a, J->out[s].c + (a - J->base[s]), sizeof J->out[s].c[0] * (size_t)(b - a));
            /* (A list of disk pairs only has no memo to be read: nothing to copy.) */
            if (J->out[s].memos_set)
                memcpy(J->w->memos + a, J->out[s].m + (a - J->base[s]), sizeof J->out[s].m[0] * (size_t)(b - a));
        }
    }
}

static int all_grain_pairs(nv_world *w, const grid_view *v)
{
    const int T = w->threads;
    if (T == 1) {
        nv_clist out = nv_contact_list(w);
        const int rc = grain_pairs(v, 0, v->ny, &out);
        nv_tick(w, NV_PH_PAIRS);
        nv_set_contact_list(w, &out);
        return rc;
    }
    pairs_job J;
    J.v = *v;
    J.w = w;
    /* Row boundaries at equal shares of the binned grains. */
    const int total = v->start[v->nx * v->ny];
    J.row[0] = 0;
    for (int t = 1, cy = 0; t < T; ++t) {
        const long long want = (long long)total * t / T;
        while (cy < v->ny && v->start[cy * v->nx] < want)
            ++cy;
        J.row[t] = cy;
    }
    J.row[T] = v->ny;
    J.out[0] = nv_contact_list(w);
    for (int t = 1; t < T; ++t) {
        J.out[t] = w->found[t];
        J.out[t].n = J.out[t].computed = J.out[t].reused = J.out[t].memos_set = 0;
    }
    nv_run(w, pairs_part, &J);
    nv_tick(w, NV_PH_PAIRS);
    nv_set_contact_list(w, &J.out[0]);
    int rc = SF_OK;
    J.base[0] = 0;
    J.base[1] = w->ncontacts;
    for (int t = 1; t < T; ++t) {
        w->profile.manifolds_computed += J.out[t].computed;
        w->profile.manifolds_reused += J.out[t].reused;
        w->found[t] = J.out[t];
        J.base[t + 1] = J.base[t] + J.out[t].n;
        if (J.rc[t - 1] != SF_OK)
            rc = J.rc[t - 1];
    }
    if (J.rc[T - 1] != SF_OK)
        rc = J.rc[T - 1];
    if (rc != SF_OK)
        return rc;
    nv_clist all = nv_contact_list(w);
    rc = nv_grow_clist(&all, J.base[T]);
    if (rc == SF_OK)
        all.n = J.base[T]; /* filled by the copy below */
    nv_set_contact_list(w, &all);
    if (rc != SF_OK)
        return rc;
    nv_run(w, pairs_copy, &J);
    nv_tick(w, NV_PH_MERGE);
    return SF_OK;
}

static int big_pairs(const grid_view *v, nv_clist *out);

/*
 * Binning the grains that fit a cell, on the world's threads: each thread takes its share of
 * the grains (in index order), finds their cells and counts them per cell; the cell starts and
 * every thread's first place in each cell follow on thread 0 (thread t's grains after those of
 * threads before it), with the bands of rows; then each thread places its grains, with their
 * boxes, centres and reach radii in cell order. A cell lists its grains in index order, as a
 * counting sort on one thread does.
 */
typedef struct bin_job {
    nv_world *w;
    int nx, ny, nsmall;
    double lox, loy, inv_c, skin_spec;
} bin_job;

static void bin_job_run(void *arg, int t)
{
    const bin_job *J = arg;
    nv_world *w = J->w;
    nv_grid *g = &w->grid;
    const int T = w->threads, nx = J->nx, ny = J->ny, ncell = nx * ny;
    int *count = g->fill + (size_t)t * ncell, *awk = g->tawake + (size_t)t * ncell;
    int *home = g->cell_of_small;
    for (int k = 0; k < ncell; ++k)
        count[k] = awk[k] = 0;
    int s0, s1;
    nv_split(J->nsmall, t, T, &s0, &s1);
    for (int s = s0; s < s1; ++s) {
        const int i = g->small[s];
        home[s] = cell_of(w->py[i], J->loy, J->inv_c, ny) * nx + cell_of(w->px[i], J->lox, J->inv_c, nx);
        count[home[s]]++;
        awk[home[s]] += !w->asleep[i];
    }
    nv_sync(w);
    if (t == 0) {
        int *start = g->cell_start;
        start[0] = 0;
        for (int k = 0; k < ncell; ++k) {
            int at = start[k], up = 0;
            for (int u = 0; u < T; ++u) {
                int *cu = g->fill + (size_t)u * ncell + k;
                const int m = *cu;
                *cu = at;
                at += m;
                up += g->tawake[(size_t)u * ncell + k];
            }
            start[k + 1] = at;
            g->awake[k] = up;
        }
        /* Bands of whole rows, about NV_BAND_GRAINS binned grains each. */
        int nbands = 0;
        for (int y = 0, band_start = 0; y < ny; ++y) {
            if (start[y * nx] - band_start >= NV_BAND_GRAINS) {
                ++nbands;
                band_start = start[y * nx];
            }
            g->row_band[y] = nbands;
        }
        g->nbands = nbands + 1;
    }
    nv_sync(w);
    const double *box = w->box;
    double *sb = g->sbox;
    int *e = g->entries;
    for (int s = s0; s < s1; ++s) {
        const int p = count[home[s]]++, i = g->small[s];
        e[p] = i;
        g->band[i] = g->row_band[home[s] / nx];
        double *o = sb + SB * p;
        for (int k = 0; k < 4; ++k)
            o[k] = box[4 * i + k];
        const nv_state *st = &w->state[i];
        o[4] = w->px[i];
        o[5] = w->py[i];
        o[6] = w->radius[i] + J->skin_spec +
               w->dt * (fabs(st->vx) + fabs(st->vy) + fabs(st->w) * w->radius[i]);
        o[7] = 0.0;
    }
}

int nv_find_pairs(nv_world *w)
{
    const int n = w->n;
    const double *box = w->box;
    nv_grid *g = &w->grid;
    double rmax = 0.0, ext = 0.0;
    for (int i = 0; i < n; ++i) {
        if (w->is_static[i])
            continue;
        const double *b = box + 4 * i;
        rmax = w->radius[i] > rmax ? w->radius[i] : rmax;
        const double e = b[2] - b[0] > b[3] - b[1] ? b[2] - b[0] : b[3] - b[1];
        ext = e > ext ? e : ext;
    }
    /*
     * Cells a little larger than one grain's reach (diameter, skin, speculative gap) leave room
     * for the distance it moves in a step; when grains move faster (a column falling) the cells
     * grow with their boxes, up to twice that size. Bodies whose box is larger than a cell (walls,
     * the odd very fast grain) are "large".
     */
    double c = w->def.cell_size;
    if (!(c > 0.0)) {
        c = 2.5 * rmax + 2.0 * w->def.polygon_radius + w->def.speculative_distance;
        c = ext > 2.0 * c ? 2.0 * c : (ext > c ? ext : c);
    }
    const double half = 0.5 * c;
    if (nv_grow_ints(&g->big, &g->cap_big, n) != SF_OK || nv_grow_ints(&g->small, &g->cap_small, n) != SF_OK)
        return SF_ERR_NOMEM;
    int nbig = 0, nsmall = 0;
    double lox = INFINITY, loy = INFINITY, hix = -INFINITY, hiy = -INFINITY;
    for (int i = 0; i < n; ++i) {
        const double *b = box + 4 * i;
        if (w->is_static[i] || b[2] - b[0] > c || b[3] - b[1] > c) {
            g->big[nbig++] = i;
            continue;
        }
        g->small[nsmall++] = i;
        const double x = w->px[i], y = w->py[i];
        lox = x < lox ? x : lox;
        loy = y < loy ? y : loy;
        hix = x > hix ? x : hix;
        hiy = y > hiy ? y : hiy;
    }
    int nx = 1, ny = 1;
    double inv_c = 1.0 / c;
    const double sx = hix - lox, sy = hiy - loy;
    if (nsmall > 0 && isfinite(sx) && isfinite(sy)) {
        /* A stray grain far from the rest must not make the grid huge: coarsen it instead. */
        const double limit = 2.0 * nsmall + 256.0;
        c = fmax(c, fmax(sx, sy) / limit);
        const double cells = (floor(sx / c) + 1.0) * (floor(sy / c) + 1.0);
        if (cells > limit)
            c *= sqrt(cells / limit) * 1.01;
        inv_c = 1.0 / c;
        nx = (int)floor(sx * inv_c) + 1;
        ny = (int)floor(sy * inv_c) + 1;
    }
    /* (Coordinates beyond double range leave one cell: slow, but only on the way to an error.) */
    const int ncell = nx * ny, T = w->threads;
    if (nv_grow_ints(&g->cell_start, &g->cap_cells, ncell + 1) != SF_OK ||
        nv_grow_ints(&g->fill, &g->cap_fill, T * ncell) != SF_OK ||
        nv_grow_ints(&g->tawake, &g->cap_tawake, T * ncell) != SF_OK ||
        nv_grow_ints(&g->entries, &g->cap_entries, nsmall) != SF_OK ||
        nv_grow_ints(&g->cell_of_small, &g->cap_cell_of_small, nsmall) != SF_OK ||
        nv_grow_ints(&g->awake, &g->cap_awake, ncell) != SF_OK ||
        nv_grow_ints(&g->row_band, &g->cap_row_band, ny) != SF_OK ||
        nv_grow_ints(&g->band, &g->cap_band, n) != SF_OK ||
        nv_grow_doubles(&g->sbox, &g->cap_sbox, SB * nsmall) != SF_OK)
        return SF_ERR_NOMEM;
    bin_job J = {w, nx, ny, nsmall, lox, loy, inv_c,
                 w->def.polygon_radius + 0.5 * w->def.speculative_distance};
    nv_run(w, bin_job_run, &J);
    int *start = g->cell_start, *e = g->entries, *awake = g->awake;
    double *sb = g->sbox;
    for (int s = 0; s < nbig; ++s)
        g->band[g->big[s]] = g->row_band[cell_of(w->py[g->big[s]], loy, inv_c, ny)];

    const grid_view view = {w, nx, ny, nbig, nsmall, start, e, awake, g->big, sb, box,
                            lox, loy, c, inv_c, half};
    nv_tick(w, NV_PH_GRID);
    int rc = all_grain_pairs(w, &view);
    if (rc != SF_OK)
        return rc;
    /* The large bodies' pairs follow, on one thread. */
    nv_clist out = nv_contact_list(w);
    rc = big_pairs(&view, &out);
    nv_set_contact_list(w, &out);
    nv_tick(w, NV_PH_WALLS);
    return rc;
}

static int big_pairs(const grid_view *v, nv_clist *out)
{
    const nv_world *w = v->w;
    const int nx = v->nx, ny = v->ny, nbig = v->nbig, nsmall = v->nsmall;
    const int *start = v->start, *e = v->e, *awake = v->awake;
    const double *sb = v->sb, *box = v->box;
    const double lox = v->lox, loy = v->loy, c = v->c, inv_c = v->inv_c, half = v->half;
    /* Large bodies against the grains in the cells their box can reach. */
    for (int t = 0; t < nbig; ++t) {
        const int i = v->big[t];
        const double *bi = box + 4 * i;
        const int still = nv_still(w, i);
        if (nsmall == 0 || bi[2] + half < lox || bi[0] - half > lox + nx * c ||
            bi[3] + half < loy || bi[1] - half > loy + ny * c)
            continue;
        const int x0 = cell_of(bi[0] - half, lox, inv_c, nx), x1 = cell_of(bi[2] + half, lox, inv_c, nx);
        const int y0 = cell_of(bi[1] - half, loy, inv_c, ny), y1 = cell_of(bi[3] + half, loy, inv_c, ny);
        for (int y = y0; y <= y1; ++y) {
            for (int x = x0; x <= x1; ++x) {
                const int kk = y * nx + x;
                if (still && awake[kk] == 0)
                    continue;
                for (int q = start[kk]; q < start[kk + 1]; ++q) {
                    if (overlap(bi, sb + SB * q)) {
                        const int rc = pair(w, out, i, e[q]);
                        if (rc != SF_OK)
                            return rc;
                    }
                }
            }
        }
    }
    /* Large bodies among themselves (few: walls and the odd fast grain). */
    for (int t = 0; t < nbig; ++t) {
        const int i = v->big[t];
        for (int u = t + 1; u < nbig; ++u) {
            const int j = v->big[u];
            if (nv_still(w, i) && nv_still(w, j))
                continue;
            if (overlap(box + 4 * i, box + 4 * j)) {
                const int rc = nv_collide_pair(w, out, i, j);
                if (rc != SF_OK)
                    return rc;
            }
        }
    }
    return SF_OK;
}
