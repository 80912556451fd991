/* The paper's studies and items. Each item is a descriptor: its name, the studies it reads,
 * its caption, the conditions it selects and the family that draws it (curves.c, fields.c,
 * snapshots.c, tables.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/item.h"
#include "paper/paper_studies.h"
#include "siloflow/analysis.h"
#include "siloflow/status.h"

static const char *const study_names[] = {"fig1", "fig2", "fig3", "fig7", "fig8"};
#define STUDY_COUNT ((int)(sizeof study_names / sizeof study_names[0]))

int sf_paper_study_count(void)
{
    return STUDY_COUNT;
}

const char *sf_paper_study_name(int i)
{
    return (i >= 0 && i < STUDY_COUNT) ? study_names[i] : NULL;
}

const char *sf_paper_study_ini(const char *name, bool quick)
{
    return paper_study_text(sf_paper_study_texts, sf_paper_study_text_count, name, quick);
}

/* ---- what each item selects ----------------------------------------------------------------- */

/* Figure 1 prefers a flowing run; the fig2 study has more of them than fig1's one each. */
static const char *const fig1_s[] = {"fig1", "fig2", NULL};
static const char *const fig2_s[] = {"fig2", NULL};
static const char *const fig3_s[] = {"fig2", "fig3", NULL};
static const char *const fig7_s[] = {"fig2", "fig7", NULL};
static const char *const fig8_s[] = {"fig2", "fig7", "fig8", NULL};

/* The five shapes as series of a panel that fixes the size rule. */
static const paper_series_def every_shape[] = {
    {"disk", NULL, NULL},     {"triangle", NULL, NULL}, {"square", NULL, NULL},
    {"pentagon", NULL, NULL}, {"hexagon", NULL, NULL},
};

static const paper_panel_def same_area[] = {{NULL, NULL, PAPER_MATCH}};

static const paper_curves_def fig2_def = {
    .page = {SF_PLOT_PNG, 1000, 750, 1, 1, "Same area (mass), μ = 0.5", 0},
    .rate = PAPER_RATE_MASS,
    .fit = true,
    .panel_count = 1,
    .panels = same_area,
    .series_count = PAPER_SHAPE_COUNT,
    .series = every_shape,
    .empty = "no flowing condition with size_match = area, friction = 0.5 in the study folders",
};

static const paper_panel_def each_shape_same_area[] = {
    {"disks", "disk", PAPER_MATCH},       {"triangles", "triangle", PAPER_MATCH},
    {"squares", "square", PAPER_MATCH},   {"pentagons", "pentagon", PAPER_MATCH},
    {"hexagons", "hexagon", PAPER_MATCH},
};

static const paper_curves_def fig3_def = {
    .page = {SF_PLOT_PNG, 1650, 1050, 3, 2, "Same area (mass): friction coefficient μ", 0.6},
    .rate = PAPER_RATE_MASS,
    .by_friction = true,
    .shared_axes = true,
    .panel_count = 5,
    .panels = each_shape_same_area,
    .empty = "every same-area run clogged",
};

/* Disks and triangles under the four size rules. */
static const paper_series_def disks_and_triangles[] = {
    {"disk", "area", NULL},          {"triangle", "circumradius", NULL},
    {"triangle", "perimeter", NULL}, {"triangle", "area", NULL},
    {"triangle", "side", NULL},
};

static const paper_panel_def one_panel[] = {{NULL, NULL, NULL}};

static const paper_curves_def fig7_def = {
    .page = {SF_PLOT_PNG, 1000, 750, 1, 1, "Disks and triangles of four sizes, μ = 0.5", 0},
    .rate = PAPER_RATE_MASS,
    .fit = true,
    .by_rule = true,
    .panel_count = 1,
    .panels = one_panel,
    .series_count = 5,
    .series = disks_and_triangles,
    .empty = "no flowing disk or triangle condition at friction 0.5",
};

static const paper_panel_def by_radius_and_perimeter[] = {
    {"(a) same circumradius", NULL, "circumradius"},
    {"(b) same perimeter", NULL, "perimeter"},
};

