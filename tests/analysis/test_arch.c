/* Arch detection on hand-made contact networks whose arch is known by construction. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "siloflow/arch.h"

#define assert_close(a, b, tol)                                                                    \
    do {                                                                                           \
        const double a_ = (a), b_ = (b), t_ = (tol);                                               \
        if (!(fabs(a_ - b_) <= t_)) {                                                              \
            print_error("%s = %.17g, %s = %.17g, differ by %.3g > %.3g\n", #a, a_, #b, b_,         \
                        fabs(a_ - b_), t_);                                                        \
            fail();                                                                                \
        }                                                                                          \
    } while (0)

enum { L = SF_ARCH_BASE_LEFT, R = SF_ARCH_BASE_RIGHT };

/* A hand-made network: up to 32 grains, ids 100 + index unless given otherwise. */
typedef struct net {
    int n, m;
    double x[32], y[32];
    int id[32];
    unsigned base[32];
    int bonds[128];
} net;

static int add(net *g, double x, double y, unsigned base)
{
    g->x[g->n] = x;
    g->y[g->n] = y;
    g->base[g->n] = base;
    g->id[g->n] = 100 + g->n;
    return g->n++;
}

static void bond(net *g, int a, int b)
{
    g->bonds[2 * g->m] = a;
    g->bonds[2 * g->m + 1] = b;
    g->m++;
}

static void chain(net *g, const int *nodes, int k)
{
    for (int i = 0; i + 1 < k; i++)
        bond(g, nodes[i], nodes[i + 1]);
}

static sf_arch_network view(const net *g)
{
    sf_arch_network v;
    memset(&v, 0, sizeof v);
    v.node_count = g->n;
    v.x = g->x;
    v.y = g->y;
    v.id = g->id;
    v.base = g->base;
    v.bond_count = g->m;
    v.bonds = g->bonds;
    v.outlet_x = 0.0;
    return v;
}

static sf_arch detect(const net *g)
{
    const sf_arch_network v = view(g);
    sf_arch a;
    char msg[256] = "";
    const int rc = sf_arch_detect(&v, &a, msg, sizeof msg);
    if (rc != SF_OK) {
        print_error("sf_arch_detect: %s\n", msg);
        fail();
    }
    return a;
}

static void assert_ids(const sf_arch *a, const int *ids, int k)
{
    assert_true(a->found);
    if (a->size != k) {
        print_error("arch of %d grains, expected %d:", a->size, k);
        for (int i = 0; i < a->size; i++)
            print_error(" %d", a->ids[i]);
        print_error("\n");
        fail();
    }
    for (int i = 0; i < k; i++)
        assert_int_equal(a->ids[i], ids[i]);
}

/* Five grains over the outlet, a heap of others above and beside that touch neither side of the
 * base by a shorter chain, and a longer detour on the left. */
static void test_clean_arch(void **state)
{
    (void)state;
    net g = {0};
    const int a0 = add(&g, -2.0, 0.5, L), a1 = add(&g, -1.1, 1.2, 0), a2 = add(&g, 0.0, 1.5, 0),
              a3 = add(&g, 1.1, 1.2, 0), a4 = add(&g, 2.0, 0.5, R);
    const int arch[] = {a0, a1, a2, a3, a4};
    chain(&g, arch, 5);
    /* grains resting on the arch */
    const int t0 = add(&g, -0.6, 2.4, 0), t1 = add(&g, 0.6, 2.4, 0), t2 = add(&g, 0.0, 3.3, 0);
    bond(&g, t0, a1);
    bond(&g, t0, a2);
    bond(&g, t1, a2);
    bond(&g, t1, a3);
    bond(&g, t0, t2);
    bond(&g, t1, t2);
    bond(&g, t0, t1);
    /* more base grains beside, joined to the arch's feet */
    const int b0 = add(&g, -3.0, 0.5, L), b1 = add(&g, 3.0, 0.5, R), b2 = add(&g, -4.0, 0.5, L);
    bond(&g, b0, a0);
    bond(&g, b1, a4);
    bond(&g, b2, b0);
    /* a longer detour: from the left foot up and over, down to the right part of the base */
    const int e[] = {a0, add(&g, -2.5, 2.5, 0), add(&g, -1.0, 4.0, 0), add(&g, 1.0, 4.5, 0),
                     add(&g, 2.5, 3.0, 0), b1};
    chain(&g, e, 6);
    sf_arch a = detect(&g);
    const int ids[] = {100, 101, 102, 103, 104};
    assert_ids(&a, ids, 5);
    assert_int_equal(a.path_length, 5);
    assert_int_equal(a.first, 0);
    assert_int_equal(a.nodes[2], a2);
    /* aspect ratio: half of (2 - (-2)) over (1.5 - 0.5) */
    assert_close(a.aspect_ratio, 2.0, 1e-15);
    assert_close(a.y_cm, (0.5 + 1.2 + 1.5 + 1.2 + 0.5) / 5.0, 1e-15);
    assert_close(a.x_min, -2.0, 0.0);
    assert_close(a.x_max, 2.0, 0.0);
    assert_close(a.y_min, 0.5, 0.0);
    assert_close(a.y_max, 1.5, 0.0);
    assert_close(a.height_sum, 4.9, 1e-15);
    sf_arch_free(&a);
    assert_false(a.found);
    assert_null(a.ids);
}

