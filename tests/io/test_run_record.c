/* The run record: every field of summary.json survives a write and a read, the file holds no
 * key the record does not know, and broken files are told apart. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/run_record.h"
#include "siloflow/status.h"

static void *at(sf_run_record *r, const sf_record_field *f) { return (char *)r + f->offset; }

/* Every field gets a value of its type that differs from every other field's and from the
 * empty record's; the sampled fields are filled because fields.enabled is set below. */
static void fill(sf_run_record *r, sf_test_rng *rng)
{
    sf_run_record_init(r);
    for (int i = 0; i < sf_run_record_field_count(); i++) {
        const sf_record_field *f = sf_run_record_field_at(i);
        void *v = at(r, f);
        switch (f->type) {
        case SF_RECORD_INT: *(int *)v = 1000 + i; break;
        case SF_RECORD_LONG: *(long *)v = 3000000000L + i; break;
        case SF_RECORD_U64: *(uint64_t *)v = UINT64_MAX - (uint64_t)i; break; /* above 2^53 */
        case SF_RECORD_DOUBLE: *(double *)v = (sf_test_rng_uniform(rng) - 0.5) * 1e3 / 7.0; break;
        case SF_RECORD_BOOL: *(bool *)v = true; break;
        case SF_RECORD_TEXT: snprintf(v, f->size, "t%d \"q\"", i); break;
        case SF_RECORD_END_REASON: *(sf_end_reason *)v = SF_END_CLOGGED; break;
        case SF_RECORD_FLOW_STATUS: *(sf_flow_status *)v = SF_FLOW_PARTIAL; break;
        }
    }
    r->fields.present = r->outlet.present = r->movie.present = r->avalanches.present = true;
    r->fields.enabled = true;
    r->config = cJSON_Parse("{\"grains\": {\"count\": 200, \"shape\": \"disk\"}}");
    assert_non_null(r->config);
}

static void assert_same(sf_run_record *a, sf_run_record *b)
{
    for (int i = 0; i < sf_run_record_field_count(); i++) {
        const sf_record_field *f = sf_run_record_field_at(i);
        void *x = at(a, f), *y = at(b, f);
        bool same = true;
        switch (f->type) {
        case SF_RECORD_INT: same = *(int *)x == *(int *)y; break;
        case SF_RECORD_LONG: same = *(long *)x == *(long *)y; break;
        case SF_RECORD_U64: same = *(uint64_t *)x == *(uint64_t *)y; break;
        case SF_RECORD_DOUBLE: same = *(double *)x == *(double *)y; break;
        case SF_RECORD_BOOL: same = *(bool *)x == *(bool *)y; break;
        case SF_RECORD_TEXT: same = strcmp(x, y) == 0; break;
        case SF_RECORD_END_REASON: same = *(sf_end_reason *)x == *(sf_end_reason *)y; break;
        case SF_RECORD_FLOW_STATUS: same = *(sf_flow_status *)x == *(sf_flow_status *)y; break;
        }
        if (!same)
            fail_msg("field %s.%s did not survive the round trip", f->section, f->key);
    }
    assert_int_equal(a->fields.present, b->fields.present);
    assert_int_equal(a->outlet.present, b->outlet.present);
    assert_int_equal(a->movie.present, b->movie.present);
    assert_int_equal(a->avalanches.present, b->avalanches.present);
    assert_true(cJSON_Compare(a->config, b->config, true));
}

/* Leaves (non-object members) of a JSON object, counted recursively; arrays count once. */
static int count_leaves(const cJSON *o, const char *skip)
{
    int n = 0;
    const cJSON *c;
    cJSON_ArrayForEach(c, o)
    {
        if (skip && c->string && strcmp(c->string, skip) == 0)
            continue;
        n += cJSON_IsObject(c) ? count_leaves(c, NULL) : 1;
    }
    return n;
}

