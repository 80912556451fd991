/*
 * siloflow configuration: the INI description of one discharge.
 *
 * A configuration starts from the paper's setup (sf_config_default), takes values from at most
 * one INI file and any number of "section.key=value" assignments, in that order (a later value
 * replaces an earlier one), and is then resolved (sf_config_resolve): cross-key rules are
 * checked, the silo definition is filled and checked by the silo model. Only a resolved
 * configuration may be run.
 *
 * Every message names where a value came from ("run.ini:12", "--set grains.count=0"), the key,
 * what was given and what is allowed; unknown sections and keys get the nearest valid name.
 * Messages may hold several errors, one per line. Nothing here prints.
 *
 * The table of keys (sf_config_key_count / sf_config_key_at) is the single description of the
 * configuration: parsing, printing and the documentation all follow it.
 */
#ifndef SILOFLOW_CONFIG_H
#define SILOFLOW_CONFIG_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Upper bound on the number of keys; the table holds sf_config_key_count() of them. */
#define SF_CONFIG_MAX_KEYS 64
/** Longest "where" label kept per key ("file:line" or "--set ..."), bytes with the NUL. */
#define SF_CONFIG_WHERE_LEN 128

/**
 * One discharge, as configured. Fields not in `silo` are the configuration's own; `silo` is
 * complete and checked only after sf_config_resolve().
 */
typedef struct sf_config {
    sf_silo_def silo;        /**< the silo model's definition (units as in silo.h) */
    int shape;               /**< sf_grain_shape */
    int sides;               /**< grains.sides as given; 0 = implied by the shape */
    int engine;              /**< sf_engine_kind */
    int size_match;          /**< sf_size_match */
    int restart;             /**< sf_restart */
    int arch_snapshots;      /**< clogs whose contacts and arch are saved */
    double gravity;          /**< magnitude of gravity, m/s^2, pointing to -y */
    double window_start;     /**< flow window start, fraction of the initial grains */
    double window_end;       /**< flow window end, fraction of the initial grains */
    int flow_batches;        /**< batches for the flow-rate standard error */
    bool snapshots;          /**< write snapshot_open.png and snapshot_mid.png */
    double snapshot_scale;   /**< snapshot pixels per d */
    double snapshot_speed_max; /**< top of the colour bar, m/s; 0 = sqrt(g D d) */
    bool fields_enabled;     /**< sample the cell fields and outlet profiles (fields.h) */
    double fields_cell;      /**< cell side, units of d */
    int fields_every;        /**< sample one step in this many during the flow window */
    double fields_strip;     /**< height of the outlet strip, units of d */
    double fields_bin;       /**< bin width across the outlet, units of d */
    bool is_set[SF_CONFIG_MAX_KEYS];                 /**< given by a file or --set */
    char where[SF_CONFIG_MAX_KEYS][SF_CONFIG_WHERE_LEN]; /**< where each given value came from */
    bool resolved;           /**< sf_config_resolve() succeeded since the last change */
} sf_config;

typedef enum sf_config_type {
    SF_CONFIG_DOUBLE = 0,
    SF_CONFIG_INT = 1,
    SF_CONFIG_UINT64 = 2,
    SF_CONFIG_BOOL = 3,
    SF_CONFIG_ENUM = 4
} sf_config_type;

/** The description of one key. */
typedef struct sf_config_key {
    const char *section;     /**< "grains" */
    const char *name;        /**< "friction" */
    sf_config_type type;
    const char *unit;        /**< "m/s", "d", "" for pure numbers */
    double min, max;         /**< allowed range (numbers) */
    bool min_open, max_open; /**< true when the bound itself is excluded */
    const char *const *choices; /**< NULL-terminated names for SF_CONFIG_ENUM */
    const char *help;        /**< one line: what it is, what 0 or a default rule means */
} sf_config_key;

/** Number of keys and the key at index 0..count-1 (in section order, as printed). */
int sf_config_key_count(void);
const sf_config_key *sf_config_key_at(int index);
/** Index of "section.key", or -1. */
int sf_config_key_find(const char *section, const char *name);

/** The paper's setup: disks at D = 10 d, mu = 0.5 (see docs/cli.md for every value). */
void sf_config_default(sf_config *c);

/**
 * Reads an INI file into c (the grammar of docs/cli.md, "File format"). Returns SF_OK,
 * SF_ERR_IO when the file cannot be read or is not a regular file of at most 1 MiB,
 * SF_ERR_NOMEM, or SF_ERR_INVALID with every problem found (syntax, unknown names, types,
 * ranges, repeats).
 */
int sf_config_load_file(sf_config *c, const char *path, char *msg, size_t msg_len);
/** Same for INI text in memory; `name` stands for the file name in messages. */
int sf_config_load_string(sf_config *c, const char *text, const char *name, char *msg,
                          size_t msg_len);
/** Same for len bytes of text that may hold NUL bytes (they are refused, as in a file). */
int sf_config_load_buffer(sf_config *c, const char *text, size_t len, const char *name,
                          char *msg, size_t msg_len);
/** Applies one "section.key=value" assignment, as given to --set. */
int sf_config_set(sf_config *c, const char *assignment, char *msg, size_t msg_len);
/** Applies value to "section.key"; `where` labels it in later messages (may be NULL). */
int sf_config_set_value(sf_config *c, const char *dotted_key, const char *value,
                        const char *where, char *msg, size_t msg_len);

/**
 * Checks the rules that involve several keys, fills c->silo and runs sf_silo_def_check.
 * Messages name the keys and where their values came from.
 */
int sf_config_resolve(sf_config *c, char *msg, size_t msg_len);

/** Writes key index i's current value as text (the form the parser reads back). */
int sf_config_value_string(const sf_config *c, int index, char *buf, size_t len);
/** Key i's value as a double (numbers, bools as 0/1, enums as their index). */
double sf_config_value_number(const sf_config *c, int index);

/** True when every key of a and b (both resolved) has the same value. */
bool sf_config_same_values(const sf_config *a, const sf_config *b);

/**
 * The configuration as INI text, every key included, with its unit and range as comments;
 * loading it gives back the same configuration. A key that follows another (walls.friction)
 * and was not given is printed commented out, so that the loaded file still follows.
 * Returns a malloc'ed string or NULL.
 */
char *sf_config_to_ini(const sf_config *c);

/**
 * The name among `candidates` closest to `name` (edit distance, case-insensitive, a swap of two
 * neighbours counting as one typo), or NULL when none is within a few typos of it. Used for
 * "did you mean" hints on keys, sections, commands and options.
 */
const char *sf_config_nearest(const char *name, const char *const *candidates, int count);

#ifdef __cplusplus
}
#endif

#endif
