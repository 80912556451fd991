/* Configuration: the paper's defaults, files and --set overrides, every kind of bad input, and
 * printing that reads back to the same configuration. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "config/config_keys.h"
#include "siloflow/config.h"
#include "siloflow/fields.h"
#include "siloflow/profiles.h"

static char msg[8192];

#define assert_contains(hay, needle)                                                              \
    do {                                                                                          \
        if (!strstr((hay), (needle)))                                                             \
            fail_msg("expected \"%s\" in:\n%s", (needle), (hay));                                 \
    } while (0)

static int load(sf_config *c, const char *text)
{
    sf_config_default(c);
    return sf_config_load_string(c, text, "test.ini", msg, sizeof msg);
}

static int load_resolve(sf_config *c, const char *text)
{
    int rc = load(c, text);
    if (rc != SF_OK)
        return rc;
    return sf_config_resolve(c, msg, sizeof msg);
}

/* The paper's setup, as issue text and paper state it. */
static void test_defaults_are_the_paper(void **state)
{
    (void)state;
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    assert_true(c.resolved);
    assert_true(c.silo.width == 20.0);
    assert_true(c.silo.height == 200.0);
    assert_true(c.silo.aperture == 10.0);
    assert_int_equal(c.silo.grain_count, 2000);
    assert_int_equal(c.shape, SF_GRAIN_DISK);
    assert_int_equal(c.silo.sides, 0);
    assert_int_equal(c.silo.size_match, SF_MATCH_AREA);
    assert_true(c.silo.density == 0.01);
    assert_true(c.silo.friction == 0.5);
    assert_true(c.silo.restitution == 0.01);
    assert_true(c.silo.wall_friction == 0.5);
    assert_int_equal(c.silo.engine, SF_ENGINE_NATIVE);
    assert_true(c.silo.clog_timeout == 5.0);
    assert_true(c.window_start == 0.1);
    assert_true(c.window_end == 0.7);
    /* dt = 0.025 sqrt(d/g) unless given */
    assert_true(c.silo.dt == 0.0);
    assert_true(c.gravity == 9.81);
}

static void test_file_values_and_comments(void **state)
{
    (void)state;
    sf_config c;
    const char *text = "; a study of triangles\n"
                       "# hash comments too\n"
                       "\n"
                       "[silo]\n"
                       "  aperture = 6.5   ; inline comment\n"
                       "[grains]\n"
                       "shape = triangle\n"
                       "size_match = circumradius\n"
                       "count: 300\n"
                       "friction=0.8\n"
                       "[run]\n"
                       "seed = 18446744073709551615\n"
                       "[output]\n"
                       "snapshots = no\n";
    assert_int_equal(load_resolve(&c, text), SF_OK);
    assert_true(c.silo.aperture == 6.5);
    assert_int_equal(c.silo.sides, 3);
    assert_int_equal(c.silo.size_match, SF_MATCH_CIRCUMRADIUS);
    assert_int_equal(c.silo.grain_count, 300);
    assert_true(c.silo.friction == 0.8);
    /* walls.friction follows the grains' unless given */
    assert_true(c.silo.wall_friction == 0.8);
    assert_true(c.silo.seed == UINT64_MAX);
    assert_false(c.snapshots);
    int i = sf_config_key_find("silo", "aperture");
    assert_true(i >= 0 && c.is_set[i]);
    assert_string_equal(c.where[i], "test.ini:5");
}

/* Files written on other systems: a byte-order mark and CRLF line ends. */
static void test_bom_and_crlf(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load_resolve(&c, "\xEF\xBB\xBF[silo]\r\naperture = 7\r\n[grains]\r\ncount = 40\r\n"),
                     SF_OK);
    assert_true(c.silo.aperture == 7.0);
    assert_int_equal(c.silo.grain_count, 40);
}

static void test_set_overrides_file(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load(&c, "[grains]\nfriction = 0.3\n[walls]\nfriction = 0.9\n"), SF_OK);
    assert_int_equal(sf_config_set(&c, "grains.friction=1.25", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, " grains.shape = polygon ", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, "grains.sides=7", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    assert_true(c.silo.friction == 1.25);
    assert_true(c.silo.wall_friction == 0.9); /* given explicitly: not following */
    assert_int_equal(c.silo.sides, 7);
    int i = sf_config_key_find("grains", "friction");
    assert_string_equal(c.where[i], "--set grains.friction=1.25");
}

static void test_unknown_section_suggests(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load(&c, "[silo]\nwidth = 20\n[grain]\ncount = 10\n"), SF_ERR_INVALID);
    assert_contains(msg, "test.ini:3");
    assert_contains(msg, "unknown section [grain]");
    assert_contains(msg, "did you mean [grains]?");
    /* the list of sections is complete */
    for (int i = 0; i < sf_config_key_count(); i++) {
        char section[64];
        snprintf(section, sizeof section, " %s", sf_config_key_at(i)->section);
        assert_contains(msg, section);
    }
    /* its keys are not reported again one by one */
    assert_null(strstr(msg, "count"));
}

