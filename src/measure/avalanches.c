/* Avalanche statistics of a run with a restart (avalanches.h). */
#include <math.h>
#include <stdlib.h>

#include "siloflow/analysis.h"
#include "siloflow/avalanches.h"

sf_avalanche_arch sf_avalanche_arch_none(void)
{
    return (sf_avalanche_arch){NAN, NAN, NAN, NAN};
}

int sf_avalanche_stats_of(const sf_avalanche *a, const sf_avalanche_arch *arch, int n,
                          sf_avalanche_stats *out)
{
    *out = (sf_avalanche_stats){.count = n,
                                .mean_size = NAN,
                                .mean_size_stderr = NAN,
                                .J50 = NAN,
                                .arch_size_mean = NAN,
                                .arch_size_stderr = NAN,
                                .side_to_side_mean = NAN};
    if (n <= 0)
        return SF_OK;
    double *x = malloc((size_t)n * sizeof *x);
    if (!x)
        return SF_ERR_NOMEM;
    int m = 0, known = 0, small = 0;
    for (int i = 0; i < n; ++i) {
        const bool clogged = a[i].end == SF_AVALANCHE_CLOGGED;
        if (clogged)
            x[m++] = a[i].size;
        else
            out->censored++;
        if (clogged || a[i].size >= SF_AVALANCHE_J_N) {
            known++;
            small += clogged && a[i].size < SF_AVALANCHE_J_N;
        }
    }
    out->clogged = m;
    out->J50_known = known;
    if (m > 0) {
        out->mean_size = sf_mean(x, (size_t)m);
        out->mean_size_stderr = m > 1 ? sf_stderr_mean(x, (size_t)m) : NAN;
    }
    if (known > 0)
        out->J50 = (double)small / known;
    if (arch) {
        int k = 0, q = 0;
        for (int i = 0; i < n; ++i)
            if (isfinite(arch[i].size))
                x[k++] = arch[i].size;
        out->arches = k;
        if (k > 0) {
            out->arch_size_mean = sf_mean(x, (size_t)k);
            out->arch_size_stderr = k > 1 ? sf_stderr_mean(x, (size_t)k) : NAN;
        }
        for (int i = 0; i < n; ++i)
            if (isfinite(arch[i].side_to_side))
                x[q++] = arch[i].side_to_side;
        if (q > 0)
            out->side_to_side_mean = sf_mean(x, (size_t)q);
    }
    free(x);
    return SF_OK;
}
