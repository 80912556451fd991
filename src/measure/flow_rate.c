/* Mass and particle flow rates over a steady window, with batch-ratio standard errors. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/analysis.h"
#include "siloflow/flow_rate.h"

sf_flow_def sf_default_flow_def(void)
{
    /* 5 batches: over 12 seeds of the default run, the scatter of the particle rate between
     * runs matched the within-run error for 5 batches (ratio 1.04) but was 1.25 times that for
     * 10 and 1.5 times for 20 batches: the flow rate wanders on the scale of seconds. */
    return (sf_flow_def){.window_start = 0.1, .window_end = 0.7, .batches = 5};
}

const char *sf_flow_status_name(sf_flow_status s)
{
    switch (s) {
    case SF_FLOW_OK:
        return "ok";
    case SF_FLOW_PARTIAL:
        return "partial";
    case SF_FLOW_NOT_MEASURED:
        return "not_measured";
    }
    return "unknown";
}

int sf_flow_status_parse(const char *name, sf_flow_status *out)
{
    if (!name || !out)
        return SF_ERR_INVALID;
    for (int s = SF_FLOW_OK; s <= SF_FLOW_NOT_MEASURED; s++)
        if (strcmp(name, sf_flow_status_name((sf_flow_status)s)) == 0) {
            *out = (sf_flow_status)s;
            return SF_OK;
        }
    if (strcmp(name, "too_few_exits") == 0) {
        *out = SF_FLOW_NOT_MEASURED;
        return SF_OK;
    }
    return SF_ERR_INVALID;
}

static int say(char *msg, size_t len, int status, const char *fmt, ...)
{
    if (msg && len > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, len, fmt, ap);
        va_end(ap);
    }
    return status;
}

