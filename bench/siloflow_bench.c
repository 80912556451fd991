/*
 * siloflow-bench: the standard silo scene on each engine, shape and aperture, timed.
 *
 * Every combination runs in a forked child so that its peak memory is its own and a crash
 * costs one row, not the run; the child sends a fixed-size result back through a pipe.
 * Wall-clock time is taken around sf_silo_step only, so observing the pile between steps does
 * not count against an engine. See docs/benchmark.md for the protocol and every output field.
 */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "siloflow/engine.h"
#include "siloflow/flow_rate.h"
#include "siloflow/silo.h"

#include "bench_clock.h"
#include "scaling.h"

#ifndef SILOFLOW_VERSION
#define SILOFLOW_VERSION "unknown"
#endif
#ifndef SILOFLOW_BOX2D_VERSION
#define SILOFLOW_BOX2D_VERSION "none"
#endif

#define MAX_LIST 16
#define EXIT_USAGE 2

/* The protocol of the benchmark (issue text of the standard scene): stop when 90 % of the grains
 * have left, clogged when none has left for 20 s. */
#define BENCH_STOP_FRACTION 0.9
#define BENCH_CLOG_TIMEOUT 20.0
/* The flow rate is measured between these fractions of the grains discharged. */
#define FIT_FROM 0.10
#define FIT_TO 0.70

typedef struct options {
    sf_engine_kind engines[MAX_LIST];
    int engine_count;
    int shapes[MAX_LIST]; /* sides: 0 = disk */
    int shape_count;
    double apertures[MAX_LIST];
    int aperture_count;
    uint64_t seed;
    int grains;
    int repeats;
    const char *json_path;
    double reuse_distance; /* engine.reuse_distance for native worlds; < 0: the default */
} options;

/* What one child reports; plain data so it can cross the pipe as bytes. */
typedef struct run_result {
    int status; /* SF_OK or the failing status */
    char error[400]; /* room for a 256-byte message and its context */
    double dt;
    long settle_steps, discharge_steps;
    double settle_wall_s, discharge_wall_s;
    double settle_cpu_s, discharge_cpu_s; /* process CPU time, immune to waiting for a core */
    double settle_collide_s, settle_solve_s, settle_total_s; /* engine profile sums */
    double discharge_collide_s, discharge_solve_s, discharge_total_s;
    double settle_computed, settle_reused, discharge_computed, discharge_reused; /* manifolds */
    double open_time_s, end_time_s;
    double overlap_gg, overlap_gw; /* m, >= 0 */
    int contacts_settled;
    double grains_per_second;
    int fit_first, fit_last; /* exit ranks used by the fit (1-based), 0 if none */
    int grains_exited, escaped;
    int end_reason;
    bool settle_forced;
    int target_exits;
    double base_rss_mb, peak_rss_mb;
    sf_silo_def def; /* as run (pointers none) */
} run_result;

static const char *shape_name(int sides, char *buf, size_t len)
{
    switch (sides) {
    case 0: return "disk";
    case 3: return "triangle";
    case 4: return "square";
    case 5: return "pentagon";
    case 6: return "hexagon";
    case 7: return "heptagon";
    case 8: return "octagon";
    default: snprintf(buf, len, "%d-gon", sides); return buf;
    }
}

static int shape_parse(const char *s, int *sides)
{
    static const char *const names[] = {"disk", NULL, NULL, "triangle", "square",
                                        "pentagon", "hexagon", "heptagon", "octagon"};
    for (int i = 0; i < (int)(sizeof names / sizeof names[0]); ++i)
        if (names[i] && strcmp(s, names[i]) == 0) {
            *sides = i;
            return 0;
        }
    /* "N-gon" or a plain side count */
    char *end = NULL;
    errno = 0;
    const long n = strtol(s, &end, 10);
    if (errno == 0 && end != s && (*end == '\0' || strcmp(end, "-gon") == 0) && n >= 3 && n <= 64) {
        *sides = (int)n;
        return 0;
    }
    return -1;
}

static void usage(FILE *f)
{
    fprintf(f,
            "usage: siloflow-bench [options]\n"
            "Runs the standard silo scene (2000 grains, 20 d x 200 d) for every engine, shape and\n"
            "aperture: settle, open, discharge until 90 %% of the grains left or none left for 20 s.\n"
            "\n"
            "  --engines LIST    comma-separated: native, box2d (default: native,box2d)\n"
            "  --shapes LIST     disk, triangle, square, pentagon, hexagon, heptagon, octagon or\n"
            "                    N-gon, N = 3..64 (default: disk,triangle,hexagon)\n"
            "  --apertures LIST  outlet widths in grain diameters d, > 0 (default: 6,10)\n"
            "  --seed N          placement seed, unsigned integer (default: 1)\n"
            "  --grains N        grains in the silo, 1..1000000 (default: 2000)\n"
            "  --repeats R       runs per combination, the median time is kept, 1..100 (default: 1)\n"
            "  --reuse-distance X  engine.reuse_distance of the native worlds, m (default: the\n"
            "                    engine's)\n"
            "  --json FILE       write the results as a JSON array (atomically)\n"
            "  --scaling LIST    instead: cost per grain and step of packed piles of these grain\n"
            "                    counts (docs/benchmark.md); with --json FILE, --threads N,\n"
            "                    --steps N (timed steps, default 200) and --phases (time per part)\n"
            "  --help            this text\n"
            "\n"
            "Exit status: 0 all runs succeeded, 1 some run failed, 2 bad arguments.\n");
}

