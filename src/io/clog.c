/* One saved clog: its grains, contacts and arch as JSON, and a picture of the contact network
 * and the arch over the grains. */
#include <cairo.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "io/draw_internal.h"
#include "siloflow/clog_io.h"
#include "siloflow/io.h"

sf_clog_save_def sf_default_clog_save_def(void)
{
    sf_clog_save_def d;
    memset(&d, 0, sizeof d);
    d.png = true;
    d.px_per_d = 16.0;
    return d;
}

static const char *kind_name(sf_contact_kind k)
{
    return k == SF_CONTACT_GRAIN ? "grain" : (k == SF_CONTACT_BASE ? "base" : "wall");
}

static const char *side_name(unsigned side)
{
    return side == SF_ARCH_BASE_LEFT ? "left" : (side == SF_ARCH_BASE_RIGHT ? "right" : NULL);
}

static cJSON *pair(double a, double b)
{
    cJSON *p = cJSON_CreateArray();
    if (p) {
        cJSON_AddItemToArray(p, sf_json_number(a));
        cJSON_AddItemToArray(p, sf_json_number(b));
    }
    return p;
}

static cJSON *ints(const int *v, int n)
{
    cJSON *a = cJSON_CreateArray();
    for (int i = 0; a && i < n; i++)
        cJSON_AddItemToArray(a, cJSON_CreateNumber(v[i]));
    return a;
}

static cJSON *grains_json(const sf_contact_network *net)
{
    cJSON *g = cJSON_CreateObject();
    cJSON *id = cJSON_AddArrayToObject(g, "id"), *x = cJSON_AddArrayToObject(g, "x"),
          *y = cJSON_AddArrayToObject(g, "y"), *ang = cJSON_AddArrayToObject(g, "angle"),
          *base = cJSON_AddArrayToObject(g, "base");
    if (!id || !x || !y || !ang || !base) {
        cJSON_Delete(g);
        return NULL;
    }
    for (int i = 0; i < net->node_count; i++) {
        cJSON_AddItemToArray(id, cJSON_CreateNumber(net->grain[i]));
        cJSON_AddItemToArray(x, sf_json_number(net->position[i].x));
        cJSON_AddItemToArray(y, sf_json_number(net->position[i].y));
        cJSON_AddItemToArray(ang, sf_json_number(net->angle[i]));
        const unsigned b = net->base[i];
        const char *s = b == (SF_ARCH_BASE_LEFT | SF_ARCH_BASE_RIGHT) ? "both" : side_name(b);
        cJSON_AddItemToArray(base, s ? cJSON_CreateString(s) : cJSON_CreateNull());
    }
    return g;
}

static cJSON *contacts_json(const sf_contact_network *net)
{
    cJSON *c = cJSON_CreateObject();
    const char *names[] = {"kind",   "a",          "b",          "side",           "normal",
                           "points", "separation", "normal_impulse", "side_to_side"};
    cJSON *col[9];
    for (int k = 0; k < 9; k++)
        if (!(col[k] = cJSON_AddArrayToObject(c, names[k]))) {
            cJSON_Delete(c);
            return NULL;
        }
    for (int i = 0; i < net->contact_count; i++) {
        const sf_silo_contact *e = &net->contacts[i];
        cJSON_AddItemToArray(col[0], cJSON_CreateString(kind_name(e->kind)));
        cJSON_AddItemToArray(col[1], cJSON_CreateNumber(e->a));
        cJSON_AddItemToArray(col[2], e->b >= 0 ? cJSON_CreateNumber(e->b) : cJSON_CreateNull());
        const char *s = side_name(e->base_side);
        cJSON_AddItemToArray(col[3], s ? cJSON_CreateString(s) : cJSON_CreateNull());
        cJSON_AddItemToArray(col[4], pair(e->normal.x, e->normal.y));
        cJSON *pts = cJSON_CreateArray(), *sep = cJSON_CreateArray();
        for (int p = 0; p < e->point_count; p++) {
            cJSON_AddItemToArray(pts, pair(e->points[p].x, e->points[p].y));
            cJSON_AddItemToArray(sep, sf_json_number(e->separation[p]));
        }
        cJSON_AddItemToArray(col[5], pts);
        cJSON_AddItemToArray(col[6], sep);
        cJSON_AddItemToArray(col[7], sf_json_number(e->normal_impulse));
        cJSON_AddItemToArray(col[8], cJSON_CreateBool(e->side_to_side));
    }
    return c;
}

