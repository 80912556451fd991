/* The restart protocols: the local restart's line of sight on hand-made configurations,
 * reinjection without overlap, grain conservation, avalanches recorded to the count asked for,
 * determinism, and the global restart's refills and censored avalanches. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "silo/protocol.h"
#include "silo/silo_internal.h"

static sf_silo *make(const sf_silo_def *def)
{
    sf_silo *s = NULL;
    char msg[512] = "";
    if (sf_silo_create(def, &s, msg, sizeof msg) != SF_OK) {
        print_error("sf_silo_create: %s\n", msg);
        fail();
    }
    return s;
}

static void step_ok(sf_silo *s)
{
    if (sf_silo_step(s) != SF_OK) {
        print_error("sf_silo_step: %s\n", sf_silo_error(s));
        fail();
    }
}

static void put(sf_silo *s, int i, double x, double y)
{
    assert_int_equal(sf_silo_set_grain_state(s, i, (sf_vec2){x, y}, 0.0, (sf_vec2){0, 0}, 0.0),
                     SF_OK);
}

static sf_body_view body(const sf_silo *s, int i)
{
    sf_body_view b;
    assert_int_equal(sf_world_find_body(sf_silo_world(s), sf_silo_grain_body(s, i), &b), SF_OK);
    return b;
}

/*
 * Five grains, d = 1 m, outlet centre (0, 0): A (1, 0.5) and C (-4, 0.5) on the base and
 * E (-2, 1) see the outlet centre; B (2, 1) looks through A's centre and D (-4, 2) through E's.
 * The local restart moves A, C and E and nothing else.
 */
static void test_clear_line_hand_made(void **state)
{
    (void)state;
    const int sides[] = {0, 4};
    for (int k = 0; k < 2; ++k) {
        sf_silo_def def = sf_default_silo_def();
        def.grain_count = 5;
        def.width = 10.0;
        def.height = 20.0;
        def.aperture = 3.0;
        def.sides = sides[k];
        def.restart = SF_RESTART_LOCAL;
        sf_silo *s = make(&def);
        const double xy[5][2] = {{1, 0.5}, {2, 1}, {-4, 0.5}, {-4, 2}, {-2, 1}};
        for (int i = 0; i < 5; ++i)
            put(s, i, xy[i][0], xy[i][1]);
        int clear[5];
        assert_int_equal(sf_silo_clear_line_grains(s, clear, 5), 3);
        assert_int_equal(clear[0], 0);
        assert_int_equal(clear[1], 2);
        assert_int_equal(clear[2], 4);
        assert_int_equal(sf_silo_reinject(s, clear, 3), SF_OK);
        /* B and D stay; A, C, E go above the free surface, at rest */
        for (int i = 0; i < 5; ++i) {
            const sf_body_view b = body(s, i);
            if (i == 1 || i == 3) {
                assert_true(b.position.x == xy[i][0] && b.position.y == xy[i][1]);
            } else {
                assert_true(b.position.y >= sf_silo_free_surface(s) + SF_SILO_REINJECT_GAP);
                assert_true(fabs(b.position.x) < 5.0);
                assert_true(b.velocity.x == 0.0 && b.velocity.y == 0.0 &&
                            b.angular_velocity == 0.0);
            }
        }
        assert_int_equal(sf_silo_grains_in_world(s), 5);
        sf_silo_destroy(s);
    }
}

/* The line-of-sight test is exact: a segment through a square's circumscribed disk but past
 * its side misses it; turned by 45 degrees, the corner reaches it. */
static void test_segment_exact(void **state)
{
    (void)state;
    sf_grain_geometry g;
    assert_int_equal(sf_grain_geometry_make(4, SF_MATCH_AREA, 1.0, &g), SF_OK);
    const double y = 0.5 * (g.inradius + g.circumradius);
    const sf_vec2 a = {-2, y}, b = {2, y}, c = {0, 0};
    assert_false(sf_grain_segment_meets(&g, c, 0.0, a, b));
    assert_true(sf_grain_segment_meets(&g, c, M_PI / 4.0, a, b));
    assert_true(sf_grain_segment_meets(&g, c, 0.0, (sf_vec2){-2, 0}, (sf_vec2){2, 0}));
    /* a segment that stops short of the shape */
    assert_false(sf_grain_segment_meets(&g, c, 0.0, (sf_vec2){-2, 0}, (sf_vec2){-0.5, 0}));
    sf_grain_geometry disk;
    assert_int_equal(sf_grain_geometry_make(0, SF_MATCH_AREA, 1.0, &disk), SF_OK);
    assert_true(sf_grain_segment_meets(&disk, c, 0.0, (sf_vec2){-2, 0.49}, (sf_vec2){2, 0.49}));
    assert_false(sf_grain_segment_meets(&disk, c, 0.0, (sf_vec2){-2, 0.51}, (sf_vec2){2, 0.51}));
}

