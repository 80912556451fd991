/*
 * siloflow outlet profiles: what crosses the aperture, as a function of the position x across it.
 *
 * In a strip of height `strip` just above the outlet (0 <= y <= strip d, x over the aperture)
 * divided into bins across x, averaged over samples:
 *   phi(x)  packing fraction from the exact grain/bin overlap areas (as in fields.h);
 *   v(x)    mean downward speed -vy of the grains whose centre lies in the bin, m/s;
 * and from the exit events (silo.h) of a time window:
 *   J(x)    mass flux density, kg/(m s): the mass of the grains that crossed the base line in
 *           the bin, over the bin width and the window's duration.
 * The self-similar forms of Janda et al. (PRL 108, 248001, 2012) are fitted by nonlinear least
 * squares (nlfit.h):
 *   v(x) = v0 sqrt(1 - (2x/D)^2),   phi(x) = phi0 (1 - (2x/D)^2)^(1/nu).
 *
 * x is measured from the outlet centre; D is the aperture width. Reported positions are in
 * units of d, everything else SI. Grains are chosen as in fields.h (dynamic, not UINT64_MAX).
 */
#ifndef SILOFLOW_PROFILES_H
#define SILOFLOW_PROFILES_H

#include <stddef.h>

#include "siloflow/engine.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Defaults of sf_profiles_def (also the configuration's defaults). */
#define SF_PROFILES_DEFAULT_STRIP 1.0
#define SF_PROFILES_DEFAULT_BIN 0.5

typedef struct sf_profiles_def {
    double strip; /**< height of the strip above the base, units of d, > 0 (1) */
    double bin;   /**< bin width across the aperture, units of d, > 0 (0.5) */
} sf_profiles_def;

sf_profiles_def sf_default_profiles_def(void);

/** One bin across the aperture. */
typedef struct sf_profile_bin {
    double x;      /**< bin centre from the outlet centre, units of d */
    double phi;    /**< packing fraction in the strip */
    double v;      /**< mean downward speed -vy, m/s; NaN when count == 0 */
    double vx;     /**< mean horizontal velocity, m/s; NaN when count == 0 */
    long count;    /**< (grain, sample) pairs behind v and vx */
    double flux;   /**< mass flux density through the base line, kg/(m s); NaN before
                        sf_profiles_set_exits() */
    long exits;    /**< exit events counted in the bin */
} sf_profile_bin;

/** The fits across the aperture. A failed fit leaves its values NaN (its *_ok is 0). The
 * packing-fraction fit fails also when nu comes out negative or unbounded (1/nu <= 0, or its
 * one-sigma interval reaching 0). */
typedef struct sf_outlet_fit {
    double v0, v0_stderr;     /**< m/s */
    double velocity_r2;
    int velocity_ok;
    double phi0, phi0_stderr;
    double nu, nu_stderr;
    double phi_r2;
    int phi_ok;
    int points_velocity, points_phi; /**< bins used */
} sf_outlet_fit;

typedef struct sf_profiles sf_profiles;

/**
 * Profiles across the outlet [x_left, x_right] (m, at y = 0) for a reference length d (m).
 * SF_ERR_INVALID (message names "fields.strip" or "fields.bin") on bad values.
 */
int sf_profiles_create(const sf_profiles_def *def, double d, double x_left, double x_right,
                       sf_profiles **out, char *msg, size_t msg_len);
/** The same for the outlet of a built silo (sf_silo_outlet). */
int sf_profiles_create_for_silo(const sf_profiles_def *def, const sf_silo *silo,
                                sf_profiles **out, char *msg, size_t msg_len);
void sf_profiles_destroy(sf_profiles *p);

/** One sample of the strip from a world, or from n body views. */
int sf_profiles_sample(sf_profiles *p, const sf_world *world);
int sf_profiles_sample_bodies(sf_profiles *p, const sf_body_view *bodies, int n);
long sf_profiles_samples(const sf_profiles *p);

/**
 * Counts the exit events with t0 <= t < t1 (s since opening) into the flux density, replacing
 * any earlier count. Needs t1 > t0.
 */
int sf_profiles_set_exits(sf_profiles *p, const sf_exit_event *events, int n, double t0,
                          double t1);

int sf_profiles_bin_count(const sf_profiles *p);
int sf_profiles_bin(const sf_profiles *p, int k, sf_profile_bin *out);
/** Aperture width D, m. */
double sf_profiles_aperture(const sf_profiles *p);
/** Aperture width D in units of d. */
double sf_profiles_aperture_d(const sf_profiles *p);

/**
 * Fits both forms to the bins that have data (v: count > 0; phi: every bin once sampled).
 * Returns SF_OK even when a fit fails (its *_ok says so, the reason is in msg); SF_ERR_INVALID
 * only for bad arguments.
 */
int sf_profiles_fit(const sf_profiles *p, sf_outlet_fit *out, char *msg, size_t msg_len);

/** The fitted forms, for plotting: x in units of d. */
double sf_profile_velocity_model(double v0, double aperture_d, double x);
double sf_profile_phi_model(double phi0, double nu, double aperture_d, double x);

#ifdef __cplusplus
}
#endif

#endif
