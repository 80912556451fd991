/* Study files: parsing, checking every combination, run names and configurations. */
#include "siloflow/study.h"

#include <ctype.h>
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config/config_load.h"
#include "config/ini.h"
#include "siloflow/status.h"
#include "study_internal.h"

/* ---- parsing -------------------------------------------------------------------------------- */

typedef struct parse_state {
    sf_study *study;
    const char *name; /* file name for messages */
    int line;         /* of the entry being read */
    char *msg;
    size_t msg_len;
    size_t used;
    int errors;
} parse_state;

static void add_error(parse_state *ps, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void add_error(parse_state *ps, const char *fmt, ...)
{
    ps->errors++;
    if (!ps->msg || ps->used + 1 >= ps->msg_len)
        return;
    if (ps->used > 0)
        ps->msg[ps->used++] = '\n';
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(ps->msg + ps->used, ps->msg_len - ps->used, fmt, ap);
    va_end(ap);
    if (n > 0)
        ps->used += (size_t)n < ps->msg_len - ps->used ? (size_t)n : ps->msg_len - ps->used - 1;
}

static int parse_u64(const char *s, uint64_t *out)
{
    if (!*s || *s == '-' || *s == '+')
        return -1;
    char *end;
    errno = 0;
    unsigned long long v = strtoull(s, &end, 10);
    if (errno || *end)
        return -1;
    *out = (uint64_t)v;
    return 0;
}

static int on_section(void *user, const char *section, const char *where)
{
    parse_state *ps = user;
    if (strcmp(section, "sweep") == 0 || sf_config_section_known(section))
        return 0;
    char hint[80], sections[200], q[80];
    sf_config_suggest_section(section, hint, sizeof hint);
    sf_config_all_sections(sections, sizeof sections);
    sf_ini_quote(q, sizeof q, section, 60);
    add_error(ps, "%s: unknown section [%s]%s; sections: sweep, %s", where, q, hint, sections);
    return 1;
}

static void on_error(void *user, const char *message)
{
    add_error(user, "%s", message);
}

/* Checks every comma-separated item of value that is not a range as the configuration would
 * read it. Returns 1 (after reporting) when one is refused. */
static int check_items(parse_state *ps, const char *key, const char *value, const char *where)
{
    char *copy = strdup(value);
    if (!copy) {
        add_error(ps, "out of memory");
        return 1;
    }
    int bad = 0;
    for (char *p = copy; p && !bad;) {
        char *comma = strchr(p, ',');
        if (comma)
            *comma++ = '\0';
        while (isspace((unsigned char)*p))
            p++;
        size_t n = strlen(p);
        while (n > 0 && isspace((unsigned char)p[n - 1]))
            p[--n] = '\0';
        if (*p && !strchr(p, ':')) {
            sf_config c;
            sf_config_default(&c);
            char m[1024];
            if (sf_config_set_value(&c, key, p, where, m, sizeof m) != SF_OK) {
                add_error(ps, "%s", m);
                bad = 1;
            }
        }
        p = comma;
    }
    free(copy);
    return bad;
}

static int handler(void *user, const char *section, const char *name, const char *value,
                   const char *where_line, int line)
{
    parse_state *ps = user;
    sf_study *st = ps->study;
    ps->line = line;
    const int errors = ps->errors;
    char q[96], qn[96];
    sf_ini_quote(q, sizeof q, value, 72);
    sf_ini_quote(qn, sizeof qn, name, 60);
    if (strcmp(section, "sweep") == 0) {
        if (strcmp(name, "realizations") == 0) {
            uint64_t v;
            if (parse_u64(value, &v) != 0 || v < 1 || v > 100000)
                add_error(ps, "%s: sweep.realizations: '%s' is not an integer in [1, 100000]",
                          where_line, q);
            else
                st->realizations = (int)v;
        } else if (strcmp(name, "base_seed") == 0) {
            if (parse_u64(value, &st->base_seed) != 0)
                add_error(ps, "%s: sweep.base_seed: '%s' is not an integer in [0, 2^64-1]",
                          where_line, q);
        } else if (strcmp(name, "reuse_packing") == 0) {
            static const char *const yes[] = {"true", "yes", "on", "1"}, *const no[] = {
                "false", "no", "off", "0"};
            int v = -1;
            for (int i = 0; i < 4; i++) {
                if (strcasecmp(value, yes[i]) == 0)
                    v = 1;
                if (strcasecmp(value, no[i]) == 0)
                    v = 0;
            }
            if (v < 0)
                add_error(ps,
                          "%s: sweep.reuse_packing: '%s' is not a boolean; allowed: true or "
                          "false (or yes/no, on/off, 1/0)",
                          where_line, q);
            else
                st->reuse_packing = v;
        } else {
            add_error(ps,
                      "%s: unknown key sweep.%s; keys of [sweep]: realizations, base_seed, "
                      "reuse_packing",
                      where_line, qn);
        }
        return ps->errors > errors;
    }
    char key[64];
    if ((size_t)snprintf(key, sizeof key, "%s.%s", section, name) >= sizeof key) {
        add_error(ps, "%s: key %s.%s is too long", where_line, section, qn);
        return ps->errors > errors;
    }
    if (strcmp(key, "run.seed") == 0) {
        add_error(ps,
                  "%s: run.seed cannot be set in a study: each realisation's seed comes from "
                  "[sweep] base_seed (set that instead)",
                  where_line);
        return ps->errors > errors;
    }
    char why[256];
    char **values = NULL;
    int count = 0;
    if (sf_study_expand_value(value, &values, &count, why, sizeof why) != SF_OK) {
        add_error(ps, "%s: %s = %s: %s", where_line, key, q, why);
        return ps->errors > errors;
    }
    /* Each value on its own, so a bad one is named with its line before any combination:
     * first every listed item as written (so "200.0" or "0x10" are refused for an integer key
     * as in a configuration file), then every value of the expansion. */
    int bad = check_items(ps, key, value, where_line);
    for (int v = 0; v < count && !bad; v++) {
        sf_config c;
        sf_config_default(&c);
        char m[1024];
        if (sf_config_set_value(&c, key, values[v], where_line, m, sizeof m) != SF_OK) {
            add_error(ps, "%s", m);
            bad = 1;
        }
    }
    if (bad) {
        sf_study_free_values(values, count);
        return ps->errors > errors;
    }
    sf_study_axis *axes = realloc(st->axes, (size_t)(st->axis_count + 1) * sizeof *axes);
    if (!axes) {
        sf_study_free_values(values, count);
        add_error(ps, "out of memory");
        return 1;
    }
    st->axes = axes;
    sf_study_axis *a = &st->axes[st->axis_count++];
    memset(a, 0, sizeof *a);
    snprintf(a->key, sizeof a->key, "%s", key);
    a->line = ps->line;
    a->count = count;
    a->values = values;
    return ps->errors > errors;
}

/* ---- combinations and names ------------------------------------------------------------------ */

/* Value index of axis a in condition c: the last axis varies fastest, as nested loops would. */
int sf_study_value_index(const sf_study *st, int condition, int axis)
{
    int stride = 1;
    for (int a = st->axis_count - 1; a > axis; a--)
        stride *= st->axes[a].count;
    return (condition / stride) % st->axes[axis].count;
}

static int apply_condition(const sf_study *st, int condition, sf_config *c, char *msg,
                           size_t msg_len)
{
    sf_config_default(c);
    for (int a = 0; a < st->axis_count; a++) {
        const sf_study_axis *ax = &st->axes[a];
        char where[SF_CONFIG_WHERE_LEN];
        sf_ini_where(where, sizeof where, st->path, ax->line);
        int rc = sf_config_set_value(c, ax->key, ax->values[sf_study_value_index(st, condition, a)],
                                     where, msg, msg_len);
        if (rc)
            return rc;
    }
    return SF_OK;
}

void sf_study_key_text(const sf_config *c, const char *dotted, char *buf, size_t len)
{
    char section[32];
    const char *dot = strchr(dotted, '.');
    buf[0] = '\0';
    if (!dot || (size_t)(dot - dotted) >= sizeof section)
        return;
    memcpy(section, dotted, (size_t)(dot - dotted));
    section[dot - dotted] = '\0';
    int i = sf_config_key_find(section, dot + 1);
    if (i < 0)
        return;
    if (sf_config_key_at(i)->type == SF_CONFIG_DOUBLE)
        sf_study_format_number(sf_config_value_number(c, i), buf, len);
    else
        sf_config_value_string(c, i, buf, len);
}

/* Keeps names portable: anything but letters, digits and ._+- becomes '_'. */
static void append_clean(char *name, size_t len, const char *text)
{
    size_t n = strlen(name);
    for (const char *p = text; *p && n + 1 < len; p++) {
        char ch = *p;
        int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
                 ch == '.' || ch == '_' || ch == '+' || ch == '-';
        name[n++] = ok ? ch : '_';
    }
    name[n] = '\0';
}

int sf_study_is_condition_key(const char *key)
{
    return strcmp(key, "grains.shape") == 0 || strcmp(key, "grains.size_match") == 0 ||
           strcmp(key, "grains.friction") == 0 || strcmp(key, "silo.aperture") == 0 ||
           strcmp(key, "grains.sides") == 0;
}

void sf_study_shape_label(const sf_config *c, char *buf, size_t len)
{
    char shape[32];
    sf_study_key_text(c, "grains.shape", shape, sizeof shape);
    if (strcmp(shape, "polygon") == 0)
        snprintf(buf, len, "polygon%d", c->silo.sides);
    else
        snprintf(buf, len, "%s", shape);
}

static void condition_name(const sf_study *st, int condition, const sf_config *c, char *name,
                           size_t len)
{
    char v[128];
    name[0] = '\0';
    sf_study_shape_label(c, v, sizeof v);
    append_clean(name, len, v);
    append_clean(name, len, "_");
    sf_study_key_text(c, "grains.size_match", v, sizeof v);
    append_clean(name, len, v);
    append_clean(name, len, "_mu");
    sf_study_key_text(c, "grains.friction", v, sizeof v);
    append_clean(name, len, v);
    append_clean(name, len, "_D");
    sf_study_key_text(c, "silo.aperture", v, sizeof v);
    append_clean(name, len, v);
    for (int a = 0; a < st->axis_count; a++) {
        const sf_study_axis *ax = &st->axes[a];
        if (ax->count < 2 || sf_study_is_condition_key(ax->key))
            continue;
        append_clean(name, len, "_");
        append_clean(name, len, ax->key);
        append_clean(name, len, "-");
        append_clean(name, len, ax->values[sf_study_value_index(st, condition, a)]);
    }
}

static int cmp_name(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int finish(sf_study *st, parse_state *ps)
{
    long long product = 1;
    for (int a = 0; a < st->axis_count; a++) {
        product *= st->axes[a].count;
        if (product * st->realizations > 10000000LL) {
            add_error(ps, "%s: the study has more than 10^7 runs", st->path);
            return SF_ERR_INVALID;
        }
    }
    st->condition_count = (int)product;
    st->condition_names = calloc((size_t)st->condition_count, sizeof *st->condition_names);
    if (!st->condition_names) {
        add_error(ps, "out of memory");
        return SF_ERR_NOMEM;
    }
    int reported = 0;
    for (int cond = 0; cond < st->condition_count; cond++) {
        sf_config c;
        char m[2048];
        int rc = apply_condition(st, cond, &c, m, sizeof m);
        if (rc == SF_OK)
            rc = sf_config_resolve(&c, m, sizeof m);
        char name[SF_STUDY_NAME_LEN - 8];
        if (rc == SF_OK) {
            condition_name(st, cond, &c, name, sizeof name);
        } else {
            /* Name the combination by its values, since it has no resolved name. */
            name[0] = '\0';
            for (int a = 0; a < st->axis_count; a++)
                if (st->axes[a].count > 1) {
                    char part[160];
                    snprintf(part, sizeof part, "%s%s=%s", name[0] ? ", " : "", st->axes[a].key,
                             st->axes[a].values[sf_study_value_index(st, cond, a)]);
                    strncat(name, part, sizeof name - strlen(name) - 1);
                }
            if (reported++ < 5)
                add_error(ps, "%s: the combination %s is not a valid run:\n%s", st->path,
                          name[0] ? name : "(the only one)", m);
            else
                ps->errors++;
            continue;
        }
        st->condition_names[cond] = strdup(name);
        if (!st->condition_names[cond]) {
            add_error(ps, "out of memory");
            return SF_ERR_NOMEM;
        }
    }
    if (reported > 5)
        add_error(ps, "%s: %d more invalid combinations", st->path, reported - 5);
    if (ps->errors)
        return SF_ERR_INVALID;
    char **sorted = malloc((size_t)st->condition_count * sizeof *sorted);
    if (!sorted)
        return SF_ERR_NOMEM;
    memcpy(sorted, st->condition_names, (size_t)st->condition_count * sizeof *sorted);
    qsort(sorted, (size_t)st->condition_count, sizeof *sorted, cmp_name);
    for (int i = 1; i < st->condition_count; i++)
        if (strcmp(sorted[i - 1], sorted[i]) == 0) {
            add_error(ps, "%s: two conditions share the run name %s (values that differ only in "
                          "characters a folder name cannot hold?)",
                      st->path, sorted[i]);
            break;
        }
    free(sorted);
    return ps->errors ? SF_ERR_INVALID : SF_OK;
}

static int load(parse_state *ps, const char *text, size_t len, const char *name, sf_study **out)
{
    *out = NULL;
    sf_study *st = calloc(1, sizeof *st);
    if (!st)
        return SF_ERR_NOMEM;
    st->realizations = 1;
    st->base_seed = 1;
    st->reuse_packing = 1;
    st->path = strdup(name);
    ps->study = st;
    ps->name = name;
    if (!st->path) {
        sf_study_free(st);
        return SF_ERR_NOMEM;
    }
    const sf_ini_sink sink = {ps, on_section, handler, on_error};
    if (sf_ini_parse(text, len, name, &sink) < 0) {
        sf_study_free(st);
        return SF_ERR_NOMEM;
    }
    int status = ps->errors ? SF_ERR_INVALID : finish(st, ps);
    if (status != SF_OK) {
        sf_study_free(st);
        return status;
    }
    *out = st;
    return SF_OK;
}

int sf_study_load(const char *path, sf_study **out, char *msg, size_t msg_len)
{
    if (msg && msg_len)
        msg[0] = '\0';
    if (!path || !out)
        return SF_ERR_INVALID;
    *out = NULL;
    char *text;
    size_t len;
    int rc = sf_ini_read_file(path, "study file", &text, &len, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    parse_state ps = {0};
    ps.msg = msg;
    ps.msg_len = msg_len;
    rc = load(&ps, text, len, path, out);
    free(text);
    return rc;
}

int sf_study_load_buffer(const char *text, size_t len, const char *name, sf_study **out,
                         char *msg, size_t msg_len)
{
    if (msg && msg_len)
        msg[0] = '\0';
    if ((!text && len) || !out)
        return SF_ERR_INVALID;
    parse_state ps = {0};
    ps.msg = msg;
    ps.msg_len = msg_len;
    return load(&ps, text ? text : "", len, name ? name : "(study)", out);
}

int sf_study_load_string(const char *text, const char *name, sf_study **out, char *msg,
                         size_t msg_len)
{
    return sf_study_load_buffer(text, text ? strlen(text) : 0, name, out, msg, msg_len);
}

void sf_study_free(sf_study *st)
{
    if (!st)
        return;
    for (int a = 0; a < st->axis_count; a++)
        sf_study_free_values(st->axes[a].values, st->axes[a].count);
    free(st->axes);
    if (st->condition_names)
        for (int i = 0; i < st->condition_count; i++)
            free(st->condition_names[i]);
    free(st->condition_names);
    free(st->path);
    free(st);
}

int sf_study_run_count(const sf_study *st)
{
    return st ? st->condition_count * st->realizations : 0;
}

int sf_study_run_at(const sf_study *st, int index, sf_study_run *out)
{
    if (!st || !out || index < 0 || index >= sf_study_run_count(st))
        return SF_ERR_INVALID;
    memset(out, 0, sizeof *out);
    out->index = index;
    out->condition = index / st->realizations;
    out->realization = index % st->realizations;
    out->seed = sf_study_seed(st->base_seed, out->realization);
    snprintf(out->name, sizeof out->name, "%s_r%03d", st->condition_names[out->condition],
             out->realization);
    return SF_OK;
}

int sf_study_run_config(const sf_study *st, const sf_study_run *run, sf_config *out, char *msg,
                        size_t msg_len)
{
    if (!st || !run || !out)
        return SF_ERR_INVALID;
    int rc = apply_condition(st, run->condition, out, msg, msg_len);
    if (rc)
        return rc;
    char seed[32], where[SF_CONFIG_WHERE_LEN];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)run->seed);
    snprintf(where, sizeof where, "%s: [sweep] seed of realisation %d", st->path, run->realization);
    rc = sf_config_set_value(out, "run.seed", seed, where, msg, msg_len);
    if (rc)
        return rc;
    return sf_config_resolve(out, msg, msg_len);
}

static int aperture_axis(const sf_study *st)
{
    for (int a = 0; a < st->axis_count; a++)
        if (strcmp(st->axes[a].key, "silo.aperture") == 0)
            return st->axes[a].count > 1 ? a : -1;
    return -1;
}

int sf_study_reuses_packing(const sf_study *st)
{
    return st && st->reuse_packing && aperture_axis(st) >= 0;
}

long sf_study_group_of(const sf_study *st, int index)
{
    const int ax = st ? aperture_axis(st) : -1;
    if (!st || !st->reuse_packing || ax < 0)
        return index;
    const int cond = index / st->realizations, r = index % st->realizations;
    int stride = 1;
    for (int a = st->axis_count - 1; a > ax; a--)
        stride *= st->axes[a].count;
    const int k = st->axes[ax].count;
    /* The condition without its aperture digit, then the realisation. */
    const long compact = (long)(cond / (stride * k)) * stride + cond % stride;
    return compact * st->realizations + r;
}

int sf_study_task_of(const sf_study *st, int index, int tasks)
{
    if (tasks <= 1)
        return 0;
    return (int)(sf_study_group_of(st, index) % tasks);
}
