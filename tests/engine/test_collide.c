/* Manifolds of the native narrow phase for hand-made configurations. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "engine/native/collide.h"
#include "near.h"

typedef struct poly {
    sf_vec2 v[SF_MAX_POLYGON_VERTICES], n[SF_MAX_POLYGON_VERTICES];
    nv_shape s;
} poly;

static nv_shape disk(double x, double y, double r)
{
    return (nv_shape){NV_CIRCLE, {x, y}, r, 0, NULL, NULL};
}

/* A polygon from local vertices, placed at (x, y) with angle a and rounding skin. */
static void place(poly *p, const sf_vec2 *local, int count, double x, double y, double a,
                  double skin)
{
    const double c = cos(a), s = sin(a);
    for (int k = 0; k < count; ++k)
        p->v[k] = (sf_vec2){x + c * local[k].x - s * local[k].y, y + s * local[k].x + c * local[k].y};
    nv_polygon_normals(p->v, count, p->n);
    p->s = (nv_shape){NV_POLY, {x, y}, skin, count, p->v, p->n};
}

static void box(poly *p, double hx, double hy, double x, double y, double a, double skin)
{
    const sf_vec2 l[4] = {{-hx, -hy}, {hx, -hy}, {hx, hy}, {-hx, hy}};
    place(p, l, 4, x, y, a, skin);
}

static void segment(poly *p, sf_vec2 p1, sf_vec2 p2)
{
    p->v[0] = p1;
    p->v[1] = p2;
    nv_polygon_normals(p->v, 2, p->n);
    p->s = (nv_shape){NV_POLY, {0.5 * (p1.x + p2.x), 0.5 * (p1.y + p2.y)}, 0.0, 2, p->v, p->n};
}

static void test_disk_disk(void **state)
{
    (void)state;
    nv_shape a = disk(0, 0, 0.5), b = disk(0.9, 0, 0.5);
    nv_manifold m;
    nv_collide(&a, &b, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.normal.x, 1.0, 1e-15);
    assert_near(m.normal.y, 0.0, 1e-15);
    assert_near(m.sep[0], -0.1, 1e-15);
    assert_near(m.point[0].x, 0.45, 1e-15);
    /* apart by 0.05: dropped with a reach of 0.02, kept (speculative) with 0.1 */
    b = disk(0.6, 0.8, 0.5); /* distance 1, touching */
    nv_collide(&a, &b, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.sep[0], 0.0, 1e-15);
    assert_near(m.normal.x, 0.6, 1e-15);
    assert_near(m.normal.y, 0.8, 1e-15);
    b = disk(1.05, 0, 0.5);
    nv_collide(&a, &b, 0.02, &m);
    assert_int_equal(m.count, 0);
    nv_collide(&a, &b, 0.1, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.sep[0], 0.05, 1e-15);
    assert_near(m.point[0].x, 0.525, 1e-15);
}

static void test_disk_polygon_edge(void **state)
{
    (void)state;
    poly sq;
    box(&sq, 0.5, 0.5, 0, 0, 0, 0.0);
    nv_shape d = disk(0.2, 0.9, 0.5);
    nv_manifold m;
    nv_collide(&sq.s, &d, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.normal.x, 0.0, 1e-15);
    assert_near(m.normal.y, 1.0, 1e-15);
    assert_near(m.sep[0], -0.1, 1e-15);
    assert_near(m.point[0].x, 0.2, 1e-15);
    assert_near(m.point[0].y, 0.45, 1e-15);
    /* the other order flips the normal, not the point */
    nv_collide(&d, &sq.s, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.normal.y, -1.0, 1e-15);
    assert_near(m.sep[0], -0.1, 1e-15);
    assert_near(m.point[0].y, 0.45, 1e-15);
    /* a rounding skin moves the polygon's surface out */
    box(&sq, 0.5, 0.5, 0, 0, 0, 0.01);
    nv_collide(&sq.s, &d, 0.0, &m);
    assert_near(m.sep[0], -0.11, 1e-15);
    assert_near(m.point[0].y, 0.455, 1e-15);
}

