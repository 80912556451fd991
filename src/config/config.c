/* Defaults, assignments, cross-key rules and printing of a configuration. */
#include <ctype.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config_keys.h"
#include "siloflow/flow_rate.h"
#include "siloflow/fields.h"
#include "siloflow/profiles.h"
#include "config_load.h"
#include "siloflow/text.h"

void sf_config_default(sf_config *c)
{
    memset(c, 0, sizeof *c);
    c->silo = sf_default_silo_def();
    c->shape = SF_GRAIN_POLYGON;
    for (int s = SF_GRAIN_DISK; s < SF_GRAIN_POLYGON; s++)
        if (sf_grain_shape_sides(s) == c->silo.sides)
            c->shape = s;
    c->sides = c->shape == SF_GRAIN_POLYGON ? c->silo.sides : 0;
    c->engine = (int)c->silo.engine;
    c->size_match = (int)c->silo.size_match;
    c->restart = (int)c->silo.restart;
    c->arch_snapshots = 0;
    c->gravity = -c->silo.world.gravity.y;
    const sf_flow_def flow = sf_default_flow_def();
    c->window_start = flow.window_start;
    c->window_end = flow.window_end;
    c->flow_batches = flow.batches;
    c->snapshots = true;
    c->snapshot_scale = 8.0;
    c->snapshot_speed_max = 0.0;
    c->fields_enabled = true;
    c->fields_cell = SF_FIELDS_DEFAULT_CELL;
    c->fields_every = SF_FIELDS_DEFAULT_EVERY;
    c->fields_strip = SF_PROFILES_DEFAULT_STRIP;
    c->fields_bin = SF_PROFILES_DEFAULT_BIN;
}

/* ---- messages ---------------------------------------------------------------------------- */

void sf_msg_add(sf_msg *m, const char *fmt, ...)
{
    m->count++;
    if (!m->buf || m->len == 0)
        return;
    if (m->count > SF_MSG_MAX_ERRORS) {
        if (m->count == SF_MSG_MAX_ERRORS + 1 && m->used < m->len)
            m->used += (size_t)snprintf(m->buf + m->used, m->len - m->used,
                                        "%s(further errors not shown)", m->used ? "\n" : "");
        if (m->used >= m->len)
            m->used = m->len - 1;
        return;
    }
    if (m->used > 0 && m->used + 1 < m->len) {
        m->buf[m->used++] = '\n';
        m->buf[m->used] = '\0';
    }
    if (m->used >= m->len - 1)
        return;
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(m->buf + m->used, m->len - m->used, fmt, ap);
    va_end(ap);
    if (n > 0)
        m->used += (size_t)n;
    if (m->used >= m->len)
        m->used = m->len - 1;
}

void sf_msg_init(sf_msg *m, char *buf, size_t len)
{
    m->buf = buf;
    m->len = len;
    m->used = 0;
    m->count = 0;
    if (buf && len)
        buf[0] = '\0';
}

/* ---- assignments ------------------------------------------------------------------------- */

/* Suggestion for an unknown key in a known section: the nearest key of that section, or the
 * same name in another section. */
static void suggest_key(const char *section, const char *name, char *out, size_t len)
{
    const char *names[SF_CONFIG_MAX_KEYS];
    int n = 0;
    for (int i = 0; i < sf_config_nkeys; i++)
        if (strcmp(sf_config_keys[i].key.section, section) == 0)
            names[n++] = sf_config_keys[i].key.name;
    const char *near = sf_config_nearest(name, names, n);
    if (near) {
        snprintf(out, len, " (did you mean %s.%s?)", section, near);
        return;
    }
    for (int i = 0; i < sf_config_nkeys; i++) {
        if (strcmp(sf_config_keys[i].key.name, name) == 0) {
            snprintf(out, len, " (did you mean %s.%s?)", sf_config_keys[i].key.section, name);
            return;
        }
    }
    out[0] = '\0';
}

