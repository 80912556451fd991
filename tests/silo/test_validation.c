/*
 * Slow validation (ctest label "slow"): the paper's disks, mu = 0.5, at D = 6, 8, 10 with seeds
 * 1..3 on every engine, against the paper's fit Q = 0.92 rho sqrt(g) (D - 2.01 d)^(3/2).
 * As in the paper, clogged discharges are discarded: a clogged seed is replaced by the next one
 * (seeds up to 6). Prints the table; fails if a grain escapes, more than 3 seeds clog, an
 * engine's mean is more than 15 % off the fit, or the native mean is more than 10 % off Box2D's.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "siloflow/flow_rate.h"
#include "siloflow/silo.h"

#define SEEDS 3
#define MAX_SEED 6
static const double apertures[] = {6.0, 8.0, 10.0};

/* Returns false for a clogged run. */
static bool run(sf_engine_kind engine, double aperture, uint64_t seed, double *q, double *se)
{
    sf_silo_def def = sf_default_silo_def();
    def.engine = engine;
    def.aperture = aperture;
    def.seed = seed;
    sf_silo *s = NULL;
    char msg[512];
    if (sf_silo_create(&def, &s, msg, sizeof msg) != SF_OK) {
        print_error("%s\n", msg);
        fail();
    }
    while (sf_silo_phase(s) != SF_PHASE_DONE) {
        if (sf_silo_step(s) != SF_OK) {
            print_error("%s\n", sf_silo_error(s));
            fail();
        }
    }
    assert_int_equal(sf_silo_escaped_count(s), 0);
    if (sf_silo_end_reason(s) == SF_END_CLOGGED) {
        sf_silo_destroy(s);
        return false;
    }
    assert_int_equal(sf_silo_end_reason(s), SF_END_COMPLETED);
    sf_flow_rate f;
    assert_int_equal(sf_flow_rate_of_silo(s, NULL, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_OK);
    sf_silo_destroy(s);
    *se = f.mass_rate_dimensionless_se;
    *q = f.mass_rate_dimensionless;
    return true;
}

static void test_disks_against_the_paper(void **state)
{
    (void)state;
    const sf_engine_kind engines[] = {SF_ENGINE_NATIVE, SF_ENGINE_BOX2D};
    double mean[2][3] = {{0}};
    bool have[2] = {false, false};
    for (int e = 0; e < 2; ++e) {
        if (!sf_engine_available(engines[e]))
            continue;
        have[e] = true;
        for (int a = 0; a < 3; ++a) {
            const double fit = 0.92 * pow(apertures[a] - 2.01, 1.5);
            char line[256];
            int len = snprintf(line, sizeof line, "%-6s D = %2.0f  fit %6.2f  runs",
                               sf_engine_name(engines[e]), apertures[a], fit);
            int done = 0;
            for (uint64_t seed = 1; done < SEEDS && seed <= MAX_SEED; ++seed) {
                double q, se;
                if (!run(engines[e], apertures[a], seed, &q, &se)) {
                    len += snprintf(line + len, sizeof line - (size_t)len, " (seed %d clogged)",
                                    (int)seed);
                    continue;
                }
                mean[e][a] += q / SEEDS;
                ++done;
                len += snprintf(line + len, sizeof line - (size_t)len, " %6.2f +- %4.2f", q, se);
            }
            assert_int_equal(done, SEEDS);
            print_message("%s  mean %6.2f (%+.1f %%)\n", line, mean[e][a],
                          100.0 * (mean[e][a] / fit - 1.0));
            assert_true(fabs(mean[e][a] / fit - 1.0) < 0.15);
        }
    }
    if (have[0] && have[1])
        for (int a = 0; a < 3; ++a)
            assert_true(fabs(mean[0][a] / mean[1][a] - 1.0) < 0.10);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_disks_against_the_paper)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
