/*
 * siloflow-bench --scaling: the native engine's cost per grain and step against the number of
 * grains.
 *
 * Each size N is a packed pile of the standard scene's disks (d = 1 m, density 0.01, friction
 * 0.5, restitution 0.01, dt = 0.025 sqrt(d/g), the engine's defaults) in a flat-bottomed box
 * 20 sqrt(N / 2000) d wide: N grains on a triangular lattice of pitch 1.01 d from the floor up,
 * so that the box is wider and the pile taller in proportion (N = 2000: 19 grains to a row,
 * 106 rows). The pile is stepped WARM steps to let it take its load, then STEPS more are timed
 * (the process's CPU time, all threads together, and wall clock per step). Every grain has the
 * same neighbourhood whatever N, so a flat cost per grain is what a linear engine gives;
 * ns_per_grain_step is from the CPU time, which waiting for a core on a shared machine does not
 * inflate. The state hash after the last step is reported so
 * runs can be compared bit for bit (with --threads, across thread counts).
 *
 * Sizes run in increasing order in one process; rss_mb is the process's peak resident memory
 * after each size, so it is that of the largest world so far.
 */
#define _POSIX_C_SOURCE 200809L
#include "scaling.h"

#include "bench_clock.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <cjson/cJSON.h>

#include "siloflow/engine.h"
#include "siloflow/io.h"

enum { MAX_SIZES = 16, WARM = 100, STEPS = 200 };

static int add_wall(sf_world *w, double x, double y, double hx, double hy)
{
    sf_body_def b = sf_default_body_def();
    b.type = SF_SHAPE_BOX;
    b.is_static = true;
    b.position = (sf_vec2){x, y};
    b.half_extents = (sf_vec2){hx, hy};
    b.friction = 0.5;
    b.restitution = 0.01;
    return sf_world_add_body(w, &b, NULL);
}

typedef struct size_result {
    int grains, threads;
    double width_d, ms_per_step, cpu_ms_per_step, ns_per_grain_step, rss_mb;
    int contacts, steps;
    uint64_t state_hash;
    /* per timed step: wall ms of each part, threads' ms waiting at barriers in it, barriers */
    double phase_ms[SF_PROFILE_PHASES], wait_ms[SF_PROFILE_PHASES], barriers;
} size_result;

