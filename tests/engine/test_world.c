/* World bookkeeping: views, adding and removing between steps, contacts, determinism. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "engine/native/native.h"
#include "near.h"
#include "scenes.h"

static const double G = 9.81;
static const double DT = 0.0079827; /* 0.025 sqrt(d / g) for d = 1 m */

static int engines(sf_engine_kind *out)
{
    int n = 0;
    out[n++] = SF_ENGINE_NATIVE;
    if (sf_engine_available(SF_ENGINE_BOX2D))
        out[n++] = SF_ENGINE_BOX2D;
    return n;
}

static int has_body(const sf_world *w, sf_body_id id)
{
    sf_body_view v;
    return sf_world_find_body(w, id, &v) == SF_OK;
}

/* Every contact names live bodies, has a unit normal from a to b and 1 or 2 points. */
static void check_contacts(const sf_world *w)
{
    for (int c = 0; c < sf_world_contact_count(w); ++c) {
        sf_contact_view v;
        assert_int_equal(sf_world_get_contact(w, c, &v), SF_OK);
        assert_true(v.point_count == 1 || v.point_count == 2);
        assert_near(hypot(v.normal.x, v.normal.y), 1.0, 1e-6);
        sf_body_view a, b;
        assert_int_equal(sf_world_find_body(w, v.body_a, &a), SF_OK);
        assert_int_equal(sf_world_find_body(w, v.body_b, &b), SF_OK);
        assert_true(!(a.is_static && b.is_static));
        if (a.type == SF_SHAPE_DISK && b.type == SF_SHAPE_DISK) {
            const double dx = b.position.x - a.position.x, dy = b.position.y - a.position.y;
            assert_near((v.normal.x * dx + v.normal.y * dy) / hypot(dx, dy), 1.0, 1e-3);
        }
        for (int p = 0; p < v.point_count; ++p) {
            assert_true(v.normal_impulse[p] >= 0.0);
            assert_true(isfinite(v.points[p].x) && isfinite(v.points[p].y));
        }
    }
}

static void test_views(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        sf_world *w = scene_world(k[e], (sf_vec2){0, -G});
        sf_body_id box = scene_box(w, 1, 2, 3, 0.5, 0.25, 0.4, 0.2);
        sf_body_def d = sf_default_body_def();
        d.type = SF_SHAPE_SEGMENT;
        d.is_static = true;
        d.p1 = (sf_vec2){-1, 0};
        d.p2 = (sf_vec2){2, 4};
        sf_body_id seg;
        assert_int_equal(sf_world_add_body(w, &d, &seg), SF_OK);
        d = sf_default_body_def();
        d.radius = 0.25;
        d.density = 4.0;
        d.position = (sf_vec2){5, 5};
        d.user_data = 99;
        sf_body_id disk;
        assert_int_equal(sf_world_add_body(w, &d, &disk), SF_OK);
        assert_true(box < seg && seg < disk);
        assert_int_equal(sf_world_body_count(w), 3);
        sf_body_view v;
        assert_int_equal(sf_world_find_body(w, box, &v), SF_OK);
        assert_true(v.is_static && v.type == SF_SHAPE_BOX && v.vertex_count == 4);
        assert_near(v.half_extents.x, 3, 0);
        assert_near(v.angle, 0.25, 1e-6);
        assert_near(v.friction, 0.4, 1e-6);
        assert_near(v.mass, 0.0, 0.0);
        assert_int_equal(sf_world_find_body(w, seg, &v), SF_OK);
        assert_true(v.type == SF_SHAPE_SEGMENT);
        assert_near(v.p2.y, 4.0, 1e-6);
        assert_int_equal(sf_world_find_body(w, disk, &v), SF_OK);
        assert_near(v.mass, 4.0 * M_PI * 0.0625, 1e-5);
        assert_near(v.radius, 0.25, 1e-6);
        assert_true(v.user_data == 99);
        /* dense indices and ids see the same bodies */
        for (int i = 0; i < sf_world_body_count(w); ++i) {
            sf_body_view a, b;
            assert_int_equal(sf_world_get_body(w, i, &a), SF_OK);
            assert_int_equal(sf_world_find_body(w, a.id, &b), SF_OK);
            assert_true(a.position.x == b.position.x && a.type == b.type);
        }
        assert_int_equal(sf_world_set_body_state(w, box, (sf_vec2){0, 0}, 0, (sf_vec2){1, 0}, 0),
                         SF_ERR_INVALID);
        assert_int_equal(sf_world_set_body_state(w, disk, (sf_vec2){7, 8}, 0.5, (sf_vec2){1, 2}, 3),
                         SF_OK);
        sf_world_find_body(w, disk, &v);
        assert_near(v.position.x, 7, 1e-6);
        assert_near(v.velocity.y, 2, 1e-6);
        assert_near(v.angular_velocity, 3, 1e-6);
        sf_world_destroy(w);
    }
}

