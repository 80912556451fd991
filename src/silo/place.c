/* Random placement of grains without overlap: a seeded PRNG, exact shape tests, a cell grid. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "place.h"

/* ---- PRNG: xoshiro256** (Blackman and Vigna), state filled by splitmix64 from the seed ---- */

static uint64_t splitmix64(uint64_t *x)
{
    uint64_t z = (*x += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

void sf_rng_seed(sf_rng *r, uint64_t seed)
{
    uint64_t x = seed;
    for (int i = 0; i < 4; ++i)
        r->s[i] = splitmix64(&x);
}

static uint64_t rotl(uint64_t x, int k)
{
    return (x << k) | (x >> (64 - k));
}

uint64_t sf_rng_next(sf_rng *r)
{
    uint64_t *s = r->s;
    const uint64_t result = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return result;
}

double sf_rng_uniform(sf_rng *r)
{
    return (double)(sf_rng_next(r) >> 11) * 0x1.0p-53;
}

/* ---- exact shape tests ---- */

bool sf_disks_closer(sf_vec2 a, double ra, sf_vec2 b, double rb, double gap)
{
    const double dx = b.x - a.x, dy = b.y - a.y, s = ra + rb + gap;
    return dx * dx + dy * dy < s * s;
}

/* Largest signed distance of polygon b from the edge lines of polygon a (SAT over a's normals). */
static double max_edge_separation(const sf_vec2 *a, int na, const sf_vec2 *b, int nb)
{
    double best = -INFINITY;
    for (int i = 0; i < na; ++i) {
        const sf_vec2 p = a[i], q = a[(i + 1) % na];
        double nx = q.y - p.y, ny = p.x - q.x; /* outward for counter-clockwise winding */
        const double len = hypot(nx, ny);
        nx /= len;
        ny /= len;
        double smin = INFINITY;
        for (int j = 0; j < nb; ++j) {
            const double s = (b[j].x - p.x) * nx + (b[j].y - p.y) * ny;
            if (s < smin)
                smin = s;
        }
        if (smin > best)
            best = smin;
    }
    return best;
}

/*
 * Two convex polygons overlap exactly when no edge normal of either separates them (separating
 * axis theorem). With gap > 0 the axis separation is a lower bound of the true distance, so the
 * test may call a pair "closer" that is in fact a little farther: safe for placement.
 */
bool sf_polygons_closer(const sf_vec2 *a, int na, const sf_vec2 *b, int nb, double gap)
{
    if (max_edge_separation(a, na, b, nb) >= gap)
        return false;
    if (max_edge_separation(b, nb, a, na) >= gap)
        return false;
    return true;
}

bool sf_disk_polygon_closer(sf_vec2 c, double r, const sf_vec2 *p, int n, double gap)
{
    /* Distance from the centre to the polygon: 0 inside, else to the nearest edge. */
    bool inside = true;
    double best = INFINITY;
    for (int i = 0; i < n; ++i) {
        const sf_vec2 a = p[i], b = p[(i + 1) % n];
        const double ex = b.x - a.x, ey = b.y - a.y;
        const double wx = c.x - a.x, wy = c.y - a.y;
        if (ex * wy - ey * wx < 0.0)
            inside = false;
        double t = (wx * ex + wy * ey) / (ex * ex + ey * ey);
        t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
        const double dx = wx - t * ex, dy = wy - t * ey;
        const double d2 = dx * dx + dy * dy;
        if (d2 < best)
            best = d2;
    }
    if (inside)
        return true;
    return sqrt(best) < r + gap;
}

/* ---- placement ---- */

int sf_place_grains(const sf_place_spec *spec, sf_vec2 *pos, double *angle, char *msg,
                    size_t msg_len)
{
    const sf_grain_geometry *g = spec->geom;
    const int n = spec->count;
    const double R = g->circumradius, gap = spec->gap, wgap = spec->wall_gap;
    const double cell = 2.0 * R + gap;
    const double x0 = spec->x_min, x1 = spec->x_max, y0 = spec->y_min, y1 = spec->y_max;
    const int nx = (int)ceil((x1 - x0) / cell) + 1, ny = (int)ceil((y1 - y0) / cell) + 1;
    int *head = malloc((size_t)nx * (size_t)ny * sizeof *head);
    int *next = malloc((size_t)n * sizeof *next);
    if (!head || !next) {
        free(head);
        free(next);
        if (msg && msg_len)
            snprintf(msg, msg_len, "out of memory placing %d grains", n);
        return SF_ERR_NOMEM;
    }
    for (int i = 0; i < nx * ny; ++i)
        head[i] = -1;

    sf_rng rng;
    sf_rng_seed(&rng, spec->seed);

    int rc = SF_OK;
    for (int i = 0; i < n && rc == SF_OK; ++i) {
        bool placed = false;
        for (long attempt = 0; attempt < spec->max_attempts && !placed; ++attempt) {
            const double a = 2.0 * M_PI * sf_rng_uniform(&rng);
            const double ux = sf_rng_uniform(&rng), uy = sf_rng_uniform(&rng);
            /* The shape's own extent at this angle keeps it inside the box exactly. */
            sf_vec2 lo, hi;
            sf_grain_bounds(g, a, &lo, &hi);
            const double cx_lo = x0 + wgap - lo.x, cx_hi = x1 - wgap - hi.x;
            const double cy_lo = y0 + wgap - lo.y, cy_hi = y1 - hi.y;
            if (!(cx_hi > cx_lo) || !(cy_hi > cy_lo))
                continue;
            const sf_vec2 c = {cx_lo + ux * (cx_hi - cx_lo), cy_lo + uy * (cy_hi - cy_lo)};
            int ix = (int)floor((c.x - x0) / cell), iy = (int)floor((c.y - y0) / cell);
            ix = ix < 0 ? 0 : (ix >= nx ? nx - 1 : ix);
            iy = iy < 0 ? 0 : (iy >= ny ? ny - 1 : iy);
            bool clash = false;
            for (int jy = iy - 1; jy <= iy + 1 && !clash; ++jy) {
                if (jy < 0 || jy >= ny)
                    continue;
                for (int jx = ix - 1; jx <= ix + 1 && !clash; ++jx) {
                    if (jx < 0 || jx >= nx)
                        continue;
                    for (int j = head[jy * nx + jx]; j >= 0 && !clash; j = next[j])
                        clash = sf_grains_closer(g, c, a, pos[j], angle[j], gap);
                }
            }
            if (clash)
                continue;
            pos[i] = c;
            angle[i] = a;
            next[i] = head[iy * nx + ix];
            head[iy * nx + ix] = i;
            placed = true;
        }
        if (!placed) {
            if (msg && msg_len) {
                const double u = spec->unit > 0.0 ? spec->unit : 1.0;
                snprintf(msg, msg_len,
                         "could not place grain %d of grains.count = %d (%s, circumdiameter %.4g "
                         "d) without overlap in the silo.width x silo.height = %g x %g column "
                         "after %ld random attempts (%d placed, covering %.3g of it); lower "
                         "grains.count or raise silo.height",
                         i + 1, n, sf_grain_kind_name(g->sides), 2.0 * R / u, (x1 - x0) / u,
                         (y1 - y0) / u, spec->max_attempts, i,
                         i * g->area / ((x1 - x0) * (y1 - y0)));
            }
            rc = SF_ERR_INVALID;
        }
    }
    free(head);
    free(next);
    return rc;
}
