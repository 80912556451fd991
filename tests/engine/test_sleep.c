/*
 * Sleeping of the native engine: a pile at rest falls asleep, what disturbs it wakes only what
 * moves, removal and state setting wake what they leave unsupported, and sleeping changes
 * nothing while it is off.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#include <cmocka.h>

#include "scenes.h"

static const double DT = 0.0079827; /* 0.025 sqrt(d / g) for d = 1 m */
enum { GRAINS = 40, WALLS = 3 };

static sf_world *sleepy_world(bool sleep)
{
    sf_world_def def = sf_default_world_def();
    def.sleep = sleep;
    sf_world *w = NULL;
    assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, &def, &w, NULL, 0), SF_OK);
    return w;
}

static void step(sf_world *w, int steps)
{
    for (int s = 0; s < steps; ++s)
        assert_int_equal(sf_world_step(w, DT), SF_OK);
}

static bool asleep(const sf_world *w, sf_body_id id)
{
    sf_body_view b;
    assert_int_equal(sf_world_find_body(w, id, &b), SF_OK);
    return b.asleep;
}

/*
 * `count` disks and triangles of the silo scene's material (bodies 3.., every other one a
 * triangle, `row` to a row from the floor up) dropped into a box 1.2 row + 0.2 wide.
 */
static void pile_of(sf_world *w, int count, int row)
{
    scene_container(w, 1.2 * row + 0.2);
    const double tri_r = sqrt(2 * M_PI * 0.25 / (3 * sin(2 * M_PI / 3)));
    sf_vec2 tri[3];
    scene_ngon(3, tri_r, tri);
    for (int i = 0; i < count; ++i) {
        sf_body_def d = sf_default_body_def();
        d.density = 0.01;
        d.friction = 0.5;
        d.restitution = 0.01;
        d.position = (sf_vec2){-0.6 * (row - 1) + 1.2 * (i % row) + 0.05 * (i % 3),
                               0.8 + 1.3 * (i / row)};
        d.angle = 0.37 * i;
        if (i % 2) {
            d.type = SF_SHAPE_POLYGON;
            d.vertex_count = 3;
            d.vertices = tri;
        }
        assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    }
}

/* GRAINS of them, four to a row in a box 5 wide. */
static void pile(sf_world *w) { pile_of(w, GRAINS, 4); }

/* The pile left for 12 s: all asleep. */
static sf_world *sleeping_pile(void)
{
    sf_world *w = sleepy_world(true);
    pile(w);
    step(w, 1500);
    return w;
}

static void test_pile_falls_asleep(void **state)
{
    (void)state;
    sf_world *w = sleeping_pile();
    assert_int_equal(sf_world_sleeping_count(w), GRAINS);
    for (int i = 0; i < sf_world_body_count(w); ++i) {
        sf_body_view b;
        sf_world_get_body(w, i, &b);
        assert_true(b.asleep == !b.is_static);
    }
    assert_true(scene_kinetic(w) == 0.0);
    /* The pile keeps its contacts, and so its forces, while it sleeps. */
    const int contacts = sf_world_contact_count(w);
    assert_true(contacts >= GRAINS);
    const uint64_t h = sf_world_state_hash(w);
    step(w, 100);
    assert_true(sf_world_state_hash(w) == h);
    assert_int_equal(sf_world_contact_count(w), contacts);
    assert_true(scene_max_overlap(w) < 0.02);
    sf_world_destroy(w);
}

/* Without sleeping nothing sleeps, and the wake calls change nothing. */
static void test_off_changes_nothing(void **state)
{
    (void)state;
    uint64_t h[2];
    for (int k = 0; k < 2; ++k) {
        sf_world *w = sleepy_world(false);
        pile(w);
        step(w, 700);
        assert_int_equal(sf_world_sleeping_count(w), 0);
        if (k == 1) {
            sf_world_wake_all(w);
            assert_int_equal(sf_world_wake_body(w, 20), SF_OK);
        }
        step(w, 100);
        h[k] = sf_world_state_hash(w);
        sf_world_destroy(w);
    }
    assert_true(h[0] == h[1]);
}

/* The highest grain left of x (or anywhere, x = INFINITY). */
static sf_body_id top_grain(const sf_world *w, double x)
{
    sf_body_id top = -1;
    double y = -INFINITY;
    for (int i = 0; i < sf_world_body_count(w); ++i) {
        sf_body_view b;
        sf_world_get_body(w, i, &b);
        if (!b.is_static && b.position.x < x && b.position.y > y) {
            y = b.position.y;
            top = b.id;
        }
    }
    return top;
}

