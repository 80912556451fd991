/* siloflow sweep: a whole study, in parallel, resumable; or its Slurm job array. */
#include <errno.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "progress.h"
#include "cmd_study.h"
#include "siloflow/status.h"
#include "siloflow/io.h"
#include "siloflow/study.h"

void sf_cmd_sweep_help(FILE *out)
{
    fprintf(out,
            "usage: siloflow sweep STUDY.ini --out DIR [-j N] [--quiet] [--progress-every S]\n"
            "       siloflow sweep STUDY.ini --out DIR --task I --tasks M [-j N]\n"
            "       siloflow sweep STUDY.ini --out DIR --slurm [--tasks M] [-j N] [--submit]\n"
            "                                 [--partition P] [--time T]\n"
            "       siloflow sweep STUDY.ini --list\n"
            "\n"
            "Runs every discharge of a study. The study file has the sections and keys of\n"
            "'siloflow run'; any value may be a comma list (4, 6, 8) or a range start:stop:step\n"
            "(4:8:1, stop included). [sweep] realizations = R runs each condition R times with\n"
            "seeds derived from [sweep] base_seed (docs/studies.md). Each run goes to\n"
            "DIR/runs/NAME/; DIR/table.csv is rebuilt at the end. The runs that differ only in\n"
            "aperture are filled and settled once and each opened from that packing, with\n"
            "outputs identical to independent runs ([sweep] reuse_packing = false turns it off).\n"
            "\n"
            "A run whose summary.json exists is complete and skipped: re-running the same\n"
            "command after an interruption redoes only the runs that were in flight, and\n"
            "after editing the study it adds only the new runs. A failed run is recorded in\n"
            "its folder's error.txt and does not stop the others.\n"
            "\n"
            "options:\n"
            "  --out DIR        output folder (created)\n"
            "  -j, --jobs N     worker processes (default: every core; $SLURM_CPUS_PER_TASK in\n"
            "                   a Slurm task)\n"
            "  --task I         with --tasks M: run only this task's share: packing group g\n"
            "                   (the runs differing only in aperture) goes to task g modulo M\n"
            "  --tasks M        number of tasks (with --slurm: array size, default one task\n"
            "                   per 10 runs, at most 1000)\n"
            "  --slurm          write DIR/slurm/sweep.sbatch, a job array running the study\n"
            "  --submit         with --slurm: submit it with sbatch and print the job id\n"
            "  --partition P    with --slurm: the Slurm partition\n"
            "  --time T         with --slurm: the time limit of each task (Slurm --time)\n"
            "  --list           print every run's name and seed, run nothing\n"
            "  --quiet          no progress (nor the closing line)\n"
            "  --progress-every S\n"
            "                   without a terminal, a progress line on stderr every S seconds\n"
            "                   (default 10; a live bar on a terminal)\n"
            "  -h, --help       this help\n"
            "\n"
            "SIGINT (Ctrl-C) or SIGTERM stops the runs in flight at once (they are redone by\n"
            "the next sweep), writes the table of what is complete and exits.\n"
            "\n"
            "Exit status: 0 every run complete, 1 some runs failed, 2 bad study or options,\n"
            "130 stopped by SIGINT, 143 by SIGTERM.\n");
}

static int parse_int(const char *opt, const char *s, int min, int *out)
{
    char *end;
    errno = 0;
    long v = s ? strtol(s, &end, 10) : 0;
    if (!s || errno || *end || end == s || v < min || v > INT_MAX) {
        fprintf(stderr, "siloflow sweep: %s needs an integer >= %d, got '%s'\n", opt, min,
                s ? s : "");
        return -1;
    }
    *out = (int)v;
    return 0;
}

