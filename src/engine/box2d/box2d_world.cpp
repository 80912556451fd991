/*
 * The Box2D 2.4.1 reference back end (Debian libbox2d-dev), behind the C back-end contract of
 * backend.h. It exists so that everything above the engine can be run on the solver the
 * reference paper used, and so the native solver can be checked and timed against it.
 *
 * Mapping and the choices behind it:
 * - Dynamic disks are b2CircleShape, dynamic (and static) polygons b2PolygonShape, limited to
 *   b2_maxPolygonVertices (8) vertices: more is SF_ERR_UNSUPPORTED, never a silent hull.
 *   Static boxes are one b2PolygonShape::SetAsBox(hx, hy, centre, angle) on a static body at
 *   the origin, segments a two-sided b2EdgeShape on a static body at the origin.
 * - Density, friction and restitution go on each fixture; the world's restitution threshold
 *   goes on every fixture (b2FixtureDef::restitutionThreshold, new in 2.4.1). Box2D 2.4.1
 *   mixes friction as sqrt(fa fb) and restitution as max(ea, eb), the sf_mix_* rules.
 * - Sleeping is switched off (SetAllowSleeping(false)): the native engine has no sleeping, and
 *   a settled pile that fell asleep would make Box2D's cost per step incomparable.
 * - Continuous collision stays at Box2D's default: continuous physics on, no bullets, so time
 *   of impact is solved for grains against static bodies only (no tunnelling through walls),
 *   never between grains.
 * - Box2D keeps float state. Everything is reported as double; positions are the centre of
 *   mass (b2Body::GetWorldCenter), velocities those of the centre of mass.
 * - Box2D computes mass and inertia from the fixture density in float; add_body checks them
 *   against the exact double values validated by shape.c, and the body views report what
 *   Box2D actually simulates.
 * - Box2D rounds polygons and edges with a skin of b2_polygonRadius (0.01 m) and its solver
 *   keeps those rounded surfaces b2_linearSlop (0.005 m) into each other. Contacts are reported
 *   as Box2D sees them (b2WorldManifold): points midway between the rounded surfaces and
 *   separations between them, the surfaces its solver acts on, as the native engine reports
 *   separations between its own (skin-rounded) surfaces. The shapes as defined are apart by the
 *   reported separation plus the skins (0.01 m per polygon or wall, 0 per disk).
 * - Box2D also limits a body's travel per step to b2_maxTranslation (2 m) and its rotation to
 *   pi/2 per step.
 */
#include <box2d/box2d.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <new>
#include <vector>

#include "../backend.h"

namespace {

/* One body as the caller defined it, plus its Box2D counterpart. */
struct Entry {
    sf_body_id id;
    b2Body *body;
    sf_shape_type type;
    bool is_static;
    int vertex_count;
    sf_vec2 vertices[b2_maxPolygonVertices]; /* local, about the centroid */
    sf_vec2 half_extents;
    sf_vec2 p1, p2;
    sf_vec2 position; /* static bodies report their definition exactly */
    double angle;
    double area;
    double radius; /* disk radius or circumradius about the centroid */
    double friction, restitution;
    uint64_t user_data;
};

struct Box2dWorld {
    b2World world;
    int velocity_iterations;
    int position_iterations;
    float restitution_threshold;
    std::vector<Entry> entries; /* ascending id: dense index order is id order */
    std::vector<sf_contact_view> contacts; /* touching contacts of the last step */

