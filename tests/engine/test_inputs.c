/* Every kind of bad input gets a status and a message, never a crash. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "siloflow/engine.h"

static sf_world *new_world(sf_engine_kind kind)
{
    sf_world *w = NULL;
    assert_int_equal(sf_world_create(kind, NULL, &w, NULL, 0), SF_OK);
    return w;
}

/* Adding def must fail with `status` and leave a message; the world stays usable. */
static void expect_add(sf_world *w, const sf_body_def *def, int status)
{
    sf_body_id id = 7;
    const int n = sf_world_body_count(w);
    assert_int_equal(sf_world_add_body(w, def, &id), status);
    assert_int_equal(id, -1);
    assert_true(strlen(sf_world_error(w)) > 0);
    assert_int_equal(sf_world_body_count(w), n);
}

static void each_engine(void (*fn)(sf_engine_kind))
{
    fn(SF_ENGINE_NATIVE);
    if (sf_engine_available(SF_ENGINE_BOX2D))
        fn(SF_ENGINE_BOX2D);
}

static void bad_numbers(sf_engine_kind kind)
{
    sf_world *w = new_world(kind);
    sf_body_def d = sf_default_body_def();
    d.position.x = NAN;
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.velocity.y = INFINITY;
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.angle = NAN;
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.angular_velocity = -INFINITY;
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.radius = NAN;
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.density = INFINITY;
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.friction = NAN;
    expect_add(w, &d, SF_ERR_NONFINITE);
    const sf_vec2 v[3] = {{0, 0}, {1, NAN}, {0, 1}};
    d = sf_default_body_def();
    d.type = SF_SHAPE_POLYGON;
    d.vertex_count = 3;
    d.vertices = v;
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.type = SF_SHAPE_BOX;
    d.is_static = true;
    d.half_extents = (sf_vec2){INFINITY, 1};
    expect_add(w, &d, SF_ERR_NONFINITE);
    d = sf_default_body_def();
    d.type = SF_SHAPE_SEGMENT;
    d.is_static = true;
    d.p1 = (sf_vec2){0, 0};
    d.p2 = (sf_vec2){NAN, 1};
    expect_add(w, &d, SF_ERR_NONFINITE);
    sf_world_destroy(w);
}

static void bad_sizes(sf_engine_kind kind)
{
    sf_world *w = new_world(kind);
    sf_body_def d = sf_default_body_def();
    d.density = 0.0;
    expect_add(w, &d, SF_ERR_INVALID);
    d.density = -1.0;
    expect_add(w, &d, SF_ERR_INVALID);
    d = sf_default_body_def();
    d.radius = 0.0;
    expect_add(w, &d, SF_ERR_INVALID);
    d.radius = -0.5;
    expect_add(w, &d, SF_ERR_INVALID);
    d = sf_default_body_def();
    d.friction = -0.1;
    expect_add(w, &d, SF_ERR_INVALID);
    d = sf_default_body_def();
    d.restitution = 1.5;
    expect_add(w, &d, SF_ERR_INVALID);
    d = sf_default_body_def();
    d.type = SF_SHAPE_BOX;
    d.is_static = true;
    d.half_extents = (sf_vec2){1, 0};
    expect_add(w, &d, SF_ERR_INVALID);
    d.is_static = false; /* boxes and segments are static only */
    d.half_extents = (sf_vec2){1, 1};
    expect_add(w, &d, SF_ERR_INVALID);
    d = sf_default_body_def();
    d.type = SF_SHAPE_SEGMENT;
    d.is_static = true;
    d.p1 = d.p2 = (sf_vec2){1, 2};
    expect_add(w, &d, SF_ERR_INVALID);
    d = sf_default_body_def();
    d.type = (sf_shape_type)9;
    expect_add(w, &d, SF_ERR_INVALID);
    expect_add(w, NULL, SF_ERR_INVALID);
    sf_world_destroy(w);
}

