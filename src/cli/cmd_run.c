/* siloflow run: one discharge. */
#include <signal.h>
#include <stdatomic.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "cmd_paper.h"
#include "progress.h"
#include "siloflow/config.h"
#include "siloflow/figures.h"
#include "siloflow/run.h"

void sf_cmd_run_help(FILE *out)
{
    fprintf(out,
            "usage: siloflow run [CONFIG.ini] [--set SECTION.KEY=VALUE ...] --out DIR\n"
            "                    [--force] [--quiet] [--progress-every S] [--movie]\n"
            "       siloflow run [CONFIG.ini] [--set SECTION.KEY=VALUE ...] --print-config\n"
            "\n"
            "Fills the silo with grains at random, lets them settle with the outlet closed,\n"
            "opens it and records every grain that leaves, until the target fraction has left,\n"
            "the outlet clogs or the time limit is reached. Every key has a default equal to the\n"
            "paper's setup (disks, D = 10 d, mu = 0.5), so 'siloflow run --out DIR' alone works.\n"
            "\n"
            "options:\n"
            "  CONFIG.ini                 an INI file of [section] key = value lines\n"
            "  -s, --set SECTION.KEY=VALUE\n"
            "                             override one key (after the file; repeatable)\n"
            "  -o, --out DIR              output folder (created with its parents)\n"
            "  -f, --force                replace an earlier result in DIR (without it a DIR that\n"
            "                             holds a summary.json is refused)\n"
            "  -q, --quiet                print nothing but errors (no progress)\n"
            "      --progress-every S     without a terminal, a progress line on stderr every\n"
            "                             S seconds (default 10; a live bar on a terminal)\n"
            "      --movie                also write movie.mp4 of the discharge: 25 frames per\n"
            "                             simulated second drawn like the snapshots, encoded by\n"
            "                             the ffmpeg program (Debian package ffmpeg)\n"
            "      --print-config         print the resolved configuration as INI and exit\n"
            "  -h, --help                 this help\n"
            "\n"
            "outputs in DIR: summary.json (written last), exits.csv, snapshot_open.png,\n"
            "snapshot_mid.png; see docs/outputs.md. Keys and their ranges: docs/cli.md, or\n"
            "'siloflow run --print-config'.\n"
            "\n"
            "exit status: 0 the run ended (completed, clogged or time limit), 1 runtime failure,\n"
            "2 bad input (nothing written to DIR), 130 interrupted (no summary.json written).\n");
}

/* Set from the signal handler; lock-free atomics are safe to store there. */
typedef struct stop_flag {
    atomic_int requested;
    atomic_int signal_number;
} stop_flag;

/* A signal handler can reach the running command's flag only through a file-scope pointer. */
static stop_flag *g_stop;

int sf_cli_stop_requested(void)
{
    return g_stop && atomic_load(&g_stop->requested);
}

static void on_signal(int sig)
{
    if (g_stop) {
        atomic_store(&g_stop->signal_number, sig);
        atomic_store(&g_stop->requested, 1);
    }
}

static void show_progress(const sf_run_progress *p, void *user)
{
    sf_progress *pr = user;
    const bool done = p->phase == SF_PHASE_DONE;
    if (!sf_progress_due(pr, done))
        return;
    const char *phase = p->phase == SF_PHASE_SETTLE      ? "settling"
                        : p->phase == SF_PHASE_DISCHARGE ? "discharge"
                                                         : "done";
    char eta[32], line[256];
    if (pr->tty) {
        char bar[32];
        sf_progress_bar(p->target > 0 ? (double)p->grains_out / p->target : 0.0, 20, bar,
                        sizeof bar);
        if (p->eta_seconds >= 0.0)
            snprintf(eta, sizeof eta, "%.0f s", p->eta_seconds + 0.5);
        else
            snprintf(eta, sizeof eta, "--");
        snprintf(line, sizeof line, "%-9s %s  t %8.2f s  out %6d/%-6d  rate %7.1f /s  ETA %s",
                 phase, bar, p->sim_time, p->grains_out, p->target, p->rate, eta);
    } else {
        char el[32];
        sf_progress_duration(p->wall_seconds, el, sizeof el);
        int n = snprintf(line, sizeof line, "run: %s, %d/%d out, t = %.2f s simulated", phase,
                         p->grains_out, p->target, p->sim_time);
        if (p->phase == SF_PHASE_DISCHARGE && n > 0 && (size_t)n < sizeof line)
            n += snprintf(line + n, sizeof line - (size_t)n, ", %.1f grains/s", p->rate);
        if (n > 0 && (size_t)n < sizeof line)
            n += snprintf(line + n, sizeof line - (size_t)n, ", %s elapsed", el);
        if (p->phase == SF_PHASE_DISCHARGE && n > 0 && (size_t)n < sizeof line) {
            sf_progress_duration(p->eta_seconds, eta, sizeof eta);
            snprintf(line + n, sizeof line - (size_t)n, ", %s%s left",
                     p->eta_seconds >= 0.0 ? "about " : "", eta);
        }
    }
    sf_progress_print(pr, line);
}

