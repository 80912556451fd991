/* The paper subcommands: plot (draw from study folders) and paper (run the studies, draw all). */
#ifndef SILOFLOW_CMD_PAPER_H
#define SILOFLOW_CMD_PAPER_H

#include <stdio.h>

#include "siloflow/paper.h"
#include "siloflow/run.h"

int sf_cmd_plot(int argc, char **argv);
void sf_cmd_plot_help(FILE *out);
int sf_cmd_paper(int argc, char **argv);
void sf_cmd_paper_help(FILE *out);

/* Parses a comma-separated list of "png", "pdf", "svg"; prints the error and returns -1. */
int sf_cli_parse_formats(const char *cmd, const char *list, sf_paper_draw_options *out);
/* Prints one line per item drawn (files, runs, notes) to out. */
void sf_cli_print_item(FILE *out, const sf_paper_item_info *info);
/* Prints Table I from DIR/table1.csv beside the published values; returns 0 if it was read. */
int sf_cli_print_table1(FILE *out, const char *dir);

/* The observer behind `siloflow run --movie` (movie_observer.c): movie.mp4 in the run folder. */
int sf_cli_movie_observer(const sf_config *cfg, sf_run_observer *out, char *msg, size_t len);

/* Removes what an interrupted `run --movie` left in dir (litter.c): movie_frames/, a partial
 * or earlier movie.mp4 (the run layer removes its own outputs' temporaries). */
int sf_cli_clear_litter(const char *dir, char *msg, size_t len);
/* The observer that does it when a run starts (after every check, before the first step). */
int sf_cli_litter_observer(const sf_config *cfg, sf_run_observer *out, char *msg, size_t len);

/* True once SIGINT or SIGTERM asked the running command to stop (cmd_run.c). */
int sf_cli_stop_requested(void);

#endif
