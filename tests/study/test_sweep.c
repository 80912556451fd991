/* The sweep runner with a stand-in discharge: skipping, failures, locks, refusals, the table,
 * and a sweep killed mid-way then resumed. */
#include <fcntl.h>
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cjson/cJSON.h>
#include <cmocka.h>

#include "siloflow/status.h"
#include "siloflow/io.h"
#include "sf_test.h"
#include "siloflow/avalanches.h"
#include "siloflow/run_record.h"
#include "siloflow/silo.h"
#include "siloflow/study.h"

static const char *const study_text = "[silo]\nwidth = 10\naperture = 3, 4, 5\n"
                                      "[grains]\ncount = 50\n"
                                      "[sweep]\nrealizations = 4\nbase_seed = 5\n";

/* Deterministic stand-in results of a run. */
static double fake_rate(const sf_config *c)
{
    return c->silo.aperture + (double)(c->silo.seed >> 11) * 0x1.0p-53;
}
static int fake_clogs(const sf_config *c) { return c->silo.aperture == 3.0 && c->silo.seed % 2 == 0; }
static int fake_fails(const sf_config *c)
{
    return c->silo.aperture == 5.0 && c->silo.seed == sf_study_seed(5, 1);
}

typedef struct fake_opts {
    const char *log;  /* every call appends a line here */
    double sleep_s;   /* per run */
} fake_opts;

static int fake_run(const sf_config *c, const char *dir, char *msg, size_t msg_len, void *user)
{
    const fake_opts *fo = user;
    if (fo && fo->log) {
        FILE *f = fopen(fo->log, "a");
        if (f) {
            fprintf(f, "%s\n", dir);
            fclose(f);
        }
    }
    if (fo && fo->sleep_s > 0) {
        struct timespec ts = {0, (long)(fo->sleep_s * 1e9)};
        nanosleep(&ts, NULL);
    }
    if (fake_fails(c)) {
        snprintf(msg, msg_len, "disk full (test)");
        return SF_ERR_IO;
    }
    sf_run_record rec;
    sf_run_record_init(&rec);
    rec.end = fake_clogs(c) ? SF_END_CLOGGED : SF_END_COMPLETED;
    rec.flow.status = fake_clogs(c) ? SF_FLOW_NOT_MEASURED : SF_FLOW_OK;
    double q = fake_rate(c);
    rec.flow.mass_rate = q;
    rec.flow.particle_rate = 10.0 * q;
    rec.flow.mass_rate_dimensionless = 100.0 * q;
    /* The configuration a real run records: enough here to tell the condition. */
    char conf[128];
    snprintf(conf, sizeof conf, "{\"silo\": {\"aperture\": %.17g}}", c->silo.aperture);
    rec.config = cJSON_Parse(conf);
    char path[4096];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    int rc = sf_run_record_write(path, &rec, msg, msg_len);
    sf_run_record_free(&rec);
    return rc;
}

static char *make_dir(void)
{
    char tmpl[] = "/tmp/siloflow-test-sweep-XXXXXX";
    char *d = mkdtemp(tmpl);
    assert_non_null(d);
    return strdup(d);
}