/* sf_world_get_motion gives, field for field, what sf_world_get_body gives, on both engines:
 * after steps of a settling pile and with a removal pending (the motion view applies it, as the
 * full view does); an index out of range is refused as the full view refuses it. */
static void check_motion_matches_view(const sf_world *w)
{
    for (int i = 0; i < sf_world_body_count(w); ++i) {
        sf_body_motion m;
        assert_int_equal(sf_world_get_motion(w, i, &m), SF_OK);
        sf_body_view v;
        assert_int_equal(sf_world_get_body(w, i, &v), SF_OK);
        assert_true(m.id == v.id && m.is_static == v.is_static && m.asleep == v.asleep);
        assert_true(m.position.x == v.position.x && m.position.y == v.position.y);
        assert_true(m.angle == v.angle && m.angular_velocity == v.angular_velocity);
        assert_true(m.velocity.x == v.velocity.x && m.velocity.y == v.velocity.y);
        assert_true(m.mass == v.mass && m.inertia == v.inertia && m.user_data == v.user_data);
    }
}

static void test_motion_view(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        sf_world_def def = sf_default_world_def();
        def.sleep = k[e] == SF_ENGINE_NATIVE;
        sf_world *w = NULL;
        assert_int_equal(sf_world_create(k[e], &def, &w, NULL, 0), SF_OK);
        scene_container(w, 6.0);
        for (int i = 0; i < 30; ++i) {
            sf_body_def d = sf_default_body_def();
            d.density = 0.01;
            d.position = (sf_vec2){-2.4 + 1.2 * (i % 5), 0.8 + 1.2 * (i / 5)};
            d.user_data = (uint64_t)(1000 + i);
            assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
        }
        for (int s = 0; s < 400; ++s) {
            assert_int_equal(sf_world_step(w, DT), SF_OK);
            if (s % 50 == 0)
                check_motion_matches_view(w);
        }
        if (k[e] == SF_ENGINE_NATIVE)
            assert_true(sf_world_sleeping_count(w) > 0); /* asleep is compared too */
        sf_body_motion m;
        assert_int_equal(sf_world_get_motion(w, 10, &m), SF_OK);
        assert_int_equal(sf_world_remove_body(w, m.id), SF_OK);
        check_motion_matches_view(w); /* the removal applied: the indices moved up */
        sf_body_view v;
        const int past = sf_world_body_count(w);
        assert_true(sf_world_get_motion(w, past, &m) != SF_OK);
        assert_int_equal(sf_world_get_motion(w, past, &m), sf_world_get_body(w, past, &v));
        assert_int_equal(sf_world_get_motion(w, -1, &m), sf_world_get_body(w, -1, &v));
        sf_world_destroy(w);
    }
}