static sf_silo_def small_restart(int sides, sf_restart restart)
{
    sf_silo_def d = sf_default_silo_def();
    d.grain_count = 300;
    d.width = 10.0;
    d.height = 60.0;
    d.aperture = 3.0;
    d.sides = sides;
    d.seed = 5;
    d.restart = restart;
    d.clogs = 4;
    d.clog_timeout = 1.0;
    d.max_time = 500.0;
    return d;
}

/* Reinjected grains overlap no grain: 60 at once into a settled pile, disks (checked by centre
 * distance) and triangles. */
static void test_reinjection_never_overlaps(void **state)
{
    (void)state;
    const int sides[] = {0, 3};
    for (int k = 0; k < 2; ++k) {
        sf_silo_def def = small_restart(sides[k], SF_RESTART_LOCAL);
        sf_silo *s = make(&def);
        sf_silo_hold_open(s, true);
        while (!sf_silo_held(s))
            step_ok(s);
        int which[60];
        for (int i = 0; i < 60; ++i)
            which[i] = 5 * i; /* anywhere in the pile */
        const double surface = sf_silo_free_surface(s);
        assert_true(surface > 5.0 && surface < 60.0);
        assert_int_equal(sf_silo_reinject(s, which, 60), SF_OK);
        const sf_grain_geometry *g = sf_silo_grain(s);
        sf_body_view all[300];
        for (int i = 0; i < 300; ++i)
            all[i] = body(s, i);
        for (int m = 0; m < 60; ++m) {
            const sf_body_view a = all[which[m]];
            assert_true(a.position.y > surface);
            for (int j = 0; j < 300; ++j) {
                if (j == which[m])
                    continue;
                const sf_body_view b = all[j];
                if (g->sides == 0)
                    assert_true(hypot(a.position.x - b.position.x, a.position.y - b.position.y) >=
                                2.0 * g->circumradius);
                else
                    assert_false(sf_grains_closer(g, a.position, a.angle, b.position, b.angle,
                                                  0.0));
            }
        }
        sf_silo_destroy(s);
    }
}

/* Runs to the end, checking after every step that no grain is lost. */
static void run_conserving(sf_silo *s)
{
    const int n = sf_silo_get_def(s)->grain_count;
    while (sf_silo_phase(s) != SF_PHASE_DONE) {
        step_ok(s);
        assert_int_equal(sf_silo_grains_in_world(s), n);
        assert_int_equal(sf_silo_escaped_count(s), 0);
    }
}

static void test_local_records_the_clogs_asked_for(void **state)
{
    (void)state;
    const sf_silo_def def = small_restart(0, SF_RESTART_LOCAL);
    sf_silo *a = make(&def);
    run_conserving(a);
    assert_int_equal(sf_silo_end_reason(a), SF_END_COMPLETED);
    const int n = sf_silo_avalanche_count(a);
    assert_int_equal(n, def.clogs);
    const sf_avalanche *av = sf_silo_avalanches(a);
    int total = 0, moved = 0;
    for (int i = 0; i < n; ++i) {
        assert_int_equal(av[i].end, SF_AVALANCHE_CLOGGED);
        assert_true(av[i].end_time - av[i].last_exit_time >= def.clog_timeout - 1e-9);
        if (i > 0) {
            assert_true(av[i].start_time == av[i - 1].end_time);
            assert_true(av[i].restarted > 0);
            moved += av[i].restarted;
        }
        total += av[i].size;
        print_message("avalanche %d: %d grains, t = %.2f to %.2f s, %d moved at its start\n", i,
                      av[i].size, av[i].start_time, av[i].end_time, av[i].restarted);
    }
    /* every exit is counted in exactly one avalanche */
    assert_int_equal(total, sf_silo_exit_count(a));
    assert_true(moved > 0);
    /* the same seed, the same run */
    sf_silo *b = make(&def);
    run_conserving(b);
    assert_int_equal(sf_silo_avalanche_count(b), n);
    assert_memory_equal(sf_silo_avalanches(b), av, (size_t)n * sizeof *av);
    assert_true(sf_world_state_hash(sf_silo_world(a)) == sf_world_state_hash(sf_silo_world(b)));
    sf_silo_destroy(a);
    sf_silo_destroy(b);
}

