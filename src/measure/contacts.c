/* The contact network of a silo: grain-grain, grain-base and grain-wall contacts from the
 * engine's manifolds, side-to-side pairs, and the blocking arch on that network. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/contacts.h"

sf_contact_def sf_default_contact_def(void)
{
    sf_contact_def d;
    d.touch_tolerance = 0.0;
    d.parallel_tolerance = 0.05;
    return d;
}

static int fail(char *msg, size_t len, int status, const char *fmt, ...)
{
    if (msg && len) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, len, fmt, ap);
        va_end(ap);
    }
    return status;
}

static bool is_polygon(const sf_body_view *b)
{
    return (b->type == SF_SHAPE_POLYGON || b->type == SF_SHAPE_BOX) && b->vertex_count >= 3 &&
           b->vertices;
}

/* Largest cosine between the outward normal of one of b's faces and the direction n. */
static double best_face_cosine(const sf_body_view *b, sf_vec2 n)
{
    const double c = cos(b->angle), s = sin(b->angle);
    double best = -2.0;
    for (int i = 0; i < b->vertex_count; i++) {
        const sf_vec2 p = b->vertices[i], q = b->vertices[(i + 1) % b->vertex_count];
        const double ex = q.x - p.x, ey = q.y - p.y, len = hypot(ex, ey);
        if (!(len > 0.0))
            continue;
        /* counter-clockwise vertices: the outward normal is the edge turned clockwise */
        const double lx = ey / len, ly = -ex / len;
        const double wx = c * lx - s * ly, wy = s * lx + c * ly;
        const double dot = wx * n.x + wy * n.y;
        if (dot > best)
            best = dot;
    }
    return best;
}

bool sf_contact_side_to_side(const sf_world *world, const sf_contact_view *ct,
                             double touch_tolerance, double parallel_tolerance)
{
    if (!world || !ct || ct->point_count != 2)
        return false;
    if (!(ct->separation[0] <= touch_tolerance && ct->separation[1] <= touch_tolerance))
        return false;
    sf_body_view a, b;
    if (sf_world_find_body(world, ct->body_a, &a) != SF_OK ||
        sf_world_find_body(world, ct->body_b, &b) != SF_OK || !is_polygon(&a) || !is_polygon(&b))
        return false;
    const double cmin = cos(parallel_tolerance);
    const sf_vec2 n = ct->normal, m = {-ct->normal.x, -ct->normal.y};
    return best_face_cosine(&a, n) >= cmin && best_face_cosine(&b, m) >= cmin;
}

void sf_contact_network_free(sf_contact_network *net)
{
    if (!net)
        return;
    free(net->grain);
    free(net->position);
    free(net->angle);
    free(net->base);
    free(net->contacts);
    memset(net, 0, sizeof *net);
    net->side_to_side_fraction = NAN;
}

static int cmp_contact(const void *pa, const void *pb)
{
    const sf_silo_contact *a = pa, *b = pb;
    if (a->kind != b->kind)
        return a->kind < b->kind ? -1 : 1;
    if (a->a != b->a)
        return a->a < b->a ? -1 : 1;
    if (a->b != b->b)
        return a->b < b->b ? -1 : 1;
    return 0;
}

/* The base pieces are the static boxes whose top is the base line y = 0. */
static bool is_base(const sf_body_view *b, double d)
{
    return b->is_static && b->type == SF_SHAPE_BOX &&
           fabs(b->position.y + b->half_extents.y) <= 1e-9 * d;
}

static unsigned base_side(const sf_body_view *box, const sf_vec2 *p, int np, double xl, double xr)
{
    const double lo = box->position.x - box->half_extents.x,
                 hi = box->position.x + box->half_extents.x;
    if (hi <= xl)
        return SF_ARCH_BASE_LEFT;
    if (lo >= xr)
        return SF_ARCH_BASE_RIGHT;
    double x = 0.0; /* the closed gate: by where the grain touches it */
    for (int k = 0; k < np; k++)
        x += p[k].x / np;
    return x <= xl ? SF_ARCH_BASE_LEFT : (x >= xr ? SF_ARCH_BASE_RIGHT : 0u);
}

