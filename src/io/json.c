/* JSON documents, written atomically. */
#include <stdlib.h>
#include <string.h>

#include "siloflow/io.h"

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
