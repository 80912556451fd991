/*
 * One discharge from a resolved configuration to its output folder.
 *
 * Order matters for what a reader of the folder can trust:
 * 1. everything that can be checked is checked before the folder is touched (configuration,
 *    an earlier result in the folder, building and filling the silo);
 * 2. with force, the earlier summary.json goes first, so the folder never pairs an old summary
 *    with new files; then the temporaries a killed run may have left go;
 * 3. snapshots are written while the run goes, exits.csv and the observers' files at the end,
 *    summary.json last, each one atomically.
 */
#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "run_internal.h"
#include "siloflow/analysis.h"
#include "siloflow/clog_io.h"
#include "siloflow/flow_rate.h"
#include "siloflow/io.h"

const char *const sf_run_output_files[] = {
    "snapshot_open.png", "snapshot_mid.png", "snapshot_mid.csv", "exits.csv",
    "fields.csv",        "fields.vtk",       "profiles.csv",     "fields_phi.png",
    "fields_vx.png",     "fields_vy.png",    "fields_kt.png",    "fields_kr.png",
    "avalanches.csv",    "summary.json",     NULL};

/*
 * Measurements every discharge makes, in call order. A new per-run output is one factory
 * added here (or passed by the caller in sf_run_options.observers).
 */
static const sf_run_observer_factory builtin_observers[] = {
    sf_snapshot_observer_create,
    sf_fields_observer_create,
    sf_avalanche_observer_create,
};
static const int builtin_observer_count =
    (int)(sizeof builtin_observers / sizeof builtin_observers[0]);

sf_run_options sf_default_run_options(void)
{
    sf_run_options o;
    memset(&o, 0, sizeof o);
    o.progress_interval = 0.25;
    return o;
}

static double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int fail(char *msg, size_t len, int status, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int fail(char *msg, size_t len, int status, const char *fmt, ...)
{
    if (msg && len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, len, fmt, ap);
        va_end(ap);
    }
    return status;
}

/* Particle rate over the last simulated second (or since opening, if shorter). */
static double recent_rate(const sf_silo *silo)
{
    const int n = sf_silo_exit_count(silo);
    const double open = sf_silo_open_time(silo);
    if (open < 0.0 || n == 0)
        return 0.0;
    const double t = sf_silo_time(silo) - open;
    const double span = t < 1.0 ? t : 1.0;
    if (span <= 0.0)
        return 0.0;
    int k = 0;
    for (int i = n - 1; i >= 0; i--) {
        const sf_exit_event *e = sf_silo_exit_at(silo, i);
        if (!e || e->t <= t - span)
            break;
        k++;
    }
    return k / span;
}

static void report_progress(const sf_run_options *opt, const sf_silo *silo, double wall0,
                            double wall_open)
{
    sf_run_progress p;
    memset(&p, 0, sizeof p);
    const sf_silo_def *def = sf_silo_get_def(silo);
    p.phase = sf_silo_phase(silo);
    p.sim_time = sf_silo_time(silo);
    const double open = sf_silo_open_time(silo);
    p.discharge_time = open >= 0.0 ? p.sim_time - open : 0.0;
    p.grains_out = sf_silo_exit_count(silo);
    p.target = sf_silo_target_exits(silo);
    p.grain_count = def->grain_count;
    p.rate = recent_rate(silo);
    const double wall = now_seconds();
    p.wall_seconds = wall - wall0;
    p.steps = sf_silo_steps(silo);
    p.eta_seconds = -1.0;
    if (p.phase == SF_PHASE_DISCHARGE && p.discharge_time > 0.0 && wall_open > 0.0) {
        /* Simulated time left at the current rate, bounded by the time limit, turned into wall
         * time at the pace of the discharge so far. */
        const double wall_per_sim = (wall - wall_open) / p.discharge_time;
        double sim_left = def->max_time - p.discharge_time;
        if (p.rate > 0.0 && (p.target - p.grains_out) / p.rate < sim_left)
            sim_left = (p.target - p.grains_out) / p.rate;
        if (p.rate > 0.0)
            p.eta_seconds = sim_left * wall_per_sim;
    }
    opt->progress(&p, opt->progress_user);
}

