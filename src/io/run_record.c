/* summary.json: one writer and one reader of the run record, every key named once below. */
#include "siloflow/run_record.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "siloflow/io.h"

/* Written and required only when the fields were sampled (fields.enabled). */
#define IF_SAMPLED 2u

#define FIELD(sec, key, type, member, flags)                                                       \
    {sec, key, type, offsetof(sf_run_record, member), sizeof(((sf_run_record *)0)->member), flags}

static const sf_record_field field_table[] = {
    FIELD("", "status", SF_RECORD_END_REASON, end, 0),
    FIELD("", "grains_exited", SF_RECORD_INT, grains_exited, 0),
    FIELD("", "grain_count", SF_RECORD_INT, grain_count, 0),
    FIELD("", "target_exits", SF_RECORD_INT, target_exits, 0),
    FIELD("", "escaped", SF_RECORD_INT, escaped, 0),
    FIELD("", "seed", SF_RECORD_U64, seed, 0),
    FIELD("", "wall_seconds", SF_RECORD_DOUBLE, wall_seconds, 0),
    FIELD("", "cpu_seconds", SF_RECORD_DOUBLE, cpu_seconds, SF_RECORD_OPTIONAL),
    FIELD("", "steps", SF_RECORD_LONG, steps, 0),
    FIELD("", "dt", SF_RECORD_DOUBLE, dt, 0),
    FIELD("", "sim_time", SF_RECORD_DOUBLE, sim_time, 0),
    FIELD("", "discharge_time", SF_RECORD_DOUBLE, discharge_time, 0),
    FIELD("", "version", SF_RECORD_TEXT, version, 0),
    FIELD("", "revision", SF_RECORD_TEXT, revision, SF_RECORD_OPTIONAL),
    FIELD("", "engine", SF_RECORD_TEXT, engine, 0),
    FIELD("", "snapshot_mid", SF_RECORD_TEXT, snapshot_mid, SF_RECORD_OPTIONAL),

    FIELD("grain", "kind", SF_RECORD_TEXT, grain.kind, 0),
    FIELD("grain", "sides", SF_RECORD_INT, grain.sides, 0),
    FIELD("grain", "area", SF_RECORD_DOUBLE, grain.area, 0),
    FIELD("grain", "mass", SF_RECORD_DOUBLE, grain.mass, 0),
    FIELD("grain", "circumradius", SF_RECORD_DOUBLE, grain.circumradius, 0),
    FIELD("grain", "inradius", SF_RECORD_DOUBLE, grain.inradius, 0),
    FIELD("grain", "side", SF_RECORD_DOUBLE, grain.side, 0),
    FIELD("grain", "perimeter", SF_RECORD_DOUBLE, grain.perimeter, 0),

    FIELD("settle", "open_time", SF_RECORD_DOUBLE, settle.open_time, 0),
    FIELD("settle", "steps", SF_RECORD_LONG, settle.steps, 0),
    FIELD("settle", "forced", SF_RECORD_BOOL, settle.forced, 0),
    FIELD("settle", "kinetic_energy", SF_RECORD_DOUBLE, settle.kinetic_energy, 0),
    FIELD("settle", "criterion_ke", SF_RECORD_DOUBLE, settle.criterion_ke, 0),
    FIELD("settle", "hold", SF_RECORD_DOUBLE, settle.hold, 0),

    FIELD("flow", "status", SF_RECORD_FLOW_STATUS, flow.status, 0),
    FIELD("flow", "note", SF_RECORD_TEXT, flow.note, SF_RECORD_OPTIONAL),
    FIELD("flow", "mass_rate", SF_RECORD_DOUBLE, flow.mass_rate, 0),
    FIELD("flow", "mass_rate_stderr", SF_RECORD_DOUBLE, flow.mass_rate_stderr, 0),
    FIELD("flow", "particle_rate", SF_RECORD_DOUBLE, flow.particle_rate, 0),
    FIELD("flow", "particle_rate_stderr", SF_RECORD_DOUBLE, flow.particle_rate_stderr, 0),
    FIELD("flow", "mass_rate_dimensionless", SF_RECORD_DOUBLE, flow.mass_rate_dimensionless, 0),
    FIELD("flow", "mass_rate_dimensionless_stderr", SF_RECORD_DOUBLE,
          flow.mass_rate_dimensionless_stderr, 0),
    FIELD("flow.window", "t0", SF_RECORD_DOUBLE, flow.t0, 0),
    FIELD("flow.window", "t1", SF_RECORD_DOUBLE, flow.t1, 0),
    FIELD("flow.window", "start_fraction", SF_RECORD_DOUBLE, flow.start_fraction, 0),
    FIELD("flow.window", "end_fraction", SF_RECORD_DOUBLE, flow.end_fraction, 0),
    FIELD("flow.window", "rank_start", SF_RECORD_INT, flow.rank_start, 0),
    FIELD("flow.window", "rank_end", SF_RECORD_INT, flow.rank_end, 0),
    FIELD("flow.window", "exits", SF_RECORD_INT, flow.exits, 0),
    FIELD("flow.window", "mass", SF_RECORD_DOUBLE, flow.mass, 0),
    FIELD("flow.method", "batches", SF_RECORD_INT, flow.batches, 0),

    FIELD("fields", "enabled", SF_RECORD_BOOL, fields.enabled, 0),
    FIELD("fields", "cell", SF_RECORD_DOUBLE, fields.cell, IF_SAMPLED),
    FIELD("fields", "every", SF_RECORD_INT, fields.every, IF_SAMPLED),
    FIELD("fields", "nx", SF_RECORD_INT, fields.nx, IF_SAMPLED),
    FIELD("fields", "ny", SF_RECORD_INT, fields.ny, IF_SAMPLED),
    FIELD("fields", "samples", SF_RECORD_LONG, fields.samples, IF_SAMPLED),

    FIELD("outlet", "velocity_fit", SF_RECORD_TEXT, outlet.velocity_fit, SF_RECORD_OPTIONAL),
    FIELD("outlet", "phi_fit", SF_RECORD_TEXT, outlet.phi_fit, SF_RECORD_OPTIONAL),
    FIELD("outlet", "v0", SF_RECORD_DOUBLE, outlet.v0, 0),
    FIELD("outlet", "v0_stderr", SF_RECORD_DOUBLE, outlet.v0_stderr, 0),
    FIELD("outlet", "velocity_r2", SF_RECORD_DOUBLE, outlet.velocity_r2, 0),
    FIELD("outlet", "phi0", SF_RECORD_DOUBLE, outlet.phi0, 0),
    FIELD("outlet", "phi0_stderr", SF_RECORD_DOUBLE, outlet.phi0_stderr, 0),
    FIELD("outlet", "nu", SF_RECORD_DOUBLE, outlet.nu, 0),
    FIELD("outlet", "nu_stderr", SF_RECORD_DOUBLE, outlet.nu_stderr, 0),
    FIELD("outlet", "phi_r2", SF_RECORD_DOUBLE, outlet.phi_r2, 0),
    FIELD("outlet", "bins", SF_RECORD_INT, outlet.bins, 0),
    FIELD("outlet", "strip", SF_RECORD_DOUBLE, outlet.strip, 0),
    FIELD("outlet", "bin", SF_RECORD_DOUBLE, outlet.bin, 0),
    FIELD("outlet", "samples", SF_RECORD_LONG, outlet.samples, 0),
    FIELD("outlet", "t0", SF_RECORD_DOUBLE, outlet.t0, 0),
    FIELD("outlet", "t1", SF_RECORD_DOUBLE, outlet.t1, 0),
    FIELD("outlet", "note", SF_RECORD_TEXT, outlet.note, SF_RECORD_OPTIONAL),

    FIELD("movie", "file", SF_RECORD_TEXT, movie.file, 0),
    FIELD("movie", "frames", SF_RECORD_INT, movie.frames, 0),
    FIELD("movie", "fps", SF_RECORD_INT, movie.fps, 0),
    FIELD("movie", "frame_interval", SF_RECORD_DOUBLE, movie.frame_interval, 0),

    FIELD("avalanches", "count", SF_RECORD_INT, avalanches.stats.count, 0),
    FIELD("avalanches", "clogged", SF_RECORD_INT, avalanches.stats.clogged, 0),
    FIELD("avalanches", "censored", SF_RECORD_INT, avalanches.stats.censored, 0),
    FIELD("avalanches", "mean_size", SF_RECORD_DOUBLE, avalanches.stats.mean_size, 0),
    FIELD("avalanches", "mean_size_stderr", SF_RECORD_DOUBLE, avalanches.stats.mean_size_stderr,
          0),
    FIELD("avalanches", "J50", SF_RECORD_DOUBLE, avalanches.stats.J50, 0),
    FIELD("avalanches", "J50_stderr", SF_RECORD_DOUBLE, avalanches.stats.J50_stderr,
          SF_RECORD_OPTIONAL),
    FIELD("avalanches", "arches", SF_RECORD_INT, avalanches.stats.arches, 0),
    FIELD("avalanches", "arch_size_mean", SF_RECORD_DOUBLE, avalanches.stats.arch_size_mean, 0),
    FIELD("avalanches", "arch_size_stderr", SF_RECORD_DOUBLE, avalanches.stats.arch_size_stderr,
          0),
    FIELD("avalanches", "side_to_side_mean", SF_RECORD_DOUBLE,
          avalanches.stats.side_to_side_mean, 0),
};
#undef FIELD