static void list_keys(const char *section, char *out, size_t len)
{
    size_t used = 0;
    out[0] = '\0';
    for (int i = 0; i < sf_config_nkeys && used < len; i++)
        if (strcmp(sf_config_keys[i].key.section, section) == 0)
            used += (size_t)snprintf(out + used, len - used, "%s%s", used ? ", " : "",
                                     sf_config_keys[i].key.name);
}

int sf_config_section_known(const char *section)
{
    for (int s = 0; sf_config_sections[s]; s++)
        if (strcmp(sf_config_sections[s], section) == 0)
            return 1;
    return 0;
}

void sf_config_suggest_section(const char *section, char *out, size_t len)
{
    int n = 0;
    while (sf_config_sections[n])
        n++;
    const char *near = sf_config_nearest(section, sf_config_sections, n);
    if (near) {
        snprintf(out, len, " (did you mean [%s]?)", near);
        return;
    }
    out[0] = '\0';
}

void sf_config_all_sections(char *out, size_t len)
{
    size_t used = 0;
    out[0] = '\0';
    for (int s = 0; sf_config_sections[s] && used < len; s++)
        used += (size_t)snprintf(out + used, len - used, "%s%s", s ? ", " : "",
                                 sf_config_sections[s]);
}

int sf_config_apply(sf_config *c, const char *section, const char *name, const char *value,
                    const char *where, sf_msg *m)
{
    const char *at = where && where[0] ? where : "(value)";
    if (!sf_config_section_known(section)) {
        char hint[80], sections[160];
        sf_config_suggest_section(section, hint, sizeof hint);
        sf_config_all_sections(sections, sizeof sections);
        sf_msg_add(m, "%s: unknown section [%s]%s; sections: %s", at, section, hint, sections);
        return SF_ERR_INVALID;
    }
    int i = sf_config_key_find(section, name);
    if (i < 0) {
        char hint[120], keys[600];
        suggest_key(section, name, hint, sizeof hint);
        list_keys(section, keys, sizeof keys);
        sf_msg_add(m, "%s: unknown key %s.%s%s; keys of [%s]: %s", at, section, name, hint,
                   section, keys);
        return SF_ERR_INVALID;
    }
    char why[400];
    if (sf_config_parse_value(c, i, value, why, sizeof why) != SF_OK) {
        sf_msg_add(m, "%s: %s.%s: %s", at, section, name, why);
        return SF_ERR_INVALID;
    }
    c->is_set[i] = true;
    snprintf(c->where[i], sizeof c->where[i], "%s", at);
    c->resolved = false;
    return SF_OK;
}

int sf_config_set_value(sf_config *c, const char *dotted_key, const char *value,
                        const char *where, char *msg, size_t msg_len)
{
    sf_msg m;
    sf_msg_init(&m, msg, msg_len);
    if (!c || !dotted_key || !value) {
        sf_msg_add(&m, "internal: missing argument");
        return SF_ERR_INVALID;
    }
    const char *dot = strchr(dotted_key, '.');
    char section[64];
    size_t n = dot ? (size_t)(dot - dotted_key) : 0;
    if (!dot || n == 0 || n >= sizeof section || dot[1] == '\0') {
        char sections[160];
        sf_config_all_sections(sections, sizeof sections);
        sf_msg_add(&m, "%s: \"%s\" is not of the form section.key (sections: %s)",
                   where && where[0] ? where : "(value)", dotted_key, sections);
        return SF_ERR_INVALID;
    }
    memcpy(section, dotted_key, n);
    section[n] = '\0';
    return sf_config_apply(c, section, dot + 1, value, where, &m);
}

static void trim(char *s)
{
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
    size_t k = 0;
    while (s[k] && isspace((unsigned char)s[k]))
        k++;
    memmove(s, s + k, n - k + 1);
}

