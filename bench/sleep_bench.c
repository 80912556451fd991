/*
 * siloflow-sleep-bench: what sleeping (engine.sleep) costs and changes on the standard silo scene.
 *
 * 1. Flow: for every shape and seed, the benchmark's protocol (settle, open at D = 10 d,
 *    discharge until 90 % of the grains left or none left for 20 s) with sleeping off and on,
 *    interleaved; the flow rate with its standard error (the measurement layer's estimator) and
 *    the CPU time per step of each phase.
 * 2. Rest against flow: the CPU time of one simulated second of a clogged silo (D = 3 d, once
 *    nothing has left for 5 s) and of a flowing one (D = 10 d, from 1 s after opening), with
 *    sleeping off and on.
 *
 * Speed is compared within one run (the machine is shared): the ratios are what counts.
 * Results go to standard output; progress to standard error.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "bench_clock.h"
#include "siloflow/flow_rate.h"
#include "siloflow/silo.h"

enum { MAX_LIST = 32 };

typedef struct flow_result {
    int status;
    double q, q_se; /* grains/s */
    int exits;
    double settle_ms, discharge_ms; /* CPU per step */
    double open_time;
    const char *end;
    int sleeping_at_open;
} flow_result;

static double sleep_speed; /* 0: the engine's default */

static sf_silo_def scene(int sides, double aperture, uint64_t seed, bool sleep)
{
    sf_silo_def def = sf_default_silo_def();
    if (sleep_speed > 0.0)
        def.world.sleep_speed = sleep_speed;
    def.sides = sides;
    def.aperture = aperture;
    def.seed = seed;
    def.stop_fraction = 0.9;
    def.clog_timeout = 20.0;
    def.world.sleep = sleep;
    return def;
}

static int run_flow(int sides, uint64_t seed, bool sleep, flow_result *r)
{
    memset(r, 0, sizeof *r);
    sf_silo_def def = scene(sides, 10.0, seed, sleep);
    sf_silo *s = NULL;
    char msg[256];
    int rc = sf_silo_create(&def, &s, msg, sizeof msg);
    if (rc != SF_OK) {
        fprintf(stderr, "siloflow-sleep-bench: creating the silo: %s\n", msg);
        return rc;
    }
    long steps[2] = {0, 0};
    double cpu[2] = {0, 0};
    while (sf_silo_phase(s) != SF_PHASE_DONE) {
        const int ph = sf_silo_phase(s) == SF_PHASE_SETTLE ? 0 : 1;
        const int asleep = sf_world_sleeping_count(sf_silo_world(s));
        const double c0 = bench_clock_s(CLOCK_PROCESS_CPUTIME_ID);
        rc = sf_silo_step(s);
        cpu[ph] += bench_clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
        steps[ph]++;
        if (rc != SF_OK) {
            fprintf(stderr, "siloflow-sleep-bench: %s\n", sf_silo_error(s));
            sf_silo_destroy(s);
            return rc;
        }
        if (ph == 0 && sf_silo_phase(s) != SF_PHASE_SETTLE)
            r->sleeping_at_open = asleep; /* before the step that opened (and woke the pile) */
    }
    sf_flow_rate fr;
    sf_flow_def fd = sf_default_flow_def();
    rc = sf_flow_rate_of_silo(s, &fd, &fr, msg, sizeof msg);
    r->q = rc == SF_OK ? fr.particle_rate : NAN;
    r->q_se = rc == SF_OK ? fr.particle_rate_se : NAN;
    r->exits = sf_silo_exit_count(s);
    r->settle_ms = 1e3 * cpu[0] / (double)(steps[0] ? steps[0] : 1);
    r->discharge_ms = 1e3 * cpu[1] / (double)(steps[1] ? steps[1] : 1);
    r->open_time = sf_silo_open_time(s);
    r->end = sf_end_reason_name(sf_silo_end_reason(s));
    sf_silo_destroy(s);
    return SF_OK;
}

/*
 * CPU seconds for one simulated second: of a clogged silo (aperture small, measured once no
 * grain has left for 5 s) or of a flowing one (from 1 s after opening). *state says what was
 * measured ("clogged", "flowing", or why not).
 */
static int run_second(int sides, double aperture, bool clogged, uint64_t seed, bool sleep,
                      double *cpu_s, int *sleeping, const char **state)
{
    sf_silo_def def = scene(sides, aperture, seed, sleep);
    def.clog_timeout = 1e6; /* the wait is ours to measure */
    def.max_time = 600.0;
    sf_silo *s = NULL;
    char msg[256];
    int rc = sf_silo_create(&def, &s, msg, sizeof msg);
    if (rc != SF_OK) {
        fprintf(stderr, "siloflow-sleep-bench: creating the silo: %s\n", msg);
        return rc;
    }
    *state = "not reached";
    *cpu_s = NAN;
    const double dt = sf_silo_def_dt(sf_silo_get_def(s));
    const long second = lround(1.0 / dt);
    double last_exit = 0.0;
    int exits = 0;
    while (sf_silo_phase(s) != SF_PHASE_DONE) {
        if ((rc = sf_silo_step(s)) != SF_OK)
            break;
        if (sf_silo_phase(s) != SF_PHASE_DISCHARGE)
            continue;
        const double since_open = sf_silo_time(s) - sf_silo_open_time(s);
        if (sf_silo_exit_count(s) != exits) {
            exits = sf_silo_exit_count(s);
            last_exit = sf_silo_time(s);
        }
        const bool ready = clogged ? sf_silo_time(s) - fmax(last_exit, sf_silo_open_time(s)) >= 5.0
                                   : since_open >= 1.0;
        if (!ready)
            continue;
        const int before = sf_silo_exit_count(s);
        const double c0 = bench_clock_s(CLOCK_PROCESS_CPUTIME_ID);
        for (long k = 0; k < second && rc == SF_OK; ++k)
            rc = sf_silo_step(s);
        *cpu_s = bench_clock_s(CLOCK_PROCESS_CPUTIME_ID) - c0;
        *sleeping = sf_world_sleeping_count(sf_silo_world(s));
        const int moved = sf_silo_exit_count(s) - before;
        *state = clogged ? (moved == 0 ? "clogged" : "unclogged") : (moved > 0 ? "flowing" : "stopped");
        break;
    }
    if (rc != SF_OK)
        fprintf(stderr, "siloflow-sleep-bench: %s\n", sf_silo_error(s));
    sf_silo_destroy(s);
    return rc;
}