static void print_lines(const char *prefix, const char *text)
{
    const char *p = text;
    while (*p) {
        const char *nl = strchr(p, '\n');
        int n = nl ? (int)(nl - p) : (int)strlen(p);
        fprintf(stderr, "%s%.*s\n", prefix, n, p);
        p += n;
        if (*p == '\n')
            p++;
    }
}

static int usage_error(const char *fmt, const char *arg)
{
    fprintf(stderr, "siloflow run: ");
    fprintf(stderr, fmt, arg);
    fprintf(stderr, "\nRun 'siloflow run --help' for usage.\n");
    return SF_EXIT_USAGE;
}

static void print_summary(const sf_config *cfg, const sf_run_result *r, const char *out_dir)
{
    const sf_silo_def *d = &cfg->silo;
    printf("%s: %d of %d grains out (target %d), seed %llu, %s engine\n",
           sf_end_reason_name(r->end), r->grains_exited, d->grain_count, r->target_exits,
           (unsigned long long)d->seed,
           sf_engine_name(d->engine));
    if (d->restart != SF_RESTART_NONE) {
        const sf_avalanche_stats *a = &r->avalanches;
        printf("  avalanches           %d recorded (%s restart), %d clogged, %d censored\n",
               a->count, sf_restart_names[d->restart], a->clogged, a->censored);
        printf("  mean size            <s> = %.6g +/- %.2g grains, J50 = %.4g +/- %.2g\n",
               a->mean_size, a->mean_size_stderr, a->J50, a->J50_stderr);
    }
    if (r->flow.status != SF_FLOW_NOT_MEASURED && d->restart == SF_RESTART_NONE) {
        if (r->flow.status == SF_FLOW_PARTIAL)
            printf("  flow rate            partial: the run ended inside the window (%.0f %% to "
                   "%.0f %% of the grains); measured over the exits it had there\n",
                   100.0 * cfg->window_start, 100.0 * cfg->window_end);
        printf("  mass flow rate       Q   = %.6g +/- %.2g kg/s\n", r->flow.mass_rate,
               r->flow.mass_rate_stderr);
        printf("  dimensionless        Q / (rho g^1/2 d^3/2) = %.5g +/- %.2g\n",
               r->flow.mass_rate_dimensionless, r->flow.mass_rate_dimensionless_stderr);
        printf("  particle flow rate   Q_p = %.6g +/- %.2g grains/s\n", r->flow.particle_rate,
               r->flow.particle_rate_stderr);
        printf("  window               exits %d to %d, t = %.3f to %.3f s after opening\n",
               r->flow.n0, r->flow.n1, r->flow.t0, r->flow.t1);
    } else if (d->restart == SF_RESTART_NONE) {
        printf("  flow rate            not measured: the run ended with too few exits inside the "
               "window (%.0f %% to %.0f %% of the grains) for an error bar\n",
               100.0 * cfg->window_start, 100.0 * cfg->window_end);
    }
    printf("  time                 %.3f s simulated (outlet opened at %.3f s%s), %ld steps, "
           "%.2f s wall\n",
           r->sim_time, r->open_time, r->settle_forced ? ", settling cut off" : "", r->steps,
           r->wall_seconds);
    if (r->escaped)
        printf("  warning              %d grains escaped other than through the outlet\n",
               r->escaped);
    printf("  results              %s%ssummary.json, exits.csv and more (docs/outputs.md)\n",
           out_dir, out_dir[strlen(out_dir) - 1] == '/' ? "" : "/");
}

