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

/* A box like scene_container's, `width` inside, centred on x = x0. */
static void container_at(sf_world *w, double x0, double width)
{
    scene_box(w, x0, -0.5, 0.5 * width + 1, 0.5, 0, 0.5, 0.01);
    scene_box(w, x0 - 0.5 * width - 0.5, 20, 0.5, 20.5, 0, 0.5, 0.01);
    scene_box(w, x0 + 0.5 * width + 0.5, 20, 0.5, 20.5, 0, 0.5, 0.01);
}

/*
 * `count` disks and triangles of the silo scene's material (every other one a triangle, `row`
 * to a row from the floor up, grain i turned by i `turn` rad) dropped into a box 1.2 row + 0.2
 * wide centred on x = x0.
 */
static void pile_at(sf_world *w, int count, int row, double x0, double turn)
{
    container_at(w, x0, 1.2 * row + 0.2);
    const double tri_r = sqrt(2 * M_PI * 0.25 / (3 * sin(2 * M_PI / 3)));
    sf_vec2 tri[3];
    scene_ngon(3, tri_r, tri);
    for (int i = 0; i < count; ++i) {
        sf_body_def d = sf_default_body_def();
        d.density = 0.01;
        d.friction = 0.5;
        d.restitution = 0.01;
        d.position = (sf_vec2){x0 - 0.6 * (row - 1) + 1.2 * (i % row) + 0.05 * (i % 3),
                               0.8 + 1.3 * (i / row)};
        d.angle = turn * i;
        if (i % 2) {
            d.type = SF_SHAPE_POLYGON;
            d.vertex_count = 3;
            d.vertices = tri;
        }
        assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    }
}

static void pile_of(sf_world *w, int count, int row)
{
    pile_at(w, count, row, 0.0, 0.37);
}

/* GRAINS of them, four to a row in a box 5 wide. */
static void pile(sf_world *w)
{
    pile_of(w, GRAINS, 4);
}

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

/* Sleeping turned on later: nothing changes until it is on (the toggle before that, and its
 * turning off again, leave the steps bit-identical), then the pile falls asleep; turning it off
 * wakes every grain, and the pile, at rest, stays where it was. */
