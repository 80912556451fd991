/* The discharge protocol on each engine: building, exit counting, escapes, clogs, a small run,
 * determinism and independence of silos in one process. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "siloflow/flow_rate.h"
#include "siloflow/silo.h"

static const sf_engine_kind engines[] = {SF_ENGINE_NATIVE, SF_ENGINE_BOX2D};
#define ENGINE_COUNT 2

static sf_silo *make(const sf_silo_def *def)
{
    sf_silo *s = NULL;
    char msg[512] = "";
    const int rc = sf_silo_create(def, &s, msg, sizeof msg);
    if (rc != SF_OK) {
        print_error("sf_silo_create on %s: %s\n", sf_engine_name(def->engine), msg);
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

static sf_silo_def small_def(sf_engine_kind engine)
{
    sf_silo_def d = sf_default_silo_def();
    d.engine = engine;
    d.grain_count = 200;
    d.width = 10.0;
    d.height = 40.0;
    d.aperture = 5.0;
    d.seed = 3;
    return d;
}

static void test_build(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        const sf_silo_def def = small_def(engines[e]);
        sf_silo *s = make(&def);
        const sf_world *w = sf_silo_world(s);
        const int nb = sf_world_body_count(w);
        int statics = 0, seen[200] = {0};
        for (int k = 0; k < nb; ++k) {
            sf_body_view b;
            assert_int_equal(sf_world_get_body(w, k, &b), SF_OK);
            if (b.is_static) {
                assert_true(b.user_data == SF_SILO_WALL_USER_DATA);
                ++statics;
                continue;
            }
            assert_true(b.user_data < 200);
            seen[b.user_data]++;
            assert_true(fabs(b.position.x) <= 5.0 - 0.5 && b.position.y >= 0.5 &&
                        b.position.y <= 40.0 - 0.5);
            /* Box2D keeps masses in single precision */
            assert_true(fabs(b.mass / (0.01 * M_PI / 4.0) - 1.0) < 1e-6);
            assert_int_equal(sf_silo_grain_body(s, (int)b.user_data), b.id);
        }
        assert_int_equal(statics, 3); /* two walls and the closed base (the gate) */
        for (int i = 0; i < 200; ++i)
            assert_int_equal(seen[i], 1);
        double xl, xr;
        sf_silo_outlet(s, &xl, &xr);
        assert_true(xl == -2.5 && xr == 2.5);
        assert_int_equal(sf_silo_phase(s), SF_PHASE_SETTLE);
        assert_true(sf_silo_open_time(s) < 0.0);
        assert_int_equal(sf_silo_target_exits(s), 180);
        assert_true(fabs(sf_silo_grain_mass(s) / (0.01 * M_PI / 4.0) - 1.0) < 1e-6);
        sf_silo_destroy(s);
    }
}