static void test_unknown_key_suggests(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load(&c, "[grains]\nfrction = 0.4\n"), SF_ERR_INVALID);
    assert_contains(msg, "test.ini:2");
    assert_contains(msg, "unknown key grains.frction");
    assert_contains(msg, "did you mean grains.friction?");
    /* the right name in the wrong section */
    assert_int_equal(load(&c, "[silo]\ncount = 10\n"), SF_ERR_INVALID);
    assert_contains(msg, "did you mean grains.count?");
    /* and through --set */
    sf_config_default(&c);
    assert_int_equal(sf_config_set(&c, "silo.apperture=4", msg, sizeof msg), SF_ERR_INVALID);
    assert_contains(msg, "--set silo.apperture=4");
    assert_contains(msg, "did you mean silo.aperture?");
    assert_int_equal(sf_config_set(&c, "grian.count=4", msg, sizeof msg), SF_ERR_INVALID);
    assert_contains(msg, "did you mean [grains]?");
}

static void test_wrong_types(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load(&c, "[grains]\ncount = many\n"), SF_ERR_INVALID);
    assert_contains(msg, "test.ini:2: grains.count: \"many\" is not an integer");
    assert_contains(msg, "allowed: an integer from 1 to");
    assert_int_equal(load(&c, "[grains]\ncount = 12.5\n"), SF_ERR_INVALID);
    assert_contains(msg, "not an integer");
    assert_int_equal(load(&c, "[silo]\nwidth = 2O\n"), SF_ERR_INVALID);
    assert_contains(msg, "\"2O\" is not a decimal number");
    assert_int_equal(load(&c, "[silo]\nwidth = 0x10\n"), SF_ERR_INVALID);
    assert_int_equal(load(&c, "[silo]\nwidth = nan\n"), SF_ERR_INVALID);
    assert_contains(msg, "not a finite number");
    assert_int_equal(load(&c, "[output]\nsnapshots = maybe\n"), SF_ERR_INVALID);
    assert_contains(msg, "not a boolean");
    assert_int_equal(load(&c, "[grains]\nshape = triangel\n"), SF_ERR_INVALID);
    assert_contains(msg, "did you mean \"triangle\"?");
    assert_contains(msg, "one of disk, triangle, square, pentagon, hexagon, heptagon, octagon, polygon");
    assert_int_equal(load(&c, "[run]\nseed = -1\n"), SF_ERR_INVALID);
    assert_contains(msg, "not a non-negative integer");
    assert_int_equal(load(&c, "[run]\nseed = 18446744073709551616\n"), SF_ERR_INVALID);
    assert_contains(msg, "out of range");
    assert_int_equal(load(&c, "[silo]\nwidth =\n"), SF_ERR_INVALID);
    assert_contains(msg, "no value given");
}

static void test_ranges(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load(&c, "[grains]\nrestitution = 1.5\n"), SF_ERR_INVALID);
    assert_contains(msg, "grains.restitution: 1.5 is out of range; allowed: a number from 0 to 1");
    assert_int_equal(load(&c, "[silo]\naperture = 0\n"), SF_ERR_INVALID);
    assert_contains(msg, "allowed: a number in (0, 10000]");
    assert_int_equal(load(&c, "[grains]\ncount = 0\n"), SF_ERR_INVALID);
    assert_contains(msg, "out of range");
    assert_int_equal(load(&c, "[engine]\ncontact_hz = -3\n"), SF_ERR_INVALID);
    assert_contains(msg, "allowed: a number > 0");
}

