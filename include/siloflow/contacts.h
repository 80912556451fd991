/*
 * siloflow contact networks: the contacts of a silo's static configuration (grain-grain,
 * grain-base, grain-wall) read from the engine's contact manifolds, the side-to-side
 * classification of polygon pairs, and the blocking arch of a clog (arch.h) on that network.
 *
 * Everything reads the silo and its world without changing them. Lengths and positions are in
 * m (the silo's world coordinates: the base is y = 0, the outlet centred on x = 0), impulses in
 * N s. Functions return SF_OK or a negative sf_status with a message; nothing prints.
 * docs/model.md ("Contacts of a clog") gives the definitions and tolerances.
 */
#ifndef SILOFLOW_CONTACTS_H
#define SILOFLOW_CONTACTS_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/arch.h"
#include "siloflow/engine.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Tolerances of the contact network. Start from sf_default_contact_def(). */
typedef struct sf_contact_def {
    double touch_tolerance;    /**< a pair is in contact when the smallest separation of its
                                    manifold is at most this, units of d (0: the surfaces
                                    touch or overlap) */
    double parallel_tolerance; /**< two faces are parallel when the angle between them is at
                                    most this, rad (0.05, about 2.9 degrees) */
} sf_contact_def;

sf_contact_def sf_default_contact_def(void);

/**
 * Side-to-side test of one engine contact: true when both bodies are polygons (or boxes), the
 * manifold has two points, both separations are at most touch_tolerance (m), and each body has
 * a face whose outward normal is within parallel_tolerance (rad) of the contact normal (n for a,
 * -n for b): two faces pressed flat against each other. False for anything involving a disk or
 * a segment, for one-point manifolds and for bodies not found in the world.
 */
bool sf_contact_side_to_side(const sf_world *world, const sf_contact_view *contact,
                             double touch_tolerance, double parallel_tolerance);

/** What a grain touches. */
typedef enum sf_contact_kind {
    SF_CONTACT_GRAIN = 0, /**< another grain */
    SF_CONTACT_BASE = 1,  /**< the base (either side of the outlet, or the closed gate) */
    SF_CONTACT_WALL = 2   /**< a side wall */
} sf_contact_kind;

/** One contact of the network. Grain-grain pairs have a < b; the normal points from a to b. */
typedef struct sf_silo_contact {
    sf_contact_kind kind;
    int a;                  /**< grain index */
    int b;                  /**< the other grain's index (SF_CONTACT_GRAIN), else -1 */
    unsigned base_side;     /**< SF_ARCH_BASE_LEFT or SF_ARCH_BASE_RIGHT for base contacts (0
                                 for a point inside the outlet on the closed gate), else 0 */
    int point_count;        /**< 1 or 2 */
    sf_vec2 normal;         /**< unit, from the grain a to the other body */
    sf_vec2 points[2];      /**< m */
    double separation[2];   /**< m, negative when overlapping */
    double normal_impulse;  /**< sum over the points, last step, N s */
    bool side_to_side;      /**< sf_contact_side_to_side (grain-grain contacts only) */
} sf_silo_contact;

/** The contact network of a silo at one moment. Free with sf_contact_network_free. */
typedef struct sf_contact_network {
    int node_count;              /**< grains in the world */
    int *grain;                  /**< grain index of each node, increasing */
    sf_vec2 *position;           /**< centroid of each node, m */
    double *angle;               /**< rad */
    unsigned *base;              /**< SF_ARCH_BASE_* flags of each node */
    int contact_count;           /**< contacts in touch (within touch_tolerance) */
    sf_silo_contact *contacts;   /**< sorted by kind, then a, then b */
    int grain_contacts;          /**< of which grain-grain */
    int side_to_side;            /**< of which side-to-side */
    double side_to_side_fraction; /**< side_to_side / grain_contacts (NaN when 0 contacts) */
    double x_left, x_right;      /**< outlet edges, m */
    double d;                    /**< reference diameter, m */
    sf_contact_def def;          /**< the tolerances used */
} sf_contact_network;

/**
 * Reads the contacts of the silo's last step: every engine contact involving a grain whose
 * smallest separation is at most touch_tolerance d, classified (grain, base, wall), grain-grain
 * pairs tested for side-to-side. Base contacts are those with a static box whose top is the
 * base line y = 0; their side is the side of the outlet the box lies on (for the closed gate,
 * which spans the outlet, the side of the contact point: x <= x_left or x >= x_right).
 * def NULL means the defaults. Fills *out (free it whatever happens).
 */
int sf_contact_network_read(const sf_silo *silo, const sf_contact_def *def,
                            sf_contact_network *out, char *msg, size_t msg_len);
void sf_contact_network_free(sf_contact_network *net);

/**
 * The blocking arch of a network (sf_arch_detect with the grains as nodes, grain-grain contacts
 * as bonds, base contacts as the flags, the outlet centre, equal masses): the arch's ids are
 * grain indices, lengths in m.
 */
int sf_contact_network_arch(const sf_contact_network *net, sf_arch *out, char *msg,
                            size_t msg_len);

/** Everything measured at one clog: the network and its arch. */
typedef struct sf_clog_record {
    sf_contact_network net;
    sf_arch arch;
} sf_clog_record;

/**
 * Reads the network of a silo and detects its arch, in one call (def NULL: defaults). The
 * descriptors for avalanches.csv are arch.found, arch.size, arch.aspect_ratio, arch.y_cm (m)
 * and net.side_to_side_fraction. Free with sf_clog_record_free whatever happens.
 */
int sf_clog_measure(const sf_silo *silo, const sf_contact_def *def, sf_clog_record *out,
                    char *msg, size_t msg_len);
void sf_clog_record_free(sf_clog_record *rec);

#ifdef __cplusplus
}
#endif

#endif
