/*
 * Threads of the native engine: the state after a fixed scene is bit-identical whatever the
 * number of threads a world steps with.
 *
 * The scene is large enough that the solver sweeps its contacts band by band, each thread its
 * own bands (about 9000 contacts of 5600 grains, above the one chunk of 8192 contacts that
 * smaller worlds colour together and split colour by colour among the threads): a packed
 * pile of disks and triangles in a box, dropped, with grains removed and thrown back in while
 * it settles; once with sleeping on (a short sleep time, so that grains fall asleep and are
 * woken within the scene) and once with it off. The hashes of 2, 3 and 4 threads must equal the
 * hash of one thread, which is the engine without any thread (test_engine_golden keeps that
 * one's results fixed).
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "scenes.h"

enum { GRAINS = 5600, STEPS = 80 };

static uint64_t pile_scene(int threads, bool sleep, int *contacts, int *sleeping)
{
    sf_world_def def = sf_default_world_def();
    def.threads = threads;
    def.sleep = sleep;
    def.sleep_time = 0.05;
    def.sleep_speed = 0.3;
    sf_world *w = NULL;
    char msg[256] = "";
    assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, &def, &w, msg, sizeof msg), SF_OK);
    const double width = 90.0, pitch = 1.01, rise = pitch * sqrt(3.0) / 2.0;
    const int per_row = (int)floor((width - 0.5 * pitch) / pitch);
    scene_box(w, 0, -0.5, 0.5 * width + 1, 0.5, 0, 0.5, 0.01);
    scene_box(w, -0.5 * width - 0.5, 50, 0.5, 50.5, 0, 0.5, 0.01);
    scene_box(w, 0.5 * width + 0.5, 50, 0.5, 50.5, 0, 0.5, 0.01);
    const double tri_r = 0.5; /* inside its lattice site */
    sf_vec2 tri[3];
    scene_ngon(3, tri_r, tri);
    static sf_body_id ids[GRAINS];
    unsigned s = 314159u;
    for (int i = 0; i < GRAINS; ++i) {
        s = s * 1103515245u + 12345u;
        const double jx = ((s >> 8) & 1023) / 1023.0 - 0.5;
        s = s * 1103515245u + 12345u;
        const double ja = ((s >> 8) & 1023) / 1023.0 * 2 * M_PI;
        const int row = i / per_row, col = i % per_row;
        sf_body_def d = sf_default_body_def();
        d.density = 0.01;
        d.friction = 0.5;
        d.restitution = 0.2;
        d.position = (sf_vec2){-0.5 * width + 0.5 * pitch + col * pitch + 0.5 * pitch * (row % 2) +
                                   0.004 * jx,
                               0.5 * pitch + row * rise + 0.3};
        d.angle = ja;
        d.velocity = (sf_vec2){0.1 * jx, 0.0};
        if (i % 3 == 2) {
            d.type = SF_SHAPE_POLYGON;
            d.vertex_count = 3;
            d.vertices = tri;
        }
        assert_int_equal(sf_world_add_body(w, &d, &ids[i]), SF_OK);
    }
    const double dt = 0.0079827;
    for (int step = 0; step < STEPS; ++step) {
        if (step == 25 || step == 50)
            for (int k = 0; k < 20; ++k)
                assert_int_equal(sf_world_remove_body(w, ids[step + 97 * k]), SF_OK);
        if (step == 40 || step == 65)
            for (int k = 0; k < 5; ++k)
                assert_int_equal(sf_world_set_body_state(w, ids[3000 + step + 11 * k],
                                                         (sf_vec2){-30.0 + 12.0 * k, 75.0}, 0.3,
                                                         (sf_vec2){0.5, -8.0}, 2.0),
                                 SF_OK);
        assert_int_equal(sf_world_step(w, dt), SF_OK);
    }
    const uint64_t h = sf_world_state_hash(w);
    *contacts = sf_world_contact_count(w);
    *sleeping = sf_world_sleeping_count(w);
    sf_world_destroy(w);
    return h;
}

static void check_threads(bool sleep)
{
    int contacts1 = 0, sleeping1 = 0;
    const uint64_t h1 = pile_scene(1, sleep, &contacts1, &sleeping1);
    /* The scene is what the comment above says: several chunks, and sleepers when on. */
    print_message("one thread: %d contacts, %d asleep\n", contacts1, sleeping1);
    assert_true(contacts1 > 8192);
    if (sleep)
        assert_true(sleeping1 > 0);
    const int counts[] = {2, 3, 4};
    for (size_t k = 0; k < sizeof counts / sizeof counts[0]; ++k) {
        int contacts = 0, sleeping = 0;
        const uint64_t h = pile_scene(counts[k], sleep, &contacts, &sleeping);
        if (h != h1)
            print_error("%d threads, sleep %s: state hash 0x%016llx, one thread 0x%016llx\n",
                        counts[k], sleep ? "on" : "off", (unsigned long long)h,
                        (unsigned long long)h1);
        assert_true(h == h1);
        assert_int_equal(contacts, contacts1);
        assert_int_equal(sleeping, sleeping1);
    }
}

static void test_threads_same_state(void **state)
{
    (void)state;
    check_threads(false);
}

static void test_threads_same_state_sleeping(void **state)
{
    (void)state;
    check_threads(true);
}

/* A thread count outside 1..SF_MAX_THREADS is refused with a message naming it. */
static void test_threads_invalid(void **state)
{
    (void)state;
    const int bad[] = {0, -1, SF_MAX_THREADS + 1};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
        sf_world_def def = sf_default_world_def();
        def.threads = bad[k];
        sf_world *w = NULL;
        char msg[256] = "";
        assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, &def, &w, msg, sizeof msg),
                         SF_ERR_INVALID);
        assert_null(w);
        assert_non_null(strstr(msg, "threads"));
        assert_non_null(strstr(msg, "allowed 1..64"));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_threads_same_state),
        cmocka_unit_test(test_threads_same_state_sleeping),
        cmocka_unit_test(test_threads_invalid),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