enum { WIDE = 96, WIDE_ROW = 12 };

/*
 * A disk dropped at 1 m/s from 0.1 m above the leftmost top grain of a wide pile (96 grains, 12
 * to a row, 14.6 wide). Fills moved[id] for the grains that moved: woke, with sleeping on;
 * faster than sleep_speed at some step, with it off. Returns the count.
 */
static int drop_on_wide_pile(bool sleep, bool *moved, double *x_of)
{
    sf_world *w = sleepy_world(sleep);
    pile_of(w, WIDE, WIDE_ROW);
    step(w, 1500);
    if (sleep)
        assert_int_equal(sf_world_sleeping_count(w), WIDE);
    const sf_body_id top = top_grain(w, -4.0);
    sf_body_view t;
    assert_int_equal(sf_world_find_body(w, top, &t), SF_OK);
    sf_body_def d = sf_default_body_def();
    d.density = 0.01;
    d.restitution = 0.01;
    d.position = (sf_vec2){t.position.x, t.position.y + 1.1};
    d.velocity = (sf_vec2){0.0, -1.0};
    assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    const double v_rest = sf_default_world_def().sleep_speed;
    for (int s = 0; s < 400; ++s) {
        step(w, 1);
        for (sf_body_id id = WALLS; id < WALLS + WIDE; ++id) {
            sf_body_view b;
            assert_int_equal(sf_world_find_body(w, id, &b), SF_OK);
            const double v = hypot(b.velocity.x, b.velocity.y) + fabs(b.angular_velocity) * b.radius;
            moved[id] |= sleep ? !b.asleep : v >= v_rest;
            x_of[id] = b.position.x;
        }
    }
    assert_true(moved[top]);
    if (sleep) /* and everything sleeps again, the dropped disk included */
        assert_int_equal(sf_world_sleeping_count(w), WIDE + 1);
    sf_world_destroy(w);
    int n = 0;
    for (sf_body_id id = WALLS; id < WALLS + WIDE; ++id)
        n += moved[id];
    return n;
}

/*
 * The dropped disk wakes the grain it hits, no more grains than move faster than sleep_speed in
 * the same scene without sleeping, and none on the far half of the pile.
 */
static void test_drop_wakes_what_it_touches(void **state)
{
    (void)state;
    bool moved_off[WALLS + WIDE] = {false}, woke[WALLS + WIDE] = {false};
    double x[WALLS + WIDE];
    const int n_off = drop_on_wide_pile(false, moved_off, x);
    const int n_on = drop_on_wide_pile(true, woke, x);
    printf("dropped disk: %d of %d grains woke; %d moved faster than sleep_speed without "
           "sleeping\n", n_on, WIDE, n_off);
    assert_true(n_on <= n_off);
    for (sf_body_id id = WALLS; id < WALLS + WIDE; ++id)
        if (x[id] > 0.0)
            assert_false(woke[id]);
}

/* Removing the grain a sleeping grain rests on wakes it at once, and it falls. */
static void test_removal_wakes_what_rested_on_it(void **state)
{
    (void)state;
    sf_world *w = sleeping_pile();
    /* a grain of the second row (bodies 7..10) resting on one of the bottom row (3..6) */
    sf_body_id upper = -1, lower = -1;
    for (int c = 0; c < sf_world_contact_count(w) && upper < 0; ++c) {
        sf_contact_view v;
        sf_world_get_contact(w, c, &v);
        const bool a_low = v.body_a >= WALLS && v.body_a < WALLS + 4;
        const bool b_up = v.body_b >= WALLS + 4 && v.body_b < WALLS + 8;
        if (a_low && b_up && v.normal.y > 0.5 && v.normal_impulse[0] > 0.0) {
            lower = v.body_a;
            upper = v.body_b;
        }
    }
    assert_true(upper >= 0);
    assert_true(asleep(w, upper));
    sf_body_view before, after;
    assert_int_equal(sf_world_find_body(w, upper, &before), SF_OK);
    assert_int_equal(sf_world_remove_body(w, lower), SF_OK);
    assert_false(asleep(w, upper));
    step(w, 20);
    assert_int_equal(sf_world_find_body(w, upper, &after), SF_OK);
    assert_true(after.position.y < before.position.y - 0.05);
    sf_world_destroy(w);
}

