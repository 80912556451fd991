/* The cell-field accumulator: exact area bookkeeping, per-cell averages, sampling rules. */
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

typedef struct rng {
    uint64_t s;
} rng;

static double uniform(rng *g, double a, double b)
{
    uint64_t z = (g->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    z ^= z >> 31;
    return a + (b - a) * ((double)(z >> 11) * 0x1.0p-53);
}

static sf_body_view disk_view(double x, double y, double r)
{
    sf_body_view b;
    memset(&b, 0, sizeof b);
    b.type = SF_SHAPE_DISK;
    b.position = (sf_vec2){x, y};
    b.radius = r;
    b.area = M_PI * r * r;
    b.mass = 0.01 * b.area;
    b.inertia = 0.5 * b.mass * r * r;
    return b;
}

/* A regular n-gon of circumradius R about its centroid (vertices stored in *store). */
static sf_body_view polygon_view(double x, double y, double angle, int n, double R, sf_vec2 *store)
{
    sf_body_view b;
    memset(&b, 0, sizeof b);
    b.type = SF_SHAPE_POLYGON;
    b.position = (sf_vec2){x, y};
    b.angle = angle;
    b.vertex_count = n;
    for (int k = 0; k < n; ++k)
        store[k] = (sf_vec2){R * cos(2.0 * M_PI * k / n), R * sin(2.0 * M_PI * k / n)};
    b.vertices = store;
    b.radius = R;
    b.area = 0.5 * n * R * R * sin(2.0 * M_PI / n);
    b.mass = 0.01 * b.area;
    b.inertia = b.mass * R * R / 6.0 * (2.0 + cos(2.0 * M_PI / n));
    return b;
}

static sf_fields *make_grid(double cell, double x0, double x1, double y0, double y1)
{
    sf_fields_def def = sf_default_fields_def();
    def.cell = cell;
    sf_fields *f = NULL;
    char msg[256];
    assert_int_equal(sf_fields_create(&def, 1.0, x0, x1, y0, y1, &f, msg, sizeof msg), SF_OK);
    return f;
}

static double sum_all(const sf_fields *f, const double *sums)
{
    const sf_fields_grid *g = sf_fields_get_grid(f);
    double s = 0.0;
    for (int k = 0; k < g->nx * g->ny; ++k)
        s += sums[k];
    return s;
}

/* The areas of one grain over all cells add up to its area: disks and polygons placed at
 * random, on cell corners (where four cells share it), and across the domain's walls (where
 * only the part inside counts). */
static void area_partition(void **state)
{
    (void)state;
    sf_fields *f = make_grid(1.0, -10.0, 10.0, 0.0, 30.0);
    const sf_fields_grid *g = sf_fields_get_grid(f);
    double *sums = calloc((size_t)g->nx * g->ny, sizeof *sums);
    const sf_rect domain = {g->x0, g->y0, g->x1, g->y1};
    rng r = {2024};
    for (int k = 0; k < 3000; ++k) {
        double x, y;
        switch (k % 3) {
        case 0: /* anywhere, walls included */
            x = uniform(&r, -10.6, 10.6);
            y = uniform(&r, -0.6, 30.6);
            break;
        case 1: /* on a cell corner */
            x = floor(uniform(&r, -10.0, 10.0)) + uniform(&r, -1e-9, 1e-9);
            y = floor(uniform(&r, 0.0, 30.0)) + uniform(&r, -1e-9, 1e-9);
            break;
        default: { /* on a wall or the base */
            bool wall = uniform(&r, 0.0, 1.0) < 0.5;
            x = wall ? 10.0 - uniform(&r, -0.4, 0.4) : uniform(&r, -10.0, 10.0);
            y = wall ? uniform(&r, 0.0, 30.0) : uniform(&r, -0.4, 0.4);
            break;
        }
        }
        memset(sums, 0, (size_t)g->nx * g->ny * sizeof *sums);
        sf_vec2 store[SF_MAX_POLYGON_VERTICES];
        sf_body_view b;
        int sides = (k / 3) % 6; /* 0 = disk, then 3..7 sides */
        if (sides == 0)
            b = disk_view(x, y, uniform(&r, 0.2, 1.3));
        else
            b = polygon_view(x, y, uniform(&r, 0.0, 6.3), sides + 2, uniform(&r, 0.2, 1.3), store);
        assert_int_equal(sf_fields_spread_area(f, &b, sums), SF_OK);
        double expect;
        if (sides == 0) {
            expect = sf_overlap_disk_rect(b.position, b.radius, domain);
        } else {
            sf_vec2 w[SF_MAX_POLYGON_VERTICES];
            int n = sf_body_world_vertices(&b, w);
            expect = sf_overlap_polygon_rect(w, n, domain);
        }
        bool inside = x - b.radius > -10.0 && x + b.radius < 10.0 && y - b.radius > 0.0 &&
                      y + b.radius < 30.0;
        if (inside) /* a grain clear of the walls puts its whole area into the cells */
            expect = b.area;
        double got = sum_all(f, sums);
        if (fabs(got - expect) > 1e-13 * fmax(1.0, expect))
            fail_msg("grain %d (%d sides) at (%g, %g): cells sum to %.17g, area %.17g", k,
                     sides ? sides + 2 : 0, x, y, got, expect);
    }
    free(sums);
    sf_fields_destroy(f);
}

/* A grain at a known velocity gives that velocity and its energies in the cell of its centre,
 * whatever the number of samples; all other cells have no average. */
static void single_grain_averages(void **state)
{
    (void)state;
    sf_fields *f = make_grid(1.0, -10.0, 10.0, 0.0, 20.0);
    sf_vec2 store[SF_MAX_POLYGON_VERTICES];
    sf_body_view b = polygon_view(3.5, 7.5, 0.3, 3, 0.4, store);
    b.velocity = (sf_vec2){0.7, -1.9};
    b.angular_velocity = 4.0;
    for (int s = 0; s < 5; ++s)
        assert_int_equal(sf_fields_sample_bodies(f, &b, 1), SF_OK);
    assert_int_equal(sf_fields_samples(f), 5);
    sf_field_cell c;
    assert_int_equal(sf_fields_cell(f, 13, 7, &c), SF_OK);
    assert_true(c.x == 3.5 && c.y == 7.5);
    assert_int_equal(c.count, 5);
    assert_true(fabs(c.vx - 0.7) < 1e-15 && fabs(c.vy + 1.9) < 1e-15);
    assert_true(fabs(c.kt - 0.5 * b.mass * (0.49 + 3.61)) < 1e-15 * b.mass * 10);
    assert_true(fabs(c.kr - 0.5 * b.inertia * 16.0) < 1e-15 * b.inertia * 10);
    /* the grain (circumradius 0.4 about the cell centre) lies wholly in its cell */
    assert_true(fabs(c.phi - b.area) < 1e-15);
    const sf_fields_grid *g = sf_fields_get_grid(f);
    for (int j = 0; j < g->ny; ++j)
        for (int i = 0; i < g->nx; ++i) {
            if (i == 13 && j == 7)
                continue;
            assert_int_equal(sf_fields_cell(f, i, j, &c), SF_OK);
            assert_int_equal(c.count, 0);
            assert_true(isnan(c.vx) && isnan(c.kt));
            assert_true(c.phi == 0.0);
        }
    sf_fields_destroy(f);
}

/* Velocities average over (grain, sample) pairs, packing fraction over samples. */
static void averages_over_grains_and_samples(void **state)
{
    (void)state;
    sf_fields *f = make_grid(2.0, 0.0, 4.0, 0.0, 4.0);
    sf_body_view b[2] = {disk_view(0.7, 0.7, 0.5), disk_view(1.3, 1.3, 0.5)};
    b[0].velocity = (sf_vec2){1.0, 0.0};
    b[1].velocity = (sf_vec2){3.0, -2.0};
    assert_int_equal(sf_fields_sample_bodies(f, b, 2), SF_OK);
    assert_int_equal(sf_fields_sample_bodies(f, b, 1), SF_OK); /* only the first */
    sf_field_cell c;
    sf_fields_cell(f, 0, 0, &c);
    assert_int_equal(c.count, 3);
    assert_true(fabs(c.vx - 5.0 / 3.0) < 1e-15);
    assert_true(fabs(c.vy + 2.0 / 3.0) < 1e-15);
    double a = M_PI * 0.25;
    assert_true(fabs(c.phi - 3.0 * a / (2.0 * 4.0)) < 1e-15);
    double ke = 0.5 * b[0].mass * (1.0 + 1.0 + 13.0) / 3.0;
    assert_true(fabs(c.kt - ke) < 1e-15);
    assert_true(c.kr == 0.0);
    sf_fields_destroy(f);
}

/* Cells sticking out of the domain count only their inside part as their area. */
static void partial_cells(void **state)
{
    (void)state;
    sf_fields *f = make_grid(1.0, 0.0, 2.5, 0.0, 1.0);
    const sf_fields_grid *g = sf_fields_get_grid(f);
    assert_int_equal(g->nx, 3);
    assert_int_equal(g->ny, 1);
    sf_vec2 sq[4] = {{-0.25, -0.25}, {0.25, -0.25}, {0.25, 0.25}, {-0.25, 0.25}};
    sf_body_view b;
    memset(&b, 0, sizeof b);
    b.type = SF_SHAPE_POLYGON;
    b.position = (sf_vec2){2.25, 0.5};
    b.vertex_count = 4;
    b.vertices = sq;
    b.radius = sqrt(0.125);
    assert_int_equal(sf_fields_sample_bodies(f, &b, 1), SF_OK);
    sf_field_cell c;
    sf_fields_cell(f, 2, 0, &c);
    assert_true(fabs(c.phi - 0.5) < 1e-15); /* 0.25 of grain over 0.5 of cell */
    /* a grid exactly k cells wide has k cells despite rounding */
    sf_fields *h = make_grid(0.1, -1.0, 1.0, 0.0, 0.3);
    assert_int_equal(sf_fields_get_grid(h)->nx, 20);
    assert_int_equal(sf_fields_get_grid(h)->ny, 3);
    sf_fields_destroy(h);
    sf_fields_destroy(f);
}

/* Walls and other static bodies are never grains. */
static void skips_walls_and_static(void **state)
{
    (void)state;
    sf_fields *f = make_grid(1.0, 0.0, 4.0, 0.0, 4.0);
    sf_body_view b[3] = {disk_view(0.5, 0.5, 0.4), disk_view(1.5, 0.5, 0.4),
                         disk_view(2.5, 0.5, 0.4)};
    b[0].is_static = true;
    b[1].user_data = UINT64_MAX;
    b[2].user_data = 7;
    assert_int_equal(sf_fields_sample_bodies(f, b, 3), SF_OK);
    sf_field_cell c;
    sf_fields_cell(f, 0, 0, &c);
    assert_true(c.phi == 0.0 && c.count == 0);
    sf_fields_cell(f, 1, 0, &c);
    assert_true(c.phi == 0.0 && c.count == 0);
    sf_fields_cell(f, 2, 0, &c);
    assert_true(c.phi > 0.0 && c.count == 1);
    sf_fields_destroy(f);
}

static void rejects_bad_input(void **state)
{
    (void)state;
    sf_fields_def def = sf_default_fields_def();
    sf_fields *f = (sf_fields *)&def; /* must be reset to NULL on failure */
    char msg[256] = "";
    def.cell = 0.0;
    assert_int_equal(sf_fields_create(&def, 1.0, 0, 1, 0, 1, &f, msg, sizeof msg), SF_ERR_INVALID);
    assert_null(f);
    assert_non_null(strstr(msg, "fields.cell"));
    def = sf_default_fields_def();
    def.every = 0;
    assert_int_equal(sf_fields_create(&def, 1.0, 0, 1, 0, 1, &f, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "fields.every"));
    def = sf_default_fields_def();
    def.cell = 1e-6;
    assert_int_equal(sf_fields_create(&def, 1.0, -10, 10, 0, 200, &f, msg, sizeof msg),
                     SF_ERR_INVALID);
    def = sf_default_fields_def();
    assert_int_equal(sf_fields_create(&def, 1.0, 1, 0, 0, 1, &f, msg, sizeof msg), SF_ERR_INVALID);
    assert_int_equal(sf_fields_create(&def, NAN, 0, 1, 0, 1, &f, msg, sizeof msg), SF_ERR_INVALID);

    f = make_grid(1.0, 0.0, 4.0, 0.0, 4.0);
    sf_body_view b[2] = {disk_view(0.5, 0.5, 0.4), disk_view(1.5, 0.5, 0.4)};
    b[1].velocity.x = NAN;
    assert_int_equal(sf_fields_sample_bodies(f, b, 2), SF_ERR_NONFINITE);
    assert_int_equal(sf_fields_samples(f), 0);
    sf_field_cell c;
    sf_fields_cell(f, 0, 0, &c);
    assert_true(c.phi == 0.0 && c.count == 0); /* nothing half-added */
    assert_int_equal(sf_fields_cell(f, 4, 0, &c), SF_ERR_INVALID);
    assert_int_equal(sf_fields_cell(f, 0, -1, &c), SF_ERR_INVALID);
    sf_fields_destroy(f);
    sf_fields_destroy(NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(area_partition),
        cmocka_unit_test(single_grain_averages),
        cmocka_unit_test(averages_over_grains_and_samples),
        cmocka_unit_test(partial_cells),
        cmocka_unit_test(skips_walls_and_static),
        cmocka_unit_test(rejects_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