static void test_disk_polygon_vertex(void **state)
{
    (void)state;
    poly sq;
    box(&sq, 0.5, 0.5, 0, 0, 0, 0.0);
    nv_shape d = disk(0.8, 0.8, 0.5);
    nv_manifold m;
    nv_collide(&sq.s, &d, 0.0, &m);
    assert_int_equal(m.count, 1);
    const double dist = 0.3 * sqrt(2.0);
    assert_near(m.normal.x, M_SQRT1_2, 1e-15);
    assert_near(m.normal.y, M_SQRT1_2, 1e-15);
    assert_near(m.sep[0], dist - 0.5, 1e-15);
    /* midway between the corner (0.5, 0.5) and the disk's surface */
    const double mid = 0.5 * (0.0 + (dist - 0.5)) / sqrt(2.0);
    assert_near(m.point[0].x, 0.5 + mid, 1e-15);
    /* a disk whose centre is inside the polygon is pushed out through the nearest face */
    d = disk(0.4, 0.1, 0.2);
    nv_collide(&sq.s, &d, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.normal.x, 1.0, 1e-15);
    assert_near(m.sep[0], -0.1 - 0.2, 1e-15);
}

static void test_polygon_face_face(void **state)
{
    (void)state;
    poly a, b;
    box(&a, 0.5, 0.5, 0, 0, 0, 0.0);
    box(&b, 0.5, 0.5, 0.3, 0.95, 0, 0.0);
    nv_manifold m;
    nv_collide(&a.s, &b.s, 0.0, &m);
    assert_int_equal(m.count, 2);
    assert_near(m.normal.x, 0.0, 1e-15);
    assert_near(m.normal.y, 1.0, 1e-15);
    double xs[2];
    for (int k = 0; k < 2; ++k) {
        assert_near(m.sep[k], -0.05, 1e-15);
        assert_near(m.point[k].y, 0.475, 1e-15);
        xs[k] = m.point[k].x;
    }
    /* the overlap of the two faces along x is [-0.2, 0.5] */
    assert_near(fmin(xs[0], xs[1]), -0.2, 1e-15);
    assert_near(fmax(xs[0], xs[1]), 0.5, 1e-15);
    assert_true(m.id[0] != m.id[1]);
    /* b under a: the normal still points from a to b */
    box(&b, 0.5, 0.5, -0.3, -0.95, 0, 0.0);
    nv_collide(&a.s, &b.s, 0.0, &m);
    assert_int_equal(m.count, 2);
    assert_near(m.normal.y, -1.0, 1e-15);
    assert_near(m.sep[0], -0.05, 1e-15);
}

static void test_polygon_vertex_face(void **state)
{
    (void)state;
    poly a, b;
    box(&a, 0.5, 0.5, 0, 0, 0, 0.0);
    /* b turned by 45 degrees with its lowest corner 0.02 below a's top face */
    box(&b, 0.5, 0.5, 0.1, 0.5 + M_SQRT1_2 - 0.02, M_PI / 4, 0.0);
    nv_manifold m;
    nv_collide(&a.s, &b.s, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.normal.x, 0.0, 1e-12);
    assert_near(m.normal.y, 1.0, 1e-12);
    assert_near(m.sep[0], -0.02, 1e-12);
    assert_near(m.point[0].x, 0.1, 1e-12);
    assert_near(m.point[0].y, 0.49, 1e-12);
    /* with a speculative reach, a corner 0.01 above the face gives a point, without it none */
    box(&b, 0.5, 0.5, 0.1, 0.5 + M_SQRT1_2 + 0.01, M_PI / 4, 0.0);
    nv_collide(&a.s, &b.s, 0.0, &m);
    assert_int_equal(m.count, 0);
    nv_collide(&a.s, &b.s, 0.02, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.sep[0], 0.01, 1e-12);
}

static void test_triangle_on_rotated_static_box(void **state)
{
    (void)state;
    const double t = M_PI / 6; /* the box's top face has normal (-sin t, cos t) */
    poly ground, tri;
    box(&ground, 3.0, 0.5, 0, 0, t, 0.0);
    const double s = 1.0, h = s * sqrt(3.0) / 2.0;
    const sf_vec2 l[3] = {{-s / 2, -h / 3}, {s / 2, -h / 3}, {0, 2 * h / 3}};
    /* the triangle sits on the face, rotated with it, its base 0.03 into it, skin 0.01 */
    const double up = 0.5 + h / 3 - 0.03;
    place(&tri, l, 3, -sin(t) * up, cos(t) * up, t, 0.01);
    nv_manifold m;
    nv_collide(&ground.s, &tri.s, 0.0, &m);
    assert_int_equal(m.count, 2);
    assert_near(m.normal.x, -sin(t), 1e-12);
    assert_near(m.normal.y, cos(t), 1e-12);
    assert_near(m.sep[0], -0.04, 1e-12);
    assert_near(m.sep[1], -0.04, 1e-12);
}