/* Setting a sleeping grain's state wakes it and what it touched; wake_body wakes one body. */
/*
 * Removals from a sleeping pile wake the union of the removed grains' piles whether they are
 * applied one at a time (an index view after each) or together at the next step: the same
 * sleepers, the same world afterwards.
 */
static uint64_t remove_from_sleeping_pile(bool view_between, int *asleep_after)
{
    sf_world *w = sleeping_pile();
    const sf_body_id victims[] = {WALLS + 30, WALLS + 5, WALLS + 17};
    for (int v = 0; v < 3; ++v) {
        assert_int_equal(sf_world_remove_body(w, victims[v]), SF_OK);
        if (view_between) {
            sf_body_view b;
            assert_int_equal(sf_world_get_body(w, 0, &b), SF_OK);
        }
    }
    *asleep_after = sf_world_sleeping_count(w);
    step(w, 200);
    const uint64_t h = sf_world_state_hash(w);
    sf_world_destroy(w);
    return h;
}

static void test_batched_removals_wake_the_same(void **state)
{
    (void)state;
    int one, all;
    const uint64_t a = remove_from_sleeping_pile(true, &one);
    const uint64_t b = remove_from_sleeping_pile(false, &all);
    printf("sleepers after 3 removals from a pile of %d: %d (one at a time), %d (together)\n",
           GRAINS, one, all);
    assert_true(one < GRAINS - 3);
    assert_int_equal(one, all);
    assert_true(a == b);
}

static void test_set_state_and_wake(void **state)
{
    (void)state;
    sf_world *w = sleeping_pile();
    const sf_body_id top = top_grain(w, INFINITY);
    sf_body_view t;
    assert_int_equal(sf_world_find_body(w, top, &t), SF_OK);
    assert_int_equal(sf_world_set_body_state(w, top, (sf_vec2){t.position.x, t.position.y + 5.0},
                                             0.0, (sf_vec2){0, 0}, 0.0),
                     SF_OK);
    assert_false(asleep(w, top));
    assert_true(sf_world_sleeping_count(w) < GRAINS - 1);
    sf_world_destroy(w);

    w = sleeping_pile();
    assert_int_equal(sf_world_wake_body(w, 20), SF_OK);
    assert_int_equal(sf_world_sleeping_count(w), GRAINS - 1);
    assert_false(asleep(w, 20));
    assert_int_equal(sf_world_wake_body(w, 9999), SF_ERR_NOT_FOUND);
    sf_world_wake_all(w);
    assert_int_equal(sf_world_sleeping_count(w), 0);
    /* woken at rest in a pile at rest, it falls asleep again */
    step(w, 200);
    assert_int_equal(sf_world_sleeping_count(w), GRAINS);
    sf_world_destroy(w);
}

/* Mean height of the grains, m. */
static double mean_height(const sf_world *w)
{
    double sum = 0.0;
    int n = 0;
    for (int i = 0; i < sf_world_body_count(w); ++i) {
        sf_body_view b;
        sf_world_get_body(w, i, &b);
        if (!b.is_static) {
            sum += b.position.y;
            n++;
        }
    }
    return sum / n;
}

/*
 * A pile whose floor goes (as when an outlet opens) wakes at once, all of it, and falls as the
 * same pile without sleeping does: 2 s later the mean heights differ by less than a grain.
 */
static void test_floor_removed(void **state)
{
    (void)state;
    double y[2];
    for (int k = 0; k < 2; ++k) {
        sf_world *w = k ? sleeping_pile() : sleepy_world(false);
        if (!k) {
            pile(w);
            step(w, 1500);
        }
        assert_int_equal(sf_world_remove_body(w, 0), SF_OK); /* the floor */
        assert_int_equal(sf_world_sleeping_count(w), 0);
        step(w, 250);
        y[k] = mean_height(w);
        sf_world_destroy(w);
    }
    printf("mean height 2 s after the floor went: %.3f m without sleeping, %.3f m with\n", y[0],
           y[1]);
    assert_true(y[0] < -10.0);
    assert_true(fabs(y[1] - y[0]) < 1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pile_falls_asleep),
        cmocka_unit_test(test_off_changes_nothing),
        cmocka_unit_test(test_drop_wakes_what_it_touches),
        cmocka_unit_test(test_removal_wakes_what_rested_on_it),
        cmocka_unit_test(test_batched_removals_wake_the_same),
        cmocka_unit_test(test_set_state_and_wake),
        cmocka_unit_test(test_floor_removed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
