/* Avalanche statistics of a run with a restart (avalanches.h). */
#include <math.h>
#include <stdlib.h>

#include "siloflow/analysis.h"
#include "siloflow/avalanches.h"

sf_avalanche_arch sf_avalanche_arch_none(void)
{
    return (sf_avalanche_arch){NAN, NAN, NAN, NAN};
}

void sf_avalanche_sizes(const sf_avalanche *a, int n, double *sizes, bool *censored)
{
    for (int i = 0; i < n; ++i) {
        sizes[i] = a[i].size;
        censored[i] = a[i].end != SF_AVALANCHE_CLOGGED;
    }
}

int sf_avalanche_size_stats(const double *sizes, const bool *censored, int n,
                            sf_avalanche_stats *out)
{
    out->count = n > 0 ? n : 0;
    out->clogged = out->censored = 0;
    out->mean_size = out->mean_size_stderr = out->J50 = out->J50_stderr = NAN;
    if (n <= 0)
        return SF_OK;
    sf_size_summary sum;
    const int rc = sf_size_summary_of(sizes, censored, (size_t)n, SF_AVALANCHE_J_N, &sum);
    if (rc != SF_OK)
        return rc;
    out->censored = (int)sum.censored;
    out->clogged = n - out->censored;
    out->mean_size = sum.mean;
    out->mean_size_stderr = sum.mean_se;
    out->J50 = sum.J;
    out->J50_stderr = sum.J_se;
    return SF_OK;
}

int sf_avalanche_stats_of(const sf_avalanche *a, const sf_avalanche_arch *arch, int n,
                          sf_avalanche_stats *out)
{
    *out = (sf_avalanche_stats){.count = n,
                                .mean_size = NAN,
                                .mean_size_stderr = NAN,
                                .J50 = NAN,
                                .J50_stderr = NAN,
                                .arch_size_mean = NAN,
                                .arch_size_stderr = NAN,
                                .side_to_side_mean = NAN};
    if (n <= 0)
        return SF_OK;
    double *x = malloc((size_t)n * sizeof *x);
    bool *cens = malloc((size_t)n * sizeof *cens);
    if (!x || !cens) {
        free(x);
        free(cens);
        return SF_ERR_NOMEM;
    }
    sf_avalanche_sizes(a, n, x, cens);
    int rc = sf_avalanche_size_stats(x, cens, n, out);
    free(cens);
    if (rc == SF_OK && arch) {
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
    return rc;
}
