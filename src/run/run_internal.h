/* Pieces of the run layer shared between its files. */
#ifndef SILOFLOW_RUN_INTERNAL_H
#define SILOFLOW_RUN_INTERNAL_H

#include "siloflow/run.h"

/* snapshot_open.png at opening and snapshot_mid.png when the exits reach the middle of the
 * flow window. */
int sf_snapshot_observer_create(const sf_config *cfg, sf_run_observer *out, char *msg,
                                size_t msg_len);

/* fields.csv, fields.vtk, profiles.csv and the heat maps fields_*.png, sampled over the flow
 * window; the "fields" and "outlet" objects of summary.json. */
int sf_fields_observer_create(const sf_config *cfg, sf_run_observer *out, char *msg,
                              size_t msg_len);

/* avalanches.csv and the "avalanches" object of summary.json, for runs with a restart. */
int sf_avalanche_observer_create(const sf_config *cfg, sf_run_observer *out, char *msg,
                                 size_t msg_len);

/* The resolved configuration as a JSON object of sections, as in summary.json. */
cJSON *sf_config_json(const sf_config *cfg);

#endif