static void test_segment(void **state)
{
    (void)state;
    poly seg, sq;
    segment(&seg, (sf_vec2){-1, 0}, (sf_vec2){1, 0});
    nv_shape d = disk(0.3, 0.4, 0.5);
    nv_manifold m;
    nv_collide(&seg.s, &d, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.normal.y, 1.0, 1e-15);
    assert_near(m.sep[0], -0.1, 1e-15);
    /* from below the segment pushes down: it is two-sided */
    d = disk(0.3, -0.4, 0.5);
    nv_collide(&seg.s, &d, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.normal.y, -1.0, 1e-15);
    /* past the end the end point is the feature */
    d = disk(1.3, 0.3, 0.5);
    nv_collide(&seg.s, &d, 0.0, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.sep[0], 0.3 * sqrt(2.0) - 0.5, 1e-15);
    assert_near(m.normal.x, M_SQRT1_2, 1e-15);
    /* a square lying on it gives two points; its skin counts */
    box(&sq, 0.5, 0.5, 0.2, 0.49, 0, 0.01);
    nv_collide(&seg.s, &sq.s, 0.0, &m);
    assert_int_equal(m.count, 2);
    assert_near(m.normal.y, 1.0, 1e-15);
    assert_near(m.sep[0], -0.02, 1e-15);
    assert_near(m.sep[1], -0.02, 1e-15);
    /* a square hanging over the end: clipped at the end point */
    box(&sq, 0.5, 0.5, 1.2, 0.49, 0, 0.0);
    nv_collide(&seg.s, &sq.s, 0.0, &m);
    assert_int_equal(m.count, 2);
    assert_near(fmax(m.point[0].x, m.point[1].x), 1.0, 1e-15);
    assert_near(fmin(m.point[0].x, m.point[1].x), 0.7, 1e-15);
}

/* The same pair of features keeps its ids under small motion; ids are what warm starting uses. */
static void test_feature_ids_stable(void **state)
{
    (void)state;
    poly a, b;
    box(&a, 0.5, 0.5, 0, 0, 0, 0.01);
    box(&b, 0.5, 0.5, 0.3, 0.99, 0, 0.01);
    nv_manifold m0, m;
    nv_collide(&a.s, &b.s, 0.02, &m0);
    assert_int_equal(m0.count, 2);
    for (int k = 1; k <= 10; ++k) {
        box(&b, 0.5, 0.5, 0.3 + 0.002 * k, 0.99 - 0.001 * k, 0.003 * k, 0.01);
        nv_collide(&a.s, &b.s, 0.02, &m);
        assert_int_equal(m.count, 2);
        assert_int_equal(m.id[0], m0.id[0]);
        assert_int_equal(m.id[1], m0.id[1]);
    }
    /* a disk rolling along one face keeps its id; moving round the corner changes it */
    nv_shape d = disk(0.0, 0.99, 0.5);
    nv_collide(&a.s, &d, 0.02, &m0);
    d = disk(0.3, 0.99, 0.5);
    nv_collide(&a.s, &d, 0.02, &m);
    assert_int_equal(m.id[0], m0.id[0]);
    d = disk(0.8, 0.8, 0.5);
    nv_collide(&a.s, &d, 0.02, &m);
    assert_int_equal(m.count, 1);
    assert_true(m.id[0] != m0.id[0]);
}

/* Regular polygons of many sides: a 64-gon resting on a 64-gon face to face. */
static void test_many_sided(void **state)
{
    (void)state;
    const int n = 64;
    sf_vec2 l[64];
    const double R = 0.5;
    for (int k = 0; k < n; ++k) /* a flat face at the bottom and one at the top */
        l[k] = (sf_vec2){R * cos(-M_PI / 2 + M_PI / n + 2 * M_PI * k / n),
                         R * sin(-M_PI / 2 + M_PI / n + 2 * M_PI * k / n)};
    const double apothem = R * cos(M_PI / n);
    poly a, b;
    place(&a, l, n, 0, 0, 0, 0.0);
    place(&b, l, n, 0.01, 2 * apothem - 0.004, 0, 0.0);
    nv_manifold m;
    nv_collide(&a.s, &b.s, 0.0, &m);
    assert_int_equal(m.count, 2);
    assert_near(m.normal.y, 1.0, 1e-12);
    assert_near(m.sep[0], -0.004, 1e-12);
    assert_near(m.sep[1], -0.004, 1e-12);
}

