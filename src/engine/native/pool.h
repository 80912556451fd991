/*
 * A small persistent thread pool for the native engine's step (private to src/engine/native/).
 *
 * nv_pool_run runs one job on every thread of the pool at once, the caller being thread 0, and
 * returns when all have finished it. Inside a job, nv_pool_sync is a barrier of all threads.
 * Waiting threads spin briefly and then sleep on a condition variable, so an idle pool costs
 * nothing and a shared machine is not flooded with spinning threads.
 */
#ifndef SILOFLOW_NATIVE_POOL_H
#define SILOFLOW_NATIVE_POOL_H

typedef struct nv_pool nv_pool;

/* A job: called once on each thread t = 0 .. threads - 1. */
typedef void (*nv_job)(void *arg, int t);

/* A pool of `threads` threads (2 .. SF_MAX_THREADS), the caller counted; NULL when the threads
 * could not be started. */
nv_pool *nv_pool_create(int threads);
void nv_pool_destroy(nv_pool *p);
int nv_pool_threads(const nv_pool *p);
/* Runs job(arg, t) on every thread and returns when all have returned. */
void nv_pool_run(nv_pool *p, nv_job job, void *arg);
/* Barrier of all threads, called by each thread of a running job the same number of times. */
void nv_pool_sync(nv_pool *p);

/* Barriers passed since the pool started (read between jobs). */
unsigned nv_pool_barriers(const nv_pool *p);
/* Seconds the threads spent waiting at barriers since the last call, summed over the threads
 * (read between jobs); measured only with SILOFLOW_PHASE_TIMES, else 0. */
double nv_pool_take_wait(nv_pool *p);

/* The part [lo, hi) of 0 .. n - 1 that thread t of `threads` takes: contiguous, in order. */
static inline void nv_split(int n, int t, int threads, int *lo, int *hi)
{
    *lo = (int)((long long)n * t / threads);
    *hi = (int)((long long)n * (t + 1) / threads);
}

#endif