static int parse_list(char *arg, long lo, long hi, long *out, const char *what)
{
    int n = 0;
    for (char *tok = strtok(arg, ","); tok; tok = strtok(NULL, ",")) {
        char *end = NULL;
        errno = 0;
        const long v = strtol(tok, &end, 10);
        if (errno || end == tok || *end || v < lo || v > hi || n == MAX_LIST) {
            fprintf(stderr, "siloflow-sleep-bench: %s \"%s\"; allowed: up to %d integers %ld..%ld\n",
                    what, tok, MAX_LIST, lo, hi);
            return -1;
        }
        out[n++] = v;
    }
    return n;
}

int main(int argc, char **argv)
{
    long seeds[MAX_LIST] = {1, 2, 3}, sides[MAX_LIST] = {0, 3};
    int nseeds = 3, nsides = 2;
    bool flow = true, rest = true;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--seeds") == 0 && i + 1 < argc) {
            if ((nseeds = parse_list(argv[++i], 0, 1000000, seeds, "--seeds")) < 0)
                return 2;
        } else if (strcmp(argv[i], "--sides") == 0 && i + 1 < argc) {
            if ((nsides = parse_list(argv[++i], 0, 64, sides, "--sides")) < 0)
                return 2;
            for (int k = 0; k < nsides; ++k)
                if (sides[k] == 1 || sides[k] == 2) {
                    fprintf(stderr, "siloflow-sleep-bench: --sides %ld; allowed 0 (disk) or 3..64\n",
                            sides[k]);
                    return 2;
                }
        } else if (strcmp(argv[i], "--sleep-speed") == 0 && i + 1 < argc) {
            char *end = NULL;
            sleep_speed = strtod(argv[++i], &end);
            if (end == argv[i] || *end || !(sleep_speed > 0.0) || !isfinite(sleep_speed)) {
                fprintf(stderr, "siloflow-sleep-bench: --sleep-speed \"%s\"; allowed: a speed "
                                "> 0 in m/s\n",
                        argv[i]);
                return 2;
            }
        } else if (strcmp(argv[i], "--flow-only") == 0) {
            rest = false;
        } else if (strcmp(argv[i], "--rest-only") == 0) {
            flow = false;
        } else {
            fprintf(stderr,
                    "usage: siloflow-sleep-bench [--seeds LIST] [--sides LIST] [--sleep-speed V] "
                    "[--flow-only | --rest-only]\n  --seeds: placement seeds (default 1,2,3); "
                    "--sides: 0 = disk, 3..64 (default 0,3); --sleep-speed: engine.sleep_speed "
                    "in m/s (default the engine's)\n");
            return 2;
        }
    }
    int failed = 0;
    if (flow) {
        printf("Flow at D = 10 d, sleeping off and on (CPU ms per step; Q in grains/s, +- its "
               "standard error)\n");
        printf("sides  seed  sleep  settle_ms  dischrg_ms  open_s  asleep_at_open        Q     "
               "Q_se  exits  end\n");
        for (int k = 0; k < nsides; ++k)
            for (int j = 0; j < nseeds; ++j)
                for (int sl = 0; sl < 2; ++sl) {
                    fprintf(stderr, "flow: sides %ld seed %ld sleep %d\n", sides[k], seeds[j], sl);
                    flow_result r;
                    if (run_flow((int)sides[k], (uint64_t)seeds[j], sl, &r) != SF_OK) {
                        failed = 1;
                        continue;
                    }
                    printf("%5ld  %4ld  %5s  %9.3f  %10.3f  %6.2f  %14d  %7.2f  %7.2f  %5d  %s\n",
                           sides[k], seeds[j], sl ? "on" : "off", r.settle_ms, r.discharge_ms,
                           r.open_time, r.sleeping_at_open, r.q, r.q_se, r.exits, r.end);
                    fflush(stdout);
                }
    }
    if (rest) {
        printf("\nCPU seconds for one simulated second (seed %ld): clogged (D = 3 d, after 5 s "
               "without an exit) and flowing (D = 10 d, 1 s after opening)\n",
               seeds[0]);
        printf("sides  silo     sleep  cpu_s   asleep  state\n");
        for (int k = 0; k < nsides; ++k)
            for (int c = 1; c >= 0; --c)
                for (int sl = 0; sl < 2; ++sl) {
                    fprintf(stderr, "second: sides %ld %s sleep %d\n", sides[k],
                            c ? "clogged" : "flowing", sl);
                    double cpu = NAN;
                    int asleep = 0;
                    const char *state = "";
                    if (run_second((int)sides[k], c ? 3.0 : 10.0, c, (uint64_t)seeds[0], sl, &cpu,
                                   &asleep, &state) != SF_OK) {
                        failed = 1;
                        continue;
                    }
                    printf("%5ld  %-7s  %5s  %6.3f  %6d  %s\n", sides[k], c ? "clogged" : "flowing",
                           sl ? "on" : "off", cpu, asleep, state);
                    fflush(stdout);
                }
    }
    return failed;
}