static bool file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/*
 * exits.csv as the run goes: every new exit is written, and the silo may then drop it (beyond
 * the first grain_count, which the flow window uses), keeping the last simulated second for the
 * progress rate. A long run with a restart so holds a bounded number of exits.
 */
typedef struct exit_stream {
    sf_atomic_file *f;
    int written;
} exit_stream;

static void stream_exits(exit_stream *x, sf_silo *silo)
{
    const int n = sf_silo_exit_count(silo);
    FILE *s = sf_atomic_stream(x->f);
    for (; x->written < n; x->written++)
        sf_csv_write_exit_rows(s, sf_silo_exit_at(silo, x->written), 1);
    const double t = sf_silo_time(silo) - sf_silo_open_time(silo);
    int keep = n;
    while (keep > 0) {
        const sf_exit_event *e = sf_silo_exit_at(silo, keep - 1);
        if (!e || e->t <= t - 1.0)
            break;
        keep--;
    }
    sf_silo_release_exits(silo, keep);
}

/* Before anything is built: the folder must be usable and hold no result unless forced. */
static int check_out_dir(const sf_run_options *opt, char *msg, size_t len)
{
    if (!opt->out_dir || !opt->out_dir[0])
        return fail(msg, len, SF_ERR_INVALID, "no output folder given");
    struct stat st;
    if (stat(opt->out_dir, &st) == 0) {
        if (!S_ISDIR(st.st_mode))
            return fail(msg, len, SF_ERR_INVALID, "%s exists and is not a folder", opt->out_dir);
        char path[4096];
        if (sf_path_join(path, sizeof path, opt->out_dir, "summary.json") != SF_OK)
            return fail(msg, len, SF_ERR_INVALID, "output folder name too long");
        if (file_exists(path) && !opt->force)
            return fail(msg, len, SF_ERR_INVALID,
                        "%s already holds a result (summary.json); refusing to overwrite it: "
                        "choose another folder or pass --force to replace it",
                        opt->out_dir);
        if (access(opt->out_dir, W_OK) != 0)
            return fail(msg, len, SF_ERR_INVALID, "%s: cannot write there: %s", opt->out_dir,
                        strerror(errno));
    } else if (errno != ENOENT) {
        return fail(msg, len, SF_ERR_INVALID, "%s: cannot create the folder: %s", opt->out_dir,
                    strerror(errno));
    } else {
        /* The folder will be made: its nearest existing ancestor must be a writable folder, so
         * that a bad --out is found now rather than after placing and settling the grains. */
        char anc[4096];
        if (snprintf(anc, sizeof anc, "%s", opt->out_dir) >= (int)sizeof anc)
            return fail(msg, len, SF_ERR_INVALID, "output folder name too long");
        for (;;) {
            char *slash = strrchr(anc, '/');
            while (slash && slash > anc && slash[1] == '\0') { /* trailing slashes */
                *slash = '\0';
                slash = strrchr(anc, '/');
            }
            if (!slash)
                strcpy(anc, ".");
            else if (slash == anc)
                anc[1] = '\0';
            else
                *slash = '\0';
            if (stat(anc, &st) == 0)
                break;
            if (errno != ENOENT || strcmp(anc, ".") == 0 || strcmp(anc, "/") == 0)
                return fail(msg, len, SF_ERR_INVALID, "%s: cannot create the folder: %s: %s",
                            opt->out_dir, anc, strerror(errno));
        }
        if (!S_ISDIR(st.st_mode))
            return fail(msg, len, SF_ERR_INVALID,
                        "%s: cannot create the folder: %s is not a folder", opt->out_dir, anc);
        if (access(anc, W_OK) != 0)
            return fail(msg, len, SF_ERR_INVALID, "%s: cannot create the folder in %s: %s",
                        opt->out_dir, anc, strerror(errno));
    }
    return SF_OK;
}

