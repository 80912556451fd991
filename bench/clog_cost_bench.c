/*
 * siloflow-clog-cost-bench: what one avalanche of a run with local restarts costs, and how much
 * of it is the clog wait (protocol.clog_timeout with no exit before a clog is declared).
 *
 * For every shape, aperture and sleeping setting given: the paper's silo (2000 grains, 20 d
 * wide; the library's defaults) with protocol.restart = local, run until the number of
 * avalanches asked for is recorded. Each step's processor time is attributed to the settling,
 * to an avalanche's flow (from its trigger to its last exit) or to its wait (from its last exit
 * to the clog; the wait of a failed trigger, retried, counts as flow); simulated seconds
 * likewise. Per avalanche: simulated seconds, CPU seconds, and
 * the wait's share of each.
 *
 * Usage: siloflow-clog-cost-bench [--sides 0,3] [--apertures 3,5] [--avalanches 5] [--seed 1]
 * Results go to standard output (a Markdown table); progress to standard error. Speed is
 * compared within one run (the machine is shared): the ratios are what counts.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench_clock.h"
#include "siloflow/silo.h"

enum { MAX_LIST = 16 };

typedef struct cost {
    int avalanches, grains;
    double settle_cpu;
    double flow_sim, wait_sim; /* s */
    double flow_cpu, wait_cpu; /* s */
} cost;

static int run_cost(int sides, double aperture, bool sleep, int avalanches, uint64_t seed,
                    cost *c)
{
    memset(c, 0, sizeof *c);
    sf_silo_def def = sf_default_silo_def();
    def.sides = sides;
    def.aperture = aperture;
    def.seed = seed;
    def.restart = SF_RESTART_LOCAL;
    def.clogs = avalanches;
    def.max_time = 1e6;
    def.world.sleep = sleep;
    sf_silo *s = NULL;
    char msg[256];
    int rc = sf_silo_create(&def, &s, msg, sizeof msg);
    if (rc != SF_OK) {
        fprintf(stderr, "siloflow-clog-cost-bench: creating the silo: %s\n", msg);
        return rc;
    }
    /* The steps since the latest exit, held until we know whether they end in a clog. */
    double pending_cpu = 0.0, pending_sim = 0.0;
    int exits = 0, seen = 0;
    const double dt = sf_silo_dt(s);
    while (sf_silo_phase(s) != SF_PHASE_DONE) {
        const bool settling = sf_silo_phase(s) == SF_PHASE_SETTLE;
        const double c0 = bench_clock_s(CLOCK_PROCESS_CPUTIME_ID);
        rc = sf_silo_step(s);
        const double cpu = bench_clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
        if (rc != SF_OK) {
            fprintf(stderr, "siloflow-clog-cost-bench: %s\n", sf_silo_error(s));
            break;
        }
        if (settling) {
            c->settle_cpu += cpu;
            continue;
        }
        pending_cpu += cpu;
        pending_sim += dt;
        if (sf_silo_exit_count(s) != exits) { /* the time since the last exit was flow */
            exits = sf_silo_exit_count(s);
            c->flow_cpu += pending_cpu;
            c->flow_sim += pending_sim;
            pending_cpu = pending_sim = 0.0;
        }
        if (sf_silo_avalanche_count(s) != seen) { /* it ended in a clog: that was the wait */
            seen = sf_silo_avalanche_count(s);
            c->wait_cpu += pending_cpu;
            c->wait_sim += pending_sim;
            pending_cpu = pending_sim = 0.0;
            fprintf(stderr, "  avalanche %d of %d\n", seen, avalanches);
        }
    }
    c->flow_cpu += pending_cpu; /* steps after the last clog (none when completed) */
    c->flow_sim += pending_sim;
    c->avalanches = sf_silo_avalanche_count(s);
    c->grains = sf_silo_exit_count(s);
    sf_silo_destroy(s);
    return rc;
}

static int parse_list(const char *text, double *out)
{
    int n = 0;
    char *copy = strdup(text), *save = NULL;
    for (char *t = strtok_r(copy, ",", &save); t && n < MAX_LIST; t = strtok_r(NULL, ",", &save))
        out[n++] = strtod(t, NULL);
    free(copy);
    return n;
}

int main(int argc, char **argv)
{
    double sides[MAX_LIST] = {0, 3}, apertures[MAX_LIST] = {3, 5};
    int nsides = 2, nap = 2, avalanches = 5;
    uint64_t seed = 1;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--sides") == 0 && i + 1 < argc)
            nsides = parse_list(argv[++i], sides);
        else if (strcmp(argv[i], "--apertures") == 0 && i + 1 < argc)
            nap = parse_list(argv[++i], apertures);
        else if (strcmp(argv[i], "--avalanches") == 0 && i + 1 < argc)
            avalanches = atoi(argv[++i]);
        else if (strcmp(argv[i], "--seed") == 0 && i + 1 < argc)
            seed = strtoull(argv[++i], NULL, 10);
        else {
            fprintf(stderr,
                    "usage: siloflow-clog-cost-bench [--sides 0,3] [--apertures 3,5] "
                    "[--avalanches N] [--seed S]\n");
            return 2;
        }
    }
    if (avalanches < 1) {
        fprintf(stderr, "siloflow-clog-cost-bench: --avalanches must be at least 1\n");
        return 2;
    }
    printf("local restarts, 2000 grains, 20 d wide silo, seed %llu, %d avalanches each\n\n",
           (unsigned long long)seed, avalanches);
    printf("| sides | D | sleep | avalanches | grains | sim s / avalanche | wait share (sim) | CPU s "
           "/ avalanche | wait share (CPU) | settle CPU s |\n");
    printf("|---|---|---|---|---|---|---|---|---|---|\n");
    for (int a = 0; a < nap; a++)
        for (int k = 0; k < nsides; k++)
            for (int sl = 0; sl < 2; sl++) { /* off then on, side by side */
                fprintf(stderr, "sides %g, D %g, sleep %s\n", sides[k], apertures[a],
                        sl ? "on" : "off");
                cost c;
                if (run_cost((int)sides[k], apertures[a], sl == 1, avalanches, seed, &c) != SF_OK)
                    return 1;
                const double n = c.avalanches > 0 ? c.avalanches : NAN;
                const double sim = c.flow_sim + c.wait_sim, cpu = c.flow_cpu + c.wait_cpu;
                printf("| %g | %g | %s | %d | %d | %.2f | %.0f %% | %.3f | %.0f %% | %.2f |\n",
                       sides[k], apertures[a], sl ? "on" : "off", c.avalanches, c.grains,
                       sim / n, 100.0 * c.wait_sim / sim, cpu / n, 100.0 * c.wait_cpu / cpu,
                       c.settle_cpu);
                fflush(stdout);
            }
    return 0;
}
