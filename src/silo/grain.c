/*
 * Everything the silo layer knows about a grain's shape: the table of names, the geometry sized
 * to match the reference disk, the engine body, the bounding box at an angle, and the exact
 * tests placement and the restart protocols use. A new shape goes here (and in the engine).
 */
#include <math.h>
#include <string.h>

#include "silo_internal.h"

#define SF_X_NAME(e, name, rest) name,
#define SF_X_SIDES(e, name, sides) sides,
const char *const sf_grain_shape_names[] = {SF_GRAIN_SHAPES(SF_X_NAME) NULL};
static const int shape_sides[] = {SF_GRAIN_SHAPES(SF_X_SIDES)};
const char *const sf_size_match_names[] = {SF_SIZE_MATCHES(SF_X_NAME) NULL};
#undef SF_X_NAME
#undef SF_X_SIDES

const char *sf_grain_shape_name(int shape)
{
    return shape >= 0 && shape < SF_GRAIN_SHAPE_COUNT ? sf_grain_shape_names[shape] : "unknown";
}

int sf_grain_shape_sides(int shape)
{
    return shape >= 0 && shape < SF_GRAIN_SHAPE_COUNT ? shape_sides[shape] : -1;
}

const char *sf_size_match_name(sf_size_match m)
{
    return (int)m >= 0 && m < SF_MATCH_COUNT ? sf_size_match_names[m] : "unknown";
}

int sf_size_match_parse(const char *name, sf_size_match *out)
{
    if (!name || !out)
        return SF_ERR_INVALID;
    for (int i = 0; i < SF_MATCH_COUNT; ++i) {
        if (strcmp(name, sf_size_match_names[i]) == 0) {
            *out = (sf_size_match)i;
            return SF_OK;
        }
    }
    /* "apothem" is the usual name of the inradius of a regular polygon. */
    if (strcmp(name, "apothem") == 0) {
        *out = SF_MATCH_INRADIUS;
        return SF_OK;
    }
    return SF_ERR_INVALID;
}

const char *sf_grain_kind_name(int sides)
{
    for (int i = 0; i < SF_GRAIN_SHAPE_COUNT; ++i)
        if (shape_sides[i] == sides)
            return sf_grain_shape_names[i];
    return "polygon";
}

int sf_grain_geometry_make(int sides, sf_size_match match, double d, sf_grain_geometry *out)
{
    if (!out || !isfinite(d) || !(d > 0.0))
        return SF_ERR_INVALID;
    if (sides == 0) {
        *out = (sf_grain_geometry){.sides = 0,
                                   .circumradius = 0.5 * d,
                                   .inradius = 0.5 * d,
                                   .side = 0.0,
                                   .perimeter = M_PI * d,
                                   .area = 0.25 * M_PI * d * d};
        return SF_OK;
    }
    if (sides < 3 || sides > SF_MAX_POLYGON_VERTICES)
        return SF_ERR_INVALID;
    const double n = sides;
    const double s1 = sin(M_PI / n), c1 = cos(M_PI / n), s2 = sin(2.0 * M_PI / n);
    double r; /* circumradius */
    switch (match) {
    case SF_MATCH_AREA:
        r = sqrt(M_PI * d * d / (2.0 * n * s2));
        break;
    case SF_MATCH_CIRCUMRADIUS:
        r = 0.5 * d;
        break;
    case SF_MATCH_PERIMETER:
        r = M_PI * d / (2.0 * n * s1);
        break;
    case SF_MATCH_SIDE:
        r = d / (2.0 * s1);
        break;
    case SF_MATCH_INRADIUS:
        r = d / (2.0 * c1);
        break;
    default:
        return SF_ERR_INVALID;
    }
    out->sides = sides;
    out->circumradius = r;
    out->inradius = r * c1;
    out->side = 2.0 * r * s1;
    out->perimeter = n * out->side;
    out->area = 0.5 * n * r * r * s2;
    return SF_OK;
}

int sf_grain_polygon_vertices(const sf_grain_geometry *g, double angle, sf_vec2 *out)
{
    if (!g || !out || g->sides < 3)
        return 0;
    const int n = g->sides;
    /* Vertex 0 sits at -pi/2 - pi/n so that edge 0-1 is horizontal at the bottom. */
    const double a0 = -0.5 * M_PI - M_PI / n + angle;
    for (int k = 0; k < n; ++k) {
        const double a = a0 + 2.0 * M_PI * k / n;
        out[k] = (sf_vec2){g->circumradius * cos(a), g->circumradius * sin(a)};
    }
    return n;
}

