/*
 * Golden determinism test of the native engine: the state hash after a fixed disk scene and a
 * fixed triangle scene must equal the constants stored below.
 *
 * test_engine_world checks that one binary repeats itself; this test checks that the engine's
 * results do not drift between commits, compilers or build types (Release and the sanitizer
 * build must agree, the build uses -ffp-contract=off). A change of the constants must be
 * deliberate: a commit that changes the engine's arithmetic on purpose updates them and says
 * why. On a mismatch the test prints the hash it got.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "scenes.h"

static const double DT = 0.0079827; /* 0.025 sqrt(d / g) for d = 1 m */

/*
 * Expected hashes. Update only when the engine's results change on purpose, and say why in the
 * commit message.
 */
static const uint64_t GOLDEN_DISKS = UINT64_C(0x46dc5174bd93dc1c);
static const uint64_t GOLDEN_TRIANGLES = UINT64_C(0xdc9cdb9b272c883f);
static const uint64_t GOLDEN_SLEEPING_DISKS = UINT64_C(0x26fcc91d790c40fc);
/* The same scenes with manifold reuse off (reuse_distance 0): every manifold computed afresh. */
static const uint64_t GOLDEN_DISKS_NO_REUSE = UINT64_C(0x71b0b8e97bc13818);
static const uint64_t GOLDEN_TRIANGLES_NO_REUSE = UINT64_C(0xf3b63173185c72a5);
static const uint64_t GOLDEN_SLEEPING_DISKS_NO_REUSE = UINT64_C(0x674b4359182f336c);

/*
 * 80 grains of the silo scene's material (disks of diameter 1, or triangles of the same area) on
 * a jittered lattice in a box 8 wide, dropped and left to pile up for 600 steps (4.8 s); a grain
 * is removed at step 300 and one is thrown back in at step 400, so removal and state setting are
 * part of the scene.
 */
static uint64_t golden_scene(int sides, bool sleep, bool reuse)
{
    sf_world_def def = sf_default_world_def();
    def.sleep = sleep;
    if (!reuse)
        def.reuse_distance = 0.0;
    sf_world *w = NULL;
    assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, &def, &w, NULL, 0), SF_OK);
    scene_container(w, 8.0);
    const double r = sides ? sqrt(2 * M_PI * 0.25 / (sides * sin(2 * M_PI / sides))) : 0.5;
    sf_vec2 v[8];
    if (sides)
        scene_ngon(sides, r, v);
    unsigned s = 2718281u;
    sf_body_id ids[80];
    for (int i = 0; i < 80; ++i) {
        s = s * 1103515245u + 12345u;
        const double jx = ((s >> 8) & 1023) / 1023.0 - 0.5;
        s = s * 1103515245u + 12345u;
        const double ja = ((s >> 8) & 1023) / 1023.0 * 2 * M_PI;
        sf_body_def d = sf_default_body_def();
        d.density = 0.01;
        d.friction = 0.5;
        d.restitution = 0.01;
        d.position = (sf_vec2){-3.0 + 1.7 * (i % 4) + 0.2 * jx, 1.0 + 1.6 * (i / 4)};
        d.angle = ja;
        if (sides) {
            d.type = SF_SHAPE_POLYGON;
            d.vertex_count = sides;
            d.vertices = v;
        }
        assert_int_equal(sf_world_add_body(w, &d, &ids[i]), SF_OK);
    }
    for (int step = 0; step < 600; ++step) {
        if (step == 300)
            assert_int_equal(sf_world_remove_body(w, ids[5]), SF_OK);
        if (step == 400)
            assert_int_equal(sf_world_set_body_state(w, ids[77], (sf_vec2){0.3, 30.0}, 0.7,
                                                     (sf_vec2){0.5, -2.0}, 1.0),
                             SF_OK);
        assert_int_equal(sf_world_step(w, DT), SF_OK);
    }
    const uint64_t h = sf_world_state_hash(w);
    sf_world_destroy(w);
    return h;
}

static void check(const char *name, uint64_t got, uint64_t want)
{
    if (got != want)
        print_error("golden %s scene: state hash 0x%016llx, stored 0x%016llx\n", name,
                    (unsigned long long)got, (unsigned long long)want);
    assert_true(got == want);
}

static void test_golden_disks(void **state)
{
    (void)state;
    check("disk", golden_scene(0, false, true), GOLDEN_DISKS);
    check("disk (no reuse)", golden_scene(0, false, false), GOLDEN_DISKS_NO_REUSE);
}

static void test_golden_triangles(void **state)
{
    (void)state;
    check("triangle", golden_scene(3, false, true), GOLDEN_TRIANGLES);
    check("triangle (no reuse)", golden_scene(3, false, false), GOLDEN_TRIANGLES_NO_REUSE);
}

/* The disk scene with sleeping on: grains fall asleep, and the removal and the throw wake them. */
static void test_golden_sleeping_disks(void **state)
{
    (void)state;
    check("sleeping disk", golden_scene(0, true, true), GOLDEN_SLEEPING_DISKS);
    check("sleeping disk (no reuse)", golden_scene(0, true, false), GOLDEN_SLEEPING_DISKS_NO_REUSE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_golden_disks),
        cmocka_unit_test(test_golden_triangles),
        cmocka_unit_test(test_golden_sleeping_disks),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
