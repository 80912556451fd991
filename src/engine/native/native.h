/*
 * The native soft-step engine's world (private to src/engine/native/).
 *
 * Bodies live in dense arrays kept in id order (removal compacts them), so a dense index is a
 * stable, address-free way to refer to a body within a step. Per-body data that the contact solver
 * reads and writes at random (velocities, the displacement since the start of the step and the
 * inverse masses) is packed in one 32-byte record per body (single precision) so that a contact
 * touches one cache line per body; everything else is a structure of arrays walked in order.
 */
#ifndef SILOFLOW_NATIVE_H
#define SILOFLOW_NATIVE_H

#include <stdint.h>

#include "../backend.h"
#include "collide.h"
#include "pool.h"

/* Solver state of one body; static bodies have zero inverse mass and never move. */
typedef struct nv_state {
    float vx, vy, w;     /* m/s, rad/s */
    float inv_mass;      /* 1/kg */
    float inv_inertia;   /* 1/(kg m^2) */
    float dpx, dpy, dq;  /* displacement and rotation since the start of the step, m and rad */
} nv_state;

/* A contact point as the views and the next step's warm start see it. */
typedef struct nv_point {
    double rax, ray, rbx, rby; /* anchors from the centroids at the start of the step, m */
    double sep;                /* separation: at the start of the step until the solve (which
                                * keeps it in its constraint), then at its end, m */
    double px, py;             /* point at the end of the step, m */
    /* Of the last substep, for the warm start, N s: the solver's own single-precision values
     * (rescaled with the substep, then rounded as the solver would round them). */
    float normal_impulse, tangent_impulse;
    double total_normal, total_tangent;     /* summed over the step's substeps, N s */
    uint32_t id;
} nv_point;

/* 224 bytes: the passes over a list of hundreds of thousands read it from memory. */
typedef struct nv_contact {
    int a, b;           /* dense body indices, a < b */
    int slot[2];        /* NV_LANES * wide + lane of each point's constraint */
    uint8_t count;      /* 1 or 2 */
    uint8_t frozen;     /* between two bodies at rest (asleep or static): kept, not solved */
    float friction;     /* as the solver uses it, in single precision */
    double nx, ny;      /* unit normal from a to b */
    double restitution;
    nv_point p[2];
} nv_contact;

/* A contact list being filled: the narrow phase's output on one thread. Beside each contact its
 * manifold as last computed, for reusing it (nv_collide_pair), in an array of its own so that
 * the passes over the contacts do not carry it; set only where a polygon or a wall is in the
 * pair and reuse is on. */
typedef struct nv_clist {
    nv_contact *c;
    nv_memo *m;
    int n, cap;
    int computed, reused; /* manifolds computed and reused while filling it */
    int memos_set;        /* some memo was written while filling it (else none is to be read) */
} nv_clist;

/*
 * A contact is four cache lines, and the passes over a list in its order read one or a few of
 * them, more slowly than the hardware's prefetching follows once the list is larger than the
 * cache: those this many places on are asked for in advance (a hint to the cache only).
 */
enum { NV_STREAM_AHEAD = 8 };

/* Asks for every cache line of contact c (for writing when `write`); a hint only. */
static inline void nv_prefetch_contact(const nv_contact *c, int write)
{
    for (int b = 0; b < (int)sizeof *c; b += 64) {
        if (write)
            __builtin_prefetch((const char *)c + b, 1);
        else
            __builtin_prefetch((const char *)c + b, 0);
    }
}

/* Contact points per constraint record (nv_wide). */
enum { NV_LANES = 4 };

/*
 * What the substep loop reads and writes, for four contact points side by side (lanes 0 to 3)
 * so that all are solved with the same instructions, in single precision. The lanes never
 * share a moving body. Bodies are named by their slot in w->state. Each lane reads bodies ra, rb
 * and writes wa, wb: a held body (static or asleep) is read as the zero slot (no velocity, no
 * displacement, no inverse mass, as such a body itself has, apart from a sleeper's mass) and
 * written to a sink slot past the last body (so constraints on one wall do not wait for each
 * other); an empty lane reads the zero slot and writes the sink. The inverse masses are read
 * with the velocities. 288 bytes (aligned to 16).
 */
typedef struct nv_wide {
    _Alignas(16) float nx[NV_LANES], ny[NV_LANES], mu[NV_LANES];
    float rna[NV_LANES], rnb[NV_LANES], rta[NV_LANES], rtb[NV_LANES]; /* cross(anchor, normal), cross(anchor, tangent), m */
    float sep0[NV_LANES];                 /* separation at the start of the step, m */
    float nmass[NV_LANES], tmass[NV_LANES]; /* effective masses, kg */
    float ln[NV_LANES], lt[NV_LANES];     /* impulses accumulated in the current substep, N s */
    int32_t wall[NV_LANES];               /* -1 when one body is static: the wall spring applies */
    int ra[NV_LANES], rb[NV_LANES], wa[NV_LANES], wb[NV_LANES];
    int next_free;                        /* 1: the next wide shares no moving body with this one */
} nv_wide;

