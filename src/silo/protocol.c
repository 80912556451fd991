/*
 * The protocols: the rules applied after each iteration of the silo (protocol.h). "none" is the
 * discharge of the flow-rate paper: settle, open, and end at the first of completion (the
 * target exits), a clog (protocol.clog_timeout without an exit) or protocol.max_time.
 */
#include <math.h>
#include <stdlib.h>

#include "protocol.h"

int sf_protocol_settle_test(sf_silo *s)
{
    const sf_silo_def *def = &s->def;
    const double scale = s->mass * s->g * def->d;
    const double mean_ke = s->in_world > 0 ? s->ke / s->in_world : 0.0;
    if (mean_ke < def->settle_ke * scale) {
        if (s->below_since < 0.0)
            s->below_since = s->time;
    } else {
        s->below_since = -1.0;
    }
    const double t = s->time - s->settle_start; /* s->time itself for the first fill */
    const bool settled = t >= def->settle_min_time && s->below_since >= 0.0 &&
                         s->time - s->below_since >= def->settle_hold;
    if (!settled && t < def->settle_max_time)
        return SF_OK;
    s->settle_forced = !settled;
    if (s->hold_open) {
        s->held = true;
        return SF_OK;
    }
    return sf_silo_open(s);
}

static void end_run(sf_silo *s, sf_end_reason why)
{
    s->end = why;
    s->phase = SF_PHASE_DONE;
}

static int test_none(sf_silo *s)
{
    if (s->phase == SF_PHASE_SETTLE)
        return sf_protocol_settle_test(s);
    const sf_silo_def *def = &s->def;
    if (s->exit_count >= s->target)
        end_run(s, SF_END_COMPLETED);
    else if (s->time - s->last_exit_time >= def->clog_timeout)
        end_run(s, SF_END_CLOGGED);
    else if (s->time - s->open_time >= def->max_time)
        end_run(s, SF_END_TIME_LIMIT);
    return SF_OK;
}

static const sf_protocol protocol_none = {"none", NULL, test_none};

/* protocol.max_time after the first opening: with a restart it bounds the whole run. */
static bool past_time_limit(const sf_silo *s)
{
    return s->open_time >= 0.0 && s->time - s->open_time >= s->def.max_time;
}

/*
 * Shared by the restart protocols after an iteration: the time limit over the whole run, and
 * the trigger of an avalanche at each opening. Returns true when the run has ended. At the time
 * limit an avalanche that is flowing is recorded as time_limit (censored); one that has not
 * started (a global refill still settling, or an outlet opening in this very step) is not
 * recorded: no grain of it could have left.
 */
static int restart_common(sf_silo *s, bool *ended)
{
    *ended = false;
    if (past_time_limit(s)) {
        int rc = SF_OK;
        if (s->flowing)
            rc = sf_silo_record_avalanche(s, SF_AVALANCHE_TIME_LIMIT);
        end_run(s, SF_END_TIME_LIMIT);
        *ended = true;
        return rc;
    }
    if (s->phase == SF_PHASE_DISCHARGE && !s->flowing && s->pending_act == ACT_NONE) {
        /* the outlet has just opened: the first avalanche of this fill starts there */
        s->flowing = true;
        s->avalanche_t0 = s->opened_at;
        s->avalanche_exits0 = s->exits_at_open;
        s->restarted = 0;
        s->triggers = 1;
    }
    return SF_OK;
}

/* After an avalanche: the run ends once protocol.clogs are recorded. */
static bool enough(sf_silo *s)
{
    if (s->avalanche_count < s->def.clogs)
        return false;
    end_run(s, SF_END_COMPLETED);
    return true;
}

/* local: every exit goes back on top at once; at a clog, the grains with a clear line to the
 * outlet go on top and the next avalanche starts. A trigger (the opening or a restart) after
 * which no grain leaves before the clog timeout released nothing: it is retried by another
 * restart, and the avalanche, counted from its first trigger, records how many it took. */