    explicit Box2dWorld(const sf_world_def *d)
        : world(b2Vec2(static_cast<float>(d->gravity.x), static_cast<float>(d->gravity.y))),
          velocity_iterations(d->velocity_iterations),
          position_iterations(d->position_iterations),
          restitution_threshold(static_cast<float>(d->restitution_threshold))
    {
        world.SetAllowSleeping(false);
    }
};

void put_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    std::vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

/* Index of the entry with this id, or -1. Entries are sorted by id. */
long find_index(const Box2dWorld *w, sf_body_id id)
{
    const auto it = std::lower_bound(w->entries.begin(), w->entries.end(), id,
                                     [](const Entry &e, sf_body_id v) { return e.id < v; });
    if (it == w->entries.end() || it->id != id)
        return -1;
    return static_cast<long>(it - w->entries.begin());
}

sf_body_id id_of(const b2Fixture *f)
{
    /* 2.4.1 offers GetUserData on non-const bodies only; nothing is modified here. */
    return static_cast<sf_body_id>(const_cast<b2Body *>(f->GetBody())->GetUserData().pointer);
}

bool finite_body(const b2Body *b)
{
    const b2Vec2 &c = b->GetWorldCenter();
    const b2Vec2 &v = b->GetLinearVelocity();
    return std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(b->GetAngle()) &&
           std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(b->GetAngularVelocity());
}

/* Box2D welds polygon vertices closer than half a linear slop and builds a convex hull; refuse
 * what it would change instead of simulating a different shape. */
int check_polygon_for_box2d(const sf_valid_body *vb, char *msg, size_t len)
{
    const int n = vb->def.vertex_count;
    if (n > b2_maxPolygonVertices) {
        put_msg(msg, len,
                "box2d engine: polygon has %d vertices; Box2D 2.4.1 allows at most %d "
                "(b2_maxPolygonVertices); use the native engine",
                n, b2_maxPolygonVertices);
        return SF_ERR_UNSUPPORTED;
    }
    const double weld = 0.5 * static_cast<double>(b2_linearSlop);
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j) {
            const double dx = vb->vertices[i].x - vb->vertices[j].x;
            const double dy = vb->vertices[i].y - vb->vertices[j].y;
            if (std::hypot(dx, dy) < 2.0 * weld) {
                put_msg(msg, len,
                        "box2d engine: polygon vertices %d and %d are %g m apart; Box2D 2.4.1 "
                        "needs at least %g m (it welds closer ones)",
                        i, j, std::hypot(dx, dy), 2.0 * weld);
                return SF_ERR_UNSUPPORTED;
            }
        }
    return SF_OK;
}

/* Relative agreement of Box2D's float mass properties with the exact ones: float rounding
 * alone gives a few 1e-7; anything beyond this bound means the shapes differ. */
constexpr double mass_tolerance = 1e-5;

int create(const sf_world_def *def, void **impl, char *msg, size_t msg_len)
{
    *impl = nullptr;
    Box2dWorld *w = new (std::nothrow) Box2dWorld(def);
    if (!w) {
        put_msg(msg, msg_len, "box2d engine: out of memory");
        return SF_ERR_NOMEM;
    }
    *impl = w;
    return SF_OK;
}

void destroy(void *impl) { delete static_cast<Box2dWorld *>(impl); }

