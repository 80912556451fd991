/* Shared fixtures of the tests (sf_test.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sf_test.h"

sf_test_rng sf_test_rng_seed(uint64_t seed) { return (sf_test_rng){seed}; }

uint64_t sf_test_rng_u64(sf_test_rng *r)
{
    uint64_t z = (r->state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

double sf_test_rng_uniform(sf_test_rng *r) { return (double)(sf_test_rng_u64(r) >> 11) * 0x1p-53; }

char *sf_test_tmpdir(const char *tag)
{
    char buf[256];
    snprintf(buf, sizeof buf, "/tmp/sf_test_%s_XXXXXX", tag ? tag : "x");
    if (!mkdtemp(buf))
        fail_msg("cannot create a temporary folder %s", buf);
    char *d = strdup(buf);
    assert_non_null(d);
    return d;
}

void sf_test_rmtree(char *dir)
{
    if (!dir)
        return;
    if (strncmp(dir, "/tmp/", 5) == 0 && !strstr(dir, "'")) {
        char cmd[512];
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
        assert_int_equal(system(cmd), 0);
    }
    free(dir);
}

const char *sf_test_path(char *buf, size_t len, const char *dir, const char *name)
{
    int n = snprintf(buf, len, "%s/%s", dir, name);
    assert_true(n > 0 && (size_t)n < len);
    return buf;
}

char *sf_test_read_file(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 4096, n = 0;
    char *s = malloc(cap);
    while (s) {
        n += fread(s + n, 1, cap - n - 1, f);
        if (n < cap - 1)
            break;
        cap *= 2;
        char *t = realloc(s, cap);
        if (!t) {
            free(s);
            s = NULL;
        } else {
            s = t;
        }
    }
    fclose(f);
    if (!s)
        return NULL;
    s[n] = '\0';
    if (len)
        *len = n;
    return s;
}

void sf_test_write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    if (!f)
        fail_msg("cannot write %s", path);
    size_t n = strlen(text);
    assert_int_equal(fwrite(text, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

bool sf_test_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

void sf_test_assert_near(double actual, double expected, double tol, const char *actual_text,
                         const char *expected_text, const char *file, int line)
{
    if (fabs(actual - expected) <= tol)
        return;
    print_error("%s:%d: %s = %.17g, %s = %.17g: differ by %.3g, more than %.3g\n", file, line,
                actual_text, actual, expected_text, expected, fabs(actual - expected), tol);
    _fail(file, line);
}