/* With force: the old summary first (see the top of the file), then the rest of our files. */
static int clear_previous(const char *dir, char *msg, size_t len)
{
    char path[4096];
    if (sf_path_join(path, sizeof path, dir, "summary.json") != SF_OK)
        return fail(msg, len, SF_ERR_INVALID, "output folder name too long");
    if (unlink(path) != 0 && errno != ENOENT)
        return fail(msg, len, SF_ERR_IO, "%s: cannot remove the previous result: %s", path,
                    strerror(errno));
    for (int i = 0; sf_run_output_files[i]; i++) {
        if (sf_path_join(path, sizeof path, dir, sf_run_output_files[i]) != SF_OK)
            return fail(msg, len, SF_ERR_INVALID, "output folder name too long");
        if (unlink(path) != 0 && errno != ENOENT)
            return fail(msg, len, SF_ERR_IO, "%s: cannot remove the previous result: %s", path,
                        strerror(errno));
    }
    /* the saved clogs of a run with a restart (avalanche_observer.c), whatever this run saves */
    if (sf_path_join(path, sizeof path, dir, "arches") != SF_OK)
        return fail(msg, len, SF_ERR_INVALID, "output folder name too long");
    return sf_clog_clear(path, msg, len);
}

static int measure_flow(const sf_config *cfg, const sf_silo *silo, sf_run_flow *out,
                        sf_flow_rate *fr, char *why, size_t why_len)
{
    sf_flow_def fd = sf_default_flow_def();
    fd.window_start = cfg->window_start;
    fd.window_end = cfg->window_end;
    fd.batches = cfg->flow_batches;
    int rc = sf_flow_rate_of_silo(silo, &fd, fr, why, why_len);
    memset(out, 0, sizeof *out);
    if (rc != SF_OK)
        return rc;
    out->status = fr->status;
    out->mass_rate = fr->mass_rate;
    out->mass_rate_stderr = fr->mass_rate_se;
    out->particle_rate = fr->particle_rate;
    out->particle_rate_stderr = fr->particle_rate_se;
    out->mass_rate_dimensionless = fr->mass_rate_dimensionless;
    out->mass_rate_dimensionless_stderr = fr->mass_rate_dimensionless_se;
    out->t0 = fr->t0;
    out->t1 = fr->t1;
    out->n0 = fr->rank_start;
    out->n1 = fr->rank_end;
    out->batches = fr->batches;
    return SF_OK;
}

/* Exact numbers, null when not finite (JSON has no NaN). */
static void add_num(cJSON *o, const char *key, double v) { sf_json_add_number(o, key, v); }

cJSON *sf_config_json(const sf_config *cfg)
{
    cJSON *root = cJSON_CreateObject();
    if (!root)
        return NULL;
    cJSON *section = NULL;
    const char *current = "";
    for (int i = 0; i < sf_config_key_count(); i++) {
        const sf_config_key *k = sf_config_key_at(i);
        if (strcmp(k->section, current) != 0) {
            section = cJSON_AddObjectToObject(root, k->section);
            current = k->section;
        }
        if (!section)
            break;
        char text[64];
        sf_config_value_string(cfg, i, text, sizeof text);
        switch (k->type) {
        case SF_CONFIG_DOUBLE:
        case SF_CONFIG_INT: add_num(section, k->name, sf_config_value_number(cfg, i)); break;
        case SF_CONFIG_BOOL: cJSON_AddBoolToObject(section, k->name, sf_config_value_number(cfg, i) != 0.0); break;
        /* 64-bit seeds as exact digits: a double would round seeds above 2^53. */
        case SF_CONFIG_UINT64: cJSON_AddRawToObject(section, k->name, text); break;
        case SF_CONFIG_ENUM: cJSON_AddStringToObject(section, k->name, text); break;
        }
    }
    return root;
}

