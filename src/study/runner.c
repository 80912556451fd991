/* The sweep runner: forked workers, one locked run folder each, resumable. */
#define _GNU_SOURCE /* pipe2 */
#include "siloflow/study.h"

#include <cjson/cJSON.h>
#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <poll.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "siloflow/status.h"
#include "siloflow/io.h"
#include "siloflow/run.h"
#include "siloflow/silo.h"
#include "study_internal.h"

/* A run folder's config.ini (old) holds the configuration cfg (printed as ini): the same text,
 * or text of another printing of the same values (a file written before keys that follow
 * another were printed commented out pins them to the value they followed). */
static int same_config(const char *ini, const char *old, const sf_config *cfg)
{
    if (sf_study_config_hash(ini) == sf_study_config_hash(old))
        return 1;
    sf_config prev;
    sf_config_default(&prev);
    char m[512];
    if (sf_config_load_string(&prev, old, "config.ini", m, sizeof m) != SF_OK ||
        sf_config_resolve(&prev, m, sizeof m) != SF_OK)
        return 0;
    return sf_config_same_values(&prev, cfg);
}


sf_sweep_options sf_default_sweep_options(void)
{
    sf_sweep_options o;
    memset(&o, 0, sizeof o);
    long n = sysconf(_SC_NPROCESSORS_ONLN);
    o.jobs = n > 0 ? (int)n : 1;
    o.task = 0;
    o.tasks = 1;
    return o;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Status of a complete run ("completed", "clogged", "time_limit"), or "" when the folder holds
 * no valid summary.json. */
static void summary_status(const char *run_dir, char *status, size_t len)
{
    char path[4096];
    status[0] = '\0';
    if (sf_path_join(path, sizeof path, run_dir, "summary.json") != SF_OK)
        return;
    sf_run_record rec;
    if (sf_run_record_read(path, &rec, NULL, 0) != SF_OK)
        return;
    snprintf(status, len, "%s", sf_end_reason_name(rec.end));
    sf_run_record_free(&rec);
}

int sf_study_count_runs(const sf_study *study, const char *dir, int *complete, int *failed)
{
    if (!study || !dir || !complete || !failed)
        return SF_ERR_INVALID;
    *complete = *failed = 0;
    const int n = sf_study_run_count(study);
    for (int i = 0; i < n; i++) {
        sf_study_run run;
        char runs[4096], run_dir[4096], path[4096], status[32];
        if (sf_study_run_at(study, i, &run) != SF_OK ||
            sf_path_join(runs, sizeof runs, dir, "runs") != SF_OK ||
            sf_path_join(run_dir, sizeof run_dir, runs, run.name) != SF_OK)
            continue;
        summary_status(run_dir, status, sizeof status);
        if (status[0]) {
            (*complete)++;
            continue;
        }
        struct stat st;
        if (sf_path_join(path, sizeof path, run_dir, "error.txt") == SF_OK &&
            stat(path, &st) == 0)
            (*failed)++;
    }
    return SF_OK;
}

/* The first key=value line where two configurations differ, for the refusal message. */
static void first_difference(const char *a, const char *b, char *out, size_t len)
{
    snprintf(out, len, "(no single line differs)");
    const char *pa = a, *pb = b;
    for (;;) {
        while (pa && (*pa == '#' || *pa == ';' || *pa == '\n')) {
            const char *e = strchr(pa, '\n');
            pa = e ? e + 1 : NULL;
        }
        while (pb && (*pb == '#' || *pb == ';' || *pb == '\n')) {
            const char *e = strchr(pb, '\n');
            pb = e ? e + 1 : NULL;
        }
        if (!pa || !pb || !*pa || !*pb)
            return;
        const char *ea = strchr(pa, '\n'), *eb = strchr(pb, '\n');
        size_t na = ea ? (size_t)(ea - pa) : strlen(pa), nb = eb ? (size_t)(eb - pb) : strlen(pb);
        if (na != nb || memcmp(pa, pb, na) != 0) {
            snprintf(out, len, "'%.*s' there, '%.*s' now", (int)na, pa, (int)nb, pb);
            return;
        }
        pa = ea ? ea + 1 : NULL;
        pb = eb ? eb + 1 : NULL;
    }
}

typedef struct slot {
    pid_t pid;
    int *runs;       /* study run indices of the worker */
    char *counted;   /* runs[i] already counted (its end reported by the worker) */
    int count;
    int fd;          /* read end of a group worker's reports, or -1 */
    double started;  /* s */
} slot;

typedef struct sweep_state {
    const sf_study *st;
    const char *dir;
    const sf_sweep_options *o;
    sf_sweep_progress p;
    double t0;
    double first_launch;
    int finished_here; /* runs this sweep ran to an end (success or failure) */
} sweep_state;

static void report(sweep_state *s)
{
    s->p.elapsed = now_s() - s->t0;
    int left = s->p.total - s->p.done - s->p.busy;
    if (left <= 0) {
        s->p.eta = 0.0;
    } else if (s->finished_here > 0) {
        double rate = s->finished_here / (now_s() - s->first_launch);
        s->p.eta = left / rate;
    } else {
        s->p.eta = -1.0;
    }
    if (s->o->progress)
        s->o->progress(&s->p, s->o->progress_user);
}

static void write_error(const char *run_dir, const char *text)
{
    char path[4096], m[256];
    if (sf_path_join(path, sizeof path, run_dir, "error.txt") != SF_OK)
        return;
    size_t n = strlen(text);
    char *buf = malloc(n + 2);
    if (!buf)
        return;
    memcpy(buf, text, n);
    buf[n] = '\n';
    buf[n + 1] = '\0';
    sf_atomic_write(path, buf, n + 1, m, sizeof m);
    free(buf);
}

/* Writes config.ini and study.json for a run about to start. */
static int write_records(const sf_study *st, const sf_study_run *run, const char *run_dir,
                         const char *ini, char *msg, size_t msg_len)
{
    /* The sweep's own files in a run's folder; the run layer clears the temporaries of its
     * outputs when the run starts. The caller holds the folder's lock. */
    static const char *const records[] = {"config.ini", "study.json", "error.txt", NULL};
    int rc = sf_atomic_clear_leftovers(run_dir, records, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    char path[4096];
    rc = sf_path_join(path, sizeof path, run_dir, "config.ini");
    if (rc == SF_OK)
        rc = sf_atomic_write(path, ini, strlen(ini), msg, msg_len);
    if (rc)
        return rc;
    cJSON *root = cJSON_CreateObject();
    char seed[32], hash[32];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)run->seed);
    snprintf(hash, sizeof hash, "%016llx", (unsigned long long)sf_study_config_hash(ini));
    cJSON_AddStringToObject(root, "name", run->name);
    cJSON_AddNumberToObject(root, "realization", run->realization);
    /* As text: a 64-bit seed does not survive a JSON number (a double). */
    cJSON_AddStringToObject(root, "seed", seed);
    cJSON_AddStringToObject(root, "base_seed_rule", "splitmix64(base_seed, realization + 1)");
    char base[32];
    snprintf(base, sizeof base, "%llu", (unsigned long long)st->base_seed);
    cJSON_AddStringToObject(root, "base_seed", base);
    cJSON_AddStringToObject(root, "study", st->path);
    cJSON_AddStringToObject(root, "config_hash", hash);
    cJSON *varied = cJSON_AddArrayToObject(root, "varied");
    cJSON *values = cJSON_AddObjectToObject(root, "values");
    for (int a = 0; a < st->axis_count; a++) {
        const sf_study_axis *ax = &st->axes[a];
        const char *v = ax->values[sf_study_value_index(st, run->condition, a)];
        cJSON_AddStringToObject(values, ax->key, v);
        if (ax->count > 1)
            cJSON_AddItemToArray(varied, cJSON_CreateString(ax->key));
    }
    rc = sf_path_join(path, sizeof path, run_dir, "study.json");
    if (rc == SF_OK)
        rc = sf_json_write(path, root, msg, msg_len);
    cJSON_Delete(root);
    return rc;
}

