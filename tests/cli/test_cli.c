/* The siloflow program as a user meets it: help on every command, exit statuses, errors that
 * leave the output folder untouched, --print-config that runs again, clobber refusal, a quiet
 * run with no terminal, and Ctrl-C. Runs the built binary (SILOFLOW_BIN). */
/* posix_openpt and friends, for the terminal test */
#define _XOPEN_SOURCE 700
#include <math.h>
#include <setjmp.h>
#include <stdbool.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

static char tmp[64];
static char out_text[65536], err_text[65536];

#define assert_contains(hay, needle)                                                              \
    do {                                                                                          \
        if (!strstr((hay), (needle)))                                                             \
            fail_msg("expected \"%s\" in:\n%s", (needle), (hay));                                 \
    } while (0)

static void slurp(const char *path, char *buf, size_t len)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f)
        return;
    size_t n = fread(buf, 1, len - 1, f);
    buf[n] = '\0';
    fclose(f);
}

/* Starts the binary with args (NULL-terminated) and stdout/stderr to files; stdin is /dev/null.
 * With own_group, in a process group of its own (whose id is the pid), as a shell starts a
 * foreground job, so that a signal to the group reaches its children too. */
static pid_t start_as(const char *const *args, bool own_group)
{
    char out[128], err[128];
    snprintf(out, sizeof out, "%s/stdout", tmp);
    snprintf(err, sizeof err, "%s/stderr", tmp);
    const char *argv[64];
    int n = 0;
    argv[n++] = SILOFLOW_BIN;
    for (int i = 0; args[i] && n < 63; i++)
        argv[n++] = args[i];
    argv[n] = NULL;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, err, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawnattr_t at;
    posix_spawnattr_init(&at);
    if (own_group) {
        posix_spawnattr_setflags(&at, POSIX_SPAWN_SETPGROUP);
        posix_spawnattr_setpgroup(&at, 0);
    }
    pid_t pid;
    int rc = posix_spawn(&pid, SILOFLOW_BIN, &fa, &at, (char *const *)argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&at);
    assert_int_equal(rc, 0);
    return pid;
}

static pid_t start(const char *const *args) { return start_as(args, false); }

static int finish(pid_t pid)
{
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    char path[128];
    snprintf(path, sizeof path, "%s/stdout", tmp);
    slurp(path, out_text, sizeof out_text);
    snprintf(path, sizeof path, "%s/stderr", tmp);
    slurp(path, err_text, sizeof err_text);
    if (WIFEXITED(st))
        return WEXITSTATUS(st);
    return 128 + WTERMSIG(st);
}

static int run(const char *const *args) { return finish(start(args)); }

static bool exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static char *path_in(const char *name)
{
    static char buf[8][256];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", tmp, name);
    return buf[k];
}

/* A small silo, wide open: runs in a fraction of a second. */
#define SMALL                                                                                     \
    "--set", "grains.count=120", "--set", "silo.width=14", "--set", "silo.height=40", "--set",   \
        "silo.aperture=8", "--set", "output.snapshot_scale=3"

static int setup(void **state)
{
    (void)state;
    strcpy(tmp, "/tmp/sf_test_cli_XXXXXX");
    return mkdtemp(tmp) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[128];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmp);
    return system(cmd);
}

static void test_version_and_help(void **state)
{
    (void)state;
    assert_int_equal(run((const char *[]){"--version", NULL}), 0);
    assert_contains(out_text, "siloflow ");
    assert_int_equal(run((const char *[]){"--help", NULL}), 0);
    assert_contains(out_text, "usage: siloflow COMMAND");
    assert_int_equal(run((const char *[]){"run", "--help", NULL}), 0);
    assert_contains(out_text, "usage: siloflow run");
    assert_contains(out_text, "--print-config");
    assert_int_equal(run((const char *[]){"help", "run", NULL}), 0);
    assert_contains(out_text, "usage: siloflow run");
    /* no command: usage on stderr, status 2 */
    assert_int_equal(run((const char *[]){NULL}), 2);
    assert_contains(err_text, "usage:");
}

/* Every command the program lists answers --help with status 0 and a usage line. */
static void test_every_command_has_help(void **state)
{
    (void)state;
    assert_int_equal(run((const char *[]){"--help", NULL}), 0);
    char listing[sizeof out_text];
    strcpy(listing, out_text);
    const char *p = strstr(listing, "commands:\n");
    assert_non_null(p);
    p += strlen("commands:\n");
    int commands = 0;
    while (*p == ' ') {
        char name[64];
        assert_int_equal(sscanf(p, " %63s", name), 1);
        assert_int_equal(run((const char *[]){name, "--help", NULL}), 0);
        assert_contains(out_text, "usage: siloflow");
        commands++;
        p = strchr(p, '\n');
        if (!p)
            break;
        p++;
    }
    assert_true(commands >= 2);
}