/* Per point data used once per step, indexed by NV_LANES * wide + lane. */
typedef struct nv_extra {
    double approach;    /* relative normal velocity at the start of the step, m/s */
    double restitution;
    double total_normal, total_tangent; /* N s */
} nv_extra;

/*
 * The solver's schedule (solver.c). The constraints fall into groups (one chunk of contacts, one
 * colour, first or second points) whose wides share no moving body; a segment is a range of
 * wides swept either split among the threads (one group) or by thread 0 alone (small groups in
 * a row), with a barrier after each. With one thread the whole sweep is one segment.
 */
typedef struct nv_solver_buf {
    int cap_order;
    int *chunk_start; /* per chunk, the colour starts (NV_COLORS + 1) of its contact order */
    int *chunk_two;   /* per chunk and colour, the contacts with two points */
    int *group_q;     /* first wide of each group, and the end past the last */
    int *seg;         /* 4 per segment: first wide, end, kind (solver.c), first cut */
    int cap_chunk_start, cap_chunk_two, cap_group_q, cap_seg, nseg;
    int nchunks;
    int phases;       /* 0: one chunk; 1: chunks of bands swept by parity (solver.c) */
    int *member;      /* the contacts of each chunk, chunk after chunk */
    int *chunk_first; /* per chunk, where its contacts start in member (nchunks + 1) */
    int *chunk_owner; /* per chunk, the thread that sweeps it (bands) or 0 */
    int *cut;         /* per owned segment, threads + 1 wide offsets */
    int *tcount;      /* per thread and chunk: contacts counted, then where they go */
    int cap_member, cap_chunk_first, cap_chunk_owner, cap_cut, cap_tcount;
    uint64_t *used[SF_MAX_THREADS]; /* colours used at each body while colouring, per thread */
    int cap_used[SF_MAX_THREADS];
} nv_solver_buf;

/* The broad-phase grid's buffers, reused from step to step. */
typedef struct nv_grid {
    int cap_cells, cap_entries, cap_fill, cap_big, cap_small, cap_cell_of_small;
    int *cell_start; /* cap_cells + 1 */
    int *entries;    /* indices of the grains binned by cell, cell by cell */
    int *fill;       /* per thread and cell: grains counted, then the fill cursor */
    int *tawake;     /* per thread and cell: awake grains counted */
    int cap_tawake;
    int *big, *small; /* bodies too large for a cell, and the others */
    int *cell_of_small;
    double *sbox; /* boxes, centres and reach radii of the binned grains in cell order */
    int cap_sbox;
    int *awake;   /* per cell: binned grains awake (sleeping ones do not move) */
    int cap_awake;
    /* Bands: runs of whole cell rows holding about NV_BAND_GRAINS binned grains each, numbered
     * from the bottom; per body the band of its centre's row (large bodies too, clamped to the
     * grid). A contact touches bodies of one band or of two neighbouring ones, so the contacts
     * of bands two apart share no body (solver.c). */
    int *band, *row_band;
    int cap_band, cap_row_band, nbands;
} nv_grid;

/* Binned grains per band of the broad phase's grid (solver.c sweeps bands on separate threads). */
enum { NV_BAND_GRAINS = 512 };

