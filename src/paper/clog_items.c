/* The clogging paper (Goldberg, Carlevaro and Pugnaloni, J. Stat. Mech. 2018, 113201): its
 * studies and its items. Each item is a descriptor: its name, the studies it reads, its
 * caption, its panels and series, and the family that draws it (clog_figures.c,
 * clog_snapshots.c). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/clog.h"
#include "paper/paper_studies.h"
#include "siloflow/analysis.h"
#include "siloflow/status.h"

static const char *const study_names[] = {"local", "global", "apothem"};
#define STUDY_COUNT ((int)(sizeof study_names / sizeof study_names[0]))

int sf_clog_study_count(void)
{
    return STUDY_COUNT;
}

const char *sf_clog_study_name(int i)
{
    return (i >= 0 && i < STUDY_COUNT) ? study_names[i] : NULL;
}

const char *sf_clog_study_ini(const char *name, bool quick)
{
    return paper_study_text(sf_clog_study_texts, sf_clog_study_text_count, name, quick);
}

/* ---- what each item selects ----------------------------------------------------------------- */

static const char *const local_s[] = {"local", NULL};
static const char *const global_s[] = {"global", NULL};
static const char *const both_s[] = {"local", "global", NULL};
static const char *const apothem_s[] = {"local", "apothem", NULL};

/* The six shapes of the paper, same area. */
static const clog_series_def every_shape[] = {
    {"disk", "area", "disks"},       {"triangle", "area", "triangles"},
    {"square", "area", "squares"},   {"pentagon", "area", "pentagons"},
    {"hexagon", "area", "hexagons"}, {"heptagon", "area", "heptagons"},
};
#define SHAPES ((int)(sizeof every_shape / sizeof every_shape[0]))

static const clog_series_def triangle_rules[] = {
    {"triangle", "area", "triangles, same area"},
    {"triangle", "inradius", "triangles, same apothem"},
};

static const clog_panel_def local_snapshots[] = {{"local restarts", CLOG_NS, "local"}};
static const clog_figure_def fig1_def = {
    {SF_PLOT_PNG, 0, 0, 1, 1, NULL, 0}, 1, local_snapshots, SHAPES, every_shape};

static const clog_panel_def ns_local[] = {{"Local restarts", CLOG_NS, "local"}};
static const clog_figure_def fig2_def = {
    {SF_PLOT_PNG, 1000, 750, 1, 1, "Avalanche size distribution, same area, μ = 0.5", 0},
    1,
    ns_local,
    SHAPES,
    every_shape};

static const clog_panel_def ns_global[] = {{"Global restarts", CLOG_NS, "global"}};
static const clog_figure_def fig3_def = {
    {SF_PLOT_PNG, 1000, 750, 1, 1, "Avalanche size distribution, same area, μ = 0.5", 0},
    1,
    ns_global,
    SHAPES,
    every_shape};

#define BOTH_PROTOCOLS(q)                                                                          \
    {                                                                                              \
        {"(a) local restarts", q, "local"},                                                        \
        {                                                                                          \
            "(b) global restarts", q, "global"                                                     \
        }                                                                                          \
    }
static const clog_panel_def ln_mean[] = BOTH_PROTOCOLS(CLOG_LN_MEAN);
static const clog_panel_def j50[] = BOTH_PROTOCOLS(CLOG_J50);
static const clog_panel_def side[] = BOTH_PROTOCOLS(CLOG_SIDE);
static const clog_panel_def arch[] = BOTH_PROTOCOLS(CLOG_ARCH_SIZE);

#define TWO_PANELS(title)                                                                          \
    {                                                                                              \
        SF_PLOT_PNG, 1600, 700, 2, 1, title, 0                                                     \
    }
static const clog_figure_def fig4_def = {TWO_PANELS("Mean avalanche size <s>, same area"), 2,
                                         ln_mean, SHAPES, every_shape};
static const clog_figure_def fig5_def = {
    TWO_PANELS("Fraction of avalanches smaller than 50 grains, same area"), 2, j50, SHAPES,
    every_shape};
static const clog_figure_def fig6_def = {
    TWO_PANELS("Side-to-side contacts in the clogged silo, same area"), 2, side, SHAPES,
    every_shape};
static const clog_figure_def fig7_def = {TWO_PANELS("Blocking arch size, same area"), 2, arch,
                                         SHAPES, every_shape};

static const clog_panel_def arch_boxes[] = {
    {"(a) aspect ratio, local restarts", CLOG_ASPECT, "local"},
    {"(b) centre of mass, local restarts", CLOG_YCM, "local"}};
static const clog_figure_def fig8_def = {TWO_PANELS("Blocking arches, same area"), 2, arch_boxes,
                                         SHAPES, every_shape};

static const clog_panel_def apothem_panels[] = {{"(a) local restarts", CLOG_NS, "local"},
                                                {"(b) local restarts", CLOG_J50, "local"}};