static void test_exit_counted_once(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        sf_silo_def def = sf_default_silo_def();
        def.engine = engines[e];
        def.grain_count = 2;
        def.width = 10.0;
        def.height = 10.0;
        def.aperture = 4.0;
        def.stop_fraction = 1.0;
        sf_silo *s = make(&def);
        assert_int_equal(sf_silo_open(s), SF_OK);
        assert_int_equal(sf_silo_phase(s), SF_PHASE_DISCHARGE);
        /* grain 1 rests on the base beside the outlet; grain 0 falls through the outlet */
        assert_int_equal(
            sf_silo_set_grain_state(s, 1, (sf_vec2){-4.3, 0.5}, 0.0, (sf_vec2){0, 0}, 0.0), SF_OK);
        assert_int_equal(
            sf_silo_set_grain_state(s, 0, (sf_vec2){0.0, 0.8}, 0.0, (sf_vec2){0, -2.0}, 0.0),
            SF_OK);
        const double dt = sf_silo_dt(s);
        int steps = 0;
        while (sf_silo_exit_count(s) == 0 && steps < 200) {
            step_ok(s);
            ++steps;
        }
        assert_int_equal(sf_silo_exit_count(s), 1);
        const sf_exit_event ev = sf_silo_exits(s)[0];
        assert_int_equal(ev.grain, 0);
        /* interpolated within the step that crossed, and from the outlet */
        assert_true(ev.t > (steps - 1) * dt - 1e-12 && ev.t <= steps * dt + 1e-12);
        assert_true(fabs(ev.x) < 1e-9);
        assert_true(ev.vy < -2.0);
        assert_true(fabs(ev.mass / (0.01 * M_PI / 4.0) - 1.0) < 1e-6);

        /* below the base it drifts sideways, out from under the outlet: still one exit */
        assert_int_equal(
            sf_silo_set_grain_state(s, 0, (sf_vec2){3.5, -1.6}, 0.0, (sf_vec2){4.0, 0.0}, 0.0),
            SF_OK);
        for (int k = 0; k < 20; ++k)
            step_ok(s);
        assert_int_equal(sf_silo_exit_count(s), 1);
        /* back above the outlet and through it again: still one exit */
        assert_int_equal(
            sf_silo_set_grain_state(s, 0, (sf_vec2){0.5, 0.8}, 0.0, (sf_vec2){0, -2.0}, 0.0),
            SF_OK);
        for (int k = 0; k < 400 && sf_silo_grain_body(s, 0) >= 0; ++k)
            step_ok(s);
        assert_int_equal(sf_silo_grain_body(s, 0), -1); /* removed below removal_depth */
        assert_int_equal(sf_silo_grains_in_world(s), 1);
        assert_int_equal(sf_silo_exit_count(s), 1);
        assert_int_equal(sf_silo_escaped_count(s), 0);
        assert_int_equal(sf_silo_set_grain_state(s, 0, (sf_vec2){0, 1}, 0, (sf_vec2){0, 0}, 0),
                         SF_ERR_NOT_FOUND);

        /* grain 1 thrown out through the right wall: an escape, not an exit */
        assert_int_equal(
            sf_silo_set_grain_state(s, 1, (sf_vec2){8.0, 3.0}, 0.0, (sf_vec2){0, 0}, 0.0), SF_OK);
        step_ok(s);
        assert_int_equal(sf_silo_escaped_count(s), 1);
        assert_int_equal(sf_silo_exit_count(s), 1);
        assert_int_equal(sf_silo_phase(s), SF_PHASE_DISCHARGE);
        sf_silo_destroy(s);
    }
}

static void test_a_move_is_not_a_crossing(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        sf_silo_def def = sf_default_silo_def();
        def.engine = engines[e];
        def.grain_count = 1;
        def.width = 10.0;
        def.height = 10.0;
        def.aperture = 4.0;
        sf_silo *s = make(&def);
        /* moved from above the closed gate to below it: sf_silo_set_grain_state is not motion */
        assert_int_equal(
            sf_silo_set_grain_state(s, 0, (sf_vec2){0.0, 0.01}, 0.0, (sf_vec2){0, 0}, 0.0), SF_OK);
        assert_int_equal(
            sf_silo_set_grain_state(s, 0, (sf_vec2){0.0, -3.0}, 0.0, (sf_vec2){0, 0}, 0.0), SF_OK);
        step_ok(s);
        /* a teleport is not a crossing: nothing counted either way */
        assert_int_equal(sf_silo_escaped_count(s), 0);
        assert_int_equal(sf_silo_exit_count(s), 0);
        sf_silo_destroy(s);
    }
}