static int cmp_key(const void *a, const void *b)
{
    const long *x = a, *y = b;
    if (x[0] != y[0])
        return x[0] < y[0] ? -1 : 1;
    return (x[1] > y[1]) - (x[1] < y[1]);
}

/* Locks a run's folder and writes its records. Returns the lock's descriptor, or -1 when the
 * run is not to be started (busy, complete meanwhile, or failed to prepare: counted here). */
static int prepare_run(sweep_state *s, const char *runs_dir, int index)
{
    sf_study_run run;
    sf_study_run_at(s->st, index, &run);
    char run_dir[4096];
    sf_path_join(run_dir, sizeof run_dir, runs_dir, run.name);
    char m[2048];
    if (sf_make_dirs(run_dir, m, sizeof m) != SF_OK) {
        s->p.failed++;
        s->p.done++;
        s->finished_here++;
        return -1;
    }
    char lock_path[4200];
    snprintf(lock_path, sizeof lock_path, "%s/.lock", run_dir);
    int fd = open(lock_path, O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0 || flock(fd, LOCK_EX | LOCK_NB) != 0) {
        if (fd >= 0)
            close(fd);
        s->p.busy++;
        report(s);
        return -1;
    }
    /* Another sweep may have finished it between the scan and the lock. */
    char status[32];
    summary_status(run_dir, status, sizeof status);
    if (status[0]) {
        close(fd);
        s->p.skipped++;
        s->p.done++;
        s->p.clogged += strcmp(status, "clogged") == 0;
        report(s);
        return -1;
    }
    sf_config cfg;
    char *ini = NULL;
    int rc = sf_study_run_config(s->st, &run, &cfg, m, sizeof m);
    if (rc == SF_OK) {
        ini = sf_config_to_ini(&cfg);
        rc = ini ? write_records(s->st, &run, run_dir, ini, m, sizeof m) : SF_ERR_NOMEM;
    }
    free(ini);
    if (rc != SF_OK) {
        write_error(run_dir, m);
        close(fd);
        s->p.failed++;
        s->p.done++;
        s->finished_here++;
        report(s);
        return -1;
    }
    char err_path[4200];
    snprintf(err_path, sizeof err_path, "%s/error.txt", run_dir);
    unlink(err_path);
    return fd;
}

