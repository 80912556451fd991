/* JSON documents, written atomically. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/io.h"

cJSON *sf_json_number(double v)
{
    if (!isfinite(v))
        return cJSON_CreateNull();
    char text[40];
    /* Whole numbers without an exponent, everything else as short as exactness allows. */
    if (v == floor(v) && fabs(v) < 1e15) {
        snprintf(text, sizeof text, "%.0f", v);
    } else {
        for (int prec = 1; prec <= 17; prec++) {
            snprintf(text, sizeof text, "%.*g", prec, v);
            if (strtod(text, NULL) == v)
                break;
        }
    }
    return cJSON_CreateRaw(text);
}

cJSON *sf_json_add_number(cJSON *object, const char *key, double v)
{
    cJSON *item = sf_json_number(v);
    if (!item)
        return NULL;
    if (!cJSON_AddItemToObject(object, key, item)) {
        cJSON_Delete(item);
        return NULL;
    }
    return item;
}

int sf_json_write(const char *path, const cJSON *root, char *msg, size_t msg_len)
{
    if (!root) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: no document to write", path);
        return SF_ERR_INVALID;
    }
    char *text = cJSON_Print(root);
    if (!text) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: out of memory while formatting JSON", path);
        return SF_ERR_NOMEM;
    }
    size_t n = strlen(text);
    sf_atomic_file *f;
    int rc = sf_atomic_open(path, &f, msg, msg_len);
    if (rc == SF_OK) {
        FILE *s = sf_atomic_stream(f);
        fwrite(text, 1, n, s);
        fputc('\n', s);
        rc = sf_atomic_commit(f, msg, msg_len);
    }
    cJSON_free(text);
    return rc;
}

/* ---- the avalanches object of summary.json ------------------------------------------------ */

/* Every key once: name, and where it lives (a double, or an int when the int member is set). */
static const struct {
    const char *key;
    size_t dbl, in;
    bool is_int;
} avalanche_keys[] = {
    {"count", 0, offsetof(sf_avalanche_stats, count), true},
    {"clogged", 0, offsetof(sf_avalanche_stats, clogged), true},
    {"censored", 0, offsetof(sf_avalanche_stats, censored), true},
    {"mean_size", offsetof(sf_avalanche_stats, mean_size), 0, false},
    {"mean_size_stderr", offsetof(sf_avalanche_stats, mean_size_stderr), 0, false},
    {"J50", offsetof(sf_avalanche_stats, J50), 0, false},
    {"arches", 0, offsetof(sf_avalanche_stats, arches), true},
    {"arch_size_mean", offsetof(sf_avalanche_stats, arch_size_mean), 0, false},
    {"arch_size_stderr", offsetof(sf_avalanche_stats, arch_size_stderr), 0, false},
    {"side_to_side_mean", offsetof(sf_avalanche_stats, side_to_side_mean), 0, false},
};
#define AVALANCHE_KEYS ((int)(sizeof avalanche_keys / sizeof avalanche_keys[0]))

cJSON *sf_json_avalanches(const sf_avalanche_stats *st)
{
    cJSON *o = cJSON_CreateObject();
    if (!o)
        return NULL;
    const char *base = (const char *)st;
    for (int i = 0; i < AVALANCHE_KEYS; i++) {
        double v;
        if (avalanche_keys[i].is_int) {
            int k;
            memcpy(&k, base + avalanche_keys[i].in, sizeof k);
            v = k;
        } else {
            memcpy(&v, base + avalanche_keys[i].dbl, sizeof v);
        }
        if (!sf_json_add_number(o, avalanche_keys[i].key, v)) {
            cJSON_Delete(o);
            return NULL;
        }
    }
    return o;
}

int sf_json_read_avalanches(const cJSON *obj, sf_avalanche_stats *st, char *msg, size_t msg_len)
{
    if (!cJSON_IsObject(obj)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "avalanches: not an object");
        return SF_ERR_INVALID;
    }
    char *base = (char *)st;
    for (int i = 0; i < AVALANCHE_KEYS; i++) {
        const cJSON *item = cJSON_GetObjectItemCaseSensitive(obj, avalanche_keys[i].key);
        double v = NAN;
        if (cJSON_IsNumber(item))
            v = item->valuedouble;
        else if (!cJSON_IsNull(item) || avalanche_keys[i].is_int) {
            if (msg && msg_len)
                snprintf(msg, msg_len, "avalanches.%s: %s", avalanche_keys[i].key,
                         item ? "not a number" : "missing");
            return SF_ERR_INVALID;
        }
        if (avalanche_keys[i].is_int) {
            const int k = (int)v;
            memcpy(base + avalanche_keys[i].in, &k, sizeof k);
        } else {
            memcpy(base + avalanche_keys[i].dbl, &v, sizeof v);
        }
    }
    return SF_OK;
}
