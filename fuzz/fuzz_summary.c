/*
 * libFuzzer target: the summary reader (summary.json into the typed run record). Besides "no
 * crash, no sanitizer report": a document the reader accepts prints (sf_run_record_to_json) to
 * one that reads back to a record that prints the same.
 */
#include <cjson/cJSON.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/run_record.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char msg[4096];
    cJSON *doc = cJSON_ParseWithLength((const char *)data, size);
    if (!doc)
        return 0;
    sf_run_record r;
    sf_run_record_init(&r);
    if (sf_run_record_from_json(doc, &r, msg, sizeof msg) != SF_OK) {
        cJSON_Delete(doc);
        return 0;
    }
    cJSON_Delete(doc);
    cJSON *a = sf_run_record_to_json(&r);
    if (!a)
        abort();
    sf_run_record b;
    sf_run_record_init(&b);
    if (sf_run_record_from_json(a, &b, msg, sizeof msg) != SF_OK) {
        fprintf(stderr, "a printed record is refused: %s\n", msg);
        abort();
    }
    cJSON *c = sf_run_record_to_json(&b);
    char *ta = cJSON_PrintUnformatted(a), *tc = c ? cJSON_PrintUnformatted(c) : NULL;
    if (!ta || !tc || strcmp(ta, tc) != 0) {
        fprintf(stderr, "printed twice, the record differs:\n%s\n%s\n", ta ? ta : "(null)",
                tc ? tc : "(null)");
        abort();
    }
    free(ta);
    free(tc);
    cJSON_Delete(a);
    cJSON_Delete(c);
    sf_run_record_free(&r);
    sf_run_record_free(&b);
    return 0;
}
