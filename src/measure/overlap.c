#include "siloflow/overlap.h"

#include <math.h>
#include <string.h>

/* Where the edge p-q (coordinates pu, qu on the axis) crosses the line coord = c; the point gets
 * exactly c on that axis, so that pieces of one polygon in neighbouring cells share their cut
 * edges bit for bit. */
static sf_vec2 axis_crossing(sf_vec2 p, sf_vec2 q, double pu, double qu, int axis, double c)
{
    const double t = (c - pu) / (qu - pu);
    if (axis == 0)
        return (sf_vec2){c, p.y + t * (q.y - p.y)};
    return (sf_vec2){p.x + t * (q.x - p.x), c};
}

/* One Sutherland-Hodgman pass against the half-plane s * (coord - c) >= 0, where coord is x
 * (axis 0) or y (axis 1). */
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
            const sf_vec2 x = axis_crossing(p, q, pu, qu, axis, c);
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

/* Integral of the upper half-chord sqrt(r^2 - t^2) from 0 to x, clamped to |x| <= r. atan2
 * of the half-chord instead of asin(x / r): asin loses half the digits next to |x| = r. */
static double half_chord_integral(double x, double r)
{
    if (x >= r)
        return 0.25 * M_PI * r * r;
    if (x <= -r)
        return -0.25 * M_PI * r * r;
    double s = sqrt((r - x) * (r + x));
    return 0.5 * (x * s + r * r * atan2(x, s));
}

/* What the quadrant area needs of one vertical line x = X (its chord integral) and of one
 * horizontal line y = Y (where it cuts the circle, |x| < w, and the chord integral there), so
 * that a grid of lines costs one transcendental evaluation per line, not per corner. */
typedef struct xline {
    double X, PX; /* X clamped to [-r, r] */
} xline;
typedef struct yline {
    double Y, w, Pw; /* Y clamped to [-r, r] */
} yline;

static xline make_xline(double X, double r)
{
    xline l;
    l.X = X < -r ? -r : (X > r ? r : X);
    l.PX = half_chord_integral(l.X, r);
    return l;
}

static yline make_yline(double Y, double r)
{
    yline l;
    l.Y = Y < -r ? -r : (Y > r ? r : Y);
    l.w = sqrt(fmax(0.0, (r - l.Y) * (r + l.Y)));
    l.Pw = half_chord_integral(l.w, r);
    return l;
}

/* Area of the disk of radius r centred at the origin inside the quadrant x <= X, y <= Y.
 * Integrating the vertical chord over x: where the line y = Y cuts the disk (|x| < w) the chord
 * is Y + s(x), elsewhere it is the whole chord 2 s(x) (Y >= 0) or nothing (Y < 0). The chord
 * integral is odd, so its value at -w is -Pw. */
static double disk_quadrant(const xline *x, const yline *y, double r)
{
    if (x->X <= -r || y->Y <= -r)
        return 0.0;
    double hi = fmin(x->X, y->w); /* [-w, hi] is the part of [-r, X] where y = Y cuts */
    bool cuts = hi > -y->w;
    /* integral over [-w, hi] of s(x), and of the chord's part above y = Y, s(x) - Y */
    double chord = cuts ? (hi == x->X ? x->PX : y->Pw) + y->Pw : 0.0;
    double above = cuts ? chord - y->Y * (hi + y->w) : 0.0;
    if (y->Y >= 0.0)
        return 2.0 * (x->PX + 0.25 * M_PI * r * r) - above;
    return cuts ? chord + y->Y * (hi + y->w) : 0.0;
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
    xline a = make_xline(x0, radius), b = make_xline(x1, radius);
    yline e = make_yline(y0, radius), f = make_yline(y1, radius);
    double area = disk_quadrant(&b, &f, radius) - disk_quadrant(&a, &f, radius) -
                  disk_quadrant(&b, &e, radius) + disk_quadrant(&a, &e, radius);
    return fmax(0.0, area);
}

