/*
 * Broad phase of the native engine: a uniform cell grid rebuilt every step.
 *
 * Every body is entered in each cell its bounding box touches (counting sort, so cells list their
 * bodies in index order). A pair whose boxes overlap is reported only by the cell that contains
 * the lower-left corner of the boxes' intersection, so each pair is seen exactly once and the
 * order of pairs depends only on positions and indices. Grains of one size touch at most four
 * cells; walls span many cells but are few. The cost is O(N) for grains of one size.
 */
#include <math.h>
#include <stdlib.h>

#include "native.h"

static int grow_int(int **p, int *cap, int need)
{
    if (need <= *cap)
        return SF_OK;
    int c = *cap ? *cap : 1024;
    while (c < need)
        c *= 2;
    int *q = realloc(*p, sizeof *q * (size_t)c);
    if (!q)
        return SF_ERR_NOMEM;
    *p = q;
    *cap = c;
    return SF_OK;
}

static inline int cell_of(double x, double lo, double inv_c, int n)
{
    /* Truncation is floor here because negative values are clamped first. */
    const double f = (x - lo) * inv_c;
    if (!(f > 0.0))
        return 0;
    if (f >= (double)(n - 1))
        return n - 1;
    return (int)f;
}

int nv_find_pairs(nv_world *w)
{
    const int n = w->n;
    const double *box = w->box;
    double lox = INFINITY, loy = INFINITY, hix = -INFINITY, hiy = -INFINITY, ext = 0.0;
    int ndyn = 0;
    for (int i = 0; i < n; ++i) {
        if (w->is_static[i])
            continue;
        const double *b = box + 4 * i;
        lox = fmin(lox, b[0]);
        loy = fmin(loy, b[1]);
        hix = fmax(hix, b[2]);
        hiy = fmax(hiy, b[3]);
        ext = fmax(ext, 2.0 * w->radius[i]);
        ndyn++;
    }
    if (ndyn == 0)
        return SF_OK;
    /* Cells of one grain's reach: its diameter, skin and speculative gap, not its speed. */
    double c = w->def.cell_size > 0.0
                   ? w->def.cell_size
                   : ext + 2.0 * w->def.polygon_radius + w->def.speculative_distance;
    /* A stray grain far from the rest must not make the grid huge: coarsen it instead. */
    const double limit = 4.0 * ndyn + 256.0;
    const double cells = (floor((hix - lox) / c) + 1.0) * (floor((hiy - loy) / c) + 1.0);
    if (cells > limit)
        c *= sqrt(cells / limit) * 1.01;
    const int nx = (int)floor((hix - lox) / c) + 1, ny = (int)floor((hiy - loy) / c) + 1;
    const int ncell = nx * ny;
    const double inv_c = 1.0 / c;
    nv_grid *g = &w->grid;
    if (grow_int(&g->cell_start, &g->cap_cells, ncell + 1) != SF_OK)
        return SF_ERR_NOMEM;
    if (grow_int(&g->fill, &g->cap_fill, ncell + 1) != SF_OK)
        return SF_ERR_NOMEM;
    int *start = g->cell_start, *fill = g->fill;
    for (int k = 0; k <= ncell; ++k)
        start[k] = 0;
    /* Count entries (start[k + 1] counts cell k), skipping static bodies away from all grains. */
    int total = 0;
    for (int i = 0; i < n; ++i) {
        const double *b = box + 4 * i;
        if (b[2] < lox || b[0] > hix || b[3] < loy || b[1] > hiy)
            continue;
        const int x0 = cell_of(b[0], lox, inv_c, nx), x1 = cell_of(b[2], lox, inv_c, nx);
        const int y0 = cell_of(b[1], loy, inv_c, ny), y1 = cell_of(b[3], loy, inv_c, ny);
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x)
                start[y * nx + x + 1]++;
        total += (x1 - x0 + 1) * (y1 - y0 + 1);
    }
    if (grow_int(&g->entries, &g->cap_entries, total) != SF_OK)
        return SF_ERR_NOMEM;
    for (int k = 0; k < ncell; ++k) {
        start[k + 1] += start[k];
        fill[k] = start[k];
    }
    int *e = g->entries;
    for (int i = 0; i < n; ++i) {
        const double *b = box + 4 * i;
        if (b[2] < lox || b[0] > hix || b[3] < loy || b[1] > hiy)
            continue;
        const int x0 = cell_of(b[0], lox, inv_c, nx), x1 = cell_of(b[2], lox, inv_c, nx);
        const int y0 = cell_of(b[1], loy, inv_c, ny), y1 = cell_of(b[3], loy, inv_c, ny);
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x)
                e[fill[y * nx + x]++] = i;
    }
    const uint8_t *st = w->is_static;
    for (int cy = 0; cy < ny; ++cy) {
        for (int cx = 0; cx < nx; ++cx) {
            const int k = cy * nx + cx, s0 = start[k], s1 = start[k + 1];
            for (int p = s0; p < s1; ++p) {
                const int i = e[p];
                const double *bi = box + 4 * i;
                for (int q = p + 1; q < s1; ++q) {
                    const int j = e[q];
                    if (st[i] && st[j])
                        continue;
                    const double *bj = box + 4 * j;
                    if (bi[0] > bj[2] || bj[0] > bi[2] || bi[1] > bj[3] || bj[1] > bi[3])
                        continue;
                    if (cell_of(fmax(bi[0], bj[0]), lox, inv_c, nx) != cx ||
                        cell_of(fmax(bi[1], bj[1]), loy, inv_c, ny) != cy)
                        continue;
                    const int rc = nv_collide_pair(w, i, j);
                    if (rc != SF_OK)
                        return rc;
                }
            }
        }
    }
    return SF_OK;
}