/* Removing grains from a pile between steps leaves no contact that names them. */
static void test_remove_leaves_no_contact(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        sf_world *w = scene_world(k[e], (sf_vec2){0, -G});
        assert_int_equal(scene_pile(w, 60, 1), 0);
        for (int s = 0; s < 400; ++s)
            assert_int_equal(sf_world_step(w, DT), SF_OK);
        check_contacts(w);
        const int before = sf_world_body_count(w);
        /* every fifth grain, from all over the pile */
        sf_body_id victims[16];
        int nv = 0;
        for (int i = 3; i < before && nv < 15; i += 5) {
            sf_body_view b;
            sf_world_get_body(w, i, &b);
            victims[nv++] = b.id;
        }
        for (int v = 0; v < nv; ++v)
            assert_int_equal(sf_world_remove_body(w, victims[v]), SF_OK);
        assert_int_equal(sf_world_body_count(w), before - nv);
        for (int c = 0; c < sf_world_contact_count(w); ++c) {
            sf_contact_view cv;
            sf_world_get_contact(w, c, &cv);
            for (int v = 0; v < nv; ++v)
                assert_true(cv.body_a != victims[v] && cv.body_b != victims[v]);
        }
        check_contacts(w);
        for (int v = 0; v < nv; ++v)
            assert_false(has_body(w, victims[v]));
        /* a new grain added between steps gets a fresh id and joins the pile */
        sf_body_def d = sf_default_body_def();
        d.density = 0.01;
        d.position = (sf_vec2){0, 30};
        sf_body_id fresh;
        assert_int_equal(sf_world_add_body(w, &d, &fresh), SF_OK);
        for (int v = 0; v < nv; ++v)
            assert_true(fresh != victims[v]);
        for (int s = 0; s < 400; ++s)
            assert_int_equal(sf_world_step(w, DT), SF_OK);
        check_contacts(w);
        sf_body_view b;
        assert_int_equal(sf_world_find_body(w, fresh, &b), SF_OK);
        assert_true(b.position.y < 20.0);
        sf_world_destroy(w);
    }
}

static uint64_t run_scene(sf_engine_kind kind, int steps)
{
    sf_world *w = scene_world(kind, (sf_vec2){0, -G});
    assert_int_equal(scene_pile(w, 80, 1), 0);
    for (int s = 0; s < steps; ++s) {
        assert_int_equal(sf_world_step(w, DT), SF_OK);
        if (s == steps / 2) /* removal part way is part of the scene */
            assert_int_equal(sf_world_remove_body(w, 10), SF_OK);
    }
    const uint64_t h = sf_world_state_hash(w);
    sf_world_destroy(w);
    return h;
}

static void test_same_scene_same_hash(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        const uint64_t a = run_scene(k[e], 300), b = run_scene(k[e], 300);
        assert_true(a == b);
        /* and the hash does see the state */
        assert_true(run_scene(k[e], 301) != a);
    }
}

/* Two worlds stepped in alternation evolve exactly as each does alone: no shared state. */
static void test_worlds_independent(void **state)
{
    (void)state;
    const uint64_t alone = run_scene(SF_ENGINE_NATIVE, 200);
    sf_world *a = scene_world(SF_ENGINE_NATIVE, (sf_vec2){0, -G});
    sf_world *b = scene_world(SF_ENGINE_NATIVE, (sf_vec2){0, -G});
    assert_int_equal(scene_pile(a, 80, 1), 0);
    assert_int_equal(scene_pile(b, 50, 0), 0);
    for (int s = 0; s < 200; ++s) {
        assert_int_equal(sf_world_step(a, DT), SF_OK);
        assert_int_equal(sf_world_step(b, 0.5 * DT), SF_OK);
        if (s == 100)
            assert_int_equal(sf_world_remove_body(a, 10), SF_OK);
    }
    assert_true(sf_world_state_hash(a) == alone);
    sf_world_destroy(a);
    sf_world_destroy(b);
}

/*
 * Removals between two steps give the same world whether they are applied one by one (a view by
 * index after each forces the bodies to be compacted at once) or all together; in between, the
 * views already leave the removed bodies out.
 */
