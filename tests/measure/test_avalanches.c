/* The avalanche statistics of summary.json (avalanches.h): sizes with censored avalanches, by
 * hand-computed Kaplan-Meier products and Greenwood sums. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "sf_test.h"
#include "siloflow/avalanches.h"

static sf_avalanche aval(int size, sf_avalanche_end end)
{
    return (sf_avalanche){.size = size, .end = end};
}

/* Clogged at 10 and 60, censored at 20 (a time limit) and at 80 (emptied). Kaplan-Meier below 50:
 * at t = 10, 4 at risk, 1 ends: S = 3/4; the censored 20 leaves the risk set; no other clogged
 * size below 50, so J50 = 1/4 with Greenwood's error S sqrt(1 / (4 * 3)). The plain fraction
 * among the sizes known to be below or at least 50 (10, 60, 80) would say 1/3; dropping the
 * censored ones, 1/2. */
static void test_censored_j50_is_kaplan_meier(void **state)
{
    (void)state;
    const sf_avalanche a[] = {aval(10, SF_AVALANCHE_CLOGGED), aval(20, SF_AVALANCHE_TIME_LIMIT),
                              aval(60, SF_AVALANCHE_CLOGGED), aval(80, SF_AVALANCHE_EMPTIED)};
    sf_avalanche_stats st;
    assert_int_equal(sf_avalanche_stats_of(a, NULL, 4, &st), SF_OK);
    assert_int_equal(st.count, 4);
    assert_int_equal(st.clogged, 2);
    assert_int_equal(st.censored, 2);
    assert_near(st.J50, 0.25, 1e-15);
    assert_near(st.J50_stderr, 0.75 * sqrt(1.0 / 12.0), 1e-15);
    /* the mean is over the clogged ones: (10 + 60) / 2, error sd / sqrt(2) = 25 */
    assert_near(st.mean_size, 35.0, 1e-12);
    assert_near(st.mean_size_stderr, 25.0, 1e-12);
    assert_true(isnan(st.arch_size_mean));
}

/* Without censoring: the plain fraction and its binomial error. */
static void test_uncensored_j50_is_the_fraction(void **state)
{
    (void)state;
    sf_avalanche a[10];
    for (int i = 0; i < 10; i++)
        a[i] = aval(i < 3 ? 5 * i : 50 + i, SF_AVALANCHE_CLOGGED); /* 0, 5, 10, then >= 50 */
    sf_avalanche_stats st;
    assert_int_equal(sf_avalanche_stats_of(a, NULL, 10, &st), SF_OK);
    assert_int_equal(st.censored, 0);
    assert_near(st.J50, 0.3, 1e-15);
    assert_near(st.J50_stderr, sqrt(0.3 * 0.7 / 10.0), 1e-15);
}

/* The sizes alone (as the table reads them back) give the same numbers as the avalanches. */
static void test_sizes_and_arches(void **state)
{
    (void)state;
    const sf_avalanche a[] = {aval(3, SF_AVALANCHE_CLOGGED), aval(7, SF_AVALANCHE_CLOGGED),
                              aval(60, SF_AVALANCHE_TIME_LIMIT)};
    sf_avalanche_arch arch[3] = {sf_avalanche_arch_none(), sf_avalanche_arch_none(),
                                 sf_avalanche_arch_none()};
    arch[0].size = 4;
    arch[0].side_to_side = 0.2;
    arch[1].size = 6;
    arch[1].side_to_side = 0.4;
    sf_avalanche_stats st, st2;
    assert_int_equal(sf_avalanche_stats_of(a, arch, 3, &st), SF_OK);
    double s[3];
    bool c[3];
    sf_avalanche_sizes(a, 3, s, c);
    assert_true(!c[0] && !c[1] && c[2]);
    assert_int_equal(sf_avalanche_size_stats(s, c, 3, &st2), SF_OK);
    /* S = (1 - 1/3)(1 - 1/2) = 1/3 */
    assert_near(st.J50, 2.0 / 3.0, 1e-15);
    assert_near(st2.J50, st.J50, 0.0);
    assert_near(st2.J50_stderr, st.J50_stderr, 0.0);
    assert_near(st2.mean_size, 5.0, 1e-15);
    /* a censored 40 is below 50: beyond it the survival is unknown, J50 undefined */
    s[2] = 40;
    assert_int_equal(sf_avalanche_size_stats(s, c, 3, &st2), SF_OK);
    assert_true(isnan(st2.J50));
    assert_int_equal(st.arches, 2);
    assert_near(st.arch_size_mean, 5.0, 1e-15);
    assert_near(st.side_to_side_mean, 0.3, 1e-15);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_censored_j50_is_kaplan_meier),
        cmocka_unit_test(test_uncensored_j50_is_the_fraction),
        cmocka_unit_test(test_sizes_and_arches),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