static int bad_arg(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("siloflow-bench: ", stderr);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fputs("\n(see siloflow-bench --help)\n", stderr);
    return EXIT_USAGE;
}

/* Splits a comma-separated list in place; returns the item count or -1 if more than MAX_LIST
 * or an item is empty. */
static int split_list(char *s, char **items)
{
    int n = 0;
    for (char *p = s;;) {
        char *comma = strchr(p, ',');
        if (comma)
            *comma = '\0';
        if (*p == '\0' || n == MAX_LIST)
            return -1;
        items[n++] = p;
        if (!comma)
            return n;
        p = comma + 1;
    }
}

static bool parse_long(const char *s, long lo, long hi, long *out)
{
    char *end = NULL;
    errno = 0;
    const long v = strtol(s, &end, 10);
    if (errno != 0 || end == s || *end != '\0' || v < lo || v > hi)
        return false;
    *out = v;
    return true;
}

static int parse_args(int argc, char **argv, options *o, bool *help)
{
    memset(o, 0, sizeof *o);
    o->engines[o->engine_count++] = SF_ENGINE_NATIVE;
    if (sf_engine_available(SF_ENGINE_BOX2D))
        o->engines[o->engine_count++] = SF_ENGINE_BOX2D;
    o->shapes[0] = 0, o->shapes[1] = 3, o->shapes[2] = 6;
    o->shape_count = 3;
    o->apertures[0] = 6.0, o->apertures[1] = 10.0;
    o->aperture_count = 2;
    o->seed = 1;
    o->reuse_distance = -1.0;
    o->grains = 2000;
    o->repeats = 1;
    *help = false;

    for (int i = 1; i < argc; ++i) {
        const char *a = argv[i];
        if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
            *help = true;
            return 0;
        }
        if (strncmp(a, "--", 2) != 0)
            return bad_arg("unexpected argument '%s'", a);
        if (i + 1 >= argc)
            return bad_arg("option %s needs a value", a);
        char *val = argv[++i];
        char *items[MAX_LIST];
        if (strcmp(a, "--engines") == 0) {
            const int n = split_list(val, items);
            if (n < 0)
                return bad_arg("--engines: expected 1..%d comma-separated names", MAX_LIST);
            for (int k = 0; k < n; ++k) {
                if (sf_engine_parse(items[k], &o->engines[k]) != SF_OK)
                    return bad_arg("--engines: unknown engine '%s'; allowed native, box2d", items[k]);
                if (!sf_engine_available(o->engines[k]))
                    return bad_arg("--engines: engine '%s' was not built into this program",
                                   items[k]);
            }
            o->engine_count = n;
        } else if (strcmp(a, "--shapes") == 0) {
            const int n = split_list(val, items);
            if (n < 0)
                return bad_arg("--shapes: expected 1..%d comma-separated names", MAX_LIST);
            for (int k = 0; k < n; ++k)
                if (shape_parse(items[k], &o->shapes[k]) != 0)
                    return bad_arg("--shapes: unknown shape '%s'; allowed disk, triangle, square, "
                                   "pentagon, hexagon, heptagon, octagon, N-gon (N = 3..64)",
                                   items[k]);
            o->shape_count = n;
        } else if (strcmp(a, "--apertures") == 0) {
            const int n = split_list(val, items);
            if (n < 0)
                return bad_arg("--apertures: expected 1..%d comma-separated widths", MAX_LIST);
            for (int k = 0; k < n; ++k) {
                char *end = NULL;
                errno = 0;
                const double v = strtod(items[k], &end);
                if (errno != 0 || end == items[k] || *end != '\0' || !isfinite(v) || !(v > 0.0))
                    return bad_arg("--apertures: '%s' is not a width > 0 (in units of d)",
                                   items[k]);
                o->apertures[k] = v;
            }
            o->aperture_count = n;
        } else if (strcmp(a, "--seed") == 0) {
            char *end = NULL;
            errno = 0;
            const unsigned long long v = strtoull(val, &end, 10);
            if (errno != 0 || end == val || *end != '\0' || val[0] == '-')
                return bad_arg("--seed: '%s' is not an unsigned integer", val);
            o->seed = (uint64_t)v;
        } else if (strcmp(a, "--reuse-distance") == 0) {
            char *end = NULL;
            errno = 0;
            const double v = strtod(val, &end);
            if (errno != 0 || end == val || *end != '\0' || !isfinite(v) || v < 0.0)
                return bad_arg("--reuse-distance: '%s' is not a distance >= 0 (m)", val);
            o->reuse_distance = v;
        } else if (strcmp(a, "--grains") == 0) {
            long v;
            if (!parse_long(val, 1, 1000000, &v))
                return bad_arg("--grains: '%s'; allowed an integer 1..1000000", val);
            o->grains = (int)v;
        } else if (strcmp(a, "--repeats") == 0) {
            long v;
            if (!parse_long(val, 1, 100, &v))
                return bad_arg("--repeats: '%s'; allowed an integer 1..100", val);
            o->repeats = (int)v;
        } else if (strcmp(a, "--json") == 0) {
            if (val[0] == '\0')
                return bad_arg("--json: empty file name");
            o->json_path = val;
        } else {
            return bad_arg("unknown option '%s'", a);
        }
    }
    return 0;
}