/* Counts a run of a worker that ended with wstatus. */
static void account(sweep_state *s, const char *runs_dir, int index, int wstatus,
                    int *interrupted)
{
    sf_study_run run;
    sf_study_run_at(s->st, index, &run);
    char run_dir[4096];
    sf_path_join(run_dir, sizeof run_dir, runs_dir, run.name);
    char status[32];
    summary_status(run_dir, status, sizeof status);
    if (status[0]) {
        s->p.ran++;
        s->p.done++;
        s->p.clogged += strcmp(status, "clogged") == 0;
        s->finished_here++;
        return;
    }
    if (WIFSIGNALED(wstatus) && s->o->stop && *s->o->stop) {
        (*interrupted)++;
        return;
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/error.txt", run_dir);
    if (access(path, F_OK) != 0) {
        char text[160];
        if (WIFSIGNALED(wstatus))
            snprintf(text, sizeof text, "the worker was killed by signal %d (%s)",
                     WTERMSIG(wstatus), strsignal(WTERMSIG(wstatus)));
        else if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == 0)
            snprintf(text, sizeof text, "the run ended without writing summary.json");
        else
            snprintf(text, sizeof text, "the worker exited with status %d",
                     WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1);
        write_error(run_dir, text);
    }
    s->p.failed++;
    s->p.done++;
    s->finished_here++;
}

static void error_to_all(const sf_study *st, const char *runs_dir, const int *runs, int count,
                         const char *text)
{
    for (int i = 0; i < count; i++) {
        sf_study_run run;
        sf_study_run_at(st, runs[i], &run);
        char run_dir[4096];
        sf_path_join(run_dir, sizeof run_dir, runs_dir, run.name);
        write_error(run_dir, text);
    }
}

/* A group worker's run in flight (0: none), for its signal handler to stop it. */
static volatile sig_atomic_t g_group_child = 0;
static volatile sig_atomic_t g_group_stop = 0;

/* SIGINT or SIGTERM in a group worker: a run in flight gets the signal and is waited for (its
 * summary.json never comes); with none in flight (settling, between runs) the worker dies at
 * once, as it would by default. Only async-signal-safe calls. */
static void group_on_signal(int sig)
{
    const pid_t child = (pid_t)g_group_child;
    g_group_stop = sig;
    if (child > 0) {
        kill(child, sig);
        return;
    }
    signal(sig, SIG_DFL);
    raise(sig);
}

static void block_stop_signals(int how)
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigprocmask(how, &set, NULL);
}

/* Dies by signal sig (the default action), so whoever waits sees how it ended. */
static void die_by(int sig)
{
    signal(sig, SIG_DFL);
    block_stop_signals(SIG_UNBLOCK);
    raise(sig);
    _exit(128 + sig);
}

/* A process the sweep forked ends with its parent: should the parent die without stopping it
 * (SIGKILL), sig reaches it (Linux's parent-death signal). */