int sf_cmd_run(int argc, char **argv)
{
    const char *config_path = NULL, *out_dir = NULL;
    bool quiet = false, force = false, print_config = false, movie = false;
    double progress_every = 0.0;
    int nsets = 0;
    const char **sets = calloc((size_t)argc + 1, sizeof *sets);
    if (!sets) {
        fprintf(stderr, "siloflow run: out of memory\n");
        return SF_EXIT_FAILURE;
    }
    static const char *const options[] = {"--set",   "--out",          "--force",
                                          "--quiet", "--help",         "--print-config",
                                          "--movie", "--progress-every", NULL};
    int status = SF_EXIT_OK;
    bool only_args = false;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        const char *val = NULL;
        if (!only_args && strcmp(a, "--") == 0) {
            only_args = true;
            continue;
        }
        if (only_args || a[0] != '-' || a[1] == '\0') {
            if (config_path) {
                status = usage_error("more than one configuration file given (first '%s'); "
                                     "use --set for single values",
                                     config_path);
                goto out;
            }
            config_path = a;
            continue;
        }
        if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
            sf_cmd_run_help(stdout);
            goto out;
        }
        if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
            quiet = true;
            continue;
        }
        if (strcmp(a, "-f") == 0 || strcmp(a, "--force") == 0) {
            force = true;
            continue;
        }
        if (strcmp(a, "--print-config") == 0) {
            print_config = true;
            continue;
        }
        if (strcmp(a, "--movie") == 0) {
            movie = true;
            continue;
        }
        if (strcmp(a, "--progress-every") == 0 || strncmp(a, "--progress-every=", 17) == 0) {
            const char *v = a[16] == '=' ? a + 17 : i + 1 < argc ? argv[++i] : NULL;
            if (!sf_progress_parse_every("run", v, &progress_every)) {
                status = SF_EXIT_USAGE;
                goto out;
            }
            continue;
        }
        bool is_set = strcmp(a, "-s") == 0 || strcmp(a, "--set") == 0;
        bool is_out = strcmp(a, "-o") == 0 || strcmp(a, "--out") == 0;
        if (strncmp(a, "--set=", 6) == 0) {
            is_set = true;
            val = a + 6;
        } else if (strncmp(a, "--out=", 6) == 0) {
            is_out = true;
            val = a + 6;
        }
        if (is_set || is_out) {
            if (!val) {
                if (i + 1 >= argc) {
                    status = usage_error("%s needs a value", a);
                    goto out;
                }
                val = argv[++i];
            }
            if (is_set)
                sets[nsets++] = val;
            else
                out_dir = val;
            continue;
        }
        int n = 0;
        while (options[n])
            n++;
        const char *near = sf_config_nearest(a, options, n);
        if (near) {
            fprintf(stderr, "siloflow run: unknown option '%s' (did you mean '%s'?)\n", a, near);
            fprintf(stderr, "Run 'siloflow run --help' for usage.\n");
            status = SF_EXIT_USAGE;
        } else {
            status = usage_error("unknown option '%s'", a);
        }
        goto out;
    }

    sf_config cfg;
    sf_config_default(&cfg);
    char msg[8192];
    if (config_path && sf_config_load_file(&cfg, config_path, msg, sizeof msg) != SF_OK) {
        print_lines("siloflow run: ", msg);
        status = SF_EXIT_USAGE;
        goto out;
    }
    bool bad = false;
    for (int k = 0; k < nsets; k++) {
        if (sf_config_set(&cfg, sets[k], msg, sizeof msg) != SF_OK) {
            print_lines("siloflow run: ", msg);
            bad = true;
        }
    }
    if (bad) {
        status = SF_EXIT_USAGE;
        goto out;
    }
    if (sf_config_resolve(&cfg, msg, sizeof msg) != SF_OK) {
        print_lines("siloflow run: ", msg);
        status = SF_EXIT_USAGE;
        goto out;
    }
    if (print_config) {
        char *ini = sf_config_to_ini(&cfg);
        if (!ini) {
            fprintf(stderr, "siloflow run: out of memory\n");
            status = SF_EXIT_FAILURE;
            goto out;
        }
        fputs(ini, stdout);
        free(ini);
        goto out;
    }
    if (!out_dir || !out_dir[0]) {
        status = usage_error("%s", "--out DIR is required: the folder the results go to "
                                   "(or --print-config to only print the configuration)");
        goto out;
    }

    stop_flag stop;
    atomic_store(&stop.requested, 0);
    atomic_store(&stop.signal_number, 0);
    g_stop = &stop;
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    /* A second Ctrl-C kills at once, for a user who will not wait for the clean stop. */
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);

    sf_run_options opt = sf_default_run_options();
    /* The litter observer first: it clears what an interrupted run left, once the run starts. */
    static const sf_run_observer_factory factories[2] = {sf_cli_litter_observer,
                                                         sf_cli_movie_observer};
    opt.observers = factories;
    opt.observer_count = 1;
    if (movie) {
        /* Before the run, not after minutes of simulation. */
        if (sf_movie_check_encoder(msg, sizeof msg) != SF_OK) {
            fprintf(stderr, "siloflow run: %s\n", msg);
            status = SF_EXIT_USAGE;
            goto out;
        }
        opt.observer_count = 2;
    }
    opt.out_dir = out_dir;
    opt.force = force;
    opt.cancel = &stop.requested;
    sf_progress ps;
    sf_progress_init(&ps, quiet, progress_every);
    if (ps.on) {
        opt.progress = show_progress;
        opt.progress_user = &ps;
        /* Asked often enough for the log's pace; the line itself is paced by ps. */
        if (!ps.tty && ps.every < opt.progress_interval)
            opt.progress_interval = ps.every;
    }
    sf_run_result res;
    int rc = sf_run(&cfg, &opt, &res, msg, sizeof msg);
    sf_progress_clear(&ps);
    g_stop = NULL;
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    switch (rc) {
    case SF_OK:
        if (!quiet)
            print_summary(&cfg, &res, out_dir);
        status = SF_EXIT_OK;
        break;
    case SF_ERR_INVALID:
        print_lines("siloflow run: ", msg);
        status = SF_EXIT_USAGE;
        break;
    case SF_ERR_INTERRUPTED: {
        int sig = atomic_load(&stop.signal_number);
        fprintf(stderr, "siloflow run: %s by %s after %d grains out; %s holds no summary.json\n",
                "stopped", sf_cli_signal_name(sig), res.grains_exited, out_dir);
        status = sig == SIGTERM ? 128 + SIGTERM : SF_EXIT_INTERRUPTED;
        break;
    }
    default:
        print_lines("siloflow run: failed: ", msg[0] ? msg : sf_status_str(rc));
        status = SF_EXIT_FAILURE;
        break;
    }
out:
    free(sets);
    return status;
}
