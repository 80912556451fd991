/* The definition of one discharge: the paper's defaults and their validation. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "silo_internal.h"

sf_silo_def sf_default_silo_def(void)
{
    sf_silo_def d;
    memset(&d, 0, sizeof d);
    d.d = 1.0;
    d.width = 20.0;
    d.height = 200.0;
    d.aperture = 10.0;
    d.grain_count = 2000;
    d.sides = 0;
    d.size_match = SF_MATCH_AREA;
    d.density = 0.01;
    d.friction = 0.5;
    d.restitution = 0.01;
    d.wall_friction = 0.5;
    d.wall_restitution = 0.01;
    d.engine = SF_ENGINE_NATIVE;
    d.world = sf_default_world_def();
    d.dt = 0.0;
    d.seed = 1;
    /* Settling: see docs/model.md for the measurements behind these values. */
    d.settle_ke = SF_SILO_DEFAULT_SETTLE_KE;
    d.settle_hold = 1.0;
    d.settle_min_time = 1.0;
    d.settle_max_time = 100.0;
    d.clog_timeout = 5.0;
    d.max_time = 1000.0;
    d.stop_fraction = 0.9;
    d.removal_depth = 5.0;
    d.restart = SF_RESTART_NONE;
    d.clogs = 100;
    return d;
}

double sf_gravity_magnitude(const sf_silo_def *def)
{
    return hypot(def->world.gravity.x, def->world.gravity.y);
}

double sf_silo_def_dt(const sf_silo_def *def)
{
    if (def->dt > 0.0)
        return def->dt;
    return 0.025 * sqrt(def->d / sf_gravity_magnitude(def));
}

static int fail(char *msg, size_t len, int status, const char *fmt, ...)
{
    if (msg && len > 0) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(msg, len, fmt, ap);
        va_end(ap);
    }
    return status;
}

