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