static double now_s(void) { return bench_clock_s(CLOCK_MONOTONIC); }
static double cpu_now_s(void) { return bench_clock_s(CLOCK_PROCESS_CPUTIME_ID); }
static double rss_mb(void) { return bench_peak_rss_mb(); }

static sf_silo_def bench_def(const options *o, sf_engine_kind engine, int sides, double aperture)
{
    sf_silo_def def = sf_default_silo_def();
    def.engine = engine;
    def.sides = sides;
    def.aperture = aperture;
    def.seed = o->seed;
    def.grain_count = o->grains;
    def.stop_fraction = BENCH_STOP_FRACTION;
    def.clog_timeout = BENCH_CLOG_TIMEOUT;
    if (o->reuse_distance >= 0.0)
        def.world.reuse_distance = o->reuse_distance;
    return def;
}

/* Deepest grain-grain and grain-wall overlap among the current contacts, m. Walls are the
 * static bodies. */
static void measure_overlap(const sf_world *w, const sf_body_id *walls, int wall_count,
                            double *gg, double *gw, int *contacts)
{
    *gg = 0.0, *gw = 0.0;
    const int n = sf_world_contact_count(w);
    *contacts = n;
    for (int i = 0; i < n; ++i) {
        sf_contact_view c;
        if (sf_world_get_contact(w, i, &c) != SF_OK)
            continue;
        bool wall = false;
        for (int k = 0; k < wall_count; ++k)
            if (c.body_a == walls[k] || c.body_b == walls[k])
                wall = true;
        double *m = wall ? gw : gg;
        for (int k = 0; k < c.point_count; ++k)
            if (-c.separation[k] > *m)
                *m = -c.separation[k];
    }
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The particle rate over the window [FIT_FROM, FIT_TO] of the grains, measured as every run
 * measures it (flow_rate.h); a run that ended inside the window gives the rate of the exits it
 * had there. The ranks bounding the window measured go to first and last (0 if none). */
static double flow_rate(const sf_silo *silo, int *first, int *last)
{
    sf_flow_def def = sf_default_flow_def();
    def.window_start = FIT_FROM;
    def.window_end = FIT_TO;
    sf_flow_rate fr;
    *first = *last = 0;
    if (sf_flow_rate_of_silo(silo, &def, &fr, NULL, 0) != SF_OK || fr.status == SF_FLOW_NOT_MEASURED)
        return NAN;
    *first = fr.rank_start, *last = fr.rank_end;
    return fr.particle_rate;
}

static void fail_result(run_result *r, int status, const char *what, const char *detail)
{
    r->status = status;
    snprintf(r->error, sizeof r->error, "%s: %s (%s)", what, detail ? detail : "",
             sf_status_str(status));
}

/* The body of a child: one full settle and discharge. */
static void run_scene(const options *o, sf_engine_kind engine, int sides, double aperture,
                      run_result *r)
{
    memset(r, 0, sizeof *r);
    r->base_rss_mb = rss_mb();
    r->grains_per_second = NAN;
    r->def = bench_def(o, engine, sides, aperture);
    char msg[256] = "";
    sf_silo *silo = NULL;
    int rc = sf_silo_create(&r->def, &silo, msg, sizeof msg);
    if (rc != SF_OK) {
        fail_result(r, rc, "creating the silo", msg);
        return;
    }
    r->def = *sf_silo_get_def(silo);
    r->dt = sf_silo_def_dt(&r->def);
    const sf_world *w = sf_silo_world(silo);
    const double d = r->def.d;

    sf_body_id walls[64];
    int wall_count = 0;
    for (int i = 0, n = sf_world_body_count(w); i < n && wall_count < 64; ++i) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) == SF_OK && b.is_static)
            walls[wall_count++] = b.id;
    }

    while (sf_silo_phase(silo) != SF_PHASE_DONE) {
        const sf_phase before = sf_silo_phase(silo);
        const double c0 = cpu_now_s();
        const double t0 = now_s();
        rc = sf_silo_step(silo);
        const double t1 = now_s();
        const double c1 = cpu_now_s();
        if (rc != SF_OK) {
            fail_result(r, rc, "stepping the silo", sf_silo_error(silo));
            break;
        }
        const sf_step_profile p = sf_world_profile(w);
        if (before == SF_PHASE_SETTLE) {
            r->settle_steps++;
            r->settle_wall_s += t1 - t0;
            r->settle_cpu_s += c1 - c0;
            r->settle_collide_s += p.collide, r->settle_solve_s += p.solve;
            r->settle_total_s += p.total;
            r->settle_computed += p.manifolds_computed;
            r->settle_reused += p.manifolds_reused;
            /* The pile as it stands on the last step before the outlet opens; the opening
             * step itself may already have dropped the gate and its contacts. */
            if (sf_silo_phase(silo) == SF_PHASE_SETTLE)
                measure_overlap(w, walls, wall_count, &r->overlap_gg, &r->overlap_gw,
                                &r->contacts_settled);
        } else {
            r->discharge_steps++;
            r->discharge_wall_s += t1 - t0;
            r->discharge_cpu_s += c1 - c0;
            r->discharge_collide_s += p.collide, r->discharge_solve_s += p.solve;
            r->discharge_total_s += p.total;
            r->discharge_computed += p.manifolds_computed;
            r->discharge_reused += p.manifolds_reused;
        }
    }
    r->overlap_gg /= d;
    r->overlap_gw /= d;
    r->open_time_s = sf_silo_open_time(silo);
    r->end_time_s = sf_silo_time(silo);
    r->grains_exited = sf_silo_exit_count(silo);
    r->escaped = sf_silo_escaped_count(silo);
    r->end_reason = (int)sf_silo_end_reason(silo);
    r->settle_forced = sf_silo_settle_forced(silo);
    r->target_exits = sf_silo_target_exits(silo);
    r->grains_per_second = flow_rate(silo, &r->fit_first, &r->fit_last);
    sf_silo_destroy(silo);
    r->peak_rss_mb = rss_mb();
}