typedef struct nv_world {
    sf_world_def def;

    /* bodies, dense, in id order */
    int n, cap;
    sf_body_id *id;
    uint8_t *type;      /* sf_shape_type */
    uint8_t *is_static;
    double *px, *py, *angle; /* centroid and angle */
    double *mass, *inertia, *area;
    double *radius;     /* disk radius, polygon skin-free circumradius, box/segment half diagonal */
    double *friction, *restitution;
    uint64_t *user;
    sf_vec2 *half_extents, *p1, *p2;
    int *vert_off, *vert_count; /* into the vertex pool (polygons and boxes) */
    nv_state *state;    /* n bodies, then during a solve the sink (n) and zero (n + 1) slots */
    /* per step scratch per body */
    double *cos_a, *sin_a;
    double *margin;     /* speculative reach of a body this step, m */
    double *box;        /* 4 per body: min x, min y, max x, max y */
    uint8_t *asleep;    /* dynamic body sleeping: held in place, solved as if static */
    double *rest_time;  /* how long the body has been slower than sleep_speed, s */
    double *imbalance;  /* 3 per body, sleep.c scratch: a sleeper's net impulse (x, y) and angular impulse in the step */
    int *active;        /* the dynamic bodies awake this step, in index order */
    int nactive, nsleeping;
    int moved_valid;    /* active still lists the bodies that moved in the last step */
    int quiet;          /* nothing was awake in the last step and nothing woke at its end */
    int *adj_start, *adj, *queue; /* contacts by body, for waking what touches a body */
    int cap_adj_start, cap_adj, cap_queue;

    /* vertex pool: local vertices about the centroid and their edge normals, and world vertices
     * and normals */
    int nverts, cap_verts;
    sf_vec2 *local, *local_n, *world_v, *world_n;

    /* contacts of the last step, and the previous step's during collide */
    int ncontacts, cap_contacts;
    nv_contact *contacts;
    nv_memo *memos;     /* beside contacts, the kept manifolds (nv_clist) */
    int nprev, cap_prev;
    nv_contact *prev;
    nv_memo *prev_memos;
    int *prev_head, *prev_next; /* previous contacts chained by body a */
    int *prev_b;        /* each previous contact's body b, beside the chain for the lookups */
    int cap_prev_head, cap_prev_next, cap_prev_b;
    int *index_scratch; /* per-thread chain heads and tails for indexing them on all threads */
    int cap_index_scratch;

    int nwide, cap_wide;
    nv_wide *wide;
    nv_extra *extra;
    int *color_order;   /* contacts by solver colour, then each contact's colour (sb.cap_order) */
    uint64_t *body_colors; /* per-body scratch of sleep.c, cap */

    /* removals not yet applied to the body arrays and the contacts (see nv_flush_removals) */
    uint8_t *dead;      /* removed, still in the arrays until the next compaction */
    int ndead;
    int *new_index;     /* compaction scratch: each body's index after it, -1 if removed */
    int contact_holes;  /* some contacts lost a body to a removal (a = b = -1), see nv_pack_contacts */
    int wake_pending;   /* a body was removed while some slept: wake their piles at the compaction */

    nv_grid grid;
    double dt;     /* the current step, s */
    double gravity_norm; /* m/s^2 */
    double h;      /* substep of the current step, s */
    double last_h; /* substep of the previous step, s (0 before the first) */
    sf_step_profile profile;
    double tick;   /* when the part of the step being timed began, s (nv_tick) */

    /* threads of a step: the pool (NULL for one thread), the threads the current step runs on
     * (the pool's, or 1 for a world too small to gain from more) and per-thread scratch */
    nv_pool *pool;
    int threads;
    nv_solver_buf sb;
    int lanes;     /* solver lanes per instruction: 4 (SSE2 or plain C) or 8 (AVX2); 0 until the
                    * first solve picks it (nv_solver_lanes) */
    nv_clist found[SF_MAX_THREADS]; /* the narrow phase's contacts of threads 1.. (broadphase.c) */
} nv_world;

/* Runs job(arg, t) on each of the world's threads (t = 0 on the caller) and waits for all. */
static inline void nv_run(nv_world *w, nv_job job, void *arg)
{
    if (w->threads > 1)
        nv_pool_run(w->pool, job, arg);
    else
        job(arg, 0);
}

/* The parts of a step that sf_step_profile times (names in sf_profile_phase_name). */
enum nv_phase {
    NV_PH_CONTACTS, NV_PH_BODIES, NV_PH_GRID, NV_PH_PAIRS, NV_PH_MERGE, NV_PH_WALLS,
    NV_PH_COLOR, NV_PH_SCHEDULE, NV_PH_FILL, NV_PH_SUBSTEPS, NV_PH_FINISH, NV_PH_SLEEP_CHECK
};
/* Ends the timing of part `phase` of the step (on thread 0, between jobs) and starts the next. */
void nv_tick(nv_world *w, enum nv_phase phase);

/* Barrier of the world's threads inside a job. */
static inline void nv_sync(nv_world *w)
{
    if (w->threads > 1)
        nv_pool_sync(w->pool);
}

/* bodies.c */
int nv_backend_add_body(void *impl, const sf_valid_body *b, sf_body_id id, char *msg, size_t len);
int nv_backend_remove_body(void *impl, sf_body_id id);
int nv_backend_body_count(const void *impl);
int nv_backend_get_body(const void *impl, int index, sf_body_view *out);
int nv_backend_find_body(const void *impl, sf_body_id id, sf_body_view *out);
int nv_backend_set_body_state(void *impl, sf_body_id id, sf_vec2 p, double angle, sf_vec2 v,
                              double omega);
int nv_grow_bodies(nv_world *w, int need);
/* Grow a scratch array to at least `need` elements, doubling; *cap is updated. Returns SF_OK or
 * SF_ERR_NOMEM, leaving the old array in place on failure. */
