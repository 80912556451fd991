/* The table of configuration keys, and reading/writing one value as text. */
#include "config_keys.h"
#include "ini.h"

#include <ctype.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const engine_names[] = {"native", "box2d", NULL};

const char *const sf_config_sections[] = {"silo",   "grains", "walls",  "run",    "engine", "protocol",
                                          "arches", "flow",   "fields", "output", NULL};

#define INF HUGE_VAL
#define OFF(field) offsetof(sf_config, field)
/* section, name, type, unit, min, max, min_open, max_open, choices, help */
#define NUM(s, n, u, lo, hi, lo_open, hi_open, field, h)                                          \
    {{s, n, SF_CONFIG_DOUBLE, u, lo, hi, lo_open, hi_open, NULL, h}, OFF(field), NULL}
#define INT(s, n, lo, hi, field, h)                                                               \
    {{s, n, SF_CONFIG_INT, "", lo, hi, false, false, NULL, h}, OFF(field), NULL}
#define ENUM(s, n, names, field, h)                                                               \
    {{s, n, SF_CONFIG_ENUM, "", 0, 0, false, false, names, h}, OFF(field), NULL}
#define BOOL(s, n, field, h)                                                                      \
    {{s, n, SF_CONFIG_BOOL, "", 0, 1, false, false, NULL, h}, OFF(field), NULL}