/* The record of a finished run, before the observers add theirs. */
static int build_record(const sf_config *cfg, const sf_silo *silo, const sf_run_result *r,
                        const sf_flow_rate *fr, const char *flow_note, sf_run_record *rec)
{
    const sf_silo_def *def = sf_silo_get_def(silo);
    sf_run_record_init(rec);
    rec->end = r->end;
    rec->grains_exited = r->grains_exited;
    rec->grain_count = def->grain_count;
    rec->target_exits = sf_silo_target_exits(silo);
    rec->escaped = r->escaped;
    rec->seed = def->seed;
    rec->wall_seconds = r->wall_seconds;
    rec->steps = r->steps;
    rec->dt = sf_silo_dt(silo);
    rec->sim_time = r->sim_time;
    rec->discharge_time = r->sim_time - r->open_time;
    snprintf(rec->version, sizeof rec->version, "%s", sf_version());
    snprintf(rec->revision, sizeof rec->revision, "%s", sf_revision());
    snprintf(rec->engine, sizeof rec->engine, "%s", sf_engine_name(def->engine));

    const sf_grain_geometry *g = sf_silo_grain(silo);
    snprintf(rec->grain.kind, sizeof rec->grain.kind, "%s", sf_grain_kind_name(g->sides));
    rec->grain.sides = g->sides;
    rec->grain.area = g->area;
    rec->grain.mass = sf_silo_grain_mass(silo);
    rec->grain.circumradius = g->circumradius;
    rec->grain.inradius = g->inradius;
    rec->grain.side = g->side;
    rec->grain.perimeter = g->perimeter;

    rec->settle.open_time = r->open_time;
    rec->settle.steps = sf_silo_settle_steps(silo);
    rec->settle.forced = r->settle_forced;
    rec->settle.kinetic_energy = r->settle_ke;
    rec->settle.criterion_ke = def->settle_ke;
    rec->settle.hold = def->settle_hold;

    sf_run_record_flow *f = &rec->flow;
    f->status = fr->status;
    if (fr->status != SF_FLOW_OK && flow_note)
        snprintf(f->note, sizeof f->note, "%s", flow_note);
    f->mass_rate = r->flow.mass_rate;
    f->mass_rate_stderr = r->flow.mass_rate_stderr;
    f->particle_rate = r->flow.particle_rate;
    f->particle_rate_stderr = r->flow.particle_rate_stderr;
    f->mass_rate_dimensionless = r->flow.mass_rate_dimensionless;
    f->mass_rate_dimensionless_stderr = r->flow.mass_rate_dimensionless_stderr;
    f->t0 = fr->t0;
    f->t1 = fr->t1;
    f->start_fraction = cfg->window_start;
    f->end_fraction = cfg->window_end;
    f->rank_start = fr->rank_start;
    f->rank_end = fr->rank_end;
    f->exits = fr->exits_in_window;
    f->mass = fr->mass_in_window;
    f->batches = fr->batches;

    rec->config = sf_config_json(cfg);
    return rec->config ? SF_OK : SF_ERR_NOMEM;
}

/* Processor time of this process (a forked sweep worker starts from zero). */
static double cpu_now(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0)
        return NAN;
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int run_silo(const sf_config *cfg, sf_silo *silo, const sf_run_options *opt_in,
                    sf_run_result *res, char *msg, size_t msg_len, double wall0, double cpu0);

