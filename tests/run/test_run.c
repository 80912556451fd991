/* One discharge end to end: outputs and their agreement, reproducibility, refusing to clobber,
 * cancellation, clogging, observers and progress. Small silos, so each run takes well under a
 * second. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <dirent.h>
#include <pthread.h>
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sf_test.h"
#include "siloflow/io.h"
#include "siloflow/run.h"
#include "siloflow/run_record.h"

static char msg[4096];

#define assert_contains(hay, needle)                                                              \
    do {                                                                                          \
        if (!strstr((hay), (needle)))                                                             \
            fail_msg("expected \"%s\" in:\n%s", (needle), (hay));                                 \
    } while (0)

/* The shared fixtures (tests/common), in the (folder, name) form these tests use. */
static char *make_tmpdir(void) { return sf_test_tmpdir("run"); }

static void remove_tree(const char *dir)
{
    char *copy = strdup(dir);
    assert_non_null(copy);
    sf_test_rmtree(copy);
}

static char *read_file(const char *dir, const char *name, size_t *len)
{
    char path[512];
    return sf_test_read_file(sf_test_path(path, sizeof path, dir, name), len);
}

static bool exists(const char *dir, const char *name)
{
    char path[512];
    return sf_test_exists(sf_test_path(path, sizeof path, dir, name));
}

/* A silo small enough for a fast test, wide open so that it never clogs (D = 8 d). */
static void small_config(sf_config *c, const char *extra)
{
    sf_config_default(c);
    const char *sets[] = {"grains.count=150", "silo.width=14", "silo.height=40",
                          "silo.aperture=8", "output.snapshot_scale=4"};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        assert_int_equal(sf_config_set(c, sets[i], msg, sizeof msg), SF_OK);
    if (extra)
        assert_int_equal(sf_config_set(c, extra, msg, sizeof msg), SF_OK);
    if (sf_config_resolve(c, msg, sizeof msg) != SF_OK)
        fail_msg("%s", msg);
}