static void test_global_refills_and_censors(void **state)
{
    (void)state;
    /* D = 3 d: clogs, each after a new fill */
    sf_silo_def def = small_restart(0, SF_RESTART_GLOBAL);
    def.clogs = 3;
    sf_silo *s = make(&def);
    const int n = def.grain_count;
    int opened = 0;
    sf_phase last = SF_PHASE_SETTLE;
    while (sf_silo_phase(s) != SF_PHASE_DONE) {
        step_ok(s);
        const sf_phase ph = sf_silo_phase(s);
        opened += last == SF_PHASE_SETTLE && ph != SF_PHASE_SETTLE;
        last = ph;
        /* a refill is complete: every grain is back */
        if (ph == SF_PHASE_SETTLE)
            assert_int_equal(sf_silo_grains_in_world(s), n);
    }
    assert_int_equal(sf_silo_avalanche_count(s), 3);
    assert_int_equal(opened, 3);
    const sf_avalanche *av = sf_silo_avalanches(s);
    for (int i = 0; i < 3; ++i) {
        assert_int_equal(av[i].restarted, 0);
        if (i > 0) /* a settling lies between two avalanches */
            assert_true(av[i].start_time > av[i - 1].end_time + def.settle_min_time - 1e-9);
    }
    sf_silo_destroy(s);

    /* D = 6 d in a 10 d silo: it empties (censored), and stop_fraction of the fill left */
    def.aperture = 6.0;
    def.clogs = 2;
    s = make(&def);
    while (sf_silo_phase(s) != SF_PHASE_DONE)
        step_ok(s);
    av = sf_silo_avalanches(s);
    assert_int_equal(sf_silo_avalanche_count(s), 2);
    for (int i = 0; i < 2; ++i) {
        assert_int_equal(av[i].end, SF_AVALANCHE_EMPTIED);
        /* it ends at the step that reaches the target, in which more than one grain may leave */
        assert_in_range(av[i].size, sf_silo_target_exits(s), sf_silo_target_exits(s) + 3);
    }
    sf_silo_destroy(s);
}

/* Runs a silo to its end; returns its avalanche count and copies up to 4 of them into av. */
static int run_to_end(const sf_silo_def *def, sf_avalanche *av, sf_end_reason *why, double *t)
{
    sf_silo *s = make(def);
    while (sf_silo_phase(s) != SF_PHASE_DONE)
        step_ok(s);
    const int n = sf_silo_avalanche_count(s);
    memcpy(av, sf_silo_avalanches(s), (size_t)(n < 4 ? n : 4) * sizeof *av);
    *why = sf_silo_end_reason(s);
    *t = sf_silo_time(s) - sf_silo_open_time(s);
    sf_silo_destroy(s);
    return n;
}

/* protocol.max_time under global restarts: reached while a refill settles, the run ends there
 * with no record of the avalanche that had not started; reached while one flows, that one is
 * recorded as time_limit with the grains it had let out. */
static void test_global_time_limit(void **state)
{
    (void)state;
    sf_silo_def def = small_restart(0, SF_RESTART_GLOBAL);
    def.clogs = 2;
    sf_avalanche av[4], cut[4];
    sf_end_reason why;
    double t;
    assert_int_equal(run_to_end(&def, av, &why, &t), 2);
    assert_int_equal(why, SF_END_COMPLETED);
    sf_silo *probe = make(&def);
    const double dt = sf_silo_dt(probe);
    sf_silo_destroy(probe);
    /* in the middle of the second fill's settling */
    def.max_time = 0.5 * (av[0].end_time + av[1].start_time);
    assert_int_equal(run_to_end(&def, cut, &why, &t), 1);
    assert_int_equal(why, SF_END_TIME_LIMIT);
    assert_memory_equal(&cut[0], &av[0], sizeof av[0]);
    assert_true(t >= def.max_time - 1e-9 && t < def.max_time + dt + 1e-9);
    /* while the second avalanche flows, two steps before its last exit */
    assert_true(av[1].size > 0);
    def.max_time = av[1].last_exit_time - 2.0 * dt;
    assert_int_equal(run_to_end(&def, cut, &why, &t), 2);
    assert_int_equal(why, SF_END_TIME_LIMIT);
    assert_memory_equal(&cut[0], &av[0], sizeof av[0]);
    assert_int_equal(cut[1].end, SF_AVALANCHE_TIME_LIMIT);
    assert_true(cut[1].start_time == av[1].start_time);
    assert_true(cut[1].size >= 0 && cut[1].size < av[1].size);
    assert_true(cut[1].end_time >= def.max_time - 1e-9);
}