static void round_trip_every_field(void **state)
{
    (void)state;
    sf_test_rng rng = sf_test_rng_seed(42);
    sf_run_record a, b;
    fill(&a, &rng);
    char *dir = sf_test_tmpdir("record");
    char path[512], msg[512];
    sf_test_path(path, sizeof path, dir, "summary.json");
    assert_int_equal(sf_run_record_write(path, &a, msg, sizeof msg), SF_OK);
    int rc = sf_run_record_read(path, &b, msg, sizeof msg);
    if (rc != SF_OK)
        fail_msg("%s", msg);
    assert_same(&a, &b);

    /* The file holds the table's keys (the avalanches' among them), the constant method name
     * and description, and the configuration, and nothing else. */
    char *text = sf_test_read_file(path, NULL);
    assert_non_null(text);
    cJSON *doc = cJSON_Parse(text);
    assert_non_null(doc);
    assert_int_equal(count_leaves(doc, "config"), sf_run_record_field_count() + 2);
    cJSON_Delete(doc);
    free(text);
    sf_run_record_free(&a);
    sf_run_record_free(&b);
    sf_test_rmtree(dir);
}

/* The optional parts: without fields, outlet, movie, avalanches, notes or a snapshot the file
 * has none of their keys, and reads back empty. */
static void round_trip_minimal(void **state)
{
    (void)state;
    sf_run_record a, b;
    sf_run_record_init(&a);
    a.end = SF_END_COMPLETED;
    a.flow.status = SF_FLOW_OK;
    a.seed = 7;
    a.fields.present = true; /* present but not sampled: only "enabled" */
    cJSON *doc = sf_run_record_to_json(&a);
    assert_non_null(doc);
    const cJSON *fields = cJSON_GetObjectItem(doc, "fields");
    assert_non_null(fields);
    assert_int_equal(cJSON_GetArraySize(fields), 1);
    assert_null(cJSON_GetObjectItem(doc, "outlet"));
    assert_null(cJSON_GetObjectItem(doc, "movie"));
    assert_null(cJSON_GetObjectItem(doc, "avalanches"));
    assert_null(cJSON_GetObjectItem(doc, "snapshot_mid"));
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(cJSON_GetObjectItem(doc, "flow"), "mass_rate")));
    char msg[256];
    if (sf_run_record_from_json(doc, &b, msg, sizeof msg) != SF_OK)
        fail_msg("%s", msg);
    assert_true(b.fields.present && !b.fields.enabled);
    assert_false(b.outlet.present);
    assert_true(isnan(b.flow.mass_rate));
    assert_int_equal(b.seed, 7);
    cJSON_Delete(doc);
    sf_run_record_free(&a);
    sf_run_record_free(&b);
}

static void broken_files(void **state)
{
    (void)state;
    char *dir = sf_test_tmpdir("record");
    char path[512], msg[512];
    sf_run_record a, b;
    sf_run_record_init(&a);
    a.end = SF_END_CLOGGED;
    sf_test_path(path, sizeof path, dir, "summary.json");
    assert_int_equal(sf_run_record_read(path, &b, msg, sizeof msg), SF_ERR_NOT_FOUND);
    assert_int_equal(sf_run_record_write(path, &a, msg, sizeof msg), SF_OK);
    char *text = sf_test_read_file(path, NULL);
    assert_non_null(text);
    /* Cut in the middle: not a whole document. */
    text[strlen(text) / 2] = '\0';
    sf_test_write_file(path, text);
    assert_int_equal(sf_run_record_read(path, &b, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "summary.json"));
    assert_non_null(strstr(msg, "truncated"));
    /* Whole JSON, but a key missing: named. */
    sf_test_write_file(path, "{\"status\": \"completed\"}");
    assert_int_equal(sf_run_record_read(path, &b, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "grains_exited"));
    /* A flow status of earlier versions still reads. */
    cJSON *doc = sf_run_record_to_json(&a);
    cJSON *flow = cJSON_GetObjectItem(doc, "flow");
    cJSON_ReplaceItemInObject(flow, "status", cJSON_CreateString("too_few_exits"));
    if (sf_run_record_from_json(doc, &b, msg, sizeof msg) != SF_OK)
        fail_msg("%s", msg);
    assert_int_equal(b.flow.status, SF_FLOW_NOT_MEASURED);
    assert_int_equal(b.end, SF_END_CLOGGED);
    cJSON_Delete(doc);
    sf_run_record_free(&b);
    free(text);
    sf_test_rmtree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(round_trip_every_field),
        cmocka_unit_test(round_trip_minimal),
        cmocka_unit_test(broken_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