static void remove_dir(char *d)
{
    char cmd[4200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", d);
    assert_int_equal(system(cmd), 0);
    free(d);
}

static int count_lines(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return 0;
    int n = 0, ch;
    while ((ch = fgetc(f)) != EOF)
        n += ch == '\n';
    fclose(f);
    return n;
}

static char *read_all(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    static const size_t cap = 1 << 20;
    char *buf = calloc(cap, 1);
    size_t n = fread(buf, 1, cap - 1, f);
    buf[n] = '\0';
    fclose(f);
    return buf;
}

static sf_study *load(const char *text)
{
    sf_study *st = NULL;
    char msg[4096];
    int rc = sf_study_load_string(text, "s.ini", &st, msg, sizeof msg);
    if (rc)
        print_error("%s\n", msg);
    assert_int_equal(rc, SF_OK);
    return st;
}

static sf_sweep_options options(fake_opts *fo, int jobs)
{
    sf_sweep_options o = sf_default_sweep_options();
    o.jobs = jobs;
    o.run = fake_run;
    o.run_user = fo;
    return o;
}

static void test_failure_skip_and_table(void **state)
{
    (void)state;
    char *dir = make_dir();
    char log[4200];
    snprintf(log, sizeof log, "%s/calls.log", dir);
    fake_opts fo = {log, 0.0};
    sf_study *st = load(study_text);
    sf_sweep_options o = options(&fo, 2);
    sf_sweep_progress p;
    char msg[4096];

    /* One run fails; the other eleven still run. */
    assert_int_equal(sf_sweep(st, dir, &o, &p, msg, sizeof msg), SF_ERR_RUNS_FAILED);
    assert_non_null(strstr(msg, "1 of 12 run(s) failed"));
    assert_int_equal(p.total, 12);
    assert_int_equal(p.ran, 11);
    assert_int_equal(p.failed, 1);
    assert_int_equal(p.skipped, 0);
    assert_int_equal(p.done, 12);
    assert_int_equal(count_lines(log), 12);
    char path[4400];
    snprintf(path, sizeof path, "%s/runs/disk_area_mu0.5_D5_r001/error.txt", dir);
    char *err = read_all(path);
    assert_non_null(err);
    assert_non_null(strstr(err, "disk full (test)"));
    free(err);
    snprintf(path, sizeof path, "%s/runs/disk_area_mu0.5_D5_r001/summary.json", dir);
    assert_int_not_equal(access(path, F_OK), 0);

    /* How far the sweep got, as `paper --draw-only` reads it: 11 complete, 1 failed; a run
     * whose summary.json is gone is neither; an empty folder has none. */
    int complete = -1, failed = -1;
    assert_int_equal(sf_study_count_runs(st, dir, &complete, &failed), SF_OK);
    assert_int_equal(complete, 11);
    assert_int_equal(failed, 1);
    {
        char moved[4400], gone[4400];
        snprintf(gone, sizeof gone, "%s/runs/disk_area_mu0.5_D4_r002/summary.json", dir);
        snprintf(moved, sizeof moved, "%s/summary.json.away", dir);
        assert_int_equal(rename(gone, moved), 0);
        assert_int_equal(sf_study_count_runs(st, dir, &complete, &failed), SF_OK);
        assert_int_equal(complete, 10);
        assert_int_equal(failed, 1);
        assert_int_equal(rename(moved, gone), 0);
        char *empty = make_dir();
        assert_int_equal(sf_study_count_runs(st, empty, &complete, &failed), SF_OK);
        assert_int_equal(complete + failed, 0);
        remove_dir(empty);
        assert_int_equal(sf_study_count_runs(NULL, dir, &complete, &failed), SF_ERR_INVALID);
    }

    /* Expected clogs: realisations of D = 3 with an even seed. */
    int clog3 = 0;
    for (int r = 0; r < 4; r++)
        clog3 += sf_study_seed(5, r) % 2 == 0;
    assert_int_equal(p.clogged, clog3);

    /* The table: means and standard errors over the runs that did not clog. */
    snprintf(path, sizeof path, "%s/table.csv", dir);
    char *table = read_all(path);
    assert_non_null(table);
    assert_non_null(strstr(table, "shape,size_match,friction,aperture,runs,clogged,failed,averaged,"
                                  "mass_rate,mass_rate_stderr,particle_rate,particle_rate_stderr,"
                                  "mass_rate_dimensionless,mass_rate_dimensionless_stderr,"
                                  "outlet_v0,outlet_v0_stderr,outlet_phi0,outlet_phi0_stderr\n"));
    for (int a = 3; a <= 5; a++) {
        double sum = 0, ss = 0, v[4];
        int n = 0, clogged = 0, failed = 0;
        for (int r = 0; r < 4; r++) {
            sf_config c;
            sf_config_default(&c);
            c.silo.aperture = a;
            c.silo.seed = sf_study_seed(5, r);
            if (fake_fails(&c)) {
                failed++;
                continue;
            }
            if (fake_clogs(&c)) {
                clogged++;
                continue;
            }
            v[n++] = fake_rate(&c);
            sum += fake_rate(&c);
        }
        double mean = sum / n;
        for (int i = 0; i < n; i++)
            ss += (v[i] - mean) * (v[i] - mean);
        double se = sqrt(ss / (n - 1) / n);
        char want[512];
        /* The fake runs have no outlet profiles: those columns are empty. */
        snprintf(want, sizeof want,
                 "disk,area,0.5,%d,%d,%d,%d,%d,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,,,,\n",
                 a, 4 - failed, clogged, failed, n, mean, se, 10 * mean, 10 * se, 100 * mean,
                 100 * se);
        if (!strstr(table, want))
            print_error("table lacks row %s in:\n%s", want, table);
        assert_non_null(strstr(table, want));
    }
    free(table);

    /* A config.ini that pins a key which follows another (as files printed before such keys
     * were commented out) to the value it followed is the same configuration: still skipped. */
    snprintf(path, sizeof path, "%s/runs/disk_area_mu0.5_D4_r000/config.ini", dir);
    char *ini = read_all(path);
    assert_non_null(ini);
    char *follow = strstr(ini, "\n;friction = 0.5\n");
    assert_non_null(follow);
    memmove(follow + 1, follow + 2, strlen(follow + 2) + 1);
    FILE *fi = fopen(path, "w");
    fputs(ini, fi);
    fclose(fi);
    free(ini);

    /* Again: complete runs are skipped, the failed one is tried again. */
    assert_int_equal(sf_sweep(st, dir, &o, &p, msg, sizeof msg), SF_ERR_RUNS_FAILED);
    assert_int_equal(p.skipped, 11);
    assert_int_equal(p.ran, 0);
    assert_int_equal(p.failed, 1);
    assert_int_equal(count_lines(log), 13);

    /* One more aperture: only its four runs are new. */
    sf_study *st2 = load("[silo]\nwidth = 10\naperture = 3, 4, 5, 6\n[grains]\ncount = 50\n"
                         "[sweep]\nrealizations = 4\nbase_seed = 5\n");
    assert_int_equal(sf_sweep(st2, dir, &o, &p, msg, sizeof msg), SF_ERR_RUNS_FAILED);
    assert_int_equal(p.total, 16);
    assert_int_equal(p.skipped, 11);
    assert_int_equal(p.ran, 4);
    assert_int_equal(count_lines(log), 13 + 5);
    sf_study_free(st2);

    /* A value that is not in the names changed: refused before anything runs. */
    sf_study *st3 = load("[silo]\nwidth = 10\naperture = 3, 4, 5\n[grains]\ncount = 60\n"
                         "[sweep]\nrealizations = 4\nbase_seed = 5\n");
    assert_int_equal(sf_sweep(st3, dir, &o, &p, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "another configuration"));
    assert_non_null(strstr(msg, "count = 50"));
    assert_int_equal(count_lines(log), 18);
    sf_study_free(st3);

    sf_study_free(st);
    remove_dir(dir);
}

static void test_lock(void **state)
{
    (void)state;
    char *dir = make_dir();
    sf_study *st = load(study_text);
    fake_opts fo = {NULL, 0.0};
    sf_sweep_options o = options(&fo, 2);
    /* Another sweep holds one run. */
    char path[4400];
    snprintf(path, sizeof path, "%s/runs/disk_area_mu0.5_D4_r002", dir);
    char m[256];
    assert_int_equal(sf_make_dirs(path, m, sizeof m), SF_OK);
    strcat(path, "/.lock");
    int fd = open(path, O_RDWR | O_CREAT, 0644);
    assert_true(fd >= 0);
    assert_int_equal(flock(fd, LOCK_EX | LOCK_NB), 0);
    sf_sweep_progress p;
    char msg[1024];
    sf_sweep(st, dir, &o, &p, msg, sizeof msg);
    assert_int_equal(p.busy, 1);
    assert_int_equal(p.ran + p.failed, 11);
    snprintf(path, sizeof path, "%s/runs/disk_area_mu0.5_D4_r002/summary.json", dir);
    assert_int_not_equal(access(path, F_OK), 0);
    close(fd);
    /* Released: the next sweep runs it. */
    sf_sweep(st, dir, &o, &p, msg, sizeof msg);
    assert_int_equal(p.busy, 0);
    assert_int_equal(p.ran, 1);
    assert_int_equal(access(path, F_OK), 0);
    sf_study_free(st);
    remove_dir(dir);
}

/* A sweep in its own process group, killed with SIGKILL once a few runs are complete. */
static void test_kill_and_resume(void **state)
{
    (void)state;
    const char *text = "[silo]\nwidth = 10\naperture = 3, 4, 6, 7\n[grains]\ncount = 50\n"
                       "[sweep]\nrealizations = 5\nbase_seed = 11\n";
    char *killed = make_dir(), *whole = make_dir();
    sf_study *st = load(text);
    /* Slow enough that a loaded machine cannot finish all 20 runs between two polls. */
    fake_opts slow = {NULL, 0.2};
    sf_sweep_options o = options(&slow, 2);

    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        setpgid(0, 0);
        char msg[1024];
        sf_sweep(st, killed, &o, NULL, msg, sizeof msg);
        _exit(0);
    }
    setpgid(pid, pid);
    /* Wait for at least 4 complete runs, then kill the sweep and its workers at once. */
    int complete = 0;
    for (int tries = 0; tries < 3000 && complete < 4; tries++) {
        struct timespec ts = {0, 10 * 1000 * 1000};
        nanosleep(&ts, NULL);
        complete = 0;
        for (int i = 0; i < sf_study_run_count(st); i++) {
            sf_study_run r;
            sf_study_run_at(st, i, &r);
            char path[4400];
            snprintf(path, sizeof path, "%s/runs/%s/summary.json", killed, r.name);
            complete += access(path, F_OK) == 0;
        }
    }
    assert_true(complete >= 4);
    assert_int_equal(kill(-pid, SIGKILL), 0);
    int ws;
    assert_int_equal(waitpid(pid, &ws, 0), pid);
    assert_true(WIFSIGNALED(ws));
    /* Reap nothing else: the workers were children of the killed sweep. They die with it, but
     * their run locks are only released once the kernel has torn them down, which can come
     * after waitpid returns for their parent: wait (bounded) until the group is gone, or a
     * resumed sweep would rightly leave a still-locked run to its dying owner. */
    for (int tries = 0; tries < 500 && kill(-pid, 0) == 0; tries++) {
        struct timespec ts = {0, 10 * 1000 * 1000};
        nanosleep(&ts, NULL);
    }
    assert_true(complete < sf_study_run_count(st));

    sf_sweep_progress p;
    char msg[1024];
    fake_opts fast = {NULL, 0.0};
    o.run_user = &fast;
    assert_int_equal(sf_sweep(st, killed, &o, &p, msg, sizeof msg), SF_OK);
    assert_true(p.skipped >= 4);
    assert_int_equal(p.busy, 0);
    assert_int_equal(p.skipped + p.ran, p.total);
    assert_int_equal(sf_sweep(st, whole, &o, &p, msg, sizeof msg), SF_OK);
    assert_int_equal(p.ran, p.total);

    char a[4400], b[4400];
    snprintf(a, sizeof a, "%s/table.csv", killed);
    snprintf(b, sizeof b, "%s/table.csv", whole);
    char *ta = read_all(a), *tb = read_all(b);
    assert_non_null(ta);
    assert_non_null(tb);
    assert_string_equal(ta, tb);
    assert_non_null(strstr(ta, "disk,area,0.5,7,5,0,0,5,"));
    free(ta);
    free(tb);
    sf_study_free(st);
    remove_dir(killed);
    remove_dir(whole);
}

