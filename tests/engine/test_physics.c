/*
 * Physics of the engines against closed forms: free fall, restitution, friction on an incline,
 * tipping of regular polygons, a small pile coming to rest. Every test runs on the native engine
 * and, when it was built, on Box2D 2.4.1 with the same expectations. An incline is made by
 * tilting gravity over a level floor, which is the same mechanics.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "near.h"
#include "scenes.h"

static const double G = 9.81;

static int engines(sf_engine_kind *out)
{
    int n = 0;
    out[n++] = SF_ENGINE_NATIVE;
    if (sf_engine_available(SF_ENGINE_BOX2D))
        out[n++] = SF_ENGINE_BOX2D;
    return n;
}

/* Native: bit for bit the symplectic Euler of each substep h = dt / n, with the velocities kept
 * in single precision (the solver's) and the positions in double. */
static void test_free_fall_native_exact(void **state)
{
    (void)state;
    sf_world_def def = sf_default_world_def();
    def.gravity = (sf_vec2){0.3, -9.81};
    sf_world *w;
    assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, &def, &w, NULL, 0), SF_OK);
    sf_body_def d = sf_default_body_def();
    d.position = (sf_vec2){1.0, 2.0};
    d.velocity = (sf_vec2){0.7, 3.0};
    d.angular_velocity = 1.3;
    d.angle = 0.2;
    sf_body_id id;
    assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
    double x = 1.0, y = 2.0, a = 0.2;
    float vx = 0.7f, vy = 3.0f;
    const float omega = 1.3f;
    const double dt = 0.01, h = dt / def.substeps;
    const float hgx = (float)(h * def.gravity.x), hgy = (float)(h * def.gravity.y);
    for (int s = 0; s < 100; ++s) {
        assert_int_equal(sf_world_step(w, dt), SF_OK);
        for (int k = 0; k < def.substeps; ++k) {
            vx += hgx;
            vy += hgy;
            x += h * vx;
            y += h * vy;
            a += h * omega;
        }
    }
    sf_body_view b;
    assert_int_equal(sf_world_find_body(w, id, &b), SF_OK);
    assert_true(b.position.x == x && b.position.y == y && b.angle == a);
    assert_true(b.velocity.x == vx && b.velocity.y == vy && b.angular_velocity == omega);
    sf_world_destroy(w);
}

/* Both engines: the analytic parabola within the integrator's O(dt) error. */
static void test_free_fall_parabola(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        sf_world *w = scene_world(k[e], (sf_vec2){0, -G});
        sf_body_def d = sf_default_body_def();
        d.velocity = (sf_vec2){1.0, 5.0};
        sf_body_id id;
        assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
        const double dt = 0.01;
        for (int s = 0; s < 100; ++s)
            assert_int_equal(sf_world_step(w, dt), SF_OK);
        sf_body_view b;
        sf_world_find_body(w, id, &b);
        const double t = 1.0;
        assert_near(b.position.x, 1.0 * t, 1e-4);
        assert_near(b.position.y, 5.0 * t - 0.5 * G * t * t, 0.6 * G * dt * t);
        assert_near(b.velocity.y, 5.0 - G * t, 1e-4);
        sf_world_destroy(w);
    }
}

/* A disk dropped on the floor leaves it with e times its impact speed. */
static void test_bounce(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    const double es[3] = {0.0, 0.5, 0.8};
    for (int e = 0, n = engines(k); e < n; ++e) {
        for (int j = 0; j < 3; ++j) {
            sf_world *w = scene_world(k[e], (sf_vec2){0, -G});
            scene_box(w, 0, -0.5, 5, 0.5, 0, 0.5, 0.0);
            sf_body_def d = sf_default_body_def();
            d.position = (sf_vec2){0, 2.5};
            d.restitution = es[j];
            d.friction = 0.0;
            sf_body_id id;
            assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
            double impact = 0.0, rebound = 0.0;
            int bounced = 0;
            for (int s = 0; s < 120; ++s) {
                assert_int_equal(sf_world_step(w, 1.0 / 120), SF_OK);
                sf_body_view b;
                sf_world_find_body(w, id, &b);
                if (!bounced && b.velocity.y < impact)
                    impact = b.velocity.y;
                if (b.velocity.y > 0.0)
                    bounced = 1;
                if (bounced && b.velocity.y > rebound)
                    rebound = b.velocity.y;
            }
            /* falling 2 m: about 6.3 m/s at impact */
            assert_true(impact < -6.0);
            assert_near(rebound / -impact, es[j], 0.05);
            sf_world_destroy(w);
        }
    }
}