static const paper_curves_def fig8_def = {
    .page = {SF_PLOT_PNG, 1600, 700, 2, 1, "Particle flow rate, μ = 0.5", 0},
    .rate = PAPER_RATE_PARTICLE,
    .shared_axes = true,
    .panel_count = 2,
    .panels = by_radius_and_perimeter,
    .series_count = PAPER_SHAPE_COUNT,
    .series = every_shape,
    .empty = "no flowing circumradius or perimeter condition at friction 0.5",
};

static const paper_fields_def fig4_def = {
    "Packing fraction, same area, μ = 0.5", 1, {SF_FIELD_PHI}, {"φ"}, {false}};
static const paper_fields_def fig5_def = {"Mean velocity, same area, μ = 0.5",
                                          2,
                                          {SF_FIELD_VX, SF_FIELD_VY},
                                          {"vx (m/s)", "vy (m/s)"},
                                          {true, true}};
static const paper_fields_def fig6_def = {"Mean kinetic energy per grain, same area, μ = 0.5",
                                          2,
                                          {SF_FIELD_KT, SF_FIELD_KR},
                                          {"kt (J)", "kr (J)"},
                                          {false, false}};

static const paper_snapshots_def fig1_def = {3, {"disk", "triangle", "square"}, 900};

/* ---- the items ------------------------------------------------------------------------------ */

static const paper_item items[SF_PAPER_ITEM_COUNT] = {
    {{SF_PAPER_FIG1, "fig1", fig1_s,
      "Snapshots of disks, triangles and squares of the same area in the middle of the measuring "
      "window; the lower part of each silo, grains coloured by speed."},
     paper_draw_snapshots, false, NULL, NULL, &fig1_def},
    {{SF_PAPER_FIG2, "fig2", fig2_s,
      "Mass flow rate Q against aperture D for every shape, same area (mass), μ = 0.5."},
     paper_draw_curves, true, &fig2_def, NULL, NULL},
    {{SF_PAPER_FIG3, "fig3", fig3_s,
      "Mass flow rate against D, one panel per shape, one curve per friction coefficient μ, "
      "same area."},
     paper_draw_curves, true, &fig3_def, NULL, NULL},
    {{SF_PAPER_FIG4, "fig4", fig2_s,
      "Mean packing fraction during the discharge, disks (a) and triangles (b), μ = 0.5, same "
      "area, over the lowest part of the silo; 1 d x 1 d cells, exact grain/cell overlaps."},
     paper_draw_fields, false, NULL, &fig4_def, NULL},
    {{SF_PAPER_FIG5, "fig5", fig2_s,
      "Mean particle velocity: (a) vx disks, (b) vx triangles, (c) vy disks, (d) vy triangles; "
      "μ = 0.5, same area, over the lowest part of the silo; m/s."},
     paper_draw_fields, false, NULL, &fig5_def, NULL},
    {{SF_PAPER_FIG6, "fig6", fig2_s,
      "Mean kinetic energy per grain: translational (a) disks, (b) triangles; rotational "
      "(c) disks, (d) triangles; μ = 0.5, same area, over the lowest part of the silo; J."},
     paper_draw_fields, false, NULL, &fig6_def, NULL},
    {{SF_PAPER_FIG7, "fig7", fig7_s,
      "Mass flow rate against D for disks and for triangles matching the disk's circumradius, "
      "perimeter or area, or with side = d; μ = 0.5. Markers tell the shape, colours and fit "
      "lines the size rule; each condition has the same look in every figure."},
     paper_draw_curves, true, &fig7_def, NULL, NULL},
    {{SF_PAPER_FIG8, "fig8", fig8_s,
      "Particle flow rate against D for every shape with (a) the same circumradius and (b) the "
      "same perimeter as the disk; μ = 0.5."},
     paper_draw_curves, true, &fig8_def, NULL, NULL},
    {{SF_PAPER_TABLE1, "table1", fig2_s,
      "Beverloo fit parameters C and k per shape (same area, mu = 0.5) beside the published "
      "values (squares: not fitted in the paper)."},
     paper_draw_table1, true, NULL, NULL, NULL},
};