static void test_silo_level_errors_name_origin(void **state)
{
    (void)state;
    sf_config c;
    /* an outlet wider than the silo */
    assert_int_equal(load(&c, "[silo]\nwidth = 12\n"), SF_OK);
    assert_int_equal(sf_config_set(&c, "silo.aperture=25", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_ERR_INVALID);
    assert_false(c.resolved);
    assert_contains(msg, "silo.aperture");
    assert_contains(msg, "from --set silo.aperture=25");
    assert_contains(msg, "silo.width = 12 from test.ini:2");
    /* grains that cannot all be placed */
    assert_int_equal(load_resolve(&c, "[grains]\ncount = 100000\n"), SF_ERR_INVALID);
    assert_contains(msg, "grains.count");
    assert_contains(msg, "from test.ini:2");
}

static void test_cross_key_rules(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load_resolve(&c, "[grains]\nshape = triangle\nsides = 4\n"), SF_ERR_INVALID);
    assert_contains(msg, "grains.sides = 4 contradicts grains.shape = triangle");
    assert_contains(msg, "test.ini:3");
    assert_int_equal(load_resolve(&c, "[grains]\nshape = polygon\n"), SF_ERR_INVALID);
    assert_contains(msg, "needs grains.sides");
    assert_int_equal(load_resolve(&c, "[grains]\nshape = square\nsides = 4\n"), SF_OK);
    assert_int_equal(load_resolve(&c, "[flow]\nwindow_end = 0.95\n"), SF_ERR_INVALID);
    assert_contains(msg, "beyond protocol.stop_fraction");
    assert_int_equal(load_resolve(&c, "[flow]\nwindow_start = 0.5\nwindow_end = 0.4\n"),
                     SF_ERR_INVALID);
    assert_contains(msg, "must be less than flow.window_end");
}

/* A polygon keeps the sides asked for: never capped silently. Box2D cannot take more than 8. */
static void test_polygon_sides_never_capped(void **state)
{
    (void)state;
    sf_config c;
    assert_int_equal(load_resolve(&c, "[grains]\nshape = polygon\nsides = 12\n"), SF_OK);
    assert_int_equal(c.silo.sides, 12);
    int rc = load_resolve(&c, "[grains]\nshape = polygon\nsides = 12\n[engine]\nname = box2d\n");
    assert_int_equal(rc, SF_ERR_INVALID);
    if (sf_engine_available(SF_ENGINE_BOX2D))
        assert_contains(msg, "at most 8");
    else
        assert_contains(msg, "box2d");
    /* values reach the model as given, restitution included */
    assert_int_equal(load_resolve(&c, "[grains]\nrestitution = 0.37\n"), SF_OK);
    assert_true(c.silo.restitution == 0.37 && c.silo.wall_restitution == 0.37);
}

static void test_syntax_errors_all_reported(void **state)
{
    (void)state;
    sf_config c;
    const char *text = "count = 3\n"          /* 1: outside any section */
                       "[grains\n"            /* 2: unterminated */
                       "[grains]\n"           /* 3 */
                       "just some words\n"    /* 4: not key = value */
                       "= 5\n"                /* 5: no key */
                       "friction = 0.2\n"     /* 6 */
                       "friction = 0.3\n"     /* 7: repeated */
                       "density = -1\n";      /* 8: range */
    assert_int_equal(load(&c, text), SF_ERR_INVALID);
    assert_contains(msg, "test.ini:1: key \"count\" is outside any section (did you mean [grains]?)");
    assert_contains(msg, "test.ini:2:");
    assert_contains(msg, "must end with ']'");
    assert_contains(msg, "test.ini:4:");
    assert_contains(msg, "expected \"key = value\"");
    assert_contains(msg, "test.ini:5:");
    assert_contains(msg, "test.ini:7: grains.friction is given twice (first at line 6)");
    assert_contains(msg, "test.ini:8: grains.density");
    int lines = 1;
    for (const char *p = msg; *p; p++)
        lines += *p == '\n';
    assert_int_equal(lines, 6);
}

static void test_long_line(void **state)
{
    (void)state;
    sf_config c;
    char text[600];
    memset(text, 0, sizeof text);
    strcpy(text, "[silo]\nwidth = 2");
    size_t n = strlen(text);
    memset(text + n, '0', 300);
    strcat(text, "\n");
    /* Read whole: the value is refused as out of range, quoted shortened, not split. */
    assert_int_equal(load(&c, text), SF_ERR_INVALID);
    assert_contains(msg, "test.ini:2: silo.width: 200000");
    assert_contains(msg, "... is out of range");
    assert_true(strlen(msg) < 300);
    /* a long comment is fine */
    memset(text, 0, sizeof text);
    strcpy(text, "; ");
    memset(text + 2, 'x', 500);
    strcat(text, "\n[silo]\nwidth = 30\n");
    assert_int_equal(load(&c, text), SF_OK);
    assert_true(c.silo.width == 30.0);
}

