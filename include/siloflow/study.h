/*
 * siloflow studies: many discharges from one study file, run in parallel worker processes,
 * resumable, aggregated into a table of conditions.
 *
 * A study file has the sections and keys of a run configuration (config.h); any value may be a
 * comma-separated list and any list item a range "start:stop:step" (inclusive of stop). The
 * runs are the Cartesian product of every key's values, times `[sweep] realizations`, each
 * realisation r with the seed sf_study_seed([sweep] base_seed, r) (the same for every condition,
 * so conditions are compared on the same random fillings).
 *
 * Every run lives in DIR/runs/<name>/ with the outputs of `siloflow run` plus config.ini (its
 * resolved configuration) and study.json (its place in the study). A run whose summary.json
 * exists is complete and never run again. Nothing here prints; progress reaches the caller
 * through a callback.
 */
#ifndef SILOFLOW_STUDY_H
#define SILOFLOW_STUDY_H

#include <signal.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/config.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Longest run name, bytes with the NUL. */
#define SF_STUDY_NAME_LEN 256
/** Most values one key may expand to. */
#define SF_STUDY_MAX_VALUES 100000

/**
 * Expands one study value: "4", "4, 6, 8", "4:8:0.5" or "4:6:1, 10". Numbers are written in
 * their shortest exact form ("6.0" gives "6"); other items are kept as written (trimmed).
 * On success *values is a malloc'ed array of *count malloc'ed strings (free with
 * sf_study_free_values). Errors (SF_ERR_INVALID, reason in msg): empty items, a range without
 * exactly three numbers, a step <= 0, stop < start, more than SF_STUDY_MAX_VALUES values, a
 * value repeated.
 */
int sf_study_expand_value(const char *text, char ***values, int *count, char *msg, size_t msg_len);
void sf_study_free_values(char **values, int count);

/** The seed of realisation r (0-based): output r+1 of a SplitMix64 stream seeded with base. */
uint64_t sf_study_seed(uint64_t base_seed, int realization);

/** One key of the study and its values, in the order of the file. */
typedef struct sf_study_axis {
    char key[64];   /**< "silo.aperture" */
    int line;       /**< line in the study file */
    int count;      /**< number of values, >= 1 */
    char **values;  /**< canonical text of each value */
} sf_study_axis;

/** A loaded study. */
typedef struct sf_study {
    char *path;            /**< the study file, as given */
    int axis_count;
    sf_study_axis *axes;   /**< every key of the file outside [sweep] */
    int realizations;      /**< [sweep] realizations, >= 1 (1) */
    uint64_t base_seed;    /**< [sweep] base_seed (1) */
    int reuse_packing;     /**< [sweep] reuse_packing: settle once per packing group (true) */
    int condition_count;   /**< product of the axes' counts */
    char **condition_names; /**< run name of each condition, without the realisation */
} sf_study;

/** One run of a study. */
typedef struct sf_study_run {
    int index;        /**< 0 .. sf_study_run_count()-1: condition-major, realisation fastest */
    int condition;    /**< 0 .. condition_count-1 */
    int realization;  /**< 0 .. realizations-1 */
    uint64_t seed;
    char name[SF_STUDY_NAME_LEN]; /**< folder name under DIR/runs */
} sf_study_run;

/**
 * Loads and checks a study: syntax, [sweep] keys (realizations 1..100000, base_seed), every
 * value of every key against the configuration, every combination resolved (so no run can fail
 * on its configuration), unique run names. run.seed may not be set (seeds come from base_seed).
 * Messages name the file, line and key. The file follows the grammar of configuration files
 * (docs/cli.md, "File format"). Returns SF_OK, SF_ERR_IO (not a regular file of at most
 * 1 MiB, or unreadable), SF_ERR_NOMEM or SF_ERR_INVALID.
 */
int sf_study_load(const char *path, sf_study **out, char *msg, size_t msg_len);
/** Same from text in memory; `name` stands for the file in messages. */
int sf_study_load_string(const char *text, const char *name, sf_study **out, char *msg,
                         size_t msg_len);