int nv_grow_ints(int **p, int *cap, int need);
int nv_grow_doubles(double **p, int *cap, int need);
int nv_find_index(const nv_world *w, sf_body_id id);
void nv_update_world_vertices(nv_world *w, int i);

/* Applies pending removals: compacts the body arrays (one pass for all the bodies removed since
 * the last one, keeping id order), then renames or drops the contacts' bodies. */
void nv_flush_removals(nv_world *w);
/* nv_flush_removals, then drops the contacts it left without bodies, so that the list holds only
 * contacts between current bodies (for the views and for walks over the contacts). The step
 * needs no packing: it skips those contacts when it takes the list as its previous one. */
void nv_pack_contacts(nv_world *w);

/* Sleeping (sleep.c) */
void nv_wake(nv_world *w, int i);
/* Wakes body i and every dynamic body connected to it through contacts (its pile); the contacts
 * must name current indices (nv_flush_removals). */
void nv_wake_connected(nv_world *w, int i);
/* Wakes every dynamic body connected through contacts to a body removed but not yet compacted
 * (the union of their piles, as waking them one removal at a time would). */
void nv_wake_removed(nv_world *w);
int nv_backend_wake(void *impl, sf_body_id id);
int nv_backend_sleeping_count(const void *impl);
int nv_backend_moved_bodies(const void *impl, const int **indices);
int nv_backend_get_motion(const void *impl, int index, sf_body_motion *out);
void nv_backend_set_sleep(void *impl, bool on);
/* The awake dynamic bodies into w->active. */
void nv_list_active(nv_world *w);
/* After a step: rest timers, waking by moving neighbours, falling asleep. */
void nv_update_sleep(nv_world *w);

/* A body that does not move this step: static, or asleep. */
static inline int nv_still(const nv_world *w, int i) { return w->is_static[i] | w->asleep[i]; }

/* broadphase.c: calls nv_collide_pair for every candidate pair in a fixed order */
int nv_find_pairs(nv_world *w);

/* contacts.c */
int nv_begin_contacts(nv_world *w);
/* The start of a quiet step (step.c): the list is the last step's, every contact kept. */
int nv_keep_contacts(nv_world *w);
/* The manifold of bodies a < b, appended to `out` when they are close enough. Reads the world
 * only, so threads may call it at once with their own lists. */
int nv_collide_pair(const nv_world *w, nv_clist *out, int a, int b);
/* Room for `need` contacts in `l`, doubling; SF_OK or SF_ERR_NOMEM (the list kept). */
int nv_grow_clist(nv_clist *l, int need);
/* The world's contact list (with its kept manifolds) as a list to fill, and back: the counts of
 * manifolds computed and reused while it was filled go to the step's profile. */
static inline nv_clist nv_contact_list(const nv_world *w)
{
    return (nv_clist){w->contacts, w->memos, w->ncontacts, w->cap_contacts, 0, 0, 0};
}
static inline void nv_set_contact_list(nv_world *w, const nv_clist *l)
{
    w->contacts = l->c;
    w->memos = l->m;
    w->ncontacts = l->n;
    w->cap_contacts = l->cap;
    w->profile.manifolds_computed += l->computed;
    w->profile.manifolds_reused += l->reused;
}
int nv_backend_contact_count(const void *impl);
int nv_backend_get_contact(const void *impl, int index, sf_contact_view *out);

/* solver.c */
/*
 * Lanes the solver of worlds created from now on uses: 4 when the processor has AVX2 (and the
 * build is for x86-64), else 2. `force` 2 or 4 sets it (4 only where AVX2 is there; returns the
 * value in force), 0 goes back to the processor's choice. Both paths give the same results bit
 * for bit: each lane does the same IEEE operations in the same order.
 */
int nv_solver_lanes(int force);
int nv_solve(nv_world *w, double dt);
void nv_finish_contacts(nv_world *w);

/* Body i as the narrow phase sees it (inline: called twice for every candidate pair). */
static inline void nv_body_shape(const nv_world *w, int i, nv_shape *s)
{
    s->center = (sf_vec2){w->px[i], w->py[i]};
    if (w->type[i] == SF_SHAPE_DISK) {
        s->kind = NV_CIRCLE;
        s->radius = w->radius[i];
        s->count = 0;
        s->v = s->n = NULL;
    } else {
        s->kind = NV_POLY;
        /* Only moving polygons are rounded: walls keep their exact faces. */
        s->radius = w->is_static[i] ? 0.0 : w->def.polygon_radius;
        s->count = w->vert_count[i];
        s->v = w->world_v + w->vert_off[i];
        s->n = w->world_n + w->vert_off[i];
    }
}

#endif
