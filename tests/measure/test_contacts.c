/* Contact networks: side-to-side pairs made by hand on each engine, a hand-built arch in a silo,
 * and the blocking arch of real clogged silos of disks and of triangles. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "siloflow/contacts.h"

static const sf_engine_kind engines[] = {SF_ENGINE_NATIVE, SF_ENGINE_BOX2D};
#define ENGINE_COUNT 2

#define TOUCH 0.0 /* m: the default touch tolerance */
#define PARALLEL 0.05

/* ---- hand-made pairs ------------------------------------------------------------------------ */

/* Vertices of a regular n-gon of circumradius r with one face flat at the bottom. */
static void ngon(int n, double r, sf_vec2 *v)
{
    for (int k = 0; k < n; ++k) {
        const double a = -M_PI / 2 + M_PI / n + 2 * M_PI * k / n;
        v[k] = (sf_vec2){r * cos(a), r * sin(a)};
    }
}

static sf_world *zero_g_world(sf_engine_kind kind)
{
    sf_world_def def = sf_default_world_def();
    def.gravity = (sf_vec2){0.0, 0.0};
    sf_world *w = NULL;
    char msg[256] = "";
    if (sf_world_create(kind, &def, &w, msg, sizeof msg) != SF_OK) {
        print_error("sf_world_create: %s\n", msg);
        fail();
    }
    return w;
}

/* A grain: sides 0 for a disk of diameter 1, else a regular polygon of circumradius r. */
static sf_body_id grain(sf_world *w, int sides, double r, double x, double y, double angle)
{
    sf_vec2 v[16];
    sf_body_def d = sf_default_body_def();
    if (sides == 0) {
        d.type = SF_SHAPE_DISK;
        d.radius = r;
    } else {
        ngon(sides, r, v);
        d.type = SF_SHAPE_POLYGON;
        d.vertex_count = sides;
        d.vertices = v;
    }
    d.position = (sf_vec2){x, y};
    d.angle = angle;
    d.density = 0.01;
    sf_body_id id = -1;
    if (sf_world_add_body(w, &d, &id) != SF_OK) {
        print_error("add body: %s\n", sf_world_error(w));
        fail();
    }
    return id;
}

/* Steps once (1 us, so nothing moves) and returns the single contact of the two bodies. */
static bool only_contact(sf_world *w, sf_contact_view *out)
{
    assert_int_equal(sf_world_step(w, 1e-6), SF_OK);
    const int n = sf_world_contact_count(w);
    assert_true(n <= 1);
    if (n == 0)
        return false;
    assert_int_equal(sf_world_get_contact(w, 0, out), SF_OK);
    return true;
}

typedef struct pair_case {
    const char *name;
    int sides_a, sides_b;
    double ra, rb;
    double dx, dy;       /* b's centre from a's */
    double angle_a, angle_b; /* rad */
    bool side_to_side;   /* expected */
} pair_case;