/** Same for len bytes that may hold NUL bytes (refused, as in a file). */
int sf_study_load_buffer(const char *text, size_t len, const char *name, sf_study **out,
                         char *msg, size_t msg_len);
void sf_study_free(sf_study *study);

/** Total runs: condition_count * realizations. */
int sf_study_run_count(const sf_study *study);

/**
 * Run `index`. Its name is built from the grain shape, size matching, friction and aperture
 * (always, e.g. "disk_area_mu0.5_D6"), then every other key with more than one value
 * ("grains.count-200"), then the realisation ("r003"): "disk_area_mu0.5_D6_r003".
 */
int sf_study_run_at(const sf_study *study, int index, sf_study_run *out);

/**
 * Packing groups: the runs that differ only in silo.aperture (same realisation, same values of
 * every other key) start from the same settled packing, since the closed base does not depend on
 * the aperture (silo.h). True when the study has several apertures and reuse_packing is on.
 */
int sf_study_reuses_packing(const sf_study *study);
/** The packing group of run `index` (0 .. realizations * conditions / apertures - 1); every run is
 * its own group (the run index) when sf_study_reuses_packing() is false. */
long sf_study_group_of(const sf_study *study, int index);
/** The task (0 .. tasks-1) that runs run `index` when a sweep is split in `tasks`: whole packing
 * groups go round-robin to the tasks. */
int sf_study_task_of(const sf_study *study, int index, int tasks);

/** The resolved configuration of a run: defaults, the study's values, its seed. */
int sf_study_run_config(const sf_study *study, const sf_study_run *run, sf_config *out, char *msg,
                        size_t msg_len);

/**
 * Runs one discharge from a resolved configuration into an existing folder; returns 0 or a
 * negative sf_status with the reason in msg. `user` is sf_sweep_options.run_user.
 */
typedef int (*sf_study_run_fn)(const sf_config *config, const char *run_dir, char *msg,
                               size_t msg_len, void *user);

/** Counters of a sweep, given to the progress callback and returned at the end. */
typedef struct sf_sweep_progress {
    int total;     /**< runs this process is responsible for */
    int done;      /**< finished one way or another: skipped + ran + failed */
    int skipped;   /**< already complete when the sweep started */
    int ran;       /**< completed (or clogged) by this sweep */
    int failed;    /**< ended with an error (recorded in the run's error.txt) */
    int clogged;   /**< among the complete runs, those that clogged */
    int busy;      /**< held by another sweep (its lock), left to it */
    int running;   /**< in flight now */
    int stopping;  /**< 1 once a stop was asked: nothing starts, the runs in flight are stopped */
    double elapsed; /**< wall time since the start, s */
    double eta;     /**< estimated wall time to the end, s; < 0 when unknown */
} sf_sweep_progress;

typedef struct sf_sweep_options {
    int jobs;        /**< worker processes, >= 1 */
    int task, tasks; /**< this process runs the runs with sf_study_task_of() == task (0, 1) */
    sf_study_run_fn run;   /**< NULL: sf_run, the same discharge as `siloflow run` */
    void *run_user;
    /** When non-NULL and set (e.g. by a SIGINT handler), no new run starts and the workers in
     * flight are stopped (SIGTERM, SIGKILL 10 s later) and waited for: their runs are left
     * without summary.json, so the next sweep runs them. */
    const volatile sig_atomic_t *stop;
    /** Called after every change of the counters (may be NULL). */
    void (*progress)(const sf_sweep_progress *p, void *user);
    void *progress_user;
} sf_sweep_options;

sf_sweep_options sf_default_sweep_options(void);

/**
 * Runs the study into dir (created if needed): skips complete runs, starts the others in up to
 * `jobs` forked worker processes, each locking its run folder (flock on DIR/runs/<name>/.lock,
 * so two sweeps never run the same folder; a busy one is left to its owner), records a failure
 * in the run's error.txt without stopping the others, then rebuilds DIR/table.csv.
 * Refuses (SF_ERR_INVALID, before running anything) when a folder already holds a complete run of
 * a different configuration. Returns SF_OK when every run is complete, SF_ERR_INTERRUPTED when
 * stopped, SF_ERR_RUNS_FAILED when some runs failed (counts in *result).
 */