#define FIELD_COUNT ((int)(sizeof field_table / sizeof field_table[0]))

/* Keys outside the field table. */
static const char *const key_config = "config";
/* The method of the flow rate, constant for this program (written, not read). */
static const char *const method_section = "flow.method";
static const char *const method_name = "batch_ratio";
static const char *const method_description =
    "rate = exits (mass) in the window / its duration; standard error from consecutive batches "
    "of equal exit counts (ratio estimator)";

int sf_run_record_field_count(void) { return FIELD_COUNT; }

const sf_record_field *sf_run_record_field_at(int i)
{
    return i >= 0 && i < FIELD_COUNT ? &field_table[i] : NULL;
}

static void set_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

void sf_run_record_init(sf_run_record *r)
{
    memset(r, 0, sizeof *r);
    for (int i = 0; i < FIELD_COUNT; i++)
        if (field_table[i].type == SF_RECORD_DOUBLE)
            *(double *)((char *)r + field_table[i].offset) = NAN;
    r->flow.status = SF_FLOW_NOT_MEASURED;
}

void sf_run_record_free(sf_run_record *r)
{
    if (!r)
        return;
    cJSON_Delete(r->config);
    sf_run_record_init(r);
}

/* A section ("fields", "outlet") the record may lack altogether. */
static bool *section_presence(sf_run_record *r, const char *section)
{
    if (strcmp(section, "fields") == 0)
        return &r->fields.present;
    if (strcmp(section, "outlet") == 0)
        return &r->outlet.present;
    if (strcmp(section, "movie") == 0)
        return &r->movie.present;
    if (strcmp(section, "avalanches") == 0)
        return &r->avalanches.present;
    return NULL;
}