/* Squares of side 1 (circumradius 1/sqrt 2) and other polygons, overlapping by 2 mm. */
static void test_hand_made_pairs(void **state)
{
    (void)state;
    const double sq = M_SQRT1_2, ov = 0.002;
    const double hex_r = 0.6, hex_a = hex_r * cos(M_PI / 6); /* apothem */
    const double tri_r = 0.7, tri_a = tri_r * 0.5;           /* apothem of a triangle */
    const pair_case cases[] = {
        {"square on square, face to face", 4, 4, sq, sq, 0.0, 1.0 - ov, 0.0, 0.0, true},
        {"square on square, offset by half a side", 4, 4, sq, sq, 0.5, 1.0 - ov, 0.0, 0.0, true},
        {"square on square, offset by 0.9 side", 4, 4, sq, sq, 0.9, 1.0 - ov, 0.0, 0.0, true},
        {"square beside square, face to face", 4, 4, sq, sq, 1.0 - ov, 0.3, 0.0, 0.0, true},
        {"hexagon on hexagon, face to face", 6, 6, hex_r, hex_r, 0.2, 2 * hex_a - ov, 0.0, 0.0,
         true},
        /* a triangle turned by pi/3 has a flat top at its apothem */
        {"triangle on triangle, face to face", 3, 3, tri_r, tri_r, 0.1, 2 * tri_a - ov,
         M_PI / 3, 0.0, true},
        {"triangle face on triangle vertex", 3, 3, tri_r, tri_r, 0.0, tri_r + tri_a - ov, 0.0,
         0.0, false},
        {"square corner on square face", 4, 4, sq, sq, 0.1, 0.5 + sq - ov, 0.0, M_PI / 4, false},
        {"square tilted by 0.3 rad on square", 4, 4, sq, sq, 0.0,
         0.5 + sq * cos(M_PI / 4 - 0.3) - ov, 0.0, 0.3, false},
        {"disk on disk", 0, 0, 0.5, 0.5, 0.0, 1.0 - ov, 0.0, 0.0, false},
        {"disk on square", 4, 0, sq, 0.5, 0.0, 1.0 - ov, 0.0, 0.0, false},
        {"square on disk", 0, 4, 0.5, sq, 0.0, 1.0 - ov, 0.0, 0.0, false},
    };
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
            const pair_case *c = &cases[k];
            sf_world *w = zero_g_world(engines[e]);
            grain(w, c->sides_a, c->ra, 0.0, 0.0, c->angle_a);
            grain(w, c->sides_b, c->rb, c->dx, c->dy, c->angle_b);
            sf_contact_view v;
            if (!only_contact(w, &v)) {
                print_error("%s on %s: no contact\n", c->name, sf_engine_name(engines[e]));
                fail();
            }
            const bool got = sf_contact_side_to_side(w, &v, TOUCH, PARALLEL);
            if (got != c->side_to_side) {
                print_error("%s on %s: side-to-side %d, expected %d (%d points, separations "
                            "%g %g)\n", c->name, sf_engine_name(engines[e]), got,
                            c->side_to_side, v.point_count, v.separation[0],
                            v.point_count > 1 ? v.separation[1] : NAN);
                fail();
            }
            sf_world_destroy(w);
        }
    }
}

/* The rule itself on a made-up two-point manifold: the angle between the faces decides. */
static void test_parallel_tolerance(void **state)
{
    (void)state;
    const double sq = M_SQRT1_2;
    const double tilts[] = {0.0, 0.02, 0.049, 0.051, 0.1, -0.03, -0.06};
    for (size_t k = 0; k < sizeof tilts / sizeof tilts[0]; k++) {
        sf_world *w = zero_g_world(SF_ENGINE_NATIVE);
        const sf_body_id a = grain(w, 4, sq, 0.0, 0.0, 0.0);
        const sf_body_id b = grain(w, 4, sq, 0.0, 3.0, tilts[k]); /* far: only the view counts */
        sf_contact_view v;
        memset(&v, 0, sizeof v);
        v.body_a = a;
        v.body_b = b;
        v.point_count = 2;
        v.normal = (sf_vec2){0.0, 1.0};
        v.points[0] = (sf_vec2){-0.3, 0.5};
        v.points[1] = (sf_vec2){0.3, 0.5};
        const bool expect = fabs(tilts[k]) <= PARALLEL;
        assert_int_equal(sf_contact_side_to_side(w, &v, TOUCH, PARALLEL), expect);
        /* a normal at the tilt of b: now a's face is the one off by the tilt */
        v.normal = (sf_vec2){-sin(tilts[k]), cos(tilts[k])};
        assert_int_equal(sf_contact_side_to_side(w, &v, TOUCH, PARALLEL), expect);
        /* one point, or a point beyond the touch tolerance, is never side to side */
        v.separation[1] = TOUCH + 0.001;
        assert_false(sf_contact_side_to_side(w, &v, TOUCH, PARALLEL));
        v.separation[1] = 0.0;
        v.point_count = 1;
        assert_false(sf_contact_side_to_side(w, &v, TOUCH, PARALLEL));
        v.point_count = 2;
        v.body_b = 12345;
        assert_false(sf_contact_side_to_side(w, &v, TOUCH, PARALLEL));
        sf_world_destroy(w);
    }
}

/* ---- silos ---------------------------------------------------------------------------------- */