static cJSON *arch_json(const sf_clog_record *rec)
{
    const sf_arch *a = &rec->arch;
    cJSON *o = cJSON_CreateObject();
    cJSON_AddBoolToObject(o, "found", a->found);
    cJSON_AddNumberToObject(o, "size", a->size);
    cJSON_AddItemToObject(o, "ids", ints(a->ids, a->size));
    int chain[a->path_length > 0 ? a->path_length : 1];
    for (int k = 0; k < a->path_length; k++)
        chain[k] = rec->net.grain[a->path[k]];
    cJSON_AddItemToObject(o, "chain", ints(chain, a->path_length));
    sf_json_add_number(o, "aspect_ratio", a->aspect_ratio);
    sf_json_add_number(o, "y_cm", a->y_cm);
    sf_json_add_number(o, "x_min", a->x_min);
    sf_json_add_number(o, "x_max", a->x_max);
    sf_json_add_number(o, "y_min", a->y_min);
    sf_json_add_number(o, "y_max", a->y_max);
    return o;
}

cJSON *sf_clog_json(const sf_silo *silo, const sf_clog_record *rec, int index)
{
    if (!silo || !rec)
        return NULL;
    const sf_silo_def *sd = sf_silo_get_def(silo);
    const sf_grain_geometry *g = sf_silo_grain(silo);
    const sf_contact_network *net = &rec->net;
    cJSON *root = cJSON_CreateObject();
    cJSON_AddNumberToObject(root, "index", index);
    cJSON_AddStringToObject(root, "units", "SI: m, s, rad, N s; base at y = 0, outlet centred "
                                           "on x = 0");
    sf_json_add_number(root, "time", sf_silo_time(silo));
    sf_json_add_number(root, "open_time", sf_silo_open_time(silo));
    cJSON_AddNumberToObject(root, "exits", sf_silo_exit_count(silo));
    char seed[32];
    snprintf(seed, sizeof seed, "%llu", (unsigned long long)sd->seed);
    cJSON_AddStringToObject(root, "seed", seed);
    cJSON_AddStringToObject(root, "engine", sf_engine_name(sd->engine));
    cJSON *silo_o = cJSON_AddObjectToObject(root, "silo");
    sf_json_add_number(silo_o, "d", sd->d);
    sf_json_add_number(silo_o, "width", sd->width);
    sf_json_add_number(silo_o, "aperture", sd->aperture);
    sf_json_add_number(silo_o, "x_left", net->x_left);
    sf_json_add_number(silo_o, "x_right", net->x_right);
    cJSON *gr = cJSON_AddObjectToObject(root, "grain");
    cJSON_AddStringToObject(gr, "shape", sf_grain_kind_name(g->sides));
    cJSON_AddNumberToObject(gr, "sides", g->sides);
    cJSON_AddStringToObject(gr, "size_match", sf_size_match_name(sd->size_match));
    sf_json_add_number(gr, "circumradius", g->circumradius);
    sf_json_add_number(gr, "area", g->area);
    cJSON *tol = cJSON_AddObjectToObject(root, "contact_rules");
    sf_json_add_number(tol, "touch_tolerance", net->def.touch_tolerance);
    sf_json_add_number(tol, "parallel_tolerance", net->def.parallel_tolerance);
    cJSON *sts = cJSON_AddObjectToObject(root, "side_to_side");
    cJSON_AddNumberToObject(sts, "grain_contacts", net->grain_contacts);
    cJSON_AddNumberToObject(sts, "side_to_side", net->side_to_side);
    sf_json_add_number(sts, "fraction", net->side_to_side_fraction);
    cJSON_AddItemToObject(root, "arch", arch_json(rec));
    cJSON_AddItemToObject(root, "grains", grains_json(net));
    cJSON_AddItemToObject(root, "contacts", contacts_json(net));
    /* any failed allocation above leaves a member out: report it as out of memory */
    const char *need[] = {"silo", "grain", "contact_rules", "side_to_side", "arch", "grains",
                          "contacts"};
    for (size_t k = 0; k < sizeof need / sizeof need[0]; k++)
        if (!cJSON_GetObjectItemCaseSensitive(root, need[k])) {
            cJSON_Delete(root);
            return NULL;
        }
    return root;
}