static const paper_item_table table = {items, SF_PAPER_ITEM_COUNT, sizeof items[0]};

const paper_item *paper_item_find(int id)
{
    return (const paper_item *)paper_record_find(&table, id);
}

int sf_paper_item_at(int i)
{
    static const sf_paper_item_id order[SF_PAPER_ITEM_COUNT] = {
        SF_PAPER_TABLE1, SF_PAPER_FIG1, SF_PAPER_FIG2, SF_PAPER_FIG3, SF_PAPER_FIG4,
        SF_PAPER_FIG5,   SF_PAPER_FIG6, SF_PAPER_FIG7, SF_PAPER_FIG8};
    return (i >= 0 && i < SF_PAPER_ITEM_COUNT) ? (int)order[i] : 0;
}

const char *sf_paper_item_name(int item)
{
    return paper_record_name(&table, item);
}

int sf_paper_item_parse(const char *name, int *item)
{
    return paper_record_parse(&table, name, item);
}

const char *const *sf_paper_item_studies(int item)
{
    return paper_record_studies(&table, item);
}

const char *sf_paper_item_caption(int item)
{
    return paper_record_caption(&table, item);
}

static const sf_paper_published table1[] = {
    {"disk", 0.92, 2.01},     {"triangle", 0.70, 2.30}, {"square", NAN, NAN},
    {"pentagon", 0.61, 2.09}, {"hexagon", 0.82, 2.77},
};

const sf_paper_published *sf_paper_table1_published(int *count)
{
    if (count)
        *count = (int)(sizeof table1 / sizeof table1[0]);
    return table1;
}

const char *sf_paper_quick_note(void)
{
    return "Quick variant (300 grains, apertures 6, 8 and 10 d, 2 runs per condition): these C "
           "and k test the program end to end; they are not the paper's numbers. Run 'siloflow "
           "paper' without --quick to reproduce those.";
}

sf_paper_draw_options sf_paper_default_draw_options(void)
{
    sf_paper_draw_options o = {.png = true, .pdf = true, .svg = false};
    return o;
}

sf_paper_draw_options paper_draw_options_of(const sf_paper_draw_options *opts)
{
    sf_paper_draw_options o = opts ? *opts : sf_paper_default_draw_options();
    if (!o.png && !o.pdf && !o.svg)
        o.png = true;
    return o;
}

void paper_info_start(sf_paper_item_info *info, int item, const char *name)
{
    memset(info, 0, sizeof *info);
    info->item = item;
    snprintf(info->name, sizeof info->name, "%s", name);
    info->run_wall_time = NAN;
}

int sf_paper_draw(int item, const char *const *study_dirs, int dir_count, const char *out_dir,
                  const sf_paper_draw_options *opts, sf_paper_item_info *info_out, char *msg,
                  size_t msg_len)
{
    sf_gsl_handler_off(); /* the Beverloo fits report by status, never abort */
    const paper_item *it = paper_item_find(item);
    if (!it || !out_dir) {
        paper_set_msg(msg, msg_len, "paper: item %d (allowed %d..%d) and an output folder", item,
                      SF_PAPER_FIG1, SF_PAPER_ITEM_COUNT);
        return SF_ERR_INVALID;
    }
    sf_paper_draw_options o = paper_draw_options_of(opts);
    sf_paper_item_info info;
    paper_info_start(&info, item, it->rec.name);
    paper_data d;
    int rc = paper_data_load(study_dirs, dir_count, &d, msg, msg_len);
    if (rc != SF_OK) {
        if (info_out)
            *info_out = info;
        return rc;
    }
    paper_used *u = calloc(1, sizeof *u);
    if (!u) {
        paper_data_free(&d);
        return SF_ERR_NOMEM;
    }
    rc = it->draw(it, &d, out_dir, &o, &info, u, msg, msg_len);
    if (it->rows_provenance)
        paper_provenance(&d, u, NULL, 0, &info);
    free(u);
    paper_data_free(&d);
    if (info_out)
        *info_out = info;
    return rc;
}
