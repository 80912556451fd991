/* Progress on standard error: a live line with a bar on a terminal, a plain line at a steady
 * pace in a log (docs/cli.md, "Progress"). */
#ifndef SILOFLOW_CLI_PROGRESS_H
#define SILOFLOW_CLI_PROGRESS_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/study.h"

/* Default seconds between two lines when standard error is not a terminal. */
#define SF_PROGRESS_EVERY 10.0

typedef struct sf_progress {
    bool on;      /* print anything at all (not --quiet) */
    bool tty;     /* standard error is a terminal: one line rewritten in place */
    double every; /* seconds between lines in a log */
    double next;  /* wall time (sf_progress_now) of the next log line */
    bool shown;   /* a terminal line is on screen */
    bool ended;   /* the final log line was written */
} sf_progress;

/* Sets p up for standard error; `every` <= 0 takes SF_PROGRESS_EVERY. */
void sf_progress_init(sf_progress *p, bool quiet, double every);

/* Monotonic wall time, s. */
double sf_progress_now(void);

/* Whether to print now: always on a terminal; in a log the first call, then once per `every`
 * seconds, and once at the end (final = true). */
bool sf_progress_due(sf_progress *p, bool final);

/* Writes line (no newline) to standard error: in place on a terminal, as a line in a log. */
void sf_progress_print(sf_progress *p, const char *line);

/* Clears the terminal line, if one is shown. */
void sf_progress_clear(sf_progress *p);

/* "[#######.............]" for a fraction 0..1 (clamped), width characters between brackets. */
void sf_progress_bar(double fraction, int width, char *buf, size_t len);

/* "45s", "3m05s", "2h10m"; "?" when s < 0. */
void sf_progress_duration(double s, char *buf, size_t len);

/* Parses the value of --progress-every (seconds > 0); prints the error and returns false on
 * bad input. */
bool sf_progress_parse_every(const char *command, const char *text, double *every);

/* The progress of a sweep under a name ("sweep", "paper: study fig2"), for sf_progress_sweep. */
typedef struct sf_sweep_meter {
    sf_progress pr;
    const char *what;
} sf_sweep_meter;

/* The sweep runner's progress callback (sf_sweep_options.progress, user an sf_sweep_meter): on a
 * terminal "WHAT [bar] 6/9 runs done, ... ETA 1m07s", in a log "WHAT: 6/9 runs done, ...,
 * 2m14s elapsed, about 1m07s left" (docs/cli.md, "Progress"). */
void sf_progress_sweep(const sf_sweep_progress *p, void *meter);

#endif
