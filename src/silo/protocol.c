/*
 * The protocols: the rules applied after each iteration of the silo (protocol.h). "none" is the
 * discharge of the flow-rate paper: settle, open, and end at the first of completion (the
 * target exits), a clog (protocol.clog_timeout without an exit) or protocol.max_time.
 */
#include <math.h>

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
    const bool settled = s->time >= def->settle_min_time && s->below_since >= 0.0 &&
                         s->time - s->below_since >= def->settle_hold;
    if (!settled && s->time < def->settle_max_time)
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

const sf_protocol *sf_protocol_for(const sf_silo_def *def)
{
    (void)def;
    return &protocol_none;
}
