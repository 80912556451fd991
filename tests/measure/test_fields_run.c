/* The fields inside `siloflow run`: files written, summary keys, and agreement with the other
 * measurements of the same run. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "siloflow/run.h"

static char msg[4096];

static const char *const field_files[] = {"fields.csv",     "fields.vtk",    "profiles.csv",
                                          "fields_phi.png", "fields_vx.png", "fields_vy.png",
                                          "fields_kt.png",  "fields_kr.png"};
#define NFILES (sizeof field_files / sizeof field_files[0])

static void small_config(sf_config *c, const char *extra)
{
    sf_config_default(c);
    const char *sets[] = {"grains.count=200", "silo.width=14", "silo.height=40", "silo.aperture=8",
                          "output.snapshots=false"};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        assert_int_equal(sf_config_set(c, sets[i], msg, sizeof msg), SF_OK);
    if (extra)
        assert_int_equal(sf_config_set(c, extra, msg, sizeof msg), SF_OK);
    if (sf_config_resolve(c, msg, sizeof msg) != SF_OK)
        fail_msg("%s", msg);
}

static cJSON *run_into(const sf_config *c, char *dir)
{
    assert_non_null(mkdtemp(dir));
    sf_run_options o = sf_default_run_options();
    o.out_dir = dir;
    o.force = true;
    sf_run_result r;
    if (sf_run(c, &o, &r, msg, sizeof msg) != SF_OK)
        fail_msg("run: %s", msg);
    char path[256];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char text[1 << 20];
    size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    cJSON *s = cJSON_Parse(text);
    assert_non_null(s);
    return s;
}

static bool exists(const char *dir, const char *name)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    struct stat st;
    return stat(path, &st) == 0 && st.st_size > 0;
}

static void cleanup(const char *dir)
{
    char cmd[300];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

static double num(const cJSON *o, const char *a, const char *b)
{
    const cJSON *x = cJSON_GetObjectItemCaseSensitive(o, a);
    if (b)
        x = cJSON_GetObjectItemCaseSensitive(x, b);
    if (!cJSON_IsNumber(x))
        fail_msg("summary.json: %s%s%s is not a number", a, b ? "." : "", b ? b : "");
    return x->valuedouble;
}

/* The packing-fraction fit of a summary: either ok with a positive, bounded nu, or failed with
 * every value null and the reason in outlet.note. Returns whether it is ok. */
static bool phi_fit_sound(const cJSON *s)
{
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(s, "outlet");
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(o, "phi_fit");
    assert_true(cJSON_IsString(st));
    if (strcmp(st->valuestring, "ok") == 0) {
        double nu = num(s, "outlet", "nu"), snu = num(s, "outlet", "nu_stderr");
        double phi0 = num(s, "outlet", "phi0");
        /* bounded: 1/nu - its error (delta(1/nu) = delta(nu) / nu^2) stays above 0 */
        assert_true(nu > 0.0 && 1.0 / nu - snu / (nu * nu) > 0.0);
        assert_true(phi0 > 0.3 && phi0 < 1.0);
        num(s, "outlet", "phi_r2");
        return true;
    }
    assert_string_equal(st->valuestring, "failed");
    const char *keys[] = {"phi0", "phi0_stderr", "nu", "nu_stderr", "phi_r2"};
    for (int k = 0; k < 5; ++k)
        assert_true(cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(o, keys[k])));
    const cJSON *note = cJSON_GetObjectItemCaseSensitive(o, "note");
    assert_true(cJSON_IsString(note));
    assert_non_null(strstr(note->valuestring, "outlet packing-fraction fit: "));
    return false;
}

/* A default-sampled run writes every field file; the flux density across the outlet adds up
 * to the run's mass flow rate (same window, same exits); the velocity fit exists and falls
 * towards the edges; the packing-fraction fit is sound (this small run's profile is flat within
 * its scatter, so it may fail, saying why). */