static int run_size(int n, int threads, int steps, size_result *r, char *msg, size_t len)
{
    memset(r, 0, sizeof *r);
    r->steps = steps;
    r->grains = n;
    r->threads = threads;
    sf_world_def def = sf_default_world_def();
    def.threads = threads;
    sf_world *w = NULL;
    int rc = sf_world_create(SF_ENGINE_NATIVE, &def, &w, msg, len);
    if (rc != SF_OK)
        return rc;
    const double d = 1.0, pitch = 1.01 * d, rise = pitch * sqrt(3.0) / 2.0;
    const double width = 20.0 * sqrt(n / 2000.0) * d;
    const int fit = (int)floor((width - 0.5 * pitch) / pitch);
    const int per_row = fit > 1 ? fit : 1;
    const int rows = (n + per_row - 1) / per_row;
    const double height = (rows + 2) * rise;
    r->width_d = width / d;
    rc = add_wall(w, 0.0, -0.5 * d, 0.5 * width + d, 0.5 * d);
    if (rc == SF_OK)
        rc = add_wall(w, -0.5 * width - 0.5 * d, 0.5 * height, 0.5 * d, 0.5 * height + d);
    if (rc == SF_OK)
        rc = add_wall(w, 0.5 * width + 0.5 * d, 0.5 * height, 0.5 * d, 0.5 * height + d);
    for (int i = 0; i < n && rc == SF_OK; ++i) {
        sf_body_def b = sf_default_body_def();
        b.radius = 0.5 * d;
        b.density = 0.01;
        b.friction = 0.5;
        b.restitution = 0.01;
        /* Rows of a triangular lattice, every other one shifted by half a pitch. */
        const int row = i / per_row, col = i % per_row;
        b.position = (sf_vec2){-0.5 * width + 0.5 * pitch + col * pitch + 0.5 * pitch * (row % 2),
                               0.5 * pitch + row * rise};
        rc = sf_world_add_body(w, &b, NULL);
    }
    if (rc != SF_OK) {
        snprintf(msg, len, "building the pile of %d grains: %s", n, sf_world_error(w));
        sf_world_destroy(w);
        return rc;
    }
    const double dt = 0.025 * sqrt(d / 9.81);
    for (int s = 0; s < WARM && rc == SF_OK; ++s)
        rc = sf_world_step(w, dt);
    const double c0 = bench_clock_s(CLOCK_PROCESS_CPUTIME_ID), t0 = bench_clock_s(CLOCK_MONOTONIC);
    for (int s = 0; s < steps && rc == SF_OK; ++s) {
        rc = sf_world_step(w, dt);
        const sf_step_profile p = sf_world_profile(w);
        for (int k = 0; k < SF_PROFILE_PHASES; ++k) {
            r->phase_ms[k] += 1e3 * p.phase[k] / steps;
            r->wait_ms[k] += 1e3 * p.wait[k] / steps;
        }
        r->barriers += (double)p.barriers / steps;
    }
    const double c1 = bench_clock_s(CLOCK_PROCESS_CPUTIME_ID), t1 = bench_clock_s(CLOCK_MONOTONIC);
    if (rc != SF_OK) {
        snprintf(msg, len, "stepping the pile of %d grains: %s", n, sf_world_error(w));
        sf_world_destroy(w);
        return rc;
    }
    r->ms_per_step = 1e3 * (t1 - t0) / steps;
    r->cpu_ms_per_step = 1e3 * (c1 - c0) / steps;
    r->ns_per_grain_step = 1e6 * r->cpu_ms_per_step / n;
    r->contacts = sf_world_contact_count(w);
    r->state_hash = sf_world_state_hash(w);
    sf_world_destroy(w);
    r->rss_mb = bench_peak_rss_mb();
    return SF_OK;
}

static int cmp_int(const void *a, const void *b)
{
    const int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

static int parse_sizes(const char *arg, int *sizes)
{
    char buf[512];
    if (strlen(arg) >= sizeof buf)
        return -1;
    strcpy(buf, arg);
    int n = 0;
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        char *end = NULL;
        errno = 0;
        const long v = strtol(tok, &end, 10);
        if (errno || end == tok || *end || v < 1 || v > 10000000 || n == MAX_SIZES)
            return -1;
        sizes[n++] = (int)v;
    }
    return n;
}

static int bad(const char *fmt, const char *what)
{
    fprintf(stderr, "siloflow-bench --scaling: ");
    fprintf(stderr, fmt, what);
    fprintf(stderr, "\n");
    return 2;
}