const sf_key_entry sf_config_keys[] = {
    /* 0.1 to 10 m: the engine's and the protocol's defaults are absolute SI values measured at
     * d = 1 m; docs/model.md gives the measured range. */
    NUM("silo", "d", "m", 0.1, 10, false, false, silo.d,
        "reference disk diameter d, the unit of every length given in d"),
    NUM("silo", "width", "d", 0, 10000, true, false, silo.width, "inner width of the silo"),
    NUM("silo", "height", "d", 0, 1e6, true, false, silo.height,
        "height of the column the grains are placed in"),
    NUM("silo", "aperture", "d", 0, 10000, true, false, silo.aperture,
        "outlet width D, centred in the flat base; less than silo.width"),

    INT("grains", "count", 1, 10000000, silo.grain_count, "number of grains, not reinjected"),
    ENUM("grains", "shape", sf_grain_shape_names, shape, "grain shape; polygon takes grains.sides"),
    INT("grains", "sides", 0, SF_MAX_POLYGON_VERTICES, sides,
        "sides of a regular polygon (3..64) for shape = polygon; 0 = implied by the shape"),
    ENUM("grains", "size_match", sf_size_match_names, size_match,
         "measure a polygon shares with the disk of diameter d (side: side = d)"),
    NUM("grains", "density", "kg/m^2", 0, INF, true, false, silo.density, "material density rho"),
    NUM("grains", "friction", "", 0, 100, false, false, silo.friction,
        "grain-grain Coulomb friction coefficient mu"),
    NUM("grains", "restitution", "", 0, 1, false, false, silo.restitution,
        "restitution coefficient"),

    {{"walls", "friction", SF_CONFIG_DOUBLE, "", 0, 100, false, false, NULL,
      "walls, base and gate; follows grains.friction unless given"},
     OFF(silo.wall_friction), "grains.friction"},
    {{"walls", "restitution", SF_CONFIG_DOUBLE, "", 0, 1, false, false, NULL,
      "walls, base and gate; follows grains.restitution unless given"},
     OFF(silo.wall_restitution), "grains.restitution"},

    {{"run", "seed", SF_CONFIG_UINT64, "", 0, 18446744073709551615.0, false, false, NULL,
      "random seed of placement and orientations (0..2^64-1)"},
     OFF(silo.seed), NULL},

    ENUM("engine", "name", engine_names, engine, "contact engine"),
    NUM("engine", "dt", "s", 0, 1, false, false, silo.dt, "time step; 0 = 0.025 sqrt(d/g)"),
    NUM("engine", "gravity", "m/s^2", 0, 1000, true, false, gravity,
        "gravitational acceleration g, pointing down"),
    INT("engine", "substeps", 1, 1000, silo.world.substeps, "[native] soft-step substeps per step"),
    INT("engine", "relax_iterations", 0, 1000, silo.world.relax_iterations,
        "[native] relax passes per substep"),
    NUM("engine", "contact_hz", "Hz", 0, INF, true, false, silo.world.contact_hz,
        "[native] contact spring frequency"),
    NUM("engine", "contact_damping", "", 0, INF, false, false, silo.world.contact_damping,
        "[native] contact damping ratio"),
    NUM("engine", "max_push_speed", "m/s", 0, INF, true, false, silo.world.max_push_speed,
        "[native] cap on the overlap push-out speed"),
    NUM("engine", "restitution_threshold", "m/s", 0, INF, false, false,
        silo.world.restitution_threshold, "approach speed above which restitution applies"),
    NUM("engine", "speculative_distance", "m", 0, INF, false, false,
        silo.world.speculative_distance, "[native] gap below which contact points are kept"),
    NUM("engine", "polygon_radius", "m", 0, INF, false, false, silo.world.polygon_radius,
        "[native] rounding skin around polygons"),
    INT("engine", "velocity_iterations", 1, 1000, silo.world.velocity_iterations,
        "[box2d] velocity iterations per step"),
    INT("engine", "position_iterations", 0, 1000, silo.world.position_iterations,
        "[box2d] position iterations per step"),
    NUM("engine", "cell_size", "m", 0, INF, false, false, silo.world.cell_size,
        "[native] broad-phase cell; 0 = from the grain size"),
    BOOL("engine", "sleep", silo.world.sleep,
         "[native] from the outlet's opening on, grains at rest sleep until disturbed"),
    NUM("engine", "sleep_speed", "m/s", 0, INF, true, false, silo.world.sleep_speed,
        "[native] with engine.sleep: a grain slower than this (|v| + |w| R) is at rest"),
    NUM("engine", "sleep_time", "s", 0, INF, true, false, silo.world.sleep_time,
        "[native] with engine.sleep: at rest this long, a grain falls asleep"),
    NUM("engine", "reuse_distance", "m", 0, INF, false, false, silo.world.reuse_distance,
        "[native] a contact's manifold is moved with its grains instead of recomputed while its "
        "points slip less than this; 0 = recompute every step"),
    INT("engine", "threads", 1, SF_MAX_THREADS, silo.world.threads,
        "[native] threads each step runs on; results are identical for any count"),

    NUM("protocol", "settle_ke", "m g d", 0, INF, true, false, silo.settle_ke,
        "settled when the mean kinetic energy per grain stays below this"),
    NUM("protocol", "settle_hold", "s", 0, INF, false, false, silo.settle_hold,
        "for this long"),
    NUM("protocol", "settle_min_time", "s", 0, INF, false, false, silo.settle_min_time,
        "the outlet never opens before this"),
    NUM("protocol", "settle_max_time", "s", 0, INF, true, false, silo.settle_max_time,
        "the outlet opens anyway after this (reported in summary.json)"),
    NUM("protocol", "clog_timeout", "s", 0, INF, true, false, silo.clog_timeout,
        "clogged when no grain has left for this long"),
    NUM("protocol", "max_time", "s", 0, INF, true, false, silo.max_time,
        "time limit after the (first) opening; with a restart, of the whole run"),
    NUM("protocol", "stop_fraction", "", 0, 1, true, false, silo.stop_fraction,
        "completed when this fraction of the grains has left"),
    NUM("protocol", "removal_depth", "d", 0, 1e6, true, false, silo.removal_depth,
        "grains are removed this far below the base"),
    ENUM("protocol", "restart", sf_restart_names, restart,
         "after a clog: none ends the run; local and global restart it (docs/model.md)"),
    INT("protocol", "clogs", 1, 100000000, silo.clogs,
        "with a restart, the run ends once this many avalanches are recorded"),

    INT("arches", "snapshots", 0, 100000000, arch_snapshots,
        "clogs whose contacts and blocking arch are saved (arches/)"),

    NUM("flow", "window_start", "", 0, 1, false, true, window_start,
        "steady window starts when this fraction of the grains has left"),
    NUM("flow", "window_end", "", 0, 1, true, false, window_end,
        "and ends at this fraction; at most protocol.stop_fraction"),
    INT("flow", "batches", 2, 1000, flow_batches,
        "batches of the batch-means standard error of the rates"),

    BOOL("fields", "enabled", fields_enabled,
         "sample cell fields and outlet profiles over the flow window"),
    NUM("fields", "cell", "d", 0, 1000, true, false, fields_cell,
        "side of the square cells of fields.csv and the heat maps"),
    INT("fields", "every", 1, 1000000, fields_every,
        "sample one step in this many during the flow window"),
    NUM("fields", "strip", "d", 0, 1000, true, false, fields_strip,
        "height of the strip above the outlet the profiles are taken in"),
    NUM("fields", "bin", "d", 0, 1000, true, false, fields_bin,
        "bin width of the profiles across the outlet"),

    BOOL("output", "snapshots", snapshots, "write snapshot_open.png and snapshot_mid.png"),
    NUM("output", "snapshot_scale", "px/d", 1, 100, false, false, snapshot_scale,
        "snapshot resolution"),
    NUM("output", "speed_max", "m/s", 0, INF, false, false, snapshot_speed_max,
        "top of the snapshot colour bar; 0 = sqrt(g D d)"),
};

