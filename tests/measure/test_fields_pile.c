/* Fields of a real settled pile from the silo model, on every engine that was built. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <math.h>

#include "siloflow/fields.h"
#include "siloflow/overlap.h"
#include "siloflow/silo.h"

/* Settles a small pile (the paper's silo cross-section, fewer grains) and stops at opening,
 * before anything has left. */
static sf_silo *settled_pile(sf_engine_kind kind, int sides, int grains)
{
    sf_silo_def def = sf_default_silo_def();
    def.engine = kind;
    def.sides = sides;
    def.grain_count = grains;
    def.height = 50.0;
    sf_silo *s = NULL;
    char msg[512];
    if (sf_silo_create(&def, &s, msg, sizeof msg) != SF_OK)
        fail_msg("silo: %s", msg);
    while (sf_silo_phase(s) == SF_PHASE_SETTLE)
        if (sf_silo_step(s) != SF_OK)
            fail_msg("step: %s", sf_silo_error(s));
    return s;
}

static void check_pile(sf_engine_kind kind, int sides, double lo, double hi)
{
    sf_silo *s = settled_pile(kind, sides, 400);
    const sf_silo_def *def = sf_silo_get_def(s);
    const sf_world *w = sf_silo_world(s);
    sf_fields_def fd = sf_default_fields_def();
    sf_fields *f = NULL;
    char msg[256];
    assert_int_equal(sf_fields_create_for_silo(&fd, def, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_fields_sample(f, w), SF_OK);
    const sf_fields_grid *g = sf_fields_get_grid(f);

    /* Area bookkeeping: the cells hold exactly the grains' area inside the silo (soft contacts
     * let a grain press slightly into a wall); the pile's top. */
    const sf_rect inside = {g->x0, g->y0, g->x1, g->y1};
    double grain_area = 0.0, grain_inside = 0.0, top = 0.0;
    int grains = 0;
    for (int k = 0; k < sf_world_body_count(w); ++k) {
        sf_body_view b;
        sf_world_get_body(w, k, &b);
        if (b.is_static || b.user_data == UINT64_MAX)
            continue;
        assert_true(b.position.y > 0.0); /* nothing has left yet */
        grain_area += b.area;
        if (b.type == SF_SHAPE_DISK) {
            grain_inside += sf_overlap_disk_rect(b.position, b.radius, inside);
        } else {
            sf_vec2 v[SF_MAX_POLYGON_VERTICES];
            int nv = sf_body_world_vertices(&b, v);
            grain_inside += sf_overlap_polygon_rect(v, nv, inside);
        }
        top = fmax(top, b.position.y + b.radius);
        ++grains;
    }
    assert_int_equal(grains, def->grain_count);
    double cells = 0.0;
    for (int j = 0; j < g->ny; ++j)
        for (int i = 0; i < g->nx; ++i)
            cells += sf_fields_area_sum(f, i, j);
    assert_true(fabs(cells - grain_inside) < 1e-11 * grain_area);
    assert_true(grain_area - grain_inside < 1e-3 * grain_area);

    /* Bulk: away from the walls, the base and the free surface. */
    double sum = 0.0, bulk_speed = 0.0;
    int n = 0;
    for (int j = 2; (j + 3) * g->cell < top; ++j)
        for (int i = 2; i < g->nx - 2; ++i) {
            sf_field_cell c;
            sf_fields_cell(f, i, j, &c);
            sum += c.phi;
            if (c.count > 0 && (j + 1) * g->cell < 0.5 * top)
                bulk_speed = fmax(bulk_speed, hypot(c.vx, c.vy));
            ++n;
        }
    assert_true(n >= 50);
    double bulk = sum / n;
    if (!(bulk > lo && bulk < hi))
        fail_msg("%s, %d sides: bulk packing fraction %.4f outside (%g, %g)", sf_engine_name(kind),
                 sides, bulk, lo, hi);
    /* settled: the lower half of the pile is at rest on the scale of sqrt(g d) (the criterion is
     * the mean kinetic energy, so a grain may still roll on the surface) */
    assert_true(bulk_speed < 0.05 * sqrt(9.81 * def->d));

    /* Above the pile no grain touches a cell: exactly 0, and no velocity averages. */
    int empty = 0;
    for (int j = 0; j < g->ny; ++j) {
        if (g->y0 + j * g->cell < top)
            continue;
        for (int i = 0; i < g->nx; ++i) {
            sf_field_cell c;
            sf_fields_cell(f, i, j, &c);
            assert_true(c.phi == 0.0);
            assert_int_equal(c.count, 0);
            ++empty;
        }
    }
    assert_true(empty > 0);
    sf_fields_destroy(f);
    sf_silo_destroy(s);
}

static void disk_pile(void **state)
{
    (void)state;
    /* Random close packing of monodisperse disks is about 0.82-0.84, hexagonal order 0.907. */
    for (int k = 0; k < 2; ++k)
        if (sf_engine_available((sf_engine_kind)k))
            check_pile((sf_engine_kind)k, 0, 0.75, 0.91);
}

static void pentagon_pile(void **state)
{
    (void)state;
    /* Pentagons pack loosest of the regular polygons (static packings about 0.70-0.80). */
    for (int k = 0; k < 2; ++k)
        if (sf_engine_available((sf_engine_kind)k))
            check_pile((sf_engine_kind)k, 5, 0.6, 0.88);
}

/* observe() samples the first call and then one call in `every`. */
static void observe_every(void **state)
{
    (void)state;
    sf_engine_kind kind = sf_engine_available(SF_ENGINE_NATIVE) ? SF_ENGINE_NATIVE
                                                                 : SF_ENGINE_BOX2D;
    sf_silo_def def = sf_default_silo_def();
    def.engine = kind;
    def.grain_count = 50;
    def.height = 20.0;
    sf_silo *s = NULL;
    char msg[256];
    assert_int_equal(sf_silo_create(&def, &s, msg, sizeof msg), SF_OK);
    sf_fields_def fd = sf_default_fields_def();
    fd.every = 7;
    sf_fields *f = NULL;
    assert_int_equal(sf_fields_create_for_silo(&fd, &def, &f, msg, sizeof msg), SF_OK);
    int sampled = 0;
    for (int k = 0; k < 30; ++k) {
        assert_int_equal(sf_silo_step(s), SF_OK);
        int r = sf_fields_observe(f, sf_silo_world(s));
        assert_true(r == (k % 7 == 0));
        sampled += r;
    }
    assert_int_equal(sampled, 5); /* calls 0, 7, 14, 21, 28 */
    assert_int_equal(sf_fields_samples(f), 5);
    sf_fields_destroy(f);
    sf_silo_destroy(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(disk_pile),
        cmocka_unit_test(pentagon_pile),
        cmocka_unit_test(observe_every),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
