/* Small scenes shared by the engine tests (header-only, static functions). */
#ifndef SILOFLOW_TEST_SCENES_H
#define SILOFLOW_TEST_SCENES_H

#include <math.h>

#include "siloflow/engine.h"

static inline sf_world *scene_world(sf_engine_kind kind, sf_vec2 gravity)
{
    sf_world_def def = sf_default_world_def();
    def.gravity = gravity;
    sf_world *w = NULL;
    if (sf_world_create(kind, &def, &w, NULL, 0) != SF_OK)
        return NULL;
    return w;
}

static inline sf_body_id scene_box(sf_world *w, double x, double y, double hx, double hy,
                                   double angle, double friction, double restitution)
{
    sf_body_def d = sf_default_body_def();
    d.type = SF_SHAPE_BOX;
    d.is_static = true;
    d.position = (sf_vec2){x, y};
    d.half_extents = (sf_vec2){hx, hy};
    d.angle = angle;
    d.friction = friction;
    d.restitution = restitution;
    sf_body_id id = -1;
    sf_world_add_body(w, &d, &id);
    return id;
}

/* Vertices of a regular n-gon of circumradius r with one face flat at the bottom. */
static inline void scene_ngon(int n, double r, sf_vec2 *v)
{
    for (int k = 0; k < n; ++k) {
        const double a = -M_PI / 2 + M_PI / n + 2 * M_PI * k / n;
        v[k] = (sf_vec2){r * cos(a), r * sin(a)};
    }
}

/* A box of width `width` (inner), floor top at y = 0, walls 40 high. */
static inline void scene_container(sf_world *w, double width)
{
    scene_box(w, 0, -0.5, 0.5 * width + 1, 0.5, 0, 0.5, 0.01);
    scene_box(w, -0.5 * width - 0.5, 20, 0.5, 20.5, 0, 0.5, 0.01);
    scene_box(w, 0.5 * width + 0.5, 20, 0.5, 20.5, 0, 0.5, 0.01);
}

/*
 * A small pile: `count` grains of the silo scene's material (disks of diameter 1, and triangles
 * of the same area every third grain when `mixed`) on a jittered lattice in a box 8 wide.
 */
static inline int scene_pile(sf_world *w, int count, int mixed)
{
    scene_container(w, 8.0);
    const double tri_r = sqrt(2 * M_PI * 0.25 / (3 * sin(2 * M_PI / 3)));
    sf_vec2 tri[3];
    scene_ngon(3, tri_r, tri);
    unsigned s = 12345u;
    for (int i = 0; i < count; ++i) {
        s = s * 1103515245u + 12345u;
        const double jx = ((s >> 8) & 1023) / 1023.0 - 0.5;
        s = s * 1103515245u + 12345u;
        const double ja = ((s >> 8) & 1023) / 1023.0 * 2 * M_PI;
        sf_body_def d = sf_default_body_def();
        d.density = 0.01;
        d.friction = 0.5;
        d.restitution = 0.01;
        d.position = (sf_vec2){-3.0 + 1.7 * (i % 4) + 0.2 * jx, 1.0 + 1.7 * (i / 4)};
        d.angle = ja;
        if (mixed && i % 3 == 2) {
            d.type = SF_SHAPE_POLYGON;
            d.vertex_count = 3;
            d.vertices = tri;
        }
        d.user_data = (uint64_t)i;
        if (sf_world_add_body(w, &d, NULL) != SF_OK)
            return -1;
    }
    return 0;
}

/* Deepest penetration among the reported contacts (0 if none overlaps), m. */
static inline double scene_max_overlap(const sf_world *w)
{
    double worst = 0.0;
    for (int c = 0; c < sf_world_contact_count(w); ++c) {
        sf_contact_view v;
        sf_world_get_contact(w, c, &v);
        for (int k = 0; k < v.point_count; ++k)
            worst = fmax(worst, -v.separation[k]);
    }
    return worst;
}

static inline double scene_kinetic(const sf_world *w)
{
    double e = 0.0;
    for (int i = 0; i < sf_world_body_count(w); ++i) {
        sf_body_view b;
        sf_world_get_body(w, i, &b);
        if (b.is_static)
            continue;
        e += 0.5 * b.mass * (b.velocity.x * b.velocity.x + b.velocity.y * b.velocity.y) +
             0.5 * b.inertia * b.angular_velocity * b.angular_velocity;
    }
    return e;
}

#endif