/* The object at a dotted section path under root ("" is root itself); created when asked. */
static cJSON *section_object(cJSON *root, const char *section, bool create)
{
    cJSON *obj = root;
    const char *p = section;
    while (obj && *p) {
        const char *dot = strchr(p, '.');
        size_t n = dot ? (size_t)(dot - p) : strlen(p);
        char name[32];
        if (n >= sizeof name)
            return NULL;
        memcpy(name, p, n);
        name[n] = '\0';
        cJSON *next = cJSON_GetObjectItemCaseSensitive(obj, name);
        if (!next && create) {
            next = cJSON_AddObjectToObject(obj, name);
            if (next && strcmp(section, method_section) == 0 && !dot) {
                cJSON_AddStringToObject(next, "name", method_name);
                cJSON_AddStringToObject(next, "description", method_description);
            }
        }
        obj = cJSON_IsObject(next) ? next : NULL;
        p += n;
        if (*p == '.')
            p++;
    }
    return obj;
}

static bool add_value(cJSON *obj, const sf_record_field *f, const sf_run_record *r)
{
    const char *v = (const char *)r + f->offset;
    cJSON *item = NULL;
    switch (f->type) {
    case SF_RECORD_INT: item = cJSON_CreateNumber(*(const int *)v); break;
    case SF_RECORD_LONG: item = cJSON_CreateNumber((double)*(const long *)v); break;
    case SF_RECORD_U64: {
        /* Exact digits: a double would round seeds above 2^53. */
        char text[32];
        snprintf(text, sizeof text, "%llu", (unsigned long long)*(const uint64_t *)v);
        item = cJSON_CreateRaw(text);
        break;
    }
    case SF_RECORD_DOUBLE: item = sf_json_number(*(const double *)v); break;
    case SF_RECORD_BOOL: item = cJSON_CreateBool(*(const bool *)v); break;
    case SF_RECORD_TEXT:
        if ((f->flags & SF_RECORD_OPTIONAL) && v[0] == '\0')
            return true;
        item = cJSON_CreateString(v);
        break;
    case SF_RECORD_END_REASON:
        item = cJSON_CreateString(sf_end_reason_name(*(const sf_end_reason *)v));
        break;
    case SF_RECORD_FLOW_STATUS:
        item = cJSON_CreateString(sf_flow_status_name(*(const sf_flow_status *)v));
        break;
    }
    if (!item)
        return false;
    if (!cJSON_AddItemToObject(obj, f->key, item)) {
        cJSON_Delete(item);
        return false;
    }
    return true;
}