static void bad_polygons(sf_engine_kind kind)
{
    sf_world *w = new_world(kind);
    sf_body_def d = sf_default_body_def();
    d.type = SF_SHAPE_POLYGON;
    const sf_vec2 clockwise[3] = {{0, 0}, {0, 1}, {1, 0}};
    const sf_vec2 collinear[3] = {{0, 0}, {1, 0}, {2, 0}};
    const sf_vec2 same[3] = {{1, 1}, {1, 1}, {1, 1}};
    const sf_vec2 repeated[4] = {{0, 0}, {1, 0}, {1, 0}, {0, 1}};
    const sf_vec2 reflex[5] = {{0, 0}, {2, 0}, {1, 0.5}, {2, 2}, {0, 2}};
    /* a pentagram's points in order 0, 2, 4, 1, 3: every corner turns left, but it winds twice */
    sf_vec2 star[5];
    for (int k = 0; k < 5; ++k)
        star[k] = (sf_vec2){cos(M_PI / 2 + 4 * M_PI * k / 5), sin(M_PI / 2 + 4 * M_PI * k / 5)};
    const struct {
        const sf_vec2 *v;
        int n;
    } cases[] = {{clockwise, 3}, {collinear, 3}, {same, 3}, {repeated, 4}, {reflex, 5},
                 {star, 5},      {clockwise, 2}, {NULL, 3}};
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; ++k) {
        d.vertices = cases[k].v;
        d.vertex_count = cases[k].n;
        expect_add(w, &d, SF_ERR_INVALID);
    }
    sf_vec2 many[SF_MAX_POLYGON_VERTICES + 1];
    for (int k = 0; k <= SF_MAX_POLYGON_VERTICES; ++k)
        many[k] = (sf_vec2){cos(2 * M_PI * k / 65), sin(2 * M_PI * k / 65)};
    d.vertices = many;
    d.vertex_count = SF_MAX_POLYGON_VERTICES + 1;
    expect_add(w, &d, SF_ERR_INVALID);
    sf_world_destroy(w);
}

static void bad_world_and_steps(sf_engine_kind kind)
{
    char msg[256];
    sf_world *w = NULL;
    sf_world_def def = sf_default_world_def();
    def.substeps = 0;
    assert_int_equal(sf_world_create(kind, &def, &w, msg, sizeof msg), SF_ERR_INVALID);
    assert_null(w);
    assert_true(strstr(msg, "substeps") != NULL);
    def = sf_default_world_def();
    def.contact_hz = 0.0;
    assert_int_equal(sf_world_create(kind, &def, &w, msg, sizeof msg), SF_ERR_INVALID);
    def = sf_default_world_def();
    def.gravity.y = NAN;
    assert_int_equal(sf_world_create(kind, &def, &w, msg, sizeof msg), SF_ERR_NONFINITE);
    def = sf_default_world_def();
    def.speculative_distance = -0.1;
    assert_int_equal(sf_world_create(kind, &def, &w, msg, sizeof msg), SF_ERR_INVALID);

    w = new_world(kind);
    sf_body_def d = sf_default_body_def();
    sf_body_id id;
    assert_int_equal(sf_world_add_body(w, &d, &id), SF_OK);
    assert_int_equal(sf_world_step(w, 0.0), SF_ERR_INVALID);
    assert_int_equal(sf_world_step(w, -0.01), SF_ERR_INVALID);
    assert_int_equal(sf_world_step(w, NAN), SF_ERR_NONFINITE);
    assert_int_equal(sf_world_step(w, INFINITY), SF_ERR_NONFINITE);
    assert_int_equal(sf_world_remove_body(w, id + 1), SF_ERR_NOT_FOUND);
    assert_true(strstr(sf_world_error(w), "no body") != NULL);
    assert_int_equal(sf_world_remove_body(w, -3), SF_ERR_NOT_FOUND);
    sf_body_view v;
    assert_int_equal(sf_world_find_body(w, id + 1, &v), SF_ERR_NOT_FOUND);
    /* an index out of range is an error (which one is the back end's choice) */
    assert_true(sf_world_get_body(w, 1, &v) < 0);
    assert_true(sf_world_get_body(w, -1, &v) < 0);
    sf_contact_view c;
    assert_true(sf_world_get_contact(w, 0, &c) < 0);
    assert_int_equal(sf_world_set_body_state(w, id, (sf_vec2){NAN, 0}, 0, (sf_vec2){0, 0}, 0),
                     SF_ERR_NONFINITE);
    assert_int_equal(sf_world_set_body_state(w, id + 5, (sf_vec2){0, 0}, 0, (sf_vec2){0, 0}, 0),
                     SF_ERR_NOT_FOUND);
    assert_int_equal(sf_world_remove_body(w, id), SF_OK);
    assert_int_equal(sf_world_remove_body(w, id), SF_ERR_NOT_FOUND);
    assert_int_equal(sf_world_step(w, 0.01), SF_OK);
    sf_world_destroy(w);
}

