/* The blocking arch of a contact network: shortest, lowest left-to-right chain, then trimmed. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/arch.h"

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

static void clear(sf_arch *a)
{
    memset(a, 0, sizeof *a);
    a->height_sum = a->x_min = a->x_max = a->y_min = a->y_max = NAN;
    a->aspect_ratio = a->y_cm = NAN;
}

void sf_arch_free(sf_arch *a)
{
    if (!a)
        return;
    free(a->path);
    free(a->nodes);
    free(a->ids);
    clear(a);
}

static int check(const sf_arch_network *net, char *msg, size_t len)
{
    if (!net)
        return fail(msg, len, SF_ERR_INVALID, "arch: no network given");
    if (net->node_count < 0 || net->bond_count < 0)
        return fail(msg, len, SF_ERR_INVALID,
                    "arch: %d nodes and %d bonds given; counts must be >= 0", net->node_count,
                    net->bond_count);
    if (net->node_count > 0 && (!net->x || !net->y))
        return fail(msg, len, SF_ERR_INVALID, "arch: %d nodes but no centres given",
                    net->node_count);
    if (net->bond_count > 0 && !net->bonds)
        return fail(msg, len, SF_ERR_INVALID, "arch: %d bonds but no bond array given",
                    net->bond_count);
    if (!isfinite(net->outlet_x))
        return fail(msg, len, SF_ERR_NONFINITE, "arch: outlet centre x = %g; must be finite",
                    net->outlet_x);
    for (int i = 0; i < net->node_count; i++) {
        if (!isfinite(net->x[i]) || !isfinite(net->y[i]))
            return fail(msg, len, SF_ERR_NONFINITE,
                        "arch: node %d has centre (%g, %g); must be finite", i, net->x[i],
                        net->y[i]);
        if (net->mass && !(net->mass[i] > 0.0 && isfinite(net->mass[i])))
            return fail(msg, len, SF_ERR_INVALID,
                        "arch: node %d has mass %g; must be finite and > 0", i, net->mass[i]);
        if (net->base && (net->base[i] & ~(unsigned)(SF_ARCH_BASE_LEFT | SF_ARCH_BASE_RIGHT)))
            return fail(msg, len, SF_ERR_INVALID,
                        "arch: node %d has base flags %#x; allowed SF_ARCH_BASE_LEFT (1) and "
                        "SF_ARCH_BASE_RIGHT (2)", i, net->base[i]);
    }
    for (int k = 0; k < net->bond_count; k++) {
        const int a = net->bonds[2 * k], b = net->bonds[2 * k + 1];
        if (a < 0 || b < 0 || a >= net->node_count || b >= net->node_count)
            return fail(msg, len, SF_ERR_INVALID,
                        "arch: bond %d joins nodes %d and %d; allowed 0 to %d", k, a, b,
                        net->node_count - 1);
        if (a == b)
            return fail(msg, len, SF_ERR_INVALID, "arch: bond %d joins node %d to itself", k, a);
    }
    return SF_OK;
}

static int node_id(const sf_arch_network *net, int i)
{
    return net->id ? net->id[i] : i;
}

/* Adjacency in compressed rows: the neighbours of i are adj[start[i] .. start[i + 1] - 1]. */
static int build_adjacency(const sf_arch_network *net, int **start_out, int **adj_out)
{
    const int n = net->node_count, m = net->bond_count;
    int *start = calloc((size_t)n + 1, sizeof *start);
    int *adj = malloc((size_t)(2 * m > 0 ? 2 * m : 1) * sizeof *adj);
    int *fill = calloc((size_t)n + 1, sizeof *fill);
    if (!start || !adj || !fill) {
        free(start);
        free(adj);
        free(fill);
        return SF_ERR_NOMEM;
    }
    for (int k = 0; k < 2 * m; k++)
        start[net->bonds[k] + 1]++;
    for (int i = 0; i < n; i++)
        start[i + 1] += start[i];
    for (int k = 0; k < m; k++) {
        const int a = net->bonds[2 * k], b = net->bonds[2 * k + 1];
        adj[start[a] + fill[a]++] = b;
        adj[start[b] + fill[b]++] = a;
    }
    free(fill);
    *start_out = start;
    *adj_out = adj;
    return SF_OK;
}

/* Does a chain to v through u (sum s_u + y_v) beat v's current best (sum s_v, through pred)? */
static bool better(const sf_arch_network *net, double s_new, int u, double s_old, int pred)
{
    if (s_new != s_old)
        return s_new < s_old;
    return node_id(net, u) < node_id(net, pred);
}

/* Trims path[0..len-1] from its grain closest to the outlet centre; returns first, sets *size. */
static int trim(const sf_arch_network *net, const int *path, int len, int *size)
{
    int k0 = 0;
    double best = INFINITY;
    for (int k = 0; k < len; k++) {
        const double dx = fabs(net->x[path[k]] - net->outlet_x);
        if (dx < best) {
            best = dx;
            k0 = k;
        }
    }
    int hi = k0;
    while (hi + 1 < len && net->x[path[hi + 1]] >= net->x[path[hi]])
        hi++;
    int lo = k0;
    while (lo - 1 >= 0 && net->x[path[lo - 1]] <= net->x[path[lo]])
        lo--;
    *size = hi - lo + 1;
    return lo;
}