static void test_narrow_outlet_clogs(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        sf_silo_def def = sf_default_silo_def();
        def.engine = engines[e];
        def.grain_count = 100;
        def.width = 8.0;
        def.height = 30.0;
        def.aperture = 0.8; /* narrower than a grain */
        def.clog_timeout = 1.0;
        def.settle_max_time = 8.0;
        sf_silo *s = make(&def);
        while (sf_silo_phase(s) != SF_PHASE_DONE)
            step_ok(s);
        assert_int_equal(sf_silo_end_reason(s), SF_END_CLOGGED);
        assert_int_equal(sf_silo_exit_count(s), 0);
        assert_int_equal(sf_silo_escaped_count(s), 0);
        const double waited = sf_silo_time(s) - sf_silo_open_time(s);
        assert_true(waited >= 1.0 && waited < 1.0 + 1.5 * sf_silo_dt(s));
        /* after the end, stepping is refused but does not crash */
        assert_int_equal(sf_silo_step(s), SF_ERR_INVALID);
        assert_non_null(strstr(sf_silo_error(s), "clogged"));
        sf_silo_destroy(s);
    }
}

static void run_to_end(sf_silo *s)
{
    while (sf_silo_phase(s) != SF_PHASE_DONE)
        step_ok(s);
}

static void test_small_discharge(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        const sf_silo_def def = small_def(engines[e]);
        sf_silo *a = make(&def);
        run_to_end(a);
        assert_false(sf_silo_settle_forced(a));
        assert_int_equal(sf_silo_end_reason(a), SF_END_COMPLETED);
        const int n = sf_silo_exit_count(a);
        assert_true(n >= 180 && n <= 200);
        assert_int_equal(sf_silo_escaped_count(a), 0);
        const sf_exit_event *ev = sf_silo_exits(a);
        int seen[200] = {0};
        for (int i = 0; i < n; ++i) {
            assert_true(ev[i].x >= -2.5 && ev[i].x <= 2.5);
            assert_true(ev[i].t >= 0.0);
            if (i > 0)
                assert_true(ev[i].t >= ev[i - 1].t);
            seen[ev[i].grain]++;
            assert_int_equal(seen[ev[i].grain], 1);
        }
        sf_flow_rate f;
        char msg[256];
        assert_int_equal(sf_flow_rate_of_silo(a, NULL, &f, msg, sizeof msg), SF_OK);
        assert_int_equal(f.status, SF_FLOW_OK);
        assert_true(f.mass_rate > 0.0 && f.mass_rate_se > 0.0);
        print_message("%s: settled at %.2f s, %d exits by %.2f s, Q/(rho sqrt(g) d^1.5) = "
                      "%.3f +- %.3f, Q_p = %.2f +- %.2f /s\n",
                      sf_engine_name(def.engine), sf_silo_open_time(a), n,
                      sf_silo_time(a) - sf_silo_open_time(a), f.mass_rate_dimensionless,
                      f.mass_rate_dimensionless_se, f.particle_rate, f.particle_rate_se);

        /* the same definition twice more, stepped in turn in one process: identical exits */
        sf_silo *b = make(&def), *c = make(&def);
        while (sf_silo_phase(b) != SF_PHASE_DONE || sf_silo_phase(c) != SF_PHASE_DONE) {
            if (sf_silo_phase(b) != SF_PHASE_DONE)
                step_ok(b);
            if (sf_silo_phase(c) != SF_PHASE_DONE)
                step_ok(c);
        }
        assert_int_equal(sf_silo_exit_count(b), n);
        assert_int_equal(sf_silo_exit_count(c), n);
        assert_memory_equal(sf_silo_exits(b), ev, (size_t)n * sizeof *ev);
        assert_memory_equal(sf_silo_exits(c), ev, (size_t)n * sizeof *ev);
        assert_int_equal(sf_silo_steps(b), sf_silo_steps(a));
        assert_true(sf_world_state_hash(sf_silo_world(b)) == sf_world_state_hash(sf_silo_world(a)));
        sf_silo_destroy(a);
        sf_silo_destroy(b);
        sf_silo_destroy(c);
    }
}