int sf_run(const sf_config *cfg, const sf_run_options *opt_in, sf_run_result *res, char *msg,
           size_t msg_len)
{
    const double wall0 = now_seconds();
    const double cpu0 = cpu_now();
    sf_gsl_handler_off(); /* the outlet-profile fits report by status, never abort */
    if (msg && msg_len)
        msg[0] = '\0';
    if (!cfg || !opt_in)
        return fail(msg, msg_len, SF_ERR_INVALID, "no configuration or options given");
    if (!cfg->resolved)
        return fail(msg, msg_len, SF_ERR_INVALID,
                    "the configuration is not resolved (sf_config_resolve)");
    int rc = check_out_dir(opt_in, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_silo *silo = NULL;
    rc = sf_silo_create(&cfg->silo, &silo, msg, msg_len);
    if (rc != SF_OK) {
        if (res) {
            memset(res, 0, sizeof *res);
            res->open_time = -1.0;
        }
        return rc;
    }
    rc = run_silo(cfg, silo, opt_in, res, msg, msg_len, wall0, cpu0);
    sf_silo_destroy(silo);
    return rc;
}

int sf_run_silo(const sf_config *cfg, sf_silo *silo, const sf_run_options *opt_in,
                sf_run_result *res, char *msg, size_t msg_len)
{
    if (!silo)
        return fail(msg, msg_len, SF_ERR_INVALID, "no silo given");
    return run_silo(cfg, silo, opt_in, res, msg, msg_len, now_seconds(), cpu_now());
}

static int run_silo(const sf_config *cfg, sf_silo *silo, const sf_run_options *opt_in,
                    sf_run_result *res, char *msg, size_t msg_len, double wall0,
                    double cpu0)
{
    sf_run_result local;
    sf_run_result *r = res ? res : &local;
    memset(r, 0, sizeof *r);
    r->open_time = -1.0;
    if (msg && msg_len)
        msg[0] = '\0';
    if (!cfg || !opt_in)
        return fail(msg, msg_len, SF_ERR_INVALID, "no configuration or options given");
    const sf_run_options opt = *opt_in;
    if (!cfg->resolved)
        return fail(msg, msg_len, SF_ERR_INVALID,
                    "the configuration is not resolved (sf_config_resolve)");
    int rc = check_out_dir(&opt, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    if (sf_silo_phase(silo) == SF_PHASE_DONE || sf_silo_get_def(silo)->aperture != cfg->silo.aperture)
        return fail(msg, msg_len, SF_ERR_INVALID,
                    "the silo given has ended or does not match the configuration's aperture");

    exit_stream exits = {NULL, 0};
    const int nobs = builtin_observer_count + (opt.observers ? opt.observer_count : 0);
    sf_run_observer *obs = calloc((size_t)(nobs > 0 ? nobs : 1), sizeof *obs);
    int made = 0;
    if (!obs) {
        rc = fail(msg, msg_len, SF_ERR_NOMEM, "out of memory");
        goto done;
    }
    for (int i = 0; i < nobs; i++) {
        sf_run_observer_factory make =
            i < builtin_observer_count ? builtin_observers[i]
                                       : opt.observers[i - builtin_observer_count];
        rc = make(cfg, &obs[made], msg, msg_len);
        if (rc != SF_OK)
            goto done;
        made++;
    }

    /* Everything checked: now the folder may change. */
    rc = sf_make_dirs(opt.out_dir, msg, msg_len);
    if (rc != SF_OK)
        goto done;
    if (opt.force && (rc = clear_previous(opt.out_dir, msg, msg_len)) != SF_OK)
        goto done;
    if ((rc = sf_atomic_clear_leftovers(opt.out_dir, sf_run_output_files, msg, msg_len)) != SF_OK)
        goto done;
    char path[4096];
    if (sf_path_join(path, sizeof path, opt.out_dir, "exits.csv") != SF_OK) {
        rc = fail(msg, msg_len, SF_ERR_INVALID, "output folder name too long");
        goto done;
    }
    if ((rc = sf_atomic_open(path, &exits.f, msg, msg_len)) != SF_OK)
        goto done;
    sf_csv_write_exits_header(sf_atomic_stream(exits.f));

    sf_run_context ctx = {cfg, silo, opt.out_dir, false};
    for (int i = 0; i < made; i++)
        if (obs[i].begin && (rc = obs[i].begin(obs[i].user, &ctx, msg, msg_len)) != SF_OK)
            goto done;

    double next_progress = wall0;
    double wall_open = -1.0;
    /* A silo settled and held by the caller opens now, where it would have opened in the step
     * that settled it; the observers see that step's end as the opening. */
    bool open_now = sf_silo_held(silo);
    while (sf_silo_phase(silo) != SF_PHASE_DONE) {
        if (opt.cancel && atomic_load(opt.cancel)) {
            rc = fail(msg, msg_len, SF_ERR_INTERRUPTED,
                      "interrupted at t = %.3f s; no summary.json was written",
                      sf_silo_time(silo));
            goto done;
        }
        const sf_phase before = sf_silo_phase(silo);
        rc = open_now ? sf_silo_open(silo) : sf_silo_step(silo);
        open_now = false;
        if (rc != SF_OK) {
            fail(msg, msg_len, rc, "step %ld at t = %.4f s: %s", sf_silo_steps(silo),
                 sf_silo_time(silo), sf_silo_error(silo));
            goto done;
        }
        ctx.just_opened = before == SF_PHASE_SETTLE && sf_silo_phase(silo) != SF_PHASE_SETTLE;
        if (ctx.just_opened) {
            wall_open = now_seconds();
            const sf_silo_def *def = sf_silo_get_def(silo);
            const double unit = sf_silo_grain_mass(silo) * hypot(def->world.gravity.x,
                                                                 def->world.gravity.y) * def->d;
            r->settle_ke = sf_silo_kinetic_energy(silo) / (def->grain_count * unit);
        }
        for (int i = 0; i < made; i++)
            if (obs[i].step && (rc = obs[i].step(obs[i].user, &ctx, msg, msg_len)) != SF_OK)
                goto done;
        stream_exits(&exits, silo);
        if (opt.progress) {
            const double t = now_seconds();
            if (t >= next_progress) {
                report_progress(&opt, silo, wall0, wall_open);
                next_progress = t + opt.progress_interval;
            }
        }
    }
    if (opt.progress)
        report_progress(&opt, silo, wall0, wall_open);

    r->end = sf_silo_end_reason(silo);
    r->grains_exited = sf_silo_exit_count(silo);
    r->target_exits = sf_silo_target_exits(silo);
    r->escaped = sf_silo_escaped_count(silo);
    r->steps = sf_silo_steps(silo);
    r->sim_time = sf_silo_time(silo);
    r->open_time = sf_silo_open_time(silo);
    r->settle_forced = sf_silo_settle_forced(silo);
    if ((rc = sf_avalanche_stats_of(sf_silo_avalanches(silo), NULL, sf_silo_avalanche_count(silo),
                                    &r->avalanches)) != SF_OK) {
        fail(msg, msg_len, rc, "out of memory");
        goto done;
    }

    sf_flow_rate fr;
    char note[256] = "";
    rc = measure_flow(cfg, silo, &r->flow, &fr, note, sizeof note);
    if (rc != SF_OK) {
        fail(msg, msg_len, rc, "flow rate: %s", note);
        goto done;
    }

    stream_exits(&exits, silo);
    rc = sf_atomic_commit(exits.f, msg, msg_len);
    exits.f = NULL;
    if (rc != SF_OK)
        goto done;

    r->wall_seconds = now_seconds() - wall0;
    sf_run_record record;
    if (build_record(cfg, silo, r, &fr, note, &record) != SF_OK) {
        sf_run_record_free(&record);
        rc = fail(msg, msg_len, SF_ERR_NOMEM, "out of memory");
        goto done;
    }
    for (int i = 0; i < made; i++) {
        if (obs[i].finish && (rc = obs[i].finish(obs[i].user, &ctx, &record, msg, msg_len)) != SF_OK) {
            sf_run_record_free(&record);
            goto done;
        }
    }
    /* The observers' time is part of the run's cost. */
    r->wall_seconds = now_seconds() - wall0;
    record.wall_seconds = r->wall_seconds;
    record.cpu_seconds = cpu_now() - cpu0;
    if (sf_path_join(path, sizeof path, opt.out_dir, "summary.json") != SF_OK) {
        sf_run_record_free(&record);
        rc = fail(msg, msg_len, SF_ERR_INVALID, "output folder name too long");
        goto done;
    }
    rc = sf_run_record_write(path, &record, msg, msg_len);
    sf_run_record_free(&record);

done:
    if (exits.f)
        sf_atomic_abort(exits.f);
    if (obs) {
        for (int i = 0; i < made; i++)
            if (obs[i].destroy)
                obs[i].destroy(obs[i].user);
        free(obs);
    }
    if (r->wall_seconds == 0.0)
        r->wall_seconds = now_seconds() - wall0;
    if (rc != SF_OK && silo) {
        r->target_exits = sf_silo_target_exits(silo);
        r->grains_exited = sf_silo_exit_count(silo);
        r->escaped = sf_silo_escaped_count(silo);
        r->steps = sf_silo_steps(silo);
        r->sim_time = sf_silo_time(silo);
        r->open_time = sf_silo_open_time(silo);
    }
    return rc;
}