int add_body(void *impl, const sf_valid_body *vb, sf_body_id id, char *msg, size_t msg_len)
{
    Box2dWorld *w = static_cast<Box2dWorld *>(impl);
    const sf_body_def &d = vb->def;
    if (d.type == SF_SHAPE_POLYGON) {
        const int rc = check_polygon_for_box2d(vb, msg, msg_len);
        if (rc != SF_OK)
            return rc;
    }
    if (!w->entries.empty() && w->entries.back().id >= id) {
        put_msg(msg, msg_len, "box2d engine: body id %d is not above the last one (%d)", (int)id,
                (int)w->entries.back().id);
        return SF_ERR_INVALID;
    }
    try {
        w->entries.reserve(w->entries.size() + 1);
    } catch (const std::bad_alloc &) {
        put_msg(msg, msg_len, "box2d engine: out of memory");
        return SF_ERR_NOMEM;
    }

    Entry e{};
    e.id = id;
    e.type = d.type;
    e.is_static = d.is_static;
    e.position = d.position;
    e.angle = d.angle;
    e.area = vb->mass.area;
    e.radius = d.type == SF_SHAPE_DISK ? d.radius : vb->bounding_radius;
    e.friction = d.friction;
    e.restitution = d.restitution;
    e.user_data = d.user_data;
    e.half_extents = d.half_extents;
    e.p1 = d.p1;
    e.p2 = d.p2;

    b2BodyDef bd;
    bd.type = d.is_static ? b2_staticBody : b2_dynamicBody;
    bd.userData.pointer = static_cast<uintptr_t>(id);
    bd.allowSleep = false;

    b2FixtureDef fd;
    fd.density = d.is_static ? 0.0f : static_cast<float>(d.density);
    fd.friction = static_cast<float>(d.friction);
    fd.restitution = static_cast<float>(d.restitution);
    fd.restitutionThreshold = w->restitution_threshold;

    b2CircleShape circle;
    b2PolygonShape polygon;
    b2EdgeShape edge;
    switch (d.type) {
    case SF_SHAPE_DISK:
        bd.position.Set(static_cast<float>(d.position.x), static_cast<float>(d.position.y));
        bd.angle = static_cast<float>(d.angle);
        circle.m_radius = static_cast<float>(d.radius);
        fd.shape = &circle;
        break;
    case SF_SHAPE_POLYGON: {
        b2Vec2 pts[b2_maxPolygonVertices];
        for (int i = 0; i < d.vertex_count; ++i) {
            e.vertices[i] = vb->vertices[i];
            pts[i].Set(static_cast<float>(vb->vertices[i].x), static_cast<float>(vb->vertices[i].y));
        }
        e.vertex_count = d.vertex_count;
        polygon.Set(pts, d.vertex_count);
        if (polygon.m_count != d.vertex_count) {
            put_msg(msg, msg_len,
                    "box2d engine: Box2D made a %d-vertex hull of a %d-vertex polygon",
                    (int)polygon.m_count, d.vertex_count);
            return SF_ERR_UNSUPPORTED;
        }
        bd.position.Set(static_cast<float>(d.position.x), static_cast<float>(d.position.y));
        bd.angle = static_cast<float>(d.angle);
        fd.shape = &polygon;
        break;
    }
    case SF_SHAPE_BOX:
        for (int i = 0; i < 4; ++i)
            e.vertices[i] = vb->vertices[i];
        e.vertex_count = 4;
        polygon.SetAsBox(static_cast<float>(d.half_extents.x), static_cast<float>(d.half_extents.y),
                         b2Vec2(static_cast<float>(d.position.x), static_cast<float>(d.position.y)),
                         static_cast<float>(d.angle));
        fd.shape = &polygon;
        break;
    case SF_SHAPE_SEGMENT:
        edge.SetTwoSided(b2Vec2(static_cast<float>(d.p1.x), static_cast<float>(d.p1.y)),
                         b2Vec2(static_cast<float>(d.p2.x), static_cast<float>(d.p2.y)));
        fd.shape = &edge;
        break;
    default:
        put_msg(msg, msg_len, "box2d engine: unknown shape type %d", (int)d.type);
        return SF_ERR_INVALID;
    }

    b2Body *body = w->world.CreateBody(&bd);
    if (!body) {
        put_msg(msg, msg_len, "box2d engine: could not create a body (world locked)");
        return SF_ERR_INVALID;
    }
    body->CreateFixture(&fd);
    if (!d.is_static) {
        body->SetLinearVelocity(b2Vec2(static_cast<float>(d.velocity.x),
                                       static_cast<float>(d.velocity.y)));
        body->SetAngularVelocity(static_cast<float>(d.angular_velocity));
        const double m = body->GetMass();
        const b2Vec2 lc = body->GetLocalCenter();
        /* GetInertia is about the body origin; the exact value is about the centroid. */
        const double inertia =
            static_cast<double>(body->GetInertia()) -
            m * (static_cast<double>(lc.x) * lc.x + static_cast<double>(lc.y) * lc.y);
        const double dm = std::fabs(m - vb->mass.mass) / vb->mass.mass;
        const double di = std::fabs(inertia - vb->mass.inertia) / vb->mass.inertia;
        if (!(dm <= mass_tolerance) || !(di <= mass_tolerance)) {
            w->world.DestroyBody(body);
            put_msg(msg, msg_len,
                    "box2d engine: Box2D's mass %.9g kg / inertia %.9g kg m^2 differ from the "
                    "exact %.9g / %.9g by more than %g (relative)",
                    m, inertia, vb->mass.mass, vb->mass.inertia, mass_tolerance);
            return SF_ERR_UNSUPPORTED;
        }
    }
    e.body = body;
    w->entries.push_back(e); /* capacity reserved above: cannot throw */
    return SF_OK;
}