static sf_silo *make(const sf_silo_def *def)
{
    sf_silo *s = NULL;
    char msg[512] = "";
    if (sf_silo_create(def, &s, msg, sizeof msg) != SF_OK) {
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

static const sf_silo_contact *find_contact(const sf_contact_network *net, sf_contact_kind kind,
                                           int a, int b)
{
    for (int k = 0; k < net->contact_count; k++) {
        const sf_silo_contact *c = &net->contacts[k];
        if (c->kind == kind && ((c->a == a && c->b == b) || (c->a == b && c->b == a)))
            return c;
    }
    return NULL;
}

static void measure_ok(const sf_silo *s, sf_clog_record *rec)
{
    char msg[256] = "";
    if (sf_clog_measure(s, NULL, rec, msg, sizeof msg) != SF_OK) {
        print_error("sf_clog_measure: %s\n", msg);
        fail();
    }
}

/* Four disks placed by hand as an arch over an outlet of 2.5 d, one more in the left corner:
 * the network, the base sides and the arch are known. */
static void test_hand_built_arch_in_a_silo(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        sf_silo_def def = sf_default_silo_def();
        def.engine = engines[e];
        def.grain_count = 5;
        def.width = 8.0;
        def.height = 10.0;
        def.aperture = 2.5;
        sf_silo *s = make(&def);
        assert_int_equal(sf_silo_open(s), SF_OK);
        /* an arch with every contact at distance 1, shrunk about the origin by c: the centres
         * are 0.999 apart and the feet 0.0005 into the base; the fifth grain 0.0005 into the
         * base and the left wall */
        const double c = 0.999, h = sqrt(1.0 - 0.81);
        const sf_vec2 p[5] = {{-1.4 * c, 0.5 * c}, {-0.5 * c, (0.5 + h) * c},
                              {0.5 * c, (0.5 + h) * c}, {1.4 * c, 0.5 * c},
                              {-4.0 + 0.5 * c, 0.5 * c}};
        for (int g = 0; g < 5; g++)
            assert_int_equal(sf_silo_set_grain_state(s, g, p[g], 0.0, (sf_vec2){0, 0}, 0.0),
                             SF_OK);
        step_ok(s);
        sf_clog_record rec;
        measure_ok(s, &rec);
        const sf_contact_network *net = &rec.net;
        assert_int_equal(net->node_count, 5);
        assert_int_equal(net->grain_contacts, 3);
        assert_int_equal(net->side_to_side, 0);
        assert_true(net->side_to_side_fraction == 0.0);
        for (int g = 0; g < 3; g++) {
            const sf_silo_contact *k = find_contact(net, SF_CONTACT_GRAIN, g, g + 1);
            assert_non_null(k);
            assert_int_equal(k->a, g); /* a < b, normal from a to b */
            const double nx = k->normal.x, ny = k->normal.y;
            const double dx = net->position[g + 1].x - net->position[g].x,
                         dy = net->position[g + 1].y - net->position[g].y;
            assert_true(nx * dx + ny * dy > 0.99 * hypot(dx, dy));
        }
        const sf_silo_contact *b0 = find_contact(net, SF_CONTACT_BASE, 0, -1),
                              *b3 = find_contact(net, SF_CONTACT_BASE, 3, -1),
                              *b4 = find_contact(net, SF_CONTACT_BASE, 4, -1),
                              *w4 = find_contact(net, SF_CONTACT_WALL, 4, -1);
        assert_non_null(b0);
        assert_non_null(b3);
        assert_non_null(b4);
        assert_non_null(w4);
        assert_int_equal(b0->base_side, SF_ARCH_BASE_LEFT);
        assert_int_equal(b3->base_side, SF_ARCH_BASE_RIGHT);
        assert_int_equal(b4->base_side, SF_ARCH_BASE_LEFT);
        assert_true(b0->normal.y < -0.99); /* from the grain down into the base */
        assert_true(w4->normal.x < -0.99); /* from the grain into the left wall */
        assert_null(find_contact(net, SF_CONTACT_BASE, 1, -1));
        assert_int_equal(net->contact_count, 3 + 4);
        assert_int_equal(net->base[0], SF_ARCH_BASE_LEFT);
        assert_int_equal(net->base[3], SF_ARCH_BASE_RIGHT);
        assert_int_equal(net->base[1], 0);
        const sf_arch *a = &rec.arch;
        assert_true(a->found);
        assert_int_equal(a->size, 4);
        for (int g = 0; g < 4; g++)
            assert_int_equal(a->ids[g], g);
        /* aspect ratio and y_cm from the grains' centres as the network reports them */
        double y[4], xl = net->position[0].x, xr = net->position[3].x;
        for (int g = 0; g < 4; g++)
            y[g] = net->position[g].y;
        const double lo = fmin(fmin(y[0], y[1]), fmin(y[2], y[3])),
                     hi = fmax(fmax(y[0], y[1]), fmax(y[2], y[3]));
        assert_true(fabs(a->aspect_ratio - 0.5 * (xr - xl) / (hi - lo)) < 1e-12);
        assert_true(fabs(a->y_cm - 0.25 * (y[0] + y[1] + y[2] + y[3])) < 1e-12);
        sf_clog_record_free(&rec);
        sf_silo_destroy(s);
    }
}

/* Two squares side by side on the base, a third on top straddling them: three grain-grain
 * contacts (one face to face between the bottom two, two face to face with the top one). */
static void test_side_to_side_fraction_in_a_silo(void **state)
{
    (void)state;
    for (int e = 0; e < ENGINE_COUNT; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        sf_silo_def def = sf_default_silo_def();
        def.engine = engines[e];
        def.grain_count = 4;
        def.width = 8.0;
        def.height = 10.0;
        def.aperture = 2.0;
        def.sides = 4;
        def.size_match = SF_MATCH_SIDE; /* side d: easy to place by hand */
        sf_silo *s = make(&def);
        /* squares of side 1 with the engine's skin of 0.01 around them, pressed 1 mm together
         * and into the base; the fourth falls freely far from the rest */
        const double skin = 0.01, h = 0.5 + skin - 0.001, side = 1.0 + 2.0 * skin - 0.001;
        const sf_vec2 p[4] = {{-3.0, h}, {-3.0 + side, h}, {-3.0 + 0.5 * side, h + side},
                              {2.5, 3.0}};
        const double ang[4] = {0.0, 0.0, 0.0, 0.4};
        for (int g = 0; g < 4; g++)
            assert_int_equal(sf_silo_set_grain_state(s, g, p[g], ang[g], (sf_vec2){0, 0}, 0.0),
                             SF_OK);
        step_ok(s);
        sf_clog_record rec;
        measure_ok(s, &rec);
        assert_int_equal(rec.net.grain_contacts, 3);
        assert_int_equal(rec.net.side_to_side, 3);
        assert_true(rec.net.side_to_side_fraction == 1.0);
        assert_false(rec.arch.found); /* nothing touches the base right of the outlet */
        sf_clog_record_free(&rec);
        sf_silo_destroy(s);
    }
}

/* A silo of a few hundred grains run until it clogs at D = 3 d; the arch on its contacts. */
static void check_real_clog(sf_engine_kind engine, int sides, uint64_t seed)
{
    sf_silo_def def = sf_default_silo_def();
    def.engine = engine;
    def.sides = sides;
    def.grain_count = 300;
    def.width = 12.0;
    def.height = 60.0;
    def.aperture = 3.0;
    def.seed = seed;
    def.clog_timeout = 1.0;
    def.settle_max_time = 8.0;
    def.max_time = 60.0;
    sf_silo *s = make(&def);
    while (sf_silo_phase(s) != SF_PHASE_DONE)
        step_ok(s);
    /* at D = 3 d these silos clog within a few exits (every seed and shape tried) */
    if (sf_silo_end_reason(s) != SF_END_CLOGGED) {
        print_error("%s, %d sides, seed %llu: %s after %d exits, no clog to check\n",
                    sf_engine_name(engine), sides, (unsigned long long)seed,
                    sf_end_reason_name(sf_silo_end_reason(s)), sf_silo_exit_count(s));
        fail();
    }
    sf_clog_record rec;
    measure_ok(s, &rec);
    const sf_contact_network *net = &rec.net;
    const sf_arch *a = &rec.arch;
    const double d = def.d, R = sf_silo_grain(s)->circumradius;
    double xl, xr;
    sf_silo_outlet(s, &xl, &xr);
    print_message("%s, %d sides, seed %llu: clogged after %d exits at t = %.2f s; %d grains, "
                  "%d grain contacts (%d side to side), arch of %d (chain %d), aspect %.3f, "
                  "y_cm %.3f d\n", sf_engine_name(engine), sides, (unsigned long long)seed,
                  sf_silo_exit_count(s), sf_silo_time(s), net->node_count, net->grain_contacts,
                  net->side_to_side, a->size, a->path_length, a->aspect_ratio, a->y_cm / d);
    assert_int_equal(net->node_count, sf_silo_grains_in_world(s));
    assert_true(a->found);
    assert_true(a->size >= 2);
    /* the chain starts on the left part of the base and ends on the right part */
    assert_true(net->base[a->path[0]] & SF_ARCH_BASE_LEFT);
    assert_true(net->base[a->path[a->path_length - 1]] & SF_ARCH_BASE_RIGHT);
    /* it spans the outlet: its ends beyond the edges, less a grain's reach */
    assert_true(a->x_min < xl + R);
    assert_true(a->x_max > xr - R);
    assert_true(a->x_min < 0.0 && a->x_max > 0.0);
    /* consecutive grains are in contact, and the arch runs left to right */
    for (int k = 0; k + 1 < a->path_length; k++) {
        const int ga = net->grain[a->path[k]], gb = net->grain[a->path[k + 1]];
        const sf_silo_contact *c = find_contact(net, SF_CONTACT_GRAIN, ga, gb);
        assert_non_null(c);
        const sf_vec2 pa = net->position[a->path[k]], pb = net->position[a->path[k + 1]];
        assert_true(hypot(pb.x - pa.x, pb.y - pa.y) <= 2.0 * R + 0.02 * d);
    }
    for (int k = 1; k < a->size; k++)
        assert_true(net->position[a->nodes[k]].x >= net->position[a->nodes[k - 1]].x);
    /* it lies above the base, over the outlet, and carries the column: every grain in it is
     * pressed by a contact */
    assert_true(a->y_min > 0.0 && a->y_min < 3.0 * d);
    assert_true(a->y_cm >= a->y_min && a->y_cm <= a->y_max);
    assert_true(a->aspect_ratio > 0.0 || isnan(a->aspect_ratio));
    /* nothing in the network is shorter: no grain touches both sides of the base */
    for (int i = 0; i < net->node_count; i++)
        assert_false(net->base[i] == (SF_ARCH_BASE_LEFT | SF_ARCH_BASE_RIGHT));
    /* the grains of a disk silo never touch side to side */
    if (sides == 0)
        assert_true(net->side_to_side == 0);
    /* reading again gives the same */
    sf_clog_record again;
    measure_ok(s, &again);
    assert_int_equal(again.arch.size, a->size);
    for (int k = 0; k < a->size; k++)
        assert_int_equal(again.arch.ids[k], a->ids[k]);
    sf_clog_record_free(&again);
    sf_clog_record_free(&rec);
    sf_silo_destroy(s);
}

static void test_real_clog_disks(void **state)
{
    (void)state;
    check_real_clog(SF_ENGINE_NATIVE, 0, 1);
}

static void test_real_clog_triangles(void **state)
{
    (void)state;
    check_real_clog(SF_ENGINE_NATIVE, 3, 1);
}

static void test_real_clog_box2d_squares(void **state)
{
    (void)state;
    if (sf_engine_available(SF_ENGINE_BOX2D))
        check_real_clog(SF_ENGINE_BOX2D, 4, 1);
}

static void test_bad_input(void **state)
{
    (void)state;
    sf_contact_network net;
    char msg[256];
    assert_int_equal(sf_contact_network_read(NULL, NULL, &net, msg, sizeof msg), SF_ERR_INVALID);
    sf_silo_def def = sf_default_silo_def();
    def.grain_count = 5;
    def.width = 8.0;
    def.height = 10.0;
    def.aperture = 2.0;
    sf_silo *s = make(&def);
    sf_contact_def cd = sf_default_contact_def();
    cd.touch_tolerance = -1.0;
    assert_int_equal(sf_contact_network_read(s, &cd, &net, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "touch tolerance -1 d"));
    cd = sf_default_contact_def();
    cd.parallel_tolerance = NAN;
    assert_int_equal(sf_contact_network_read(s, &cd, &net, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "parallel tolerance"));
    sf_contact_network_free(&net);
    sf_silo_destroy(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hand_made_pairs),
        cmocka_unit_test(test_parallel_tolerance),
        cmocka_unit_test(test_hand_built_arch_in_a_silo),
        cmocka_unit_test(test_side_to_side_fraction_in_a_silo),
        cmocka_unit_test(test_real_clog_disks),
        cmocka_unit_test(test_real_clog_triangles),
        cmocka_unit_test(test_real_clog_box2d_squares),
        cmocka_unit_test(test_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