static void test_unknown_command_and_option(void **state)
{
    (void)state;
    assert_int_equal(run((const char *[]){"rnu", NULL}), 2);
    assert_contains(err_text, "unknown command 'rnu' (did you mean 'run'?)");
    assert_int_equal(run((const char *[]){"run", "--quite", NULL}), 2);
    assert_contains(err_text, "did you mean '--quiet'?");
    assert_int_equal(run((const char *[]){"run", "--out", NULL}), 2);
    assert_contains(err_text, "--out needs a value");
    assert_int_equal(run((const char *[]){"run", NULL}), 2);
    assert_contains(err_text, "--out DIR is required");
}

/* Bad input: status 2, the problem named, and the output folder never created. */
static void test_bad_input_leaves_no_folder(void **state)
{
    (void)state;
    const char *dir = path_in("never");
    assert_int_equal(run((const char *[]){"run", "--set", "grains.frction=1", "--out", dir, NULL}),
                     2);
    assert_contains(err_text, "--set grains.frction=1");
    assert_contains(err_text, "did you mean grains.friction?");
    assert_false(exists(dir));

    assert_int_equal(run((const char *[]){"run", "--set", "silo.aperture=30", "--out", dir, NULL}),
                     2);
    assert_contains(err_text, "silo.aperture");
    assert_contains(err_text, "wider than silo.width");
    assert_false(exists(dir));

    assert_int_equal(run((const char *[]){"run", path_in("missing.ini"), "--out", dir, NULL}), 2);
    assert_contains(err_text, "missing.ini: cannot read");
    assert_false(exists(dir));

    FILE *f = fopen(path_in("bad.ini"), "w");
    fputs("[grains]\ncount = 10\nshape = circle\n[outlet]\nwidth = 3\n", f);
    fclose(f);
    assert_int_equal(run((const char *[]){"run", path_in("bad.ini"), "--out", dir, NULL}), 2);
    assert_contains(err_text, "bad.ini:3: grains.shape: \"circle\" is not allowed");
    assert_contains(err_text, "bad.ini:4: unknown section [outlet]");
    assert_false(exists(dir));

    /* more grains than the column can hold */
    assert_int_equal(run((const char *[]){"run", "--set", "grains.count=5000", "--set",
                                          "silo.height=100", "--out", dir, NULL}),
                     2);
    assert_contains(err_text, "grains.count");
    assert_false(exists(dir));
}

/* Inputs that are not regular files are refused at once, by run and sweep alike. */
static void test_not_regular_files_refused(void **state)
{
    (void)state;
    const char *dir = path_in("never2");
    assert_int_equal(run((const char *[]){"run", "/dev/zero", "--out", dir, NULL}), 2);
    assert_contains(err_text, "/dev/zero: is a character device");
    assert_int_equal(run((const char *[]){"sweep", "/dev/zero", "--out", dir, NULL}), 2);
    assert_contains(err_text, "/dev/zero: is a character device; a study file must be a regular");
    assert_int_equal(run((const char *[]){"sweep", tmp, "--out", dir, NULL}), 2);
    assert_contains(err_text, "is a directory; a study file must be a regular file");
    assert_false(exists(dir));
}

/* --print-config output runs again and prints the same configuration. */
static void test_print_config_round_trip(void **state)
{
    (void)state;
    assert_int_equal(run((const char *[]){"run", "--set", "grains.shape=pentagon", "--set",
                                          "run.seed=99", "--print-config", NULL}),
                     0);
    assert_contains(out_text, "[grains]\n");
    assert_contains(out_text, "\nshape = pentagon\n");
    FILE *f = fopen(path_in("printed.ini"), "w");
    fputs(out_text, f);
    fclose(f);
    char first[sizeof out_text];
    strcpy(first, out_text);
    assert_int_equal(run((const char *[]){"run", path_in("printed.ini"), "--print-config", NULL}),
                     0);
    /* the same keys and values; only the "; ... from ..." comments differ */
    const char *a = first, *b = out_text;
    while (*a || *b) {
        while (*a == ';')
            a = strchr(a, '\n') + 1;
        while (*b == ';')
            b = strchr(b, '\n') + 1;
        const char *ea = strchr(a, '\n'), *eb = strchr(b, '\n');
        if (!ea || !eb) {
            assert_true(!ea && !eb);
            break;
        }
        if (ea - a != eb - b || strncmp(a, b, (size_t)(ea - a)) != 0)
            fail_msg("line differs: %.*s / %.*s", (int)(ea - a), a, (int)(eb - b), b);
        a = ea + 1;
        b = eb + 1;
    }
}

