/* Outlet profiles: strip sampling, flux density from exit events, and the self-similar fits. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <math.h>

#include "siloflow/profiles.h"

static sf_profiles *make(double x_left, double x_right, double strip, double bin)
{
    sf_profiles_def def = sf_default_profiles_def();
    def.strip = strip;
    def.bin = bin;
    sf_profiles *p = NULL;
    char msg[256];
    assert_int_equal(sf_profiles_create(&def, 1.0, x_left, x_right, &p, msg, sizeof msg), SF_OK);
    return p;
}

static void flux_from_exits(void **state)
{
    (void)state;
    sf_profiles *p = make(-2.0, 2.0, 1.0, 0.5);
    assert_int_equal(sf_profiles_bin_count(p), 8);
    sf_exit_event ev[5];
    memset(ev, 0, sizeof ev);
    ev[0] = (sf_exit_event){.grain = 0, .t = 1.5, .x = -1.9, .mass = 0.2};
    ev[1] = (sf_exit_event){.grain = 1, .t = 2.0, .x = -1.6, .mass = 0.3};
    ev[2] = (sf_exit_event){.grain = 2, .t = 2.9, .x = 0.1, .mass = 0.5};
    ev[3] = (sf_exit_event){.grain = 3, .t = 3.0, .x = 0.1, .mass = 9.0}; /* after the window */
    ev[4] = (sf_exit_event){.grain = 4, .t = 0.5, .x = 0.1, .mass = 9.0}; /* before */
    assert_int_equal(sf_profiles_set_exits(p, ev, 5, 1.0, 3.0), SF_OK);
    sf_profile_bin b;
    sf_profiles_bin(p, 0, &b);
    assert_true(fabs(b.x + 1.75) < 1e-15);
    assert_int_equal(b.exits, 2);
    assert_true(fabs(b.flux - 0.5 / (0.5 * 2.0)) < 1e-15);
    sf_profiles_bin(p, 4, &b);
    assert_int_equal(b.exits, 1);
    assert_true(fabs(b.flux - 0.5 / (0.5 * 2.0)) < 1e-15);
    sf_profiles_bin(p, 7, &b);
    assert_true(b.exits == 0 && b.flux == 0.0);
    /* a new window replaces the old count */
    assert_int_equal(sf_profiles_set_exits(p, ev, 5, 0.0, 10.0), SF_OK);
    sf_profiles_bin(p, 4, &b);
    assert_int_equal(b.exits, 3);
    assert_int_equal(sf_profiles_set_exits(p, ev, 5, 3.0, 3.0), SF_ERR_INVALID);
    sf_profiles_destroy(p);
}

/* A rectangle spanning one bin's width, of height h, standing on the base. */
static sf_body_view bar(double x_centre, double width, double h, double v, sf_vec2 *store)
{
    sf_body_view b;
    memset(&b, 0, sizeof b);
    b.type = SF_SHAPE_POLYGON;
    b.position = (sf_vec2){x_centre, 0.5 * h};
    store[0] = (sf_vec2){-0.5 * width, -0.5 * h};
    store[1] = (sf_vec2){0.5 * width, -0.5 * h};
    store[2] = (sf_vec2){0.5 * width, 0.5 * h};
    store[3] = (sf_vec2){-0.5 * width, 0.5 * h};
    b.vertices = store;
    b.vertex_count = 4;
    b.radius = 0.5 * hypot(width, h);
    b.velocity = (sf_vec2){0.0, -v};
    return b;
}

/* Bins filled to exactly phi(x) with grains moving at exactly v(x): the fits give back v0,
 * phi0 and nu with R^2 = 1. */
static void fits_recover_forms(void **state)
{
    (void)state;
    const double D = 6.0, v0 = 1.7, phi0 = 0.83, nu = 2.6, strip = 1.0, bin = 0.5;
    sf_profiles *p = make(-0.5 * D, 0.5 * D, strip, bin);
    int nb = sf_profiles_bin_count(p);
    assert_int_equal(nb, 12);
    sf_body_view bodies[12];
    sf_vec2 store[12][4];
    for (int k = 0; k < nb; ++k) {
        double x = -0.5 * D + (k + 0.5) * bin;
        double phi = sf_profile_phi_model(phi0, nu, D, x);
        bodies[k] = bar(x, bin, phi * strip, sf_profile_velocity_model(v0, D, x), store[k]);
    }
    for (int s = 0; s < 3; ++s)
        assert_int_equal(sf_profiles_sample_bodies(p, bodies, nb), SF_OK);
    sf_profile_bin b;
    sf_profiles_bin(p, 3, &b);
    assert_int_equal(b.count, 3);
    assert_true(fabs(b.phi - sf_profile_phi_model(phi0, nu, D, b.x)) < 1e-14);
    sf_outlet_fit fit;
    char msg[256];
    assert_int_equal(sf_profiles_fit(p, &fit, msg, sizeof msg), SF_OK);
    assert_true(fit.velocity_ok && fit.phi_ok);
    assert_true(fabs(fit.v0 - v0) < 1e-10);
    assert_true(fabs(fit.phi0 - phi0) < 1e-8);
    assert_true(fabs(fit.nu - nu) < 1e-6);
    assert_true(fit.velocity_r2 > 1.0 - 1e-12 && fit.phi_r2 > 1.0 - 1e-12);
    assert_int_equal(fit.points_velocity, 12);
    assert_int_equal(fit.points_phi, 12);
    sf_profiles_destroy(p);
}