/* A 1 x 1 block on a floor under gravity tilted by theta, friction mu = 0.5 on both. */
static double block_on_incline(sf_engine_kind kind, double theta, double *accel)
{
    sf_world *w = scene_world(kind, (sf_vec2){G * sin(theta), -G * cos(theta)});
    scene_box(w, 0, -0.5, 200, 0.5, 0, 0.5, 0.0);
    const sf_vec2 sq[4] = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
    sf_body_def d = sf_default_body_def();
    d.type = SF_SHAPE_POLYGON;
    d.vertex_count = 4;
    d.vertices = sq;
    d.position = (sf_vec2){0, 0.515};
    d.friction = 0.5;
    d.density = 1.0;
    sf_body_id id;
    assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
    const double dt = 1.0 / 120;
    sf_body_view b0, b1;
    for (int s = 0; s < 60; ++s)
        assert_int_equal(sf_world_step(w, dt), SF_OK);
    sf_world_find_body(w, id, &b0);
    for (int s = 0; s < 120; ++s)
        assert_int_equal(sf_world_step(w, dt), SF_OK);
    sf_world_find_body(w, id, &b1);
    *accel = (b1.velocity.x - b0.velocity.x) / (120 * dt);
    assert_near(b1.angle, 0.0, 0.01); /* slides or sticks, but does not tip */
    sf_world_destroy(w);
    return b1.position.x - b0.position.x;
}

static void test_incline(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        double a;
        /* tan 20 deg = 0.36 < 0.5: it stays */
        const double still = block_on_incline(k[e], 20.0 * M_PI / 180, &a);
        assert_near(still, 0.0, 1e-3);
        assert_near(a, 0.0, 1e-2);
        /* tan 26 deg = 0.49, just below: still stays */
        block_on_incline(k[e], 26.0 * M_PI / 180, &a);
        assert_near(a, 0.0, 1e-2);
        /* tan 35 deg = 0.70 > 0.5: slides with g (sin - mu cos) */
        const double t = 35.0 * M_PI / 180;
        const double moved = block_on_incline(k[e], t, &a);
        const double expect = G * (sin(t) - 0.5 * cos(t));
        assert_true(moved > 1.0);
        assert_near(a, expect, 0.03 * expect);
    }
}

/*
 * A regular n-gon standing on a face under gravity tilted by theta tips over once theta passes
 * pi/n, the angle at which its centroid is above its lower corner; friction 3 keeps it from
 * sliding first (tan 72 deg = 3).
 */
static double tip_rotation(sf_engine_kind kind, int nsides, double theta)
{
    sf_world *w = scene_world(kind, (sf_vec2){G * sin(theta), -G * cos(theta)});
    scene_box(w, 0, -0.5, 50, 0.5, 0, 3.0, 0.0);
    sf_vec2 v[8];
    const double r = 0.5;
    scene_ngon(nsides, r, v);
    sf_body_def d = sf_default_body_def();
    d.type = SF_SHAPE_POLYGON;
    d.vertex_count = nsides;
    d.vertices = v;
    d.friction = 3.0;
    /* centroid at the apothem above the floor, plus the skins and a hair */
    d.position = (sf_vec2){0, r * cos(M_PI / nsides) + 0.012};
    sf_body_id id;
    assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
    for (int s = 0; s < 240; ++s)
        assert_int_equal(sf_world_step(w, 1.0 / 120), SF_OK);
    sf_body_view b;
    sf_world_find_body(w, id, &b);
    sf_world_destroy(w);
    return fabs(b.angle);
}