/* Masses weight the centre of mass. */
static void test_mass_weighted_ycm(void **state)
{
    (void)state;
    net g = {0};
    const int p[] = {add(&g, -1.0, 0.5, L), add(&g, 0.0, 1.0, 0), add(&g, 1.0, 0.5, R)};
    chain(&g, p, 3);
    sf_arch_network v = view(&g);
    const double mass[] = {1.0, 3.0, 1.0};
    v.mass = mass;
    sf_arch a;
    assert_int_equal(sf_arch_detect(&v, &a, NULL, 0), SF_OK);
    assert_close(a.y_cm, (0.5 + 3.0 + 0.5) / 5.0, 1e-15);
    assert_close(a.aspect_ratio, 1.0 / 0.5, 1e-15);
    sf_arch_free(&a);
}

/* Two chains of four grains: the lower one wins; a chain of three beats both however high. */
static void test_ties_broken_by_height(void **state)
{
    (void)state;
    for (int with_short = 0; with_short < 2; with_short++) {
        for (int order = 0; order < 2; order++) {
            net g = {0};
            const int l = add(&g, -1.5, 0.5, L), r = add(&g, 1.5, 0.5, R);
            int hi[2] = {-1, -1}, lo[2] = {-1, -1};
            /* the higher chain is added first in one order, second in the other */
            for (int pass = 0; pass < 2; pass++) {
                if ((pass == 0) == (order == 0)) {
                    hi[0] = add(&g, -0.5, 2.0, 0);
                    hi[1] = add(&g, 0.5, 2.0, 0);
                } else {
                    lo[0] = add(&g, -0.5, 1.1, 0);
                    lo[1] = add(&g, 0.5, 1.0, 0);
                }
            }
            const int ch[] = {l, hi[0], hi[1], r}, cl[] = {l, lo[0], lo[1], r};
            chain(&g, order ? cl : ch, 4);
            chain(&g, order ? ch : cl, 4);
            int top = -1;
            if (with_short) {
                top = add(&g, 0.0, 5.0, 0);
                bond(&g, l, top);
                bond(&g, top, r);
            }
            sf_arch a = detect(&g);
            if (with_short) {
                const int ids[] = {g.id[l], g.id[top], g.id[r]};
                assert_ids(&a, ids, 3);
                assert_close(a.height_sum, 6.0, 1e-15);
            } else {
                const int ids[] = {g.id[l], g.id[lo[0]], g.id[lo[1]], g.id[r]};
                assert_ids(&a, ids, 4);
                assert_close(a.height_sum, 0.5 + 1.1 + 1.0 + 0.5, 1e-15);
            }
            sf_arch_free(&a);
        }
    }
}

/* Mixed chains: the lowest sum, not the lowest single grain, decides; crossing links between the
 * two chains allow a chain made of parts of both, which is lower than either. */
static void test_lowest_sum_over_crossing_chains(void **state)
{
    (void)state;
    net g = {0};
    const int l = add(&g, -2.0, 0.5, L), r = add(&g, 2.0, 0.5, R);
    const int a1 = add(&g, -1.0, 1.0, 0), a2 = add(&g, 0.0, 3.0, 0), a3 = add(&g, 1.0, 3.0, 0);
    const int b1 = add(&g, -1.0, 2.0, 0), b2 = add(&g, 0.0, 1.0, 0), b3 = add(&g, 1.0, 1.0, 0);
    const int ca[] = {l, a1, a2, a3, r}, cb[] = {l, b1, b2, b3, r};
    chain(&g, ca, 5);
    chain(&g, cb, 5);
    bond(&g, a1, b2); /* l a1 b2 b3 r: 0.5 + 1 + 1 + 1 + 0.5 */
    sf_arch a = detect(&g);
    const int ids[] = {g.id[l], g.id[a1], g.id[b2], g.id[b3], g.id[r]};
    assert_ids(&a, ids, 5);
    assert_close(a.height_sum, 4.0, 1e-15);
    sf_arch_free(&a);
}