static void test_table_rebuild(void **state)
{
    (void)state;
    char *dir = make_dir();
    sf_study *st = load(study_text);
    fake_opts fo = {NULL, 0.0};
    sf_sweep_options o = options(&fo, 1);
    sf_sweep_progress p;
    char msg[1024];
    sf_sweep(st, dir, &o, &p, msg, sizeof msg);
    char path[4400];
    snprintf(path, sizeof path, "%s/table.csv", dir);
    char *before = read_all(path);
    assert_int_equal(unlink(path), 0);
    int rows = 0;
    assert_int_equal(sf_study_table(dir, &rows, msg, sizeof msg), SF_OK);
    assert_int_equal(rows, 3);
    char *after = read_all(path);
    assert_string_equal(before, after);
    free(before);
    free(after);
    /* Folders with the same configuration (same seed) count once. */
    char cmd[9000];
    snprintf(cmd, sizeof cmd, "cp -r '%s/runs/disk_area_mu0.5_D4_r000' '%s/runs/copy'", dir, dir);
    assert_int_equal(system(cmd), 0);
    assert_int_equal(sf_study_table(dir, &rows, msg, sizeof msg), SF_OK);
    after = read_all(path);
    assert_non_null(strstr(after, "disk,area,0.5,4,4,"));
    free(after);
    sf_study_free(st);
    remove_dir(dir);
}

