/* Grain size matching against the regular-polygon closed forms, and the silo definition. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "siloflow/silo.h"

#define assert_close(a, b, tol)                                                                    \
    do {                                                                                           \
        const double a_ = (a), b_ = (b), t_ = (tol);                                               \
        if (!(fabs(a_ - b_) <= t_)) {                                                              \
            print_error("%s = %.17g, %s = %.17g, differ by %.3g > %.3g\n", #a, a_, #b, b_,         \
                        fabs(a_ - b_), t_);                                                        \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

static const sf_size_match all_matches[] = {SF_MATCH_AREA, SF_MATCH_CIRCUMRADIUS,
                                            SF_MATCH_PERIMETER, SF_MATCH_SIDE, SF_MATCH_INRADIUS};

static void test_polygons_match_the_disk(void **state)
{
    (void)state;
    const double ds[] = {1.0, 2.5};
    for (int di = 0; di < 2; ++di) {
        const double d = ds[di], tol = 1e-12 * d * d;
        for (int n = 3; n <= 8; ++n) {
            for (size_t m = 0; m < 5; ++m) {
                sf_grain_geometry g;
                assert_int_equal(sf_grain_geometry_make(n, all_matches[m], d, &g), SF_OK);
                assert_int_equal(g.sides, n);
                const double R = g.circumradius;
                /* the closed forms of a regular n-gon of circumradius R */
                assert_close(g.area, 0.5 * n * R * R * sin(2.0 * M_PI / n), tol);
                assert_close(g.side, 2.0 * R * sin(M_PI / n), tol);
                assert_close(g.perimeter, n * g.side, tol);
                assert_close(g.inradius, R * cos(M_PI / n), tol);
                /* and the matched quantity is the disk's */
                switch (all_matches[m]) {
                case SF_MATCH_AREA:
                    assert_close(g.area, M_PI * d * d / 4.0, tol);
                    break;
                case SF_MATCH_CIRCUMRADIUS:
                    assert_close(R, d / 2.0, tol);
                    break;
                case SF_MATCH_PERIMETER:
                    assert_close(g.perimeter, M_PI * d, tol);
                    break;
                case SF_MATCH_SIDE:
                    assert_close(g.side, d, tol);
                    break;
                case SF_MATCH_INRADIUS:
                    assert_close(g.inradius, d / 2.0, tol);
                    break;
                case SF_MATCH_COUNT:
                    fail();
                }
            }
        }
    }
}

static void test_equal_area_ratios(void **state)
{
    (void)state;
    /* equal-area diameter over circumdiameter, as tabulated for the paper's shapes */
    const double expected[] = {0.643, 0.798, 0.870, 0.909};
    for (int n = 3; n <= 6; ++n) {
        sf_grain_geometry g;
        assert_int_equal(sf_grain_geometry_make(n, SF_MATCH_AREA, 1.0, &g), SF_OK);
        assert_close(1.0 / (2.0 * g.circumradius), expected[n - 3], 0.0005);
    }
}

static void test_ordering_of_sizes(void **state)
{
    (void)state;
    /* Inequalities that hold for every n: the circumradius-matched polygon is inscribed in the
     * disk and the inradius-matched one circumscribes it; at equal perimeter a polygon has
     * less area than the disk (isoperimetric inequality), so the area-matched one is larger. */
    for (int n = 3; n <= 8; ++n) {
        sf_grain_geometry c, a, p, i;
        sf_grain_geometry_make(n, SF_MATCH_CIRCUMRADIUS, 1.0, &c);
        sf_grain_geometry_make(n, SF_MATCH_AREA, 1.0, &a);
        sf_grain_geometry_make(n, SF_MATCH_PERIMETER, 1.0, &p);
        sf_grain_geometry_make(n, SF_MATCH_INRADIUS, 1.0, &i);
        assert_true(c.circumradius < p.circumradius);
        assert_true(p.circumradius < a.circumradius);
        assert_true(a.circumradius < i.circumradius);
    }
}

static void test_disk(void **state)
{
    (void)state;
    for (size_t m = 0; m < 5; ++m) {
        sf_grain_geometry g;
        assert_int_equal(sf_grain_geometry_make(0, all_matches[m], 2.0, &g), SF_OK);
        assert_int_equal(g.sides, 0);
        assert_close(g.circumradius, 1.0, 0.0);
        assert_close(g.inradius, 1.0, 0.0);
        assert_close(g.area, M_PI, 1e-15);
        assert_close(g.perimeter, 2.0 * M_PI, 1e-15);
        sf_vec2 v[4];
        assert_int_equal(sf_grain_polygon_vertices(&g, 0.0, v), 0);
    }
}