static void test_tipping(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        for (int ns = 3; ns <= 5; ++ns) {
            const double crit = M_PI / ns, margin = 3.0 * M_PI / 180;
            const double stay = tip_rotation(k[e], ns, crit - margin);
            const double tip = tip_rotation(k[e], ns, crit + margin);
            if (stay > 0.02 || tip < 2 * M_PI / ns - 0.1)
                print_message("%s %d-gon: rotation %.3f below pi/n, %.3f above\n",
                              sf_engine_name(k[e]), ns, stay, tip);
            assert_true(stay < 0.02);
            /* over the corner and onto the next face at least */
            assert_true(tip > 2 * M_PI / ns - 0.1);
        }
    }
}

/* A pile of disks and triangles comes to rest inside its box with shallow overlaps. */
static void test_pile_settles(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        sf_world *w = scene_world(k[e], (sf_vec2){0, -G});
        assert_int_equal(scene_pile(w, 96, 1), 0);
        const double dt = 0.025 * sqrt(1.0 / G);
        double ke_early = 0.0;
        for (int s = 0; s < 1500; ++s) {
            assert_int_equal(sf_world_step(w, dt), SF_OK);
            if (s == 100)
                ke_early = scene_kinetic(w);
        }
        const double ke = scene_kinetic(w);
        const double mgd = 0.01 * M_PI * 0.25 * G * 1.0; /* one grain's weight times d */
        print_message("%s: kinetic energy %.3g -> %.3g (m g d = %.3g), overlap %.4f d, "
                      "%d contacts\n",
                      sf_engine_name(k[e]), ke_early, ke, mgd, scene_max_overlap(w),
                      sf_world_contact_count(w));
        assert_true(ke < 1e-3 * ke_early);
        assert_true(ke < 1e-4 * 96 * mgd);
        assert_true(scene_max_overlap(w) <= 0.02);
        for (int i = 0; i < sf_world_body_count(w); ++i) {
            sf_body_view b;
            sf_world_get_body(w, i, &b);
            if (b.is_static)
                continue;
            assert_true(fabs(b.position.x) < 4.0 && b.position.y > 0.0 && b.position.y < 40.0);
        }
        sf_world_destroy(w);
    }
}

/* Resting on the floor, the normal impulses of a step add up to the weight times dt. */
static void test_resting_impulse(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        sf_world *w = scene_world(k[e], (sf_vec2){0, -G});
        sf_body_id floor_id = scene_box(w, 0, -0.5, 5, 0.5, 0, 0.5, 0.0);
        const sf_vec2 sq[4] = {{-0.5, -0.25}, {0.5, -0.25}, {0.5, 0.25}, {-0.5, 0.25}};
        sf_body_def d = sf_default_body_def();
        d.type = SF_SHAPE_POLYGON;
        d.vertex_count = 4;
        d.vertices = sq;
        d.position = (sf_vec2){0.3, 0.27};
        d.density = 2.0;
        sf_body_id id;
        assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
        const double dt = 1.0 / 60;
        for (int s = 0; s < 120; ++s)
            assert_int_equal(sf_world_step(w, dt), SF_OK);
        double jn = 0.0, jt = 0.0;
        int found = 0;
        for (int c = 0; c < sf_world_contact_count(w); ++c) {
            sf_contact_view v;
            sf_world_get_contact(w, c, &v);
            assert_true((v.body_a == id && v.body_b == floor_id) ||
                        (v.body_b == id && v.body_a == floor_id));
            const double sign = v.body_b == id ? 1.0 : -1.0; /* normal from the floor up */
            assert_near(sign * v.normal.y, 1.0, 1e-6);
            for (int p = 0; p < v.point_count; ++p) {
                jn += v.normal_impulse[p];
                jt += v.tangent_impulse[p];
            }
            found = 1;
        }
        assert_true(found);
        const double weight = 2.0 * 0.5 * G;
        assert_near(jn, weight * dt, 0.01 * weight * dt);
        assert_near(jt, 0.0, 1e-3 * weight * dt);
        sf_world_destroy(w);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_free_fall_native_exact),
        cmocka_unit_test(test_free_fall_parabola),
        cmocka_unit_test(test_bounce),
        cmocka_unit_test(test_incline),
        cmocka_unit_test(test_tipping),
        cmocka_unit_test(test_pile_settles),
        cmocka_unit_test(test_resting_impulse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