/* Exactly equal sums (mirror-image chains): the smaller ids win, compared from the right end,
 * whatever order the nodes and bonds come in. */
static void test_exact_tie_by_ids(void **state)
{
    (void)state;
    for (int order = 0; order < 2; order++) {
        net g = {0};
        const int l = add(&g, -1.0, 0.5, L), r = add(&g, 1.0, 0.5, R);
        const int u = add(&g, 0.0, 1.25, 0), w = add(&g, 0.0, 1.25, 0);
        g.id[u] = order ? 7 : 9;
        g.id[w] = order ? 9 : 7;
        const int cu[] = {l, u, r}, cw[] = {l, w, r};
        chain(&g, order ? cw : cu, 3);
        chain(&g, order ? cu : cw, 3);
        sf_arch a = detect(&g);
        const int ids[] = {100, 7, 101};
        assert_ids(&a, ids, 3);
        sf_arch_free(&a);
    }
}

/* The shortest chain climbs a wall on each side and folds back: the trimming keeps only the part
 * that runs left to right from the grain above the outlet. */
static void test_trimmed_path(void **state)
{
    (void)state;
    net g = {0};
    const int p[] = {add(&g, -2.0, 0.5, L), add(&g, -2.8, 1.2, 0), add(&g, -2.0, 2.0, 0),
                     add(&g, -1.0, 2.5, 0), add(&g, 0.1, 2.8, 0),  add(&g, 1.0, 2.5, 0),
                     add(&g, 2.0, 2.0, 0),  add(&g, 2.8, 1.2, 0),  add(&g, 2.0, 0.5, R)};
    chain(&g, p, 9);
    sf_arch a = detect(&g);
    assert_int_equal(a.path_length, 9);
    const int ids[] = {101, 102, 103, 104, 105, 106, 107};
    assert_ids(&a, ids, 7);
    assert_int_equal(a.first, 1);
    assert_close(a.aspect_ratio, 0.5 * 5.6 / (2.8 - 1.2), 1e-15);
    sf_arch_free(&a);

    /* Folds inside the chain: the grain nearest the outlet centre is right of centre, and the
     * chain turns back on both sides of it, so only four grains remain. */
    net h = {0};
    const int q[] = {add(&h, -2.0, 0.5, L), add(&h, -1.0, 1.0, 0), add(&h, -1.5, 1.8, 0),
                     add(&h, -0.5, 2.2, 0), add(&h, 0.3, 2.4, 0),  add(&h, 1.2, 2.0, 0),
                     add(&h, 0.6, 1.4, 0),  add(&h, 1.6, 0.9, 0),  add(&h, 2.2, 0.5, R)};
    chain(&h, q, 9);
    a = detect(&h);
    const int ids2[] = {102, 103, 104, 105};
    assert_ids(&a, ids2, 4);
    sf_arch_free(&a);
}

/* Grains at exactly the same x continue the walk (no one lies to the left of the other). */
static void test_trim_keeps_equal_x(void **state)
{
    (void)state;
    net g = {0};
    const int p[] = {add(&g, -1.0, 0.5, L), add(&g, -1.0, 1.4, 0), add(&g, 0.0, 1.8, 0),
                     add(&g, 1.0, 1.4, 0), add(&g, 1.0, 0.5, R)};
    chain(&g, p, 5);
    sf_arch a = detect(&g);
    const int ids[] = {100, 101, 102, 103, 104};
    assert_ids(&a, ids, 5);
    sf_arch_free(&a);
}

/* No arch: no base grains; base grains on one side only; two sides not joined; no nodes. */
static void test_no_arch(void **state)
{
    (void)state;
    for (int kind = 0; kind < 4; kind++) {
        net g = {0};
        if (kind < 3) {
            const int l = add(&g, -2.0, 0.5, kind == 0 ? 0 : L);
            const int m = add(&g, 0.0, 1.0, 0);
            const int r = add(&g, 2.0, 0.5, kind == 2 ? R : 0);
            const int top = add(&g, 0.0, 2.0, 0);
            bond(&g, l, m);
            bond(&g, top, m);
            if (kind != 2)
                bond(&g, m, r); /* joined, but a side of the base is missing */
        }
        sf_arch a = detect(&g);
        assert_false(a.found);
        assert_int_equal(a.size, 0);
        assert_int_equal(a.path_length, 0);
        assert_null(a.ids);
        assert_true(isnan(a.aspect_ratio));
        assert_true(isnan(a.y_cm));
        sf_arch_free(&a);
    }
}