static bool in_arch(const sf_arch *a, int node)
{
    for (int k = 0; k < a->size; k++)
        if (a->nodes[k] == node)
            return true;
    return false;
}

/* Node of a grain index (nodes are sorted by grain index). */
static int node_of(const sf_contact_network *net, int grain)
{
    int lo = 0, hi = net->node_count - 1;
    while (lo <= hi) {
        const int mid = (lo + hi) / 2;
        if (net->grain[mid] == grain)
            return mid;
        if (net->grain[mid] < grain)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return -1;
}

static void line(cairo_t *cr, const sf_io_view *v, sf_vec2 p, sf_vec2 q)
{
    double px, py, qx, qy;
    sf_io_to_px(v, p.x, p.y, &px, &py);
    sf_io_to_px(v, q.x, q.y, &qx, &qy);
    cairo_move_to(cr, px, py);
    cairo_line_to(cr, qx, qy);
    cairo_stroke(cr);
}

int sf_clog_write_png(const sf_silo *silo, const sf_clog_record *rec,
                      const sf_clog_save_def *def_in, int index, const char *path, char *msg,
                      size_t msg_len)
{
    if (!silo || !rec || !path) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "clog picture: missing silo, record or path");
        return SF_ERR_INVALID;
    }
    const sf_clog_save_def def = def_in ? *def_in : sf_default_clog_save_def();
    if (!(def.px_per_d >= 1.0 && def.px_per_d <= 100.0) || !(def.height >= 0.0)) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: clog picture scale %g px/d and height %g d; allowed 1 "
                                   "to 100 px/d and a height >= 0 d (0: automatic)",
                     path, def.px_per_d, def.height);
        return SF_ERR_INVALID;
    }
    const sf_silo_def *sd = sf_silo_get_def(silo);
    const sf_world *w = sf_silo_world(silo);
    const sf_contact_network *net = &rec->net;
    const sf_arch *arch = &rec->arch;
    const double d = sd->d;
    double top = def.height > 0.0 ? def.height : (arch->found ? arch->y_max / d + 8.0 : 10.0);
    if (top < 10.0 && !(def.height > 0.0))
        top = 10.0;
    if (top > sd->height + 2.0)
        top = sd->height + 2.0;
    const double margin = 1.0 * d, title_px = 30.0;
    sf_io_view v;
    v.scale = def.px_per_d / d;
    v.x0 = -0.5 * sd->width * d - margin;
    v.y_top = top * d;
    v.ox = 0.0;
    v.oy = title_px;
    const double y_bottom = -2.0 * d;
    const double plot_w = (sd->width * d + 2.0 * margin) * v.scale,
                 plot_h = (v.y_top - y_bottom) * v.scale;
    const int width = (int)ceil(plot_w), height = (int)ceil(plot_h + title_px);
    cairo_surface_t *surf;
    cairo_t *cr;
    const int rc0 = sf_io_canvas(width, height, path, "the scale", &surf, &cr, msg, msg_len);
    if (rc0 != SF_OK)
        return rc0;
    cairo_save(cr);
    cairo_rectangle(cr, 0, title_px, plot_w, plot_h);
    cairo_clip(cr);
    const double line_w = fmax(1.0, 0.12 * def.px_per_d);
    sf_io_draw_walls(cr, &v, w, line_w);

    /* Grains: light grey, the arch's orange. */
    cairo_set_line_width(cr, fmax(0.5, 0.05 * def.px_per_d));
    const int nb = sf_world_body_count(w);
    for (int i = 0; i < nb; i++) {
        sf_body_view b;
        if (sf_world_get_body(w, i, &b) != SF_OK || b.is_static)
            continue;
        const int node = node_of(net, (int)b.user_data);
        sf_io_body_path(cr, &v, &b);
        if (node >= 0 && arch->found && in_arch(arch, node))
            cairo_set_source_rgb(cr, 0.98, 0.62, 0.25);
        else
            cairo_set_source_rgb(cr, 0.86, 0.86, 0.86);
        cairo_fill_preserve(cr);
        cairo_set_source_rgb(cr, 0.45, 0.45, 0.45);
        cairo_stroke(cr);
    }
    /* Bonds between centres: grey, side to side green; base contacts as blue dots. */
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    for (int k = 0; k < net->contact_count; k++) {
        const sf_silo_contact *c = &net->contacts[k];
        if (c->kind == SF_CONTACT_GRAIN) {
            const int na = node_of(net, c->a), nb2 = node_of(net, c->b);
            if (na < 0 || nb2 < 0)
                continue;
            if (c->side_to_side)
                cairo_set_source_rgb(cr, 0.1, 0.6, 0.2);
            else
                cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
            cairo_set_line_width(cr, fmax(1.0, (c->side_to_side ? 0.12 : 0.07) * def.px_per_d));
            line(cr, &v, net->position[na], net->position[nb2]);
        } else if (c->kind == SF_CONTACT_BASE) {
            double px, py;
            for (int p = 0; p < c->point_count; p++) {
                sf_io_to_px(&v, c->points[p].x, c->points[p].y, &px, &py);
                cairo_set_source_rgb(cr, 0.1, 0.3, 0.9);
                cairo_new_sub_path(cr);
                cairo_arc(cr, px, py, fmax(1.5, 0.12 * def.px_per_d), 0.0, 2.0 * M_PI);
                cairo_fill(cr);
            }
        }
    }
    /* The arch: its chain of bonds in red, over everything. */
    if (arch->found) {
        cairo_set_source_rgb(cr, 0.85, 0.05, 0.05);
        cairo_set_line_width(cr, fmax(1.5, 0.2 * def.px_per_d));
        for (int k = 0; k + 1 < arch->size; k++)
            line(cr, &v, net->position[arch->nodes[k]], net->position[arch->nodes[k + 1]]);
        for (int k = 0; k < arch->size; k++) {
            double px, py;
            sf_io_to_px(&v, net->position[arch->nodes[k]].x, net->position[arch->nodes[k]].y,
                        &px, &py);
            cairo_new_sub_path(cr);
            cairo_arc(cr, px, py, fmax(1.5, 0.15 * def.px_per_d), 0.0, 2.0 * M_PI);
            cairo_fill(cr);
        }
    }
    sf_io_draw_outlet(cr, &v, silo, line_w, def.px_per_d);
    cairo_restore(cr);

    /* Title: two short lines, so that it fits over a narrow silo. */
    char line1[256], line2[256] = "";
    if (def.title) {
        snprintf(line1, sizeof line1, "%s", def.title);
    } else {
        snprintf(line1, sizeof line1, "clog %d: %s, D = %g d, seed %llu, t = %.2f s", index,
                 sf_grain_kind_name(sd->sides), sd->aperture, (unsigned long long)sd->seed,
                 sf_silo_time(silo));
        if (arch->found)
            snprintf(line2, sizeof line2, "arch of %d, aspect %.2f, y_cm %.2f d; side to side %.3f",
                     arch->size, arch->aspect_ratio, arch->y_cm / d, net->side_to_side_fraction);
        else
            snprintf(line2, sizeof line2, "no arch; side to side %.3f",
                     net->side_to_side_fraction);
    }
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 9.0);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_move_to(cr, 4.0, 12.0);
    cairo_show_text(cr, line1);
    cairo_move_to(cr, 4.0, 24.0);
    cairo_show_text(cr, line2);
    cairo_destroy(cr);
    cairo_surface_flush(surf);
    const int rc = sf_io_write_png(surf, path, msg, msg_len);
    cairo_surface_destroy(surf);
    return rc;
}

