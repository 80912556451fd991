/* The key table behind config.h: where each key lives in sf_config. */
#ifndef SILOFLOW_CONFIG_KEYS_H
#define SILOFLOW_CONFIG_KEYS_H

#include <stddef.h>

#include "siloflow/config.h"

typedef struct sf_key_entry {
    sf_config_key key;
    size_t offset; /* of the field in sf_config: double, int, uint64_t or bool by key.type */
    /* "section.key" whose value this number key takes unless given, or NULL. */
    const char *follows;
} sf_key_entry;

extern const sf_key_entry sf_config_keys[];
extern const int sf_config_nkeys;

/* Section names in printing order, NULL-terminated. */
extern const char *const sf_config_sections[];

/* Indices of keys with rules of their own (looked up once, by name). */
int sf_config_index(const char *dotted);

/* Parses text for key i and stores it; on failure writes "what was wrong; allowed ..." to why. */
int sf_config_parse_value(sf_config *c, int i, const char *text, char *why, size_t why_len);

/* "allowed: ..." text for key i. */
void sf_config_allowed(int i, char *buf, size_t len);

/* Shortest decimal text that reads back to exactly x. */
void sf_config_format_double(double x, char *buf, size_t len);


#endif