int sf_overlap_disk_grid(sf_vec2 c, double radius, const double *xs, int nx, const double *ys,
                         int ny, double *areas)
{
    if (xs == NULL || ys == NULL || areas == NULL || nx < 2 || ny < 2 ||
        nx > SF_OVERLAP_GRID_MAX_LINES || ny > SF_OVERLAP_GRID_MAX_LINES)
        return -1;
    for (int i = 0; i + 1 < nx; ++i)
        if (!(xs[i + 1] >= xs[i]))
            return -1;
    for (int j = 0; j + 1 < ny; ++j)
        if (!(ys[j + 1] >= ys[j]))
            return -1;
    if (!(radius > 0.0)) {
        memset(areas, 0, (size_t)(nx - 1) * (size_t)(ny - 1) * sizeof *areas);
        return 0;
    }
    xline xl[SF_OVERLAP_GRID_MAX_LINES];
    yline yl[SF_OVERLAP_GRID_MAX_LINES];
    double F[2][SF_OVERLAP_GRID_MAX_LINES];
    for (int i = 0; i < nx; ++i)
        xl[i] = make_xline(xs[i] - c.x, radius);
    for (int j = 0; j < ny; ++j) {
        yl[j] = make_yline(ys[j] - c.y, radius);
        double *row = F[j & 1];
        for (int i = 0; i < nx; ++i)
            row[i] = disk_quadrant(&xl[i], &yl[j], radius);
        if (j == 0)
            continue;
        const double *below = F[(j - 1) & 1];
        for (int i = 0; i + 1 < nx; ++i)
            areas[(size_t)(j - 1) * (size_t)(nx - 1) + (size_t)i] =
                fmax(0.0, row[i + 1] - row[i] - below[i + 1] + below[i]);
    }
    return 0;
}

/* Splits a convex polygon by the line coord = c (axis 0: x, 1: y) into the part below and
 * the part above, in one pass; either may come out empty. */
static void split(const sf_vec2 *in, int n, int axis, double c, sf_vec2 *lo, int *nlo, sf_vec2 *hi,
                  int *nhi)
{
    int a = 0, b = 0;
    for (int i = 0; i < n; ++i) {
        sf_vec2 p = in[i];
        sf_vec2 q = in[(i + 1) % n];
        double pu = axis == 0 ? p.x : p.y;
        double qu = axis == 0 ? q.x : q.y;
        if (pu <= c)
            lo[a++] = p;
        if (pu >= c)
            hi[b++] = p;
        if ((pu < c && qu > c) || (pu > c && qu < c)) {
            const sf_vec2 x = axis_crossing(p, q, pu, qu, axis, c);
            lo[a++] = x;
            hi[b++] = x;
        }
    }
    *nlo = a >= 3 ? a : 0;
    *nhi = b >= 3 ? b : 0;
}

int sf_overlap_polygon_grid(const sf_vec2 *v, int n, const double *xs, int nx, const double *ys,
                            int ny, double *areas)
{
    if (v == NULL || xs == NULL || ys == NULL || areas == NULL || n < 3 ||
        n > SF_MAX_POLYGON_VERTICES || nx < 2 || ny < 2 || nx > SF_OVERLAP_GRID_MAX_LINES ||
        ny > SF_OVERLAP_GRID_MAX_LINES)
        return -1;
    for (int i = 0; i + 1 < nx; ++i)
        if (!(xs[i + 1] >= xs[i]))
            return -1;
    for (int j = 0; j + 1 < ny; ++j)
        if (!(ys[j + 1] >= ys[j]))
            return -1;
    memset(areas, 0, (size_t)(nx - 1) * (size_t)(ny - 1) * sizeof *areas);
    /* A convex polygon cut by a line stays convex and gains at most one vertex per cut. */
    enum { CAP = SF_MAX_POLYGON_VERTICES + 2 * SF_OVERLAP_GRID_MAX_LINES + 4 };
    sf_vec2 rest[CAP], col[CAP], left[CAP], cell[CAP], up[CAP], tmp[CAP];
    int nrest, ncol, nleft, ncell, nup;
    split(v, n, 0, xs[0], left, &nleft, rest, &nrest); /* drop what lies left of the grid */
    for (int i = 0; i + 1 < nx && nrest > 0; ++i) {
        split(rest, nrest, 0, xs[i + 1], col, &ncol, tmp, &nrest);
        memcpy(rest, tmp, (size_t)nrest * sizeof *rest);
        if (ncol == 0)
            continue;
        split(col, ncol, 1, ys[0], left, &nleft, up, &nup); /* drop what lies below */
        for (int j = 0; j + 1 < ny && nup > 0; ++j) {
            split(up, nup, 1, ys[j + 1], cell, &ncell, tmp, &nup);
            memcpy(up, tmp, (size_t)nup * sizeof *up);
            if (ncell > 0)
                areas[(size_t)j * (size_t)(nx - 1) + (size_t)i] =
                    fabs(sf_polygon_signed_area(cell, ncell));
        }
    }
    return 0;
}
