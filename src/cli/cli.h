/* The siloflow program's subcommands. Only this folder prints or picks exit codes. */
#ifndef SILOFLOW_CLI_H
#define SILOFLOW_CLI_H

#include <stdio.h>

/* Exit statuses (docs/cli.md). A clogged discharge is a result: SF_EXIT_OK. */
enum {
    SF_EXIT_OK = 0,
    SF_EXIT_FAILURE = 1,     /* the run failed while running (I/O, numerical blow-up) */
    SF_EXIT_USAGE = 2,       /* bad input: options, configuration, output folder */
    SF_EXIT_INTERRUPTED = 130 /* stopped by SIGINT (128 + 2) */
};

typedef struct sf_command {
    const char *name;
    const char *summary;
    int (*main)(int argc, char **argv); /* argv[0] is the command name */
    void (*help)(FILE *out);
} sf_command;

int sf_cmd_run(int argc, char **argv);
void sf_cmd_run_help(FILE *out);


#endif