/* Replaces the first occurrence of from with to in s (of capacity cap). */
static void replace_in(char *s, size_t cap, const char *from, const char *to)
{
    char *at = strstr(s, from);
    assert_non_null(at);
    size_t nf = strlen(from), nt = strlen(to), rest = strlen(at + nf);
    assert_true(strlen(s) - nf + nt < cap);
    memmove(at + nt, at + nf, rest + 1);
    memcpy(at, to, nt);
}

/* The number after "key": in the section "sect" of a summary.json. */
static double json_number_in(const char *json, const char *sect, const char *key)
{
    char pat[64];
    snprintf(pat, sizeof pat, "\"%s\":", sect);
    const char *s = strstr(json, pat);
    assert_non_null(s);
    snprintf(pat, sizeof pat, "\"%s\":", key);
    const char *k = strstr(s, pat);
    assert_non_null(k);
    return strtod(k + strlen(pat), NULL);
}

/* A saved --print-config keeps a key that follows another following it: edit grains.friction
 * in the file and the walls take the new value too; a given walls.friction stays pinned. */
static void test_print_config_keeps_following(void **state)
{
    (void)state;
    assert_int_equal(run((const char *[]){"run", SMALL, "--print-config", NULL}), 0);
    static char ini[sizeof out_text];
    strcpy(ini, out_text);
    replace_in(ini, sizeof ini, "\nfriction = 0.5\n", "\nfriction = 0.3\n"); /* grains.friction */
    FILE *f = fopen(path_in("edited.ini"), "w");
    fputs(ini, f);
    fclose(f);
    /* printed again: the walls follow, still as a commented-out line */
    assert_int_equal(run((const char *[]){"run", path_in("edited.ini"), "--print-config", NULL}),
                     0);
    const char *walls = strstr(out_text, "[walls]");
    assert_non_null(walls);
    assert_non_null(strstr(walls, "\n;friction = 0.3\n"));
    assert_null(strstr(walls, "\nfriction = "));
    /* and run: the walls had friction 0.3 */
    char sum[256];
    assert_int_equal(run((const char *[]){"run", path_in("edited.ini"), "--quiet", "--out",
                                          path_in("edited"), NULL}),
                     0);
    snprintf(sum, sizeof sum, "%s/summary.json", path_in("edited"));
    slurp(sum, out_text, sizeof out_text);
    assert_true(json_number_in(out_text, "grains", "friction") == 0.3);
    assert_true(json_number_in(out_text, "walls", "friction") == 0.3);

    /* given, it is printed as a key and stays where it was put */
    assert_int_equal(run((const char *[]){"run", SMALL, "--set", "walls.friction=0.7",
                                          "--print-config", NULL}),
                     0);
    strcpy(ini, out_text);
    replace_in(ini, sizeof ini, "\nfriction = 0.5\n", "\nfriction = 0.3\n");
    f = fopen(path_in("pinned.ini"), "w");
    fputs(ini, f);
    fclose(f);
    assert_int_equal(run((const char *[]){"run", path_in("pinned.ini"), "--print-config", NULL}),
                     0);
    walls = strstr(out_text, "[walls]");
    assert_non_null(walls);
    assert_non_null(strstr(walls, "\nfriction = 0.7\n"));
    assert_non_null(strstr(out_text, "\nfriction = 0.3\n"));
}

static void test_run_quiet_then_refuse_then_force(void **state)
{
    (void)state;
    const char *dir = path_in("out");
    assert_int_equal(run((const char *[]){"run", SMALL, "--quiet", "--out", dir, NULL}), 0);
    assert_string_equal(out_text, "");
    assert_string_equal(err_text, "");
    char f[256];
    snprintf(f, sizeof f, "%s/summary.json", dir);
    assert_true(exists(f));
    snprintf(f, sizeof f, "%s/exits.csv", dir);
    assert_true(exists(f));

    /* not quiet, no terminal: the summary on stdout, progress lines on stderr */
    assert_int_equal(run((const char *[]){"run", SMALL, "--out", dir, NULL}), 2);
    assert_contains(err_text, "already holds a result");
    assert_contains(err_text, "--force");
    assert_int_equal(run((const char *[]){"run", SMALL, "--force", "--out", dir, NULL}), 0);
    assert_contains(out_text, "completed: 108 of 120 grains out");
    assert_contains(out_text, "mass flow rate");
    assert_contains(out_text, "+/-");
    assert_contains(err_text, "run: done, 108/108 out");
    assert_null(strstr(out_text, "run: "));
}

/* Checks that every line of text is a progress line of the documented form (docs/cli.md,
 * "Progress"), with no terminal escapes; returns the number of lines. */
