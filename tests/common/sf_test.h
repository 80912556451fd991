/*
 * Shared fixtures of the tests: a seeded random generator, temporary folders, whole-file
 * reading and assert_near. Include after <cmocka.h> (and its prerequisites).
 */
#ifndef SILOFLOW_TEST_COMMON_H
#define SILOFLOW_TEST_COMMON_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* ---- random numbers: splitmix64, explicit state, the same sequence everywhere --------------- */

typedef struct sf_test_rng {
    uint64_t state;
} sf_test_rng;

sf_test_rng sf_test_rng_seed(uint64_t seed);
uint64_t sf_test_rng_u64(sf_test_rng *r);
/** Uniform in [0, 1). */
double sf_test_rng_uniform(sf_test_rng *r);

/* ---- temporary folders -------------------------------------------------------------------- */

/** A new empty folder /tmp/sf_test_<tag>_XXXXXX (malloc'ed path); fails the test if it cannot. */
char *sf_test_tmpdir(const char *tag);
/** Removes a folder and everything in it, then frees the path (NULL is fine). */
void sf_test_rmtree(char *dir);
/** "dir/name" in a static buffer of the given size. */
const char *sf_test_path(char *buf, size_t len, const char *dir, const char *name);

/* ---- files -------------------------------------------------------------------------------- */

/** The whole file, NUL-terminated (malloc'ed), or NULL when it cannot be read; *len its size. */
char *sf_test_read_file(const char *path, size_t *len);
/** Writes text to path (replacing it); fails the test if it cannot. */
void sf_test_write_file(const char *path, const char *text);
/** True when path exists. */
bool sf_test_exists(const char *path);

/* ---- assertions --------------------------------------------------------------------------- */

void sf_test_assert_near(double actual, double expected, double tol, const char *actual_text,
                         const char *expected_text, const char *file, int line);

/** |actual - expected| <= tol, printing both values (and the difference) when it fails. */
#define assert_near(actual, expected, tol)                                                         \
    sf_test_assert_near((actual), (expected), (tol), #actual, #expected, __FILE__, __LINE__)

#endif