/* sbatch --parsable SCRIPT; the job id goes to stdout. */
static int submit(const char *script)
{
    int fds[2];
    if (pipe(fds) != 0) {
        fprintf(stderr, "siloflow sweep: pipe: %s\n", strerror(errno));
        return SF_EXIT_FAILURE;
    }
    pid_t pid = fork();
    if (pid < 0) {
        fprintf(stderr, "siloflow sweep: fork: %s\n", strerror(errno));
        return SF_EXIT_FAILURE;
    }
    if (pid == 0) {
        close(fds[0]);
        dup2(fds[1], STDOUT_FILENO);
        close(fds[1]);
        execlp("sbatch", "sbatch", "--parsable", script, (char *)NULL);
        fprintf(stderr, "siloflow sweep: cannot run sbatch: %s (is Slurm installed?)\n",
                strerror(errno));
        _exit(127);
    }
    close(fds[1]);
    char out[256] = "";
    size_t n = 0;
    ssize_t r;
    while (n + 1 < sizeof out && (r = read(fds[0], out + n, sizeof out - 1 - n)) > 0)
        n += (size_t)r;
    out[n] = '\0';
    close(fds[0]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        fprintf(stderr, "siloflow sweep: sbatch failed (status %d)\n",
                WIFEXITED(status) ? WEXITSTATUS(status) : -1);
        return SF_EXIT_FAILURE;
    }
    out[strcspn(out, "\n;")] = '\0';
    printf("submitted job %s\n", out);
    return SF_EXIT_OK;
}