int sf_flow_rate_measure(const sf_exit_event *exits, int count, int initial_grains, double rho,
                         double d, double g, const sf_flow_def *def_in, sf_flow_rate *out,
                         char *msg, size_t msg_len)
{
    const sf_flow_def def = def_in ? *def_in : sf_default_flow_def();
    if (!out)
        return say(msg, msg_len, SF_ERR_INVALID, "no output given");
    *out = (sf_flow_rate){.status = SF_FLOW_NOT_MEASURED,
                          .t0 = NAN,
                          .t1 = NAN,
                          .mass_in_window = NAN,
                          .mass_rate = NAN,
                          .mass_rate_se = NAN,
                          .particle_rate = NAN,
                          .particle_rate_se = NAN,
                          .mass_rate_dimensionless = NAN,
                          .mass_rate_dimensionless_se = NAN};
    if (!isfinite(def.window_start) || !isfinite(def.window_end))
        return say(msg, msg_len, SF_ERR_NONFINITE, "flow window fractions must be finite");
    if (!(def.window_start >= 0.0 && def.window_start < def.window_end && def.window_end <= 1.0))
        return say(msg, msg_len, SF_ERR_INVALID,
                   "flow window %g..%g; allowed 0 <= window_start < window_end <= 1",
                   def.window_start, def.window_end);
    if (def.batches < 2)
        return say(msg, msg_len, SF_ERR_INVALID, "flow batches = %d; allowed >= 2", def.batches);
    if (initial_grains < 1 || count < 0 || (count > 0 && !exits))
        return say(msg, msg_len, SF_ERR_INVALID, "initial grains %d, exits %d; allowed >= 1, >= 0",
                   initial_grains, count);
    if (!(rho > 0.0) || !(d > 0.0) || !(g > 0.0) || !isfinite(rho) || !isfinite(d) || !isfinite(g))
        return say(msg, msg_len, SF_ERR_INVALID, "density %g, d %g, g %g; allowed finite and > 0",
                   rho, d, g);
    for (int i = 0; i < count; ++i) {
        if (!isfinite(exits[i].t) || !isfinite(exits[i].mass))
            return say(msg, msg_len, SF_ERR_NONFINITE, "exit %d has a non-finite time or mass",
                       i + 1);
        if (i > 0 && exits[i].t < exits[i - 1].t)
            return say(msg, msg_len, SF_ERR_INVALID,
                       "exit %d (t = %g s) comes before exit %d (t = %g s); exits must be in "
                       "time order",
                       i + 1, exits[i].t, i, exits[i - 1].t);
    }

    const double n = initial_grains;
    /* Small slack so that 0.1 * 2000 gives rank 200, not 201, despite rounding. */
    int i0 = (int)ceil(def.window_start * n - 1e-9 * n);
    int i1 = (int)floor(def.window_end * n + 1e-9 * n);
    if (i0 < 1)
        i0 = 1;
    if (i1 > initial_grains)
        i1 = initial_grains;
    out->rank_start = i0;
    out->rank_end = i1;
    out->exits_needed = i1;
    out->exits_in_window = i1 - i0;
    out->batches = def.batches;
    if (i1 - i0 < 2 * def.batches) {
        say(msg, msg_len, SF_OK,
            "the flow window (exits %d to %d of %d grains) holds %d exits; %d batches need at "
            "least %d",
            i0, i1, initial_grains, i1 - i0, def.batches, 2 * def.batches);
        return SF_OK;
    }
    /* A run that ended inside the window is measured over the exits it had there, when they
     * are enough for an error bar; the window then ends at its last exit. */
    sf_flow_status measured = SF_FLOW_OK;
    char partial_note[256] = "";
    if (count < i1) {
        const int last = count >= i0 ? count : i0;
        out->rank_end = last;
        out->exits_in_window = last - i0;
        if (last - i0 < 2 * def.batches) {
            say(msg, msg_len, SF_OK,
                "only %d grains left; the flow window (%g to %g of %d grains, exits %d to %d) "
                "holds %d of them, and %d batches need at least %d",
                count, def.window_start, def.window_end, initial_grains, i0, i1, last - i0,
                def.batches, 2 * def.batches);
            return SF_OK;
        }
        snprintf(partial_note, sizeof partial_note,
                 "the run ended after %d grains, inside the flow window (exits %d to %d): rates "
                 "over exits %d to %d",
                 count, i0, i1, i0, count);
        i1 = count;
        measured = SF_FLOW_PARTIAL;
    }
    out->t0 = exits[i0 - 1].t;
    out->t1 = exits[i1 - 1].t;
    if (!(out->t1 > out->t0)) {
        out->t0 = out->t1 = NAN;
        say(msg, msg_len, SF_OK, "the flow window has zero duration");
        return SF_OK;
    }

    const int nb = def.batches;
    double *buf = malloc(3 * (size_t)nb * sizeof *buf);
    if (!buf)
        return say(msg, msg_len, SF_ERR_NOMEM, "out of memory");
    double *cnt = buf, *mass = buf + nb, *dur = buf + 2 * nb;
    const int m = i1 - i0;
    for (int k = 0; k < nb; ++k) {
        /* batch k: exits of rank r_k + 1 .. r_{k+1}, between the times of ranks r_k and r_{k+1} */
        const int ra = i0 + (int)((long)k * m / nb), rb = i0 + (int)((long)(k + 1) * m / nb);
        double mk = 0.0;
        for (int r = ra + 1; r <= rb; ++r)
            mk += exits[r - 1].mass;
        cnt[k] = rb - ra;
        mass[k] = mk;
        dur[k] = exits[rb - 1].t - exits[ra - 1].t;
    }
    sf_batch_result pr, mr;
    int rc = sf_ratio_batches(cnt, dur, (size_t)nb, &pr);
    if (rc == SF_OK)
        rc = sf_ratio_batches(mass, dur, (size_t)nb, &mr);
    double total_mass = 0.0;
    for (int k = 0; k < nb; ++k)
        total_mass += mass[k];
    free(buf);
    if (rc != SF_OK)
        return say(msg, msg_len, rc, "flow rate batches are degenerate");
    const double unit = rho * sqrt(g) * pow(d, 1.5);
    out->status = measured;
    out->mass_in_window = total_mass;
    out->particle_rate = pr.mean;
    out->particle_rate_se = pr.se;
    out->mass_rate = mr.mean;
    out->mass_rate_se = mr.se;
    out->mass_rate_dimensionless = mr.mean / unit;
    out->mass_rate_dimensionless_se = mr.se / unit;
    say(msg, msg_len, SF_OK, "%s", measured == SF_FLOW_OK ? "ok" : partial_note);
    return SF_OK;
}

int sf_flow_rate_of_silo(const sf_silo *silo, const sf_flow_def *def, sf_flow_rate *out, char *msg,
                         size_t msg_len)
{
    const sf_silo_def *sd = sf_silo_get_def(silo);
    const double g = hypot(sd->world.gravity.x, sd->world.gravity.y);
    return sf_flow_rate_measure(sf_silo_exits(silo), sf_silo_exits_in_order(silo), sd->grain_count,
                                sd->density, sd->d, g, def, out, msg, msg_len);
}
