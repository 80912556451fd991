/* The paper's studies and items: names, captions, the studies each reads, Table I. */
#include <math.h>
#include <string.h>

#include "paper/paper_studies.h"
#include "siloflow/engine.h"
#include "siloflow/paper.h"

static const char *const study_names[] = {"fig1", "fig2", "fig3", "fig7", "fig8"};
#define STUDY_COUNT ((int)(sizeof study_names / sizeof study_names[0]))

int sf_paper_study_count(void) { return STUDY_COUNT; }

const char *sf_paper_study_name(int i)
{
    return (i >= 0 && i < STUDY_COUNT) ? study_names[i] : NULL;
}

const char *sf_paper_study_ini(const char *name, bool quick)
{
    if (!name)
        return NULL;
    for (int i = 0; i < sf_paper_study_text_count; i++)
        if (strcmp(sf_paper_study_texts[i].name, name) == 0 &&
            (sf_paper_study_texts[i].quick != 0) == quick)
            return sf_paper_study_texts[i].text;
    return NULL;
}

static const char *const item_names[SF_PAPER_ITEM_COUNT + 1] = {
    NULL, "fig1", "fig2", "fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "table1"};

const char *sf_paper_item_name(int item)
{
    return (item >= 1 && item <= SF_PAPER_ITEM_COUNT) ? item_names[item] : NULL;
}

int sf_paper_item_parse(const char *name, int *item)
{
    if (!name || !item)
        return SF_ERR_INVALID;
    for (int i = 1; i <= SF_PAPER_ITEM_COUNT; i++)
        if (strcmp(name, item_names[i]) == 0) {
            *item = i;
            return SF_OK;
        }
    return SF_ERR_INVALID;
}

/* Figure 1 prefers a flowing run; the fig2 study has more of them than fig1's one each. */
static const char *const fig1_s[] = {"fig1", "fig2", NULL};
static const char *const fig2_s[] = {"fig2", NULL};
static const char *const fig3_s[] = {"fig2", "fig3", NULL};
static const char *const fig7_s[] = {"fig2", "fig7", NULL};
static const char *const fig8_s[] = {"fig2", "fig7", "fig8", NULL};
static const char *const none_s[] = {NULL};

const char *const *sf_paper_item_studies(int item)
{
    switch (item) {
    case 1: return fig1_s;
    case 2: return fig2_s;
    case 3: return fig3_s;
    case 4:
    case 5:
    case 6: return fig2_s;
    case 7: return fig7_s;
    case 8: return fig8_s;
    case SF_PAPER_TABLE1: return fig2_s;
    }
    return none_s;
}

const char *sf_paper_item_caption(int item)
{
    switch (item) {
    case 1: return "Snapshots of disks, triangles and squares of the same area during a "
                   "discharge through D = 10 d (mu = 0.5); only the lower part of each silo is "
                   "shown, grains coloured by speed.";
    case 2: return "Mass flow rate Q against aperture D for every shape, same area (mass), "
                   "mu = 0.5. Error bars: standard error over the runs that did not clog. Lines: "
                   "fits of Q = C rho sqrt(g) (D - k d)^(3/2) (Table I).";
    case 3: return "Mass flow rate against D for friction coefficients mu = 0.1 to 2.0, one "
                   "panel per shape, same area.";
    case 4: return "Mean packing fraction during the discharge, disks (a) and triangles (b), "
                   "D = 10 d, mu = 0.5, same area; 1 d x 1 d cells, exact grain/cell overlaps.";
    case 5: return "Mean particle velocity: (a) vx disks, (b) vx triangles, (c) vy disks, "
                   "(d) vy triangles; D = 10 d, mu = 0.5, same area; m/s.";
    case 6: return "Mean kinetic energy per grain: translational (a) disks, (b) triangles; "
                   "rotational (c) disks, (d) triangles; D = 10 d, mu = 0.5, same area; J.";
    case 7: return "Mass flow rate against D for disks and for triangles matching the disk's "
                   "circumradius, perimeter or area, or with side = d; mu = 0.5.";
    case 8: return "Particle flow rate against D for every shape with (a) the same "
                   "circumradius and (b) the same perimeter as the disk; mu = 0.5.";
    case SF_PAPER_TABLE1:
        return "Beverloo fit parameters C and k per shape (same area, mu = 0.5) beside the "
               "published values (squares: not fitted in the paper).";
    }
    return "";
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

sf_paper_draw_options sf_paper_default_draw_options(void)
{
    sf_paper_draw_options o = {.png = true, .pdf = true, .svg = false};
    return o;
}