static void test_numbers(void **state) { (void)state; each_engine(bad_numbers); }
static void test_sizes(void **state) { (void)state; each_engine(bad_sizes); }
static void test_polygons(void **state) { (void)state; each_engine(bad_polygons); }
static void test_world_and_steps(void **state) { (void)state; each_engine(bad_world_and_steps); }

/* A state pushed past double range is reported, and the world then refuses to step. */
static void test_nonfinite_state(void **state)
{
    (void)state;
    sf_world_def def = sf_default_world_def();
    def.substeps = 1;
    sf_world *w;
    assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, &def, &w, NULL, 0), SF_OK);
    sf_body_def d = sf_default_body_def();
    sf_body_id a, b;
    assert_int_equal(sf_world_add_body(w, &d, &a), SF_OK);
    d.position = (sf_vec2){5, 0};
    assert_int_equal(sf_world_add_body(w, &d, &b), SF_OK);
    assert_int_equal(sf_world_step(w, 0.01), SF_OK);
    assert_int_equal(sf_world_set_body_state(w, b, (sf_vec2){1.5e308, 0}, 0, (sf_vec2){1.5e308, 0}, 0),
                     SF_OK);
    assert_int_equal(sf_world_step(w, 1.0), SF_ERR_NONFINITE);
    assert_true(strstr(sf_world_error(w), "non-finite") != NULL);
    assert_int_equal(sf_world_step(w, 0.01), SF_ERR_NONFINITE);
    /* the views still answer */
    sf_body_view v;
    assert_int_equal(sf_world_find_body(w, a, &v), SF_OK);
    sf_world_destroy(w);
}

static void test_engine_names(void **state)
{
    (void)state;
    sf_engine_kind k;
    assert_int_equal(sf_engine_parse("native", &k), SF_OK);
    assert_int_equal(k, SF_ENGINE_NATIVE);
    assert_int_equal(sf_engine_parse("bullet", &k), SF_ERR_INVALID);
    assert_int_equal(sf_engine_parse(NULL, &k), SF_ERR_INVALID);
    assert_string_equal(sf_engine_name(SF_ENGINE_NATIVE), "native");
    assert_true(sf_engine_available(SF_ENGINE_NATIVE));
    sf_world *w = (sf_world *)&k;
    assert_int_equal(sf_world_create(SF_ENGINE_NATIVE, NULL, NULL, NULL, 0), SF_ERR_INVALID);
    assert_int_equal(sf_world_create((sf_engine_kind)5, NULL, &w, NULL, 0), SF_ERR_INVALID);
    assert_null(w);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_numbers),
        cmocka_unit_test(test_sizes),
        cmocka_unit_test(test_polygons),
        cmocka_unit_test(test_world_and_steps),
        cmocka_unit_test(test_nonfinite_state),
        cmocka_unit_test(test_engine_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
