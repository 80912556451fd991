/* Mass properties of disks and convex polygons against closed forms. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "near.h"
#include "siloflow/engine.h"

static void regular(int n, double r, double phase, sf_vec2 *v)
{
    for (int k = 0; k < n; ++k)
        v[k] = (sf_vec2){r * cos(phase + 2.0 * M_PI * k / n), r * sin(phase + 2.0 * M_PI * k / n)};
}

static void test_disk(void **state)
{
    (void)state;
    sf_body_def d = sf_default_body_def();
    d.radius = 0.7;
    d.density = 2.5;
    sf_mass_props mp;
    assert_int_equal(sf_compute_mass(&d, &mp, NULL, 0), SF_OK);
    const double area = M_PI * 0.49, m = 2.5 * area;
    assert_near(mp.area, area, 1e-14);
    assert_near(mp.mass, m, 1e-14);
    assert_near(mp.inertia, 0.5 * m * 0.49, 1e-14);
    assert_near(mp.centroid.x, 0.0, 0.0);
}

/*
 * A regular n-gon of circumradius R is n isosceles triangles with the apex at the centre; each
 * has the polar moment (A_t / 6)(|a|^2 + |b|^2 + a.b) about the apex, with |a| = |b| = R and
 * a.b = R^2 cos(2 pi / n). Summed: I = m R^2 (2 + cos(2 pi/n)) / 6 = m R^2 (1 + 2 cos^2(pi/n)) / 6,
 * which gives m s^2 / 6 for a square of side s and m R^2 / 2 as n grows.
 */
static void test_regular_polygons(void **state)
{
    (void)state;
    sf_vec2 v[SF_MAX_POLYGON_VERTICES];
    for (int n = 3; n <= SF_MAX_POLYGON_VERTICES; ++n) {
        const double R = 0.8, rho = 1.7;
        regular(n, R, 0.3, v);
        sf_body_def d = sf_default_body_def();
        d.type = SF_SHAPE_POLYGON;
        d.vertex_count = n;
        d.vertices = v;
        d.density = rho;
        sf_mass_props mp;
        assert_int_equal(sf_compute_mass(&d, &mp, NULL, 0), SF_OK);
        const double area = 0.5 * n * R * R * sin(2.0 * M_PI / n);
        const double c = cos(M_PI / n);
        const double inertia = rho * area * R * R * (1.0 + 2.0 * c * c) / 6.0;
        assert_near(mp.area, area, 1e-12 * area);
        assert_near(mp.mass, rho * area, 1e-12 * area);
        assert_near(mp.inertia, inertia, 1e-12 * inertia);
        assert_near(mp.centroid.x, 0.0, 1e-13);
        assert_near(mp.centroid.y, 0.0, 1e-13);
    }
}

/* Hand-computed: the right triangle (0,0), (1,0), (0,1), density 1. */
static void test_right_triangle(void **state)
{
    (void)state;
    const sf_vec2 v[3] = {{0, 0}, {1, 0}, {0, 1}};
    sf_body_def d = sf_default_body_def();
    d.type = SF_SHAPE_POLYGON;
    d.vertex_count = 3;
    d.vertices = v;
    d.density = 1.0;
    sf_mass_props mp;
    assert_int_equal(sf_compute_mass(&d, &mp, NULL, 0), SF_OK);
    assert_near(mp.area, 0.5, 1e-15);
    assert_near(mp.centroid.x, 1.0 / 3.0, 1e-15);
    assert_near(mp.centroid.y, 1.0 / 3.0, 1e-15);
    /* I_x = I_y = b h^3 / 36 = 1/36 about the centroid, so the polar moment is 1/18. */
    assert_near(mp.inertia, 1.0 / 18.0, 1e-15);
}

/* An off-centre polygon: the world reports its centroid, vertices about it, same inertia. */
static void test_recentred_in_world(void **state)
{
    (void)state;
    sf_vec2 v[4] = {{2, 1}, {4, 1}, {4, 2}, {2, 2}}; /* a 2 x 1 rectangle centred on (3, 1.5) */
    sf_world *w;
    assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, NULL, &w, NULL, 0), SF_OK);
    sf_body_def d = sf_default_body_def();
    d.type = SF_SHAPE_POLYGON;
    d.vertex_count = 4;
    d.vertices = v;
    d.density = 3.0;
    d.position = (sf_vec2){10, 20};
    d.angle = M_PI / 2;
    sf_body_id id;
    assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
    sf_body_view b;
    assert_int_equal(sf_world_find_body(w, id, &b), SF_OK);
    /* The local centroid (3, 1.5) rotated by 90 degrees is (-1.5, 3). */
    assert_near(b.position.x, 10 - 1.5, 1e-12);
    assert_near(b.position.y, 20 + 3.0, 1e-12);
    assert_near(b.mass, 6.0, 1e-12);
    assert_near(b.inertia, 6.0 * (4.0 + 1.0) / 12.0, 1e-12);
    assert_int_equal(b.vertex_count, 4);
    assert_near(b.vertices[0].x, -1.0, 1e-12);
    assert_near(b.vertices[0].y, -0.5, 1e-12);
    assert_near(b.radius, hypot(1.0, 0.5), 1e-12);
    sf_world_destroy(w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_disk),
        cmocka_unit_test(test_regular_polygons),
        cmocka_unit_test(test_right_triangle),
        cmocka_unit_test(test_recentred_in_world),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
