/*
 * The native engine's thread pool: POSIX threads, one job at a time, a generation-counted barrier.
 *
 * A waiting thread spins on an atomic word for a short while (the phases of a step are tens of
 * microseconds apart) and then sleeps on the pool's condition variable. A thread that changes a
 * word stores it and then broadcasts if anyone sleeps; a sleeper registers itself before its
 * last check of the word, under the mutex, so no wake-up is lost (both sides use sequentially
 * consistent atomics, so at least one of them sees the other).
 */
#include "pool.h"

#include <pthread.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <time.h>

#include "siloflow/engine.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
static inline void cpu_relax(void) { _mm_pause(); }
#else
static inline void cpu_relax(void) {}
#endif

/* Spins before sleeping: a few tens of microseconds. Waking a thread that sleeps takes about as
 * long on a loaded virtual machine, so a shorter spin made two threads slower than one on small
 * worlds (docs/engine.md, "Threads"). */
enum { SPIN = 2000 };

#ifdef SILOFLOW_PHASE_TIMES
static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}
/* The pool thread index of the calling thread (0 for the caller of nv_pool_run). */
static _Thread_local int my_t;
#endif

/* Per thread: time waited at barriers inside jobs, and when it finished its last job. Each is
 * written by its thread only and read by thread 0 after the barrier that ends a job. */
typedef struct timing {
    _Alignas(64) double wait, job_end;
} timing;

typedef struct worker {
    nv_pool *pool;
    int t;
    pthread_t thread;
} worker;

struct nv_pool {
    int threads;
    _Alignas(64) atomic_uint job_gen; /* incremented for each job (and to quit) */
    _Alignas(64) atomic_uint bar_gen; /* incremented when all threads reach a barrier */
    _Alignas(64) atomic_int bar_count;
    _Alignas(64) atomic_int sleepers;
    nv_job job;
    void *arg;
    int quit;
    int started; /* workers running */
    pthread_mutex_t lock;
    pthread_cond_t wake;
    worker workers[SF_MAX_THREADS];
    timing timing[SF_MAX_THREADS];
    double waited; /* summed over threads since the last nv_pool_take_wait (thread 0) */
};

static void wait_for(nv_pool *p, atomic_uint *word, unsigned value)
{
    for (int i = 0; i < SPIN; ++i) {
        if (atomic_load_explicit(word, memory_order_acquire) == value)
            return;
        cpu_relax();
    }
    pthread_mutex_lock(&p->lock);
    atomic_fetch_add(&p->sleepers, 1);
    while (atomic_load(word) != value)
        pthread_cond_wait(&p->wake, &p->lock);
    atomic_fetch_sub(&p->sleepers, 1);
    pthread_mutex_unlock(&p->lock);
}

static void publish(nv_pool *p, atomic_uint *word, unsigned value)
{
    atomic_store(word, value);
    if (atomic_load(&p->sleepers) > 0) {
        pthread_mutex_lock(&p->lock);
        pthread_cond_broadcast(&p->wake);
        pthread_mutex_unlock(&p->lock);
    }
}

static void barrier(nv_pool *p)
{
    /* The generation cannot move on before this thread arrives, so this is the current one. */
    const unsigned gen = atomic_load(&p->bar_gen);
    if (atomic_fetch_add(&p->bar_count, 1) == p->threads - 1) {
        atomic_store(&p->bar_count, 0);
        publish(p, &p->bar_gen, gen + 1);
    } else {
        wait_for(p, &p->bar_gen, gen + 1);
    }
}

void nv_pool_sync(nv_pool *p)
{
#ifdef SILOFLOW_PHASE_TIMES
    const double t0 = now();
    barrier(p);
    p->timing[my_t].wait += now() - t0;
#else
    barrier(p);
#endif
}

unsigned nv_pool_barriers(const nv_pool *p) { return atomic_load(&p->bar_gen); }

double nv_pool_take_wait(nv_pool *p)
{
    const double w = p->waited;
    p->waited = 0.0;
    return w;
}

static void *worker_main(void *arg)
{
    worker *me = arg;
    nv_pool *p = me->pool;
#ifdef SILOFLOW_PHASE_TIMES
    my_t = me->t;
#endif
    /* Counted from the pool's start: a job published before this thread ran is still its next. */
    unsigned seen = 0;
    for (;;) {
        wait_for(p, &p->job_gen, seen + 1);
        ++seen;
        if (p->quit)
            return NULL;
        p->job(p->arg, me->t);
#ifdef SILOFLOW_PHASE_TIMES
        p->timing[me->t].job_end = now();
#endif
        barrier(p);
    }
}

static void stop_workers(nv_pool *p)
{
    p->quit = 1;
    publish(p, &p->job_gen, atomic_load(&p->job_gen) + 1);
    for (int t = 1; t <= p->started; ++t)
        pthread_join(p->workers[t].thread, NULL);
}

nv_pool *nv_pool_create(int threads)
{
    if (threads < 2 || threads > SF_MAX_THREADS)
        return NULL;
    nv_pool *p = calloc(1, sizeof *p);
    if (!p)
        return NULL;
    p->threads = threads;
    atomic_init(&p->job_gen, 0);
    atomic_init(&p->bar_gen, 0);
    atomic_init(&p->bar_count, 0);
    atomic_init(&p->sleepers, 0);
    if (pthread_mutex_init(&p->lock, NULL) != 0) {
        free(p);
        return NULL;
    }
    if (pthread_cond_init(&p->wake, NULL) != 0) {
        pthread_mutex_destroy(&p->lock);
        free(p);
        return NULL;
    }
    for (int t = 1; t < threads; ++t) {
        p->workers[t] = (worker){p, t, 0};
        if (pthread_create(&p->workers[t].thread, NULL, worker_main, &p->workers[t]) != 0) {
            nv_pool_destroy(p);
            return NULL;
        }
        p->started = t;
    }
    return p;
}

void nv_pool_destroy(nv_pool *p)
{
    if (!p)
        return;
    stop_workers(p);
    pthread_cond_destroy(&p->wake);
    pthread_mutex_destroy(&p->lock);
    free(p);
}

int nv_pool_threads(const nv_pool *p) { return p ? p->threads : 1; }

void nv_pool_run(nv_pool *p, nv_job job, void *arg)
{
    p->job = job;
    p->arg = arg;
    publish(p, &p->job_gen, atomic_load(&p->job_gen) + 1);
    job(arg, 0);
#ifdef SILOFLOW_PHASE_TIMES
    /* The wait at the job's last barrier: each thread waited from its end for the last one. */
    p->timing[0].job_end = now();
    barrier(p);
    double last = 0.0;
    for (int t = 0; t < p->threads; ++t)
        last = p->timing[t].job_end > last ? p->timing[t].job_end : last;
    for (int t = 0; t < p->threads; ++t) {
        p->waited += p->timing[t].wait + (last - p->timing[t].job_end);
        p->timing[t].wait = 0.0;
    }
#else
    barrier(p);
#endif
}
