/* Random placement: exact non-overlap checked independently, inside the box, seeded. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "silo/place.h"

static void world_vertices(const sf_grain_geometry *g, sf_vec2 c, double a, sf_vec2 *out)
{
    sf_grain_polygon_vertices(g, a, out);
    for (int k = 0; k < g->sides; ++k) {
        out[k].x += c.x;
        out[k].y += c.y;
    }
}

/* Independent of the separating-axis code: two convex polygons overlap iff an edge of one
 * properly crosses an edge of the other, or a vertex of one lies inside the other. */
static double cross3(sf_vec2 o, sf_vec2 a, sf_vec2 b)
{
    return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}

static bool inside(sf_vec2 p, const sf_vec2 *v, int n)
{
    for (int k = 0; k < n; ++k)
        if (cross3(v[k], v[(k + 1) % n], p) <= 0.0)
            return false;
    return true;
}

static bool polygons_overlap(const sf_vec2 *a, const sf_vec2 *b, int n)
{
    for (int i = 0; i < n; ++i) {
        if (inside(a[i], b, n) || inside(b[i], a, n))
            return true;
        for (int j = 0; j < n; ++j) {
            const sf_vec2 p = a[i], q = a[(i + 1) % n], r = b[j], s = b[(j + 1) % n];
            const double d1 = cross3(p, q, r), d2 = cross3(p, q, s);
            const double d3 = cross3(r, s, p), d4 = cross3(r, s, q);
            if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) &&
                ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
                return true;
        }
    }
    return false;
}

typedef struct placed {
    sf_grain_geometry g;
    sf_place_spec spec;
    sf_vec2 *pos;
    double *ang;
} placed;

static int place(placed *p, int sides, int count, double w, double h, uint64_t seed, double gap)
{
    sf_grain_geometry_make(sides, SF_MATCH_AREA, 1.0, &p->g);
    p->spec = (sf_place_spec){.geom = &p->g,
                              .count = count,
                              .x_min = -0.5 * w,
                              .x_max = 0.5 * w,
                              .y_min = 0.0,
                              .y_max = h,
                              .gap = gap,
                              .wall_gap = 0.5 * gap,
                              .seed = seed,
                              .max_attempts = 100000};
    p->pos = malloc((size_t)count * sizeof *p->pos);
    p->ang = malloc((size_t)count * sizeof *p->ang);
    char msg[512];
    return sf_place_grains(&p->spec, p->pos, p->ang, msg, sizeof msg);
}

static void release(placed *p)
{
    free(p->pos);
    free(p->ang);
}

static void check_placement(const placed *p)
{
    const int n = p->spec.count, sides = p->g.sides;
    const double r = p->g.circumradius;
    sf_vec2 va[SF_MAX_POLYGON_VERTICES], vb[SF_MAX_POLYGON_VERTICES];
    for (int i = 0; i < n; ++i) {
        /* inside the box, the shape itself (every vertex, or the whole disk) */
        if (sides == 0) {
            assert_true(p->pos[i].x - r >= p->spec.x_min && p->pos[i].x + r <= p->spec.x_max);
            assert_true(p->pos[i].y - r >= p->spec.y_min && p->pos[i].y + r <= p->spec.y_max);
        } else {
            world_vertices(&p->g, p->pos[i], p->ang[i], va);
            for (int k = 0; k < sides; ++k) {
                assert_true(va[k].x >= p->spec.x_min + p->spec.wall_gap &&
                            va[k].x <= p->spec.x_max - p->spec.wall_gap);
                assert_true(va[k].y >= p->spec.y_min + p->spec.wall_gap &&
                            va[k].y <= p->spec.y_max);
            }
        }
        for (int j = 0; j < i; ++j) {
            const double dx = p->pos[i].x - p->pos[j].x, dy = p->pos[i].y - p->pos[j].y;
            if (dx * dx + dy * dy >= 4.0 * r * r)
                continue;
            if (sides == 0) {
                assert_true(dx * dx + dy * dy >= 4.0 * r * r);
            } else {
                world_vertices(&p->g, p->pos[i], p->ang[i], va);
                world_vertices(&p->g, p->pos[j], p->ang[j], vb);
                if (polygons_overlap(va, vb, sides)) {
                    print_error("grains %d and %d overlap\n", i, j);
                    fail();
                }
            }
        }
    }
}

static void test_no_overlap_inside_box(void **state)
{
    (void)state;
    const int shapes[] = {0, 3, 4, 5, 6, 12};
    for (size_t s = 0; s < sizeof shapes / sizeof shapes[0]; ++s) {
        placed p;
        /* the paper's column: 2000 grains in 20 d x 200 d */
        assert_int_equal(place(&p, shapes[s], 2000, 20.0, 200.0, 7, 0.0), SF_OK);
        check_placement(&p);
        release(&p);
    }
}