static bool write_all(int fd, const void *buf, size_t n)
{
    const char *p = buf;
    while (n > 0) {
        const ssize_t k = write(fd, p, n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return false;
        p += k, n -= (size_t)k;
    }
    return true;
}

static bool read_all(int fd, void *buf, size_t n)
{
    char *p = buf;
    while (n > 0) {
        const ssize_t k = read(fd, p, n);
        if (k < 0 && errno == EINTR)
            continue;
        if (k <= 0)
            return false;
        p += k, n -= (size_t)k;
    }
    return true;
}

/* Runs one scene in a child process; the parent's memory stays out of its peak. */
static void run_in_child(const options *o, sf_engine_kind engine, int sides, double aperture,
                         run_result *r)
{
    memset(r, 0, sizeof *r);
    r->grains_per_second = NAN;
    int fds[2];
    if (pipe(fds) != 0) {
        r->status = SF_ERR_IO;
        snprintf(r->error, sizeof r->error, "pipe: %s", strerror(errno));
        return;
    }
    fflush(NULL);
    const pid_t pid = fork();
    if (pid < 0) {
        r->status = SF_ERR_IO;
        snprintf(r->error, sizeof r->error, "fork: %s", strerror(errno));
        close(fds[0]);
        close(fds[1]);
        return;
    }
    if (pid == 0) {
        close(fds[0]);
        run_result *res = calloc(1, sizeof *res);
        if (!res)
            _exit(3);
        run_scene(o, engine, sides, aperture, res);
        const bool ok = write_all(fds[1], res, sizeof *res);
        close(fds[1]);
        _exit(ok ? 0 : 3);
    }
    close(fds[1]);
    const bool got = read_all(fds[0], r, sizeof *r);
    close(fds[0]);
    int wstatus = 0;
    while (waitpid(pid, &wstatus, 0) < 0 && errno == EINTR)
        ;
    if (!got) {
        memset(r, 0, sizeof *r);
        r->grains_per_second = NAN;
        r->status = SF_ERR_IO;
        if (WIFSIGNALED(wstatus))
            snprintf(r->error, sizeof r->error, "the run was killed by signal %d",
                     WTERMSIG(wstatus));
        else
            snprintf(r->error, sizeof r->error, "the run ended without a result (exit %d)",
                     WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1);
    }
}

/* One combination: its runs and the medians of their times. */
typedef struct combo {
    sf_engine_kind engine;
    int sides;
    double aperture;
    int runs;
    run_result first; /* physical results (deterministic: the same in every run) */
    double settle_ms[100], discharge_ms[100];
    double settle_ms_median, discharge_ms_median;
    double settle_cpu_ms[100], discharge_cpu_ms[100];
    double settle_cpu_ms_median, discharge_cpu_ms_median;
    double peak_rss_mb; /* largest over the runs */
    bool repeat_mismatch; /* a repeat gave different physical results */
} combo;

static double per_step_ms(double wall_s, long steps)
{
    return steps > 0 ? 1e3 * wall_s / (double)steps : NAN;
}

static double median(const double *v, int n)
{
    double s[100];
    int m = 0;
    for (int i = 0; i < n; ++i)
        if (isfinite(v[i]))
            s[m++] = v[i];
    if (m == 0)
        return NAN;
    qsort(s, (size_t)m, sizeof s[0], cmp_double);
    return m % 2 ? s[m / 2] : 0.5 * (s[m / 2 - 1] + s[m / 2]);
}

/* Adds run number k of a combination; a failed run ends the combination. */
static void run_once(const options *o, combo *c, int k)
{
    run_result r;
    run_in_child(o, c->engine, c->sides, c->aperture, &r);
    if (k == 0)
        c->first = r;
    else if (r.status != SF_OK)
        c->first = r; /* the failure is the result */
    else if (r.grains_exited != c->first.grains_exited ||
             r.settle_steps != c->first.settle_steps ||
             r.discharge_steps != c->first.discharge_steps)
        c->repeat_mismatch = true;
    c->runs = k + 1;
    c->settle_ms[k] = r.status == SF_OK ? per_step_ms(r.settle_wall_s, r.settle_steps) : NAN;
    c->discharge_ms[k] =
        r.status == SF_OK ? per_step_ms(r.discharge_wall_s, r.discharge_steps) : NAN;
    c->settle_cpu_ms[k] = r.status == SF_OK ? per_step_ms(r.settle_cpu_s, r.settle_steps) : NAN;
    c->discharge_cpu_ms[k] =
        r.status == SF_OK ? per_step_ms(r.discharge_cpu_s, r.discharge_steps) : NAN;
    if (r.peak_rss_mb > c->peak_rss_mb)
        c->peak_rss_mb = r.peak_rss_mb;
    c->settle_ms_median = median(c->settle_ms, c->runs);
    c->discharge_ms_median = median(c->discharge_ms, c->runs);
    c->settle_cpu_ms_median = median(c->settle_cpu_ms, c->runs);
    c->discharge_cpu_ms_median = median(c->discharge_cpu_ms, c->runs);
}

/* ---------------------------------------------------------------- JSON ------------------- */

static cJSON *num_or_null(double v) { return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull(); }

static void add_num(cJSON *o, const char *k, double v) { cJSON_AddItemToObject(o, k, num_or_null(v)); }

static cJSON *world_json(const sf_world_def *w)
{
    cJSON *o = cJSON_CreateObject();
    add_num(o, "gravity_x", w->gravity.x);
    add_num(o, "gravity_y", w->gravity.y);
    add_num(o, "substeps", w->substeps);
    add_num(o, "relax_iterations", w->relax_iterations);
    add_num(o, "contact_hz", w->contact_hz);
    add_num(o, "contact_damping", w->contact_damping);
    add_num(o, "max_push_speed", w->max_push_speed);
    add_num(o, "restitution_threshold", w->restitution_threshold);
    add_num(o, "speculative_distance", w->speculative_distance);
    add_num(o, "polygon_radius", w->polygon_radius);
    add_num(o, "velocity_iterations", w->velocity_iterations);
    add_num(o, "position_iterations", w->position_iterations);
    add_num(o, "cell_size", w->cell_size);
    cJSON_AddBoolToObject(o, "sleep", w->sleep);
    add_num(o, "reuse_distance", w->reuse_distance);
    add_num(o, "threads", w->threads);
    return o;
}

static cJSON *scene_json(const sf_silo_def *s)
{
    cJSON *o = cJSON_CreateObject();
    add_num(o, "d", s->d);
    add_num(o, "width", s->width);
    add_num(o, "height", s->height);
    cJSON_AddStringToObject(o, "size_match", sf_size_match_name(s->size_match));
    add_num(o, "density", s->density);
    add_num(o, "friction", s->friction);
    add_num(o, "restitution", s->restitution);
    add_num(o, "wall_friction", s->wall_friction);
    add_num(o, "wall_restitution", s->wall_restitution);
    add_num(o, "settle_ke", s->settle_ke);
    add_num(o, "settle_hold", s->settle_hold);
    add_num(o, "settle_min_time", s->settle_min_time);
    add_num(o, "settle_max_time", s->settle_max_time);
    add_num(o, "clog_timeout", s->clog_timeout);
    add_num(o, "max_time", s->max_time);
    add_num(o, "stop_fraction", s->stop_fraction);
    add_num(o, "removal_depth", s->removal_depth);
    return o;
}

static cJSON *ms_array(const double *v, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int i = 0; i < n; ++i)
        cJSON_AddItemToArray(a, num_or_null(v[i]));
    return a;
}