static int check_log_lines(const char *text, const char *command)
{
    assert_null(strchr(text, '\r'));
    assert_null(strchr(text, '\033'));
    int n = 0;
    for (const char *p = text; *p;) {
        const char *e = strchr(p, '\n');
        assert_non_null(e); /* whole lines */
        char line[512];
        snprintf(line, sizeof line, "%.*s", (int)(e - p), p);
        int a = -1, b = -1, k = 0;
        double t = -1.0;
        char phase[16];
        if (strcmp(command, "run") == 0) {
            if (sscanf(line, "run: %15[a-z], %d/%d out, t = %lf s simulated%n", phase, &a, &b, &t,
                       &k) != 4)
                fail_msg("not a run progress line: '%s'", line);
            assert_true(strcmp(phase, "settling") == 0 || strcmp(phase, "discharge") == 0 ||
                        strcmp(phase, "done") == 0);
            assert_true(t >= 0.0);
            assert_non_null(strstr(line + k, " elapsed"));
            if (strcmp(phase, "discharge") == 0) {
                assert_non_null(strstr(line + k, " grains/s, "));
                assert_non_null(strstr(line + k, " left"));
            }
        } else {
            int c = -1, f = -1, r = -1;
            if (sscanf(line, "sweep: %d/%d runs done, %d clogged, %d failed, %d running%n", &a, &b,
                       &c, &f, &r, &k) != 5)
                fail_msg("not a sweep progress line: '%s'", line);
            assert_true(c >= 0 && f >= 0 && r >= 0);
            assert_non_null(strstr(line + k, " elapsed, "));
            assert_non_null(strstr(line + k, " left"));
        }
        assert_true(a >= 0 && a <= b);
        n++;
        p = e + 1;
    }
    return n;
}

/* Without a terminal: progress lines at the pace asked for, the last one at the end; --quiet
 * silences them. */
static void test_progress_without_terminal(void **state)
{
    (void)state;
    assert_int_equal(run((const char *[]){"run", SMALL, "--progress-every", "0.01", "--out",
                                          path_in("log"), NULL}),
                     0);
    int n = check_log_lines(err_text, "run");
    assert_true(n >= 3); /* the first, at least one in between (the run takes > 0.05 s), the end */
    assert_contains(err_text, "run: settling, 0/108 out");
    const char *last = strstr(err_text, "run: done, 108/108 out");
    assert_non_null(last);
    assert_string_equal(strchr(last, '\n'), "\n"); /* the last line */
    assert_contains(out_text, "completed: 108 of 120 grains out");
    /* at the default pace of 10 s a run this short prints its first and last lines only */
    assert_int_equal(run((const char *[]){"run", SMALL, "--force", "--out", path_in("log"), NULL}),
                     0);
    assert_int_equal(check_log_lines(err_text, "run"), 2);
    assert_int_equal(run((const char *[]){"run", SMALL, "--progress-every", "0", "--out",
                                          path_in("log0"), NULL}),
                     2);
    assert_contains(err_text, "--progress-every needs a number of seconds > 0, got '0'");

    /* a sweep of three small runs, one worker: one packing group (the runs differ only in
     * aperture), whose runs are counted as each ends, not when the whole group does */
    FILE *f = fopen(path_in("study.ini"), "w");
    fputs("[silo]\nwidth = 14\nheight = 40\naperture = 6, 7, 8\n[grains]\ncount = 120\n"
          "[output]\nsnapshot_scale = 3\n[sweep]\nrealizations = 1\n",
          f);
    fclose(f);
    assert_int_equal(run((const char *[]){"sweep", path_in("study.ini"), "-j", "1",
                                          "--progress-every", "0.001", "--out", path_in("sw"),
                                          NULL}),
                     0);
    n = check_log_lines(err_text, "sweep");
    assert_true(n >= 3);
    assert_contains(err_text, "sweep: 0/3 runs done, 0 clogged, 0 failed, ");
    /* the worker reports each run as it ends; at this pace the parent prints on every report it
     * reads, so at least one line counts a run while the group's worker is still running (two
     * reports may be read together on a busy machine, hence "1 or 2") */
    assert_true(strstr(err_text, "sweep: 1/3 runs done, 0 clogged, 0 failed, 1 running, ") ||
                strstr(err_text, "sweep: 2/3 runs done, 0 clogged, 0 failed, 1 running, "));
    /* done never goes down */
    {
        int prev = -1;
        for (const char *q = strstr(err_text, "sweep: "); q; q = strstr(q + 1, "sweep: ")) {
            int d = -1;
            assert_int_equal(sscanf(q, "sweep: %d/", &d), 1);
            assert_true(d >= prev);
            prev = d;
        }
    }
    /* the last line, once the worker has ended */
    last = strstr(err_text, "sweep: 3/3 runs done, 0 clogged, 0 failed, 0 running, ");
    assert_non_null(last);
    assert_string_equal(strchr(last, '\n'), "\n");
    assert_contains(out_text, "sweep: 3 runs: 3 ran");
    /* again: all complete, a single line; --quiet: nothing */
    assert_int_equal(run((const char *[]){"sweep", path_in("study.ini"), "--out", path_in("sw"),
                                          NULL}),
                     0);
    assert_int_equal(check_log_lines(err_text, "sweep"), 1);
    assert_contains(err_text, "sweep: 3/3 runs done, 0 clogged, 0 failed, 0 running, ");
    assert_int_equal(run((const char *[]){"sweep", path_in("study.ini"), "--quiet", "--out",
                                          path_in("sw"), NULL}),
                     0);
    assert_string_equal(err_text, "");
    assert_string_equal(out_text, "");
}