int sf_bench_scaling_main(int argc, char **argv)
{
    int sizes[MAX_SIZES], nsizes = 0, threads = 1, steps = STEPS, phases = 0;
    const char *json = NULL;
    for (int i = 1; i < argc; ++i) {
        if (strcmp(argv[i], "--scaling") == 0 && i + 1 < argc) {
            nsizes = parse_sizes(argv[++i], sizes);
            if (nsizes <= 0)
                return bad("--scaling \"%s\": allowed a comma-separated list of up to 16 grain "
                           "counts, 1..10000000",
                           argv[i]);
        } else if (strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
            char *end = NULL;
            errno = 0;
            const long t = strtol(argv[++i], &end, 10);
            if (errno || end == argv[i] || *end || t < 1 || t > SF_MAX_THREADS)
                return bad("--threads \"%s\": allowed an integer from 1 to 64", argv[i]);
            threads = (int)t;
        } else if (strcmp(argv[i], "--steps") == 0 && i + 1 < argc) {
            char *end = NULL;
            errno = 0;
            const long t = strtol(argv[++i], &end, 10);
            if (errno || end == argv[i] || *end || t < 1 || t > 100000)
                return bad("--steps \"%s\": allowed an integer from 1 to 100000", argv[i]);
            steps = (int)t;
        } else if (strcmp(argv[i], "--phases") == 0) {
            phases = 1;
        } else if (strcmp(argv[i], "--json") == 0 && i + 1 < argc) {
            json = argv[++i];
        } else {
            return bad("\"%s\": allowed --scaling LIST [--threads N] [--steps N] [--phases] [--json FILE]", argv[i]);
        }
    }
    if (nsizes == 0)
        return bad("%s", "--scaling needs a list of grain counts");
    qsort(sizes, (size_t)nsizes, sizeof sizes[0], cmp_int);
    printf("native engine, packed disk pile, %d warm-up steps then %d timed\n", WARM, steps);
    printf("  grains  threads  width_d  contacts  ms_per_step  cpu_ms_per_step  ns_per_grain_step  "
           "rss_mb  state_hash\n");
    cJSON *arr = cJSON_CreateArray();
    int failed = 0;
    for (int k = 0; k < nsizes; ++k) {
        fprintf(stderr, "scaling: %d grains\n", sizes[k]);
        size_result r;
        char msg[300] = "";
        if (run_size(sizes[k], threads, steps, &r, msg, sizeof msg) != SF_OK) {
            fprintf(stderr, "siloflow-bench --scaling: %s\n", msg);
            failed = 1;
            continue;
        }
        char hash[24];
        snprintf(hash, sizeof hash, "%016llx", (unsigned long long)r.state_hash);
        printf("%8d  %7d  %7.1f  %8d  %11.3f  %15.3f  %17.1f  %6.1f  %s\n", r.grains, r.threads,
               r.width_d, r.contacts, r.ms_per_step, r.cpu_ms_per_step, r.ns_per_grain_step,
               r.rss_mb, hash);
        if (phases) {
            printf("    part of the step   wall ms/step   barrier wait ms/step (all threads)\n");
            for (int p = 0; p < SF_PROFILE_PHASES; ++p)
                printf("    %-16s %14.3f %14.3f\n", sf_profile_phase_name(p), r.phase_ms[p],
                       r.wait_ms[p]);
            printf("    barriers per step: %.1f\n", r.barriers);
        }
        fflush(stdout);
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "grains", r.grains);
        cJSON_AddNumberToObject(o, "threads", r.threads);
        cJSON_AddNumberToObject(o, "width_d", r.width_d);
        cJSON_AddNumberToObject(o, "warmup_steps", WARM);
        cJSON_AddNumberToObject(o, "timed_steps", r.steps);
        cJSON_AddNumberToObject(o, "contacts", r.contacts);
        cJSON_AddNumberToObject(o, "ms_per_step", r.ms_per_step);
        cJSON_AddNumberToObject(o, "cpu_ms_per_step", r.cpu_ms_per_step);
        cJSON_AddNumberToObject(o, "ns_per_grain_step", r.ns_per_grain_step);
        cJSON_AddNumberToObject(o, "rss_mb", r.rss_mb);
        cJSON_AddStringToObject(o, "state_hash", hash);
        cJSON *ph = cJSON_AddObjectToObject(o, "phases");
        for (int p = 0; p < SF_PROFILE_PHASES; ++p) {
            cJSON *q = cJSON_AddObjectToObject(ph, sf_profile_phase_name(p));
            cJSON_AddNumberToObject(q, "ms_per_step", r.phase_ms[p]);
            cJSON_AddNumberToObject(q, "barrier_wait_ms_per_step", r.wait_ms[p]);
        }
        cJSON_AddNumberToObject(o, "barriers_per_step", r.barriers);
        cJSON_AddItemToArray(arr, o);
    }
    if (json) {
        char *text = cJSON_Print(arr);
        char msg[300] = "";
        if (!text || sf_atomic_write(json, text, strlen(text), msg, sizeof msg) != SF_OK) {
            fprintf(stderr, "siloflow-bench --scaling: writing %s: %s\n", json,
                    text ? msg : "out of memory");
            failed = 1;
        }
        free(text);
    }
    cJSON_Delete(arr);
    return failed;
}