int sf_config_set(sf_config *c, const char *assignment, char *msg, size_t msg_len)
{
    sf_msg m;
    sf_msg_init(&m, msg, msg_len);
    if (!c || !assignment) {
        sf_msg_add(&m, "internal: missing argument");
        return SF_ERR_INVALID;
    }
    char where[SF_CONFIG_WHERE_LEN];
    snprintf(where, sizeof where, "--set %s", assignment);
    const char *eq = strchr(assignment, '=');
    if (!eq) {
        sf_msg_add(&m, "%s: expected section.key=value", where);
        return SF_ERR_INVALID;
    }
    char key[128], value[512];
    size_t kn = (size_t)(eq - assignment);
    if (kn >= sizeof key || strlen(eq + 1) >= sizeof value) {
        sf_msg_add(&m, "%s: too long", where);
        return SF_ERR_INVALID;
    }
    memcpy(key, assignment, kn);
    key[kn] = '\0';
    snprintf(value, sizeof value, "%s", eq + 1);
    trim(key);
    trim(value);
    return sf_config_set_value(c, key, value, where, msg, msg_len);
}

/* ---- resolution -------------------------------------------------------------------------- */

/*
 * Limits of the outputs, checked here so that a run that cannot write them is refused before it
 * starts. They repeat the limits of the writers: the fields grid (src/measure/fields.c, fewer
 * than 2^24 cells), the outlet profiles (src/measure/profiles.c, fewer than 10^6 bins), the heat
 * maps (src/io/heatmap.c, 10 px per d, at most 4e7 pixels) and the snapshots
 * (src/io/snapshot.c, at most 4e8 pixels), and cairo's 32767 pixels per side. The pictures are
 * sized for the whole column (a pile never stands above silo.height), so the check holds
 * whatever the grains do. tests/config/test_config.c checks that the fields grid and the
 * profiles accept what this accepts.
 */
#define SF_PICTURE_MAX_SIDE 32767.0
#define SF_FIELDS_CELL_LIMIT 16777216.0 /* 2^24 */
#define SF_PROFILE_BIN_LIMIT 1e6
#define SF_HEATMAP_PX_PER_D 10.0
#define SF_HEATMAP_MAX_PIXELS 4.0e7
#define SF_SNAPSHOT_MAX_PIXELS 4.0e8

/* "key = value (from where)" of key i, for messages. */
static void key_origin(const sf_config *c, int i, char *buf, size_t len);