/* A regular n-gon of circumradius r (n = 0: a disk of radius r) at pose q. */
static void ngon_at(poly *p, int sides, double r, const nv_pose *q, double skin)
{
    if (sides == 0) {
        p->s = disk(q->x, q->y, r);
        return;
    }
    sf_vec2 l[SF_MAX_POLYGON_VERTICES];
    for (int k = 0; k < sides; ++k)
        l[k] = (sf_vec2){r * cos(2 * M_PI * k / sides), r * sin(2 * M_PI * k / sides)};
    place(p, l, sides, q->x, q->y, q->angle, skin);
}

static nv_pose pose_of(double x, double y, double angle, int sides)
{
    if (sides == 0)
        return (nv_pose){x, y, 1.0, 0.0, 0.0};
    return (nv_pose){x, y, cos(angle), sin(angle), angle};
}

static double min_sep(const nv_manifold *m)
{
    double s = INFINITY;
    for (int k = 0; k < m->count; ++k)
        s = fmin(s, m->sep[k]);
    return s;
}

static unsigned lcg_state = 12345u;
static double uniform(void)
{
    lcg_state = lcg_state * 1664525u + 1013904223u;
    return (lcg_state >> 8) / 16777216.0;
}

/* A kept manifold, not moved, is the manifold it was (to single precision); only face manifolds
 * are kept. */