/* One grain on both sides of the base is an arch of one; a flat arch has no aspect ratio. */
static void test_degenerate_arches(void **state)
{
    (void)state;
    net g = {0};
    add(&g, 0.0, 0.5, L | R);
    sf_arch a = detect(&g);
    const int one[] = {100};
    assert_ids(&a, one, 1);
    assert_true(isnan(a.aspect_ratio));
    assert_close(a.y_cm, 0.5, 0.0);
    sf_arch_free(&a);

    net h = {0};
    const int p[] = {add(&h, -1.0, 0.5, L), add(&h, 0.0, 0.5, 0), add(&h, 1.0, 0.5, R)};
    chain(&h, p, 3);
    a = detect(&h);
    assert_int_equal(a.size, 3);
    assert_true(isnan(a.aspect_ratio));
    sf_arch_free(&a);
}

static void test_bad_input(void **state)
{
    (void)state;
    net g = {0};
    const int p[] = {add(&g, -1.0, 0.5, L), add(&g, 0.0, 1.0, 0), add(&g, 1.0, 0.5, R)};
    chain(&g, p, 3);
    sf_arch a;
    char msg[256];
    sf_arch_network v = view(&g);

    assert_int_equal(sf_arch_detect(NULL, &a, msg, sizeof msg), SF_ERR_INVALID);
    assert_int_equal(sf_arch_detect(&v, NULL, msg, sizeof msg), SF_ERR_INVALID);

    g.bonds[3] = 3;
    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "bond 1 joins nodes 1 and 3; allowed 0 to 2"));
    assert_false(a.found);
    g.bonds[3] = 1;
    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "itself"));
    g.bonds[3] = 2;

    g.y[1] = NAN;
    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_ERR_NONFINITE);
    assert_non_null(strstr(msg, "node 1"));
    g.y[1] = 1.0;

    g.base[2] = 4;
    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_ERR_INVALID);
    g.base[2] = R;

    const double mass[] = {1.0, 0.0, 1.0};
    v.mass = mass;
    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "mass"));
    v.mass = NULL;

    v.bond_count = -1;
    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_ERR_INVALID);
    v.bond_count = g.m;
    v.outlet_x = INFINITY;
    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_ERR_NONFINITE);
    v.outlet_x = 0.0;

    assert_int_equal(sf_arch_detect(&v, &a, msg, sizeof msg), SF_OK);
    assert_int_equal(a.size, 3);
    sf_arch_free(&a);
}

/* A larger random-looking network: the answer does not depend on the order of nodes or bonds,
 * and the chain found is a chain of bonds whose length no other left-to-right chain beats
 * (checked by an exhaustive search over all chains, by increasing length). */
static uint64_t next_u64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static bool bonded(const net *g, int a, int b)
{
    for (int k = 0; k < g->m; k++)
        if ((g->bonds[2 * k] == a && g->bonds[2 * k + 1] == b) ||
            (g->bonds[2 * k] == b && g->bonds[2 * k + 1] == a))
            return true;
    return false;
}

/* Best (fewest grains, then lowest sum) over all simple chains, by exhaustive search. */
static void search(const net *g, int *path, int len, bool *used, double s, int *best_len,
                   double *best_sum)
{
    const int u = path[len - 1];
    if (g->base[u] & R) {
        if (len < *best_len || (len == *best_len && s < *best_sum)) {
            *best_len = len;
            *best_sum = s;
        }
        return;
    }
    if (len >= *best_len)
        return;
    for (int v = 0; v < g->n; v++) {
        if (used[v] || !bonded(g, u, v))
            continue;
        used[v] = true;
        path[len] = v;
        search(g, path, len + 1, used, s + g->y[v], best_len, best_sum);
        used[v] = false;
    }
}