static void check_outputs(const sf_config *c, sf_msg *m)
{
    const double w = c->silo.width, h = c->silo.height;
    char kw[192], kh[192], kc[192], kb[192], ka[192], kr[192], ks[192];
    key_origin(c, sf_config_index("silo.width"), kw, sizeof kw);
    key_origin(c, sf_config_index("silo.height"), kh, sizeof kh);
    key_origin(c, sf_config_index("fields.cell"), kc, sizeof kc);
    key_origin(c, sf_config_index("fields.bin"), kb, sizeof kb);
    key_origin(c, sf_config_index("silo.aperture"), ka, sizeof ka);
    key_origin(c, sf_config_index("protocol.removal_depth"), kr, sizeof kr);
    key_origin(c, sf_config_index("output.snapshot_scale"), ks, sizeof ks);
    if (c->fields_enabled) {
        const double cells = (w / c->fields_cell) * (h / c->fields_cell);
        if (!(cells < SF_FIELDS_CELL_LIMIT)) {
            const double min_cell = sqrt(w * h / SF_FIELDS_CELL_LIMIT) * 1.001;
            const bool cell_given = c->is_set[sf_config_index("fields.cell")];
            sf_msg_add(m,
                       "%s: the fields grid would have %.3g cells, more than 2^24 (16777216): "
                       "%s, %s, %s; allowed: fields.cell >= %.3g for this column, a smaller "
                       "column, or fields.enabled = false",
                       cell_given                                  ? "fields.cell"
                       : c->is_set[sf_config_index("silo.height")] ? "silo.height"
                                                                   : "silo.width",
                       cells, kc, kw,
                       kh, min_cell);
        }
        const double bins = c->silo.aperture / c->fields_bin;
        if (!(bins < SF_PROFILE_BIN_LIMIT))
            sf_msg_add(m,
                       "fields.bin: the outlet profiles would have %.3g bins across the outlet, "
                       "more than 10^6: %s, %s; allowed: fields.bin > %.3g d for this outlet, or "
                       "fields.enabled = false",
                       bins, kb, ka, c->silo.aperture / SF_PROFILE_BIN_LIMIT);
        const double px = SF_HEATMAP_PX_PER_D;
        const double W = ceil(48.0 + w * px + 18.0 + 16.0 + 80.0);
        const double H = ceil(30.0 + fmax(h * px, 120.0) + 40.0);
        if (!(W <= SF_PICTURE_MAX_SIDE && H <= SF_PICTURE_MAX_SIDE &&
              W * H <= SF_HEATMAP_MAX_PIXELS))
            sf_msg_add(m,
                       "%s: the heat maps (fields_*.png, %.0f px per d, sized for the whole "
                       "column) would be %.0f x %.0f pixels, more than %s: %s, %s; allowed: a "
                       "smaller silo, or fields.enabled = false",
                       W > SF_PICTURE_MAX_SIDE || (H <= SF_PICTURE_MAX_SIDE && w > h)
                           ? "silo.width"
                           : "silo.height",
                       px, W, H,
                       W > SF_PICTURE_MAX_SIDE || H > SF_PICTURE_MAX_SIDE
                           ? "32767 on a side"
                           : "4e7 in all",
                       kw, kh);
    }
    if (c->snapshots) {
        const double scale = c->snapshot_scale;
        const double top = fmax(h + 3.0, 5.0), bottom = -(c->silo.removal_depth + 2.0);
        const double W = ceil((w + 2.0) * scale + 90.0);
        const double H = ceil((top - bottom) * scale + 22.0);
        if (!(W <= SF_PICTURE_MAX_SIDE && H <= SF_PICTURE_MAX_SIDE &&
              W * H <= SF_SNAPSHOT_MAX_PIXELS)) {
            const char *blame = W > SF_PICTURE_MAX_SIDE           ? "silo.width"
                                : c->silo.removal_depth > h       ? "protocol.removal_depth"
                                : H > SF_PICTURE_MAX_SIDE || h > w ? "silo.height"
                                                                   : "silo.width";
            sf_msg_add(m,
                       "%s: the snapshots (snapshot_*.png, sized for the whole column and the "
                       "removal depth) would be %.0f x %.0f pixels, more than %s: %s, %s, %s, "
                       "%s; allowed: a lower output.snapshot_scale, a smaller silo, or "
                       "output.snapshots = false",
                       blame, W, H,
                       W > SF_PICTURE_MAX_SIDE || H > SF_PICTURE_MAX_SIDE ? "32767 on a side"
                                                                          : "4e8 in all",
                       kw, kh, kr, ks);
        }
    }
}

static const char *origin(const sf_config *c, int i)
{
    return i >= 0 && c->is_set[i] ? c->where[i] : "default";
}

static void key_origin(const sf_config *c, int i, char *buf, size_t len)
{
    char value[64];
    sf_config_value_string(c, i, value, sizeof value);
    snprintf(buf, len, "%s.%s = %s from %s", sf_config_keys[i].key.section,
             sf_config_keys[i].key.name, value, origin(c, i));
}