static void test_dense_polygons_with_gap(void **state)
{
    (void)state;
    /* a little denser than the paper (covered fraction 0.41), with the skin gap the silo uses */
    placed p;
    assert_int_equal(place(&p, 3, 1050, 10.0, 200.0, 3, 0.02), SF_OK);
    check_placement(&p);
    /* with a gap, neighbours keep at least that distance along some separating axis */
    sf_vec2 va[3], vb[3];
    for (int i = 0; i < p.spec.count; ++i)
        for (int j = 0; j < i; ++j) {
            world_vertices(&p.g, p.pos[i], p.ang[i], va);
            world_vertices(&p.g, p.pos[j], p.ang[j], vb);
            assert_false(sf_polygons_closer(va, 3, vb, 3, 0.02));
        }
    release(&p);
}

static void test_deterministic_for_a_seed(void **state)
{
    (void)state;
    placed a, b, c;
    assert_int_equal(place(&a, 6, 500, 20.0, 60.0, 42, 0.0), SF_OK);
    assert_int_equal(place(&b, 6, 500, 20.0, 60.0, 42, 0.0), SF_OK);
    assert_int_equal(place(&c, 6, 500, 20.0, 60.0, 43, 0.0), SF_OK);
    assert_memory_equal(a.pos, b.pos, 500 * sizeof *a.pos);
    assert_memory_equal(a.ang, b.ang, 500 * sizeof *a.ang);
    int same = 0;
    for (int i = 0; i < 500; ++i)
        same += a.pos[i].x == c.pos[i].x && a.pos[i].y == c.pos[i].y;
    assert_int_equal(same, 0);
    release(&a);
    release(&b);
    release(&c);
}

static void test_too_many_grains_fail_clearly(void **state)
{
    (void)state;
    sf_grain_geometry g;
    sf_grain_geometry_make(0, SF_MATCH_AREA, 1.0, &g);
    /* 60 disks cannot fit in a 5 x 10 box (covered fraction 0.94) */
    sf_place_spec spec = {.geom = &g,
                          .count = 60,
                          .x_min = -2.5,
                          .x_max = 2.5,
                          .y_min = 0,
                          .y_max = 10,
                          .seed = 1,
                          .max_attempts = 2000};
    sf_vec2 pos[60];
    double ang[60];
    char msg[512] = "";
    assert_int_equal(sf_place_grains(&spec, pos, ang, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "grains.count = 60"));
    assert_non_null(strstr(msg, "silo.height"));
}

static void test_shape_tests(void **state)
{
    (void)state;
    const sf_vec2 sq[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    sf_vec2 other[4];
    for (int k = 0; k < 4; ++k)
        other[k] = (sf_vec2){sq[k].x + 1.001, sq[k].y + 0.5};
    assert_false(sf_polygons_closer(sq, 4, other, 4, 0.0));
    assert_true(sf_polygons_closer(sq, 4, other, 4, 0.01));
    for (int k = 0; k < 4; ++k)
        other[k].x -= 0.002;
    assert_true(sf_polygons_closer(sq, 4, other, 4, 0.0));
    /* a disk off a corner: the edge normals alone would call this an overlap */
    const double off = 0.5 / sqrt(2.0) + 0.01; /* distance 0.5 + 0.0141 from the corner */
    assert_false(sf_disk_polygon_closer((sf_vec2){1 + off, 1 + off}, 0.5, sq, 4, 0.0));
    assert_true(sf_disk_polygon_closer((sf_vec2){1 + off, 1 + off}, 0.5, sq, 4, 0.02));
    assert_true(sf_disk_polygon_closer((sf_vec2){0.5, 0.5}, 0.1, sq, 4, 0.0)); /* inside */
    assert_true(sf_disk_polygon_closer((sf_vec2){1.4, 0.5}, 0.5, sq, 4, 0.0));
    assert_false(sf_disk_polygon_closer((sf_vec2){1.6, 0.5}, 0.5, sq, 4, 0.0));
    assert_true(sf_disks_closer((sf_vec2){0, 0}, 0.5, (sf_vec2){0.99, 0}, 0.5, 0.0));
    assert_false(sf_disks_closer((sf_vec2){0, 0}, 0.5, (sf_vec2){1.01, 0}, 0.5, 0.0));
}

static void test_rng(void **state)
{
    (void)state;
    sf_rng a, b;
    sf_rng_seed(&a, 5);
    sf_rng_seed(&b, 5);
    const int n = 200000;
    double sum = 0.0, sum2 = 0.0;
    for (int i = 0; i < n; ++i) {
        const double u = sf_rng_uniform(&a);
        assert_true(u >= 0.0 && u < 1.0);
        assert_true(u == sf_rng_uniform(&b));
        sum += u;
        sum2 += u * u;
    }
    /* mean 1/2 and variance 1/12 within 5 standard errors */
    assert_true(fabs(sum / n - 0.5) < 5.0 * sqrt(1.0 / 12.0 / n));
    assert_true(fabs(sum2 / n - sum * sum / ((double)n * n) - 1.0 / 12.0) < 5.0 * 0.0745 / sqrt(n));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_no_overlap_inside_box),
        cmocka_unit_test(test_dense_polygons_with_gap),
        cmocka_unit_test(test_deterministic_for_a_seed),
        cmocka_unit_test(test_too_many_grains_fail_clearly),
        cmocka_unit_test(test_shape_tests),
        cmocka_unit_test(test_rng),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