cJSON *sf_run_record_to_json(const sf_run_record *r)
{
    if (!r)
        return NULL;
    cJSON *root = cJSON_CreateObject();
    bool ok = root != NULL;
    sf_run_record *mut = (sf_run_record *)r; /* section_presence only reads through it here */
    for (int i = 0; ok && i < FIELD_COUNT; i++) {
        const sf_record_field *f = &field_table[i];
        const bool *present = section_presence(mut, f->section);
        if (present && !*present)
            continue;
        if ((f->flags & IF_SAMPLED) && !r->fields.enabled)
            continue;
        cJSON *obj = section_object(root, f->section, true);
        ok = obj && add_value(obj, f, r);
    }
    if (ok && r->config) {
        cJSON *c = cJSON_Duplicate(r->config, true);
        ok = c && cJSON_AddItemToObject(root, key_config, c);
        if (!ok)
            cJSON_Delete(c);
    }
    if (!ok) {
        cJSON_Delete(root);
        return NULL;
    }
    return root;
}

static void full_key(const sf_record_field *f, char *buf, size_t len)
{
    snprintf(buf, len, "%s%s%s", f->section, f->section[0] ? "." : "", f->key);
}

/* Reads one value; false (with msg) when it is missing and required, or of the wrong type. */
static bool read_value(const cJSON *obj, const sf_record_field *f, sf_run_record *r, char *msg,
                       size_t len)
{
    char name[96];
    full_key(f, name, sizeof name);
    const cJSON *item = obj ? cJSON_GetObjectItemCaseSensitive(obj, f->key) : NULL;
    if (!item) {
        if (f->flags & SF_RECORD_OPTIONAL)
            return true;
        set_msg(msg, len, "key %s is missing", name);
        return false;
    }
    char *v = (char *)r + f->offset;
    /* Documents made by sf_run_record_to_json hold exact numbers as raw text. */
    const bool raw = cJSON_IsRaw(item) && item->valuestring;
    switch (f->type) {
    case SF_RECORD_INT:
    case SF_RECORD_LONG:
    case SF_RECORD_U64: {
        double x = cJSON_IsNumber(item) ? item->valuedouble : raw ? strtod(item->valuestring, NULL)
                                                                  : NAN;
        if (raw && f->type == SF_RECORD_U64 && isfinite(x)) {
            errno = 0;
            char *end;
            unsigned long long u = strtoull(item->valuestring, &end, 10);
            if (errno == 0 && *end == '\0' && item->valuestring[0] != '-') {
                *(uint64_t *)v = (uint64_t)u;
                return true;
            }
        }
        double lo = f->type == SF_RECORD_U64 ? 0.0 : f->type == SF_RECORD_INT ? -2147483648.0
                                                                              : -9.2e18;
        double hi = f->type == SF_RECORD_U64 ? 1.8446744073709552e19
                    : f->type == SF_RECORD_INT ? 2147483647.0
                                               : 9.2e18;
        if (!isfinite(x) || x != floor(x) || x < lo || x > hi) {
            set_msg(msg, len, "key %s: expected an integer", name);
            return false;
        }
        if (f->type == SF_RECORD_INT)
            *(int *)v = (int)x;
        else if (f->type == SF_RECORD_LONG)
            *(long *)v = (long)x;
        else
            *(uint64_t *)v = x >= 1.8446744073709552e19 ? UINT64_MAX : (uint64_t)x;
        return true;
    }
    case SF_RECORD_DOUBLE:
        if (cJSON_IsNull(item)) {
            *(double *)v = NAN;
            return true;
        }
        if (!cJSON_IsNumber(item) && !raw) {
            set_msg(msg, len, "key %s: expected a number or null", name);
            return false;
        }
        *(double *)v = raw ? strtod(item->valuestring, NULL) : item->valuedouble;
        return true;
    case SF_RECORD_BOOL:
        if (!cJSON_IsBool(item)) {
            set_msg(msg, len, "key %s: expected true or false", name);
            return false;
        }
        *(bool *)v = cJSON_IsTrue(item);
        return true;
    case SF_RECORD_TEXT:
        if (!cJSON_IsString(item)) {
            set_msg(msg, len, "key %s: expected a string", name);
            return false;
        }
        snprintf(v, f->size, "%s", item->valuestring);
        return true;
    case SF_RECORD_END_REASON:
        if (cJSON_IsString(item)) {
            for (int e = SF_END_COMPLETED; e <= SF_END_TIME_LIMIT; e++)
                if (strcmp(item->valuestring, sf_end_reason_name((sf_end_reason)e)) == 0) {
                    *(sf_end_reason *)v = (sf_end_reason)e;
                    return true;
                }
        }
        set_msg(msg, len, "key %s: expected \"completed\", \"clogged\" or \"time_limit\"", name);
        return false;
    case SF_RECORD_FLOW_STATUS:
        if (cJSON_IsString(item) && sf_flow_status_parse(item->valuestring,
                                                         (sf_flow_status *)v) == SF_OK)
            return true;
        set_msg(msg, len, "key %s: expected \"ok\", \"partial\" or \"not_measured\"", name);
        return false;
    }
    return false;
}

