/* The siloflow program's subcommands. Only this folder prints or picks exit codes. */
#ifndef SILOFLOW_CLI_H
#define SILOFLOW_CLI_H

#include <signal.h>
#include <stdio.h>

/* Exit statuses (docs/cli.md). A clogged discharge is a result: SF_EXIT_OK. */
enum {
    SF_EXIT_OK = 0,
    SF_EXIT_FAILURE = 1,     /* the run failed while running (I/O, numerical blow-up) */
    SF_EXIT_USAGE = 2,       /* bad input: options, configuration, output folder */
    SF_EXIT_INTERRUPTED = 130 /* stopped by SIGINT (128 + 2) */
};

/* Stopping studies (stop.c): SIGINT and SIGTERM set sf_cli_stop_signal to the signal, which a
 * sweep reads as its stop request (sf_sweep_options.stop). */
extern volatile sig_atomic_t sf_cli_stop_signal;
typedef struct sf_cli_saved_signals {
    struct sigaction sigint, sigterm;
} sf_cli_saved_signals;
/* Installs the handler for both signals; the previous handlers go to *old (may be NULL). */
void sf_cli_catch_stop(sf_cli_saved_signals *old);
void sf_cli_release_stop(const sf_cli_saved_signals *old);
/* The signal that stopped the studies (SIGINT when the flag was not set by a signal). */
int sf_cli_stopped_by(void);
/* "SIGTERM" or "SIGINT". */
const char *sf_cli_signal_name(int sig);

typedef struct sf_command {
    const char *name;
    const char *summary;
    int (*main)(int argc, char **argv); /* argv[0] is the command name */
    void (*help)(FILE *out);
} sf_command;

int sf_cmd_run(int argc, char **argv);
void sf_cmd_run_help(FILE *out);


#endif