/* Under local restarts a trigger that lets no grain out before the clog timeout (the arch forms
 * again right away) is retried, not recorded as an avalanche of size 0; the avalanche counts its
 * triggers and, from its first trigger, every grain and second until its clog. Seed 1 of this
 * silo has such failed triggers (recorded as avalanches, 4 of its first 20 had size 0). */
static void test_local_failed_trigger_is_retried(void **state)
{
    (void)state;
    sf_silo_def def = small_restart(0, SF_RESTART_LOCAL);
    def.seed = 1;
    def.clogs = 20;
    sf_silo *s = make(&def);
    run_conserving(s);
    assert_int_equal(sf_silo_avalanche_count(s), def.clogs);
    const sf_avalanche *av = sf_silo_avalanches(s);
    int retried = 0, total = 0;
    for (int i = 0; i < def.clogs; ++i) {
        assert_int_equal(av[i].end, SF_AVALANCHE_CLOGGED);
        assert_true(av[i].size > 0);
        assert_true(av[i].triggers >= 1);
        /* a failed trigger costs at least one clog timeout more */
        assert_true(av[i].end_time - av[i].start_time >= def.clog_timeout * av[i].triggers - 1e-9);
        if (i > 0)
            assert_true(av[i].start_time == av[i - 1].end_time);
        retried += av[i].triggers > 1;
        total += av[i].size;
    }
    assert_true(retried > 0);
    assert_int_equal(total, sf_silo_exit_count(s));
    sf_silo_destroy(s);
}

/* A caller that releases the exits it has written keeps the silo's exit list bounded in a long
 * run with local restarts (the first grain_count exits, for the flow window, plus the recent
 * ones), and changes nothing else: the same exits in the same order, the same avalanches, the
 * same world as a run that keeps them all. */
static void test_released_exits_are_bounded(void **state)
{
    (void)state;
    sf_silo_def def = small_restart(0, SF_RESTART_LOCAL);
    def.aperture = 5.0; /* flows for long: many exits per avalanche */
    def.clogs = 1000;
    def.max_time = 1e6;
    const int n = def.grain_count, want = n + 1100;
    sf_silo *all = make(&def), *bounded = make(&def);
    int written = 0, max_held = 0;
    while (sf_silo_exit_count(all) < want) {
        step_ok(all);
        step_ok(bounded);
        assert_int_equal(sf_silo_exit_count(bounded), sf_silo_exit_count(all));
        const int count = sf_silo_exit_count(bounded);
        for (; written < count; written++) {
            const sf_exit_event *e = sf_silo_exit_at(bounded, written);
            assert_non_null(e);
            assert_memory_equal(e, &sf_silo_exits(all)[written], sizeof *e);
        }
        sf_silo_release_exits(bounded, count);
        /* held: the head, then the ranks from exit_tail */
        const int held = count <= n ? count : n + (count - bounded->exit_tail);
        if (held > max_held)
            max_held = held;
        assert_true(held <= n + 1024 + n); /* head, fewer than 1024 released, one step's */
        assert_true(all->exit_tail == n);  /* the other keeps everything */
    }
    /* Then releases only while nothing leaves (half a clog timeout since the latest exit): a
     * release drops the latest exit, and the clog that follows still records its time. */
    int gap_drops = 0, avalanches = -1;
    while (gap_drops == 0 || sf_silo_avalanche_count(all) == avalanches) {
        step_ok(all);
        step_ok(bounded);
        const int count = sf_silo_exit_count(bounded);
        assert_int_equal(count, sf_silo_exit_count(all));
        for (; written < count; written++)
            assert_memory_equal(sf_silo_exit_at(bounded, written), &sf_silo_exits(all)[written],
                                sizeof(sf_exit_event));
        const double idle = sf_silo_time(all) - sf_silo_open_time(all) -
                            sf_silo_exits(all)[count - 1].t;
        if (idle > 0.5 * def.clog_timeout) {
            const int tail = bounded->exit_tail;
            sf_silo_release_exits(bounded, count);
            if (bounded->exit_tail != tail && gap_drops++ == 0)
                avalanches = sf_silo_avalanche_count(all); /* run on to the next one */
        }
        assert_true(sf_silo_exit_count(all) < want + 20000);
    }
    print_message("%d exits: at most %d held with releases at every step\n", want, max_held);
    /* the head stays (the flow window's ranks), an old tail exit is gone */
    assert_int_equal(sf_silo_exits_in_order(bounded), n);
    assert_int_equal(sf_silo_exits_in_order(all), sf_silo_exit_count(all));
    assert_memory_equal(sf_silo_exits(bounded), sf_silo_exits(all), (size_t)n * sizeof(sf_exit_event));
    assert_null(sf_silo_exit_at(bounded, n));
    assert_non_null(sf_silo_exit_at(all, n));
    assert_int_equal(sf_silo_avalanche_count(bounded), sf_silo_avalanche_count(all));
    assert_memory_equal(sf_silo_avalanches(bounded), sf_silo_avalanches(all),
                        (size_t)sf_silo_avalanche_count(all) * sizeof(sf_avalanche));
    assert_true(sf_world_state_hash(sf_silo_world(all)) ==
                sf_world_state_hash(sf_silo_world(bounded)));
    sf_silo_destroy(all);
    sf_silo_destroy(bounded);
}