/* Fills the bins of an outlet of width D to phi(x) = phi_of(x) (grains at rest) and fits. */
static void fit_profile(double D, double (*phi_of)(double x, double D), sf_outlet_fit *fit,
                        char *msg, size_t len)
{
    const double strip = 1.0, bin = 0.5;
    sf_profiles *p = make(-0.5 * D, 0.5 * D, strip, bin);
    int nb = sf_profiles_bin_count(p);
    sf_body_view bodies[64];
    sf_vec2 store[64][4];
    assert_true(nb <= 64);
    for (int k = 0; k < nb; ++k) {
        double x = -0.5 * D + (k + 0.5) * bin;
        bodies[k] = bar(x, bin, phi_of(x, D) * strip, 1.0, store[k]);
    }
    assert_int_equal(sf_profiles_sample_bodies(p, bodies, nb), SF_OK);
    assert_int_equal(sf_profiles_fit(p, fit, msg, len), SF_OK);
    sf_profiles_destroy(p);
}

/* Rising towards the edges: exactly the form with 1/nu = -0.3 (nu = -3.3). */
static double phi_rising(double x, double D) { return sf_profile_phi_model(0.5, -1.0 / 0.3, D, x); }
/* Flat, with a small alternating scatter: 1/nu = 0 within its error. */
static double phi_flat(double x, double D)
{
    return 0.6 + 0.01 * (((int)floor(2.0 * (x + D)) % 2) ? 1.0 : -1.0);
}

/* A negative or unbounded nu is no packing profile: the fit fails, says why, leaves NaN. */
static void unphysical_nu_fails(void **state)
{
    (void)state;
    sf_outlet_fit fit;
    char msg[512];
    fit_profile(6.0, phi_rising, &fit, msg, sizeof msg);
    assert_true(fit.velocity_ok);
    assert_false(fit.phi_ok);
    assert_true(isnan(fit.nu) && isnan(fit.nu_stderr) && isnan(fit.phi0));
    if (!strstr(msg, "outlet packing-fraction fit: nu = -3.33 is negative"))
        fail_msg("message: %s", msg);
    fit_profile(6.0, phi_flat, &fit, msg, sizeof msg);
    assert_false(fit.phi_ok);
    assert_true(isnan(fit.nu));
    if (!strstr(msg, "outlet packing-fraction fit: nu is unbounded"))
        fail_msg("message: %s", msg);
}

/* Only grains centred in the strip count for the velocity; every grain touching the strip
 * counts for phi by its exact overlap; grains beside the outlet do not count. */
static void strip_selection(void **state)
{
    (void)state;
    sf_profiles *p = make(-1.0, 1.0, 1.0, 1.0);
    sf_body_view b[3];
    memset(b, 0, sizeof b);
    for (int k = 0; k < 3; ++k) {
        b[k].type = SF_SHAPE_DISK;
        b[k].radius = 0.5;
        b[k].velocity = (sf_vec2){0.0, -2.0};
    }
    b[0].position = (sf_vec2){-0.5, 1.25}; /* centre above the strip, lower quarter... in it */
    b[1].position = (sf_vec2){0.5, 0.5};   /* wholly in the right bin */
    b[2].position = (sf_vec2){3.0, 0.5};   /* beside the outlet */
    assert_int_equal(sf_profiles_sample_bodies(p, b, 3), SF_OK);
    sf_profile_bin left, right;
    sf_profiles_bin(p, 0, &left);
    sf_profiles_bin(p, 1, &right);
    assert_int_equal(left.count, 0);
    assert_true(isnan(left.v));
    double h = 0.25, seg = 0.25 * acos(h / 0.5) - h * sqrt(0.25 - h * h);
    assert_true(fabs(left.phi - seg) < 1e-14);
    assert_int_equal(right.count, 1);
    assert_true(right.v == 2.0);
    assert_true(fabs(right.phi - M_PI * 0.25) < 1e-14);
    sf_profiles_destroy(p);
}

static void rejects_bad_input(void **state)
{
    (void)state;
    sf_profiles_def def = sf_default_profiles_def();
    sf_profiles *p = NULL;
    char msg[256];
    def.strip = -1.0;
    assert_int_equal(sf_profiles_create(&def, 1.0, -1, 1, &p, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "fields.strip"));
    def = sf_default_profiles_def();
    def.bin = 0.0;
    assert_int_equal(sf_profiles_create(&def, 1.0, -1, 1, &p, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "fields.bin"));
    def = sf_default_profiles_def();
    assert_int_equal(sf_profiles_create(&def, 1.0, 1, -1, &p, msg, sizeof msg), SF_ERR_INVALID);
    assert_null(p);
    /* no data: the fits fail and say so, without failing the call */
    p = make(-1.0, 1.0, 1.0, 0.5);
    sf_outlet_fit fit;
    assert_int_equal(sf_profiles_fit(p, &fit, msg, sizeof msg), SF_OK);
    assert_false(fit.velocity_ok);
    assert_false(fit.phi_ok);
    assert_true(isnan(fit.v0) && isnan(fit.nu));
    assert_true(strlen(msg) > 0);
    sf_body_view b;
    memset(&b, 0, sizeof b);
    b.type = SF_SHAPE_DISK;
    b.radius = 0.5;
    b.position.y = NAN;
    assert_int_equal(sf_profiles_sample_bodies(p, &b, 1), SF_ERR_NONFINITE);
    assert_int_equal(sf_profiles_samples(p), 0);
    sf_profiles_destroy(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(flux_from_exits),
        cmocka_unit_test(fits_recover_forms),
        cmocka_unit_test(unphysical_nu_fails),
        cmocka_unit_test(strip_selection),
        cmocka_unit_test(rejects_bad_input),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