int sf_clog_save(const sf_silo *silo, const sf_clog_record *rec, const char *dir, int index,
                 const sf_clog_save_def *def_in, char *msg, size_t msg_len)
{
    if (!silo || !rec || !dir) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "clog: missing silo, record or folder");
        return SF_ERR_INVALID;
    }
    if (index < 0) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: clog index %d; must be >= 0", dir, index);
        return SF_ERR_INVALID;
    }
    const sf_clog_save_def def = def_in ? *def_in : sf_default_clog_save_def();
    int rc = sf_make_dirs(dir, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    char name[64], path[4096];
    snprintf(name, sizeof name, "clog_%04d.json", index);
    if ((rc = sf_path_join(path, sizeof path, dir, name)) != SF_OK) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: folder name too long", dir);
        return rc;
    }
    cJSON *root = sf_clog_json(silo, rec, index);
    if (!root) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: out of memory building the clog", path);
        return SF_ERR_NOMEM;
    }
    rc = sf_json_write(path, root, msg, msg_len);
    cJSON_Delete(root);
    if (rc != SF_OK || !def.png)
        return rc;
    snprintf(name, sizeof name, "clog_%04d.png", index);
    if ((rc = sf_path_join(path, sizeof path, dir, name)) != SF_OK) {
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: folder name too long", dir);
        return rc;
    }
    return sf_clog_write_png(silo, rec, &def, index, path, msg, msg_len);
}

