/*
 * siloflow blocking arches: the arch that stops a discharge, found on a contact network given as
 * plain arrays (grain centres, ids, contact pairs, which grains rest on the base on either side
 * of the outlet). Nothing here knows of silos or engines; see contacts.h for building the
 * network from a clogged silo, and docs/model.md ("The blocking arch") for the definitions.
 *
 * Functions return SF_OK (0) or a negative sf_status (engine.h) with a message; nothing prints.
 */
#ifndef SILOFLOW_ARCH_H
#define SILOFLOW_ARCH_H

#include <stdbool.h>
#include <stddef.h>

#include "siloflow/engine.h"

#ifdef __cplusplus
extern "C" {
#endif

/** Where a grain touches the base (bit flags; a grain may carry both). */
enum {
    SF_ARCH_BASE_LEFT = 1u, /**< on the base left of the outlet */
    SF_ARCH_BASE_RIGHT = 2u /**< on the base right of the outlet */
};

/**
 * A contact network: one node per grain (its centre), one bond per contacting pair of grains.
 * Lengths in any one unit (m in siloflow), y upwards.
 */
typedef struct sf_arch_network {
    int node_count;
    const double *x, *y;   /**< centres, node_count each */
    const int *id;         /**< grain id of each node (NULL: the node index) */
    const double *mass;    /**< masses for y_cm (NULL: equal masses) */
    const unsigned *base;  /**< SF_ARCH_BASE_* flags of each node (NULL: none) */
    int bond_count;
    const int *bonds;      /**< 2 * bond_count node indices, pair k = (bonds[2k], bonds[2k+1]) */
    double outlet_x;       /**< abscissa of the outlet centre */
} sf_arch_network;

/**
 * The blocking arch. `path` is the shortest left-to-right chain before trimming, ordered from
 * the grain on the left part of the base to the one on the right part; the arch is the
 * contiguous part path[first .. first + size - 1] kept by the trimming.
 */
typedef struct sf_arch {
    bool found;          /**< false: no chain of contacts joins the two sides of the base */
    int path_length;     /**< grains on the shortest chain (0 when not found) */
    int *path;           /**< its node indices, left to right */
    int first;           /**< index in path of the arch's first (left) grain */
    int size;            /**< N, grains in the arch after trimming */
    int *nodes;          /**< the arch's node indices, left to right (size of them) */
    int *ids;            /**< the arch's grain ids, left to right */
    double height_sum;   /**< sum of the centres' y over the chain: what "lowest" minimises */
    double x_min, x_max; /**< leftmost and rightmost centres of the arch */
    double y_min, y_max; /**< lowest and highest centres of the arch */
    double aspect_ratio; /**< (x_max - x_min) / 2 / (y_max - y_min); NaN when y_max == y_min
                              (a single grain, or all centres at one height) */
    double y_cm;         /**< height of the arch's centre of mass (mass-weighted mean of y) */
} sf_arch;

/**
 * Finds the blocking arch of a network (docs/model.md):
 * 1. among all chains of bonded grains from a grain flagged SF_ARCH_BASE_LEFT to one flagged
 *    SF_ARCH_BASE_RIGHT, those with the fewest grains;
 * 2. among them the lowest: the smallest sum of the centres' heights; an exact tie goes to the
 *    chain whose grains have the smaller ids, compared from the right end;
 * 3. trimmed from the grain whose x is closest to outlet_x (the leftmost of equally close
 *    ones): walking right along the chain, grains are added while each lies no further left
 *    than the previous one (x >= previous x); then walking left likewise (x <= previous x).
 * No left or no right grain, or no chain between them, is not an error: found is false and the
 * descriptors are NaN. Bad input (negative counts, missing arrays, a bond naming a node out of
 * range or the same node twice, non-finite or non-positive numbers) is SF_ERR_INVALID or
 * SF_ERR_NONFINITE with a message. Fills *out (free it with sf_arch_free) whatever happens.
 * Cost O(nodes + bonds).
 */
int sf_arch_detect(const sf_arch_network *net, sf_arch *out, char *msg, size_t msg_len);

/** Frees the arrays of an arch and clears it (NULL is fine). */
void sf_arch_free(sf_arch *arch);

#ifdef __cplusplus
}
#endif

#endif
