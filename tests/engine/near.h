/* A double comparison for cmocka that prints both values (cmocka 1.1 compares floats only). */
#ifndef SILOFLOW_TEST_NEAR_H
#define SILOFLOW_TEST_NEAR_H

#include <math.h>

#define assert_near(a, b, tol)                                                                    \
    do {                                                                                          \
        const double a_ = (a), b_ = (b), t_ = (tol);                                              \
        if (!(fabs(a_ - b_) <= t_)) {                                                             \
            print_error("%s = %.17g, expected %s = %.17g within %g\n", #a, a_, #b, b_, t_);       \
            fail();                                                                               \
        }                                                                                         \
    } while (0)

#endif