int remove_body(void *impl, sf_body_id id)
{
    Box2dWorld *w = static_cast<Box2dWorld *>(impl);
    const long i = find_index(w, id);
    if (i < 0)
        return SF_ERR_NOT_FOUND;
    w->world.DestroyBody(w->entries[static_cast<size_t>(i)].body);
    w->entries.erase(w->entries.begin() + i);
    /* Box2D destroyed the body's contacts; drop them from the last step's list as well. */
    w->contacts.erase(std::remove_if(w->contacts.begin(), w->contacts.end(),
                                     [id](const sf_contact_view &c) {
                                         return c.body_a == id || c.body_b == id;
                                     }),
                      w->contacts.end());
    return SF_OK;
}

/* Rebuilds the contact list from Box2D's touching contacts, in Box2D's list order. */
int collect_contacts(Box2dWorld *w, char *msg, size_t msg_len)
{
    w->contacts.clear();
    for (const b2Contact *c = w->world.GetContactList(); c; c = c->GetNext()) {
        if (!c->IsTouching())
            continue;
        const b2Manifold *m = c->GetManifold();
        if (m->pointCount <= 0)
            continue;
        const b2Fixture *fa = c->GetFixtureA();
        const b2Fixture *fb = c->GetFixtureB();
        b2WorldManifold wm;
        c->GetWorldManifold(&wm);
        sf_contact_view v;
        std::memset(&v, 0, sizeof v);
        v.body_a = id_of(fa);
        v.body_b = id_of(fb);
        v.point_count = m->pointCount;
        v.normal = sf_vec2{wm.normal.x, wm.normal.y};
        for (int k = 0; k < m->pointCount; ++k) {
            v.points[k] = sf_vec2{wm.points[k].x, wm.points[k].y};
            v.separation[k] = wm.separations[k];
            v.normal_impulse[k] = m->points[k].normalImpulse;
            v.tangent_impulse[k] = m->points[k].tangentImpulse;
        }
        try {
            w->contacts.push_back(v);
        } catch (const std::bad_alloc &) {
            w->contacts.clear();
            put_msg(msg, msg_len, "box2d engine: out of memory collecting contacts");
            return SF_ERR_NOMEM;
        }
    }
    return SF_OK;
}

int step(void *impl, double dt, char *msg, size_t msg_len)
{
    Box2dWorld *w = static_cast<Box2dWorld *>(impl);
    w->world.Step(static_cast<float>(dt), w->velocity_iterations, w->position_iterations);
    for (const Entry &e : w->entries) {
        if (!e.is_static && !finite_body(e.body)) {
            put_msg(msg, msg_len, "box2d engine: the state of body %d became non-finite",
                    (int)e.id);
            w->contacts.clear();
            return SF_ERR_NONFINITE;
        }
    }
    return collect_contacts(w, msg, msg_len);
}

int body_count(const void *impl)
{
    return static_cast<int>(static_cast<const Box2dWorld *>(impl)->entries.size());
}