static void test_turned_on_and_off(void **state)
{
    (void)state;
    sf_world *ref = sleepy_world(false), *w = sleepy_world(false);
    pile(ref);
    pile(w);
    step(ref, 300);
    step(w, 300);
    sf_world_set_sleep(w, true);
    sf_world_set_sleep(w, false);
    step(ref, 100);
    step(w, 100);
    assert_true(sf_world_state_hash(w) == sf_world_state_hash(ref));
    assert_int_equal(sf_world_sleeping_count(w), 0);

    sf_world_set_sleep(w, true);
    step(w, 1500);
    step(ref, 1500);
    assert_int_equal(sf_world_sleeping_count(w), GRAINS);
    assert_int_equal(sf_world_sleeping_count(ref), 0);
    const uint64_t held = sf_world_state_hash(w);
    step(w, 50);
    assert_true(sf_world_state_hash(w) == held);
    sf_world_set_sleep(w, false);
    assert_int_equal(sf_world_sleeping_count(w), 0);
    step(w, 200);
    assert_int_equal(sf_world_sleeping_count(w), 0);
    assert_true(sf_world_state_hash(w) != held); /* simulated again */
    assert_true(scene_kinetic(w) < 1e-6 * GRAINS);
    assert_true(scene_max_overlap(w) < 0.02);
    sf_world_destroy(w);
    sf_world_destroy(ref);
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

/* Contact c and its two bodies. */
static void contact_at(const sf_world *w, int c, sf_contact_view *v, sf_body_view *a,
                       sf_body_view *b)
{
    assert_int_equal(sf_world_get_contact(w, c, v), SF_OK);
    assert_int_equal(sf_world_find_body(w, v->body_a, a), SF_OK);
    assert_int_equal(sf_world_find_body(w, v->body_b, b), SF_OK);
}

/*
 * The largest unbalance of a sleeping body: the speed |dv| + |dw| R that the step's contact
 * impulses (from the contact views) and its weight would give it if it were free, m/s.
 */
static double worst_unbalance(const sf_world *w)
{
    const int n = sf_world_body_count(w);
    sf_body_id top = 0;
    for (int i = 0; i < n; ++i) {
        sf_body_view b;
        sf_world_get_body(w, i, &b);
        top = b.id > top ? b.id : top;
    }
    double *f = calloc(3 * (size_t)(top + 1), sizeof *f);
    assert_non_null(f);
    for (int c = 0; c < sf_world_contact_count(w); ++c) {
        sf_contact_view v;
        sf_body_view A, B;
        contact_at(w, c, &v, &A, &B);
        const double nx = v.normal.x, ny = v.normal.y, tx = ny, ty = -nx;
        for (int k = 0; k < v.point_count; ++k) {
            /* the impulse on b; a receives its opposite */
            const double jx = v.normal_impulse[k] * nx + v.tangent_impulse[k] * tx;
            const double jy = v.normal_impulse[k] * ny + v.tangent_impulse[k] * ty;
            double *fa = f + 3 * v.body_a, *fb = f + 3 * v.body_b;
            fb[0] += jx;
            fb[1] += jy;
            fb[2] += (v.points[k].x - B.position.x) * jy - (v.points[k].y - B.position.y) * jx;
            fa[0] -= jx;
            fa[1] -= jy;
            fa[2] -= (v.points[k].x - A.position.x) * jy - (v.points[k].y - A.position.y) * jx;
        }
    }
    const sf_vec2 g = sf_default_world_def().gravity;
    double worst = 0.0;
    for (int i = 0; i < n; ++i) {
        sf_body_view b;
        sf_world_get_body(w, i, &b);
        if (!b.asleep)
            continue;
        const double *fb = f + 3 * b.id;
        const double jx = fb[0] + b.mass * g.x * DT, jy = fb[1] + b.mass * g.y * DT;
        const double dv = hypot(jx, jy) / b.mass + fabs(fb[2]) * b.radius / b.inertia;
        worst = dv > worst ? dv : worst;
    }
    free(f);
    return worst;
}

/*
 * A sleeper is held only while the forces on it balance: free, the net impulse it may carry in a
 * step would not set it moving at sleep_speed.
 */
static double unbalance_bound(void)
{
    return sf_default_world_def().sleep_speed;
}

/* A pile that fell asleep holds no forces that would set it moving once free. */
static void test_sleeping_pile_is_balanced(void **state)
{
    (void)state;
    sf_world *w = sleeping_pile();
    const double worst = worst_unbalance(w);
    printf("sleeping pile: largest unbalance %.3g m/s (bound %.3g)\n", worst, unbalance_bound());
    assert_true(worst < unbalance_bound());
    sf_world_destroy(w);
}

enum { WIDE = 96, WIDE_ROW = 12, SIDE = 12, SIDE_ROW = 4 };
static const double SIDE_X = 30.0; /* a second pile, in its own box, far from the first */

/* Body ids of the grains of the wide pile and of the side pile (each box has three walls). */
static bool in_wide(sf_body_id id)
{
    return id >= WALLS && id < WALLS + WIDE;
}
static bool in_side(sf_body_id id, int first)
{
    return id >= first + WALLS && id < first + WALLS + SIDE;
}

/* For every body: touches a dynamic body that is awake. */
static void touching_awake(const sf_world *w, bool *out, int nid)
{
    for (int i = 0; i < nid; ++i)
        out[i] = false;
    for (int c = 0; c < sf_world_contact_count(w); ++c) {
        sf_contact_view v;
        sf_body_view A, B;
        contact_at(w, c, &v, &A, &B);
        if (!A.is_static && !A.asleep && v.body_b < nid)
            out[v.body_b] = true;
        if (!B.is_static && !B.asleep && v.body_a < nid)
            out[v.body_a] = true;
    }
}

/*
 * A disk dropped at 1 m/s from 0.1 m above the leftmost top grain of a wide sleeping pile (96
 * grains, 12 to a row, grain i turned by i `turn`), with a second sleeping pile in a box of its
 * own. Checks, at every step, that a grain wakes only through a contact with a body that was
 * awake; that the grain hit wakes; that the other pile never wakes; and that the pile falls
 * asleep again, balanced. Returns how many grains of the wide pile woke.
 */
enum { NID = 2 * WALLS + WIDE + SIDE + 1 };
static int drop_on_wide_pile(double turn)
{
    sf_world *w = sleepy_world(true);
    pile_at(w, WIDE, WIDE_ROW, 0.0, turn);
    pile_at(w, SIDE, SIDE_ROW, SIDE_X, turn);
    step(w, 1500);
    assert_int_equal(sf_world_sleeping_count(w), WIDE + SIDE);
    const sf_body_id top = top_grain(w, -4.0);
    sf_body_view t;
    assert_int_equal(sf_world_find_body(w, top, &t), SF_OK);
    sf_body_def d = sf_default_body_def();
    d.density = 0.01;
    d.restitution = 0.01;
    d.position = (sf_vec2){t.position.x, t.position.y + 1.1};
    d.velocity = (sf_vec2){0.0, -1.0};
    sf_body_id disk;
    assert_int_equal(sf_world_add_body(w, &d, &disk), SF_OK);
    assert_int_equal(disk, NID - 1);
    bool woke[NID] = {false}, was_awake[NID], touched_before[NID];
    for (int id = 0; id < NID; ++id)
        was_awake[id] = id == disk;
    touching_awake(w, touched_before, NID);
    int resleep = -1;
    for (int s = 0; s < 1000 && resleep < 0; ++s) {
        step(w, 1);
        /* what touched a body that was awake in the step, before the step or after it */
        bool touched_mover[NID];
        for (int id = 0; id < NID; ++id)
            touched_mover[id] = touched_before[id];
        for (int c = 0; c < sf_world_contact_count(w); ++c) {
            sf_contact_view v;
            sf_world_get_contact(w, c, &v);
            touched_mover[v.body_b] |= was_awake[v.body_a];
            touched_mover[v.body_a] |= was_awake[v.body_b];
        }
        for (sf_body_id id = 0; id < NID; ++id) {
            sf_body_view b;
            assert_int_equal(sf_world_find_body(w, id, &b), SF_OK);
            const bool awake = !b.is_static && !b.asleep;
            if (awake && !was_awake[id])
                assert_true(touched_mover[id]); /* woken through a contact with a mover */
            if (in_side(id, WALLS + WIDE))
                assert_false(awake);
            woke[id] |= awake;
            was_awake[id] = awake;
        }
        touching_awake(w, touched_before, NID);
        if (sf_world_sleeping_count(w) == WIDE + SIDE + 1)
            resleep = s + 1;
    }
    assert_true(woke[top]);
    printf("turn %.3f: the pile slept again %d steps after the drop\n", turn, resleep);
    assert_true(resleep > 0);
    assert_true(worst_unbalance(w) < unbalance_bound());
    sf_world_destroy(w);
    int n = 0;
    for (sf_body_id id = 0; id < NID; ++id)
        n += in_wide(id) && woke[id];
    return n;
}

/*
 * The dropped disk wakes the grain it hits and, through contacts, the grains whose forces it
 * changes, never a pile it does not touch; the pile then sleeps again. The start angles of the
 * pile are varied, since where the disk lands and rolls depends on them.
 */
static void test_drop_wakes_what_it_touches(void **state)
{
    (void)state;
    const double turns[] = {0.37, 0.372, 0.38};
    for (size_t k = 0; k < sizeof turns / sizeof turns[0]; ++k)
        printf("dropped disk, turn %.3f: %d of %d grains woke\n", turns[k],
               drop_on_wide_pile(turns[k]), WIDE);
}

/* The dynamic bodies connected to `from` through contacts, `from` included: member[id]. */
static void pile_of_body(const sf_world *w, sf_body_id from, bool *member, int nid)
{
    for (int i = 0; i < nid; ++i)
        member[i] = false;
    member[from] = true;
    for (bool grew = true; grew;) {
        grew = false;
        for (int c = 0; c < sf_world_contact_count(w); ++c) {
            sf_contact_view v;
            sf_body_view A, B;
            contact_at(w, c, &v, &A, &B);
            if (A.is_static || B.is_static || member[v.body_a] == member[v.body_b])
                continue;
            member[v.body_a] = member[v.body_b] = true;
            grew = true;
        }
    }
}

/*
 * Removing a grain that sleeping grains rest on wakes, at once, exactly the removed grain's pile
 * (every grain connected to it through contacts, as Box2D wakes an island), not a pile it does
 * not touch; and that pile settles into the gap (it may arch over it, but it moves: a held
 * sleeper does not move at all, and a resting awake pile creeps by microns in 20 steps).
 */
static void test_removal_wakes_what_rested_on_it(void **state)
{
    (void)state;
    enum { N = 2 * WALLS + GRAINS + SIDE };
    sf_world *w = sleepy_world(true);
    pile(w);
    pile_at(w, SIDE, SIDE_ROW, SIDE_X, 0.37);
    step(w, 1500);
    assert_int_equal(sf_world_sleeping_count(w), GRAINS + SIDE);
    /* a grain of the bottom row (bodies 3..6) pressed on by one of the second row (7..10) */
    sf_body_id lower = -1;
    for (int c = 0; c < sf_world_contact_count(w) && lower < 0; ++c) {
        sf_contact_view v;
        sf_world_get_contact(w, c, &v);
        const bool a_low = v.body_a >= WALLS && v.body_a < WALLS + 4;
        const bool b_up = v.body_b >= WALLS + 4 && v.body_b < WALLS + 8;
        if (a_low && b_up && v.normal.y > 0.5 && v.normal_impulse[0] > 0.0)
            lower = v.body_a;
    }
    assert_true(lower >= 0);
    bool member[N];
    pile_of_body(w, lower, member, N);
    int expect_awake = 0;
    double y0[N];
    for (sf_body_id id = 0; id < N; ++id) {
        sf_body_view b;
        assert_int_equal(sf_world_find_body(w, id, &b), SF_OK);
        y0[id] = b.position.y;
        expect_awake += member[id] && id != lower;
    }
    assert_int_equal(sf_world_remove_body(w, lower), SF_OK);
    for (sf_body_id id = 0; id < N; ++id) {
        sf_body_view b;
        if (id == lower || sf_world_find_body(w, id, &b) != SF_OK || b.is_static)
            continue;
        assert_int_equal(b.asleep, !member[id]); /* before any step */
    }
    assert_int_equal(sf_world_sleeping_count(w), GRAINS + SIDE - 1 - expect_awake);
    step(w, 20);
    double drop = 0.0;
    for (sf_body_id id = 0; id < N; ++id) {
        sf_body_view b;
        if (id == lower || sf_world_find_body(w, id, &b) != SF_OK)
            continue;
        if (member[id])
            drop = fmax(drop, y0[id] - b.position.y);
        else
            assert_true(b.position.y == y0[id]); /* the other pile sleeps on, held */
    }
    printf("removed grain %d: its pile's largest drop in 20 steps, %.3f m\n", (int)lower, drop);
    assert_true(drop > 0.005);
    for (sf_body_id id = 0; id < N; ++id)
        if (in_side(id, WALLS + GRAINS))
            assert_true(asleep(w, id)); /* the other pile sleeps on */
    sf_world_destroy(w);
}

/*
 * A grain laid on a sleeping pile without any speed (so that no contact meets the pile faster
 * than sleep_speed) is weight the sleeping grains did not carry when they fell asleep: the grain
 * under it wakes, and the pile sleeps again once it carries it, balanced.
 */
static void test_laid_grain_wakes_what_carries_it(void **state)
{
    (void)state;
    sf_world *w = sleeping_pile();
    /* the highest disk of the pile (the even grains are disks) */
    sf_body_id under = -1;
    double y = -INFINITY;
    sf_body_view t;
    for (sf_body_id id = WALLS; id < WALLS + GRAINS; id += 2) {
        assert_int_equal(sf_world_find_body(w, id, &t), SF_OK);
        if (t.position.y > y) {
            y = t.position.y;
            under = id;
        }
    }
    assert_int_equal(sf_world_find_body(w, under, &t), SF_OK);
    sf_body_def d = sf_default_body_def();
    d.density = 0.01;
    d.friction = 0.5;
    d.restitution = 0.01;
    d.position = (sf_vec2){t.position.x, t.position.y + 1.0}; /* touching it, at rest */
    assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    bool woke = false;
    for (int s = 0; s < 5 && !woke; ++s) {
        step(w, 1);
        woke = !asleep(w, under);
    }
    assert_true(woke);
    for (int s = 0; s < 1000 && sf_world_sleeping_count(w) < GRAINS + 1; ++s)
        step(w, 1);
    assert_int_equal(sf_world_sleeping_count(w), GRAINS + 1);
    assert_true(worst_unbalance(w) < unbalance_bound());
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

/* Positions, angles and velocities of every body, by id (ids below `cap`). */
static void snapshot(const sf_world *w, sf_body_view *by_id, bool *present, int cap)
{
    for (int id = 0; id < cap; ++id)
        present[id] = false;
    for (int k = 0; k < sf_world_body_count(w); ++k) {
        sf_body_view b;
        assert_int_equal(sf_world_get_body(w, k, &b), SF_OK);
        assert_true(b.id < cap);
        by_id[b.id] = b;
        present[b.id] = true;
    }
}

/*
 * One step, then the contract of sf_world_moved_bodies: indices in increasing order, and every
 * body left out kept its position, angle and velocity through the step, with a zero velocity
 * if it is dynamic. Returns the count.
 */
static int step_and_check_moved(sf_world *w)
{
    enum { CAP = 64 };
    sf_body_view before[CAP];
    bool present[CAP];
    snapshot(w, before, present, CAP);
    step(w, 1);
    const int *moved = NULL;
    const int n = sf_world_moved_bodies(w, &moved);
    const int nb = sf_world_body_count(w);
    assert_true(n >= 0 && n <= nb);
    int j = 0;
    for (int k = 0; k < nb; ++k) {
        if (j < n && moved[j] == k) {
            assert_true(j == 0 || moved[j - 1] < k);
            j++;
            continue;
        }
        sf_body_view b;
        assert_int_equal(sf_world_get_body(w, k, &b), SF_OK);
        assert_true(present[b.id]);
        const sf_body_view *o = &before[b.id];
        assert_true(b.position.x == o->position.x && b.position.y == o->position.y);
        assert_true(b.angle == o->angle);
        assert_true(b.velocity.x == o->velocity.x && b.velocity.y == o->velocity.y);
        assert_true(b.angular_velocity == o->angular_velocity);
        if (!b.is_static)
            assert_true(b.velocity.x == 0.0 && b.velocity.y == 0.0 && b.angular_velocity == 0.0);
    }
    assert_int_equal(j, n);
    return n;
}

/*
 * sf_world_moved_bodies names every body that moved in the last step, through a pile falling
 * asleep, a disk dropped on it, a removal and a state set; it says "any" (-1) before the first
 * step and after each change, and names every dynamic body while sleeping is off.
 */
static void test_moved_bodies(void **state)
{
    (void)state;
    const int *moved = NULL;
    sf_world *w = sleepy_world(false);
    pile(w);
    assert_int_equal(sf_world_moved_bodies(w, &moved), -1);
    for (int s = 0; s < 20; ++s)
        assert_int_equal(step_and_check_moved(w), GRAINS);
    sf_world_destroy(w);

    w = sleepy_world(true);
    pile(w);
    int fewest = GRAINS, steps = 0;
    while (steps < 1500 && fewest > 0) {
        const int n = step_and_check_moved(w);
        fewest = n < fewest ? n : fewest;
        steps++;
    }
    assert_int_equal(fewest, 0);
    assert_int_equal(sf_world_sleeping_count(w), GRAINS);
    /* a disk dropped on the sleeping pile: the world changed, so any body may have moved */
    const sf_body_id top = top_grain(w, INFINITY);
    sf_body_view t;
    assert_int_equal(sf_world_find_body(w, top, &t), SF_OK);
    sf_body_def d = sf_default_body_def();
    d.density = 0.01;
    d.position = (sf_vec2){t.position.x, t.position.y + 1.1};
    d.velocity = (sf_vec2){0.0, -1.0};
    assert_int_equal(sf_world_add_body(w, &d, NULL), SF_OK);
    assert_int_equal(sf_world_moved_bodies(w, &moved), -1);
    int most = 0;
    for (int s = 0; s < 300; ++s) {
        const int n = step_and_check_moved(w);
        most = n > most ? n : most;
    }
    assert_true(most > 1); /* the disk woke what it landed on */
    assert_int_equal(sf_world_remove_body(w, WALLS + 17), SF_OK);
    assert_int_equal(sf_world_moved_bodies(w, &moved), -1);
    for (int s = 0; s < 100; ++s)
        step_and_check_moved(w);
    assert_int_equal(sf_world_find_body(w, top, &t), SF_OK);
    assert_int_equal(sf_world_set_body_state(w, top, t.position, t.angle, (sf_vec2){0, 0}, 0.0),
                     SF_OK);
    assert_int_equal(sf_world_moved_bodies(w, &moved), -1);
    assert_true(step_and_check_moved(w) >= 1);
    sf_world_wake_all(w);
    assert_int_equal(sf_world_moved_bodies(w, &moved), -1);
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
        cmocka_unit_test(test_sleeping_pile_is_balanced),
        cmocka_unit_test(test_off_changes_nothing),
        cmocka_unit_test(test_turned_on_and_off),
        cmocka_unit_test(test_drop_wakes_what_it_touches),
        cmocka_unit_test(test_removal_wakes_what_rested_on_it),
        cmocka_unit_test(test_laid_grain_wakes_what_carries_it),
        cmocka_unit_test(test_batched_removals_wake_the_same),
        cmocka_unit_test(test_set_state_and_wake),
        cmocka_unit_test(test_moved_bodies),
        cmocka_unit_test(test_floor_removed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