const int sf_config_nkeys = (int)(sizeof sf_config_keys / sizeof sf_config_keys[0]);

_Static_assert(sizeof sf_config_keys / sizeof sf_config_keys[0] <= SF_CONFIG_MAX_KEYS,
               "raise SF_CONFIG_MAX_KEYS");

int sf_config_key_count(void) { return sf_config_nkeys; }

const sf_config_key *sf_config_key_at(int index)
{
    if (index < 0 || index >= sf_config_nkeys)
        return NULL;
    return &sf_config_keys[index].key;
}

int sf_config_key_find(const char *section, const char *name)
{
    if (!section || !name)
        return -1;
    for (int i = 0; i < sf_config_nkeys; i++)
        if (strcmp(sf_config_keys[i].key.section, section) == 0 &&
            strcmp(sf_config_keys[i].key.name, name) == 0)
            return i;
    return -1;
}

int sf_config_index(const char *dotted)
{
    const char *dot = strchr(dotted, '.');
    if (!dot)
        return -1;
    char section[64];
    size_t n = (size_t)(dot - dotted);
    if (n >= sizeof section)
        return -1;
    memcpy(section, dotted, n);
    section[n] = '\0';
    return sf_config_key_find(section, dot + 1);
}

void sf_config_format_double(double x, char *buf, size_t len)
{
    /* Whole numbers as people write them ("10000", not "1e+04"). */
    if (x == floor(x) && fabs(x) < 1e15) {
        snprintf(buf, len, "%.0f", x);
        return;
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, len, "%.*g", prec, x);
        if (strtod(buf, NULL) == x)
            return;
    }
    snprintf(buf, len, "%.17g", x);
}

static void bound_text(double v, const sf_config_key *k, char *buf, size_t len)
{
    if (k->type == SF_CONFIG_DOUBLE)
        sf_config_format_double(v, buf, len);
    else
        snprintf(buf, len, "%.0f", v);
}

void sf_config_allowed(int i, char *buf, size_t len)
{
    const sf_config_key *k = &sf_config_keys[i].key;
    char lo[40], hi[40];
    switch (k->type) {
    case SF_CONFIG_ENUM: {
        size_t used = (size_t)snprintf(buf, len, "one of");
        for (int j = 0; k->choices[j] && used < len; j++)
            used += (size_t)snprintf(buf + used, len - used, "%s %s", j ? "," : "", k->choices[j]);
        return;
    }
    case SF_CONFIG_BOOL: snprintf(buf, len, "true or false"); return;
    case SF_CONFIG_UINT64: snprintf(buf, len, "an integer from 0 to 18446744073709551615"); return;
    default: break;
    }
    const char *what = k->type == SF_CONFIG_INT ? "an integer" : "a number";
    bound_text(k->min, k, lo, sizeof lo);
    bound_text(k->max, k, hi, sizeof hi);
    if (isinf(k->max))
        snprintf(buf, len, "%s %s %s", what, k->min_open ? ">" : ">=", lo);
    else if (!k->min_open && !k->max_open)
        snprintf(buf, len, "%s from %s to %s", what, lo, hi);
    else
        snprintf(buf, len, "%s in %s%s, %s%s", what, k->min_open ? "(" : "[", lo, hi,
                 k->max_open ? ")" : "]");
}

static bool in_range(const sf_config_key *k, double v)
{
    if (v < k->min || (k->min_open && v == k->min))
        return false;
    if (v > k->max || (k->max_open && v == k->max))
        return false;
    return true;
}

static bool parse_bool(const char *s, bool *out)
{
    static const char *const yes[] = {"true", "yes", "on", "1"};
    static const char *const no[] = {"false", "no", "off", "0"};
    for (int j = 0; j < 4; j++) {
        if (strcasecmp(s, yes[j]) == 0) {
            *out = true;
            return true;
        }
        if (strcasecmp(s, no[j]) == 0) {
            *out = false;
            return true;
        }
    }
    return false;
}

