/* Message accumulation and the INI loader shared by config.c and config_load.c. */
#ifndef SILOFLOW_CONFIG_LOAD_H
#define SILOFLOW_CONFIG_LOAD_H

#include <stddef.h>

#include "siloflow/config.h"

/* Errors beyond this many are counted but not written. */
#define SF_MSG_MAX_ERRORS 12

typedef struct sf_msg {
    char *buf;
    size_t len, used;
    int count;
} sf_msg;

void sf_msg_init(sf_msg *m, char *buf, size_t len);
void sf_msg_add(sf_msg *m, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

int sf_config_section_known(const char *section);
void sf_config_suggest_section(const char *section, char *out, size_t len);
/* "silo, grains, ...": every section name, in order. */
void sf_config_all_sections(char *out, size_t len);

/* Validates and stores one value; `where` labels it. Errors go to m. */
int sf_config_apply(sf_config *c, const char *section, const char *name, const char *value,
                    const char *where, sf_msg *m);

#endif
