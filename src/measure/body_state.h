/* What the measurement observers share about a body's state. */
#ifndef SILOFLOW_MEASURE_BODY_STATE_H
#define SILOFLOW_MEASURE_BODY_STATE_H

#include <math.h>
#include <stdbool.h>

#include "siloflow/engine.h"

/* True when every number of the body's state (position, angle, velocities) is finite. */
static inline bool sf_body_state_finite(const sf_body_view *b)
{
    return isfinite(b->position.x) && isfinite(b->position.y) && isfinite(b->angle) &&
           isfinite(b->velocity.x) && isfinite(b->velocity.y) && isfinite(b->angular_velocity);
}

#endif