static void test_memo_unmoved(void **state)
{
    (void)state;
    /* a triangle standing on a corner on a square's top face, 0.003 into it */
    poly a, b;
    const nv_pose pa = pose_of(0.0, 0.0, 0.0, 4), pb = pose_of(0.2, 0.5 + 0.6 + 0.02 - 0.003, -M_PI / 2, 3);
    box(&a, 0.5, 0.5, 0.0, 0.0, 0.0, 0.01);
    ngon_at(&b, 3, 0.6, &pb, 0.01);
    nv_manifold m, r;
    nv_collide(&a.s, &b.s, 0.02, &m);
    assert_int_equal(m.count, 1);
    assert_near(m.sep[0], -0.003, 1e-12);
    assert_true(m.face);
    nv_memo memo;
    nv_memo_keep(&m, &pa, &pb, 0.02, &memo);
    double slip = -1.0;
    assert_int_equal(nv_memo_reuse(&memo, &pa, &pb, 1.2, 0.02, 0.005, 0.02, &r, &slip), 1);
    assert_true(slip < 1e-6);
    assert_int_equal(r.count, m.count);
    for (int k = 0; k < m.count; ++k) {
        assert_int_equal(r.id[k], m.id[k]);
        assert_near(r.sep[k], m.sep[k], 1e-6);
        assert_near(r.point[k].x, m.point[k].x, 1e-6);
        assert_near(r.point[k].y, m.point[k].y, 1e-6);
    }
    assert_near(r.normal.x, m.normal.x, 1e-6);
    assert_near(r.normal.y, m.normal.y, 1e-6);
    /* moved past the budget, or out of reach, it is refused */
    const nv_pose far = pose_of(0.2 + 0.01, pb.y, pb.angle, 3);
    assert_int_equal(nv_memo_reuse(&memo, &pa, &far, 1.2, 0.02, 0.005, 0.02, &r, &slip), 0);
    assert_true(slip > 0.005);
    const nv_pose up = pose_of(0.2, pb.y + 0.05, pb.angle, 3);
    assert_int_equal(nv_memo_reuse(&memo, &pa, &up, 1.2, 0.02, 0.005, 0.02, &r, NULL), 0);
    /* a disk on a square's face: kept as the point that faces the face, so a turn of the square
     * leaves the moved manifold exact */
    {
        const nv_pose ps = pose_of(0.0, 0.0, 0.0, 4), pd = pose_of(0.1, 0.5 + 0.5 + 0.01 - 0.004, 0.0, 0);
        poly sq0;
        box(&sq0, 0.5, 0.5, 0.0, 0.0, 0.0, 0.01);
        nv_shape dk = disk(pd.x, pd.y, 0.5);
        nv_collide(&sq0.s, &dk, 0.02, &m);
        assert_int_equal(m.count, 1);
        nv_memo_keep(&m, &ps, &pd, 0.02, &memo);
        assert_int_equal(memo.count, 1);
        const nv_pose turned = pose_of(0.0, 0.0, 0.002, 4);
        box(&sq0, 0.5, 0.5, 0.0, 0.0, 0.002, 0.01);
        nv_manifold e;
        nv_collide(&sq0.s, &dk, 0.02, &e);
        assert_int_equal(nv_memo_reuse(&memo, &turned, &pd, 1.0, 0.02, 0.005, 0.02, &r, NULL), 1);
        assert_near(r.sep[0], e.sep[0], 1e-6);
        assert_near(r.normal.x, e.normal.x, 1e-6);
    }
    /* a triangle on a corner of its edge, tilted so that the edge's far end is out of reach, then
     * turned about that corner until the far end dips into the face: the kept manifold lacks the
     * far end, so it is refused */
    {
        const double L = 0.6 * sqrt(3.0);
        const sf_vec2 tri[3] = {{0.0, 0.0}, {L, 0.0}, {0.5 * L, 0.5 * sqrt(3.0) * L}};
        const double a0 = asin(0.031 / L);
        const nv_pose ps = pose_of(0.0, 0.0, 0.0, 4);
        const nv_pose pt = pose_of(-0.3, 0.5 + 0.02 - 0.003, a0, 3);
        poly sq0, tr;
        box(&sq0, 0.5, 0.5, 0.0, 0.0, 0.0, 0.01);
        place(&tr, tri, 3, pt.x, pt.y, pt.angle, 0.01);
        nv_collide(&sq0.s, &tr.s, 0.02, &m);
        assert_int_equal(m.count, 1);
        assert_near(m.sep[0], -0.003, 1e-9);
        nv_memo_keep(&m, &ps, &pt, 0.02, &memo);
        assert_int_equal(memo.count, 1);
        const nv_pose dipped = pose_of(pt.x, pt.y, -0.01, 3);
        place(&tr, tri, 3, dipped.x, dipped.y, dipped.angle, 0.01);
        nv_manifold e;
        nv_collide(&sq0.s, &tr.s, 0.02, &e);
        assert_int_equal(e.count, 2);
        assert_true(min_sep(&e) < -0.008);
        assert_int_equal(nv_memo_reuse(&memo, &ps, &dipped, 1.2, 0.02, 0.005, 0.02, &r, NULL), 0);
        /* a small turn is kept, unless this step's reach has grown past what the left-out far
         * end's distance allows (a feature out of reach then may touch within the step) */
        const nv_pose tilted = pose_of(pt.x, pt.y, a0 - 0.002, 3);
        assert_int_equal(nv_memo_reuse(&memo, &ps, &tilted, 1.2, 0.02, 0.005, 0.02, &r, NULL), 1);
        assert_int_equal(nv_memo_reuse(&memo, &ps, &tilted, 1.2, 0.039, 0.005, 0.02, &r, NULL), 0);
    }
    /* disks against each other, and a disk on a corner, are not kept */
    nv_shape d1 = disk(0.0, 0.0, 0.5), d2 = disk(0.99, 0.0, 0.5);
    nv_collide(&d1, &d2, 0.02, &m);
    nv_memo_keep(&m, &pa, &pb, 0.02, &memo);
    assert_int_equal(memo.count, 0);
    poly sq;
    box(&sq, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0);
    nv_shape dc = disk(0.85, 0.85, 0.5);
    nv_collide(&sq.s, &dc, 0.02, &m);
    assert_int_equal(m.count, 1);
    nv_memo_keep(&m, &pa, &pb, 0.02, &memo);
    assert_int_equal(memo.count, 0);
    /* nor two squares corner to corner: which features are nearest changes as they slide */
    poly s1, s2;
    box(&s1, 0.5, 0.5, 0.0, 0.0, 0.0, 0.01);
    box(&s2, 0.5, 0.5, 1.01, 1.01, 0.0, 0.01);
    nv_collide(&s1.s, &s2.s, 0.02, &m);
    assert_int_equal(m.count, 1);
    nv_memo_keep(&m, &pa, &pb, 0.02, &memo);
    assert_int_equal(memo.count, 0);
}