/* On a terminal, one progress line kept up to date with \r; the summary still on stdout. */
static void test_progress_on_terminal(void **state)
{
    (void)state;
    int master = posix_openpt(O_RDWR | O_NOCTTY);
    assert_true(master >= 0);
    assert_int_equal(grantpt(master), 0);
    assert_int_equal(unlockpt(master), 0);
    const char *slave = ptsname(master);
    assert_non_null(slave);
    char out[128];
    snprintf(out, sizeof out, "%s/stdout", tmp);
    const char *argv[] = {SILOFLOW_BIN, "run", SMALL, "--out", path_in("tty"), NULL};
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, 1, out, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&fa, 2, slave, O_RDWR | O_NOCTTY, 0);
    pid_t pid;
    assert_int_equal(posix_spawn(&pid, SILOFLOW_BIN, &fa, NULL, (char *const *)argv, environ), 0);
    posix_spawn_file_actions_destroy(&fa);
    /* read while it runs, so the terminal never fills up */
    static char tty[65536];
    size_t used = 0;
    for (;;) {
        ssize_t n = read(master, tty + used, sizeof tty - 1 - used);
        if (n <= 0)
            break; /* EIO once the program has closed the terminal */
        used += (size_t)n;
    }
    tty[used] = '\0';
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    close(master);
    assert_true(WIFEXITED(st) && WEXITSTATUS(st) == 0);
    assert_contains(tty, "\r");
    assert_contains(tty, "settling");
    assert_contains(tty, "done");
    assert_contains(tty, "out    108/108");
    assert_contains(tty, "rate ");
    assert_contains(tty, "ETA ");
    assert_contains(tty, "done      [####################]"); /* the bar, full at the end */
    slurp(out, out_text, sizeof out_text);
    assert_contains(out_text, "completed: 108 of 120 grains out");
    /* the line is cleared before the summary, so nothing but escapes and \r is left over */
    assert_null(strstr(out_text, "ETA"));
}

/* siloflow table names a run whose summary.json is cut short and counts it as failed. */
static void test_table_names_broken_runs(void **state)
{
    (void)state;
    assert_int_equal(run((const char *[]){"run", "--print-config", NULL}), 0);
    char ini[65536];
    snprintf(ini, sizeof ini, "%s", out_text);
    char dir[512];
    snprintf(dir, sizeof dir, "%s", path_in("broken_study"));
    const char *const parts[] = {"", "/runs", "/runs/r1"};
    for (int i = 0; i < 3; i++) {
        char d[600];
        snprintf(d, sizeof d, "%s%s", dir, parts[i]);
        assert_int_equal(mkdir(d, 0777), 0);
    }
    const char *const files[][2] = {{"config.ini", ini},
                                    {"study.json", "{\"varied\": []}\n"},
                                    {"summary.json", "{\"status\": \"compl"}};
    for (int i = 0; i < 3; i++) {
        char p[700];
        snprintf(p, sizeof p, "%s/runs/r1/%s", dir, files[i][0]);
        FILE *f = fopen(p, "w");
        assert_non_null(f);
        fputs(files[i][1], f);
        fclose(f);
    }
    assert_int_equal(run((const char *[]){"table", dir, NULL}), 0);
    assert_contains(err_text, "runs/r1: ");
    assert_contains(err_text, "summary.json");
    assert_contains(err_text, "counted as failed");
    assert_contains(out_text, "1 run(s) with broken files counted as failed");
    char p[700], csv[4096];
    snprintf(p, sizeof p, "%s/table.csv", dir);
    slurp(p, csv, sizeof csv);
    assert_contains(csv, "\ndisk,area,0.5,10,0,0,1,0,");
}

/* siloflow fit: a table for people on stdout, the CSV in fit.csv beside the table (or on stdout
 * with --out -), and errors that say what is wrong. */
