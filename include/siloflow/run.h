/*
 * siloflow run: one discharge from a resolved configuration into an output folder.
 *
 * sf_run() builds the silo, steps it to the end (completed, clogged or time limit), measures the
 * flow rate and writes the outputs (docs/outputs.md): snapshot_open.png, snapshot_mid.png,
 * exits.csv and, last, summary.json. Every file is written atomically, so a folder holds a
 * summary.json only when the run finished and every other output of it is complete.
 *
 * It never prints: progress goes to a callback, errors to the message buffer. It can be called
 * any number of times in one process (sweeps), from several threads on different folders.
 *
 * Per-step measurements hook in as observers (sf_run_observer): the built-in ones are listed in
 * run.c (builtin_observers[]), callers may pass more in sf_run_options.
 */
#ifndef SILOFLOW_RUN_H
#define SILOFLOW_RUN_H

#include <stdatomic.h>
#include <stdbool.h>
#include <stddef.h>

#include <cjson/cJSON.h>

#include "siloflow/avalanches.h"
#include "siloflow/config.h"
#include "siloflow/run_record.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** What a progress callback sees. */
typedef struct sf_run_progress {
    sf_phase phase;
    double sim_time;       /**< simulated time since the start, s */
    double discharge_time; /**< simulated time since opening, s (0 before) */
    int grains_out;        /**< discharged so far */
    int target;            /**< exits that complete the run */
    int grain_count;
    double rate;           /**< particle rate over the last simulated second, grains/s */
    double wall_seconds;   /**< since sf_run() started, s */
    double eta_seconds;    /**< wall-clock estimate of the time left, s; < 0 when unknown */
    long steps;
} sf_run_progress;

typedef void (*sf_run_progress_fn)(const sf_run_progress *progress, void *user);

/** What an observer sees at each call. */
typedef struct sf_run_context {
    const sf_config *config;
    const sf_silo *silo;
    const char *out_dir;
    bool just_opened; /**< the outlet opened during the step that was just taken */
} sf_run_context;

/**
 * A per-run measurement. Every callback may be NULL; a non-OK return ends the run with that
 * status and the message. `finish` is called only for runs that reached their end, before
 * summary.json is written: it writes its own files (atomically, into out_dir) and may fill its
 * part of the run record (run_record.h), which becomes summary.json. `destroy` is always
 * called last.
 */
typedef struct sf_run_observer {
    const char *name;
    void *user;
    int (*begin)(void *user, const sf_run_context *ctx, char *msg, size_t msg_len);
    int (*step)(void *user, const sf_run_context *ctx, char *msg, size_t msg_len);
    int (*finish)(void *user, const sf_run_context *ctx, sf_run_record *record, char *msg,
                  size_t msg_len);
    void (*destroy)(void *user);
} sf_run_observer;

/** Makes one observer for a run of this configuration (sets out->... ; user owned by it). */
typedef int (*sf_run_observer_factory)(const sf_config *cfg, sf_run_observer *out, char *msg,
                                       size_t msg_len);

/** Options of one run. Start from sf_default_run_options(). */
typedef struct sf_run_options {
    const char *out_dir;          /**< output folder, created with its parents */
    bool force;                   /**< replace a previous result in out_dir */
    sf_run_progress_fn progress;  /**< may be NULL */
    void *progress_user;
    double progress_interval;     /**< wall seconds between progress calls (0.25) */
    const atomic_int *cancel;     /**< when it becomes non-zero the run stops (may be NULL) */
    const sf_run_observer_factory *observers; /**< extra observers, after the built-in ones */
    int observer_count;
} sf_run_options;

sf_run_options sf_default_run_options(void);

/** The flow rate of a run over its steady window. */
typedef struct sf_run_flow {
    sf_flow_status status;         /**< ok, partial (ended inside the window) or not_measured */
    double mass_rate;              /**< Q, kg/s */
    double mass_rate_stderr;       /**< kg/s */
    double particle_rate;          /**< Q_p, grains/s */
    double particle_rate_stderr;   /**< grains/s */
    double mass_rate_dimensionless;        /**< Q / (rho sqrt(g) d^(3/2)) */
    double mass_rate_dimensionless_stderr;
    double t0, t1;                 /**< window, s since opening */
    int n0, n1;                    /**< exits at the ends of the window measured (1-based) */
    int batches;                   /**< batches used for the standard errors */
} sf_run_flow;

/** What a run reports back (also in summary.json). */
typedef struct sf_run_result {
    sf_end_reason end;    /**< completed, clogged or time_limit; NONE when it did not end */
    int grains_exited;
    int target_exits;     /**< exits that complete the run, ceil(stop_fraction grain_count) */
    int escaped;          /**< grains that left other than through the outlet (0) */
    long steps;
    double sim_time;      /**< s */
    double open_time;     /**< s since the start */
    bool settle_forced;   /**< the outlet opened at settle_max_time */
    double settle_ke;     /**< mean kinetic energy per grain at opening, units of m g d */
    double wall_seconds;
    sf_run_flow flow;
    /** With protocol.restart = local or global: the avalanche sizes (the arch fields as in
     * summary.json's avalanches object); count 0 otherwise. */
    sf_avalanche_stats avalanches;
} sf_run_result;

/**
 * Runs one discharge. Returns:
 * - SF_OK: the run ended (completed, clogged or time limit) and every output was written;
 * - SF_ERR_INVALID: the configuration is not resolved or cannot be built (grains that do not
 *   fit), or out_dir already holds a summary.json and force is false; nothing was written;
 * - SF_ERR_INTERRUPTED: *cancel became non-zero; no summary.json was written;
 * - SF_ERR_IO, SF_ERR_NOMEM, SF_ERR_NONFINITE, ...: a runtime failure, no summary.json.
 * `res` (may be NULL) is filled as far as the run got.
 */
int sf_run(const sf_config *cfg, const sf_run_options *opt, sf_run_result *res, char *msg,
           size_t msg_len);

/**
 * sf_run() on a silo the caller made from cfg->silo (sf_silo_create) and may have stepped: in
 * particular one settled and held (sf_silo_hold_open) then given cfg's aperture
 * (sf_silo_set_aperture), so one settled packing serves several apertures; the outputs are those
 * a fresh sf_run() of cfg would write (wall_seconds counts only this call). The silo is stepped
 * to its end and left to the caller to destroy. SF_ERR_INVALID when the silo has ended or its
 * aperture is not cfg's.
 */
int sf_run_silo(const sf_config *cfg, sf_silo *silo, const sf_run_options *opt, sf_run_result *res,
                char *msg, size_t msg_len);

/** The names of the files a run writes into its folder, NULL-terminated (summary.json last). */
extern const char *const sf_run_output_files[];

#ifdef __cplusplus
}
#endif

#endif