static int run_into(const sf_config *c, const char *dir, bool force, sf_run_result *res)
{
    sf_run_options o = sf_default_run_options();
    o.out_dir = dir;
    o.force = force;
    return sf_run(c, &o, res, msg, sizeof msg);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static void test_outputs_agree(void **state)
{
    (void)state;
    char *base = make_tmpdir();
    char dir[256];
    snprintf(dir, sizeof dir, "%s/nested/out", base); /* parents are created */
    sf_config c;
    small_config(&c, NULL);
    sf_run_result r;
    int rc = run_into(&c, dir, false, &r);
    if (rc != SF_OK)
        fail_msg("%s", msg);
    assert_int_equal(r.end, SF_END_COMPLETED);
    assert_int_equal(r.grains_exited, 135); /* ceil(0.9 * 150) */
    assert_int_equal(r.escaped, 0);
    for (int i = 0; sf_run_output_files[i]; i++) /* avalanches.csv: runs with a restart only */
        assert_true(exists(dir, sf_run_output_files[i]) ==
                    (strcmp(sf_run_output_files[i], "avalanches.csv") != 0));
    /* no temporary files left behind */
    DIR *d = opendir(dir);
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (e->d_name[0] == '.' && strcmp(e->d_name, ".") && strcmp(e->d_name, ".."))
            fail_msg("left behind: %s", e->d_name);
    closedir(d);

    char *csv = read_file(dir, "exits.csv", NULL);
    assert_int_equal(strncmp(csv, "grain,t,x,vx,vy,omega,mass\n", 27), 0);
    assert_int_equal(count_lines(csv), 1 + r.grains_exited);
    /* every row: 7 fields, each grain once, times in order, centre inside the outlet */
    bool seen[150] = {false};
    double t_prev = -1.0;
    const char *p = strchr(csv, '\n') + 1;
    while (*p) {
        int g;
        double t, x, vx, vy, w, m;
        assert_int_equal(sscanf(p, "%d,%lf,%lf,%lf,%lf,%lf,%lf", &g, &t, &x, &vx, &vy, &w, &m), 7);
        int commas = 0;
        for (const char *q = p; *q && *q != '\n'; q++)
            commas += *q == ',';
        assert_int_equal(commas, 6);
        assert_true(g >= 0 && g < 150 && !seen[g]);
        seen[g] = true;
        assert_true(t >= t_prev);
        t_prev = t;
        assert_true(fabs(x) <= 4.0);
        assert_true(vy < 0.0);
        assert_true(fabs(m - 0.01 * M_PI / 4.0) < 1e-12);
        p = strchr(p, '\n') + 1;
    }
    free(csv);

    /* The flow picture's grains as outlines: one row per disk, radius d/2, inside the walls,
     * the grains still in the silo at the middle of the window (fewer than all, most of them). */
    csv = read_file(dir, "snapshot_mid.csv", NULL);
    assert_int_equal(strncmp(csv, "grain,sides,speed,x,y,r\n", 24), 0);
    int rows = 0;
    for (p = strchr(csv, '\n') + 1; *p; p = strchr(p, '\n') + 1) {
        double g, sides, speed, x, y, rad;
        assert_int_equal(sscanf(p, "%lf,%lf,%lf,%lf,%lf,%lf", &g, &sides, &speed, &x, &y, &rad), 6);
        assert_true(g == rows && sides == 0 && speed >= 0);
        assert_true(fabs(rad - 0.5) < 1e-12 &&
                    fabs(x) <= 7.0 - 0.5 + 0.01); /* contacts overlap a little */
        rows++;
    }
    assert_true(rows > 50 && rows < 150);
    free(csv);

    char *js = read_file(dir, "summary.json", NULL);
    cJSON *s = cJSON_Parse(js);
    assert_non_null(s);
    assert_string_equal(cJSON_GetObjectItem(s, "status")->valuestring, "completed");
    assert_int_equal(cJSON_GetObjectItem(s, "grains_exited")->valueint, r.grains_exited);
    assert_int_equal(cJSON_GetObjectItem(s, "seed")->valueint, 1);
    assert_int_equal(cJSON_GetObjectItem(s, "escaped")->valueint, 0);
    assert_string_equal(cJSON_GetObjectItem(s, "version")->valuestring, sf_version());
    assert_string_equal(cJSON_GetObjectItem(s, "revision")->valuestring, sf_revision());
    assert_string_equal(cJSON_GetObjectItem(s, "engine")->valuestring, "native");
    assert_true(cJSON_GetObjectItem(s, "steps")->valuedouble == (double)r.steps);
    assert_true(cJSON_GetObjectItem(s, "wall_seconds")->valuedouble > 0.0);
    cJSON *flow = cJSON_GetObjectItem(s, "flow");
    assert_int_equal(r.flow.status, SF_FLOW_OK);
    assert_true(cJSON_GetObjectItem(flow, "mass_rate")->valuedouble == r.flow.mass_rate);
    assert_true(r.flow.mass_rate_stderr > 0.0 && r.flow.mass_rate_stderr < r.flow.mass_rate);
    /* Q = m Q_p for monosized grains; Q* = Q / (rho g^1/2 d^3/2) */
    assert_true(fabs(r.flow.mass_rate - 0.01 * M_PI / 4.0 * r.flow.particle_rate) <
                1e-9 * r.flow.mass_rate);
    assert_true(fabs(r.flow.mass_rate_dimensionless - r.flow.mass_rate / (0.01 * sqrt(9.81))) <
                1e-9 * r.flow.mass_rate_dimensionless);
    cJSON *win = cJSON_GetObjectItem(flow, "window");
    assert_int_equal(cJSON_GetObjectItem(win, "rank_start")->valueint, 15);  /* 10 % of 150 */
    assert_int_equal(cJSON_GetObjectItem(win, "rank_end")->valueint, 105);   /* 70 % of 150 */
    assert_true(cJSON_GetObjectItem(win, "t1")->valuedouble > cJSON_GetObjectItem(win, "t0")->valuedouble);
    assert_non_null(cJSON_GetObjectItem(flow, "method"));
    cJSON *conf = cJSON_GetObjectItem(s, "config");
    assert_int_equal(cJSON_GetObjectItem(cJSON_GetObjectItem(conf, "grains"), "count")->valueint, 150);
    assert_true(cJSON_GetObjectItem(cJSON_GetObjectItem(conf, "silo"), "aperture")->valuedouble == 8.0);
    /* every key of the configuration is in the summary */
    for (int i = 0; i < sf_config_key_count(); i++) {
        const sf_config_key *k = sf_config_key_at(i);
        assert_non_null(cJSON_GetObjectItem(cJSON_GetObjectItem(conf, k->section), k->name));
    }
    cJSON *settle = cJSON_GetObjectItem(s, "settle");
    assert_true(cJSON_GetObjectItem(settle, "open_time")->valuedouble == r.open_time);
    cJSON_Delete(s);
    free(js);
    remove_tree(base);
    free(base);
}

static void test_same_seed_same_exits(void **state)
{
    (void)state;
    char *base = make_tmpdir();
    char a[256], b[256], other[256];
    snprintf(a, sizeof a, "%s/a", base);
    snprintf(b, sizeof b, "%s/b", base);
    snprintf(other, sizeof other, "%s/other", base);
    sf_config c, c2;
    small_config(&c, "run.seed=42");
    small_config(&c2, "run.seed=43");
    sf_run_result ra, rb, ro;
    assert_int_equal(run_into(&c, a, false, &ra), SF_OK);
    assert_int_equal(run_into(&c, b, false, &rb), SF_OK); /* a second run in the same process */
    assert_int_equal(run_into(&c2, other, false, &ro), SF_OK);
    size_t na, nb, no;
    char *ea = read_file(a, "exits.csv", &na);
    char *eb = read_file(b, "exits.csv", &nb);
    char *eo = read_file(other, "exits.csv", &no);
    assert_true(na == nb && memcmp(ea, eb, na) == 0);
    assert_true(na != no || memcmp(ea, eo, na) != 0);
    assert_int_equal(ra.steps, rb.steps);
    assert_true(ra.flow.mass_rate == rb.flow.mass_rate);
    char *sa = read_file(a, "summary.json", NULL);
    assert_contains(sa, "\"seed\":\t42");
    free(sa);
    free(ea);
    free(eb);
    free(eo);
    remove_tree(base);
    free(base);
}

/* Two runs at once in one process (as a sweep runner may do) give the same exits as one alone:
 * nothing is shared between runs. */
typedef struct thread_run {
    const sf_config *cfg;
    char dir[256];
    int rc;
    char msg[512];
} thread_run;

static void *run_thread(void *arg)
{
    thread_run *t = arg;
    sf_run_options o = sf_default_run_options();
    o.out_dir = t->dir;
    t->rc = sf_run(t->cfg, &o, NULL, t->msg, sizeof t->msg);
    return NULL;
}

static void test_concurrent_runs_independent(void **state)
{
    (void)state;
    char *base = make_tmpdir();
    sf_config c;
    small_config(&c, "run.seed=5");
    thread_run t[3];
    for (int i = 0; i < 3; i++) {
        t[i].cfg = &c;
        snprintf(t[i].dir, sizeof t[i].dir, "%s/t%d", base, i);
    }
    run_thread(&t[0]); /* alone */
    pthread_t th[2];
    for (int i = 0; i < 2; i++)
        assert_int_equal(pthread_create(&th[i], NULL, run_thread, &t[i + 1]), 0);
    for (int i = 0; i < 2; i++)
        assert_int_equal(pthread_join(th[i], NULL), 0);
    size_t n0, n;
    char *e0 = read_file(t[0].dir, "exits.csv", &n0);
    for (int i = 0; i < 3; i++) {
        if (t[i].rc != SF_OK)
            fail_msg("%s", t[i].msg);
        char *e = read_file(t[i].dir, "exits.csv", &n);
        assert_true(n == n0 && memcmp(e, e0, n) == 0);
        free(e);
    }
    free(e0);
    remove_tree(base);
    free(base);
}

/* summary.json's config, turned back into assignments, repeats the run exactly. */
static void test_summary_config_repeats_run(void **state)
{
    (void)state;
    char *base = make_tmpdir();
    char a[256], b[256];
    snprintf(a, sizeof a, "%s/a", base);
    snprintf(b, sizeof b, "%s/b", base);
    sf_config c;
    small_config(&c, "run.seed=11");
    assert_int_equal(sf_config_set(&c, "grains.shape=pentagon", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_set(&c, "grains.friction=0.3", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    assert_int_equal(run_into(&c, a, false, NULL), SF_OK);
    char *js = read_file(a, "summary.json", NULL);
    cJSON *s = cJSON_Parse(js);
    cJSON *conf = cJSON_GetObjectItem(s, "config");
    sf_config again;
    sf_config_default(&again);
    int keys = 0;
    for (cJSON *sec = conf->child; sec; sec = sec->next) {
        for (cJSON *k = sec->child; k; k = k->next) {
            char dotted[128], value[64];
            snprintf(dotted, sizeof dotted, "%s.%s", sec->string, k->string);
            if (cJSON_IsString(k))
                snprintf(value, sizeof value, "%s", k->valuestring);
            else if (cJSON_IsBool(k))
                snprintf(value, sizeof value, "%s", cJSON_IsTrue(k) ? "true" : "false");
            else
                snprintf(value, sizeof value, "%.17g", k->valuedouble);
            if (sf_config_set_value(&again, dotted, value, "summary.json", msg, sizeof msg) != SF_OK)
                fail_msg("%s", msg);
            keys++;
        }
    }
    assert_int_equal(keys, sf_config_key_count());
    assert_int_equal(sf_config_resolve(&again, msg, sizeof msg), SF_OK);
    assert_int_equal(run_into(&again, b, false, NULL), SF_OK);
    size_t na, nb;
    char *ea = read_file(a, "exits.csv", &na);
    char *eb = read_file(b, "exits.csv", &nb);
    assert_true(na > 30 && na == nb && memcmp(ea, eb, na) == 0);
    free(ea);
    free(eb);
    cJSON_Delete(s);
    free(js);
    remove_tree(base);
    free(base);
}

static void test_refuses_to_clobber(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    sf_config c;
    small_config(&c, NULL);
    assert_int_equal(run_into(&c, dir, false, NULL), SF_OK);
    char *before = read_file(dir, "summary.json", NULL);
    sf_config c2;
    small_config(&c2, "run.seed=7");
    assert_int_equal(run_into(&c2, dir, false, NULL), SF_ERR_INVALID);
    assert_contains(msg, "already holds a result");
    assert_contains(msg, "--force");
    char *after = read_file(dir, "summary.json", NULL);
    assert_string_equal(before, after);
    free(after);
    /* forced, without snapshots: the old pictures go too, none of the old run is left */
    assert_int_equal(sf_config_set(&c2, "output.snapshots=false", msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c2, msg, sizeof msg), SF_OK);
    assert_true(exists(dir, "snapshot_open.png"));
    assert_int_equal(run_into(&c2, dir, true, NULL), SF_OK);
    assert_false(exists(dir, "snapshot_open.png"));
    assert_false(exists(dir, "snapshot_mid.png"));
    after = read_file(dir, "summary.json", NULL);
    assert_contains(after, "\"seed\":\t7");
    free(before);
    free(after);
    remove_tree(dir);
    free(dir);
}

static void test_bad_input_writes_nothing(void **state)
{
    (void)state;
    char *base = make_tmpdir();
    char dir[256];
    snprintf(dir, sizeof dir, "%s/never", base);
    sf_config c;
    small_config(&c, NULL);
    assert_int_equal(sf_config_set(&c, "silo.aperture=3", msg, sizeof msg), SF_OK);
    /* changed since resolved: refused */
    assert_int_equal(run_into(&c, dir, false, NULL), SF_ERR_INVALID);
    assert_contains(msg, "not resolved");
    assert_false(exists(base, "never"));
    /* an output path that is a file */
    char file[256];
    snprintf(file, sizeof file, "%s/plain", base);
    FILE *f = fopen(file, "w");
    fclose(f);
    small_config(&c, NULL);
    assert_int_equal(run_into(&c, file, false, NULL), SF_ERR_INVALID);
    assert_contains(msg, "not a folder");
    /* a folder that cannot be made, found before the grains are placed */
    char below[300];
    snprintf(below, sizeof below, "%s/sub/out", file);
    assert_int_equal(run_into(&c, below, false, NULL), SF_ERR_INVALID);
    assert_contains(msg, "cannot create the folder");
    remove_tree(base);
    free(base);
}

typedef struct cancel_probe {
    atomic_int *flag;
    int calls;
    int last_out;
    bool monotonic;
    bool saw_discharge;
} cancel_probe;

static void stop_when_flowing(const sf_run_progress *p, void *user)
{
    cancel_probe *cp = user;
    cp->calls++;
    if (p->grains_out < cp->last_out)
        cp->monotonic = false;
    cp->last_out = p->grains_out;
    if (p->phase == SF_PHASE_DISCHARGE)
        cp->saw_discharge = true;
    if (cp->flag && p->grains_out >= 20)
        atomic_store(cp->flag, 1);
}

static void test_cancel_leaves_no_summary(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    sf_config c;
    small_config(&c, NULL);
    atomic_int flag = 0;
    cancel_probe cp = {&flag, 0, 0, true, false};
    sf_run_options o = sf_default_run_options();
    o.out_dir = dir;
    o.cancel = &flag;
    o.progress = stop_when_flowing;
    o.progress_user = &cp;
    o.progress_interval = 0.0; /* every step */
    sf_run_result r;
    assert_int_equal(sf_run(&c, &o, &r, msg, sizeof msg), SF_ERR_INTERRUPTED);
    assert_contains(msg, "interrupted");
    assert_false(exists(dir, "summary.json"));
    assert_false(exists(dir, "exits.csv"));
    assert_true(r.grains_exited >= 20 && r.grains_exited < 135);
    assert_true(cp.monotonic && cp.saw_discharge);
    /* the folder can be used again without force: it holds no result */
    assert_int_equal(run_into(&c, dir, false, NULL), SF_OK);
    remove_tree(dir);
    free(dir);
}

/* A run with a local restart records the avalanches asked for, in avalanches.csv and in the
 * summary, without stopping at the first clog. */
static void test_local_restart_run(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    sf_config c;
    sf_config_default(&c);
    const char *sets[] = {"grains.count=200",        "silo.width=10",         "silo.height=50",
                          "silo.aperture=3",         "protocol.clog_timeout=1",
                          "protocol.restart=local",  "protocol.clogs=3",      "fields.enabled=false",
                          "output.snapshots=false",  "run.seed=4"};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        assert_int_equal(sf_config_set(&c, sets[i], msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    sf_run_result r;
    if (run_into(&c, dir, false, &r) != SF_OK)
        fail_msg("%s", msg);
    assert_int_equal(r.end, SF_END_COMPLETED);
    char *csv = read_file(dir, "avalanches.csv", NULL);
    assert_int_equal(count_lines(csv), 1 + 3);
    assert_true(strncmp(csv, "index,size,start_time,end_time,end,arch_size,arch_aspect_ratio,"
                             "arch_ycm,side_to_side_fraction",
                        88) == 0);
    int total = 0;
    const char *line = strchr(csv, '\n') + 1;
    for (int k = 0; k < 3; k++, line = strchr(line, '\n') + 1) {
        int idx, size;
        assert_int_equal(sscanf(line, "%d,%d,", &idx, &size), 2);
        assert_int_equal(idx, k);
        /* no arch saved (arches.snapshots = 0); disks have no side-to-side contacts */
        assert_non_null(strstr(line, ",clogged,,,,0,"));
        total += size;
    }
    assert_int_equal(total, r.grains_exited);
    sf_run_record rec;
    char path[512];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    assert_int_equal(sf_run_record_read(path, &rec, msg, sizeof msg), SF_OK);
    assert_true(rec.avalanches.present);
    const sf_avalanche_stats st = rec.avalanches.stats;
    assert_int_equal(st.count, 3);
    assert_int_equal(st.clogged, 3);
    assert_int_equal(st.censored, 0);
    assert_true(fabs(st.mean_size - total / 3.0) < 1e-12);
    assert_true(isnan(st.arch_size_mean));
    assert_int_equal(r.avalanches.count, 3);
    sf_run_record_free(&rec);
    free(csv);
    /* --force replaces the result: clogs saved by an earlier run (and a killed writer's
     * temporary of one) go, as they would pass for this run's; a file of the user's stays. */
    char arches[512];
    snprintf(arches, sizeof arches, "%s/arches", dir);
    assert_int_equal(mkdir(arches, 0777), 0);
    const char *stale[] = {"clog_0007.json", "clog_0007.png", ".clog_0003.json.a1b2c3"};
    for (size_t i = 0; i < 3; i++)
        sf_test_write_file(sf_test_path(path, sizeof path, arches, stale[i]), "old");
    sf_test_write_file(sf_test_path(path, sizeof path, arches, "notes.txt"), "mine");
    if (run_into(&c, dir, true, &r) != SF_OK)
        fail_msg("%s", msg);
    for (size_t i = 0; i < 3; i++)
        if (exists(arches, stale[i]))
            fail_msg("arches/%s of the earlier run is still there", stale[i]);
    assert_true(exists(arches, "notes.txt"));
    remove_tree(dir);
    free(dir);
}

static void test_narrow_outlet_clogs(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    sf_config c;
    sf_config_default(&c);
    const char *sets[] = {"grains.count=120", "silo.width=10", "silo.height=40",
                          "silo.aperture=0.8", "protocol.clog_timeout=0.5",
                          "output.snapshot_scale=4"};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        assert_int_equal(sf_config_set(&c, sets[i], msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    sf_run_result r;
    int rc = run_into(&c, dir, false, &r);
    if (rc != SF_OK)
        fail_msg("%s", msg);
    assert_int_equal(r.end, SF_END_CLOGGED);
    assert_int_equal(r.grains_exited, 0);
    assert_int_equal(r.flow.status, SF_FLOW_NOT_MEASURED);
    char *js = read_file(dir, "summary.json", NULL);
    cJSON *s = cJSON_Parse(js);
    assert_string_equal(cJSON_GetObjectItem(s, "status")->valuestring, "clogged");
    cJSON *flow = cJSON_GetObjectItem(s, "flow");
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(flow, "mass_rate")));
    assert_string_equal(cJSON_GetObjectItem(flow, "status")->valuestring, "not_measured");
    /* The window claims no exit that did not happen. */
    cJSON *window = cJSON_GetObjectItem(flow, "window");
    assert_int_equal(cJSON_GetObjectItem(window, "exits")->valueint, 0);
    /* both pictures exist even though the window was never reached */
    assert_true(exists(dir, "snapshot_mid.png"));
    assert_string_equal(cJSON_GetObjectItem(s, "snapshot_mid")->valuestring, "end of run");
    cJSON_Delete(s);
    free(js);
    remove_tree(dir);
    free(dir);
}

/* An observer sees every step, finishes before the summary and can add to it. */
typedef struct counter {
    long steps;
    int begun, opened;
} counter;

static counter g_seen; /* test-only: where the observer reports what it saw */

static int obs_begin(void *user, const sf_run_context *ctx, char *m, size_t len)
{
    (void)m;
    (void)len;
    counter *k = user;
    k->begun++;
    assert_non_null(ctx->silo);
    return SF_OK;
}

static int obs_step(void *user, const sf_run_context *ctx, char *m, size_t len)
{
    (void)m;
    (void)len;
    counter *k = user;
    k->steps++;
    k->opened += ctx->just_opened;
    return SF_OK;
}

/* Fills the record's avalanche slot (as a clogging observer would) with what it counted. */
static int obs_finish(void *user, const sf_run_context *ctx, sf_run_record *record, char *m,
                      size_t len)
{
    (void)m;
    (void)len;
    counter *k = user;
    assert_int_equal(k->steps, sf_silo_steps(ctx->silo));
    record->avalanches.present = true;
    record->avalanches.stats.count = (int)k->steps;
    return SF_OK;
}

static void obs_destroy(void *user)
{
    g_seen = *(counter *)user;
    free(user);
}

static int make_counter(const sf_config *cfg, sf_run_observer *out, char *m, size_t len)
{
    (void)cfg;
    (void)m;
    (void)len;
    memset(out, 0, sizeof *out);
    out->name = "counter";
    out->user = calloc(1, sizeof(counter));
    out->begin = obs_begin;
    out->step = obs_step;
    out->finish = obs_finish;
    out->destroy = obs_destroy;
    return out->user ? SF_OK : SF_ERR_NOMEM;
}

/* A run that clogs inside its measurement window reports the rate of the exits it had there:
 * the same rate as computed from its exits.csv, over a window that claims only those exits. */
static void test_clogged_run_partial_rate(void **state)
{
    (void)state;
    char *dir = sf_test_tmpdir("partial");
    sf_config c;
    sf_config_default(&c);
    const char *sets[] = {"grains.count=300",       "silo.width=12",        "silo.height=60",
                          "silo.aperture=4.5",      "run.seed=2",           "output.snapshots=false",
                          "fields.enabled=false",   "protocol.clog_timeout=1"};
    for (size_t i = 0; i < sizeof sets / sizeof sets[0]; i++)
        assert_int_equal(sf_config_set(&c, sets[i], msg, sizeof msg), SF_OK);
    assert_int_equal(sf_config_resolve(&c, msg, sizeof msg), SF_OK);
    sf_run_result r;
    if (run_into(&c, dir, false, &r) != SF_OK)
        fail_msg("%s", msg);
    const int i0 = 30, i1 = 210; /* 10 % and 70 % of 300 */
    if (r.end != SF_END_CLOGGED || r.grains_exited <= i0 + 10 || r.grains_exited >= i1)
        fail_msg("this run was chosen to clog inside its window; it ended %s after %d exits",
                 sf_end_reason_name(r.end), r.grains_exited);
    char path[512];
    sf_run_record rec;
    assert_int_equal(sf_run_record_read(sf_test_path(path, sizeof path, dir, "summary.json"), &rec,
                                        msg, sizeof msg),
                     SF_OK);
    assert_int_equal(rec.flow.status, SF_FLOW_PARTIAL);
    assert_int_equal(r.flow.status, SF_FLOW_PARTIAL);
    assert_int_equal(rec.flow.rank_start, i0);
    assert_int_equal(rec.flow.rank_end, r.grains_exited);
    assert_int_equal(rec.flow.exits, r.grains_exited - i0);
    assert_non_null(strstr(rec.flow.note, "inside the flow window"));

    /* The rate from exits.csv: exits i0+1 .. n over the times of exits i0 and n. */
    char *csv = sf_test_read_file(sf_test_path(path, sizeof path, dir, "exits.csv"), NULL);
    assert_non_null(csv);
    double *t = calloc((size_t)r.grains_exited, sizeof *t), *m = calloc((size_t)r.grains_exited,
                                                                          sizeof *m);
    assert_true(t && m);
    int n = 0;
    const char *line = strchr(csv, '\n') + 1; /* past the header */
    while (*line && n < r.grains_exited) {
        int grain;
        double x, vx, vy, om;
        assert_int_equal(sscanf(line, "%d,%lf,%lf,%lf,%lf,%lf,%lf", &grain, &t[n], &x, &vx, &vy,
                                &om, &m[n]),
                         7);
        n++;
        line = strchr(line, '\n');
        line = line ? line + 1 : "";
    }
    assert_int_equal(n, r.grains_exited);
    double mass = 0.0;
    for (int k = i0; k < n; k++)
        mass += m[k];
    const double dt = t[n - 1] - t[i0 - 1];
    assert_near(rec.flow.t0, t[i0 - 1], 0.0);
    assert_near(rec.flow.t1, t[n - 1], 0.0);
    assert_near(rec.flow.particle_rate, (n - i0) / dt, 1e-9 * rec.flow.particle_rate);
    assert_near(rec.flow.mass_rate, mass / dt, 1e-9 * rec.flow.mass_rate);
    assert_near(rec.flow.mass, mass, 1e-12 * mass);
    assert_true(rec.flow.particle_rate_stderr > 0.0);
    free(t);
    free(m);
    free(csv);
    sf_run_record_free(&rec);
    sf_test_rmtree(dir);
}

static void test_observer_hook(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    sf_config c;
    small_config(&c, "output.snapshots=false");
    const sf_run_observer_factory extra[] = {make_counter};
    sf_run_options o = sf_default_run_options();
    o.out_dir = dir;
    o.observers = extra;
    o.observer_count = 1;
    sf_run_result r;
    memset(&g_seen, 0, sizeof g_seen);
    assert_int_equal(sf_run(&c, &o, &r, msg, sizeof msg), SF_OK);
    assert_int_equal(g_seen.begun, 1);
    assert_int_equal(g_seen.opened, 1);
    assert_int_equal(g_seen.steps, r.steps);
    char *js = read_file(dir, "summary.json", NULL);
    cJSON *s = cJSON_Parse(js);
    cJSON *av = cJSON_GetObjectItem(s, "avalanches");
    assert_true(cJSON_GetObjectItem(av, "count")->valuedouble == (double)r.steps);
    cJSON_Delete(s);
    free(js);
    assert_false(exists(dir, "snapshot_open.png"));
    remove_tree(dir);
    free(dir);
}

/* A failure while running (here the folder vanishes under the run) is a runtime error, and
 * leaves no summary.json. */
static int vanish_step(void *user, const sf_run_context *ctx, char *m, size_t len)
{
    (void)user;
    (void)m;
    (void)len;
    if (ctx->just_opened)
        remove_tree(ctx->out_dir);
    return SF_OK;
}

static int make_vanisher(const sf_config *cfg, sf_run_observer *out, char *m, size_t len)
{
    (void)cfg;
    (void)m;
    (void)len;
    memset(out, 0, sizeof *out);
    out->name = "vanisher";
    out->step = vanish_step;
    return SF_OK;
}

static void test_runtime_failure_no_summary(void **state)
{
    (void)state;
    char *base = make_tmpdir();
    char dir[256];
    snprintf(dir, sizeof dir, "%s/run", base);
    sf_config c;
    small_config(&c, NULL);
    const sf_run_observer_factory extra[] = {make_vanisher};
    sf_run_options o = sf_default_run_options();
    o.out_dir = dir;
    o.observers = extra;
    o.observer_count = 1;
    int rc = sf_run(&c, &o, NULL, msg, sizeof msg);
    assert_int_equal(rc, SF_ERR_IO);
    assert_contains(msg, dir);
    assert_false(exists(dir, "summary.json"));
    remove_tree(base);
    free(base);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_outputs_agree),
        cmocka_unit_test(test_same_seed_same_exits),
        cmocka_unit_test(test_concurrent_runs_independent),
        cmocka_unit_test(test_summary_config_repeats_run),
        cmocka_unit_test(test_refuses_to_clobber),
        cmocka_unit_test(test_bad_input_writes_nothing),
        cmocka_unit_test(test_cancel_leaves_no_summary),
        cmocka_unit_test(test_narrow_outlet_clogs),
        cmocka_unit_test(test_local_restart_run),
        cmocka_unit_test(test_observer_hook),
        cmocka_unit_test(test_clogged_run_partial_rate),
        cmocka_unit_test(test_runtime_failure_no_summary),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