static void end_with_parent(pid_t parent, int sig)
{
    prctl(PR_SET_PDEATHSIG, sig);
    if (getppid() != parent) /* the parent died before the line above */
        _exit(128 + sig);
}

/* Tells the sweep that run `pos` of the worker's group ended with wait status ws, so the
 * progress counts it now rather than when the whole group ends. */
static void tell_parent(int fd, int pos, int ws)
{
    const int msg[2] = {pos, ws};
    if (fd >= 0) /* 8 bytes, below PIPE_BUF: written whole or not at all */
        while (write(fd, msg, sizeof msg) < 0 && errno == EINTR) {
        }
}

/*
 * A worker: one run, or a packing group. A group's silo is filled and settled once, held at
 * the moment it would open, and each run is a fork of it given its own aperture: the closed
 * base does not depend on the aperture (silo.h), so every run is bit-identical to a fresh one.
 * A group worker reports each run's end on report_fd.
 */
static void worker_main(const sf_sweep_options *o, const sf_study *st, const char *runs_dir,
                        const int *runs, int count, pid_t parent, int report_fd)
{
    /* The parent may catch these to stop cleanly; a worker just dies (SIGTERM is how the
     * parent stops it), and since summary.json is written last and atomically, a killed run is
     * simply not complete. */
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    signal(SIGPIPE, SIG_DFL);
    block_stop_signals(SIG_UNBLOCK);
    end_with_parent(parent, SIGTERM);
    char msg[4096] = "", text[4200];
    sf_config cfg;
    sf_study_run run;
    char run_dir[4096];
    if (count == 1) {
        sf_study_run_at(st, runs[0], &run);
        sf_path_join(run_dir, sizeof run_dir, runs_dir, run.name);
        int rc = sf_study_run_config(st, &run, &cfg, msg, sizeof msg);
        if (rc == SF_OK) {
            sf_study_run_fn fn = o->run ? o->run : sf_study_default_run;
            rc = fn(&cfg, run_dir, msg, sizeof msg, o->run_user);
        }
        if (rc != SF_OK) {
            snprintf(text, sizeof text, "%s: %s", sf_status_str(rc), msg[0] ? msg : "(no message)");
            write_error(run_dir, text);
            _exit(1);
        }
        _exit(0);
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = group_on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sf_study_run_at(st, runs[0], &run);
    int rc = sf_study_run_config(st, &run, &cfg, msg, sizeof msg);
    sf_silo *silo = NULL;
    if (rc == SF_OK)
        rc = sf_silo_create(&cfg.silo, &silo, msg, sizeof msg);
    if (rc == SF_OK) {
        sf_silo_hold_open(silo, true);
        while (rc == SF_OK && !sf_silo_held(silo) && sf_silo_phase(silo) == SF_PHASE_SETTLE)
            if ((rc = sf_silo_step(silo)) != SF_OK)
                snprintf(msg, sizeof msg, "settling: %s", sf_silo_error(silo));
    }
    if (rc != SF_OK) {
        snprintf(text, sizeof text, "%s: %s", sf_status_str(rc), msg[0] ? msg : "(no message)");
        error_to_all(st, runs_dir, runs, count, text);
        _exit(1);
    }
    const pid_t self = getpid();
    for (int i = 0; i < count; i++) {
        sf_study_run_at(st, runs[i], &run);
        sf_path_join(run_dir, sizeof run_dir, runs_dir, run.name);
        fflush(NULL);
        /* Blocked from before the fork until the handler knows the child, so a stop signal
         * either finds no child (and ends the worker) or reaches this one. */
        block_stop_signals(SIG_BLOCK);
        if (g_group_stop)
            die_by(g_group_stop);
        pid_t pid = fork();
        if (pid < 0) {
            snprintf(text, sizeof text, "cannot start a worker: %s", strerror(errno));
            error_to_all(st, runs_dir, runs + i, count - i, text);
            _exit(1);
        }
        if (pid == 0) {
            signal(SIGINT, SIG_DFL);
            signal(SIGTERM, SIG_DFL);
            block_stop_signals(SIG_UNBLOCK);
            end_with_parent(self, SIGKILL);
            rc = sf_study_run_config(st, &run, &cfg, msg, sizeof msg);
            if (rc == SF_OK && (rc = sf_silo_set_aperture(silo, cfg.silo.aperture)) != SF_OK)
                snprintf(msg, sizeof msg, "%s", sf_silo_error(silo));
            if (rc == SF_OK) {
                sf_run_options ro = sf_default_run_options();
                ro.out_dir = run_dir;
                ro.force = true;
                rc = sf_run_silo(&cfg, silo, &ro, NULL, msg, sizeof msg);
            }
            if (rc != SF_OK) {
                snprintf(text, sizeof text, "%s: %s", sf_status_str(rc),
                         msg[0] ? msg : "(no message)");
                write_error(run_dir, text);
                _exit(1);
            }
            _exit(0);
        }
        g_group_child = pid;
        block_stop_signals(SIG_UNBLOCK);
        /* Waited for without reaping, so the handler never signals a reused pid. */
        siginfo_t info;
        while (waitid(P_PID, (id_t)pid, &info, WEXITED | WNOWAIT) < 0 && errno == EINTR) {
        }
        block_stop_signals(SIG_BLOCK);
        g_group_child = 0;
        int ws = 0;
        while (waitpid(pid, &ws, 0) < 0 && errno == EINTR) {
        }
        if (g_group_stop) /* the run was stopped, not failed: no error.txt */
            die_by(g_group_stop);
        block_stop_signals(SIG_UNBLOCK);
        if (WIFSIGNALED(ws)) {
            snprintf(text, sizeof text, "the worker was killed by signal %d (%s)", WTERMSIG(ws),
                     strsignal(WTERMSIG(ws)));
            write_error(run_dir, text);
        }
        tell_parent(report_fd, i, ws);
    }
    _exit(0);
}

/* What one sweep allocates; freed in one place (sweep_free). */
typedef struct sweep_work {
    const sf_study *st;
    sf_sweep_options o;
    char runs_dir[4096];
    int n;        /* runs of this task */
    int *mine;    /* their study indices */
    char *state;  /* 0 to do, 1 done (skipped), 2 started */
    int *chain;   /* next member of k's packing group, or -1 */
    slot *slots;  /* one per worker */
    int *unit;    /* the runs of the worker being started */
    int *fds;     /* their locks */
    struct pollfd *pf; /* one per worker: the group workers' reports */
} sweep_work;

static void slot_clear(slot *sl)
{
    free(sl->runs);
    free(sl->counted);
    if (sl->fd >= 0)
        close(sl->fd);
    sl->runs = NULL;
    sl->counted = NULL;
    sl->count = 0;
    sl->fd = -1;
}

static void sweep_free(sweep_work *w)
{
    free(w->mine);
    free(w->state);
    free(w->chain);
    if (w->slots)
        for (int j = 0; j < w->o.jobs; j++)
            slot_clear(&w->slots[j]);
    free(w->slots);
    free(w->unit);
    free(w->fds);
    free(w->pf);
}

/* The runs of this task, and room for the workers. */
static int sweep_alloc(sweep_work *w, char *msg, size_t msg_len)
{
    const int total = sf_study_run_count(w->st);
    w->mine = malloc(((size_t)total + 1) * sizeof *w->mine);
    w->state = calloc((size_t)total + 1, 1);
    w->chain = malloc(((size_t)total + 1) * sizeof *w->chain);
    w->slots = calloc((size_t)w->o.jobs, sizeof *w->slots);
    for (int j = 0; w->slots && j < w->o.jobs; j++)
        w->slots[j].fd = -1;
    w->unit = malloc(((size_t)total + 1) * sizeof *w->unit);
    w->fds = malloc(((size_t)total + 1) * sizeof *w->fds);
    w->pf = malloc((size_t)w->o.jobs * sizeof *w->pf);
    if (!w->mine || !w->state || !w->chain || !w->slots || !w->unit || !w->fds || !w->pf) {
        snprintf(msg, msg_len, "sweep: out of memory");
        return SF_ERR_NOMEM;
    }
    w->n = 0;
    for (int i = 0; i < total; i++)
        if (sf_study_task_of(w->st, i, w->o.tasks) == w->o.task)
            w->mine[w->n++] = i;
    return SF_OK;
}

/* Skips complete runs; refuses (SF_ERR_INVALID) folders holding another configuration's
 * results, naming up to five of them. */
static int sweep_skip_complete(sweep_work *w, sweep_state *s, char *msg, size_t msg_len)
{
    int conflicts = 0;
    size_t used = 0;
    for (int k = 0; k < w->n; k++) {
        sf_study_run run;
        sf_study_run_at(w->st, w->mine[k], &run);
        char run_dir[4096], status[32];
        sf_path_join(run_dir, sizeof run_dir, w->runs_dir, run.name);
        summary_status(run_dir, status, sizeof status);
        if (!status[0])
            continue;
        sf_config cfg;
        char m[2048];
        if (sf_study_run_config(w->st, &run, &cfg, m, sizeof m) != SF_OK) {
            snprintf(msg, msg_len, "%s", m);
            return SF_ERR_INVALID;
        }
        char *ini = sf_config_to_ini(&cfg);
        char path[4200];
        snprintf(path, sizeof path, "%s/config.ini", run_dir);
        char *old = sf_study_read_text(path, NULL);
        if (ini && old && same_config(ini, old, &cfg)) {
            w->state[k] = 1;
            s->p.skipped++;
            s->p.done++;
            if (strcmp(status, "clogged") == 0)
                s->p.clogged++;
        } else if (ini) {
            char diff[600];
            if (old)
                first_difference(old, ini, diff, sizeof diff);
            else
                snprintf(diff, sizeof diff, "it has no config.ini");
            if (conflicts++ < 5 && used + 1 < msg_len) {
                int wr = snprintf(msg + used, msg_len - used,
                                  "%s%s holds a complete run of another configuration (%s)",
                                  used ? "\n" : "", run_dir, diff);
                if (wr > 0)
                    used += (size_t)wr < msg_len - used ? (size_t)wr : msg_len - used - 1;
            }
        }
        free(ini);
        free(old);
    }
    if (conflicts) {
        if (used + 1 < msg_len)
            snprintf(msg + used, msg_len - used,
                     "\n%d such folder(s): the study changed a value that is not in the run names; "
                     "use another --out or remove those folders",
                     conflicts);
        return SF_ERR_INVALID;
    }
    return SF_OK;
}

/* Packing groups (runs differing only in aperture, settled once by one worker) when the
 * default discharge runs; a custom run function gets single runs. */
static int sweep_group(sweep_work *w, char *msg, size_t msg_len)
{
    const int n = w->n;
    const int reuse = w->o.run == NULL && sf_study_reuses_packing(w->st);
    long *key = malloc(((size_t)n + 1) * 2 * sizeof *key);
    if (!key) {
        snprintf(msg, msg_len, "sweep: out of memory");
        return SF_ERR_NOMEM;
    }
    for (int k = 0; k < n; k++) {
        key[2 * k] = reuse ? sf_study_group_of(w->st, w->mine[k]) : -1 - (long)k;
        key[2 * k + 1] = k;
    }
    qsort(key, (size_t)n, 2 * sizeof *key, cmp_key);
    for (int i = 0; i < n; i++)
        w->chain[key[2 * i + 1]] =
            i + 1 < n && key[2 * i + 2] == key[2 * i] ? (int)key[2 * i + 3] : -1;
    free(key);
    return SF_OK;
}

/* Starts the next packing group in a forked worker; 0 when nothing was left to start in it,
 * 1 when a worker started, or a negative status. */
static int sweep_start_one(sweep_work *w, sweep_state *s, int first, char *msg, size_t msg_len)
{
    if (w->state[first])
        return 0;
    int count = 0;
    for (int k = first; k >= 0; k = w->chain[k]) {
        if (w->state[k])
            continue;
        w->state[k] = 2;
        int fd = prepare_run(s, w->runs_dir, w->mine[k]);
        if (fd >= 0) {
            w->unit[count] = w->mine[k];
            w->fds[count++] = fd;
        }
    }
    if (count == 0)
        return 0;
    /* A group reports each run's end, so progress moves within the group. */
    int report[2] = {-1, -1};
    if (count > 1 && pipe2(report, O_CLOEXEC) != 0)
        report[0] = report[1] = -1; /* progress then moves when the group ends */
    if (report[0] >= 0)
        fcntl(report[0], F_SETFL, O_NONBLOCK);
    fflush(NULL);
    const pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0) {
        snprintf(msg, msg_len, "sweep: cannot start a worker: %s", strerror(errno));
        for (int i = 0; i < count; i++)
            close(w->fds[i]);
        if (report[0] >= 0) {
            close(report[0]);
            close(report[1]);
        }
        return SF_ERR_IO;
    }
    if (pid == 0) {
        if (report[0] >= 0)
            close(report[0]);
        worker_main(&w->o, w->st, w->runs_dir, w->unit, count, parent, report[1]);
    }
    /* The worker holds the locks through its copies of the descriptors until it ends. */
    for (int i = 0; i < count; i++)
        close(w->fds[i]);
    if (report[1] >= 0)
        close(report[1]);
    if (s->first_launch == 0.0)
        s->first_launch = now_s();
    for (int j = 0; j < w->o.jobs; j++)
        if (w->slots[j].pid == 0) {
            slot *sl = &w->slots[j];
            sl->pid = pid;
            sl->runs = malloc((size_t)count * sizeof *sl->runs);
            sl->counted = calloc((size_t)count, 1);
            if (sl->runs)
                memcpy(sl->runs, w->unit, (size_t)count * sizeof *w->unit);
            sl->count = sl->runs && sl->counted ? count : 0;
            sl->fd = report[0];
            sl->started = now_s();
            break;
        }
    return 1;
}