int sf_arch_detect(const sf_arch_network *net, sf_arch *out, char *msg, size_t msg_len)
{
    if (!out)
        return fail(msg, msg_len, SF_ERR_INVALID, "arch: no output given");
    clear(out);
    int rc = check(net, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    const int n = net->node_count;
    if (n == 0 || !net->base)
        return SF_OK;

    int *start = NULL, *adj = NULL;
    if (build_adjacency(net, &start, &adj) != SF_OK)
        return fail(msg, msg_len, SF_ERR_NOMEM, "arch: out of memory for %d nodes", n);
    int *dist = malloc((size_t)n * sizeof *dist);   /* grains on the best chain to i, 0 unseen */
    int *pred = malloc((size_t)n * sizeof *pred);   /* previous grain on it, -1 at a left grain */
    double *sum = malloc((size_t)n * sizeof *sum);  /* sum of heights along it */
    int *queue = malloc((size_t)n * sizeof *queue);
    if (!dist || !pred || !sum || !queue) {
        rc = fail(msg, msg_len, SF_ERR_NOMEM, "arch: out of memory for %d nodes", n);
        goto done;
    }

    /* Breadth-first from every left grain at once, layer by layer: when a grain is taken from
     * the queue every chain to it of its length has been seen, so its best sum is final. */
    int head = 0, tail = 0;
    for (int i = 0; i < n; i++) {
        dist[i] = 0;
        pred[i] = -1;
        sum[i] = INFINITY;
        if (net->base[i] & SF_ARCH_BASE_LEFT) {
            dist[i] = 1;
            sum[i] = net->y[i];
            queue[tail++] = i;
        }
    }
    int end = -1;
    while (head < tail) {
        const int u = queue[head++];
        if (end >= 0 && dist[u] >= dist[end])
            break; /* every chain as short as the shortest found is complete */
        if (net->base[u] & SF_ARCH_BASE_RIGHT) {
            end = u;
            continue;
        }
        for (int k = start[u]; k < start[u + 1]; k++) {
            const int v = adj[k];
            const double s = sum[u] + net->y[v];
            if (dist[v] == 0) {
                dist[v] = dist[u] + 1;
                sum[v] = s;
                pred[v] = u;
                queue[tail++] = v;
            } else if (dist[v] == dist[u] + 1 && better(net, s, u, sum[v], pred[v])) {
                sum[v] = s;
                pred[v] = u;
            }
        }
    }
    if (end < 0)
        goto done;
    /* The best end among the right grains as short as the first one found. */
    for (int i = 0; i < n; i++)
        if ((net->base[i] & SF_ARCH_BASE_RIGHT) && dist[i] == dist[end] &&
            (sum[i] < sum[end] || (sum[i] == sum[end] && node_id(net, i) < node_id(net, end))))
            end = i;

    const int len = dist[end];
    out->path = malloc((size_t)len * sizeof *out->path);
    if (!out->path) {
        rc = fail(msg, msg_len, SF_ERR_NOMEM, "arch: out of memory for a chain of %d", len);
        goto done;
    }
    for (int k = len - 1, i = end; k >= 0; k--, i = pred[i])
        out->path[k] = i;
    out->path_length = len;
    out->height_sum = sum[end];
    int size;
    out->first = trim(net, out->path, len, &size);
    out->size = size;
    out->nodes = malloc((size_t)size * sizeof *out->nodes);
    out->ids = malloc((size_t)size * sizeof *out->ids);
    if (!out->nodes || !out->ids) {
        sf_arch_free(out);
        rc = fail(msg, msg_len, SF_ERR_NOMEM, "arch: out of memory for an arch of %d", size);
        goto done;
    }
    double xmin = INFINITY, xmax = -INFINITY, ymin = INFINITY, ymax = -INFINITY, my = 0.0,
           m = 0.0;
    for (int k = 0; k < size; k++) {
        const int i = out->path[out->first + k];
        const double w = net->mass ? net->mass[i] : 1.0;
        out->nodes[k] = i;
        out->ids[k] = node_id(net, i);
        xmin = fmin(xmin, net->x[i]);
        xmax = fmax(xmax, net->x[i]);
        ymin = fmin(ymin, net->y[i]);
        ymax = fmax(ymax, net->y[i]);
        my += w * net->y[i];
        m += w;
    }
    out->found = true;
    out->x_min = xmin;
    out->x_max = xmax;
    out->y_min = ymin;
    out->y_max = ymax;
    out->aspect_ratio = ymax > ymin ? 0.5 * (xmax - xmin) / (ymax - ymin) : NAN;
    out->y_cm = my / m;

done:
    free(start);
    free(adj);
    free(dist);
    free(pred);
    free(sum);
    free(queue);
    return rc;
}