static void test_fit_prints_a_table(void **state)
{
    (void)state;
    FILE *f = fopen(path_in("table.csv"), "w");
    fputs("shape,size_match,friction,aperture,runs,clogged,failed,averaged,mass_rate,"
          "mass_rate_stderr,particle_rate,particle_rate_stderr,mass_rate_dimensionless,"
          "mass_rate_dimensionless_stderr\n",
          f);
    /* disks on the law 0.92 (D - 2.01)^(3/2) with 2 % error bars; squares with one usable row */
    for (int D = 4; D <= 12; D += 2) {
        double q = 0.92 * (D - 2.01) * sqrt(D - 2.01);
        fprintf(f, "disk,area,0.5,%d,15,0,0,15,,,,,%.10g,%.10g\n", D, q, 0.02 * q);
    }
    fputs("square,area,0.5,4,15,15,0,0,,,,,,\nsquare,area,0.5,6,15,3,0,12,,,,,7,0.2\n", f);
    fclose(f);
    assert_int_equal(run((const char *[]){"fit", path_in("table.csv"), NULL}), 0);
    assert_contains(out_text, "shape   size_match  friction  model          points  C ");
    assert_contains(out_text, "  k ");
    assert_contains(out_text, "  exponent ");
    assert_contains(out_text, "  chi2/dof\n");
    const char *row = strstr(out_text, "\ndisk    area        0.5       beverloo            5  ");
    assert_non_null(row);
    double C, sC, k, sk;
    assert_int_equal(sscanf(row + strlen("\ndisk    area        0.5       beverloo            5  "),
                            "%lf +/- %lf %lf +/- %lf", &C, &sC, &k, &sk),
                     4);
    /* the law comes back within its error bars, printed to the error's second digit */
    assert_true(fabs(C - 0.92) <= sC && fabs(k - 2.01) <= sk && sC > 0 && sk > 0);
    assert_contains(row, "1.5 (fixed)");
    assert_contains(out_text, "disk    area        0.5       free_exponent       5  ");
    assert_contains(out_text, "square  area        0.5       beverloo            1  not fitted: 1 point, "
                              "need at least 3 for the beverloo model");
    assert_contains(out_text, "(1 of the series' 2 rows usable: a row needs a rate averaged over "
                              "at least 2 runs that did not clog");
    assert_contains(out_text, "/fit.csv: 2 series");
    char csv[4096];
    slurp(path_in("fit.csv"), csv, sizeof csv);
    assert_contains(csv, "shape,size_match,friction,model,points,apertures,C,");
    assert_contains(csv, "disk,area,0.5,beverloo,5,4;6;8;10;12,");
    /* --out -: the CSV alone on stdout */
    assert_int_equal(run((const char *[]){"fit", path_in("table.csv"), "--out", "-", NULL}), 0);
    assert_string_equal(out_text, csv);
    /* errors in words */
    assert_int_equal(run((const char *[]){"fit", path_in("absent.csv"), NULL}), 1);
    assert_contains(err_text, "absent.csv: cannot read the table: No such file or directory");
    f = fopen(path_in("other.csv"), "w");
    fputs("a,b\n1,2\n", f);
    fclose(f);
    assert_int_equal(run((const char *[]){"fit", path_in("other.csv"), NULL}), 1);
    assert_contains(err_text, "the header has no column 'shape'; a fit needs shape, size_match, "
                              "friction, aperture and mass_rate_dimensionless");
}

/* A clogged run is a result: status 0. */
static void test_clogged_is_success(void **state)
{
    (void)state;
    const char *dir = path_in("clog");
    assert_int_equal(run((const char *[]){"run", SMALL, "--set", "silo.aperture=0.9", "--set",
                                          "protocol.clog_timeout=0.5", "--out", dir, NULL}),
                     0);
    assert_contains(out_text, "clogged: 0 of 120 grains out");
    assert_contains(out_text, "not measured");
}

/* Ctrl-C: status 130 and no summary.json. */
static void test_sigint_stops_cleanly(void **state)
{
    (void)state;
    const char *dir = path_in("interrupted");
    pid_t pid = start((const char *[]){"run", "--out", dir, NULL}); /* the full default run */
    /* wait until the run has made its folder (placement done), then a little more */
    for (int i = 0; i < 200 && !exists(dir); i++)
        nanosleep(&(struct timespec){0, 20000000}, NULL);
    nanosleep(&(struct timespec){0, 300000000}, NULL);
    assert_int_equal(kill(pid, SIGINT), 0);
    assert_int_equal(finish(pid), 130);
    assert_contains(err_text, "no summary.json");
    char f[256];
    snprintf(f, sizeof f, "%s/summary.json", dir);
    assert_false(exists(f));
    snprintf(f, sizeof f, "%s/exits.csv", dir);
    assert_false(exists(f));
}

/* --force checks everything before it touches the folder: a value refused late leaves the
 * earlier result whole. With a run that starts, the earlier movie.mp4 goes too. */