static int act_local(sf_silo *s)
{
    int rc = SF_OK;
    if (s->reinjected_upto < s->exit_count) {
        const int k = s->exit_count - s->reinjected_upto;
        int *which = malloc((size_t)k * sizeof *which);
        if (!which)
            return sf_silo_set_error(s, SF_ERR_NOMEM, "out of memory reinjecting %d grains", k);
        for (int i = 0; i < k; ++i)
            which[i] = sf_silo_exit_at(s, s->reinjected_upto + i)->grain;
        rc = sf_silo_reinject(s, which, k);
        free(which);
        s->reinjected_upto = s->exit_count;
    }
    if (rc == SF_OK && s->pending_act == ACT_RESTART) {
        s->pending_act = ACT_NONE;
        const int n = s->def.grain_count;
        int *which = malloc((size_t)n * sizeof *which);
        if (!which)
            return sf_silo_set_error(s, SF_ERR_NOMEM, "out of memory at a local restart");
        const int k = sf_silo_clear_line_grains(s, which, n);
        rc = k < 0 ? sf_silo_set_error(s, SF_ERR_NOMEM, "out of memory at a local restart")
                   : sf_silo_reinject(s, which, k);
        free(which);
        s->flowing = true;
        if (s->retry) { /* the same avalanche, triggered again */
            s->restarted += k;
            s->triggers++;
            s->retry = false;
        } else {
            s->avalanche_t0 = s->time;
            s->avalanche_exits0 = s->exit_count;
            s->restarted = k;
            s->triggers = 1;
        }
        s->last_exit_time = s->time; /* the clog timer starts again at the trigger */
    }
    return rc;
}

static int test_local(sf_silo *s)
{
    if (s->phase == SF_PHASE_SETTLE)
        return sf_protocol_settle_test(s);
    bool ended;
    int rc = restart_common(s, &ended);
    if (rc != SF_OK || ended)
        return rc;
    if (s->flowing && s->time - s->last_exit_time >= s->def.clog_timeout) {
        if (s->exit_count == s->avalanche_exits0) {
            /* a failed trigger: no grain got out before the arch formed again; trigger again */
            s->retry = true;
            s->pending_act = ACT_RESTART;
            return SF_OK;
        }
        if ((rc = sf_silo_record_avalanche(s, SF_AVALANCHE_CLOGGED)) != SF_OK)
            return rc;
        if (!enough(s))
            s->pending_act = ACT_RESTART;
    }
    return SF_OK;
}

/* global: a new fill, settled with the outlet closed, for every avalanche. */
static int act_global(sf_silo *s)
{
    if (s->pending_act != ACT_REFILL)
        return SF_OK;
    s->pending_act = ACT_NONE;
    return sf_silo_refill(s);
}

static int test_global(sf_silo *s)
{
    bool ended;
    /* a refill still settling when the time runs out: nothing has started, nothing is recorded */
    if (s->phase == SF_PHASE_SETTLE && !past_time_limit(s))
        return sf_protocol_settle_test(s);
    int rc = restart_common(s, &ended);
    if (rc != SF_OK || ended || !s->flowing)
        return rc;
    sf_avalanche_end end;
    if (s->exit_count - s->avalanche_exits0 >= s->target)
        end = SF_AVALANCHE_EMPTIED;
    else if (s->time - s->last_exit_time >= s->def.clog_timeout)
        end = SF_AVALANCHE_CLOGGED;
    else
        return SF_OK;
    if ((rc = sf_silo_record_avalanche(s, end)) != SF_OK)
        return rc;
    if (!enough(s))
        s->pending_act = ACT_REFILL;
    return SF_OK;
}

static const sf_protocol protocol_local = {"local", act_local, test_local};
static const sf_protocol protocol_global = {"global", act_global, test_global};

const sf_protocol *sf_protocol_for(const sf_silo_def *def)
{
    switch (def->restart) {
    case SF_RESTART_LOCAL:
        return &protocol_local;
    case SF_RESTART_GLOBAL:
        return &protocol_global;
    default:
        return &protocol_none;
    }
}
