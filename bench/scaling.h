/* siloflow-bench --scaling (scaling.c): cost per grain and step against the number of grains. */
#ifndef SILOFLOW_BENCH_SCALING_H
#define SILOFLOW_BENCH_SCALING_H

/* Runs the scaling mode with the program's arguments; returns the exit status (0, 1 a size
 * failed, 2 bad arguments). */
int sf_bench_scaling_main(int argc, char **argv);

#endif