static cJSON *combo_json(const options *o, const combo *c, const char *timestamp)
{
    const run_result *r = &c->first;
    char sbuf[16];
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "engine", sf_engine_name(c->engine));
    cJSON_AddStringToObject(j, "shape", shape_name(c->sides, sbuf, sizeof sbuf));
    add_num(j, "sides", c->sides);
    add_num(j, "aperture", c->aperture);
    /* uint64 seeds above 2^53 do not survive a JSON number: the text is exact. */
    char seed[32];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)o->seed);
    cJSON_AddStringToObject(j, "seed_text", seed);
    add_num(j, "seed", (double)o->seed);
    add_num(j, "grains", o->grains);
    if (r->status != SF_OK) {
        cJSON_AddStringToObject(j, "error", r->error);
    } else {
        cJSON_AddNullToObject(j, "error");
    }
    add_num(j, "repeats", c->runs);
    add_num(j, "settle_ms_per_step", c->settle_ms_median);
    add_num(j, "discharge_ms_per_step", c->discharge_ms_median);
    cJSON_AddItemToObject(j, "settle_ms_per_step_runs", ms_array(c->settle_ms, c->runs));
    cJSON_AddItemToObject(j, "discharge_ms_per_step_runs", ms_array(c->discharge_ms, c->runs));
    add_num(j, "settle_cpu_ms_per_step", c->settle_cpu_ms_median);
    add_num(j, "discharge_cpu_ms_per_step", c->discharge_cpu_ms_median);
    cJSON_AddItemToObject(j, "settle_cpu_ms_per_step_runs", ms_array(c->settle_cpu_ms, c->runs));
    cJSON_AddItemToObject(j, "discharge_cpu_ms_per_step_runs",
                          ms_array(c->discharge_cpu_ms, c->runs));
    add_num(j, "settle_engine_collide_ms_per_step",
            per_step_ms(r->settle_collide_s, r->settle_steps));
    add_num(j, "settle_engine_solve_ms_per_step", per_step_ms(r->settle_solve_s, r->settle_steps));
    add_num(j, "settle_engine_total_ms_per_step", per_step_ms(r->settle_total_s, r->settle_steps));
    add_num(j, "discharge_engine_collide_ms_per_step",
            per_step_ms(r->discharge_collide_s, r->discharge_steps));
    add_num(j, "discharge_engine_solve_ms_per_step",
            per_step_ms(r->discharge_solve_s, r->discharge_steps));
    add_num(j, "discharge_engine_total_ms_per_step",
            per_step_ms(r->discharge_total_s, r->discharge_steps));
    add_num(j, "settle_manifolds_reused_fraction",
            r->settle_computed + r->settle_reused > 0
                ? r->settle_reused / (r->settle_computed + r->settle_reused) : NAN);
    add_num(j, "discharge_manifolds_reused_fraction",
            r->discharge_computed + r->discharge_reused > 0
                ? r->discharge_reused / (r->discharge_computed + r->discharge_reused) : NAN);
    add_num(j, "settle_steps", (double)r->settle_steps);
    add_num(j, "discharge_steps", (double)r->discharge_steps);
    add_num(j, "open_time_s", r->open_time_s);
    cJSON_AddBoolToObject(j, "settle_forced", r->settle_forced);
    add_num(j, "discharge_time_s", r->status == SF_OK ? r->end_time_s - r->open_time_s : NAN);
    const double gg = r->overlap_gg, gw = r->overlap_gw;
    add_num(j, "max_overlap_settled", gg > gw ? gg : gw);
    add_num(j, "max_overlap_grain_grain", gg);
    add_num(j, "max_overlap_grain_wall", gw);
    add_num(j, "contacts_settled", r->contacts_settled);
    add_num(j, "grains_per_second", r->grains_per_second);
    add_num(j, "flow_fit_first_exit", r->fit_first);
    add_num(j, "flow_fit_last_exit", r->fit_last);
    add_num(j, "grains_exited", r->grains_exited);
    add_num(j, "target_exits", r->target_exits);
    cJSON_AddBoolToObject(j, "clogged", r->end_reason == SF_END_CLOGGED);
    cJSON_AddStringToObject(j, "end_reason",
                            r->status == SF_OK ? sf_end_reason_name((sf_end_reason)r->end_reason)
                                               : "error");
    add_num(j, "escaped", r->escaped);
    cJSON_AddBoolToObject(j, "repeats_agree", !c->repeat_mismatch);
    add_num(j, "peak_rss_mb", c->peak_rss_mb);
    add_num(j, "base_rss_mb", r->base_rss_mb);
    add_num(j, "dt_s", r->dt);
    cJSON_AddItemToObject(j, "world", world_json(&r->def.world));
    cJSON_AddItemToObject(j, "scene", scene_json(&r->def));
    cJSON_AddStringToObject(j, "siloflow_version", SILOFLOW_VERSION);
    cJSON_AddStringToObject(j, "engine_version",
                            c->engine == SF_ENGINE_BOX2D ? "Box2D " SILOFLOW_BOX2D_VERSION
                                                         : "native " SILOFLOW_VERSION);
    cJSON_AddStringToObject(j, "timestamp_utc", timestamp);
    return j;
}