static void test_polygons(void **state)
{
    (void)state;
    const int sides[] = {3, 6};
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        for (int k = 0; k < 2; ++k) {
            sf_silo_def def = small_def(engines[e]);
            def.sides = sides[k];
            def.aperture = 8.0;
            def.seed = 1; /* a fill that none of the four (engine, shape) discharges clogs */
            sf_silo *s = make(&def);
            run_to_end(s);
            assert_int_equal(sf_silo_escaped_count(s), 0);
            /* The outlet opened and the polygons left through it until the run completed. */
            assert_true(sf_silo_open_time(s) >= 0.0);
            assert_int_equal(sf_silo_end_reason(s), SF_END_COMPLETED);
            assert_true(sf_silo_exit_count(s) >= sf_silo_target_exits(s));
            const sf_exit_event *ev = sf_silo_exits(s);
            for (int i = 0; i < sf_silo_exit_count(s); ++i)
                assert_true(ev[i].x >= -4.0 && ev[i].x <= 4.0 && ev[i].t >= 0.0);
            print_message("%s %s: %s, %d exits\n", sf_engine_name(def.engine),
                          sf_grain_kind_name(def.sides), sf_end_reason_name(sf_silo_end_reason(s)),
                          sf_silo_exit_count(s));
            sf_silo_destroy(s);
        }
    }
}

static void test_engine_error_propagates(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        sf_silo_def def = small_def(engines[e]);
        def.grain_count = 20;
        def.dt = 1e300; /* legal, but free fall overflows every state within a step */
        sf_silo *s = make(&def);
        /* Grains resting on the closed one-piece base may be held by it for the first step
         * (the outlet then opens at settle_max_time); the next step lets them fall. */
        int rc = SF_OK, step = 0;
        while (rc == SF_OK && step < 2) {
            rc = sf_silo_step(s);
            step++;
        }
        assert_int_equal(rc, SF_ERR_NONFINITE);
        char want[64];
        snprintf(want, sizeof want, "engine %s failed at step %d", sf_engine_name(engines[e]),
                 step);
        assert_non_null(strstr(sf_silo_error(s), want));
        assert_non_null(strstr(sf_silo_error(s), "non-finite"));
        /* the failure sticks; the silo can still be read and destroyed */
        assert_int_equal(sf_silo_step(s), SF_ERR_NONFINITE);
        assert_int_equal(sf_silo_exit_count(s), 0);
        assert_true(sf_silo_phase(s) != SF_PHASE_DONE);
        sf_silo_destroy(s);
    }
}

static void test_bad_definitions(void **state)
{
    (void)state;
    sf_silo_def def = small_def(SF_ENGINE_NATIVE);
    sf_silo *s = (sf_silo *)&def; /* must be reset to NULL on failure */
    char msg[512] = "";
    def.world.substeps = 0;
    assert_int_equal(sf_silo_create(&def, &s, msg, sizeof msg), SF_ERR_INVALID);
    assert_null(s);
    assert_non_null(strstr(msg, "engine.native"));
    assert_non_null(strstr(msg, "substeps"));
    def = small_def(SF_ENGINE_NATIVE);
    def.aperture = 12.0;
    assert_int_equal(sf_silo_create(&def, &s, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "silo.aperture = 12"));
    /* covered fraction 0.54: legal, but random placement jams first */
    def = small_def(SF_ENGINE_NATIVE);
    def.grain_count = 275;
    def.height = 40.0;
    assert_int_equal(sf_silo_create(&def, &s, msg, sizeof msg), SF_ERR_INVALID);
    assert_null(s);
    assert_non_null(strstr(msg, "grains.count = 275"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_build),
        cmocka_unit_test(test_exit_counted_once),
        cmocka_unit_test(test_a_move_is_not_a_crossing),
        cmocka_unit_test(test_narrow_outlet_clogs),
        cmocka_unit_test(test_small_discharge),
        cmocka_unit_test(test_polygons),
        cmocka_unit_test(test_engine_error_propagates),
        cmocka_unit_test(test_bad_definitions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