int sf_run_record_from_json(const cJSON *doc, sf_run_record *out, char *msg, size_t msg_len)
{
    if (!out)
        return SF_ERR_INVALID;
    sf_run_record_init(out);
    if (!cJSON_IsObject(doc)) {
        set_msg(msg, msg_len, "not a JSON object");
        return SF_ERR_INVALID;
    }
    for (int i = 0; i < FIELD_COUNT; i++) {
        const sf_record_field *f = &field_table[i];
        const cJSON *obj = section_object((cJSON *)doc, f->section, false);
        bool *present = section_presence(out, f->section);
        if (present) {
            *present = obj != NULL;
            if (!obj)
                continue;
        } else if (!obj) {
            set_msg(msg, msg_len, "section %s is missing", f->section);
            sf_run_record_free(out);
            return SF_ERR_INVALID;
        }
        if ((f->flags & IF_SAMPLED) && !out->fields.enabled)
            continue;
        if (!read_value(obj, f, out, msg, msg_len)) {
            sf_run_record_free(out);
            return SF_ERR_INVALID;
        }
    }
    const cJSON *conf = cJSON_GetObjectItemCaseSensitive(doc, key_config);
    if (cJSON_IsObject(conf)) {
        out->config = cJSON_Duplicate(conf, true);
        if (!out->config) {
            set_msg(msg, msg_len, "out of memory");
            sf_run_record_free(out);
            return SF_ERR_NOMEM;
        }
    }
    return SF_OK;
}

