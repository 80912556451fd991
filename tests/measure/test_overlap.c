/* Exact grain/cell overlap areas against independent references: GEOS (the geometry engine
 * behind Shapely) for polygons, adaptive quadrature of the chord length for disks. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#define GEOS_USE_ONLY_R_API
#include <geos_c.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_integration.h>
#include <math.h>

#include "siloflow/overlap.h"

typedef struct rng {
    uint64_t s;
} rng;

static double uniform(rng *g, double a, double b)
{
    uint64_t z = (g->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return a + (b - a) * ((double)(z >> 11) * 0x1.0p-53);
}

/* A random convex polygon: sorted angles on a circle, then a random linear map (which keeps
 * convexity) and a shift, so skinny, large and tiny shapes all occur. */
static int random_convex(rng *g, sf_vec2 *v, double cx, double cy)
{
    int n = 3 + (int)uniform(g, 0.0, SF_MAX_POLYGON_VERTICES - 2.0);
    if (n > SF_MAX_POLYGON_VERTICES)
        n = SF_MAX_POLYGON_VERTICES;
    double ang[SF_MAX_POLYGON_VERTICES];
    for (int i = 0; i < n; ++i)
        ang[i] = uniform(g, 0.0, 2.0 * M_PI);
    for (int i = 1; i < n; ++i) /* insertion sort */
        for (int j = i; j > 0 && ang[j] < ang[j - 1]; --j) {
            double t = ang[j];
            ang[j] = ang[j - 1];
            ang[j - 1] = t;
        }
    double a = uniform(g, 0.2, 1.5), b = uniform(g, -0.8, 0.8);
    double c = uniform(g, -0.8, 0.8), d = uniform(g, 0.2, 1.5);
    if (a * d - b * c < 0.05) { /* keep orientation counter-clockwise and non-degenerate */
        b = 0.0;
        c = 0.0;
    }
    for (int i = 0; i < n; ++i) {
        double x = cos(ang[i]), y = sin(ang[i]);
        v[i].x = cx + a * x + b * y;
        v[i].y = cy + c * x + d * y;
    }
    return n;
}

static GEOSGeometry *geos_polygon(GEOSContextHandle_t h, const sf_vec2 *v, int n)
{
    GEOSCoordSequence *cs = GEOSCoordSeq_create_r(h, (unsigned)n + 1, 2);
    for (int i = 0; i <= n; ++i)
        GEOSCoordSeq_setXY_r(h, cs, (unsigned)i, v[i % n].x, v[i % n].y);
    GEOSGeometry *ring = GEOSGeom_createLinearRing_r(h, cs);
    return GEOSGeom_createPolygon_r(h, ring, NULL, 0);
}

static double geos_overlap(GEOSContextHandle_t h, const GEOSGeometry *poly, sf_rect r)
{
    GEOSGeometry *box = GEOSGeom_createRectangle_r(h, r.x0, r.y0, r.x1, r.y1);
    GEOSGeometry *x = GEOSIntersection_r(h, poly, box);
    assert_non_null(x);
    double area = -1.0;
    assert_int_equal(GEOSArea_r(h, x, &area), 1);
    GEOSGeom_destroy_r(h, x);
    GEOSGeom_destroy_r(h, box);
    return area;
}

/* A rectangle that, relative to the bounding box [bx0, bx1] x [by0, by1], is chosen to
 * produce every relation: containing, contained, cutting one side, a corner, or disjoint. */
static sf_rect random_cell(rng *g, double bx0, double bx1, double by0, double by1)
{
    double w = bx1 - bx0, h = by1 - by0;
    sf_rect r;
    r.x0 = uniform(g, bx0 - 0.6 * w, bx1 + 0.1 * w);
    r.y0 = uniform(g, by0 - 0.6 * h, by1 + 0.1 * h);
    r.x1 = r.x0 + uniform(g, 0.05, 1.5) * w;
    r.y1 = r.y0 + uniform(g, 0.05, 1.5) * h;
    return r;
}