static void test_vertices(void **state)
{
    (void)state;
    for (int n = 3; n <= 64; ++n) {
        sf_grain_geometry g;
        assert_int_equal(sf_grain_geometry_make(n, SF_MATCH_AREA, 1.0, &g), SF_OK);
        sf_vec2 v[SF_MAX_POLYGON_VERTICES];
        assert_int_equal(sf_grain_polygon_vertices(&g, 0.0, v), n);
        double area = 0.0, cx = 0.0, cy = 0.0;
        for (int k = 0; k < n; ++k) {
            const sf_vec2 a = v[k], b = v[(k + 1) % n], c = v[(k + 2) % n];
            assert_close(hypot(a.x, a.y), g.circumradius, 1e-12);
            assert_close(hypot(b.x - a.x, b.y - a.y), g.side, 1e-12);
            assert_true((b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x) > 0.0); /* CCW */
            area += 0.5 * (a.x * b.y - b.x * a.y);
            cx += a.x;
            cy += a.y;
        }
        assert_close(area, g.area, 1e-12);
        assert_close(cx / n, 0.0, 1e-12);
        assert_close(cy / n, 0.0, 1e-12);
        /* angle 0: edge 0-1 horizontal at the bottom, at -inradius */
        assert_close(v[0].y, v[1].y, 1e-12);
        assert_close(v[0].y, -g.inradius, 1e-12);
    }
}

static void test_geometry_bad_input(void **state)
{
    (void)state;
    sf_grain_geometry g;
    const int bad_sides[] = {-1, 1, 2, SF_MAX_POLYGON_VERTICES + 1};
    for (size_t i = 0; i < 4; ++i)
        assert_int_equal(sf_grain_geometry_make(bad_sides[i], SF_MATCH_AREA, 1.0, &g),
                         SF_ERR_INVALID);
    assert_int_equal(sf_grain_geometry_make(3, SF_MATCH_AREA, 0.0, &g), SF_ERR_INVALID);
    assert_int_equal(sf_grain_geometry_make(3, SF_MATCH_AREA, -1.0, &g), SF_ERR_INVALID);
    assert_int_equal(sf_grain_geometry_make(3, SF_MATCH_AREA, NAN, &g), SF_ERR_INVALID);
    assert_int_equal(sf_grain_geometry_make(3, (sf_size_match)99, 1.0, &g), SF_ERR_INVALID);
    assert_int_equal(sf_grain_geometry_make(3, SF_MATCH_AREA, 1.0, NULL), SF_ERR_INVALID);
}

static void test_names(void **state)
{
    (void)state;
    for (size_t m = 0; m < 5; ++m) {
        sf_size_match back;
        assert_int_equal(sf_size_match_parse(sf_size_match_name(all_matches[m]), &back), SF_OK);
        assert_int_equal(back, all_matches[m]);
    }
    sf_size_match x;
    assert_int_equal(sf_size_match_parse("apothem", &x), SF_OK);
    assert_int_equal(x, SF_MATCH_INRADIUS);
    assert_int_equal(sf_size_match_parse("diameter", &x), SF_ERR_INVALID);
    assert_int_equal(sf_size_match_parse(NULL, &x), SF_ERR_INVALID);
    assert_string_equal(sf_grain_kind_name(0), "disk");
    assert_string_equal(sf_grain_kind_name(3), "triangle");
    assert_string_equal(sf_grain_kind_name(6), "hexagon");
    assert_string_equal(sf_grain_kind_name(12), "polygon");
    /* The shape table: every named shape with a fixed side count is the kind of that count,
     * and its geometry can be made. */
    int named = 0;
    for (int k = 0; sf_grain_shape_names[k]; ++k, ++named) {
        assert_string_equal(sf_grain_shape_name(k), sf_grain_shape_names[k]);
        const int n = sf_grain_shape_sides(k);
        if (n < 0) {
            assert_string_equal(sf_grain_shape_names[k], "polygon");
            continue;
        }
        assert_string_equal(sf_grain_kind_name(n), sf_grain_shape_names[k]);
        sf_grain_geometry g;
        assert_int_equal(sf_grain_geometry_make(n, SF_MATCH_AREA, 1.0, &g), SF_OK);
        assert_int_equal(g.sides, n);
    }
    assert_int_equal(named, SF_GRAIN_SHAPE_COUNT);
    assert_string_equal(sf_grain_shape_name(SF_GRAIN_SHAPE_COUNT), "unknown");
    assert_string_equal(sf_grain_kind_name(7), "heptagon");
    int matches = 0;
    while (sf_size_match_names[matches])
        matches++;
    assert_int_equal(matches, SF_MATCH_COUNT);
    assert_string_equal(sf_end_reason_name(SF_END_CLOGGED), "clogged");
    assert_string_equal(sf_end_reason_name(SF_END_COMPLETED), "completed");
    assert_string_equal(sf_end_reason_name(SF_END_TIME_LIMIT), "time_limit");
}