/* The free surface counts the column, not grains in flight above it: a dense layer of grains
 * at rest in mid-air (a burst of reinjected grains at the moment they are let go) does not raise
 * it. Counted by centre alone, that layer covered enough of its height to pass for the column,
 * the next grains went in above it, and the band climbed over the walls (escaped grains). */
static void test_free_surface_ignores_grains_in_flight(void **state)
{
    (void)state;
    sf_silo_def def = small_restart(0, SF_RESTART_LOCAL);
    sf_silo *s = make(&def);
    sf_silo_hold_open(s, true);
    while (!sf_silo_held(s))
        step_ok(s);
    step_ok(s); /* the opening, then one step with the outlet open */
    const double before = sf_silo_free_surface(s);
    assert_true(before > 10.0 && before < 50.0);
    /* 18 grains of the pile (any, every 16th) become two rows 10 d above the surface */
    for (int k = 0; k < 18; ++k)
        put(s, 16 * k, -4.25 + (k % 9) * 1.06, before + 10.0 + 1.06 * (k / 9));
    step_ok(s);
    /* the rows cover 0.64 of their layers, above the 0.4 of a layer of the column */
    assert_true(9 * sf_silo_grain(s)->area >= SF_SILO_SURFACE_FRACTION * def.width);
    const double after = sf_silo_free_surface(s);
    print_message("free surface %.2f d, %.2f d with two rows in flight at %.2f d\n", before,
                  after, before + 10.0);
    assert_true(after <= before);
    assert_true(after >= before - 3.0);
    sf_silo_destroy(s);
}

/* A narrow silo with a wide outlet under local restarts (10 d wide, D = 6 d, 200 grains,
 * sleeping on, seed 1): the reinjected grains fall in a dense stream onto a column that drains
 * fast. No grain leaves other than through the outlet and none is lost (it lost grains over
 * the tops of the walls from t = 25 s on when the free surface counted the grains in flight). */
static void test_local_fast_flow_keeps_every_grain(void **state)
{
    (void)state;
    sf_silo_def def = sf_default_silo_def();
    def.grain_count = 200;
    def.width = 10.0;
    def.height = 40.0;
    def.aperture = 6.0;
    def.seed = 1;
    def.world.sleep = true;
    def.restart = SF_RESTART_LOCAL;
    def.clogs = 100;
    def.max_time = 40.0;
    sf_silo *s = make(&def);
    run_conserving(s);
    assert_int_equal(sf_silo_end_reason(s), SF_END_TIME_LIMIT);
    print_message("%d exits in %.0f s\n", sf_silo_exit_count(s), def.max_time);
    assert_true(sf_silo_exit_count(s) > 1000);
    sf_silo_destroy(s);
}