/* A worker that ended (its slot index), or -1 when none has yet; *wstatus its status. */
static int sweep_reap_one(sweep_work *w, int *wstatus)
{
    /* Only our own workers: a caller's other children are not ours to reap. */
    for (int j = 0; j < w->o.jobs; j++) {
        if (w->slots[j].pid == 0)
            continue;
        pid_t pid = waitpid(w->slots[j].pid, wstatus, WNOHANG);
        if (pid == w->slots[j].pid)
            return j;
        if (pid < 0 && errno == ECHILD) {
            /* Reaped elsewhere (a caller's SIGCHLD handler): its status is lost. */
            *wstatus = 0x7f00; /* as if it exited with status 127 */
            return j;
        }
    }
    return -1;
}

/* Counts the runs whose end a group worker has reported; returns how many. */
static int sweep_read_reports(sweep_work *w, sweep_state *s, slot *sl, int *interrupted)
{
    int n = 0, m[2];
    /* Each report is written whole (8 bytes, below PIPE_BUF), so reads never split one. */
    while (sl->fd >= 0 && read(sl->fd, m, sizeof m) == (ssize_t)sizeof m)
        if (m[0] >= 0 && m[0] < sl->count && !sl->counted[m[0]]) {
            sl->counted[m[0]] = 1;
            account(s, w->runs_dir, sl->runs[m[0]], m[1], interrupted);
            n++;
        }
    return n;
}

