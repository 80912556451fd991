/* Shared between the study files: condition layout, names, run records. */
#ifndef SILOFLOW_STUDY_INTERNAL_H
#define SILOFLOW_STUDY_INTERNAL_H

#include <stddef.h>
#include <stdint.h>

#include "siloflow/study.h"
#include "siloflow/text.h"

/* Value index of an axis in a condition (the last axis varies fastest). */
int sf_study_value_index(const sf_study *st, int condition, int axis);

/* Shortest exact text of a number, plain notation where reasonable ("20", "0.5"). */
void sf_study_format_number(double x, char *buf, size_t len);

/* The value of "section.key" in c as text (numbers by sf_study_format_number). */
void sf_study_key_text(const sf_config *c, const char *dotted, char *buf, size_t len);

/* Keys that are always part of a run's name and of the table's leading columns. */
int sf_study_is_condition_key(const char *key);

/* "disk", "triangle", ..., or "polygonN" for grains.shape = polygon. */
void sf_study_shape_label(const sf_config *c, char *buf, size_t len);

/* FNV-1a of the configuration's INI text without comments and blank lines: two runs have the
 * same hash exactly when every key (seed included) has the same value. */
uint64_t sf_study_config_hash(const char *ini_text);

/* Appends ",x" (10 significant digits), or "," where x is not finite, as table cells. */
void sf_study_csv_number(sf_text *b, double x);

/* Text of a whole file (malloc'ed, NUL-terminated) or NULL. */
char *sf_study_read_text(const char *path, size_t *len);

/* The default discharge: sf_run with the run's outputs in run_dir. */
int sf_study_default_run(const sf_config *config, const char *run_dir, char *msg, size_t msg_len,
                         void *user);

#endif