/* Runs whose files are broken are named and counted as failed, never dropped in silence; keys
 * of `varied` that need quoting are quoted in the header. */
static void test_table_broken_runs(void **state)
{
    (void)state;
    char *dir = make_dir();
    sf_study *st = load(study_text);
    fake_opts fo = {NULL, 0.0};
    sf_sweep_options o = options(&fo, 1);
    sf_sweep_progress p;
    char msg[1024], path[4400];
    sf_sweep(st, dir, &o, &p, msg, sizeof msg);
    snprintf(path, sizeof path, "%s/table.csv", dir);
    char *before = read_all(path);
    assert_non_null(strstr(before, "\ndisk,area,0.5,4,4,0,0,4,"));
    assert_non_null(strstr(before, "\ndisk,area,0.5,5,3,0,1,3,"));
    free(before);
#define RUN_FILE(run, file) (snprintf(path, sizeof path, "%s/runs/%s/%s", dir, run, file), path)
    /* D = 4: a truncated summary, a lost study.json, a corrupt config.ini (the condition then
     * comes from the configuration in summary.json). */
    char *text = read_all(RUN_FILE("disk_area_mu0.5_D4_r000", "summary.json"));
    text[strlen(text) / 3] = '\0';
    sf_test_write_file(path, text);
    free(text);
    assert_int_equal(unlink(RUN_FILE("disk_area_mu0.5_D4_r001", "study.json")), 0);
    sf_test_write_file(RUN_FILE("disk_area_mu0.5_D4_r002", "config.ini"), "[grains]\ncount = many\n");
    /* D = 5: both config.ini and summary.json broken: the condition is unknown. */
    sf_test_write_file(RUN_FILE("disk_area_mu0.5_D5_r000", "config.ini"), "garbage\n");
    sf_test_write_file(RUN_FILE("disk_area_mu0.5_D5_r000", "summary.json"), "{\"status\": ");
    /* A varied key that needs quoting. */
    sf_test_write_file(RUN_FILE("disk_area_mu0.5_D3_r000", "study.json"),
                       "{\"varied\": [\"a,\\\"b\"]}");
#undef RUN_FILE
    sf_table_report rep;
    assert_int_equal(sf_study_table_report(dir, &rep, msg, sizeof msg), SF_OK);
    assert_int_equal(rep.rows, 3);
    assert_int_equal(rep.problem_runs, 4);
    assert_non_null(rep.problems);
    assert_non_null(strstr(rep.problems, "runs/disk_area_mu0.5_D4_r000: summary.json"));
    assert_non_null(strstr(rep.problems, "runs/disk_area_mu0.5_D4_r001: study.json is missing"));
    assert_non_null(strstr(rep.problems, "runs/disk_area_mu0.5_D4_r002: config.ini"));
    assert_non_null(strstr(rep.problems, "runs/disk_area_mu0.5_D5_r000: "));
    assert_non_null(strstr(rep.problems, "in no row"));
    sf_table_report_free(&rep);
    snprintf(path, sizeof path, "%s/table.csv", dir);
    char *after = read_all(path);
    if (!strstr(after, "shape,size_match,friction,aperture,\"a,\"\"b\",runs,"))
        fail_msg("header not quoted:\n%s", after);
    assert_non_null(strstr(after, "\ndisk,area,0.5,4,,1,0,3,1,"));
    assert_non_null(strstr(after, "\ndisk,area,0.5,5,,2,0,1,2,"));
    free(after);
    sf_study_free(st);
    remove_dir(dir);
}