static void polygon_against_geos(void **state)
{
    (void)state;
    GEOSContextHandle_t h = GEOS_init_r();
    rng g = {12345};
    double worst = 0.0;
    int partial = 0;
    for (int k = 0; k < 3000; ++k) {
        sf_vec2 v[SF_MAX_POLYGON_VERTICES];
        /* positions like those of grains in a 20 d x 200 d silo with d = 1 m */
        int n = random_convex(&g, v, uniform(&g, -10.0, 10.0), uniform(&g, 0.0, 100.0));
        GEOSGeometry *p = geos_polygon(h, v, n);
        double bx0 = INFINITY, bx1 = -INFINITY, by0 = INFINITY, by1 = -INFINITY;
        for (int i = 0; i < n; ++i) {
            bx0 = fmin(bx0, v[i].x);
            bx1 = fmax(bx1, v[i].x);
            by0 = fmin(by0, v[i].y);
            by1 = fmax(by1, v[i].y);
        }
        for (int c = 0; c < 4; ++c) {
            sf_rect r = random_cell(&g, bx0, bx1, by0, by1);
            double ref = geos_overlap(h, p, r);
            double got = sf_overlap_polygon_rect(v, n, r);
            double full = fabs(sf_polygon_signed_area(v, n));
            if (ref > 1e-9 && ref < full - 1e-9)
                ++partial;
            double err = fabs(got - ref);
            if (err > worst)
                worst = err;
            if (err > 1e-12)
                fail_msg("polygon %d cell %d: %.17g vs GEOS %.17g", k, c, got, ref);
        }
        /* both orientations give the same area */
        sf_vec2 rev[SF_MAX_POLYGON_VERTICES];
        for (int i = 0; i < n; ++i)
            rev[i] = v[n - 1 - i];
        sf_rect r = random_cell(&g, bx0, bx1, by0, by1);
        assert_true(fabs(sf_overlap_polygon_rect(rev, n, r) - sf_overlap_polygon_rect(v, n, r)) <
                    1e-12);
        GEOSGeom_destroy_r(h, p);
    }
    /* the random cells really exercised the clipping, not just the in/out fast paths */
    assert_true(partial > 3000);
    GEOS_finish_r(h);
}

static void polygon_known_cases(void **state)
{
    (void)state;
    const sf_vec2 sq[4] = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
    assert_true(sf_overlap_polygon_rect(sq, 4, (sf_rect){-1, -1, 3, 3}) == 4.0);
    assert_true(sf_overlap_polygon_rect(sq, 4, (sf_rect){1, 1, 3, 3}) == 1.0);
    assert_true(sf_overlap_polygon_rect(sq, 4, (sf_rect){0.5, -1, 1.5, 3}) == 2.0);
    assert_true(sf_overlap_polygon_rect(sq, 4, (sf_rect){2, 0, 3, 2}) == 0.0); /* touching edge */
    assert_true(sf_overlap_polygon_rect(sq, 4, (sf_rect){5, 5, 6, 6}) == 0.0);
    assert_true(sf_overlap_polygon_rect(sq, 4, (sf_rect){1, 1, 1, 3}) == 0.0); /* empty cell */
    const sf_vec2 tri[3] = {{0, 0}, {1, 0}, {0, 1}};
    assert_true(fabs(sf_overlap_polygon_rect(tri, 3, (sf_rect){0, 0, 0.5, 0.5}) - 0.25) < 1e-15);
    assert_true(fabs(sf_overlap_polygon_rect(tri, 3, (sf_rect){0.5, 0, 1, 1}) - 0.125) < 1e-15);
    sf_vec2 out[SF_CLIP_MAX_VERTICES];
    assert_int_equal(sf_clip_convex_rect(tri, 2, (sf_rect){0, 0, 1, 1}, out), -1);
    assert_int_equal(sf_clip_convex_rect(tri, 3, (sf_rect){0.2, 0.2, 0.3, 0.3}, out), 4);
    assert_true(sf_overlap_polygon_rect(tri, 2, (sf_rect){0, 0, 1, 1}) == 0.0);
}

/* Reference for the disk: the length of the vertical chord inside [y0, y1], integrated over x
 * by adaptive Gauss-Kronrod with the kinks of the integrand as break points. */
typedef struct disk_case {
    double cx, cy, r;
    sf_rect cell;
} disk_case;

static double chord_in_cell(double x, void *p)
{
    const disk_case *d = p;
    double u = x - d->cx, q = d->r * d->r - u * u;
    if (q <= 0.0)
        return 0.0;
    double s = sqrt(q);
    double lo = fmax(d->cy - s, d->cell.y0), hi = fmin(d->cy + s, d->cell.y1);
    return hi > lo ? hi - lo : 0.0;
}