static uint64_t remove_scene(sf_engine_kind kind, int views_between)
{
    sf_world *w = scene_world(kind, (sf_vec2){0, -G});
    assert_int_equal(scene_pile(w, 80, 1), 0);
    for (int s = 0; s < 400; ++s) /* a pile at rest, so that check_contacts applies */
        assert_int_equal(sf_world_step(w, DT), SF_OK);
    const int before = sf_world_body_count(w);
    sf_body_view first;
    assert_int_equal(sf_world_get_body(w, 0, &first), SF_OK);
    const sf_body_id victims[] = {first.id + 40, first.id + 9, first.id + 10, first.id + 60,
                                  first.id + 3};
    const int nv = (int)(sizeof victims / sizeof victims[0]);
    for (int v = 0; v < nv; ++v) {
        assert_true(has_body(w, victims[v]));
        assert_int_equal(sf_world_remove_body(w, victims[v]), SF_OK);
        assert_int_equal(sf_world_remove_body(w, victims[v]), SF_ERR_NOT_FOUND);
        assert_false(has_body(w, victims[v]));
        assert_int_equal(sf_world_body_count(w), before - v - 1);
        if (views_between) {
            /* every body by index, in increasing id order, none of the removed ones */
            sf_body_id last = -1;
            for (int i = 0; i < sf_world_body_count(w); ++i) {
                sf_body_view b;
                assert_int_equal(sf_world_get_body(w, i, &b), SF_OK);
                assert_true(b.id > last);
                last = b.id;
                for (int u = 0; u <= v; ++u)
                    assert_true(b.id != victims[u]);
            }
            check_contacts(w);
        }
    }
    for (int s = 0; s < 200; ++s)
        assert_int_equal(sf_world_step(w, DT), SF_OK);
    const uint64_t h = sf_world_state_hash(w);
    sf_world_destroy(w);
    return h;
}

static void test_removals_batched_or_not(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e)
        assert_true(remove_scene(k[e], 1) == remove_scene(k[e], 0));
}

/*
 * The solver's four-lane (SSE2 or plain C) and eight-lane (AVX2, where the processor has it)
 * paths give the same world bit for bit, on disks and on a mixed pile with a removal, and each
 * repeats itself.
 */
static uint64_t lanes_scene(int lanes, int mixed)
{
    assert_int_equal(nv_solver_lanes(lanes), lanes);
    sf_world *w = scene_world(SF_ENGINE_NATIVE, (sf_vec2){0, -G});
    assert_int_equal(scene_pile(w, 80, mixed), 0);
    for (int s = 0; s < 400; ++s) {
        assert_int_equal(sf_world_step(w, DT), SF_OK);
        if (s == 200)
            assert_int_equal(sf_world_remove_body(w, 10), SF_OK);
    }
    const uint64_t h = sf_world_state_hash(w);
    sf_world_destroy(w);
    return h;
}

static void test_solver_lanes_agree(void **state)
{
    (void)state;
    const int eight = nv_solver_lanes(8) == 8;
    printf("solver paths tested: 4 lanes%s\n", eight ? " and 8 lanes (AVX2)" : " (no AVX2 here)");
    for (int mixed = 0; mixed < 2; ++mixed) {
        const uint64_t four = lanes_scene(4, mixed);
        assert_true(lanes_scene(4, mixed) == four);
        if (eight) {
            assert_true(lanes_scene(8, mixed) == four);
            assert_true(lanes_scene(8, mixed) == four);
        }
    }
    nv_solver_lanes(0);
}

/* Many-sided polygons (beyond Box2D's 8) collide and rest on the native engine. */
static void test_many_sided_polygons(void **state)
{
    (void)state;
    sf_world *w = scene_world(SF_ENGINE_NATIVE, (sf_vec2){0, -G});
    scene_container(w, 8.0);
    sf_vec2 v[64];
    for (int i = 0; i < 24; ++i) {
        const int n = 9 + (i * 7) % 56;
        scene_ngon(n, 0.5, v);
        sf_body_def d = sf_default_body_def();
        d.type = SF_SHAPE_POLYGON;
        d.vertex_count = n;
        d.vertices = v;
        d.density = 0.01;
        d.position = (sf_vec2){-3 + 2.0 * (i % 4), 1 + 1.5 * (i / 4)};
        d.angle = 0.1 * i;
        assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    }
    for (int s = 0; s < 800; ++s)
        assert_int_equal(sf_world_step(w, DT), SF_OK);
    check_contacts(w);
    assert_true(scene_max_overlap(w) <= 0.02);
    assert_true(scene_kinetic(w) < 1e-6);
    sf_world_destroy(w);
}

