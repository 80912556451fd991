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
 * The statistics of a run's avalanches (NAN where undefined):
 * - sizes: the mean and its standard error over the avalanches that ended in a clog; the
 *   censored ones (emptied, time_limit) are counted apart and left out of the mean;
 * - J50: the fraction of avalanches smaller than 50 grains, among those whose size is known to
 *   be below or at least 50 (every clogged one, and the censored ones of 50 or more);
 * - arches: mean and standard error of the arch size, mean side-to-side fraction, over the
 *   clogs where they were measured.
 */
typedef struct sf_avalanche_stats {
    int count;    /**< avalanches recorded */
    int clogged;  /**< of which ended in a clog */
    int censored; /**< emptied or time_limit */
    double mean_size, mean_size_stderr;
    double J50;
    int J50_known; /**< the avalanches J50 is a fraction of */
    int arches; /**< clogs with a measured arch */
    double arch_size_mean, arch_size_stderr;
    double side_to_side_mean;
} sf_avalanche_stats;

/** arch may be NULL (nothing measured). SF_ERR_NOMEM or SF_OK. */
int sf_avalanche_stats_of(const sf_avalanche *a, const sf_avalanche_arch *arch, int n,
                          sf_avalanche_stats *out);

#ifdef __cplusplus
}
#endif

#endif