int sf_cmd_sweep(int argc, char **argv)
{
    const char *study_path = NULL, *out = NULL, *partition = NULL, *time_limit = NULL;
    int jobs = 0, task = -1, tasks = 0, quiet = 0, slurm = 0, do_submit = 0, list = 0;
    double progress_every = 0.0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            sf_cmd_sweep_help(stdout);
            return SF_EXIT_OK;
        } else if (strcmp(a, "--out") == 0 || strcmp(a, "-o") == 0) {
            if (!next) {
                fprintf(stderr, "siloflow sweep: %s needs a folder\n", a);
                return SF_EXIT_USAGE;
            }
            out = argv[++i];
        } else if (strcmp(a, "-j") == 0 || strcmp(a, "--jobs") == 0) {
            if (parse_int(a, next, 1, &jobs))
                return SF_EXIT_USAGE;
            i++;
        } else if (strncmp(a, "-j", 2) == 0 && a[2]) {
            if (parse_int("-j", a + 2, 1, &jobs))
                return SF_EXIT_USAGE;
        } else if (strcmp(a, "--task") == 0) {
            if (parse_int(a, next, 0, &task))
                return SF_EXIT_USAGE;
            i++;
        } else if (strcmp(a, "--tasks") == 0) {
            if (parse_int(a, next, 1, &tasks))
                return SF_EXIT_USAGE;
            i++;
        } else if (strcmp(a, "--partition") == 0 || strcmp(a, "--time") == 0) {
            if (!next) {
                fprintf(stderr, "siloflow sweep: %s needs a value\n", a);
                return SF_EXIT_USAGE;
            }
            if (a[2] == 'p')
                partition = argv[++i];
            else
                time_limit = argv[++i];
        } else if (strcmp(a, "--slurm") == 0) {
            slurm = 1;
        } else if (strcmp(a, "--submit") == 0) {
            do_submit = 1;
        } else if (strcmp(a, "--list") == 0) {
            list = 1;
        } else if (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0) {
            quiet = 1;
        } else if (strcmp(a, "--progress-every") == 0) {
            if (!sf_progress_parse_every("sweep", next, &progress_every))
                return SF_EXIT_USAGE;
            i++;
        } else if (a[0] == '-' && a[1]) {
            static const char *const opts[] = {"--out",   "--jobs",      "--task", "--tasks",
                                               "--slurm", "--submit",    "--list", "--quiet",
                                               "--help",  "--partition", "--time",
                                               "--progress-every"};
            const char *near = sf_config_nearest(a, opts, (int)(sizeof opts / sizeof opts[0]));
            fprintf(stderr, "siloflow sweep: unknown option '%s'%s%s%s\n", a,
                    near ? " (did you mean '" : "", near ? near : "", near ? "'?)" : "");
            return SF_EXIT_USAGE;
        } else if (!study_path) {
            study_path = a;
        } else {
            fprintf(stderr, "siloflow sweep: one study file only (got '%s' and '%s')\n", study_path,
                    a);
            return SF_EXIT_USAGE;
        }
    }
    if (!study_path) {
        fprintf(stderr, "siloflow sweep: no study file given\n"
                        "Run 'siloflow sweep --help' for usage.\n");
        return SF_EXIT_USAGE;
    }
    if (!out && !list) {
        fprintf(stderr, "siloflow sweep: --out DIR is required\n");
        return SF_EXIT_USAGE;
    }
    if (do_submit && !slurm) {
        fprintf(stderr, "siloflow sweep: --submit goes with --slurm\n");
        return SF_EXIT_USAGE;
    }
    if ((partition || time_limit) && !slurm) {
        fprintf(stderr, "siloflow sweep: --partition and --time go with --slurm\n");
        return SF_EXIT_USAGE;
    }
    if (!slurm && ((task >= 0) != (tasks > 0))) {
        fprintf(stderr, "siloflow sweep: --task I and --tasks M go together\n");
        return SF_EXIT_USAGE;
    }
    if (slurm && task >= 0) {
        fprintf(stderr, "siloflow sweep: --task is for the job's own tasks, not with --slurm\n");
        return SF_EXIT_USAGE;
    }
    if (task >= 0 && task >= tasks) {
        fprintf(stderr, "siloflow sweep: --task %d is outside 0..%d (--tasks %d)\n", task,
                tasks - 1, tasks);
        return SF_EXIT_USAGE;
    }

    char msg[8192];
    sf_study *st = NULL;
    int rc = sf_study_load(study_path, &st, msg, sizeof msg);
    if (rc != 0) {
        fprintf(stderr, "siloflow sweep: %s\n", msg);
        return SF_EXIT_USAGE;
    }
    int total = sf_study_run_count(st);

    if (list) {
        for (int i = 0; i < total; i++) {
            sf_study_run r;
            sf_study_run_at(st, i, &r);
            printf("%s\t%llu\n", r.name, (unsigned long long)r.seed);
        }
        sf_study_free(st);
        return SF_EXIT_OK;
    }

    if (slurm) {
        char prog[PATH_MAX], study_abs[PATH_MAX], dir_abs[PATH_MAX], script[PATH_MAX];
        ssize_t n = readlink("/proc/self/exe", prog, sizeof prog - 1);
        if (n <= 0) {
            fprintf(stderr, "siloflow sweep: cannot find this program's path: %s\n",
                    strerror(errno));
            sf_study_free(st);
            return SF_EXIT_FAILURE;
        }
        prog[n] = '\0';
        char m2[1024] = "";
        if (!realpath(study_path, study_abs)) {
            fprintf(stderr, "siloflow sweep: %s: %s\n", study_path, strerror(errno));
            sf_study_free(st);
            return SF_EXIT_USAGE;
        }
        /* The folder must exist for realpath; the sweep would create it anyway. */
        char mk[PATH_MAX + 32];
        snprintf(mk, sizeof mk, "%s/runs", out);
        if (sf_make_dirs(mk, m2, sizeof m2) != 0 || !realpath(out, dir_abs)) {
            fprintf(stderr, "siloflow sweep: %s: %s\n", out, m2[0] ? m2 : strerror(errno));
            sf_study_free(st);
            return SF_EXIT_USAGE;
        }
        sf_slurm_options so = {0};
        so.siloflow = prog;
        so.study_path = study_abs;
        so.dir = dir_abs;
        so.tasks = tasks > 0 ? tasks : (total + 9) / 10;
        if (so.tasks > 1000 && tasks == 0)
            so.tasks = 1000;
        /* Tasks get whole packing groups: more tasks than groups would idle. */
        long groups = 0;
        for (int i = 0; i < total; i++)
            if (sf_study_group_of(st, i) + 1 > groups)
                groups = sf_study_group_of(st, i) + 1;
        if (so.tasks > groups)
            so.tasks = (int)groups;
        if (so.tasks < 1)
            so.tasks = 1;
        so.cpus_per_task = jobs > 0 ? jobs : 1;
        so.partition = partition;
        so.time_limit = time_limit;
        rc = sf_study_slurm_script(&so, script, sizeof script, msg, sizeof msg);
        sf_study_free(st);
        if (rc != 0) {
            fprintf(stderr, "siloflow sweep: %s\n", msg);
            return SF_EXIT_USAGE;
        }
        printf("%s: %d runs in %d array tasks of %d worker(s)\n", script, total, so.tasks,
               so.cpus_per_task);
        if (!do_submit) {
            printf("submit with: sbatch %s\n", script);
            return SF_EXIT_OK;
        }
        return submit(script);
    }

    sf_sweep_options o = sf_default_sweep_options();
    if (jobs > 0) {
        o.jobs = jobs;
    } else {
        const char *cpt = getenv("SLURM_CPUS_PER_TASK");
        int v;
        if (cpt && cpt[0] && sscanf(cpt, "%d", &v) == 1 && v >= 1)
            o.jobs = v;
    }
    if (task >= 0) {
        o.task = task;
        o.tasks = tasks;
    }
    o.stop = &sf_cli_stop_signal;
    sf_sweep_meter meter = {.what = "sweep"};
    sf_progress_init(&meter.pr, quiet, progress_every);
    if (meter.pr.on) {
        o.progress = sf_progress_sweep;
        o.progress_user = &meter;
    }

    sf_cli_saved_signals old;
    sf_cli_catch_stop(&old);

    sf_sweep_progress p;
    memset(&p, 0, sizeof p);
    rc = sf_sweep(st, out, &o, &p, msg, sizeof msg);
    sf_cli_release_stop(&old);
    if (meter.pr.shown)
        fprintf(stderr, "\n"); /* the last state of the bar stays on the screen */

    /* Name the failed runs with the first line of their error. */
    if (p.failed > 0) {
        int shown = 0;
        for (int i = 0; i < total && shown < 20; i++) {
            if (sf_study_task_of(st, i, o.tasks) != o.task)
                continue;
            sf_study_run r;
            sf_study_run_at(st, i, &r);
            char path[PATH_MAX + 512];
            snprintf(path, sizeof path, "%s/runs/%s/error.txt", out, r.name);
            FILE *f = fopen(path, "r");
            if (!f)
                continue;
            char line[512] = "";
            if (!fgets(line, sizeof line, f))
                line[0] = '\0';
            fclose(f);
            line[strcspn(line, "\n")] = '\0';
            fprintf(stderr, "siloflow sweep: run %s failed: %s\n", r.name, line);
            shown++;
        }
    }
    sf_study_free(st);
    if (!quiet && p.total > 0)
        printf("sweep: %d runs: %d ran, %d already complete, %d failed, %d clogged%s; %s/table.csv\n",
               p.total, p.ran, p.skipped, p.failed, p.clogged,
               p.busy ? ", some left to another sweep" : "", out);
    if (rc == 0)
        return SF_EXIT_OK;
    if (rc == SF_ERR_INTERRUPTED) {
        const int sig = sf_cli_stopped_by();
        fprintf(stderr, "siloflow sweep: %s: %s\n", sf_cli_signal_name(sig), msg);
        return 128 + sig;
    }
    fprintf(stderr, "siloflow sweep: %s\n", msg);
    if (rc == SF_ERR_RUNS_FAILED)
        return SF_EXIT_FAILURE;
    /* Refusals happen before anything runs: bad input. */
    return p.ran + p.failed + p.skipped > 0 ? SF_EXIT_FAILURE : SF_EXIT_USAGE;
}
