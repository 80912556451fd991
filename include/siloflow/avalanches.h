/*
 * siloflow avalanche statistics: what a run with a restart (protocol.restart = local or
 * global) reports about its avalanches, from the silo's records (sf_silo_avalanches) and the
 * arch measured at each saved clog.
 */
#ifndef SILOFLOW_AVALANCHES_H
#define SILOFLOW_AVALANCHES_H

#include <stdbool.h>

#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The N of J_N in summary.json (J50). */
#define SF_AVALANCHE_J_N 50

/** What was measured at the clog that ended one avalanche (NAN where not measured). */
typedef struct sf_avalanche_arch {
    double size;          /**< grains in the blocking arch */
    double aspect_ratio;  /**< half its horizontal extent over its vertical extent */
    double ycm;           /**< height of its centre of mass, m */
    double side_to_side;  /**< fraction of side-to-side contacts in the silo */
} sf_avalanche_arch;

/** An arch record with nothing measured. */
sf_avalanche_arch sf_avalanche_arch_none(void);

/**
 * The statistics of a run's avalanches (NAN where undefined), by the estimators of
 * sf_size_summary_of (analysis.h, docs/model.md "Avalanche statistics"), the censored
 * avalanches (emptied, time_limit: their sizes are lower bounds) taken as such:
 * - sizes: the mean and its standard error over the avalanches that ended in a clog; the
 *   censored ones are counted apart and left out of the mean;
 * - J50: the Kaplan-Meier estimate of the fraction of avalanches smaller than 50 grains (a
 *   censored avalanche is at risk up to its recorded size), with Greenwood's standard error;
 *   without censoring the plain fraction and its binomial error;
 * - arches: mean and standard error of the arch size, mean side-to-side fraction, over the
 *   clogs where they were measured.
 * The same estimators pool the avalanches of several runs in a sweep's table.csv.
 */
typedef struct sf_avalanche_stats {
    int count;    /**< avalanches recorded */
    int clogged;  /**< of which ended in a clog */
    int censored; /**< emptied or time_limit */
    double mean_size, mean_size_stderr;
    double J50, J50_stderr;
    int arches; /**< clogs with a measured arch */
    double arch_size_mean, arch_size_stderr;
    double side_to_side_mean;
} sf_avalanche_stats;

/**
 * The sizes of n avalanches as the analysis layer reads them (sizes[i], censored[i] true for
 * an end other than clogged); each array holds n.
 */
void sf_avalanche_sizes(const sf_avalanche *a, int n, double *sizes, bool *censored);

/**
 * Mean size with its error and J50 with its error of n avalanches given as sizes and censored
 * flags (as sf_avalanche_sizes makes them), into the size fields of out (count, clogged,
 * censored, mean_size, mean_size_stderr, J50, J50_stderr); the arch fields are left as they are.
 * SF_ERR_NOMEM or SF_OK.
 */
int sf_avalanche_size_stats(const double *sizes, const bool *censored, int n,
                            sf_avalanche_stats *out);

/** arch may be NULL (nothing measured). SF_ERR_NOMEM or SF_OK. */
int sf_avalanche_stats_of(const sf_avalanche *a, const sf_avalanche_arch *arch, int n,
                          sf_avalanche_stats *out);

#ifdef __cplusplus
}
#endif

#endif
