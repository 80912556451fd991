/* Shape validation and exact mass properties of disks and convex polygons. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "backend.h"

static int fail(char *msg, size_t msg_len, int status, const char *fmt, ...)
{
    if (msg && msg_len > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, msg_len, fmt, ap);
        va_end(ap);
    }
    return status;
}

static bool finite2(sf_vec2 v) { return isfinite(v.x) && isfinite(v.y); }

double sf_mix_friction(double fa, double fb) { return sqrt(fa * fb); }
double sf_mix_restitution(double ea, double eb) { return ea > eb ? ea : eb; }

/*
 * Area, centroid and polar moment of a convex polygon about its centroid, by a fan of triangles
 * from the first vertex (exact for any simple polygon given counter-clockwise).
 */
static void polygon_mass(const sf_vec2 *v, int n, double density, sf_mass_props *out)
{
    const sf_vec2 o = v[0];
    double area = 0.0, cx = 0.0, cy = 0.0, j = 0.0; /* j: second moment about o */
    for (int i = 1; i + 1 < n; ++i) {
        const double ax = v[i].x - o.x, ay = v[i].y - o.y;
        const double bx = v[i + 1].x - o.x, by = v[i + 1].y - o.y;
        const double cross = ax * by - ay * bx;
        const double a = 0.5 * cross;
        area += a;
        cx += a * (ax + bx) / 3.0;
        cy += a * (ay + by) / 3.0;
        j += cross / 12.0 * (ax * ax + ax * bx + bx * bx + ay * ay + ay * by + by * by);
    }
    cx /= area;
    cy /= area;
    out->area = area;
    out->mass = density * area;
    out->centroid = (sf_vec2){o.x + cx, o.y + cy};
    out->inertia = density * (j - area * (cx * cx + cy * cy));
}

static int check_polygon(const sf_vec2 *v, int n, char *msg, size_t msg_len)
{
    if (n < 3 || n > SF_MAX_POLYGON_VERTICES)
        return fail(msg, msg_len, SF_ERR_INVALID, "polygon has %d vertices; allowed 3..%d", n,
                    SF_MAX_POLYGON_VERTICES);
    if (!v)
        return fail(msg, msg_len, SF_ERR_INVALID, "polygon vertices missing");
    double scale = 0.0;
    for (int i = 0; i < n; ++i) {
        if (!finite2(v[i]))
            return fail(msg, msg_len, SF_ERR_NONFINITE, "polygon vertex %d is not finite", i);
        scale = fmax(scale, fmax(fabs(v[i].x - v[0].x), fabs(v[i].y - v[0].y)));
    }
    if (!(scale > 0.0))
        return fail(msg, msg_len, SF_ERR_INVALID, "polygon is degenerate (all vertices coincide)");
    const double eps = 1e-12 * scale * scale;
    for (int i = 0; i < n; ++i) {
        const sf_vec2 a = v[i], b = v[(i + 1) % n], c = v[(i + 2) % n];
        const double ex = b.x - a.x, ey = b.y - a.y;
        if (hypot(ex, ey) <= 1e-9 * scale)
            return fail(msg, msg_len, SF_ERR_INVALID,
                        "polygon is degenerate: vertices %d and %d coincide", i, (i + 1) % n);
        const double cross = ex * (c.y - b.y) - ey * (c.x - b.x);
        if (cross < -eps)
            return fail(msg, msg_len, SF_ERR_INVALID,
                        "polygon is not convex and counter-clockwise at vertex %d "
                        "(clockwise winding or a reflex corner)",
                        (i + 1) % n);
        if (cross <= eps)
            return fail(msg, msg_len, SF_ERR_INVALID,
                        "polygon is degenerate: vertices %d, %d, %d are collinear", i,
                        (i + 1) % n, (i + 2) % n);
    }
    /* Convex at every corner is not enough: the boundary must also turn only once. */
    double turn = 0.0;
    for (int i = 0; i < n; ++i) {
        const sf_vec2 a = v[i], b = v[(i + 1) % n], c = v[(i + 2) % n];
        turn += atan2((b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x),
                      (b.x - a.x) * (c.x - b.x) + (b.y - a.y) * (c.y - b.y));
    }
    if (fabs(turn - 2.0 * M_PI) > 1e-6)
        return fail(msg, msg_len, SF_ERR_INVALID,
                    "polygon is not simple: its boundary winds %.3g times", turn / (2.0 * M_PI));
    return SF_OK;
}