/* Writes text to path through a temporary file in the same folder and a rename, so a reader
 * never sees half a file. */
static int write_atomic(const char *path, const char *text)
{
    const size_t len = strlen(path);
    char *tmp = malloc(len + 16);
    if (!tmp)
        return -1;
    snprintf(tmp, len + 16, "%s.tmp.XXXXXX", path);
    const int fd = mkstemp(tmp);
    if (fd < 0) {
        free(tmp);
        return -1;
    }
    bool ok = write_all(fd, text, strlen(text)) && write_all(fd, "\n", 1);
    ok = fsync(fd) == 0 && ok;
    ok = close(fd) == 0 && ok;
    if (ok)
        ok = rename(tmp, path) == 0;
    if (!ok) {
        const int e = errno;
        unlink(tmp);
        errno = e;
    }
    free(tmp);
    return ok ? 0 : -1;
}

/* ---------------------------------------------------------------- table ------------------ */

static void print_fixed(double v, int width, int prec)
{
    if (isfinite(v))
        printf(" %*.*f", width, prec, v);
    else
        printf(" %*s", width, "-");
}

static void print_table(const combo *c, int n)
{
    char sbuf[16];
    int forced = 0;
    printf("\n%-7s %-9s %5s %9s %9s %8s %8s %8s %6s %-10s %4s %7s\n", "engine", "shape", "D",
           "settle", "dischrg", "ovl gg", "ovl gw", "Q", "exited", "end", "esc", "RSS");
    printf("%-7s %-9s %5s %9s %9s %8s %8s %8s %6s %-10s %4s %7s\n", "", "", "(d)", "ms/step",
           "ms/step", "(d)", "(d)", "(1/s)", "", "", "", "(MB)");
    for (int i = 0; i < n; ++i) {
        const run_result *r = &c[i].first;
        printf("%-7s %-9s %5g", sf_engine_name(c[i].engine),
               shape_name(c[i].sides, sbuf, sizeof sbuf), c[i].aperture);
        if (r->status != SF_OK) {
            printf("  error: %s\n", r->error);
            continue;
        }
        print_fixed(c[i].settle_ms_median, 9, 3);
        print_fixed(c[i].discharge_ms_median, 9, 3);
        print_fixed(r->overlap_gg, 8, 4);
        print_fixed(r->overlap_gw, 8, 4);
        print_fixed(r->grains_per_second, 8, 2);
        printf(" %6d %-10s %4d", r->grains_exited,
               sf_end_reason_name((sf_end_reason)r->end_reason), r->escaped);
        forced += r->settle_forced;
        print_fixed(c[i].peak_rss_mb, 7, 1);
        printf("%s\n", r->settle_forced ? " *" : "");
    }
    if (forced)
        printf("* opened at settle_max_time without meeting the settling criterion\n");

    /* Ratios need both engines for the same shape and aperture. */
    bool header = false, mixed = false;
    for (int i = 0; i < n; ++i) {
        if (c[i].engine != SF_ENGINE_NATIVE || c[i].first.status != SF_OK)
            continue;
        for (int k = 0; k < n; ++k) {
            if (c[k].engine != SF_ENGINE_BOX2D || c[k].first.status != SF_OK ||
                c[k].sides != c[i].sides || c[k].aperture != c[i].aperture)
                continue;
            if (!header) {
                printf("\nnative / box2d (time per step: wall clock, and process CPU time)\n"
                       "%-9s %5s %9s %9s %9s %9s %9s\n",
                       "shape", "D", "settle", "dischrg", "settle", "dischrg", "Q");
                printf("%-9s %5s %9s %9s %9s %9s %9s\n", "", "(d)", "wall", "wall", "cpu", "cpu",
                       "");
                header = true;
            }
            printf("%-9s %5g", shape_name(c[i].sides, sbuf, sizeof sbuf), c[i].aperture);
            print_fixed(c[i].settle_ms_median / c[k].settle_ms_median, 9, 3);
            print_fixed(c[i].discharge_ms_median / c[k].discharge_ms_median, 9, 3);
            print_fixed(c[i].settle_cpu_ms_median / c[k].settle_cpu_ms_median, 9, 3);
            print_fixed(c[i].discharge_cpu_ms_median / c[k].discharge_cpu_ms_median, 9, 3);
            print_fixed(c[i].first.grains_per_second / c[k].first.grains_per_second, 9, 3);
            /* A clogged discharge steps a dense, touching pile: its cost per step is not that
             * of a flowing one, so such a discharge ratio compares unlike work. */
            const bool ci = c[i].first.end_reason == SF_END_CLOGGED,
                       ck = c[k].first.end_reason == SF_END_CLOGGED;
            if (ci != ck) {
                printf("  + %s clogged", ci ? "native" : "box2d");
                mixed = true;
            }
            printf("\n");
        }
    }
    if (mixed)
        printf("+ one engine's discharge clogged and the other's did not: those discharge ratios\n"
               "  compare a clogged silo with a flowing one (compare their settling ratios, or\n"
               "  another seed)\n");
}

