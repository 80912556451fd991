/* The study subcommands: sweep, table, fit. */
#ifndef SILOFLOW_CMD_STUDY_H
#define SILOFLOW_CMD_STUDY_H

#include <stdio.h>

int sf_cmd_sweep(int argc, char **argv);
void sf_cmd_sweep_help(FILE *out);
int sf_cmd_table(int argc, char **argv);
void sf_cmd_table_help(FILE *out);
int sf_cmd_fit(int argc, char **argv);
void sf_cmd_fit_help(FILE *out);

#endif