/* Waits up to 50 ms for a group worker's report, and counts what came. */
static int sweep_wait_reports(sweep_work *w, sweep_state *s, int *interrupted)
{
    int np = 0;
    for (int j = 0; j < w->o.jobs; j++)
        if (w->slots[j].pid && w->slots[j].fd >= 0)
            w->pf[np++] = (struct pollfd){.fd = w->slots[j].fd, .events = POLLIN};
    if (poll(w->pf, (nfds_t)np, 50) <= 0)
        return 0;
    int n = 0;
    for (int j = 0; j < w->o.jobs; j++)
        if (w->slots[j].pid)
            n += sweep_read_reports(w, s, &w->slots[j], interrupted);
    return n;
}

/* Stops the workers in flight: SIGTERM (a group worker passes it to its run), and SIGKILL for
 * any still there 10 s later. */
static void sweep_stop_workers(sweep_work *w, double *term_sent, int *kill_sent)
{
    const double t = now_s();
    if (*term_sent == 0.0 || (!*kill_sent && t - *term_sent > 10.0)) {
        const int sig = *term_sent == 0.0 ? SIGTERM : SIGKILL;
        for (int j = 0; j < w->o.jobs; j++)
            if (w->slots[j].pid > 0)
                kill(w->slots[j].pid, sig);
        if (sig == SIGKILL)
            *kill_sent = 1;
        else
            *term_sent = t;
    }
}

