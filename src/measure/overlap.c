#include "siloflow/overlap.h"

#include <math.h>

/* One Sutherland-Hodgman pass against the half-plane s * (coord - c) >= 0, where coord is x
 * (axis 0) or y (axis 1). The crossing point gets exactly c on the clipping axis so that pieces
 * of one polygon in neighbouring cells share their cut edges bit for bit. */
static int clip_half(const sf_vec2 *in, int n, int axis, double c, double s, sf_vec2 *out)
{
    int m = 0;
    for (int i = 0; i < n; ++i) {
        sf_vec2 p = in[i];
        sf_vec2 q = in[(i + 1) % n];
        double pu = axis == 0 ? p.x : p.y;
        double qu = axis == 0 ? q.x : q.y;
        bool pin = s * (pu - c) >= 0.0;
        bool qin = s * (qu - c) >= 0.0;
        if (pin)
            out[m++] = p;
        if (pin != qin) {
            double t = (c - pu) / (qu - pu);
            sf_vec2 x;
            if (axis == 0) {
                x.x = c;
                x.y = p.y + t * (q.y - p.y);
            } else {
                x.x = p.x + t * (q.x - p.x);
                x.y = c;
            }
            out[m++] = x;
        }
    }
    return m;
}

int sf_clip_convex_rect(const sf_vec2 *in, int n, sf_rect r, sf_vec2 *out)
{
    if (n < 3 || n > SF_MAX_POLYGON_VERTICES || in == NULL || out == NULL)
        return -1;
    if (!(r.x1 > r.x0) || !(r.y1 > r.y0))
        return 0;
    sf_vec2 a[SF_CLIP_MAX_VERTICES], b[SF_CLIP_MAX_VERTICES];
    int m = clip_half(in, n, 0, r.x0, 1.0, a);
    if (m == 0)
        return 0;
    m = clip_half(a, m, 0, r.x1, -1.0, b);
    if (m == 0)
        return 0;
    m = clip_half(b, m, 1, r.y0, 1.0, a);
    if (m == 0)
        return 0;
    m = clip_half(a, m, 1, r.y1, -1.0, out);
    return m;
}

double sf_polygon_signed_area(const sf_vec2 *v, int n)
{
    if (n < 3 || v == NULL)
        return 0.0;
    /* Relative to v[0]: products of small differences instead of large coordinates. */
    double ox = v[0].x, oy = v[0].y, sum = 0.0;
    for (int i = 1; i + 1 < n; ++i) {
        double ax = v[i].x - ox, ay = v[i].y - oy;
        double bx = v[i + 1].x - ox, by = v[i + 1].y - oy;
        sum += ax * by - ay * bx;
    }
    return 0.5 * sum;
}

double sf_overlap_polygon_rect(const sf_vec2 *v, int n, sf_rect r)
{
    if (n < 3 || n > SF_MAX_POLYGON_VERTICES || v == NULL)
        return 0.0;
    if (!(r.x1 > r.x0) || !(r.y1 > r.y0))
        return 0.0;
    double bx0 = v[0].x, bx1 = v[0].x, by0 = v[0].y, by1 = v[0].y;
    for (int i = 1; i < n; ++i) {
        bx0 = fmin(bx0, v[i].x);
        bx1 = fmax(bx1, v[i].x);
        by0 = fmin(by0, v[i].y);
        by1 = fmax(by1, v[i].y);
    }
    if (bx0 >= r.x1 || bx1 <= r.x0 || by0 >= r.y1 || by1 <= r.y0)
        return 0.0;
    if (bx0 >= r.x0 && bx1 <= r.x1 && by0 >= r.y0 && by1 <= r.y1)
        return fabs(sf_polygon_signed_area(v, n));
    sf_vec2 c[SF_CLIP_MAX_VERTICES];
    int m = sf_clip_convex_rect(v, n, r, c);
    return fabs(sf_polygon_signed_area(c, m));
}

/* Integral of the upper half-chord sqrt(r^2 - t^2) from 0 to x, |x| <= r. atan2 of the
 * half-chord instead of asin(x / r): asin loses half the digits next to |x| = r. */
static double half_chord_integral(double x, double r)
{
    double s = sqrt(fmax(0.0, (r - x) * (r + x)));
    return 0.5 * (x * s + r * r * atan2(x, s));
}

/* Area of the disk of radius r centred at the origin inside the quadrant x <= X, y <= Y.
 * Integrating the vertical chord over x: where the line y = Y cuts the disk (|x| < w) the chord
 * is Y + s(x), elsewhere it is the whole chord 2 s(x) (Y >= 0) or nothing (Y < 0). */
static double disk_quadrant(double X, double Y, double r)
{
    if (X <= -r || Y <= -r)
        return 0.0;
    if (X > r)
        X = r;
    if (Y > r)
        Y = r;
    double w = sqrt(fmax(0.0, (r - Y) * (r + Y)));
    double hi = fmin(X, w); /* [-w, hi] is the part of [-r, X] where y = Y cuts the disk */
    double cut = 0.0;
    if (hi > -w)
        cut = half_chord_integral(hi, r) - half_chord_integral(-w, r);
    if (Y >= 0.0) {
        double whole = 2.0 * (half_chord_integral(X, r) - half_chord_integral(-r, r));
        if (hi > -w)
            whole -= cut - Y * (hi + w);
        return whole;
    }
    if (hi <= -w)
        return 0.0;
    return cut + Y * (hi + w);
}

double sf_overlap_disk_rect(sf_vec2 c, double radius, sf_rect r)
{
    if (!(radius > 0.0) || !(r.x1 > r.x0) || !(r.y1 > r.y0))
        return 0.0;
    double x0 = r.x0 - c.x, x1 = r.x1 - c.x, y0 = r.y0 - c.y, y1 = r.y1 - c.y;
    if (x0 >= radius || x1 <= -radius || y0 >= radius || y1 <= -radius)
        return 0.0;
    if (x0 <= -radius && x1 >= radius && y0 <= -radius && y1 >= radius)
        return M_PI * radius * radius;
    double a = disk_quadrant(x1, y1, radius) - disk_quadrant(x0, y1, radius) -
               disk_quadrant(x1, y0, radius) + disk_quadrant(x0, y0, radius);
    return fmax(0.0, a);
}