static void test_random_networks_against_brute_force(void **state)
{
    (void)state;
    uint64_t seed = 12345;
    int found = 0, trimmed = 0;
    for (int trial = 0; trial < 200; trial++) {
        net g = {0};
        const int n = 8 + (int)(next_u64(&seed) % 10);
        for (int i = 0; i < n; i++) {
            const double x = -3.0 + 6.0 * (double)(next_u64(&seed) >> 11) * 0x1p-53;
            const double y = 0.5 + 3.0 * (double)(next_u64(&seed) >> 11) * 0x1p-53;
            unsigned b = 0;
            if (y < 1.2)
                b = x < -0.5 ? L : (x > 0.5 ? R : 0);
            add(&g, x, y, b);
        }
        for (int a = 0; a < n; a++)
            for (int b = a + 1; b < n; b++)
                if (hypot(g.x[a] - g.x[b], g.y[a] - g.y[b]) < 1.9 && g.m < 64)
                    bond(&g, a, b);
        /* is any right grain reachable from a left one? (flood fill) */
        bool seen[32] = {false}, reach = false;
        for (int s = 0; s < n; s++)
            seen[s] = g.base[s] & L;
        for (bool grew = true; grew;) {
            grew = false;
            for (int k = 0; k < g.m; k++) {
                const int u = g.bonds[2 * k], v = g.bonds[2 * k + 1];
                if (seen[u] != seen[v]) {
                    seen[u] = seen[v] = true;
                    grew = true;
                }
            }
        }
        for (int s = 0; s < n; s++)
            reach = reach || (seen[s] && (g.base[s] & R));
        /* iterative deepening: chains of at most L grains, L = 1, 2, ... until one is found */
        int best_len = n + 1;
        double best_sum = INFINITY;
        int path[32];
        bool used[32] = {false};
        for (int limit = 1; reach && limit <= n && best_len > n; limit++) {
            for (int s = 0; s < n; s++) {
                if (!(g.base[s] & L))
                    continue;
                int cap = limit + 1;
                double cap_sum = INFINITY;
                path[0] = s;
                used[s] = true;
                search(&g, path, 1, used, g.y[s], &cap, &cap_sum);
                used[s] = false;
                if (cap <= limit && (cap < best_len || (cap == best_len && cap_sum < best_sum))) {
                    best_len = cap;
                    best_sum = cap_sum;
                }
            }
        }
        sf_arch a = detect(&g);
        if (best_len > n) {
            assert_false(a.found);
            sf_arch_free(&a);
            continue;
        }
        assert_true(a.found);
        found++;
        trimmed += a.size < a.path_length;
        assert_int_equal(a.path_length, best_len);
        assert_close(a.height_sum, best_sum, 1e-12);
        assert_true(g.base[a.path[0]] & L);
        assert_true(g.base[a.path[a.path_length - 1]] & R);
        double s = 0.0;
        for (int k = 0; k < a.path_length; k++) {
            s += g.y[a.path[k]];
            if (k > 0)
                assert_true(bonded(&g, a.path[k - 1], a.path[k]));
        }
        assert_close(s, a.height_sum, 1e-12);
        /* the arch is a contiguous, left-to-right run of the chain */
        for (int k = 1; k < a.size; k++)
            assert_true(g.x[a.nodes[k]] >= g.x[a.nodes[k - 1]]);
        assert_true(a.first >= 0 && a.first + a.size <= a.path_length);
        /* the same answer with the bonds reversed and listed backwards */
        net h = g;
        for (int k = 0; k < g.m; k++) {
            h.bonds[2 * k] = g.bonds[2 * (g.m - 1 - k) + 1];
            h.bonds[2 * k + 1] = g.bonds[2 * (g.m - 1 - k)];
        }
        sf_arch b = detect(&h);
        assert_int_equal(b.size, a.size);
        for (int k = 0; k < a.size; k++)
            assert_int_equal(b.ids[k], a.ids[k]);
        sf_arch_free(&a);
        sf_arch_free(&b);
    }
    print_message("%d of 200 networks with an arch, %d of them trimmed\n", found, trimmed);
    /* the trials exercise what they are meant to */
    assert_true(found >= 50 && found <= 190);
    assert_true(trimmed >= 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_clean_arch),
        cmocka_unit_test(test_mass_weighted_ycm),
        cmocka_unit_test(test_ties_broken_by_height),
        cmocka_unit_test(test_lowest_sum_over_crossing_chains),
        cmocka_unit_test(test_exact_tie_by_ids),
        cmocka_unit_test(test_trimmed_path),
        cmocka_unit_test(test_trim_keeps_equal_x),
        cmocka_unit_test(test_no_arch),
        cmocka_unit_test(test_degenerate_arches),
        cmocka_unit_test(test_bad_input),
        cmocka_unit_test(test_random_networks_against_brute_force),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