/* "clog_N.json" or "clog_N.png" with N of four digits or more, or the temporary of one of them
 * (".clog_N.json.HEX", HEX of six hex digits or more). */
static bool is_clog_file(const char *name)
{
    const bool temp = name[0] == '.';
    const char *p = name + temp;
    if (strncmp(p, "clog_", 5) != 0)
        return false;
    p += 5;
    const size_t digits = strspn(p, "0123456789");
    if (digits < 4)
        return false;
    p += digits;
    size_t ext = strncmp(p, ".json", 5) == 0 ? 5 : strncmp(p, ".png", 4) == 0 ? 4 : 0;
    if (ext == 0)
        return false;
    p += ext;
    if (!temp)
        return *p == '\0';
    if (*p != '.' || strlen(p + 1) < 6)
        return false;
    return strspn(p + 1, "0123456789abcdefABCDEF") == strlen(p + 1);
}

int sf_clog_clear(const char *dir, char *msg, size_t msg_len)
{
    DIR *dp = opendir(dir);
    if (!dp) {
        if (errno == ENOENT)
            return SF_OK;
        if (msg && msg_len)
            snprintf(msg, msg_len, "%s: cannot read the folder: %s", dir, strerror(errno));
        return SF_ERR_IO;
    }
    int rc = SF_OK;
    struct dirent *e;
    char path[4096];
    while (rc == SF_OK && (e = readdir(dp)) != NULL) {
        if (!is_clog_file(e->d_name))
            continue;
        if (sf_path_join(path, sizeof path, dir, e->d_name) != SF_OK) {
            if (msg && msg_len)
                snprintf(msg, msg_len, "%s: folder name too long", dir);
            rc = SF_ERR_INVALID;
        } else if (unlink(path) != 0 && errno != ENOENT) {
            if (msg && msg_len)
                snprintf(msg, msg_len, "%s: cannot remove the previous clog: %s", path,
                         strerror(errno));
            rc = SF_ERR_IO;
        }
    }
    closedir(dp);
    if (rc == SF_OK)
        (void)rmdir(dir); /* only when empty: another file of the user's stays, and the folder */
    return rc;
}
