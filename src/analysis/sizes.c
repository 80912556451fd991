/* Size distributions, mean sizes and J_N of events with right censoring (analysis.h). */
#include <math.h>
#include <stdlib.h>

#include "siloflow/analysis.h"

/* SF_OK when every size is a finite non-negative integer. */
static int check_sizes(const double *sizes, size_t n)
{
    for (size_t i = 0; i < n; ++i) {
        if (!isfinite(sizes[i]))
            return SF_ERR_NONFINITE;
        if (sizes[i] < 0.0 || sizes[i] != floor(sizes[i]))
            return SF_ERR_INVALID;
    }
    return SF_OK;
}

static bool is_censored(const bool *censored, size_t i)
{
    return censored && censored[i];
}

int sf_size_edges(double s_min, double s_max, size_t bins, bool log_spaced, double *edges)
{
    if (!edges || bins < 1)
        return SF_ERR_INVALID;
    if (!isfinite(s_min) || !isfinite(s_max))
        return SF_ERR_NONFINITE;
    if (!(s_min >= 0.0 && s_min < s_max) || (log_spaced && !(s_min > 0.0)))
        return SF_ERR_INVALID;
    const double b = (double)bins;
    for (size_t k = 0; k <= bins; ++k) {
        const double f = (double)k / b;
        edges[k] = log_spaced ? s_min * pow(s_max / s_min, f) : s_min + (s_max - s_min) * f;
    }
    edges[0] = s_min; /* exact ends, whatever the rounding of pow */
    edges[bins] = s_max;
    return SF_OK;
}

int sf_size_distribution(const double *sizes, const bool *censored, size_t n, const double *edges,
                         size_t bins, sf_size_bin *out, size_t *outside)
{
    if ((!sizes && n > 0) || !edges || !out || bins < 1)
        return SF_ERR_INVALID;
    for (size_t k = 0; k <= bins; ++k)
        if (!isfinite(edges[k]))
            return SF_ERR_NONFINITE;
    for (size_t k = 0; k < bins; ++k)
        if (!(edges[k] < edges[k + 1]))
            return SF_ERR_INVALID;
    const int rc = check_sizes(sizes, n);
    if (rc != SF_OK)
        return rc;
    for (size_t k = 0; k < bins; ++k) {
        sf_size_bin *b = &out[k];
        b->lo = edges[k];
        b->hi = edges[k + 1];
        const double first = fmax(ceil(b->lo), 0.0);
        const double last = ceil(b->hi) - 1.0; /* the largest integer below hi */
        b->width = last >= first ? last - first + 1.0 : 0.0;
        b->first = b->width > 0.0 ? first : NAN;
        b->last = b->width > 0.0 ? last : NAN;
        b->center = b->width > 0.0 ? 0.5 * (first + last) : NAN;
        b->count = 0;
    }
    size_t total = 0, out_of_bins = 0;
    for (size_t i = 0; i < n; ++i) {
        if (is_censored(censored, i))
            continue;
        total++;
        const double s = sizes[i];
        if (s < edges[0] || s >= edges[bins]) {
            out_of_bins++;
            continue;
        }
        size_t lo = 0, hi = bins; /* edges[lo] <= s < edges[hi] */
        while (hi - lo > 1) {
            const size_t mid = lo + (hi - lo) / 2;
            if (s < edges[mid])
                hi = mid;
            else
                lo = mid;
        }
        out[lo].count++;
    }
    for (size_t k = 0; k < bins; ++k) {
        sf_size_bin *b = &out[k];
        if (total == 0 || b->width == 0.0) {
            b->n_s = b->n_s_se = NAN;
            continue;
        }
        const double t = (double)total, c = (double)b->count;
        b->n_s = c / (t * b->width);
        b->n_s_se = sqrt(c * (1.0 - c / t)) / (t * b->width);
    }
    if (outside)
        *outside = out_of_bins;
    return SF_OK;
}

typedef struct event {
    double size;
    bool censored;
} event;

static int by_size(const void *pa, const void *pb)
{
    const event *a = pa, *b = pb;
    return (a->size > b->size) - (a->size < b->size);
}

int sf_size_summary_of(const double *sizes, const bool *censored, size_t n, double N,
                       sf_size_summary *out)
{
    if ((!sizes && n > 0) || !out)
        return SF_ERR_INVALID;
    if (!isfinite(N))
        return SF_ERR_NONFINITE;
    if (!(N > 0.0))
        return SF_ERR_INVALID;
    const int rc = check_sizes(sizes, n);
    if (rc != SF_OK)
        return rc;
    *out = (sf_size_summary){.count = n, .mean = NAN, .mean_se = NAN, .N = N, .J = NAN,
                             .J_se = NAN};
    if (n == 0)
        return SF_OK;
    event *e = malloc(n * sizeof *e);
    if (!e)
        return SF_ERR_NOMEM;
    /* mean of the uncensored sizes (Welford), and the events sorted by size for Kaplan-Meier */
    size_t m = 0;
    double mean = 0.0, m2 = 0.0;
    for (size_t i = 0; i < n; ++i) {
        e[i] = (event){sizes[i], is_censored(censored, i)};
        if (e[i].censored) {
            out->censored++;
            continue;
        }
        m++;
        const double d = sizes[i] - mean;
        mean += d / (double)m;
        m2 += d * (sizes[i] - mean);
    }
    if (m > 0)
        out->mean = mean;
    if (m > 1)
        out->mean_se = sqrt(m2 / (double)(m - 1) / (double)m);
    qsort(e, n, sizeof *e, by_size);
    const event *largest = &e[n - 1];
    bool censored_at_largest = false;
    for (size_t i = n; i-- > 0 && e[i].size == largest->size;)
        censored_at_largest |= e[i].censored;
    if (largest->size < N && censored_at_largest) {
        free(e);
        return SF_OK; /* the survival beyond the largest (censored) size is unknown */
    }
    double surv = 1.0, greenwood = 0.0;
    for (size_t i = 0; i < n && e[i].size < N;) {
        const double t = e[i].size;
        const double at_risk = (double)(n - i);
        double died = 0.0;
        for (; i < n && e[i].size == t; ++i)
            died += !e[i].censored;
        if (died == 0.0)
            continue;
        surv *= 1.0 - died / at_risk;
        if (died < at_risk)
            greenwood += died / (at_risk * (at_risk - died));
    }
    out->J = 1.0 - surv;
    out->J_se = surv > 0.0 ? surv * sqrt(greenwood) : 0.0;
    free(e);
    return SF_OK;
}