/* Appends, for every key named in text, where its value came from. */
static void annotate(const sf_config *c, const char *text, char *out, size_t len)
{
    size_t used = (size_t)snprintf(out, len, "%s", text);
    bool first = true;
    for (int i = 0; i < sf_config_nkeys && used < len; i++) {
        char dotted[96];
        snprintf(dotted, sizeof dotted, "%s.%s", sf_config_keys[i].key.section,
                 sf_config_keys[i].key.name);
        const char *p = text;
        bool found = false;
        while ((p = strstr(p, dotted)) != NULL) {
            char after = p[strlen(dotted)];
            if (!isalnum((unsigned char)after) && after != '_') {
                found = true;
                break;
            }
            p++;
        }
        if (!found)
            continue;
        char value[64];
        sf_config_value_string(c, i, value, sizeof value);
        used += (size_t)snprintf(out + used, len - used, "%s%s = %s from %s", first ? " [" : "; ",
                                 dotted, value, origin(c, i));
        first = false;
    }
    if (!first && used < len)
        snprintf(out + used, len - used, "]");
}

int sf_config_resolve(sf_config *c, char *msg, size_t msg_len)
{
    sf_msg m;
    sf_msg_init(&m, msg, msg_len);
    if (!c) {
        sf_msg_add(&m, "internal: missing configuration");
        return SF_ERR_INVALID;
    }
    c->resolved = false;
    const int i_shape = sf_config_index("grains.shape");
    const int i_sides = sf_config_index("grains.sides");
    const int i_engine = sf_config_index("engine.name");
    const int i_ws = sf_config_index("flow.window_start");
    const int i_we = sf_config_index("flow.window_end");
    const int i_stop = sf_config_index("protocol.stop_fraction");
    const int i_smin = sf_config_index("protocol.settle_min_time");
    const int i_smax = sf_config_index("protocol.settle_max_time");

    int implied = sf_grain_shape_sides(c->shape);
    if (c->shape == SF_GRAIN_POLYGON) {
        if (c->sides < 3)
            sf_msg_add(&m,
                       "%s: grains.shape = polygon needs grains.sides from 3 to %d (grains.sides = "
                       "%d from %s)",
                       origin(c, i_shape), SF_MAX_POLYGON_VERTICES, c->sides, origin(c, i_sides));
        else
            c->silo.sides = c->sides;
    } else {
        if (c->sides != 0 && c->sides != implied && implied == 0)
            sf_msg_add(&m,
                       "%s: grains.sides = %d contradicts grains.shape = %s (from %s), which has "
                       "no sides; allowed: grains.sides = 0 with disks, or grains.shape = "
                       "polygon (or a named polygon) for %d sides",
                       origin(c, i_sides), c->sides, sf_grain_shape_name(c->shape),
                       origin(c, i_shape), c->sides);
        else if (c->sides != 0 && c->sides != implied)
            sf_msg_add(&m,
                       "%s: grains.sides = %d contradicts grains.shape = %s (%d sides, from %s); "
                       "allowed: grains.sides = %d or 0, or grains.shape = polygon",
                       origin(c, i_sides), c->sides, sf_grain_shape_name(c->shape), implied,
                       origin(c, i_shape), implied);
        c->silo.sides = implied;
    }
    /* Keys that follow another take its value unless given (walls.friction, ...). */
    for (int i = 0; i < sf_config_nkeys; i++) {
        const sf_key_entry *e = &sf_config_keys[i];
        if (!e->follows || c->is_set[i] || e->key.type != SF_CONFIG_DOUBLE)
            continue;
        const sf_key_entry *f = &sf_config_keys[sf_config_index(e->follows)];
        memcpy((char *)c + e->offset, (const char *)c + f->offset, sizeof(double));
    }
    c->silo.engine = (sf_engine_kind)c->engine;
    if (!sf_engine_available(c->silo.engine))
        sf_msg_add(&m, "%s: engine.name = %s: this build has no %s engine; allowed: native",
                   origin(c, i_engine), sf_engine_name(c->silo.engine),
                   sf_engine_name(c->silo.engine));
    c->silo.size_match = (sf_size_match)c->size_match;
    c->silo.restart = (sf_restart)c->restart;
    c->silo.world.gravity = (sf_vec2){0.0, -c->gravity};
    if (!(c->window_start < c->window_end))
        sf_msg_add(&m,
                   "flow.window_start = %g (from %s) must be less than flow.window_end = %g (from "
                   "%s)",
                   c->window_start, origin(c, i_ws), c->window_end, origin(c, i_we));
    if (c->window_end > c->silo.stop_fraction)
        sf_msg_add(&m,
                   "flow.window_end = %g (from %s) is beyond protocol.stop_fraction = %g (from %s): "
                   "the run would stop before the window ends; allowed: window_end <= "
                   "stop_fraction",
                   c->window_end, origin(c, i_we), c->silo.stop_fraction, origin(c, i_stop));
    if (c->silo.settle_max_time < c->silo.settle_min_time)
        sf_msg_add(&m,
                   "protocol.settle_max_time = %g (from %s) is below protocol.settle_min_time = %g "
                   "(from %s); allowed: settle_max_time >= settle_min_time",
                   c->silo.settle_max_time, origin(c, i_smax), c->silo.settle_min_time,
                   origin(c, i_smin));
    if (m.count > 0)
        return SF_ERR_INVALID;

    char why[512];
    why[0] = '\0';
    int rc = sf_silo_def_check(&c->silo, why, sizeof why);
    if (rc != SF_OK) {
        char full[1024];
        annotate(c, why[0] ? why : sf_status_str(rc), full, sizeof full);
        sf_msg_add(&m, "%s", full);
        return rc;
    }
    check_outputs(c, &m);
    if (m.count > 0)
        return SF_ERR_INVALID;
    c->resolved = true;
    return SF_OK;
}