static void test_set_syntax(void **state)
{
    (void)state;
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_set(&c, "grains.count", msg, sizeof msg), SF_ERR_INVALID);
    assert_contains(msg, "--set grains.count: expected section.key=value");
    assert_int_equal(sf_config_set(&c, "count=5", msg, sizeof msg), SF_ERR_INVALID);
    assert_contains(msg, "not of the form section.key");
    assert_int_equal(sf_config_set(&c, "grains.count=-5", msg, sizeof msg), SF_ERR_INVALID);
    assert_contains(msg, "--set grains.count=-5: grains.count: -5 is out of range");
}

static void test_missing_file(void **state)
{
    (void)state;
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_load_file(&c, "/nonexistent/run.ini", msg, sizeof msg), SF_ERR_IO);
    assert_contains(msg, "/nonexistent/run.ini");
    assert_contains(msg, "No such file");
    assert_int_equal(sf_config_load_file(&c, "/", msg, sizeof msg), SF_ERR_IO);
    assert_contains(msg, "is a directory");
}

static void test_file_on_disk(void **state)
{
    (void)state;
    char path[] = "/tmp/sf_test_config_XXXXXX";
    int fd = mkstemp(path);
    assert_true(fd >= 0);
    const char *text = "[silo]\naperture = 7\n[grains]\ncount = 500\n";
    assert_int_equal(write(fd, text, strlen(text)), (int)strlen(text));
    close(fd);
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_load_file(&c, path, msg, sizeof msg), SF_OK);
    assert_true(c.silo.aperture == 7.0);
    char where[256];
    snprintf(where, sizeof where, "%s:4", path);
    assert_string_equal(c.where[sf_config_key_find("grains", "count")], where);
    unlink(path);
}

/* Printing then loading gives the same value for every key. */
static void test_print_reads_back(void **state)
{
    (void)state;
    sf_config a, b;
    assert_int_equal(load(&a, "[grains]\nshape = polygon\nsides = 9\nfriction = 0.123456789\n"
                              "[run]\nseed = 12345678901234567\n[engine]\ndt = 0.0031\n"
                              "[silo]\nheight = 333.25\n"),
                     SF_OK);
    assert_int_equal(sf_config_resolve(&a, msg, sizeof msg), SF_OK);
    char *ini = sf_config_to_ini(&a);
    assert_non_null(ini);
    assert_contains(ini, "[engine]\n");
    assert_contains(ini, "\nsides = 9\n");
    sf_config_default(&b);
    int rc = sf_config_load_string(&b, ini, "printed.ini", msg, sizeof msg);
    if (rc != SF_OK)
        fail_msg("%s\n--- printed ---\n%s", msg, ini);
    assert_int_equal(sf_config_resolve(&b, msg, sizeof msg), SF_OK);
    for (int i = 0; i < sf_config_key_count(); i++) {
        char va[64], vb[64];
        sf_config_value_string(&a, i, va, sizeof va);
        sf_config_value_string(&b, i, vb, sizeof vb);
        assert_string_equal(va, vb);
        /* every key is printed; one that follows another only when given */
        assert_true(b.is_set[i] == (a.is_set[i] || !sf_config_keys[i].follows));
    }
    assert_memory_equal(&a.silo, &b.silo, sizeof a.silo);
    free(ini);
}

/* docs/cli.md documents every key of the table, with the default the code has. */
static void test_every_key_documented(void **state)
{
    (void)state;
    FILE *f = fopen(SF_SOURCE_DIR "/docs/cli.md", "r");
    assert_non_null(f);
    static char doc[200000];
    size_t n = fread(doc, 1, sizeof doc - 1, f);
    fclose(f);
    doc[n] = '\0';
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    for (int i = 0; i < sf_config_key_count(); i++) {
        const sf_config_key *k = sf_config_key_at(i);
        char name[96];
        snprintf(name, sizeof name, "| `%s.%s` |", k->section, k->name);
        const char *row = strstr(doc, name);
        if (!row)
            fail_msg("docs/cli.md has no table row for %s.%s", k->section, k->name);
        /* | key | type | default | ... */
        const char *p = strchr(row + strlen(name), '|');
        assert_non_null(p);
        char def[64];
        assert_int_equal(sscanf(p + 1, " %63[^ |]", def), 1);
        char value[64];
        sf_config_value_string(&c, i, value, sizeof value);
        if (strcmp(def, value) != 0)
            fail_msg("docs/cli.md gives %s.%s the default %s; the code has %s", k->section,
                     k->name, def, value);
    }
}