static void test_defaults_are_the_paper(void **state)
{
    (void)state;
    const sf_silo_def d = sf_default_silo_def();
    assert_close(d.d, 1.0, 0.0);
    assert_close(d.width, 20.0, 0.0);
    assert_close(d.height, 200.0, 0.0);
    assert_close(d.aperture, 10.0, 0.0);
    assert_int_equal(d.grain_count, 2000);
    assert_int_equal(d.sides, 0);
    assert_int_equal(d.size_match, SF_MATCH_AREA);
    assert_close(d.density, 0.01, 0.0);
    assert_close(d.friction, 0.5, 0.0);
    assert_close(d.restitution, 0.01, 0.0);
    assert_close(d.wall_friction, 0.5, 0.0);
    assert_close(d.wall_restitution, 0.01, 0.0);
    assert_int_equal(d.engine, SF_ENGINE_NATIVE);
    assert_close(d.clog_timeout, 5.0, 0.0);
    assert_close(d.stop_fraction, 0.9, 0.0);
    assert_int_equal(d.seed, 1);
    assert_close(sf_silo_def_dt(&d), 0.025 * sqrt(1.0 / 9.81), 1e-15);
    char msg[512] = "";
    assert_int_equal(sf_silo_def_check(&d, msg, sizeof msg), SF_OK);
}

/* Expects sf_silo_def_check to fail with a message containing every given fragment. */
static void expect_bad(const sf_silo_def *d, const char *a, const char *b)
{
    char msg[512] = "";
    const int rc = sf_silo_def_check(d, msg, sizeof msg);
    if (rc == SF_OK || !strstr(msg, a) || (b && !strstr(msg, b))) {
        print_error("rc %d, message \"%s\", wanted \"%s\" and \"%s\"\n", rc, msg, a, b ? b : "");
        fail();
    }
}

static void test_check_names_keys(void **state)
{
    (void)state;
    sf_silo_def d = sf_default_silo_def();
    d.aperture = 25;
    expect_bad(&d, "silo.aperture = 25 is wider than silo.width = 20",
               "allowed 0 < aperture < width");
    d.aperture = 20;
    expect_bad(&d, "silo.aperture = 20", "silo.width = 20");
    d.aperture = 0;
    expect_bad(&d, "silo.aperture = 0", "allowed");
    d = sf_default_silo_def();
    d.grain_count = 0;
    expect_bad(&d, "grains.count = 0", "allowed");
    d.grain_count = 3000; /* 3000 disks would cover 0.59 of 20 x 200 */
    expect_bad(&d, "grains.count = 3000", "silo.height");
    d = sf_default_silo_def();
    d.sides = 2;
    expect_bad(&d, "grains.sides = 2", "allowed");
    d.sides = 65;
    expect_bad(&d, "grains.sides = 65", "allowed");
    d = sf_default_silo_def();
    d.friction = NAN;
    expect_bad(&d, "grains.friction", "not a finite number");
    d = sf_default_silo_def();
    d.friction = -0.1;
    expect_bad(&d, "grains.friction = -0.1", "allowed >= 0");
    d = sf_default_silo_def();
    d.restitution = 1.5;
    expect_bad(&d, "grains.restitution = 1.5", "allowed 0..1");
    d = sf_default_silo_def();
    d.wall_friction = -1;
    expect_bad(&d, "walls.friction", NULL);
    d = sf_default_silo_def();
    d.density = 0;
    expect_bad(&d, "grains.density = 0", NULL);
    d = sf_default_silo_def();
    d.width = 0.5;
    d.aperture = 0.2;
    expect_bad(&d, "silo.width = 0.5", "narrower than one grain");
    d = sf_default_silo_def();
    d.stop_fraction = 0;
    expect_bad(&d, "protocol.stop_fraction = 0", NULL);
    d.stop_fraction = 1.2;
    expect_bad(&d, "protocol.stop_fraction = 1.2", NULL);
    d = sf_default_silo_def();
    d.removal_depth = 1.2;
    expect_bad(&d, "protocol.removal_depth = 1.2", "allowed >");
    d = sf_default_silo_def();
    d.settle_max_time = 0.5;
    expect_bad(&d, "protocol.settle_max_time = 0.5", "protocol.settle_min_time");
    d = sf_default_silo_def();
    d.clog_timeout = 0;
    expect_bad(&d, "protocol.clog_timeout = 0", NULL);
    d = sf_default_silo_def();
    d.dt = -1;
    expect_bad(&d, "engine.dt = -1", NULL);
    d = sf_default_silo_def();
    d.world.gravity = (sf_vec2){0.0, 0.0};
    expect_bad(&d, "gravity", "negative y");
    d = sf_default_silo_def();
    d.engine = SF_ENGINE_BOX2D;
    d.sides = 9;
    if (sf_engine_available(SF_ENGINE_BOX2D))
        expect_bad(&d, "grains.sides = 9", "box2d");
    else
        expect_bad(&d, "engine.name = box2d", NULL);
    d = sf_default_silo_def();
    d.sides = 64; /* native takes any regular polygon up to 64 sides */
    char msg[512];
    assert_int_equal(sf_silo_def_check(&d, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_silo_def_check(NULL, msg, sizeof msg), SF_ERR_INVALID);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_polygons_match_the_disk),
        cmocka_unit_test(test_equal_area_ratios),
        cmocka_unit_test(test_ordering_of_sizes),
        cmocka_unit_test(test_disk),
        cmocka_unit_test(test_vertices),
        cmocka_unit_test(test_geometry_bad_input),
        cmocka_unit_test(test_names),
        cmocka_unit_test(test_defaults_are_the_paper),
        cmocka_unit_test(test_check_names_keys),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