static const clog_figure_def fig9_def = {TWO_PANELS("Triangles matched by area and by apothem"), 2,
                                         apothem_panels, 2, triangle_rules};

/* ---- the items ------------------------------------------------------------------------------ */

static const clog_item items[SF_CLOG_ITEM_COUNT] = {
    {{1, "fig1", local_s,
      "Clogged silos under local restarts, one per shape (same area, μ = 0.5): the grains, the "
      "contact network between grain centres (grey, side-to-side contacts green), the blocking "
      "arch (orange grains, red bonds) and the contacts with the base (blue); each the first "
      "clog its run saved, at the aperture nearest to D = 4 d."},
     clog_draw_snapshots, &fig1_def},
    {{2, "fig2", local_s,
      "Avalanche size distribution n_s at D = 4 d for every shape, local restarts, semi-log "
      "(an exponential tail is a straight line); error bars are binomial."},
     clog_draw_figure, &fig2_def},
    {{3, "fig3", global_s,
      "Avalanche size distribution n_s at D = 4 d for every shape, global restarts, semi-log."},
     clog_draw_figure, &fig3_def},
    {{4, "fig4", both_s,
      "ln(<s> + 1) against (D/d)^2 for every shape, (a) local and (b) global restarts; <s> over "
      "the avalanches that ended in a clog, error bars from its standard error."},
     clog_draw_figure, &fig4_def},
    {{5, "fig5", both_s,
      "J_50, the fraction of avalanches smaller than 50 grains (Kaplan-Meier, Greenwood errors), "
      "against D for every shape, (a) local and (b) global restarts."},
     clog_draw_figure, &fig5_def},
    {{6, "fig6", both_s,
      "Fraction of side-to-side contacts in the clogged silo against D, (a) local and (b) global "
      "restarts; mean over the clogs and its standard error."},
     clog_draw_figure, &fig6_def},
    {{7, "fig7", both_s,
      "Mean size of the blocking arch (grains) against D, (a) local and (b) global restarts, "
      "over the clogs whose arch was saved (arches.snapshots)."},
     clog_draw_figure, &fig7_def},
    {{8, "fig8", local_s,
      "Box plots of the blocking arches at D = 4.5 d, local restarts: (a) aspect ratio (half the "
      "horizontal extent of the arch's centres over their vertical extent), (b) height of the "
      "arch's centre of mass y_cm / d. Boxes: quartiles and median; whiskers: the furthest "
      "values within 1.5 IQR; circles beyond; diamonds: means."},
     clog_draw_figure, &fig8_def},
    {{9, "fig9", apothem_s,
      "Triangles of the same area as the disk against triangles of the same apothem (inradius "
      "d/2), local restarts: (a) n_s at D = 4 d, (b) J_50 against D."},
     clog_draw_figure, &fig9_def},
};

static const paper_item_table table = {items, SF_CLOG_ITEM_COUNT, sizeof items[0]};

static const clog_item *find(int id)
{
    return (const clog_item *)paper_record_find(&table, id);
}

const char *sf_clog_item_name(int item)
{
    return paper_record_name(&table, item);
}

int sf_clog_item_parse(const char *name, int *item)
{
    return paper_record_parse(&table, name, item);
}

const char *const *sf_clog_item_studies(int item)
{
    return paper_record_studies(&table, item);
}

const char *sf_clog_item_caption(int item)
{
    return paper_record_caption(&table, item);
}

const char *sf_clog_quick_note(void)
{
    return "Quick variant (150 grains in a silo 10 d wide, disks, triangles and squares, D = 2, 3 "
           "and 4 d, 15 avalanches per condition, a 2 s clog wait): these figures test the "
           "program end to end; their numbers are not the paper's. Run 'siloflow paper "
           "clogging' without --quick to reproduce those.";
}

int sf_clog_draw(int item, const char *const *study_dirs, int dir_count, const char *out_dir,
                 const sf_paper_draw_options *opts, sf_paper_item_info *info_out, char *msg,
                 size_t msg_len)
{
    sf_gsl_handler_off();
    const clog_item *it = find(item);
    if (!it || !out_dir) {
        paper_set_msg(msg, msg_len, "paper clogging: item %d (allowed 1..%d) and an output folder",
                      item, SF_CLOG_ITEM_COUNT);
        return SF_ERR_INVALID;
    }
    sf_paper_draw_options o = paper_draw_options_of(opts);
    sf_paper_item_info info;
    paper_info_start(&info, item, it->rec.name);
    paper_data d;
    int rc = paper_data_load(study_dirs, dir_count, &d, msg, msg_len);
    if (rc == SF_OK) {
        rc = it->draw(it, &d, out_dir, &o, &info, msg, msg_len);
        paper_data_free(&d);
    }
    if (info_out)
        *info_out = info;
    return rc;
}