int sf_silo_def_check(const sf_silo_def *def, char *msg, size_t len)
{
    if (!def)
        return fail(msg, len, SF_ERR_INVALID, "no silo definition given");

    const struct {
        const char *key;
        double v;
    } reals[] = {
        {"silo.d", def->d},
        {"silo.width", def->width},
        {"silo.height", def->height},
        {"silo.aperture", def->aperture},
        {"grains.density", def->density},
        {"grains.friction", def->friction},
        {"grains.restitution", def->restitution},
        {"walls.friction", def->wall_friction},
        {"walls.restitution", def->wall_restitution},
        {"engine.dt", def->dt},
        {"engine.gravity", def->world.gravity.x},
        {"engine.gravity", def->world.gravity.y},
        {"protocol.settle_ke", def->settle_ke},
        {"protocol.settle_hold", def->settle_hold},
        {"protocol.settle_min_time", def->settle_min_time},
        {"protocol.settle_max_time", def->settle_max_time},
        {"protocol.clog_timeout", def->clog_timeout},
        {"protocol.max_time", def->max_time},
        {"protocol.stop_fraction", def->stop_fraction},
        {"protocol.removal_depth", def->removal_depth},
    };
    for (size_t i = 0; i < sizeof reals / sizeof reals[0]; ++i)
        if (!isfinite(reals[i].v))
            return fail(msg, len, SF_ERR_NONFINITE, "%s = %g is not a finite number", reals[i].key,
                        reals[i].v);

#define REQUIRE(cond, ...)                                                                         \
    do {                                                                                           \
        if (!(cond))                                                                               \
            return fail(msg, len, SF_ERR_INVALID, __VA_ARGS__);                                    \
    } while (0)

    REQUIRE(def->d > 0.0, "silo.d = %g; allowed > 0 (the reference disk diameter, m)", def->d);
    REQUIRE(def->sides == 0 || (def->sides >= 3 && def->sides <= SF_MAX_POLYGON_VERTICES),
            "grains.sides = %d; allowed 0 (disk) or 3..%d", def->sides, SF_MAX_POLYGON_VERTICES);
    if (!((int)def->size_match >= 0 && def->size_match < SF_MATCH_COUNT)) {
        char allowed[200] = "";
        size_t used = 0;
        for (int i = 0; sf_size_match_names[i] && used < sizeof allowed; ++i)
            used += (size_t)snprintf(allowed + used, sizeof allowed - used, "%s%s", i ? ", " : "",
                                     sf_size_match_names[i]);
        return fail(msg, len, SF_ERR_INVALID, "grains.size_match = %d; allowed %s",
                    (int)def->size_match, allowed);
    }
    sf_grain_geometry g;
    sf_grain_geometry_make(def->sides, def->size_match, def->d, &g);
    const double cdiam = 2.0 * g.circumradius / def->d; /* in d */

    REQUIRE(def->width > 0.0, "silo.width = %g; allowed > 0", def->width);
    REQUIRE(def->width > cdiam,
            "silo.width = %g is narrower than one grain (%s, %s-matched, circumdiameter %.4g d); "
            "allowed width > %.4g",
            def->width, sf_grain_kind_name(def->sides), sf_size_match_name(def->size_match), cdiam,
            cdiam);
    REQUIRE(def->height > cdiam,
            "silo.height = %g is lower than one grain (circumdiameter %.4g d); allowed > %.4g",
            def->height, cdiam, cdiam);
    REQUIRE(def->aperture > 0.0,
            "silo.aperture = %g; allowed 0 < aperture < width (silo.width = %g)", def->aperture,
            def->width);
    REQUIRE(def->aperture < def->width,
            "silo.aperture = %g is %s silo.width = %g; allowed 0 < aperture < width", def->aperture,
            def->aperture == def->width ? "as wide as" : "wider than", def->width);
    REQUIRE(def->grain_count >= 1 && def->grain_count <= SF_SILO_MAX_GRAINS,
            "grains.count = %d; allowed 1..%d", def->grain_count, SF_SILO_MAX_GRAINS);
    REQUIRE(def->density > 0.0, "grains.density = %g; allowed > 0 (kg/m^2)", def->density);
    REQUIRE(def->friction >= 0.0, "grains.friction = %g; allowed >= 0", def->friction);
    REQUIRE(def->restitution >= 0.0 && def->restitution <= 1.0,
            "grains.restitution = %g; allowed 0..1", def->restitution);
    REQUIRE(def->wall_friction >= 0.0, "walls.friction = %g; allowed >= 0", def->wall_friction);
    REQUIRE(def->wall_restitution >= 0.0 && def->wall_restitution <= 1.0,
            "walls.restitution = %g; allowed 0..1", def->wall_restitution);

    REQUIRE(def->engine == SF_ENGINE_NATIVE || def->engine == SF_ENGINE_BOX2D,
            "engine.name = %d; allowed native, box2d", (int)def->engine);
    REQUIRE(sf_engine_available(def->engine),
            "engine.name = %s, but this build has no %s back end (install libbox2d-dev and "
            "rebuild); allowed here: native",
            sf_engine_name(def->engine), sf_engine_name(def->engine));
    REQUIRE(def->engine != SF_ENGINE_BOX2D || def->sides <= 8,
            "grains.sides = %d with engine.name = box2d: Box2D 2.4.1 polygons have at most 8 "
            "vertices; allowed 3..8 there, or engine.name = native for up to %d",
            def->sides, SF_MAX_POLYGON_VERTICES);
    REQUIRE(def->world.gravity.y < 0.0,
            "engine.gravity = (%g, %g) m/s^2; the silo needs gravity pointing down (negative y)",
            def->world.gravity.x, def->world.gravity.y);
    REQUIRE(def->dt >= 0.0, "engine.dt = %g; allowed > 0 s, or 0 for 0.025 sqrt(d/g)", def->dt);

    REQUIRE(def->settle_ke > 0.0, "protocol.settle_ke = %g; allowed > 0 (units of m g d)",
            def->settle_ke);
    REQUIRE(def->settle_hold >= 0.0, "protocol.settle_hold = %g; allowed >= 0 s", def->settle_hold);
    REQUIRE(def->settle_min_time >= 0.0, "protocol.settle_min_time = %g; allowed >= 0 s",
            def->settle_min_time);
    REQUIRE(def->settle_max_time >= def->settle_min_time,
            "protocol.settle_max_time = %g is less than protocol.settle_min_time = %g; allowed "
            "settle_max_time >= settle_min_time",
            def->settle_max_time, def->settle_min_time);
    REQUIRE(def->clog_timeout > 0.0, "protocol.clog_timeout = %g; allowed > 0 s",
            def->clog_timeout);
    REQUIRE(def->max_time > 0.0, "protocol.max_time = %g; allowed > 0 s", def->max_time);
    REQUIRE(def->stop_fraction > 0.0 && def->stop_fraction <= 1.0,
            "protocol.stop_fraction = %g; allowed 0 < stop_fraction <= 1", def->stop_fraction);
    REQUIRE((int)def->restart >= 0 && def->restart < SF_RESTART_COUNT,
            "protocol.restart = %d; allowed none, local, global", (int)def->restart);
    REQUIRE(def->clogs >= 1, "protocol.clogs = %d; allowed >= 1 (avalanches to record)",
            def->clogs);
    const double min_depth = SF_SILO_BASE_THICKNESS + g.circumradius / def->d;
    REQUIRE(def->removal_depth > min_depth,
            "protocol.removal_depth = %g; allowed > %.4g d (base thickness %g d plus one grain's "
            "circumradius), so that removed grains are clear of the base",
            def->removal_depth, min_depth, SF_SILO_BASE_THICKNESS);

    /* Random sequential placement of hard shapes jams near a covered fraction of 0.55 (0.547
     * for disks, less for most polygons); beyond that no placement can succeed. */
    const double fraction =
        def->grain_count * g.area / (def->width * def->height * def->d * def->d);
    REQUIRE(fraction <= SF_SILO_MAX_FILL,
            "grains.count = %d grains of area %.4g d^2 would cover %.3g of the silo.width x "
            "silo.height = %g x %g column; random placement without overlap cannot exceed about "
            "%g: lower grains.count or raise silo.height",
            def->grain_count, g.area / (def->d * def->d), fraction, def->width, def->height,
            SF_SILO_MAX_FILL);
#undef REQUIRE
    return SF_OK;
}
