/*
 * The silo's state, shared by the stepping (silo.c) and the protocols (protocol.c), and the
 * protocol interface.
 *
 * One step of a silo is, in the pattern of GSL's iterate-then-test loops:
 *   1. act:     the protocol carries out what its last test decided (a restart after a clog, a
 *               reinjection of exited grains, a refill), between two iterations so that every
 *               observer has seen the state that led to it;
 *   2. iterate: one engine step, then the bookkeeping of exits, escapes and removals
 *               (sf_silo_iterate; it decides nothing);
 *   3. test:    the protocol reads the silo and decides: open the outlet, end the run, or
 *               schedule an action for the next step.
 * A new protocol is a new sf_protocol in protocol.c; the driver loops never change.
 */
#ifndef SILOFLOW_SILO_PROTOCOL_H
#define SILOFLOW_SILO_PROTOCOL_H

#include "silo_internal.h"

typedef struct sf_protocol {
    const char *name;
    /* Before an iteration (may be NULL). */
    int (*act)(sf_silo *s);
    /* After an iteration. */
    int (*test)(sf_silo *s);
} sf_protocol;

typedef enum grain_state {
    GRAIN_IN = 0,     /* inside the silo (or falling through the outlet, not yet counted) */
    GRAIN_EXITED = 1, /* counted as discharged; never counted again */
    GRAIN_ESCAPED = 2 /* left through a wall, the base or the closed gate */
} grain_state;

typedef struct grain {
    sf_body_id id; /* -1 once removed from the world */
    unsigned char state;
    sf_vec2 p, v; /* centre and velocity after the previous step */
    double omega;
} grain;

struct sf_silo {
    sf_silo_def def;
    const sf_protocol *protocol; /* the rules applied after each iteration */
    sf_grain_geometry geom;
    double dt, g, mass;
    double x_left, x_right, half_width; /* outlet edges and inner wall abscissa, m */
    sf_world *world;
    sf_body_id gate;
    bool hold_open; /* settled: wait for the caller before opening (sf_silo_hold_open) */
    bool held;      /* the settling criterion held and the opening waits */
    grain *grains;
    int in_world; /* grains still in the world */
    sf_phase phase;
    sf_end_reason end;
    long steps, settle_steps;
    double time, open_time, last_exit_time, below_since;
    double settle_start;  /* when the current settling began (0, or the last refill), s */
    double opened_at;     /* the latest opening, s */
    int exits_at_open;    /* exit_count at the latest opening */
    int exit_capacity;    /* of exits (grows with reinjection and refills) */
    /* exits holds the ranks 0 .. min(exit_count, grain_count) - 1, then from index grain_count
     * the ranks exit_tail .. exit_count - 1 (exit_tail = grain_count until some are released:
     * sf_silo_release_exits) */
    int exit_tail;
    double last_exit_t;   /* the latest exit's t (as in exits), kept when it is dropped */
    /* avalanches (restart local or global) */
    sf_avalanche *avalanches;
    int avalanche_count, avalanche_capacity;
    bool flowing;          /* an avalanche is under way */
    int avalanche_exits0;  /* exit_count at its trigger */
    double avalanche_t0;   /* its trigger, s */
    int restarted;         /* grains its triggering restarts moved */
    int triggers;          /* its triggers so far: 1, plus the local restarts that let none out */
    bool retry;            /* local: the pending restart retries a trigger that let none out */
    int reinjected_upto;   /* exits already reinjected (local) */
    enum { ACT_NONE, ACT_RESTART, ACT_REFILL } pending_act;
    sf_rng rng;            /* reinjection */
    int refills;           /* global: fills made after the first */
    bool settle_forced;
    double ke;
    sf_exit_event *exits;
    int exit_count, escaped_count, target;
    sf_exit_event *pending; /* exits found in the current step, before sorting */
    sf_body_id *doomed;     /* bodies to remove after the current step */
    int failed;             /* sticky engine error */
    char error[512];
};


/* The protocol a definition asks for. */
const sf_protocol *sf_protocol_for(const sf_silo_def *def);

/* One engine step and its bookkeeping, without any rule. */
int sf_silo_iterate(sf_silo *s);

/* Shared by the protocols: the settling criterion during SETTLE (opens the outlet, or holds the
 * opening, when it is met). */
int sf_protocol_settle_test(sf_silo *s);

/* Actions the protocols take (silo.c). */
/* A new random fill, with the gate closed, phase SETTLE; the seed of the k-th refill is drawn
 * from the run's seed (docs/model.md). */
int sf_silo_refill(sf_silo *s);
/* Records an avalanche that ended now. */
int sf_silo_record_avalanche(sf_silo *s, sf_avalanche_end end);

int sf_silo_set_error(sf_silo *s, int status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
