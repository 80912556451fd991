/* The run's coarse-grained fields and outlet profiles: sampled over the flow window, written
 * as fields.csv, fields.vtk, profiles.csv and heat maps, summarised in summary.json. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run_internal.h"
#include "siloflow/fields.h"
#include "siloflow/fields_io.h"
#include "siloflow/io.h"
#include "siloflow/profiles.h"

typedef struct fields_obs {
    bool enabled;
    sf_fields_def fdef;
    sf_profiles_def pdef;
    double window_start, window_end;
    sf_fields *fields;
    sf_profiles *profiles;
    int rank_start, rank_end; /* sampling while rank_start <= exits < rank_end */
} fields_obs;

static int begin(void *user, const sf_run_context *ctx, char *msg, size_t len)
{
    fields_obs *o = user;
    if (!o->enabled)
        return SF_OK;
    const sf_silo_def *def = sf_silo_get_def(ctx->silo);
    int rc = sf_fields_create_for_silo(&o->fdef, def, &o->fields, msg, len);
    if (rc == SF_OK)
        rc = sf_profiles_create_for_silo(&o->pdef, ctx->silo, &o->profiles, msg, len);
    /* The flow-rate window (flow_rate.h): from the exit of rank ceil(start N) to the exit of
     * rank floor(end N), so the fields describe the same steady flow as the rate. */
    o->rank_start = (int)ceil(o->window_start * def->grain_count);
    o->rank_end = (int)floor(o->window_end * def->grain_count);
    return rc;
}

static int step(void *user, const sf_run_context *ctx, char *msg, size_t len)
{
    fields_obs *o = user;
    if (!o->enabled || sf_silo_phase(ctx->silo) != SF_PHASE_DISCHARGE)
        return SF_OK;
    int out = sf_silo_exit_count(ctx->silo);
    if (out < o->rank_start || out >= o->rank_end)
        return SF_OK;
    const sf_world *w = sf_silo_world(ctx->silo);
    int rc = sf_fields_observe(o->fields, w);
    if (rc == 1)
        rc = sf_profiles_sample(o->profiles, w);
    if (rc < 0) {
        snprintf(msg, len, "fields: sampling failed at t = %.4f s: %s", sf_silo_time(ctx->silo),
                 sf_status_str(rc));
        return rc;
    }
    return SF_OK;
}

static int write_outputs(fields_obs *o, const sf_run_context *ctx, const sf_outlet_fit *fit,
                         char *msg, size_t len)
{
    char path[4096];
#define JOIN(name)                                                                                 \
    do {                                                                                           \
        if (sf_path_join(path, sizeof path, ctx->out_dir, name) != SF_OK) {                        \
            snprintf(msg, len, "output folder name too long");                                     \
            return SF_ERR_INVALID;                                                                 \
        }                                                                                          \
    } while (0)
    int rc;
    JOIN("fields.csv");
    if ((rc = sf_fields_write_csv(o->fields, path, msg, len)) != SF_OK)
        return rc;
    JOIN("fields.vtk");
    if ((rc = sf_fields_write_vtk(o->fields, path, msg, len)) != SF_OK)
        return rc;
    JOIN("profiles.csv");
    if ((rc = sf_profiles_write_csv(o->profiles, fit, path, msg, len)) != SF_OK)
        return rc;
    sf_heatmap_def hd = sf_default_heatmap_def();
    sf_silo_outlet(ctx->silo, &hd.outlet_left, &hd.outlet_right);
    for (int k = 0; k < SF_HEATMAP_FIELD_COUNT; ++k) {
        char name[64];
        snprintf(name, sizeof name, "fields_%s.png", sf_heatmap_field_name((sf_heatmap_field)k));
        JOIN(name);
        if ((rc = sf_fields_write_heatmap(o->fields, (sf_heatmap_field)k, &hd, path, msg, len)) !=
            SF_OK)
            return rc;
    }
#undef JOIN
    return SF_OK;
}