int sf_compute_mass(const sf_body_def *def, sf_mass_props *out, char *msg, size_t msg_len)
{
    sf_valid_body vb;
    const int rc = sf_validate_body(def, &vb, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    *out = vb.mass;
    return SF_OK;
}

int sf_validate_body(const sf_body_def *def, sf_valid_body *out, char *msg, size_t msg_len)
{
    if (!def || !out)
        return fail(msg, msg_len, SF_ERR_INVALID, "null body definition");
    memset(out, 0, sizeof *out);
    out->def = *def;
    out->def.vertices = out->vertices;
    if (!finite2(def->position) || !isfinite(def->angle) || !finite2(def->velocity) ||
        !isfinite(def->angular_velocity))
        return fail(msg, msg_len, SF_ERR_NONFINITE, "body position, angle or velocity is not finite");
    if (!isfinite(def->friction) || !isfinite(def->restitution) || !isfinite(def->density))
        return fail(msg, msg_len, SF_ERR_NONFINITE, "body friction, restitution or density is not finite");
    if (def->friction < 0.0)
        return fail(msg, msg_len, SF_ERR_INVALID, "friction %g is negative; allowed >= 0", def->friction);
    if (def->restitution < 0.0 || def->restitution > 1.0)
        return fail(msg, msg_len, SF_ERR_INVALID, "restitution %g is outside [0, 1]", def->restitution);
    if (!def->is_static && !(def->density > 0.0))
        return fail(msg, msg_len, SF_ERR_INVALID, "density %g of a dynamic body; allowed > 0",
                    def->density);

    sf_mass_props mp = {0};
    switch (def->type) {
    case SF_SHAPE_DISK:
        if (!isfinite(def->radius))
            return fail(msg, msg_len, SF_ERR_NONFINITE, "disk radius is not finite");
        if (!(def->radius > 0.0))
            return fail(msg, msg_len, SF_ERR_INVALID, "disk radius %g; allowed > 0", def->radius);
        mp.area = M_PI * def->radius * def->radius;
        mp.mass = def->density * mp.area;
        mp.inertia = 0.5 * mp.mass * def->radius * def->radius;
        mp.centroid = (sf_vec2){0.0, 0.0};
        out->bounding_radius = def->radius;
        out->def.vertex_count = 0;
        out->def.vertices = NULL;
        break;
    case SF_SHAPE_POLYGON: {
        const int rc = check_polygon(def->vertices, def->vertex_count, msg, msg_len);
        if (rc != SF_OK)
            return rc;
        polygon_mass(def->vertices, def->vertex_count, def->is_static ? 1.0 : def->density, &mp);
        if (def->is_static)
            mp.mass = 0.0, mp.inertia = 0.0;
        double rmax = 0.0;
        for (int i = 0; i < def->vertex_count; ++i) {
            out->vertices[i] = (sf_vec2){def->vertices[i].x - mp.centroid.x,
                                         def->vertices[i].y - mp.centroid.y};
            rmax = fmax(rmax, hypot(out->vertices[i].x, out->vertices[i].y));
        }
        out->bounding_radius = rmax;
        /* The centroid moves with the body: position names the local origin. */
        const double c = cos(def->angle), s = sin(def->angle);
        out->def.position.x = def->position.x + c * mp.centroid.x - s * mp.centroid.y;
        out->def.position.y = def->position.y + s * mp.centroid.x + c * mp.centroid.y;
        break;
    }
    case SF_SHAPE_BOX: {
        if (!def->is_static)
            return fail(msg, msg_len, SF_ERR_INVALID, "boxes must be static");
        const double hx = def->half_extents.x, hy = def->half_extents.y;
        if (!isfinite(hx) || !isfinite(hy))
            return fail(msg, msg_len, SF_ERR_NONFINITE, "box half extents are not finite");
        if (!(hx > 0.0) || !(hy > 0.0))
            return fail(msg, msg_len, SF_ERR_INVALID, "box half extents (%g, %g); allowed > 0", hx, hy);
        out->vertices[0] = (sf_vec2){-hx, -hy};
        out->vertices[1] = (sf_vec2){hx, -hy};
        out->vertices[2] = (sf_vec2){hx, hy};
        out->vertices[3] = (sf_vec2){-hx, hy};
        out->def.vertex_count = 4;
        mp.area = 4.0 * hx * hy;
        out->bounding_radius = hypot(hx, hy);
        break;
    }
    case SF_SHAPE_SEGMENT: {
        if (!def->is_static)
            return fail(msg, msg_len, SF_ERR_INVALID, "segments must be static");
        if (!finite2(def->p1) || !finite2(def->p2))
            return fail(msg, msg_len, SF_ERR_NONFINITE, "segment end points are not finite");
        const double len = hypot(def->p2.x - def->p1.x, def->p2.y - def->p1.y);
        if (!(len > 0.0))
            return fail(msg, msg_len, SF_ERR_INVALID, "segment has zero length");
        out->def.position = (sf_vec2){0.5 * (def->p1.x + def->p2.x), 0.5 * (def->p1.y + def->p2.y)};
        out->def.angle = 0.0;
        out->bounding_radius = 0.5 * len;
        break;
    }
    default:
        return fail(msg, msg_len, SF_ERR_INVALID, "unknown shape type %d", (int)def->type);
    }
    if (def->is_static) {
        out->def.velocity = (sf_vec2){0.0, 0.0};
        out->def.angular_velocity = 0.0;
    }
    out->mass = mp;
    return SF_OK;
}