/* Runs the remaining runs in up to `jobs` workers until all ended or a stop was asked, which
 * stops the runs in flight (summary.json is written last and atomically, so a stopped run is
 * not complete and the next sweep runs it). Returns SF_OK or the error that stopped new
 * launches (in flight runs are then waited for). */
static int sweep_run_workers(sweep_work *w, sweep_state *s, int *interrupted, char *msg,
                             size_t msg_len)
{
    int next = 0, running = 0, launch_error = SF_OK, kill_sent = 0;
    double last_report = now_s(), term_sent = 0.0;
    for (;;) {
        const int asked = w->o.stop && *w->o.stop;
        const int stopping = asked || launch_error;
        while (!stopping && running < w->o.jobs && next < w->n) {
            int rc = sweep_start_one(w, s, next++, msg, msg_len);
            if (rc < 0) {
                launch_error = rc;
                break;
            }
            if (rc == 1) {
                running++;
                s->p.running = running;
                report(s);
            }
        }
        if (running == 0 && (next >= w->n || stopping || launch_error))
            break;
        if (asked) {
            if (!s->p.stopping) {
                s->p.stopping = 1;
                report(s);
            }
            sweep_stop_workers(w, &term_sent, &kill_sent);
        }
        int wstatus = 0;
        const int j = sweep_reap_one(w, &wstatus);
        if (j < 0) {
            if (sweep_wait_reports(w, s, interrupted) > 0 || now_s() - last_report >= 1.0) {
                last_report = now_s();
                report(s);
            }
            continue;
        }
        slot *sl = &w->slots[j];
        sl->pid = 0;
        running--;
        s->p.running = running;
        sweep_read_reports(w, s, sl, interrupted);
        /* A group runs in order: after the reported runs, one was in flight, the rest had
         * not started (neither is complete; both are left to the next sweep). */
        int in_flight = 1, not_started = 0;
        for (int i = 0; i < sl->count; i++)
            if (!sl->counted[i]) {
                account(s, w->runs_dir, sl->runs[i], wstatus,
                        in_flight || sl->fd < 0 ? interrupted : &not_started);
                in_flight = 0;
            }
        slot_clear(sl);
        report(s);
    }
    return launch_error;
}