static int check_def(const sf_contact_def *def, char *msg, size_t len)
{
    if (!(def->touch_tolerance >= 0.0 && def->touch_tolerance <= 1.0))
        return fail(msg, len, SF_ERR_INVALID,
                    "contacts: touch tolerance %g d; allowed 0 to 1 d", def->touch_tolerance);
    if (!(def->parallel_tolerance >= 0.0 && def->parallel_tolerance <= 0.5))
        return fail(msg, len, SF_ERR_INVALID,
                    "contacts: parallel tolerance %g rad; allowed 0 to 0.5 rad",
                    def->parallel_tolerance);
    return SF_OK;
}

int sf_contact_network_read(const sf_silo *silo, const sf_contact_def *def_in,
                            sf_contact_network *out, char *msg, size_t msg_len)
{
    if (!out)
        return fail(msg, msg_len, SF_ERR_INVALID, "contacts: no output given");
    memset(out, 0, sizeof *out);
    out->side_to_side_fraction = NAN;
    if (!silo)
        return fail(msg, msg_len, SF_ERR_INVALID, "contacts: no silo given");
    const sf_contact_def def = def_in ? *def_in : sf_default_contact_def();
    int rc = check_def(&def, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    const sf_silo_def *sd = sf_silo_get_def(silo);
    const sf_world *w = sf_silo_world(silo);
    const int grains = sd->grain_count, bodies = sf_world_body_count(w),
              ncontacts = sf_world_contact_count(w);
    const double touch = def.touch_tolerance * sd->d;
    out->d = sd->d;
    out->def = def;
    sf_silo_outlet(silo, &out->x_left, &out->x_right);

    int *node_of = malloc((size_t)(grains > 0 ? grains : 1) * sizeof *node_of);
    out->grain = malloc((size_t)(bodies > 0 ? bodies : 1) * sizeof *out->grain);
    out->position = malloc((size_t)(bodies > 0 ? bodies : 1) * sizeof *out->position);
    out->angle = malloc((size_t)(bodies > 0 ? bodies : 1) * sizeof *out->angle);
    out->base = calloc((size_t)(bodies > 0 ? bodies : 1), sizeof *out->base);
    out->contacts = malloc((size_t)(ncontacts > 0 ? ncontacts : 1) * sizeof *out->contacts);
    if (!node_of || !out->grain || !out->position || !out->angle || !out->base ||
        !out->contacts) {
        free(node_of);
        sf_contact_network_free(out);
        return fail(msg, msg_len, SF_ERR_NOMEM, "contacts: out of memory for %d bodies", bodies);
    }
    /* Nodes: the grains still in the world, by grain index. */
    int n = 0;
    for (int g = 0; g < grains; g++) {
        node_of[g] = -1;
        sf_body_view b;
        const sf_body_id id = sf_silo_grain_body(silo, g);
        if (id < 0 || sf_world_find_body(w, id, &b) != SF_OK)
            continue;
        node_of[g] = n;
        out->grain[n] = g;
        out->position[n] = b.position;
        out->angle[n] = b.angle;
        n++;
    }
    out->node_count = n;

    int m = 0;
    for (int k = 0; k < ncontacts; k++) {
        sf_contact_view c;
        sf_body_view a, b;
        if (sf_world_get_contact(w, k, &c) != SF_OK || c.point_count < 1 ||
            sf_world_find_body(w, c.body_a, &a) != SF_OK ||
            sf_world_find_body(w, c.body_b, &b) != SF_OK)
            continue;
        double smin = c.separation[0];
        for (int p = 1; p < c.point_count; p++)
            smin = fmin(smin, c.separation[p]);
        if (!(smin <= touch))
            continue;
        const bool ga = !a.is_static && a.user_data < (uint64_t)grains,
                   gb = !b.is_static && b.user_data < (uint64_t)grains;
        if (!ga && !gb)
            continue;
        sf_silo_contact e;
        memset(&e, 0, sizeof e);
        e.point_count = c.point_count > 2 ? 2 : c.point_count;
        e.normal = c.normal;
        for (int p = 0; p < e.point_count; p++) {
            e.points[p] = c.points[p];
            e.separation[p] = c.separation[p];
            e.normal_impulse += c.normal_impulse[p];
        }
        const sf_body_view *other = &b;
        if (ga && gb) {
            e.kind = SF_CONTACT_GRAIN;
            e.a = (int)a.user_data;
            e.b = (int)b.user_data;
            e.side_to_side = sf_contact_side_to_side(w, &c, touch, def.parallel_tolerance);
            if (e.a > e.b) {
                const int t = e.a;
                e.a = e.b;
                e.b = t;
                e.normal = (sf_vec2){-e.normal.x, -e.normal.y};
            }
        } else {
            if (!ga) { /* the grain is b: the normal must point from it */
                other = &a;
                e.normal = (sf_vec2){-e.normal.x, -e.normal.y};
            }
            e.a = (int)(ga ? a.user_data : b.user_data);
            e.b = -1;
            if (is_base(other, sd->d)) {
                e.kind = SF_CONTACT_BASE;
                e.base_side = base_side(other, e.points, e.point_count, out->x_left,
                                        out->x_right);
            } else {
                e.kind = SF_CONTACT_WALL;
            }
        }
        if (node_of[e.a] < 0 || (e.b >= 0 && node_of[e.b] < 0))
            continue;
        if (e.kind == SF_CONTACT_BASE)
            out->base[node_of[e.a]] |= e.base_side;
        if (e.kind == SF_CONTACT_GRAIN) {
            out->grain_contacts++;
            out->side_to_side += e.side_to_side;
        }
        out->contacts[m++] = e;
    }
    free(node_of);
    out->contact_count = m;
    qsort(out->contacts, (size_t)m, sizeof *out->contacts, cmp_contact);
    out->side_to_side_fraction =
        out->grain_contacts > 0 ? (double)out->side_to_side / out->grain_contacts : NAN;
    return SF_OK;
}

int sf_contact_network_arch(const sf_contact_network *net, sf_arch *out, char *msg,
                            size_t msg_len)
{
    if (!out)
        return fail(msg, msg_len, SF_ERR_INVALID, "arch: no output given");
    memset(out, 0, sizeof *out);
    sf_arch_free(out);
    if (!net)
        return sf_arch_detect(NULL, out, msg, msg_len);
    const int n = net->node_count;
    const size_t nn = (size_t)(n > 0 ? n : 1);
    double *x = malloc(nn * sizeof *x), *y = malloc(nn * sizeof *y);
    int *bonds = malloc((size_t)(2 * net->grain_contacts + 1) * sizeof *bonds);
    int max_grain = 0;
    for (int i = 0; i < n; i++)
        if (net->grain[i] > max_grain)
            max_grain = net->grain[i];
    int *node_of = malloc((size_t)(max_grain + 1) * sizeof *node_of);
    int rc = SF_OK;
    if (!x || !y || !bonds || !node_of) {
        rc = fail(msg, msg_len, SF_ERR_NOMEM, "arch: out of memory for %d grains", n);
        goto done;
    }
    for (int g = 0; g <= max_grain; g++)
        node_of[g] = -1;
    for (int i = 0; i < n; i++) {
        x[i] = net->position[i].x;
        y[i] = net->position[i].y;
        node_of[net->grain[i]] = i;
    }
    int m = 0;
    for (int k = 0; k < net->contact_count; k++) {
        const sf_silo_contact *c = &net->contacts[k];
        if (c->kind != SF_CONTACT_GRAIN || m >= net->grain_contacts)
            continue;
        bonds[2 * m] = node_of[c->a];
        bonds[2 * m + 1] = node_of[c->b];
        m++;
    }
    sf_arch_network an;
    memset(&an, 0, sizeof an);
    an.node_count = n;
    an.x = x;
    an.y = y;
    an.id = net->grain;
    an.base = net->base;
    an.bond_count = m;
    an.bonds = bonds;
    an.outlet_x = 0.5 * (net->x_left + net->x_right);
    rc = sf_arch_detect(&an, out, msg, msg_len);
done:
    free(x);
    free(y);
    free(bonds);
    free(node_of);
    return rc;
}

void sf_clog_record_free(sf_clog_record *rec)
{
    if (!rec)
        return;
    sf_contact_network_free(&rec->net);
    sf_arch_free(&rec->arch);
}

int sf_clog_measure(const sf_silo *silo, const sf_contact_def *def, sf_clog_record *out,
                    char *msg, size_t msg_len)
{
    if (!out)
        return fail(msg, msg_len, SF_ERR_INVALID, "clog: no output given");
    memset(out, 0, sizeof *out);
    sf_arch_free(&out->arch);
    int rc = sf_contact_network_read(silo, def, &out->net, msg, msg_len);
    if (rc == SF_OK)
        rc = sf_contact_network_arch(&out->net, &out->arch, msg, msg_len);
    return rc;
}
