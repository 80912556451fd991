/*
 * siloflow run record: what one run produced, as one typed struct, and its file summary.json.
 *
 * The run layer fills a record and writes it (sf_run_record_write); every reader of runs (the
 * sweep, the table, the paper) reads it back with sf_run_record_read. Every key of summary.json
 * is named once, in the field table of src/io/run_record.c; docs/outputs.md describes them.
 * Numbers that do not exist (a rate never measured, a failed fit) are NaN here and null in the
 * file. Nothing here prints.
 */
#ifndef SILOFLOW_RUN_RECORD_H
#define SILOFLOW_RUN_RECORD_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <cjson/cJSON.h>

#include "siloflow/avalanches.h"
#include "siloflow/flow_rate.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** The avalanches of a run with a restart (protocol.restart = local or global; avalanches.h);
 * the rows themselves are in avalanches.csv. */
typedef struct sf_run_record_avalanches {
    bool present;           /**< the run had a restart (the key exists) */
    sf_avalanche_stats stats;
} sf_run_record_avalanches;

/** The flow rate over the measurement window (flow_rate.h says how it is measured). */
typedef struct sf_run_record_flow {
    sf_flow_status status;  /**< ok, partial (the run ended inside the window) or not_measured */
    char note[256];         /**< why the rate is partial or missing ("" when ok) */
    double mass_rate, mass_rate_stderr;         /**< kg/s */
    double particle_rate, particle_rate_stderr; /**< grains/s */
    double mass_rate_dimensionless, mass_rate_dimensionless_stderr; /**< Q/(rho g^1/2 d^3/2) */
    double t0, t1;          /**< the window measured, s since opening */
    double start_fraction, end_fraction; /**< the window asked for, fractions of the grains */
    int rank_start, rank_end; /**< ranks (from 1) of the exits bounding the window measured */
    int exits;              /**< exits inside the window measured (rank_end - rank_start) */
    double mass;            /**< their mass, kg */
    int batches;            /**< batches of the standard error */
} sf_run_record_flow;

/** The cell fields of the run (docs/outputs.md, "fields"). */
typedef struct sf_run_record_fields {
    bool present;           /**< the run had a fields observer (the key exists) */
    bool enabled;           /**< fields were sampled; the members below are set only then */
    double cell;            /**< d */
    int every;              /**< steps between samples */
    int nx, ny;
    long samples;
} sf_run_record_fields;

/** The outlet profiles and their fits (present only when fields were sampled). */
typedef struct sf_run_record_outlet {
    bool present;
    char velocity_fit[8];                       /**< "ok" or "failed" (then v0 is NaN) */
    char phi_fit[8];                            /**< "ok" or "failed" (an unphysical nu too) */
    double v0, v0_stderr, velocity_r2;          /**< m/s, m/s, - */
    double phi0, phi0_stderr, nu, nu_stderr, phi_r2;
    int bins;
    double strip, bin;                          /**< d */
    long samples;
    double t0, t1;                              /**< s since opening */
    char note[512];                             /**< why a fit failed ("" when both worked) */
} sf_run_record_outlet;

/** The film of the discharge (`siloflow run --movie`). */
typedef struct sf_run_record_movie {
    bool present;
    char file[32];          /**< "movie.mp4" */
    int frames, fps;
    double frame_interval;  /**< simulated s between frames */
} sf_run_record_movie;

/** The grain of the run. */
typedef struct sf_run_record_grain {
    char kind[16];          /**< "disk", "triangle", ... (sf_grain_kind_name) */
    int sides;              /**< 0 for a disk */
    double area, mass, circumradius, inradius, side, perimeter; /**< m^2, kg, m, m, m, m */
} sf_run_record_grain;

/** The settling before the outlet opened. */
typedef struct sf_run_record_settle {
    double open_time;       /**< s since the start */
    long steps;
    bool forced;            /**< opened at settle_max_time without the criterion */
    double kinetic_energy;  /**< m g d per grain at opening */
    double criterion_ke;    /**< m g d */
    double hold;            /**< s */
} sf_run_record_settle;

/** What one run produced: the content of its summary.json. */
typedef struct sf_run_record {
    sf_end_reason end;      /**< "status": completed, clogged or time_limit */
    int grains_exited, grain_count, target_exits, escaped;
    uint64_t seed;
    double wall_seconds;    /**< s */
    double cpu_seconds;     /**< s of processor time of the run's process (NaN in older files) */
    long steps;
    double dt, sim_time, discharge_time; /**< s */
    char version[32];       /**< sf_version() of the program that ran it */
    char revision[64];      /**< sf_revision(); "" in files written before it was recorded */
    char engine[16];        /**< "native" or "box2d" */
    char snapshot_mid[32];  /**< "window middle", "end of run" or "" (no snapshots) */
    sf_run_record_grain grain;
    sf_run_record_settle settle;
    sf_run_record_flow flow;
    sf_run_record_fields fields;
    sf_run_record_outlet outlet;
    sf_run_record_movie movie;
    sf_run_record_avalanches avalanches;
    cJSON *config;          /**< owned: the resolved configuration, an object of sections */
} sf_run_record;

/** An empty record: numbers NaN (counts 0), texts "", nothing owned. */
void sf_run_record_init(sf_run_record *r);
/** Frees what the record owns and leaves it empty (as sf_run_record_init). */
void sf_run_record_free(sf_run_record *r);

/** The record as a JSON document (NULL when out of memory); the caller deletes it. */
cJSON *sf_run_record_to_json(const sf_run_record *r);
/**
 * Reads a record from a JSON document (as sf_run_record_to_json makes it). SF_ERR_INVALID with
 * the key named in msg when a required key is missing or of the wrong type; *out is then empty.
 */
int sf_run_record_from_json(const cJSON *doc, sf_run_record *out, char *msg, size_t msg_len);

/** Writes the record to path atomically (summary.json). */
int sf_run_record_write(const char *path, const sf_run_record *r, char *msg, size_t msg_len);
/**
 * Reads summary.json. SF_ERR_NOT_FOUND when there is no file, SF_ERR_IO when it cannot be read,
 * SF_ERR_INVALID when it is not a whole JSON document or lacks a key (a truncated file); msg
 * names the file and what is wrong.
 */
int sf_run_record_read(const char *path, sf_run_record *out, char *msg, size_t msg_len);

/** The types of the record's fields, for code that walks them (tests, tools). */
typedef enum sf_record_type {
    SF_RECORD_INT,
    SF_RECORD_LONG,
    SF_RECORD_U64,
    SF_RECORD_DOUBLE,
    SF_RECORD_BOOL,
    SF_RECORD_TEXT,
    SF_RECORD_END_REASON,
    SF_RECORD_FLOW_STATUS
} sf_record_type;

/** One key of summary.json and where its value lives in sf_run_record. */
typedef struct sf_record_field {
    const char *section; /**< "" for the top level, else "grain", "flow.window", ... */
    const char *key;
    sf_record_type type;
    size_t offset;       /**< of the value in sf_run_record */
    size_t size;         /**< of the value (the buffer size for texts) */
    unsigned flags;      /**< SF_RECORD_OPTIONAL: may be absent (then left empty) */
} sf_record_field;

#define SF_RECORD_OPTIONAL 1u

/** The fields of the record in file order (the config object excepted). */
int sf_run_record_field_count(void);
const sf_record_field *sf_run_record_field_at(int i);

#ifdef __cplusplus
}
#endif

#endif