int main(int argc, char **argv)
{
    for (int i = 1; i < argc; ++i)
        if (strcmp(argv[i], "--scaling") == 0)
            return sf_bench_scaling_main(argc, argv);
    options o;
    bool help = false;
    const int prc = parse_args(argc, argv, &o, &help);
    if (prc != 0)
        return prc;
    if (help) {
        usage(stdout);
        return 0;
    }

    const int total = o.engine_count * o.shape_count * o.aperture_count;
    combo *combos = calloc((size_t)total, sizeof *combos);
    if (!combos) {
        fprintf(stderr, "siloflow-bench: out of memory\n");
        return 1;
    }
    char timestamp[32];
    {
        const time_t t = time(NULL);
        struct tm tm;
        gmtime_r(&t, &tm);
        strftime(timestamp, sizeof timestamp, "%Y-%m-%dT%H:%M:%SZ", &tm);
    }

    /* The scene definition is checked once up front so a bad combination is an argument error,
     * not a failed run. */
    for (int s = 0; s < o.shape_count; ++s)
        for (int a = 0; a < o.aperture_count; ++a) {
            const sf_silo_def def = bench_def(&o, o.engines[0], o.shapes[s], o.apertures[a]);
            char msg[256] = "";
            if (sf_silo_def_check(&def, msg, sizeof msg) != SF_OK) {
                free(combos);
                return bad_arg("the scene is invalid: %s", msg);
            }
        }

    /* Repeats are interleaved across engines, so that the engines compared in one row of the
     * ratio table share the machine's load as far as possible. */
    int n = 0, failed = 0, done = 0;
    const double t_start = now_s();
    for (int s = 0; s < o.shape_count; ++s)
        for (int a = 0; a < o.aperture_count; ++a) {
            combo *row = &combos[n];
            for (int e = 0; e < o.engine_count; ++e) {
                combo *c = &combos[n++];
                c->engine = o.engines[e];
                c->sides = o.shapes[s];
                c->aperture = o.apertures[a];
            }
            for (int k = 0; k < o.repeats; ++k)
                for (int e = 0; e < o.engine_count; ++e) {
                    combo *c = &row[e];
                    if (c->first.status != SF_OK)
                        continue;
                    char sbuf[16];
                    fprintf(stderr, "[%d/%d] %s %s D=%g run %d ...", ++done, total * o.repeats,
                            sf_engine_name(c->engine), shape_name(c->sides, sbuf, sizeof sbuf),
                            c->aperture, k + 1);
                    const double t0 = now_s();
                    run_once(&o, c, k);
                    if (c->first.status != SF_OK) {
                        failed++;
                        fprintf(stderr, " error: %s\n", c->first.error);
                    } else {
                        fprintf(stderr, " %.0f s wall, %s after %d exits\n", now_s() - t0,
                                sf_end_reason_name((sf_end_reason)c->first.end_reason),
                                c->first.grains_exited);
                    }
                }
        }
    fprintf(stderr, "all runs: %.0f s wall\n", now_s() - t_start);

    printf("siloflow-bench %s, seed %llu, %d grains, %d repeat(s), %s\n", SILOFLOW_VERSION,
           (unsigned long long)o.seed, o.grains, o.repeats, timestamp);
    print_table(combos, n);

    int status = failed ? 1 : 0;
    if (o.json_path) {
        cJSON *arr = cJSON_CreateArray();
        for (int i = 0; i < n; ++i)
            cJSON_AddItemToArray(arr, combo_json(&o, &combos[i], timestamp));
        char *text = cJSON_Print(arr);
        cJSON_Delete(arr);
        if (!text || write_atomic(o.json_path, text) != 0) {
            fprintf(stderr, "siloflow-bench: cannot write %s: %s\n", o.json_path,
                    text ? strerror(errno) : "out of memory");
            status = 1;
        } else {
            printf("\nwrote %s\n", o.json_path);
        }
        cJSON_free(text);
    }
    free(combos);
    return status;
}