static double disk_reference(const disk_case *d)
{
    double a = fmax(d->cell.x0, d->cx - d->r), b = fmin(d->cell.x1, d->cx + d->r);
    if (!(b > a))
        return 0.0;
    double pts[8];
    size_t np = 0;
    pts[np++] = a;
    const double ys[2] = {d->cell.y0, d->cell.y1};
    double mid[4];
    size_t nm = 0;
    for (int k = 0; k < 2; ++k) {
        double v = ys[k] - d->cy;
        if (fabs(v) < d->r) {
            double w = sqrt(d->r * d->r - v * v);
            mid[nm++] = d->cx - w;
            mid[nm++] = d->cx + w;
        }
    }
    for (size_t i = 1; i < nm; ++i)
        for (size_t j = i; j > 0 && mid[j] < mid[j - 1]; --j) {
            double t = mid[j];
            mid[j] = mid[j - 1];
            mid[j - 1] = t;
        }
    for (size_t i = 0; i < nm; ++i)
        if (mid[i] > pts[np - 1] && mid[i] < b)
            pts[np++] = mid[i];
    pts[np++] = b;
    gsl_integration_workspace *ws = gsl_integration_workspace_alloc(1000);
    gsl_function f = {chord_in_cell, (void *)d};
    double result = 0.0, err = 0.0;
    gsl_error_handler_t *old = gsl_set_error_handler_off();
    int st = gsl_integration_qagp(&f, pts, np, 1e-15, 1e-14, 1000, ws, &result, &err);
    gsl_set_error_handler(old);
    assert_true(st == GSL_SUCCESS || st == GSL_EROUND);
    gsl_integration_workspace_free(ws);
    return result;
}

static void disk_against_integration(void **state)
{
    (void)state;
    rng g = {777};
    int partial = 0;
    for (int k = 0; k < 4000; ++k) {
        disk_case d;
        d.r = uniform(&g, 0.05, 2.0);
        d.cx = uniform(&g, -10.0, 10.0);
        d.cy = uniform(&g, 0.0, 100.0);
        d.cell = random_cell(&g, d.cx - d.r, d.cx + d.r, d.cy - d.r, d.cy + d.r);
        double ref = disk_reference(&d);
        double got = sf_overlap_disk_rect((sf_vec2){d.cx, d.cy}, d.r, d.cell);
        if (ref > 1e-9 && ref < M_PI * d.r * d.r - 1e-9)
            ++partial;
        if (fabs(got - ref) > 1e-11 * fmax(1.0, d.r * d.r))
            fail_msg("disk %d: %.17g vs quadrature %.17g", k, got, ref);
    }
    assert_true(partial > 2000);
}

static void disk_known_cases(void **state)
{
    (void)state;
    const double r = 0.5, full = M_PI * r * r;
    const sf_vec2 c = {3.0, 7.0};
    assert_true(sf_overlap_disk_rect(c, r, (sf_rect){2, 6, 4, 8}) == full);      /* inside */
    assert_true(sf_overlap_disk_rect(c, r, (sf_rect){4, 6, 5, 8}) == 0.0);       /* outside */
    assert_true(sf_overlap_disk_rect(c, r, (sf_rect){3.5, 6, 5, 8}) == 0.0);     /* tangent */
    assert_true(fabs(sf_overlap_disk_rect(c, r, (sf_rect){3, 6, 4, 8}) - full / 2) < 1e-15);
    assert_true(fabs(sf_overlap_disk_rect(c, r, (sf_rect){3, 7, 4, 8}) - full / 4) < 1e-15);
    assert_true(fabs(sf_overlap_disk_rect(c, r, (sf_rect){2, 6, 3, 7}) - full / 4) < 1e-15);
    /* a cell inside the disk is covered whole */
    assert_true(fabs(sf_overlap_disk_rect(c, r, (sf_rect){2.9, 6.9, 3.1, 7.1}) - 0.04) < 1e-15);
    /* the circular segment cut by x = 3.25: r^2 acos(h/r) - h sqrt(r^2 - h^2) */
    double h = 0.25, seg = r * r * acos(h / r) - h * sqrt(r * r - h * h);
    assert_true(fabs(sf_overlap_disk_rect(c, r, (sf_rect){3.25, 0, 9, 9}) - seg) < 1e-15);
    assert_true(sf_overlap_disk_rect(c, 0.0, (sf_rect){0, 0, 9, 9}) == 0.0);
    assert_true(sf_overlap_disk_rect(c, r, (sf_rect){4, 6, 3, 8}) == 0.0);
}

/* A second, cruder, independent reference: GEOS intersecting a 16384-gon inscribed in the
 * disk. The polygon misses the disk area by about (2 pi^2 / 3) / n^2 of it, less in a cell. */