/* Runs the workers, then rebuilds the table; the status says how the sweep ended. */
static int sweep_finish(sweep_work *w, sweep_state *s, const char *dir,
                        sf_sweep_progress *result, char *msg, size_t msg_len)
{
    int interrupted = 0;
    const int launch_error = sweep_run_workers(w, s, &interrupted, msg, msg_len);
    report(s);
    char tmsg[1024];
    const int trc = sf_study_table(dir, NULL, tmsg, sizeof tmsg);
    if (result)
        *result = s->p;
    if (launch_error)
        return launch_error;
    if (trc != SF_OK) {
        snprintf(msg, msg_len, "%s", tmsg);
        return trc;
    }
    if ((w->o.stop && *w->o.stop) || interrupted) {
        snprintf(msg, msg_len,
                 "stopped with %d of %d run(s) done; %d stopped part-way and %d not started have "
                 "no summary.json, so the same command runs them",
                 s->p.done, s->p.total, interrupted,
                 s->p.total - s->p.done - s->p.busy - interrupted);
        return SF_ERR_INTERRUPTED;
    }
    if (s->p.failed) {
        snprintf(msg, msg_len, "%d of %d run(s) failed (see error.txt in their folders)",
                 s->p.failed, s->p.total);
        return SF_ERR_RUNS_FAILED;
    }
    return SF_OK;
}

int sf_sweep(const sf_study *st, const char *dir, const sf_sweep_options *opts,
             sf_sweep_progress *result, char *msg, size_t msg_len)
{
    char dummy[1];
    if (!msg || !msg_len) {
        msg = dummy;
        msg_len = sizeof dummy;
    }
    msg[0] = '\0';
    sweep_work w;
    memset(&w, 0, sizeof w);
    w.st = st;
    w.o = opts ? *opts : sf_default_sweep_options();
    if (!st || !dir || w.o.jobs < 1 || w.o.tasks < 1 || w.o.task < 0 || w.o.task >= w.o.tasks) {
        snprintf(msg, msg_len, "sweep: jobs must be >= 1 and 0 <= task < tasks (got -j %d, task %d "
                               "of %d)",
                 w.o.jobs, w.o.task, w.o.tasks);
        return SF_ERR_INVALID;
    }
    int rc = sf_path_join(w.runs_dir, sizeof w.runs_dir, dir, "runs");
    if (rc == SF_OK)
        rc = sf_make_dirs(w.runs_dir, msg, msg_len);
    if (rc == SF_OK)
        rc = sweep_alloc(&w, msg, msg_len);
    sweep_state s = {st, dir, &w.o, {0}, now_s(), 0.0, 0};
    s.p.total = w.n;
    if (rc == SF_OK)
        rc = sweep_skip_complete(&w, &s, msg, msg_len);
    if (rc == SF_OK) {
        report(&s);
        rc = sweep_group(&w, msg, msg_len);
    }
    if (rc == SF_OK) /* else nothing ran */
        rc = sweep_finish(&w, &s, dir, result, msg, msg_len);
    sweep_free(&w);
    return rc;
}