/* A fast grain does not pass through a thin wall: contacts reach as far as it can travel. */
static void test_fast_grain_stopped_by_wall(void **state)
{
    (void)state;
    sf_engine_kind k[2];
    for (int e = 0, n = engines(k); e < n; ++e) {
        sf_world *w = scene_world(k[e], (sf_vec2){0, 0});
        scene_box(w, 0, 0, 0.05, 5, 0, 0.5, 0.0);
        sf_body_def d = sf_default_body_def();
        d.radius = 0.1;
        d.position = (sf_vec2){-3, 0};
        d.velocity = (sf_vec2){200, 0}; /* 1.6 m per step */
        sf_body_id id;
        assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
        for (int s = 0; s < 20; ++s)
            assert_int_equal(sf_world_step(w, DT), SF_OK);
        sf_body_view b;
        sf_world_find_body(w, id, &b);
        assert_true(b.position.x < 0.0);
        sf_world_destroy(w);
    }
}

/*
 * A pile with more contacts than one solver chunk (8192): 3600 disks packed on a triangular
 * lattice in a box 60 wide carry their weight without sinking or escaping.
 */
static void test_pile_beyond_one_chunk(void **state)
{
    (void)state;
    sf_world *w = scene_world(SF_ENGINE_NATIVE, (sf_vec2){0, -G});
    const double width = 60.0, pitch = 1.01, rise = pitch * sqrt(3.0) / 2.0;
    scene_box(w, 0, -0.5, 0.5 * width + 1, 0.5, 0, 0.5, 0.01);
    scene_box(w, -0.5 * width - 0.5, 60, 0.5, 60.5, 0, 0.5, 0.01);
    scene_box(w, 0.5 * width + 0.5, 60, 0.5, 60.5, 0, 0.5, 0.01);
    const int per_row = 59, n = 3600;
    for (int i = 0; i < n; ++i) {
        sf_body_def d = sf_default_body_def();
        d.density = 0.01;
        d.restitution = 0.01;
        const int row = i / per_row, col = i % per_row;
        d.position = (sf_vec2){-0.5 * width + 0.5 * pitch + col * pitch + 0.5 * pitch * (row % 2),
                               0.5 * pitch + row * rise};
        assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    }
    for (int s = 0; s < 150; ++s)
        assert_int_equal(sf_world_step(w, DT), SF_OK);
    assert_true(sf_world_contact_count(w) > 8192);
    check_contacts(w);
    assert_true(scene_max_overlap(w) < 0.02);
    for (int i = 0; i < sf_world_body_count(w); ++i) {
        sf_body_view b;
        sf_world_get_body(w, i, &b);
        if (!b.is_static)
            assert_true(fabs(b.position.x) < 0.5 * width && b.position.y > 0.0);
    }
    sf_world_destroy(w);
}

/*
 * Manifold reuse in a resting pile: 60 triangles dropped into a box settle; over the next 100
 * steps most of the pairs the narrow phase tests move their last manifold instead of computing
 * it, and with reuse_distance 0 none does. Both piles rest with overlaps below 0.02 m.
 */