int sf_config_parse_value(sf_config *c, int i, const char *text, char *why, size_t why_len)
{
    const sf_key_entry *e = &sf_config_keys[i];
    const sf_config_key *k = &e->key;
    char *field = (char *)c + e->offset;
    char allowed[200], q[96];
    sf_config_allowed(i, allowed, sizeof allowed);
    sf_ini_quote(q, sizeof q, text, 60);
    if (text[0] == '\0') {
        snprintf(why, why_len, "no value given; allowed: %s", allowed);
        return SF_ERR_INVALID;
    }
    switch (k->type) {
    case SF_CONFIG_DOUBLE: {
        char *end;
        errno = 0;
        double v = strtod(text, &end);
        /* strtod also reads hexadecimal, which no one means in a configuration. */
        if (end == text || *end != '\0' || strpbrk(text, "xX")) {
            snprintf(why, why_len, "\"%s\" is not a decimal number; allowed: %s", q, allowed);
            return SF_ERR_INVALID;
        }
        if (errno == ERANGE && fabs(v) <= DBL_MIN) {
            snprintf(why, why_len,
                     "\"%s\" is too close to zero to be represented as a double (magnitude "
                     "below 2.2e-308 other than 0); allowed: %s",
                     q, allowed);
            return SF_ERR_INVALID;
        }
        if (errno == ERANGE && isfinite(v) == 0 && strpbrk(text, "iInN") == NULL) {
            snprintf(why, why_len,
                     "\"%s\" is too large to be represented as a double (magnitude above "
                     "1.8e308); allowed: %s",
                     q, allowed);
            return SF_ERR_INVALID;
        }
        if (!isfinite(v) || errno == ERANGE) {
            snprintf(why, why_len, "\"%s\" is not a finite number; allowed: %s", q, allowed);
            return SF_ERR_INVALID;
        }
        if (!in_range(k, v)) {
            snprintf(why, why_len, "%s is out of range; allowed: %s%s%s", q, allowed,
                     k->unit[0] ? " " : "", k->unit);
            return SF_ERR_INVALID;
        }
        memcpy(field, &v, sizeof v);
        return SF_OK;
    }
    case SF_CONFIG_INT: {
        char *end;
        errno = 0;
        long v = strtol(text, &end, 10);
        if (end == text || *end != '\0') {
            snprintf(why, why_len, "\"%s\" is not an integer; allowed: %s", q, allowed);
            return SF_ERR_INVALID;
        }
        if (errno == ERANGE || !in_range(k, (double)v)) {
            snprintf(why, why_len, "%s is out of range; allowed: %s", q, allowed);
            return SF_ERR_INVALID;
        }
        int iv = (int)v;
        memcpy(field, &iv, sizeof iv);
        return SF_OK;
    }
    case SF_CONFIG_UINT64: {
        char *end;
        errno = 0;
        const char *p = text;
        if (*p == '+')
            p++;
        if (!isdigit((unsigned char)*p)) {
            snprintf(why, why_len, "\"%s\" is not a non-negative integer; allowed: %s", q,
                     allowed);
            return SF_ERR_INVALID;
        }
        unsigned long long v = strtoull(p, &end, 10);
        if (*end != '\0') {
            snprintf(why, why_len, "\"%s\" is not an integer; allowed: %s", q, allowed);
            return SF_ERR_INVALID;
        }
        if (errno == ERANGE) {
            snprintf(why, why_len, "%s is out of range; allowed: %s", q, allowed);
            return SF_ERR_INVALID;
        }
        uint64_t uv = (uint64_t)v;
        memcpy(field, &uv, sizeof uv);
        return SF_OK;
    }
    case SF_CONFIG_BOOL: {
        bool b;
        if (!parse_bool(text, &b)) {
            snprintf(why, why_len, "\"%s\" is not a boolean; allowed: %s (or yes/no, on/off, 1/0)",
                     q, allowed);
            return SF_ERR_INVALID;
        }
        memcpy(field, &b, sizeof b);
        return SF_OK;
    }
    case SF_CONFIG_ENUM: {
        for (int j = 0; k->choices[j]; j++) {
            if (strcmp(text, k->choices[j]) == 0) {
                memcpy(field, &j, sizeof j);
                return SF_OK;
            }
        }
        int n = 0;
        while (k->choices[n])
            n++;
        const char *near = sf_config_nearest(text, k->choices, n);
        if (near)
            snprintf(why, why_len, "\"%s\" is not allowed (did you mean \"%s\"?); allowed: %s",
                     q, near, allowed);
        else
            snprintf(why, why_len, "\"%s\" is not allowed; allowed: %s", q, allowed);
        return SF_ERR_INVALID;
    }
    }
    snprintf(why, why_len, "internal: unknown key type");
    return SF_ERR_INVALID;
}