static void test_force_keeps_result_until_the_run_starts(void **state)
{
    (void)state;
    const char *dir = path_in("forced");
    assert_int_equal(run((const char *[]){"run", SMALL, "--quiet", "--out", dir, NULL}), 0);
    char summary[256], movie[256];
    snprintf(summary, sizeof summary, "%s/summary.json", dir);
    snprintf(movie, sizeof movie, "%s/movie.mp4", dir);
    char before[65536];
    slurp(summary, before, sizeof before);
    assert_true(strlen(before) > 100);
    static const char *const late[] = {"fields.cell=0.005", "protocol.removal_depth=1000000",
                                       "fields.bin=1e-9", "silo.width=10000"};
    for (size_t k = 0; k < sizeof late / sizeof late[0]; k++) {
        assert_int_equal(run((const char *[]){"run", SMALL, "--set", late[k], "--force", "--out",
                                              dir, NULL}),
                         2);
        char after[65536];
        slurp(summary, after, sizeof after);
        assert_string_equal(after, before);
    }
    FILE *f = fopen(movie, "w");
    fputs("an earlier movie", f);
    fclose(f);
    assert_int_equal(run((const char *[]){"run", SMALL, "--quiet", "--force", "--out", dir, NULL}),
                     0);
    assert_true(exists(summary));
    assert_false(exists(movie));
}

/* What a killed run leaves (atomic temporaries, movie frames) goes when the folder is run
 * again; files that are not the run's stay. */
static void test_rerun_clears_litter(void **state)
{
    (void)state;
    const char *dir = path_in("littered");
    char p[256];
    assert_int_equal(mkdir(dir, 0777), 0);
    const char *litter[] = {".exits.csv.0a1b2c", ".summary.json.ffffff", ".fields_phi.png.123456",
                            "movie.mp4.part.mp4", "movie_frames/frame_000000.png",
                            "movie_frames/ffmpeg.log"};
    snprintf(p, sizeof p, "%s/movie_frames", dir);
    assert_int_equal(mkdir(p, 0777), 0);
    for (size_t k = 0; k < sizeof litter / sizeof litter[0]; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, litter[k]);
        FILE *f = fopen(p, "w");
        assert_non_null(f);
        fclose(f);
    }
    const char *kept[] = {".notes.abcdef", "notes.txt", ".exits.csv.xyz"};
    for (size_t k = 0; k < sizeof kept / sizeof kept[0]; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, kept[k]);
        FILE *f = fopen(p, "w");
        fclose(f);
    }
    assert_int_equal(run((const char *[]){"run", SMALL, "--quiet", "--out", dir, NULL}), 0);
    for (size_t k = 0; k < sizeof litter / sizeof litter[0]; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, litter[k]);
        if (exists(p))
            fail_msg("%s was left", p);
    }
    snprintf(p, sizeof p, "%s/movie_frames", dir);
    assert_false(exists(p));
    for (size_t k = 0; k < sizeof kept / sizeof kept[0]; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, kept[k]);
        assert_true(exists(p));
    }
}

/* A resumed sweep clears what a killed run left in the folder it runs again; a study with a
 * value the outputs cannot honour is refused by --list. */
static void test_sweep_resume_clears_litter(void **state)
{
    (void)state;
    const char *study = path_in("tiny.ini");
    FILE *f = fopen(study, "w");
    /* Two apertures: one packing group, whose runs fork from one settled silo. */
    fputs("[grains]\ncount = 120\n[silo]\nwidth = 14\nheight = 40\naperture = 6, 8\n"
          "[output]\nsnapshot_scale = 3\n",
          f);
    fclose(f);
    const char *dir = path_in("tiny_sweep");
    const char *runs[] = {"disk_area_mu0.5_D6_r000", "disk_area_mu0.5_D8_r000"};
    const char *litter[] = {".exits.csv.0a1b2c", ".summary.json.abcdef", ".fields_vx.png.123abc",
                            ".config.ini.00ff00", ".study.json.abc123", ".error.txt.777777"};
    char p[512];
    snprintf(p, sizeof p, "mkdir -p '%s'", dir);
    assert_int_equal(system(p), 0);
    snprintf(p, sizeof p, "%s/.table.csv.0b0b0b", dir);
    FILE *t = fopen(p, "w");
    assert_non_null(t);
    fclose(t);
    for (size_t r = 0; r < 2; r++) {
        snprintf(p, sizeof p, "mkdir -p '%s/runs/%s'", dir, runs[r]);
        assert_int_equal(system(p), 0);
        for (size_t k = 0; k < sizeof litter / sizeof litter[0]; k++) {
            snprintf(p, sizeof p, "%s/runs/%s/%s", dir, runs[r], litter[k]);
            FILE *g = fopen(p, "w");
            assert_non_null(g);
            fclose(g);
        }
    }
    assert_int_equal(run((const char *[]){"sweep", study, "--quiet", "--out", dir, NULL}), 0);
    for (size_t r = 0; r < 2; r++) {
        snprintf(p, sizeof p, "%s/runs/%s/summary.json", dir, runs[r]);
        assert_true(exists(p));
        for (size_t k = 0; k < sizeof litter / sizeof litter[0]; k++) {
            snprintf(p, sizeof p, "%s/runs/%s/%s", dir, runs[r], litter[k]);
            if (exists(p))
                fail_msg("%s was left", p);
        }
    }
    snprintf(p, sizeof p, "%s/.table.csv.0b0b0b", dir);
    if (exists(p))
        fail_msg("%s was left", p);
    f = fopen(study, "w");
    fputs("[fields]\ncell = 1, 0.01\n", f);
    fclose(f);
    assert_int_equal(run((const char *[]){"sweep", study, "--list", "--out", path_in("nolist"),
                                          NULL}),
                     2);
    assert_contains(err_text, "fields.cell = 0.01 from");
    assert_string_equal(out_text, "");
}

