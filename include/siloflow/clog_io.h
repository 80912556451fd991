/*
 * siloflow clog outputs: the static configuration of one clog with its contacts and blocking
 * arch (contacts.h) as a JSON file, and a picture of the clogged silo with the contact network
 * and the arch drawn over the grains (as Figure 1 of Goldberg, Carlevaro and Pugnaloni 2018).
 *
 *   DIR/clog_NNNN.json   grains, contacts, arch and side-to-side fraction (docs/outputs.md)
 *   DIR/clog_NNNN.png    the picture
 *
 * NNNN is the clog index, zero-padded to 4 digits (more digits above 9999). Every file is
 * written atomically (io.h). Functions return SF_OK or a negative sf_status with a message
 * naming the file; nothing here prints.
 */
#ifndef SILOFLOW_CLOG_IO_H
#define SILOFLOW_CLOG_IO_H

#include <stdbool.h>
#include <stddef.h>

#include <cjson/cJSON.h>

#include "siloflow/contacts.h"
#include "siloflow/silo.h"

#ifdef __cplusplus
extern "C" {
#endif

/** How a clog is saved. Start from sf_default_clog_save_def(). */
typedef struct sf_clog_save_def {
    bool png;          /**< also draw clog_NNNN.png (true) */
    double px_per_d;   /**< picture scale, pixels per d, 1 to 100 (16) */
    double height;     /**< height of the picture above the base, d; 0 = the arch's top plus
                            8 d, at least 10 d, at most the silo (0) */
    const char *title; /**< one line at the top (NULL: the clog index, shape, D, seed, time) */
} sf_clog_save_def;

sf_clog_save_def sf_default_clog_save_def(void);

/** The clog as a JSON document (the content of clog_NNNN.json); NULL when out of memory. */
cJSON *sf_clog_json(const sf_silo *silo, const sf_clog_record *rec, int index);

/**
 * Draws the silo's grains (true shapes, light grey; the arch's grains orange), the bonds of the
 * contact network between grain centres (grey; side-to-side bonds green; the arch's bonds red),
 * the contact points with the base (blue dots), the walls, base and outlet edges; PNG written
 * atomically to path.
 */
int sf_clog_write_png(const sf_silo *silo, const sf_clog_record *rec,
                      const sf_clog_save_def *def, int index, const char *path, char *msg,
                      size_t msg_len);

/**
 * Saves one clog: creates DIR if needed and writes DIR/clog_NNNN.json and (def->png)
 * DIR/clog_NNNN.png. def NULL means the defaults. A negative index is SF_ERR_INVALID.
 */
int sf_clog_save(const sf_silo *silo, const sf_clog_record *rec, const char *dir, int index,
                 const sf_clog_save_def *def, char *msg, size_t msg_len);

/**
 * Removes what sf_clog_save writes in DIR: every clog_N.json and clog_N.png (N of four digits or
 * more) and the temporaries a killed writer left of them (.clog_N.json.HEX); then DIR itself when
 * nothing else is in it. Other files are kept. A missing DIR is fine. SF_ERR_IO (naming the file)
 * when one cannot be removed.
 */
int sf_clog_clear(const char *dir, char *msg, size_t msg_len);

#ifdef __cplusplus
}
#endif

#endif