/*
 * Kept manifolds against exact ones: random touching pairs of polygons (and polygons with disks),
 * moved by up to `amp` / 2 in position and `turn` / 2 in angle. Wherever the kept one is
 * accepted, its least separation, counted where the shapes touch (below 0), is never more
 * hopeful than the exact one's by more than the slip it reports (that would let grains into
 * each other unseen), and it is within the slip of the exact one on both sides but for a rare
 * switch of the exact one's axis in a deep overlap.
 */
static void test_memo_against_exact(void **state)
{
    (void)state;
    static const int sides[4] = {0, 3, 4, 6};
    long accepted = 0, outside = 0, tried = 0;
    const double amp = 0.006, budget = 0.005;
    for (int it = 0; it < 200000; ++it) {
        const int sa = sides[1 + it % 3], sb = sides[(it / 3) % 4];
        const double turn = (it / 12) % 2 ? 0.04 : 0.006; /* small turns, and some past the reach */
        const double ra = 0.6, rb = sb ? 0.6 : 0.5, skin = 0.01;
        const double aa = 2 * M_PI * uniform(), ab = 2 * M_PI * uniform();
        const double dir = 2 * M_PI * uniform(), dist = 0.5 + 0.8 * uniform();
        const nv_pose pa = pose_of(0.0, 0.0, aa, sa), pb = pose_of(dist * cos(dir), dist * sin(dir), ab, sb);
        poly a, b;
        ngon_at(&a, sa, ra, &pa, skin);
        ngon_at(&b, sb, rb, &pb, skin);
        nv_manifold m;
        nv_collide(&a.s, &b.s, 0.02, &m);
        if (m.count == 0 || !m.face || min_sep(&m) < -0.02)
            continue;
        nv_memo memo;
        nv_memo_keep(&m, &pa, &pb, 0.02, &memo);
        assert_int_equal(memo.count, m.count);
        const nv_pose qa = pose_of(amp * (uniform() - 0.5), amp * (uniform() - 0.5),
                                   aa + turn * (uniform() - 0.5), sa);
        const nv_pose qb = pose_of(pb.x + amp * (uniform() - 0.5), pb.y + amp * (uniform() - 0.5),
                                   ab + turn * (uniform() - 0.5), sb);
        ngon_at(&a, sa, ra, &qa, skin);
        ngon_at(&b, sb, rb, &qb, skin);
        nv_manifold exact, kept;
        nv_collide(&a.s, &b.s, 0.02, &exact);
        double slip;
        ++tried;
        if (!nv_memo_reuse(&memo, &qa, &qb, 2.0 * fmin(ra, rb), 0.02, budget, 0.02, &kept, &slip))
            continue;
        ++accepted;
        assert_true(slip <= budget);
        if (exact.count == 0)
            continue; /* apart beyond reach: the kept points are speculative ones */
        /* compared where the bodies touch: apart, a point only has to stay within reach */
        const double d = fmin(min_sep(&kept), 0.0) - fmin(min_sep(&exact), 0.0);
        if (d > slip + 1e-7)
            print_error("kept %.6f exact %.6f slip %.6f (shapes %d, %d)\n", min_sep(&kept),
                        min_sep(&exact), slip, sa, sb);
        assert_true(d <= slip + 1e-7);
        outside += fabs(d) > slip + 1e-7;
    }
    /* most small moves keep the manifold, and the bound is exceeded (on the safe side) rarely */
    print_message("%ld of %ld moved manifolds kept, %ld outside their slip\n", accepted, tried, outside);
    assert_true(accepted > tried / 4 && accepted < tried * 3 / 4);
    if (outside * 1000 > accepted)
        print_error("%ld of %ld kept manifolds outside their slip\n", outside, accepted);
    assert_true(outside * 1000 <= accepted);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_disk_disk),
        cmocka_unit_test(test_disk_polygon_edge),
        cmocka_unit_test(test_disk_polygon_vertex),
        cmocka_unit_test(test_polygon_face_face),
        cmocka_unit_test(test_polygon_vertex_face),
        cmocka_unit_test(test_triangle_on_rotated_static_box),
        cmocka_unit_test(test_segment),
        cmocka_unit_test(test_feature_ids_stable),
        cmocka_unit_test(test_many_sided),
        cmocka_unit_test(test_memo_unmoved),
        cmocka_unit_test(test_memo_against_exact),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