static void test_reused_manifolds(void **state)
{
    (void)state;
    const double r = sqrt(2 * M_PI * 0.25 / (3 * sin(2 * M_PI / 3)));
    sf_vec2 tri[3];
    scene_ngon(3, r, tri);
    long computed[2] = {0, 0}, reused[2] = {0, 0};
    for (int on = 0; on < 2; ++on) {
        sf_world_def def = sf_default_world_def();
        if (!on)
            def.reuse_distance = 0.0;
        sf_world *w = NULL;
        assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, &def, &w, NULL, 0), SF_OK);
        scene_container(w, 8.0);
        for (int i = 0; i < 60; ++i) {
            sf_body_def d = sf_default_body_def();
            d.type = SF_SHAPE_POLYGON;
            d.vertex_count = 3;
            d.vertices = tri;
            d.density = 0.01;
            d.friction = 0.5;
            d.restitution = 0.01;
            d.position = (sf_vec2){-3.0 + 1.7 * (i % 4), 1.0 + 1.7 * (i / 4)};
            d.angle = 0.37 * i;
            assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
        }
        for (int step = 0; step < 700; ++step) {
            assert_int_equal(sf_world_step(w, 0.0079827), SF_OK);
            const sf_step_profile p = sf_world_profile(w);
            if (step >= 600) {
                computed[on] += p.manifolds_computed;
                reused[on] += p.manifolds_reused;
            }
        }
        assert_true(scene_max_overlap(w) < 0.02);
        sf_world_destroy(w);
    }
    print_message("resting triangles: %ld of %ld manifolds reused (reuse on), %ld of %ld (off)\n",
                  reused[1], reused[1] + computed[1], reused[0], reused[0] + computed[0]);
    assert_true(reused[0] == 0 && computed[0] > 0);
    assert_true(reused[1] > computed[1]);
}

/*
 * A body with more contacts than the solver has colours: a dynamic plank on a row of 1500 disks
 * on a floor. The plank's contacts cannot all get colours of their own, so most fall to the
 * overflow colour, one point per constraint record; the records are counted once the colours
 * are known (run under the sanitizers, a short count writes past them). The plank rests.
 */
static void test_contacts_beyond_the_colours(void **state)
{
    (void)state;
    enum { N = 1500 };
    sf_world *w = scene_world(SF_ENGINE_NATIVE, (sf_vec2){0, -G});
    scene_box(w, 0, -0.5, 0.5 * N + 2, 0.5, 0, 0.5, 0.0);
    for (int i = 0; i < N; ++i) {
        sf_body_def d = sf_default_body_def();
        d.position = (sf_vec2){-0.5 * N + 0.5 + i, 0.5};
        assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    }
    const sf_vec2 rect[4] = {{-0.5 * N, -0.5}, {0.5 * N, -0.5}, {0.5 * N, 0.5}, {-0.5 * N, 0.5}};
    sf_body_def plank = sf_default_body_def();
    plank.type = SF_SHAPE_POLYGON;
    plank.vertex_count = 4;
    plank.vertices = rect;
    plank.position = (sf_vec2){0, 1.5};
    sf_body_id id;
    if (sf_world_add_body(w, &plank, &id) != SF_OK)
        fail_msg("plank: %s", sf_world_error(w));
    for (int s = 0; s < 60; ++s)
        assert_int_equal(sf_world_step(w, DT), SF_OK);
    int on_plank = 0;
    for (int c = 0; c < sf_world_contact_count(w); ++c) {
        sf_contact_view v;
        assert_int_equal(sf_world_get_contact(w, c, &v), SF_OK);
        on_plank += v.body_a == id || v.body_b == id;
    }
    sf_body_view b;
    assert_int_equal(sf_world_find_body(w, id, &b), SF_OK);
    printf("plank on %d disks: %d contacts, at y = %.4f, speed %.2g m/s\n", N, on_plank,
           b.position.y, hypot(b.velocity.x, b.velocity.y));
    assert_true(on_plank > 64); /* the solver's colours (NV_COLORS) */
    assert_true(fabs(b.position.y - 1.5) < 0.05 && hypot(b.velocity.x, b.velocity.y) < 0.05);
    sf_world_destroy(w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_views),
        cmocka_unit_test(test_motion_view),
        cmocka_unit_test(test_remove_leaves_no_contact),
        cmocka_unit_test(test_same_scene_same_hash),
        cmocka_unit_test(test_removals_batched_or_not),
        cmocka_unit_test(test_solver_lanes_agree),
        cmocka_unit_test(test_worlds_independent),
        cmocka_unit_test(test_many_sided_polygons),
        cmocka_unit_test(test_fast_grain_stopped_by_wall),
        cmocka_unit_test(test_pile_beyond_one_chunk),
        cmocka_unit_test(test_reused_manifolds),
        cmocka_unit_test(test_contacts_beyond_the_colours),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