int sf_sweep(const sf_study *study, const char *dir, const sf_sweep_options *opts,
             sf_sweep_progress *result, char *msg, size_t msg_len);

/**
 * Rebuilds DIR/table.csv from every complete run under DIR/runs (atomically, under a lock, so
 * concurrent sweeps leave the newest). One row per condition (the varied keys other than the
 * seed); see docs/outputs.md for the columns. *rows (may be NULL) receives the row count.
 */
int sf_study_table(const char *dir, int *rows, char *msg, size_t msg_len);

/**
 * How far the sweeps of `study` into DIR have got: *complete receives the runs with a valid
 * summary.json, *failed those with an error.txt and no summary; the other runs have not been
 * run (or were stopped part-way). Returns SF_OK, or SF_ERR_INVALID for bad arguments.
 */
int sf_study_count_runs(const sf_study *study, const char *dir, int *complete, int *failed);

/** What sf_study_table_report found besides the rows. */
typedef struct sf_table_report {
    int rows;          /**< conditions written */
    int problem_runs;  /**< runs whose files are broken: counted as failed in their row, or in
                            no row when even their condition is unknown */
    char *problems;    /**< one line per such run, "runs/NAME: what is wrong" (malloc'ed; NULL
                            when there are none) */
} sf_table_report;

/**
 * sf_study_table, and names the runs it could not read whole: a summary.json that is truncated
 * or not JSON, a study.json or config.ini that is missing or corrupt. Such runs are counted as
 * failed in their row (their condition from config.ini, or from the configuration in
 * summary.json when config.ini is lost). Free the report with sf_table_report_free.
 */
int sf_study_table_report(const char *dir, sf_table_report *rep, char *msg, size_t msg_len);
void sf_table_report_free(sf_table_report *rep);

/** Which rows of a table enter a Beverloo fit. */
typedef struct sf_fit_table_options {
    double min_aperture; /**< rows with a smaller aperture (units of d) are left out (0) */
    int min_runs;        /**< rows averaged over fewer runs are left out (2: a standard error
                              needs two) */
} sf_fit_table_options;

sf_fit_table_options sf_default_fit_table_options(void);

/**
 * Fits the 2D Beverloo law (beverloo.h) to every series of a table.csv: rows sharing shape,
 * size_match, friction (and any other condition column before `runs`) form a series, fitted on
 * aperture against mass_rate_dimensionless weighted by mass_rate_dimensionless_stderr, once with
 * the exponent 3/2 and once with it free. *csv receives the malloc'ed result CSV (columns in
 * docs/outputs.md); a series that cannot be fitted gets a row with its reason in `error`.
 * *series (may be NULL) receives the number of series. SF_ERR_IO when the table cannot be read,
 * SF_ERR_INVALID when it lacks a needed column.
 */
int sf_study_fit_table(const char *table_path, const sf_fit_table_options *opts, char **csv,
                       int *series, char *msg, size_t msg_len);

/** What a Slurm job array needs to run a study. */
typedef struct sf_slurm_options {
    const char *siloflow;   /**< absolute path of the siloflow program */
    const char *study_path; /**< absolute path of the study file */
    const char *dir;        /**< absolute output folder */
    int tasks;              /**< array tasks, >= 1 */
    int cpus_per_task;      /**< workers per task (-j), >= 1 */
    const char *partition;  /**< NULL: the cluster's default */
    const char *time_limit; /**< Slurm --time, NULL: none */
    const char *job_name;   /**< NULL: "siloflow-sweep" */
} sf_slurm_options;

/**
 * Writes DIR/slurm/sweep.sbatch, a job-array script whose task I runs
 * `siloflow sweep STUDY --out DIR --task I --tasks M -j CPUS`, logs in DIR/slurm/. The script's
 * path goes to script_path. Returns SF_OK or SF_ERR_IO / SF_ERR_INVALID.
 */
int sf_study_slurm_script(const sf_slurm_options *opts, char *script_path, size_t path_len,
                          char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