/* Values the outputs cannot honour are refused by resolve, naming the key that causes it,
 * before anything is created; just inside the limits the writers accept them. */
static void late_refusal(const char *set, const char *first, const char *fragment)
{
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_set(&c, set, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_ERR_INVALID);
    if (strncmp(msg, first, strlen(first)) != 0)
        fail_msg("%s: expected the message to start with \"%s\":\n%s", set, first, msg);
    assert_contains(msg, fragment);
}

static void test_output_limits_checked_early(void **state)
{
    (void)state;
    late_refusal("fields.cell=0.01", "fields.cell: the fields grid would have 4e+07 cells",
                 "allowed: fields.cell >= 0.0155");
    late_refusal("fields.bin=1e-9", "fields.bin: the outlet profiles would have 1e+10 bins",
                 "from --set fields.bin=1e-9");
    late_refusal("silo.height=1000000", "silo.height: the fields grid", "silo.height = 1000000 from --set");
    late_refusal("protocol.removal_depth=1000000", "protocol.removal_depth: the snapshots",
                 "32767 on a side");
    late_refusal("silo.width=2000", "silo.width: the heat maps", "20162 x 2070 pixels, more than 4e7");
    late_refusal("silo.width=10000", "silo.width: the heat maps", "32767 on a side");
    /* Just inside: resolve accepts, and so do the fields grid and the profiles. */
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_set(&c, "fields.cell=0.0156", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, "fields.bin=1.0001e-5", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    sf_fields *f = NULL;
    const sf_fields_def fd = {c.fields_cell, c.fields_every};
    assert_int_equal(sf_fields_create_for_silo(&fd, &c.silo, &f, msg, sizeof msg), SF_OK);
    sf_fields_destroy(f);
    sf_profiles *p = NULL;
    const sf_profiles_def pd = {c.fields_strip, c.fields_bin};
    const double half = 0.5 * c.silo.aperture * c.silo.d;
    assert_int_equal(sf_profiles_create(&pd, c.silo.d, -half, half, &p, msg, sizeof msg), SF_OK);
    sf_profiles_destroy(p);
    /* Sides given to disks: the message says disks have none. */
    sf_config_default(&c);
    assert_int_equal(sf_config_set(&c, "grains.shape=disk", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, "grains.sides=5", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_ERR_INVALID);
    assert_contains(msg, "grains.shape = disk (from --set grains.shape=disk), which has no sides");
    assert_null(strstr(msg, "0 or 0"));
    /* silo.d only where the absolute engine and protocol defaults hold (docs/model.md). */
    sf_config_default(&c);
    assert_int_equal(sf_config_set(&c, "silo.d=1e-6", msg, sizeof msg), SF_ERR_INVALID);
    assert_contains(msg, "allowed: a number from 0.1 to 10 m");
    assert_int_equal(sf_config_set(&c, "silo.d=1000", msg, sizeof msg), SF_ERR_INVALID);
    assert_int_equal(sf_config_set(&c, "silo.d=0.1", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, "silo.d=10", msg, sizeof msg), SF_OK);
    /* The same silo without fields or snapshots needs no pictures. */
    sf_config_default(&c);
    assert_int_equal(sf_config_set(&c, "silo.width=10000", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, "fields.enabled=false", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, "output.snapshots=false", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_output_limits_checked_early),
        cmocka_unit_test(test_defaults_are_the_paper),
        cmocka_unit_test(test_file_values_and_comments),
        cmocka_unit_test(test_bom_and_crlf),
        cmocka_unit_test(test_set_overrides_file),
        cmocka_unit_test(test_unknown_section_suggests),
        cmocka_unit_test(test_unknown_key_suggests),
        cmocka_unit_test(test_wrong_types),
        cmocka_unit_test(test_ranges),
        cmocka_unit_test(test_silo_level_errors_name_origin),
        cmocka_unit_test(test_cross_key_rules),
        cmocka_unit_test(test_polygon_sides_never_capped),
        cmocka_unit_test(test_syntax_errors_all_reported),
        cmocka_unit_test(test_long_line),
        cmocka_unit_test(test_set_syntax),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_file_on_disk),
        cmocka_unit_test(test_print_reads_back),
        cmocka_unit_test(test_every_key_documented),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