double sf_grain_skin(const sf_grain_geometry *g, const sf_silo_def *def)
{
    if (g->sides == 0)
        return 0.0;
    /* Box2D 2.4.1 rounds every polygon by b2_polygonRadius = 0.01 m. */
    return def->engine == SF_ENGINE_BOX2D ? 0.01 : def->world.polygon_radius;
}

void sf_grain_body_shape(const sf_grain_geometry *g, sf_body_def *b, sf_vec2 *local)
{
    sf_grain_polygon_vertices(g, 0.0, local);
    b->type = g->sides > 0 ? SF_SHAPE_POLYGON : SF_SHAPE_DISK;
    b->radius = g->circumradius;
    b->vertex_count = g->sides;
    b->vertices = g->sides > 0 ? local : NULL;
}

/* The local outline turned by angle and moved to c. */
static void transform(const sf_vec2 *local, int n, sf_vec2 c, double angle, sf_vec2 *out)
{
    const double cs = cos(angle), sn = sin(angle);
    for (int k = 0; k < n; ++k)
        out[k] = (sf_vec2){c.x + cs * local[k].x - sn * local[k].y,
                           c.y + sn * local[k].x + cs * local[k].y};
}

int sf_grain_outline(const sf_grain_geometry *g, sf_vec2 c, double angle, sf_vec2 *out)
{
    if (g->sides == 0)
        return 0;
    sf_vec2 local[SF_MAX_POLYGON_VERTICES];
    sf_grain_polygon_vertices(g, 0.0, local);
    transform(local, g->sides, c, angle, out);
    return g->sides;
}

void sf_grain_bounds(const sf_grain_geometry *g, double angle, sf_vec2 *lo, sf_vec2 *hi)
{
    const double R = g->circumradius;
    *lo = (sf_vec2){-R, -R};
    *hi = (sf_vec2){R, R};
    if (g->sides == 0)
        return;
    sf_vec2 v[SF_MAX_POLYGON_VERTICES];
    sf_grain_outline(g, (sf_vec2){0.0, 0.0}, angle, v);
    *lo = (sf_vec2){INFINITY, INFINITY};
    *hi = (sf_vec2){-INFINITY, -INFINITY};
    for (int k = 0; k < g->sides; ++k) {
        lo->x = fmin(lo->x, v[k].x);
        hi->x = fmax(hi->x, v[k].x);
        lo->y = fmin(lo->y, v[k].y);
        hi->y = fmax(hi->y, v[k].y);
    }
}

bool sf_grains_closer(const sf_grain_geometry *g, sf_vec2 pa, double aa, sf_vec2 pb, double ab,
                      double gap)
{
    const double R = g->circumradius;
    if (!sf_disks_closer(pa, R, pb, R, gap))
        return false; /* circumscribed disks apart: shapes apart */
    if (g->sides == 0)
        return true;
    sf_vec2 va[SF_MAX_POLYGON_VERTICES], vb[SF_MAX_POLYGON_VERTICES];
    sf_grain_outline(g, pa, aa, va);
    sf_grain_outline(g, pb, ab, vb);
    return sf_polygons_closer(va, g->sides, vb, g->sides, gap);
}

/* Squared distance from p to the segment a-b. */
static double segment_distance2(sf_vec2 p, sf_vec2 a, sf_vec2 b)
{
    const double ex = b.x - a.x, ey = b.y - a.y, wx = p.x - a.x, wy = p.y - a.y;
    const double l2 = ex * ex + ey * ey;
    double t = l2 > 0.0 ? (wx * ex + wy * ey) / l2 : 0.0;
    t = t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t);
    const double dx = wx - t * ex, dy = wy - t * ey;
    return dx * dx + dy * dy;
}

bool sf_grain_segment_meets(const sf_grain_geometry *g, sf_vec2 c, double angle, sf_vec2 a,
                            sf_vec2 b)
{
    const double R = g->circumradius;
    if (segment_distance2(c, a, b) >= R * R)
        return false; /* the circumscribed disk misses it */
    if (g->sides == 0)
        return true;
    /* A segment is a convex polygon of two points: the separating-axis test covers it. */
    sf_vec2 v[SF_MAX_POLYGON_VERTICES];
    sf_grain_outline(g, c, angle, v);
    const sf_vec2 seg[2] = {a, b};
    return sf_polygons_closer(seg, 2, v, g->sides, 0.0);
}
