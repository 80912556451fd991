/* Study files: list and range expansion, errors with file and line, run names and seeds. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "siloflow/status.h"
#include "siloflow/study.h"

static void expect_values(const char *text, int n, const char *const *want)
{
    char **v = NULL;
    int count = 0;
    char msg[256];
    int rc = sf_study_expand_value(text, &v, &count, msg, sizeof msg);
    if (rc != SF_OK)
        print_error("'%s': %s\n", text, msg);
    assert_int_equal(rc, SF_OK);
    if (count != n)
        print_error("'%s': %d values, want %d\n", text, count, n);
    assert_int_equal(count, n);
    for (int i = 0; i < n; i++) {
        if (strcmp(v[i], want[i]) != 0)
            print_error("'%s'[%d] = '%s', want '%s'\n", text, i, v[i], want[i]);
        assert_string_equal(v[i], want[i]);
    }
    sf_study_free_values(v, count);
}

static void expect_error(const char *text, const char *fragment)
{
    char **v = NULL;
    int count = -1;
    char msg[256];
    assert_int_equal(sf_study_expand_value(text, &v, &count, msg, sizeof msg), SF_ERR_INVALID);
    assert_null(v);
    assert_int_equal(count, 0);
    if (!strstr(msg, fragment))
        print_error("'%s': message '%s' lacks '%s'\n", text, msg, fragment);
    assert_non_null(strstr(msg, fragment));
}

static void test_expand(void **state)
{
    (void)state;
    expect_values("disk", 1, (const char *const[]){"disk"});
    expect_values(" disk , triangle,square ", 3, (const char *const[]){"disk", "triangle", "square"});
    expect_values("6.0, 7.50, 1e1", 3, (const char *const[]){"6", "7.5", "10"});
    expect_values("4:6:1", 3, (const char *const[]){"4", "5", "6"});
    /* Stop included despite 0.1 not being exact in binary; values print as written. */
    expect_values("0.1:0.5:0.1", 5, (const char *const[]){"0.1", "0.2", "0.3", "0.4", "0.5"});
    /* A step that does not land on stop stops before it. */
    expect_values("4:7:2", 2, (const char *const[]){"4", "6"});
    expect_values("4 : 5 : 0.5, 10", 4, (const char *const[]){"4", "4.5", "5", "10"});
    expect_values("3:3:1", 1, (const char *const[]){"3"});
    /* Integers are kept as written (a 64-bit integer has more digits than a double). */
    expect_values("18446744073709551615", 1, (const char *const[]){"18446744073709551615"});
}

static void test_expand_errors(void **state)
{
    (void)state;
    expect_error("4,,6", "item 2 of the list is empty");
    expect_error("4,", "item 2 of the list is empty");
    expect_error("4:6", "start:stop:step");
    expect_error("4:6:1:2", "start:stop:step");
    expect_error("4:x:1", "range stop 'x' is not a number");
    expect_error("4:6:0", "step 0 must be > 0");
    expect_error("4:6:-1", "must be > 0");
    expect_error("6:4:1", "below its start");
    expect_error("0:1e9:1", "more than");
    expect_error("4, 4.0", "listed twice");
    expect_error("4:6:1, 5", "listed twice");
}

static void test_seeds(void **state)
{
    (void)state;
    /* Deterministic, distinct across realisations and base seeds. */
    assert_true(sf_study_seed(1, 0) == sf_study_seed(1, 0));
    assert_true(sf_study_seed(1, 0) != sf_study_seed(1, 1));
    assert_true(sf_study_seed(1, 0) != sf_study_seed(2, 0));
    /* SplitMix64's published first output for state 0. */
    assert_true(sf_study_seed(0, 0) == UINT64_C(0xe220a8397b1dcdaf));
}

static sf_study *load_ok(const char *text)
{
    sf_study *st = NULL;
    char msg[4096];
    int rc = sf_study_load_string(text, "s.ini", &st, msg, sizeof msg);
    if (rc != SF_OK)
        print_error("%s\n", msg);
    assert_int_equal(rc, SF_OK);
    return st;
}

static void load_error(const char *text, const char *fragment)
{
    sf_study *st = NULL;
    char msg[4096];
    assert_int_equal(sf_study_load_string(text, "s.ini", &st, msg, sizeof msg), SF_ERR_INVALID);
    assert_null(st);
    if (!strstr(msg, fragment))
        print_error("message '%s' lacks '%s'\n", msg, fragment);
    assert_non_null(strstr(msg, fragment));
}