/* Ctrl-C on a terminal reaches the whole process group, ffmpeg included: while the movie is
 * encoded it still means "stopped", status 130, no summary.json, no frames left. */
static void test_sigint_during_encoding(void **state)
{
    (void)state;
    if (system("command -v ffmpeg > /dev/null 2>&1") != 0)
        skip();
    const char *dir = path_in("movie_int");
    pid_t pid = start_as((const char *[]){"run", SMALL, "--movie", "--out", dir, NULL}, true);
    /* ffmpeg's log is opened by the encoder's child just before ffmpeg starts. */
    char log[256];
    snprintf(log, sizeof log, "%s/movie_frames/ffmpeg.log", dir);
    bool seen = false;
    for (int i = 0; i < 60000 && !seen; i++) {
        seen = exists(log);
        if (!seen)
            nanosleep(&(struct timespec){0, 1000000}, NULL);
        int st;
        if (!seen && waitpid(pid, &st, WNOHANG) == pid)
            fail_msg("the run ended before encoding was seen");
    }
    assert_true(seen);
    assert_int_equal(kill(-pid, SIGINT), 0);
    int rc = finish(pid);
    char summary[256];
    snprintf(summary, sizeof summary, "%s/summary.json", dir);
    if (rc == 0) {
        /* ffmpeg was done before the signal came: a complete result. */
        if (!exists(summary))
            fail_msg("status 0 without %s; stdout:\n%s\nstderr:\n%s", summary, out_text, err_text);
        return;
    }
    assert_int_equal(rc, 130);
    assert_contains(err_text, "stopped by SIGINT");
    assert_false(exists(summary));
    snprintf(summary, sizeof summary, "%s/movie_frames", dir);
    assert_false(exists(summary));
}

/* Messages that say what is wrong: fit's options and a table too wide to read. */
static void test_fit_messages(void **state)
{
    (void)state;
    const char *table = path_in("wide.csv");
    FILE *f = fopen(table, "w");
    for (int k = 0; k < 130; k++)
        fprintf(f, "%scol%d", k ? "," : "", k);
    fputs("\n", f);
    fclose(f);
    assert_true(run((const char *[]){"fit", table, NULL}) != 0);
    assert_contains(err_text, "wide.csv:1: the header has more than 128 columns");
    assert_int_equal(run((const char *[]){"fit", table, "--min-aperture", "nan", NULL}), 2);
    assert_contains(err_text, "--min-aperture needs a finite number >= 0, got 'nan'");
    assert_int_equal(run((const char *[]){"fit", table, "--min-aperture", "inf", NULL}), 2);
    assert_contains(err_text, "got 'inf'");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_version_and_help),
        cmocka_unit_test(test_every_command_has_help),
        cmocka_unit_test(test_unknown_command_and_option),
        cmocka_unit_test(test_bad_input_leaves_no_folder),
        cmocka_unit_test(test_not_regular_files_refused),
        cmocka_unit_test(test_print_config_round_trip),
        cmocka_unit_test(test_print_config_keeps_following),
        cmocka_unit_test(test_run_quiet_then_refuse_then_force),
        cmocka_unit_test(test_progress_on_terminal),
        cmocka_unit_test(test_progress_without_terminal),
        cmocka_unit_test(test_fit_prints_a_table),
        cmocka_unit_test(test_table_names_broken_runs),
        cmocka_unit_test(test_clogged_is_success),
        cmocka_unit_test(test_sigint_stops_cleanly),
        cmocka_unit_test(test_force_keeps_result_until_the_run_starts),
        cmocka_unit_test(test_rerun_clears_litter),
        cmocka_unit_test(test_sweep_resume_clears_litter),
        cmocka_unit_test(test_sigint_during_encoding),
        cmocka_unit_test(test_fit_messages),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