bool sf_config_same_values(const sf_config *a, const sf_config *b)
{
    if (!a || !b)
        return false;
    for (int i = 0; i < sf_config_nkeys; i++) {
        char va[64], vb[64];
        sf_config_value_string(a, i, va, sizeof va);
        sf_config_value_string(b, i, vb, sizeof vb);
        if (strcmp(va, vb) != 0)
            return false;
    }
    return true;
}

/* ---- printing ---------------------------------------------------------------------------- */

char *sf_config_to_ini(const sf_config *c)
{
    if (!c)
        return NULL;
    sf_text b = {0};
    sf_text_printf(&b, "; siloflow configuration, every key resolved (defaults included).\n");
    sf_text_printf(&b, "; Run it again with: siloflow run THIS_FILE.ini --out DIR\n");
    for (int s = 0; sf_config_sections[s]; s++) {
        sf_text_printf(&b, "\n[%s]\n", sf_config_sections[s]);
        for (int i = 0; i < sf_config_nkeys; i++) {
            const sf_config_key *k = &sf_config_keys[i].key;
            if (strcmp(k->section, sf_config_sections[s]) != 0)
                continue;
            char allowed[200], value[64];
            sf_config_allowed(i, allowed, sizeof allowed);
            sf_config_value_string(c, i, value, sizeof value);
            sf_text_printf(&b, "; %s%s%s; %s", k->help, k->unit[0] ? ", " : "", k->unit, allowed);
            if (c->is_set[i]) {
                sf_text_printf(&b, "; from %s\n%s = %s\n", c->where[i], k->name, value);
            } else if (sf_config_keys[i].follows) {
                /* Commented out, so that the saved file still follows: editing the key it
                 * follows changes this one too, as without the file. */
                sf_text_printf(&b, "\n; commented out, so that it keeps following %s; remove the "
                                   "';' to give it a value of its own\n;%s = %s\n",
                               sf_config_keys[i].follows, k->name, value);
            } else {
                sf_text_printf(&b, "\n%s = %s\n", k->name, value);
            }
        }
    }
    if (b.oom) {
        free(b.s);
        return NULL;
    }
    return b.s;
}
