/*
 * Slow validation (ctest label "slow"): the paper's disks, mu = 0.5, at D = 6, 8, 10 with seeds
 * 1..3 on every engine, against the paper's fit Q = 0.92 rho sqrt(g) (D - 2.01 d)^(3/2).
 * Prints the table; fails if a run does not complete, a grain escapes, an engine's mean is more
 * than 15 % off the fit, or the native mean is more than 10 % off Box2D's.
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
static const double apertures[] = {6.0, 8.0, 10.0};

static double run(sf_engine_kind engine, double aperture, uint64_t seed, double *se)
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
    assert_int_equal(sf_silo_end_reason(s), SF_END_COMPLETED);
    assert_int_equal(sf_silo_escaped_count(s), 0);
    sf_flow_rate f;
    assert_int_equal(sf_flow_rate_of_silo(s, NULL, &f, msg, sizeof msg), SF_OK);
    assert_int_equal(f.status, SF_FLOW_OK);
    sf_silo_destroy(s);
    *se = f.mass_rate_dimensionless_se;
    return f.mass_rate_dimensionless;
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
            for (uint64_t seed = 1; seed <= SEEDS; ++seed) {
                double se;
                const double q = run(engines[e], apertures[a], seed, &se);
                mean[e][a] += q / SEEDS;
                len += snprintf(line + len, sizeof line - (size_t)len, " %6.2f +- %4.2f", q, se);
            }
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
