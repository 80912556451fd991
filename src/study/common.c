/* Helpers shared by the study files (study_internal.h): the configuration hash, whole-file
 * reading, table cells. The runner, the table and the fits use them; they use nothing of
 * those. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "study_internal.h"

uint64_t sf_study_config_hash(const char *text)
{
    uint64_t h = UINT64_C(0xcbf29ce484222325);
    const char *p = text;
    while (p && *p) {
        const char *e = strchr(p, '\n');
        size_t n = e ? (size_t)(e - p) : strlen(p);
        size_t k = 0;
        while (k < n && (p[k] == ' ' || p[k] == '\t'))
            k++;
        int skip = k == n || p[k] == '#' || p[k] == ';' || (k + 1 == n && p[k] == '\r');
        if (!skip) {
            for (size_t i = k; i < n; i++) {
                h ^= (unsigned char)p[i];
                h *= UINT64_C(0x100000001b3);
            }
            h ^= '\n';
            h *= UINT64_C(0x100000001b3);
        }
        p = e ? e + 1 : NULL;
    }
    return h;
}

char *sf_study_read_text(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    while (buf) {
        if (n + 1 >= cap) {
            char *b = realloc(buf, cap * 2);
            if (!b) {
                free(buf);
                buf = NULL;
                break;
            }
            buf = b;
            cap *= 2;
        }
        size_t r = fread(buf + n, 1, cap - n - 1, f);
        n += r;
        if (r == 0)
            break;
    }
    int err = ferror(f);
    fclose(f);
    if (!buf || err) {
        free(buf);
        return NULL;
    }
    buf[n] = '\0';
    if (len)
        *len = n;
    return buf;
}

/* ",x" with 10 significant digits, or "," for a value that is not finite. */
void sf_study_csv_number(sf_text *b, double x)
{
    if (isfinite(x))
        sf_text_printf(b, ",%.10g", x);
    else
        sf_text_printf(b, ",");
}