static void test_names(void **state)
{
    (void)state;
    sf_study *st = load_ok("[silo]\nwidth = 12\naperture = 4, 6.0\n"
                           "[grains]\nshape = disk, triangle\ncount = 100, 200\nfriction = 0.3\n"
                           "[sweep]\nrealizations = 3\nbase_seed = 9\n");
    assert_int_equal(st->condition_count, 8);
    assert_int_equal(sf_study_run_count(st), 24);
    sf_study_run r;
    assert_int_equal(sf_study_run_at(st, 0, &r), SF_OK);
    /* The four condition keys always, other varied keys after, realisation last; the last key
     * of the file varies fastest among conditions, the realisation fastest of all. */
    assert_string_equal(r.name, "disk_area_mu0.3_D4_grains.count-100_r000");
    assert_int_equal(sf_study_run_at(st, 1, &r), SF_OK);
    assert_string_equal(r.name, "disk_area_mu0.3_D4_grains.count-100_r001");
    assert_true(r.seed == sf_study_seed(9, 1));
    assert_int_equal(sf_study_run_at(st, 3, &r), SF_OK);
    assert_string_equal(r.name, "disk_area_mu0.3_D4_grains.count-200_r000");
    assert_int_equal(sf_study_run_at(st, 23, &r), SF_OK);
    assert_string_equal(r.name, "triangle_area_mu0.3_D6_grains.count-200_r002");
    assert_int_equal(r.realization, 2);
    assert_int_equal(sf_study_run_at(st, 24, &r), SF_ERR_INVALID);

    /* The configuration of a run: the study's values and the realisation's seed. */
    sf_config c;
    char msg[1024];
    assert_int_equal(sf_study_run_config(st, &r, &c, msg, sizeof msg), SF_OK);
    assert_true(c.silo.seed == sf_study_seed(9, 2));
    assert_int_equal(c.silo.grain_count, 200);
    assert_int_equal(c.silo.sides, 3);
    assert_true(c.silo.aperture == 6.0);
    assert_true(c.silo.friction == 0.3);
    assert_true(c.silo.width == 12.0);
    sf_study_free(st);

    /* A study without lists is one condition named by its defaults. */
    st = load_ok("[grains]\ncount = 100\n");
    assert_int_equal(sf_study_run_count(st), 1);
    sf_study_run_at(st, 0, &r);
    assert_string_equal(r.name, "disk_area_mu0.5_D10_r000");
    assert_true(r.seed == sf_study_seed(1, 0));
    sf_study_free(st);

    /* Polygons by sides. */
    st = load_ok("[grains]\nshape = polygon\nsides = 7, 8\ncount = 100\n");
    sf_study_run_at(st, 1, &r);
    assert_string_equal(r.name, "polygon8_area_mu0.5_D10_r000");
    sf_study_free(st);
}

static void test_load_errors(void **state)
{
    (void)state;
    load_error("[silo]\naperture = 4,,6\n", "s.ini:2: silo.aperture = 4,,6: item 2 of the list is empty");
    load_error("[silo]\n\naperture = 4:6\n", "s.ini:3:");
    load_error("[silo]\napertrue = 4\n", "s.ini:2");
    load_error("[silo]\napertrue = 4\n", "aperture");
    load_error("[grains]\nfriction = 0.5, -1\n", "s.ini:2");
    load_error("[grains]\nshape = disk, blob\n", "blob");
    load_error("[run]\nseed = 3\n", "run.seed cannot be set");
    load_error("[silo]\naperture = 4\naperture = 5\n", "given twice (first at line 2)");
    load_error("[sweep]\nrealizations = 0\n", "s.ini:2: sweep.realizations");
    load_error("[sweep]\nrealisations = 2\n", "unknown key sweep.realisations");
    load_error("[sweep]\nbase_seed = -1\n", "sweep.base_seed");
    load_error("[silo\naperture = 4\n", "s.ini:1: \"[silo\": a section line must end with ']'");
    /* Values valid alone but not together: every combination is resolved before any run. */
    load_error("[silo]\nwidth = 10, 20\naperture = 12\n", "silo.width=10");

    sf_study *st = NULL;
    char msg[512];
    assert_int_equal(sf_study_load("/nonexistent/study.ini", &st, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "/nonexistent/study.ini"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_expand), cmocka_unit_test(test_expand_errors),
        cmocka_unit_test(test_seeds),  cmocka_unit_test(test_names),
        cmocka_unit_test(test_load_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