static int finish(void *user, const sf_run_context *ctx, sf_run_record *record, char *msg,
                  size_t len)
{
    fields_obs *o = user;
    sf_run_record_fields *fj = &record->fields;
    fj->present = true;
    fj->enabled = o->enabled;
    if (!o->enabled)
        return SF_OK;
    const sf_fields_grid *g = sf_fields_get_grid(o->fields);
    fj->cell = o->fdef.cell;
    fj->every = o->fdef.every;
    fj->nx = g->nx;
    fj->ny = g->ny;
    fj->samples = (long)sf_fields_samples(o->fields);

    /* Flux density over the same window as the flow rate: exits of ranks i0 .. i1 - 1. */
    const sf_exit_event *ev = sf_silo_exits(ctx->silo);
    const int n = sf_silo_exits_in_order(ctx->silo);
    double t0 = NAN, t1 = NAN;
    if (o->rank_start >= 1 && o->rank_start <= n)
        t0 = ev[o->rank_start - 1].t;
    else if (o->rank_start < 1)
        t0 = 0.0;
    if (o->rank_end >= 1 && o->rank_end <= n)
        t1 = ev[o->rank_end - 1].t;
    if (isfinite(t0) && isfinite(t1) && t1 > t0)
        sf_profiles_set_exits(o->profiles, ev, n, t0, t1);

    sf_outlet_fit fit;
    char why[512] = "";
    sf_profiles_fit(o->profiles, &fit, why, sizeof why);
    if (sf_fields_samples(o->fields) == 0)
        snprintf(why, sizeof why, "the flow window was not reached: no samples");
    int rc = write_outputs(o, ctx, &fit, msg, len);
    if (rc != SF_OK)
        return rc;

    sf_run_record_outlet *out = &record->outlet;
    out->present = true;
    snprintf(out->velocity_fit, sizeof out->velocity_fit, "%s", fit.velocity_ok ? "ok" : "failed");
    snprintf(out->phi_fit, sizeof out->phi_fit, "%s", fit.phi_ok ? "ok" : "failed");
    out->v0 = fit.v0;
    out->v0_stderr = fit.v0_stderr;
    out->velocity_r2 = fit.velocity_r2;
    out->phi0 = fit.phi0;
    out->phi0_stderr = fit.phi0_stderr;
    out->nu = fit.nu;
    out->nu_stderr = fit.nu_stderr;
    out->phi_r2 = fit.phi_r2;
    out->bins = sf_profiles_bin_count(o->profiles);
    out->strip = o->pdef.strip;
    out->bin = o->pdef.bin;
    out->samples = (long)sf_profiles_samples(o->profiles);
    out->t0 = t0;
    out->t1 = t1;
    snprintf(out->note, sizeof out->note, "%s", why);
    return SF_OK;
}

static void destroy(void *user)
{
    fields_obs *o = user;
    if (o == NULL)
        return;
    sf_fields_destroy(o->fields);
    sf_profiles_destroy(o->profiles);
    free(o);
}

int sf_fields_observer_create(const sf_config *cfg, sf_run_observer *out, char *msg,
                              size_t msg_len)
{
    fields_obs *o = calloc(1, sizeof *o);
    if (o == NULL) {
        snprintf(msg, msg_len, "out of memory");
        return SF_ERR_NOMEM;
    }
    o->enabled = cfg->fields_enabled;
    o->fdef = sf_default_fields_def();
    o->fdef.cell = cfg->fields_cell;
    o->fdef.every = cfg->fields_every;
    o->pdef = sf_default_profiles_def();
    o->pdef.strip = cfg->fields_strip;
    o->pdef.bin = cfg->fields_bin;
    o->window_start = cfg->window_start;
    o->window_end = cfg->window_end;
    memset(out, 0, sizeof *out);
    out->name = "fields";
    out->user = o;
    out->begin = begin;
    out->step = step;
    out->finish = finish;
    out->destroy = destroy;
    return SF_OK;
}
