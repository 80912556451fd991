/* siloflow: the command-line program. Dispatches to one subcommand. */
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "cmd_paper.h"
#include "cmd_study.h"
#include "siloflow/run.h"

static void help_help(FILE *out);
static int help_main(int argc, char **argv);

/* A new subcommand is one line here and a sf_cmd_NAME / sf_cmd_NAME_help pair. */
static const sf_command commands[] = {
    {"run", "one discharge of a silo, from a configuration to an output folder", sf_cmd_run,
     sf_cmd_run_help},
    {"sweep", "a study: many runs in parallel, resumable, or as a Slurm job array", sf_cmd_sweep,
     sf_cmd_sweep_help},
    {"table", "rebuild a sweep's table.csv from its runs", sf_cmd_table, sf_cmd_table_help},
    {"fit", "Beverloo fits of each series of a table.csv", sf_cmd_fit, sf_cmd_fit_help},
    {"plot", "draw the paper's figures and Table I from study folders", sf_cmd_plot,
     sf_cmd_plot_help},
    {"paper", "run the paper's studies and draw all its figures, Table I and a report",
     sf_cmd_paper, sf_cmd_paper_help},
    {"help", "help on the program or on one command", help_main, help_help},
};
static const int command_count = (int)(sizeof commands / sizeof commands[0]);

static void program_help(FILE *out)
{
    fprintf(out,
            "usage: siloflow COMMAND [OPTIONS]\n"
            "       siloflow --version | --help\n"
            "\n"
            "2D silo discharge simulations of disks and polygons (Goldberg, Carlevaro and\n"
            "Pugnaloni's setup by default).\n"
            "\n"
            "commands:\n");
    for (int i = 0; i < command_count; i++)
        fprintf(out, "  %-8s %s\n", commands[i].name, commands[i].summary);
    fprintf(out, "\n"
                 "Run 'siloflow COMMAND --help' for a command's options; docs/cli.md has them all.\n"
                 "First run: siloflow run --out out/first\n");
}

static const sf_command *find_command(const char *name)
{
    for (int i = 0; i < command_count; i++)
        if (strcmp(commands[i].name, name) == 0)
            return &commands[i];
    return NULL;
}

static int unknown_command(const char *name)
{
    const char *names[16];
    for (int i = 0; i < command_count && i < 16; i++)
        names[i] = commands[i].name;
    const char *near = sf_config_nearest(name, names, command_count);
    fprintf(stderr, "siloflow: unknown command '%s'%s%s%s\n", name, near ? " (did you mean '" : "",
            near ? near : "", near ? "'?)" : "");
    fprintf(stderr, "Run 'siloflow --help' for the list of commands.\n");
    return SF_EXIT_USAGE;
}

static void help_help(FILE *out)
{
    fprintf(out, "usage: siloflow help [COMMAND]\n\n"
                 "Prints the program's help, or COMMAND's (the same as 'siloflow COMMAND "
                 "--help').\n");
}

static int help_main(int argc, char **argv)
{
    if (argc < 2) {
        program_help(stdout);
        return SF_EXIT_OK;
    }
    if (strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "--help") == 0) {
        help_help(stdout);
        return SF_EXIT_OK;
    }
    const sf_command *c = find_command(argv[1]);
    if (!c)
        return unknown_command(argv[1]);
    c->help(stdout);
    return SF_EXIT_OK;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        program_help(stderr);
        return SF_EXIT_USAGE;
    }
    const char *first = argv[1];
    if (strcmp(first, "--version") == 0 || strcmp(first, "-V") == 0) {
        printf("siloflow %s (%s)\n", sf_version(), sf_revision());
        return SF_EXIT_OK;
    }
    if (strcmp(first, "--help") == 0 || strcmp(first, "-h") == 0) {
        program_help(stdout);
        return SF_EXIT_OK;
    }
    if (first[0] == '-') {
        fprintf(stderr, "siloflow: unknown option '%s' before the command\n", first);
        fprintf(stderr, "Run 'siloflow --help' for usage.\n");
        return SF_EXIT_USAGE;
    }
    const sf_command *c = find_command(first);
    if (!c)
        return unknown_command(first);
    return c->main(argc - 1, argv + 1);
}