int sf_run_record_write(const char *path, const sf_run_record *r, char *msg, size_t msg_len)
{
    cJSON *doc = sf_run_record_to_json(r);
    if (!doc) {
        set_msg(msg, msg_len, "%s: out of memory", path);
        return SF_ERR_NOMEM;
    }
    int rc = sf_json_write(path, doc, msg, msg_len);
    cJSON_Delete(doc);
    return rc;
}

/* The exact digits of the first occurrence of "key" (cJSON keeps numbers as doubles only; the
 * writer puts the top-level key before the config object, which holds one of the same name). */
static bool exact_u64(const char *text, const char *key, double parsed, uint64_t *out)
{
    char quoted[64];
    snprintf(quoted, sizeof quoted, "\"%s\"", key);
    const char *p = strstr(text, quoted);
    if (!p)
        return false;
    p += strlen(quoted);
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
        p++;
    if (*p++ != ':')
        return false;
    while (*p == ' ' || *p == '\t' || *p == '\n' || *p == '\r')
        p++;
    if (*p < '0' || *p > '9')
        return false;
    errno = 0;
    char *end;
    unsigned long long v = strtoull(p, &end, 10);
    if (errno != 0 || (double)v != parsed)
        return false;
    *out = (uint64_t)v;
    return true;
}

int sf_run_record_read(const char *path, sf_run_record *out, char *msg, size_t msg_len)
{
    if (!path || !out)
        return SF_ERR_INVALID;
    sf_run_record_init(out);
    FILE *f = fopen(path, "rb");
    if (!f) {
        int e = errno;
        set_msg(msg, msg_len, "%s: %s", path, strerror(e));
        return e == ENOENT ? SF_ERR_NOT_FOUND : SF_ERR_IO;
    }
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode) || st.st_size > (64L << 20)) {
        fclose(f);
        set_msg(msg, msg_len, "%s: not a regular file of at most 64 MB", path);
        return SF_ERR_IO;
    }
    size_t n = (size_t)st.st_size;
    char *text = malloc(n + 1);
    if (!text) {
        fclose(f);
        set_msg(msg, msg_len, "%s: out of memory", path);
        return SF_ERR_NOMEM;
    }
    size_t got = fread(text, 1, n, f);
    int read_error = ferror(f);
    fclose(f);
    if (read_error || got != n) {
        free(text);
        set_msg(msg, msg_len, "%s: read error", path);
        return SF_ERR_IO;
    }
    text[n] = '\0';
    const char *end = NULL;
    cJSON *doc = cJSON_ParseWithOpts(text, &end, true);
    if (!doc) {
        set_msg(msg, msg_len, "%s: not a complete JSON document (truncated or corrupt%s)", path,
                n == 0 ? ": empty" : "");
        free(text);
        return SF_ERR_INVALID;
    }
    char why[256] = "";
    int rc = sf_run_record_from_json(doc, out, why, sizeof why);
    if (rc == SF_OK) {
        for (int i = 0; i < FIELD_COUNT; i++) {
            const sf_record_field *fl = &field_table[i];
            if (fl->type != SF_RECORD_U64 || fl->section[0])
                continue;
            const cJSON *s = cJSON_GetObjectItemCaseSensitive(doc, fl->key);
            uint64_t exact;
            if (cJSON_IsNumber(s) && exact_u64(text, fl->key, s->valuedouble, &exact))
                *(uint64_t *)((char *)out + fl->offset) = exact;
        }
    } else {
        set_msg(msg, msg_len, "%s: %s", path, why);
    }
    cJSON_Delete(doc);
    free(text);
    return rc;
}
