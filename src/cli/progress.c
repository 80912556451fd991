/* Progress lines on standard error, shared by run, sweep and paper. */
#include "progress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

double sf_progress_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void sf_progress_init(sf_progress *p, bool quiet, double every)
{
    memset(p, 0, sizeof *p);
    p->on = !quiet;
    p->tty = isatty(STDERR_FILENO);
    p->every = every > 0.0 ? every : SF_PROGRESS_EVERY;
    p->next = 0.0; /* the first call prints */
}

bool sf_progress_due(sf_progress *p, bool final)
{
    if (!p->on)
        return false;
    if (p->tty)
        return true;
    if (final) {
        if (p->ended)
            return false;
        p->ended = true;
        return true;
    }
    double t = sf_progress_now();
    if (t < p->next)
        return false;
    /* The next line one interval after this one: a steady pace however late this call is. */
    p->next = t + p->every;
    return true;
}

void sf_progress_print(sf_progress *p, const char *line)
{
    if (p->tty) {
        fprintf(stderr, "\r%s\033[K", line);
        p->shown = true;
    } else {
        fprintf(stderr, "%s\n", line);
    }
    fflush(stderr);
}

void sf_progress_clear(sf_progress *p)
{
    if (p->shown) {
        fprintf(stderr, "\r\033[K");
        fflush(stderr);
        p->shown = false;
    }
}

void sf_progress_bar(double fraction, int width, char *buf, size_t len)
{
    if (!(fraction >= 0.0))
        fraction = 0.0;
    if (fraction > 1.0)
        fraction = 1.0;
    if (width < 1 || (size_t)width + 3 > len) {
        if (len)
            buf[0] = '\0';
        return;
    }
    int full = (int)floor(fraction * width + 1e-9);
    buf[0] = '[';
    for (int i = 0; i < width; i++)
        buf[1 + i] = i < full ? '#' : '.';
    buf[width + 1] = ']';
    buf[width + 2] = '\0';
}

void sf_progress_duration(double s, char *buf, size_t len)
{
    if (!(s >= 0.0)) {
        snprintf(buf, len, "?");
        return;
    }
    long t = (long)(s + 0.5);
    if (t >= 3600)
        snprintf(buf, len, "%ldh%02ldm", t / 3600, (t / 60) % 60);
    else if (t >= 60)
        snprintf(buf, len, "%ldm%02lds", t / 60, t % 60);
    else
        snprintf(buf, len, "%lds", t);
}

bool sf_progress_parse_every(const char *command, const char *text, double *every)
{
    char *end = NULL;
    double v = text ? strtod(text, &end) : NAN;
    if (!text || end == text || *end != '\0' || !isfinite(v) || v <= 0.0) {
        fprintf(stderr,
                "siloflow %s: --progress-every needs a number of seconds > 0, got '%s'\n",
                command, text ? text : "");
        return false;
    }
    *every = v;
    return true;
}

void sf_progress_sweep(const sf_sweep_progress *p, void *meter)
{
    sf_sweep_meter *m = meter;
    sf_progress *pr = &m->pr;
    const bool over = p->running == 0 && (p->stopping || (p->total > 0 &&
                                                          p->done + p->busy >= p->total));
    if (!sf_progress_due(pr, over))
        return;
    char eta[32], el[32], busy[80] = "", line[384];
    sf_progress_duration(p->eta, eta, sizeof eta);
    sf_progress_duration(p->elapsed, el, sizeof el);
    if (p->busy)
        snprintf(busy, sizeof busy, ", %d busy in another sweep", p->busy);
    if (p->stopping) {
        size_t n = strlen(busy);
        snprintf(busy + n, sizeof busy - n, p->running ? ", stopping" : ", stopped");
    }
    if (pr->tty) {
        char bar[32];
        sf_progress_bar(p->total > 0 ? (double)p->done / p->total : 0.0, 20, bar, sizeof bar);
        snprintf(line, sizeof line,
                 "%s %s %d/%d runs done, %d clogged, %d failed, %d running%s, %s, ETA %s",
                 m->what, bar, p->done, p->total, p->clogged, p->failed, p->running, busy, el,
                 eta);
    } else {
        snprintf(line, sizeof line,
                 "%s: %d/%d runs done, %d clogged, %d failed, %d running%s, %s elapsed, %s%s "
                 "left",
                 m->what, p->done, p->total, p->clogged, p->failed, p->running, busy, el,
                 p->eta > 0 ? "about " : "", eta);
    }
    sf_progress_print(pr, line);
}
