/* A synthetic study folder with known Beverloo parameters, for the figure and report tests. */
#ifndef SILOFLOW_TESTS_SYNTH_H
#define SILOFLOW_TESTS_SYNTH_H

#include <stddef.h>

/* The prefactor C and offset k the synthetic rates follow, per shape (disk .. hexagon). */
extern const double synth_C[5], synth_k[5];
extern const char *const synth_shapes[5];

/* rho sqrt(g) d^(3/2) of the synthetic silo, kg/s. */
double synth_rate_scale(void);

/*
 * Writes DIR/table.csv (every condition the paper's items need, squares clogged at D <= 6),
 * DIR/runs/<name>/ with config.ini and summary.json for the same-area mu = 0.5 conditions,
 * fields.csv for disks and triangles at D = 10, snapshot_mid.png and snapshot_mid.csv for
 * disks, triangles and squares. noise: relative scatter of the rates (deterministic), also their standard error.
 * Returns 0 or -1 with the reason in msg.
 */
int synth_study(const char *dir, double noise, char *msg, size_t msg_len);

#endif