int sf_config_value_string(const sf_config *c, int i, char *buf, size_t len)
{
    if (!c || i < 0 || i >= sf_config_nkeys || !buf || len == 0)
        return SF_ERR_INVALID;
    const sf_key_entry *e = &sf_config_keys[i];
    const char *field = (const char *)c + e->offset;
    switch (e->key.type) {
    case SF_CONFIG_DOUBLE: {
        double v;
        memcpy(&v, field, sizeof v);
        sf_config_format_double(v, buf, len);
        break;
    }
    case SF_CONFIG_INT: {
        int v;
        memcpy(&v, field, sizeof v);
        snprintf(buf, len, "%d", v);
        break;
    }
    case SF_CONFIG_UINT64: {
        uint64_t v;
        memcpy(&v, field, sizeof v);
        snprintf(buf, len, "%llu", (unsigned long long)v);
        break;
    }
    case SF_CONFIG_BOOL: {
        bool v;
        memcpy(&v, field, sizeof v);
        snprintf(buf, len, "%s", v ? "true" : "false");
        break;
    }
    case SF_CONFIG_ENUM: {
        int v;
        memcpy(&v, field, sizeof v);
        int n = 0;
        while (e->key.choices[n])
            n++;
        snprintf(buf, len, "%s", v >= 0 && v < n ? e->key.choices[v] : "?");
        break;
    }
    }
    return SF_OK;
}

double sf_config_value_number(const sf_config *c, int i)
{
    if (!c || i < 0 || i >= sf_config_nkeys)
        return NAN;
    const sf_key_entry *e = &sf_config_keys[i];
    const char *field = (const char *)c + e->offset;
    switch (e->key.type) {
    case SF_CONFIG_DOUBLE: {
        double v;
        memcpy(&v, field, sizeof v);
        return v;
    }
    case SF_CONFIG_UINT64: {
        uint64_t v;
        memcpy(&v, field, sizeof v);
        return (double)v;
    }
    case SF_CONFIG_BOOL: {
        bool v;
        memcpy(&v, field, sizeof v);
        return v ? 1.0 : 0.0;
    }
    case SF_CONFIG_INT:
    case SF_CONFIG_ENUM: {
        int v;
        memcpy(&v, field, sizeof v);
        return v;
    }
    }
    return NAN;
}

/* Optimal string alignment distance (Levenshtein plus adjacent transpositions), case-blind. */
static int edit_distance(const char *a, const char *b)
{
    size_t la = strlen(a), lb = strlen(b);
    if (la > 63 || lb > 63)
        return 1000;
    int d[64][64];
    for (size_t i = 0; i <= la; i++)
        d[i][0] = (int)i;
    for (size_t j = 0; j <= lb; j++)
        d[0][j] = (int)j;
    for (size_t i = 1; i <= la; i++) {
        for (size_t j = 1; j <= lb; j++) {
            int cost = tolower((unsigned char)a[i - 1]) != tolower((unsigned char)b[j - 1]);
            int v = d[i - 1][j] + 1;
            if (d[i][j - 1] + 1 < v)
                v = d[i][j - 1] + 1;
            if (d[i - 1][j - 1] + cost < v)
                v = d[i - 1][j - 1] + cost;
            if (i > 1 && j > 1 && tolower((unsigned char)a[i - 1]) == tolower((unsigned char)b[j - 2]) &&
                tolower((unsigned char)a[i - 2]) == tolower((unsigned char)b[j - 1]) &&
                d[i - 2][j - 2] + 1 < v)
                v = d[i - 2][j - 2] + 1;
            d[i][j] = v;
        }
    }
    return d[la][lb];
}

const char *sf_config_nearest(const char *name, const char *const *candidates, int count)
{
    const char *best = NULL;
    int best_d = 1000;
    for (int i = 0; i < count; i++) {
        int dist = edit_distance(name, candidates[i]);
        if (dist < best_d) {
            best_d = dist;
            best = candidates[i];
        }
    }
    /* Close means a few typos, relative to the length, so "x" does not suggest "seed". */
    size_t len = strlen(name);
    int limit = len <= 3 ? 1 : len <= 6 ? 2 : 3;
    return best_d <= limit ? best : NULL;
}