void fill_view(const Entry &e, sf_body_view *out)
{
    std::memset(out, 0, sizeof *out);
    out->id = e.id;
    out->type = e.type;
    out->is_static = e.is_static;
    if (e.is_static) {
        out->position = e.position;
        out->angle = e.angle;
    } else {
        const b2Body *b = e.body;
        const b2Vec2 &c = b->GetWorldCenter();
        const b2Vec2 &v = b->GetLinearVelocity();
        const b2Vec2 lc = b->GetLocalCenter();
        out->position = sf_vec2{c.x, c.y};
        out->angle = b->GetAngle();
        out->velocity = sf_vec2{v.x, v.y};
        out->angular_velocity = b->GetAngularVelocity();
        out->mass = b->GetMass();
        out->inertia = static_cast<double>(b->GetInertia()) -
                       out->mass * (static_cast<double>(lc.x) * lc.x +
                                    static_cast<double>(lc.y) * lc.y);
    }
    out->area = e.area;
    out->radius = e.radius;
    out->vertex_count = e.vertex_count;
    out->vertices = e.vertex_count > 0 ? e.vertices : nullptr;
    out->half_extents = e.half_extents;
    out->p1 = e.p1;
    out->p2 = e.p2;
    out->friction = e.friction;
    out->restitution = e.restitution;
    out->user_data = e.user_data;
}

int get_body(const void *impl, int index, sf_body_view *out)
{
    const Box2dWorld *w = static_cast<const Box2dWorld *>(impl);
    if (index < 0 || static_cast<size_t>(index) >= w->entries.size())
        return SF_ERR_NOT_FOUND;
    fill_view(w->entries[static_cast<size_t>(index)], out);
    return SF_OK;
}

int find_body(const void *impl, sf_body_id id, sf_body_view *out)
{
    const Box2dWorld *w = static_cast<const Box2dWorld *>(impl);
    const long i = find_index(w, id);
    if (i < 0)
        return SF_ERR_NOT_FOUND;
    fill_view(w->entries[static_cast<size_t>(i)], out);
    return SF_OK;
}

int set_body_state(void *impl, sf_body_id id, sf_vec2 p, double angle, sf_vec2 v, double omega)
{
    Box2dWorld *w = static_cast<Box2dWorld *>(impl);
    const long i = find_index(w, id);
    if (i < 0)
        return SF_ERR_NOT_FOUND;
    Entry &e = w->entries[static_cast<size_t>(i)];
    if (e.is_static)
        return SF_ERR_INVALID;
    /* p is the centre of mass; Box2D places the body origin. */
    const b2Vec2 lc = e.body->GetLocalCenter();
    const double c = std::cos(angle), s = std::sin(angle);
    const double ox = p.x - (c * lc.x - s * lc.y);
    const double oy = p.y - (s * lc.x + c * lc.y);
    e.body->SetTransform(b2Vec2(static_cast<float>(ox), static_cast<float>(oy)),
                         static_cast<float>(angle));
    e.body->SetLinearVelocity(b2Vec2(static_cast<float>(v.x), static_cast<float>(v.y)));
    e.body->SetAngularVelocity(static_cast<float>(omega));
    return SF_OK;
}

int contact_count(const void *impl)
{
    return static_cast<int>(static_cast<const Box2dWorld *>(impl)->contacts.size());
}

int get_contact(const void *impl, int index, sf_contact_view *out)
{
    const Box2dWorld *w = static_cast<const Box2dWorld *>(impl);
    if (index < 0 || static_cast<size_t>(index) >= w->contacts.size())
        return SF_ERR_NOT_FOUND;
    *out = w->contacts[static_cast<size_t>(index)];
    return SF_OK;
}

sf_step_profile profile(const void *impl)
{
    const b2Profile &p = static_cast<const Box2dWorld *>(impl)->world.GetProfile();
    sf_step_profile out = {};
    out.collide = 1e-3 * static_cast<double>(p.collide);
    /* Box2D times the narrow phase as collide; its solve includes the broad-phase update, and
     * the time-of-impact pass is timed on its own, so it is counted as solving. */
    out.solve = 1e-3 * (static_cast<double>(p.solve) + static_cast<double>(p.solveTOI));
    out.total = 1e-3 * static_cast<double>(p.step);
    return out;
}

} // namespace

extern "C" const sf_backend sf_box2d_backend = {
    "box2d",        create,         destroy,       add_body,      remove_body,
    step,           body_count,     get_body,      find_body,     set_body_state,
    contact_count,  get_contact,    profile,       nullptr,       nullptr,
    nullptr,        nullptr,        nullptr,
};
