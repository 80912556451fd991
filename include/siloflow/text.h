/* A growable text buffer for building files and messages in memory. */
#ifndef SILOFLOW_TEXT_H
#define SILOFLOW_TEXT_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Start from {0}; s is NUL-terminated once anything was added; free(s) when done. */
typedef struct sf_text {
    char *s;    /**< the text (NULL until the first addition) */
    size_t n;   /**< its length, bytes */
    size_t cap; /**< allocated bytes */
    int oom;    /**< set once an allocation or a format failed; later additions are ignored */
} sf_text;

/** Appends printf-formatted text. */
void sf_text_printf(sf_text *t, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

#ifdef __cplusplus
}
#endif

#endif