static void run_writes_fields(void **state)
{
    (void)state;
    sf_config c;
    small_config(&c, NULL);
    char dir[64] = "/tmp/sf_fields_run_XXXXXX";
    cJSON *s = run_into(&c, dir);
    for (size_t k = 0; k < NFILES; ++k)
        if (!exists(dir, field_files[k]))
            fail_msg("%s was not written", field_files[k]);
    assert_true(num(s, "fields", "samples") > 10);
    assert_true(num(s, "fields", "nx") == 14 && num(s, "fields", "ny") == 40);
    double v0 = num(s, "outlet", "v0");
    assert_true(v0 > 0.0 && v0 < 10.0 * sqrt(9.81 * 8.0));
    assert_true(num(s, "outlet", "velocity_r2") > 0.5); /* the speed does fall to the edges */
    const cJSON *vf = cJSON_GetObjectItemCaseSensitive(cJSON_GetObjectItemCaseSensitive(s, "outlet"),
                                                       "velocity_fit");
    assert_true(cJSON_IsString(vf) && strcmp(vf->valuestring, "ok") == 0);
    phi_fit_sound(s);

    char path[256], line[1024];
    snprintf(path, sizeof path, "%s/profiles.csv", dir);
    FILE *f = fopen(path, "r");
    assert_non_null(fgets(line, sizeof line, f));
    double bin = num(s, "outlet", "bin"), sum = 0.0;
    int rows = 0;
    long exits = 0;
    while (fgets(line, sizeof line, f)) {
        char *p = line;
        for (int col = 0; col < 5; ++col)
            p = strchr(p, ',') + 1;
        double flux = strtod(p, &p);
        exits += strtol(p + 1, NULL, 10);
        sum += flux * bin;
        ++rows;
    }
    fclose(f);
    assert_int_equal(rows, (int)num(s, "outlet", "bins"));
    double q = num(s, "flow", "mass_rate");
    assert_true(fabs(sum - q) < 1e-9 * q);
    const cJSON *window = cJSON_GetObjectItemCaseSensitive(s, "flow");
    window = cJSON_GetObjectItemCaseSensitive(window, "window");
    assert_int_equal(exits, (long)num(window, "exits", NULL));
    cJSON_Delete(s);
    cleanup(dir);
}

/* Twice the grains, every step sampled: the packing fraction does fall towards the edges, and
 * the fit says so with a positive, bounded nu. */
static void packing_profile_fitted(void **state)
{
    (void)state;
    sf_config c;
    sf_config_default(&c);
    const char *sets[] = {"grains.count=400", "silo.width=14", "silo.height=60",
                          "silo.aperture=8",  "fields.every=1", "output.snapshots=false"};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        assert_int_equal(sf_config_set(&c, sets[i], msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    char dir[64] = "/tmp/sf_fields_run_XXXXXX";
    cJSON *s = run_into(&c, dir);
    assert_true(phi_fit_sound(s));
    cJSON_Delete(s);
    cleanup(dir);
}

static char *slurp(const char *dir, const char *name, size_t *len)
{
    char path[256];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *b = malloc((size_t)n + 1);
    *len = fread(b, 1, (size_t)n, f);
    fclose(f);
    return b;
}

/* Two runs of one configuration in one process give the same fields, byte for byte. */
static void fields_reproducible(void **state)
{
    (void)state;
    sf_config c;
    small_config(&c, "run.seed=11");
    char a[64] = "/tmp/sf_fields_run_XXXXXX", b[64] = "/tmp/sf_fields_run_XXXXXX";
    cJSON_Delete(run_into(&c, a));
    cJSON_Delete(run_into(&c, b));
    const char *names[] = {"fields.csv", "fields.vtk", "profiles.csv"};
    for (int k = 0; k < 3; ++k) {
        size_t na, nb;
        char *x = slurp(a, names[k], &na), *y = slurp(b, names[k], &nb);
        assert_int_equal(na, nb);
        assert_memory_equal(x, y, na);
        free(x);
        free(y);
    }
    cleanup(a);
    cleanup(b);
}

/* fields.enabled = false: no field file, and the summary says so. */
static void run_without_fields(void **state)
{
    (void)state;
    sf_config c;
    small_config(&c, "fields.enabled=false");
    char dir[64] = "/tmp/sf_fields_run_XXXXXX";
    cJSON *s = run_into(&c, dir);
    for (size_t k = 0; k < NFILES; ++k)
        assert_false(exists(dir, field_files[k]));
    const cJSON *fj = cJSON_GetObjectItemCaseSensitive(s, "fields");
    assert_true(cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(fj, "enabled")));
    assert_null(cJSON_GetObjectItemCaseSensitive(s, "outlet"));
    cJSON_Delete(s);
    cleanup(dir);
}

/* A bad cell size is refused by the configuration, naming the key. */
static void bad_keys_refused(void **state)
{
    (void)state;
    sf_config c;
    sf_config_default(&c);
    assert_int_not_equal(sf_config_set(&c, "fields.cell=0", msg, sizeof msg), SF_OK);
    assert_non_null(strstr(msg, "fields.cell"));
    assert_int_not_equal(sf_config_set(&c, "fields.every=0", msg, sizeof msg), SF_OK);
    assert_non_null(strstr(msg, "fields.every"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(run_writes_fields),
        cmocka_unit_test(packing_profile_fitted),
        cmocka_unit_test(fields_reproducible),
        cmocka_unit_test(run_without_fields),
        cmocka_unit_test(bad_keys_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