/* engine.sleep: the fill settles awake, so the silo at its opening is the one without sleeping,
 * bit for bit; from the opening on, the clogged silo falls asleep. Under global restarts every
 * refill settles awake again. */
static void test_sleeping_starts_at_the_opening(void **state)
{
    (void)state;
    sf_silo_def def = small_restart(0, SF_RESTART_NONE);
    def.clog_timeout = 3.0;
    sf_silo *off = make(&def);
    def.world.sleep = true;
    sf_silo *on = make(&def);
    while (sf_silo_phase(on) == SF_PHASE_SETTLE) {
        step_ok(on);
        step_ok(off);
        assert_int_equal(sf_world_sleeping_count(sf_silo_world(on)), 0);
    }
    assert_int_equal(sf_silo_phase(off), sf_silo_phase(on));
    assert_true(sf_world_state_hash(sf_silo_world(on)) ==
                sf_world_state_hash(sf_silo_world(off)));
    int most = 0;
    while (sf_silo_phase(on) != SF_PHASE_DONE) {
        step_ok(on);
        const int n = sf_world_sleeping_count(sf_silo_world(on));
        most = n > most ? n : most;
    }
    assert_int_equal(sf_silo_end_reason(on), SF_END_CLOGGED);
    print_message("no restart: %d of %d grains asleep at most, after %d exits\n", most,
                  def.grain_count, sf_silo_exit_count(on));
    assert_true(most > def.grain_count / 2);
    sf_silo_destroy(on);
    sf_silo_destroy(off);

    def = small_restart(0, SF_RESTART_GLOBAL);
    def.world.sleep = true;
    def.clogs = 3;
    sf_silo *g = make(&def);
    int settles = 0, asleep_in_discharge = 0;
    sf_phase was = SF_PHASE_DONE;
    while (sf_silo_phase(g) != SF_PHASE_DONE) {
        step_ok(g);
        const int n = sf_world_sleeping_count(sf_silo_world(g));
        if (sf_silo_phase(g) == SF_PHASE_SETTLE) {
            assert_int_equal(n, 0);
            settles += was != SF_PHASE_SETTLE;
        } else if (n > 0) {
            asleep_in_discharge++;
        }
        was = sf_silo_phase(g);
    }
    print_message("global: %d refills settled awake, %d discharge steps with grains asleep\n",
                  settles, asleep_in_discharge);
    assert_true(settles >= 2);
    assert_true(asleep_in_discharge > 0);
    sf_silo_destroy(g);
}

/* Reinjection puts no grain above the top of the walls: a silo with no room left below them
 * refuses with a message naming the walls and silo.height. */
static void test_reinjection_stays_below_the_wall_tops(void **state)
{
    (void)state;
    sf_silo_def def = small_restart(0, SF_RESTART_LOCAL);
    def.height = 50.0;
    sf_silo *s = make(&def);
    sf_silo_hold_open(s, true);
    while (!sf_silo_held(s))
        step_ok(s);
    const double top = def.height + SF_SILO_WALL_MARGIN;
    int which[250];
    for (int i = 0; i < 250; ++i)
        which[i] = i;
    assert_int_equal(sf_silo_reinject(s, which, 250), SF_ERR_INVALID);
    print_message("%s\n", sf_silo_error(s));
    assert_non_null(strstr(sf_silo_error(s), "top of the walls"));
    assert_non_null(strstr(sf_silo_error(s), "silo.height"));
    for (int i = 0; i < def.grain_count; ++i)
        assert_true(body(s, i).position.y < top);
    sf_silo_destroy(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clear_line_hand_made),
        cmocka_unit_test(test_segment_exact),
        cmocka_unit_test(test_reinjection_never_overlaps),
        cmocka_unit_test(test_local_records_the_clogs_asked_for),
        cmocka_unit_test(test_global_refills_and_censors),
        cmocka_unit_test(test_global_time_limit),
        cmocka_unit_test(test_local_failed_trigger_is_retried),
        cmocka_unit_test(test_released_exits_are_bounded),
        cmocka_unit_test(test_free_surface_ignores_grains_in_flight),
        cmocka_unit_test(test_local_fast_flow_keeps_every_grain),
        cmocka_unit_test(test_sleeping_starts_at_the_opening),
        cmocka_unit_test(test_reinjection_stays_below_the_wall_tops),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
