/* Grain geometry: disks and regular polygons sized to match a reference disk. */
#include <math.h>
#include <string.h>

#include "siloflow/silo.h"

const char *sf_size_match_name(sf_size_match m)
{
    switch (m) {
    case SF_MATCH_AREA:
        return "area";
    case SF_MATCH_CIRCUMRADIUS:
        return "circumradius";
    case SF_MATCH_PERIMETER:
        return "perimeter";
    case SF_MATCH_SIDE:
        return "side";
    case SF_MATCH_INRADIUS:
        return "inradius";
    }
    return "unknown";
}

int sf_size_match_parse(const char *name, sf_size_match *out)
{
    static const sf_size_match all[] = {SF_MATCH_AREA, SF_MATCH_CIRCUMRADIUS, SF_MATCH_PERIMETER,
                                        SF_MATCH_SIDE, SF_MATCH_INRADIUS};
    if (!name || !out)
        return SF_ERR_INVALID;
    for (size_t i = 0; i < sizeof all / sizeof all[0]; ++i) {
        if (strcmp(name, sf_size_match_name(all[i])) == 0) {
            *out = all[i];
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
    switch (sides) {
    case 0:
        return "disk";
    case 3:
        return "triangle";
    case 4:
        return "square";
    case 5:
        return "pentagon";
    case 6:
        return "hexagon";
    case 7:
        return "heptagon";
    case 8:
        return "octagon";
    default:
        return "polygon";
    }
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
