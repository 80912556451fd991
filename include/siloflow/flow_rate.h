/*
 * siloflow flow rate: mass and particle discharge rates from a run's exit events, over a
 * steady window, with standard errors that account for correlation in time.
 *
 * Method (docs/model.md, "Flow rate"): with N the initial number of grains, the window runs from
 * the exit of rank i0 = ceil(window_start N) to the exit of rank i1 = floor(window_end N)
 * (ranks from 1, exits in time order), i.e. over times [t0, t1] and the i1 - i0 exits after t0.
 * The rates are ratios: particle rate (i1 - i0) / (t1 - t0), mass rate (mass of those exits) /
 * (t1 - t0). For the error the window is cut into `batches` consecutive batches with equal
 * numbers of exits (to within one); each batch gives a count (or mass) and a duration, and the
 * ratio estimator's batch error (sf_ratio_batches in analysis.h) is reported. Batches several
 * times longer than the flow's correlation time (clusters of grains leaving together, arches
 * forming and breaking) are nearly independent, so the error holds for correlated exits; for
 * independent (Poisson) exits it reduces to rate / sqrt(i1 - i0).
 *
 * Units: SI. Nothing here prints.
 */
#ifndef SILOFLOW_FLOW_RATE_H
#define SILOFLOW_FLOW_RATE_H

#include <stddef.h>

#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** What to measure. Start from sf_default_flow_def(). */
typedef struct sf_flow_def {
    double window_start; /**< window start, fraction of the initial grains, [0, 1) (0.1) */
    double window_end;   /**< window end, fraction of the initial grains, (start, 1] (0.7) */
    int batches;         /**< batches for the standard error, >= 2 (5; docs/model.md says why) */
} sf_flow_def;

sf_flow_def sf_default_flow_def(void);

typedef enum sf_flow_status {
    SF_FLOW_OK = 0,          /**< the whole window was measured */
    SF_FLOW_PARTIAL = 1,     /**< the run ended inside the window (it clogged or hit its time
                                  limit) after at least 2 exits per batch: the rates are those of
                                  the exits from i0 to the last one, and the window says so */
    SF_FLOW_NOT_MEASURED = 2 /**< too few exits inside the window for an error bar (the run ended
                                  before, or the window holds fewer than 2 exits per batch):
                                  rates are NaN */
} sf_flow_status;

/** "ok", "partial", "not_measured". */
const char *sf_flow_status_name(sf_flow_status s);
/** Parses a name of sf_flow_status_name (and "too_few_exits", the name of not_measured in files
 * of earlier versions); SF_ERR_INVALID for anything else. */
int sf_flow_status_parse(const char *name, sf_flow_status *out);

typedef struct sf_flow_rate {
    sf_flow_status status;
    int rank_start, rank_end; /**< ranks (from 1) of the exits bounding the window measured: i0
                                   and i1, or i0 and the last exit for a partial window; for a
                                   window not measured, i0 and the last exit inside it (>= i0) */
    int exits_needed;         /**< exits a run needs for the whole window (i1) */
    int exits_in_window;      /**< rank_end - rank_start: exits that happened inside the window */
    double t0, t1;            /**< the window measured, s since opening (NaN if not measured) */
    double mass_in_window;    /**< kg */
    double mass_rate, mass_rate_se;         /**< Q, kg/s */
    double particle_rate, particle_rate_se; /**< Q_p, grains/s */
    double mass_rate_dimensionless;         /**< Q / (rho sqrt(g) d^(3/2)) */
    double mass_rate_dimensionless_se;
    int batches; /**< batches used */
} sf_flow_rate;

/**
 * Measures the rates from `count` exit events in time order (as sf_silo_exits gives them) of a
 * run that started with initial_grains grains of material density rho (kg/m^2), reference
 * diameter d (m) and gravity g (m/s^2). Returns SF_OK with out->status telling whether the rates
 * are of the whole window, of its part before the run ended, or missing (a run with too few
 * exits is a result, not an error; msg says why), or
 * SF_ERR_INVALID / SF_ERR_NONFINITE with a message for bad arguments (window fractions, batches,
 * times that are not finite or not in order).
 */
int sf_flow_rate_measure(const sf_exit_event *exits, int count, int initial_grains, double rho,
                         double d, double g, const sf_flow_def *def, sf_flow_rate *out, char *msg,
                         size_t msg_len);

/** The same for a silo's exits so far, with its grain count, density, d and gravity. */
int sf_flow_rate_of_silo(const sf_silo *silo, const sf_flow_def *def, sf_flow_rate *out, char *msg,
                         size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