static void disk_against_geos_polygon(void **state)
{
    (void)state;
    GEOSContextHandle_t h = GEOS_init_r();
    rng g = {99};
    const int n = 16384;
    const double r = 0.5;
    GEOSCoordSequence *cs = GEOSCoordSeq_create_r(h, (unsigned)n + 1, 2);
    for (int i = 0; i <= n; ++i) {
        double t = 2.0 * M_PI * (double)(i % n) / n;
        GEOSCoordSeq_setXY_r(h, cs, (unsigned)i, r * cos(t), r * sin(t));
    }
    GEOSGeometry *disk = GEOSGeom_createPolygon_r(h, GEOSGeom_createLinearRing_r(h, cs), NULL, 0);
    const double bound = 2.0 * M_PI * M_PI / 3.0 / ((double)n * n) * M_PI * r * r;
    for (int k = 0; k < 40; ++k) {
        sf_rect cell = random_cell(&g, -r, r, -r, r);
        double ref = geos_overlap(h, disk, cell);
        double got = sf_overlap_disk_rect((sf_vec2){0, 0}, r, cell);
        assert_true(got >= ref - 1e-13);
        assert_true(got - ref <= bound + 1e-13);
    }
    GEOSGeom_destroy_r(h, disk);
    GEOS_finish_r(h);
}

/* The grid forms give the per-cell areas of the one-cell functions (GEOS- and quadrature-
 * checked above) for grids of any spacing, lines beyond the grain and empty cells included. */
static void grids_match_cells(void **state)
{
    (void)state;
    rng g = {4242};
    for (int k = 0; k < 1500; ++k) {
        int nx = 2 + (int)uniform(&g, 0.0, 5.0), ny = 2 + (int)uniform(&g, 0.0, 5.0);
        double cx = uniform(&g, -10.0, 10.0), cy = uniform(&g, 0.0, 100.0);
        double xs[8], ys[8], areas[64];
        xs[0] = cx - uniform(&g, -0.5, 1.5);
        ys[0] = cy - uniform(&g, -0.5, 1.5);
        for (int i = 1; i < nx; ++i) /* now and then a zero-width column */
            xs[i] = xs[i - 1] + (uniform(&g, 0, 1) < 0.1 ? 0.0 : uniform(&g, 0.05, 1.2));
        for (int j = 1; j < ny; ++j)
            ys[j] = ys[j - 1] + (uniform(&g, 0, 1) < 0.1 ? 0.0 : uniform(&g, 0.05, 1.2));
        sf_vec2 v[SF_MAX_POLYGON_VERTICES];
        int n = 0;
        double r = uniform(&g, 0.1, 1.5);
        bool disk = k % 2 == 0;
        if (disk)
            assert_int_equal(sf_overlap_disk_grid((sf_vec2){cx, cy}, r, xs, nx, ys, ny, areas), 0);
        else {
            n = random_convex(&g, v, cx, cy);
            assert_int_equal(sf_overlap_polygon_grid(v, n, xs, nx, ys, ny, areas), 0);
        }
        for (int j = 0; j + 1 < ny; ++j)
            for (int i = 0; i + 1 < nx; ++i) {
                sf_rect cell = {xs[i], ys[j], xs[i + 1], ys[j + 1]};
                double want = disk ? sf_overlap_disk_rect((sf_vec2){cx, cy}, r, cell)
                                   : sf_overlap_polygon_rect(v, n, cell);
                double got = areas[j * (nx - 1) + i];
                if (fabs(got - want) > 1e-13)
                    fail_msg("case %d cell (%d, %d): grid %.17g, cell %.17g", k, i, j, got, want);
            }
    }
    double xs[3] = {0, 1, 0.5}, ys[2] = {0, 1}, a[4];
    sf_vec2 tri[3] = {{0, 0}, {1, 0}, {0, 1}};
    assert_int_equal(sf_overlap_disk_grid((sf_vec2){0, 0}, 1.0, xs, 3, ys, 2, a), -1);
    assert_int_equal(sf_overlap_polygon_grid(tri, 3, xs, 3, ys, 2, a), -1);
    assert_int_equal(sf_overlap_polygon_grid(tri, 3, xs, 1, ys, 2, a), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(polygon_against_geos),   cmocka_unit_test(polygon_known_cases),
        cmocka_unit_test(disk_against_integration), cmocka_unit_test(disk_known_cases),
        cmocka_unit_test(disk_against_geos_polygon), cmocka_unit_test(grids_match_cells),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