/* A stand-in run with a local restart: realisation 0 records a clog at 10 and a time limit at
 * 20 grains, realisation 1 a clog at 60, in avalanches.csv and summary.json as a run does. */
static int fake_restart_run(const sf_config *c, const char *dir, char *msg, size_t msg_len,
                            void *user)
{
    (void)user;
    sf_avalanche a[2] = {{.size = 10, .end = SF_AVALANCHE_CLOGGED},
                         {.size = 20, .end = SF_AVALANCHE_TIME_LIMIT}};
    int n = 2;
    if (c->silo.seed != sf_study_seed(5, 0)) {
        a[0].size = 60;
        n = 1;
    }
    char path[4096];
    snprintf(path, sizeof path, "%s/avalanches.csv", dir);
    int rc = sf_csv_write_avalanches(path, a, NULL, n, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_run_record rec;
    sf_run_record_init(&rec);
    rec.end = SF_END_COMPLETED;
    rec.avalanches.present = true;
    sf_avalanche_stats_of(a, NULL, n, &rec.avalanches.stats);
    rec.config = cJSON_Parse("{\"silo\": {\"aperture\": 3}}");
    snprintf(path, sizeof path, "%s/summary.json", dir);
    rc = sf_run_record_write(path, &rec, msg, msg_len);
    sf_run_record_free(&rec);
    return rc;
}

/* table.csv pools the avalanches of a condition by the estimators of summary.json over all its
 * runs' avalanches: Kaplan-Meier J50 with its Greenwood error, censored avalanches at risk up to
 * their sizes. Pooled sizes 10 (clogged), 20 (time limit), 60 (clogged): S = 1 - 1/3 below 50,
 * J50 = 1/3 +- (2/3) sqrt(1 / (3 * 2)); mean of the clogged 35 +- 25. A run whose avalanches.csv
 * is lost counts as failed. */
static void test_table_avalanches(void **state)
{
    (void)state;
    char *dir = make_dir();
    sf_study *st = load("[silo]\nwidth = 10\naperture = 3\n[grains]\ncount = 50\n"
                        "[protocol]\nrestart = local\n[sweep]\nrealizations = 2\nbase_seed = 5\n");
    sf_sweep_options o = sf_default_sweep_options();
    o.jobs = 1;
    o.run = fake_restart_run;
    sf_sweep_progress p;
    char msg[1024], path[4400];
    assert_int_equal(sf_sweep(st, dir, &o, &p, msg, sizeof msg), SF_OK);
    snprintf(path, sizeof path, "%s/table.csv", dir);
    char *text = read_all(path);
    assert_non_null(text);
    const char *head = "avalanches,mean_avalanche,mean_avalanche_stderr,J50,J50_stderr,arch_size,"
                       "side_to_side\n";
    const char *h = strstr(text, head);
    if (!h)
        fail_msg("no avalanche columns:\n%s", text);
    /* the row's last seven fields */
    const char *row = h + strlen(head);
    int commas = 0;
    for (const char *q = row; *q && *q != '\n'; q++)
        commas += *q == ',';
    const char *f = row;
    for (int k = 0; k < commas - 6; k++)
        f = strchr(f, ',') + 1;
    int count;
    double mean, mean_se, j50, j50_se;
    assert_int_equal(sscanf(f, "%d,%lf,%lf,%lf,%lf,", &count, &mean, &mean_se, &j50, &j50_se), 5);
    assert_int_equal(count, 3);
    assert_near(mean, 35.0, 1e-9);
    assert_near(mean_se, 25.0, 1e-9);
    assert_near(j50, 1.0 / 3.0, 1e-9);
    assert_near(j50_se, (2.0 / 3.0) * sqrt(1.0 / 6.0), 1e-9);
    free(text);
    snprintf(path, sizeof path, "%s/runs/disk_area_mu0.5_D3_r001/avalanches.csv", dir);
    assert_int_equal(unlink(path), 0);
    sf_table_report rep;
    assert_int_equal(sf_study_table_report(dir, &rep, msg, sizeof msg), SF_OK);
    assert_int_equal(rep.problem_runs, 1);
    assert_non_null(strstr(rep.problems, "runs/disk_area_mu0.5_D3_r001: avalanches.csv"));
    sf_table_report_free(&rep);
    sf_study_free(st);
    remove_dir(dir);
}

static void test_slurm_script(void **state)
{
    (void)state;
    char *dir = make_dir();
    sf_slurm_options so = {0};
    so.siloflow = "/opt/silo flow/siloflow";
    so.study_path = "/data/it's.ini";
    so.dir = dir;
    so.tasks = 7;
    so.cpus_per_task = 2;
    so.time_limit = "01:00:00";
    char script[4400], msg[512];
    assert_int_equal(sf_study_slurm_script(&so, script, sizeof script, msg, sizeof msg), SF_OK);
    char *text = read_all(script);
    assert_non_null(text);
    assert_non_null(strstr(text, "#SBATCH --array=0-6\n"));
    assert_non_null(strstr(text, "#SBATCH --cpus-per-task=2\n"));
    assert_non_null(strstr(text, "#SBATCH --time=01:00:00\n"));
    assert_null(strstr(text, "--partition"));
    /* Paths quoted for the shell, a quote inside included. */
    assert_non_null(strstr(text, "exec '/opt/silo flow/siloflow' sweep '/data/it'\\''s.ini' --out '"));
    assert_non_null(strstr(text, "--task \"$SLURM_ARRAY_TASK_ID\" --tasks 7 -j 2"));
    free(text);
    so.dir = "relative/dir";
    assert_int_equal(sf_study_slurm_script(&so, script, sizeof script, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "absolute"));
    remove_dir(dir);
}

/* Settling once per packing group and forking each aperture's run from it gives exactly the
 * outputs of independent runs: the closed base does not depend on the aperture. */
static void test_packing_reuse_exact(void **state)
{
    (void)state;
    const char *base = "[silo]\nwidth = 8\nheight = 30\naperture = 3.5, 4.5, 5.5\n"
                       "[grains]\ncount = 120\n[output]\nsnapshots = true\n"
                       "[sweep]\nrealizations = 2\nbase_seed = 4\n";
    char text[1024];
    snprintf(text, sizeof text, "%sreuse_packing = false\n", base);
    sf_study *shared = load(base), *fresh = load(text);
    assert_true(sf_study_reuses_packing(shared));
    assert_false(sf_study_reuses_packing(fresh));
    /* Groups: the three apertures of one realisation. */
    sf_study_run r0, r1;
    sf_study_run_at(shared, 0, &r0); /* D3.5 r000 */
    sf_study_run_at(shared, 4, &r1); /* D5.5 r000 */
    assert_int_equal(r1.realization, 0);
    assert_true(sf_study_group_of(shared, 0) == sf_study_group_of(shared, 4));
    assert_true(sf_study_group_of(shared, 0) != sf_study_group_of(shared, 1));
    assert_int_equal(sf_study_task_of(shared, 0, 2), sf_study_task_of(shared, 4, 2));

    char *a = make_dir(), *b = make_dir();
    sf_sweep_options o = sf_default_sweep_options();
    o.jobs = 2;
    sf_sweep_progress p;
    char msg[2048];
    int rc = sf_sweep(shared, a, &o, &p, msg, sizeof msg);
    if (rc)
        print_error("%s\n", msg);
    assert_int_equal(rc, SF_OK);
    assert_int_equal(p.ran, 6);
    assert_int_equal(sf_sweep(fresh, b, &o, &p, msg, sizeof msg), SF_OK);
    const char *files[] = {"exits.csv", "snapshot_open.png", "snapshot_mid.png"};
    for (int i = 0; i < sf_study_run_count(shared); i++) {
        sf_study_run r;
        sf_study_run_at(shared, i, &r);
        for (int f = 0; f < 3; f++) {
            char pa[4400], pb[4400];
            snprintf(pa, sizeof pa, "%s/runs/%s/%s", a, r.name, files[f]);
            snprintf(pb, sizeof pb, "%s/runs/%s/%s", b, r.name, files[f]);
            char cmd[9000];
            snprintf(cmd, sizeof cmd, "cmp -s '%s' '%s'", pa, pb);
            if (system(cmd) != 0)
                print_error("%s differs between shared and fresh settling\n", pa);
            assert_int_equal(system(cmd), 0);
        }
    }
    char ta[4400], tb[4400];
    snprintf(ta, sizeof ta, "%s/table.csv", a);
    snprintf(tb, sizeof tb, "%s/table.csv", b);
    char *xa = read_all(ta), *xb = read_all(tb);
    assert_string_equal(xa, xb);
    free(xa);
    free(xb);
    sf_study_free(shared);
    sf_study_free(fresh);
    remove_dir(a);
    remove_dir(b);
}

/* The silo side of it: holding, changing the aperture only before opening. */
static void test_hold_and_aperture(void **state)
{
    (void)state;
    sf_silo_def def = sf_default_silo_def();
    def.grain_count = 60;
    def.width = 8;
    def.height = 20;
    def.aperture = 4;
    sf_silo *s = NULL;
    char msg[512];
    assert_int_equal(sf_silo_create(&def, &s, msg, sizeof msg), SF_OK);
    sf_silo_hold_open(s, true);
    int steps = 0;
    while (!sf_silo_held(s) && steps < 100000) {
        assert_int_equal(sf_silo_step(s), SF_OK);
        steps++;
    }
    assert_true(sf_silo_held(s));
    assert_int_equal(sf_silo_phase(s), SF_PHASE_SETTLE);
    assert_int_equal(sf_silo_set_aperture(s, 9.0), SF_ERR_INVALID); /* wider than allowed */
    assert_int_equal(sf_silo_set_aperture(s, 5.0), SF_OK);
    double xl, xr;
    sf_silo_outlet(s, &xl, &xr);
    assert_true(xl == -2.5 && xr == 2.5);
    /* The held opening happens at the next step. */
    assert_int_equal(sf_silo_step(s), SF_OK);
    assert_int_equal(sf_silo_phase(s), SF_PHASE_DISCHARGE);
    assert_false(sf_silo_held(s));
    assert_true(sf_silo_open_time(s) == (double)(steps)*sf_silo_dt(s));
    assert_int_equal(sf_silo_set_aperture(s, 4.0), SF_ERR_INVALID);
    sf_silo_destroy(s);
}

/* siloflow fit's path: a table with two series from known laws, one unusable. */
static void test_fit_table(void **state)
{
    (void)state;
    char *dir = make_dir();
    char path[4400];
    snprintf(path, sizeof path, "%s/table.csv", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "shape,size_match,friction,aperture,runs,clogged,failed,averaged,mass_rate,"
               "mass_rate_stderr,particle_rate,particle_rate_stderr,mass_rate_dimensionless,"
               "mass_rate_dimensionless_stderr\n");
    const double C[2] = {0.92, 0.70}, k[2] = {2.01, 2.30};
    const char *shape[2] = {"disk", "triangle"};
    for (int sidx = 0; sidx < 2; sidx++)
        for (int D = 4; D <= 12; D += 2) {
            double q = C[sidx] * pow(D - k[sidx], 1.5);
            fprintf(f, "%s,area,0.5,%d,15,0,0,15,,,,,%.10g,%.10g\n", shape[sidx], D, q, 0.02 * q);
        }
    fprintf(f, "square,area,0.5,4,15,15,0,0,,,,,,\n");
    fclose(f);
    char *csv = NULL, msg[512];
    int series = 0;
    assert_int_equal(sf_study_fit_table(path, NULL, &csv, &series, msg, sizeof msg), SF_OK);
    assert_int_equal(series, 3);
    assert_non_null(strstr(csv, "shape,size_match,friction,model,points,apertures,C,C_stderr,k,"
                                "k_stderr,exponent,exponent_stderr,correlation,chi2_dof,dof,error\n"));
    /* Exact data: the known parameters come back, chi2 is 0. */
    double c, cs, kk, ks;
    const char *row = strstr(csv, "triangle,area,0.5,beverloo,5,4;6;8;10;12,");
    assert_non_null(row);
    assert_int_equal(sscanf(row + strlen("triangle,area,0.5,beverloo,5,4;6;8;10;12,"),
                            "%lf,%lf,%lf,%lf", &c, &cs, &kk, &ks),
                     4);
    assert_true(fabs(c - 0.70) < 1e-6 && fabs(kk - 2.30) < 1e-6 && cs > 0 && ks > 0);
    assert_non_null(strstr(csv, "disk,area,0.5,free_exponent,5,"));
    assert_non_null(strstr(csv, "square,area,0.5,beverloo,0,,,,,,,,,,,beverloo fit: 0 points"));
    free(csv);
    /* A table without the rate column is refused by name. */
    f = fopen(path, "w");
    fprintf(f, "shape,size_match,friction,aperture\ndisk,area,0.5,4\n");
    fclose(f);
    assert_int_equal(sf_study_fit_table(path, NULL, &csv, &series, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "mass_rate_dimensionless"));
    remove_dir(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_failure_skip_and_table),
        cmocka_unit_test(test_lock),
        cmocka_unit_test(test_kill_and_resume),
        cmocka_unit_test(test_table_rebuild),
        cmocka_unit_test(test_table_broken_runs),
        cmocka_unit_test(test_table_avalanches),
        cmocka_unit_test(test_slurm_script),
        cmocka_unit_test(test_packing_reuse_exact),
        cmocka_unit_test(test_hold_and_aperture),
        cmocka_unit_test(test_fit_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
