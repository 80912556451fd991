/* Clocks and memory of the benchmark programs (header only). */
#ifndef SILOFLOW_BENCH_CLOCK_H
#define SILOFLOW_BENCH_CLOCK_H

#include <math.h>
#include <sys/resource.h>
#include <time.h>

/* Seconds on the given clock (CLOCK_MONOTONIC, CLOCK_PROCESS_CPUTIME_ID, ...). */
static inline double bench_clock_s(clockid_t id)
{
    struct timespec ts;
    clock_gettime(id, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Peak resident memory of this process, MiB (NaN if unknown). */
static inline double bench_peak_rss_mb(void)
{
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0)
        return NAN;
    return (double)ru.ru_maxrss / 1024.0;
}

#endif
