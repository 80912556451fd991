/* The one table of looks: a colour, a marker, a fit line style and legend words for every grain
 * shape under every size rule, so a condition looks the same in every figure. */
#include <stdio.h>
#include <string.h>

#include "siloflow/figures.h"
#include "siloflow/status.h"

/* Per shape in the order of SF_GRAIN_SHAPES: its marker (sf_plot_series.marker) and its name in
 * a legend. The marker always tells the shape; a heptagon and an octagon have no glyph of their
 * own in the fonts, so they take the diamond and the star. */
typedef struct shape_look {
    int marker;
    const char *plural;
} shape_look;
static const shape_look shapes[SF_GRAIN_SHAPE_COUNT] = {
    {SF_MARKER_DISK, "disks"},         {SF_MARKER_TRIANGLE, "triangles"},
    {SF_MARKER_SQUARE, "squares"},     {SF_MARKER_PENTAGON, "pentagons"},
    {SF_MARKER_HEXAGON, "hexagons"},   {SF_MARKER_DIAMOND, "heptagons"},
    {SF_MARKER_STAR, "octagons"},      {SF_MARKER_DOWN, "polygons"},
};

/* Colours (styles 1-7 of sf_plot_series, black is the disk's) of the polygons, one row per
 * shape from the triangle on, one column per size rule in the order of SF_SIZE_MATCHES. The
 * same area (the paper's rule) gives each shape its own colour; every column holds each colour
 * once (a figure of one rule tells the shapes apart by colour too) and so does every row (a
 * figure comparing the rules of one shape): colour = 1 + (shape + shift of the rule) mod 7. */
static const int rule_shift[SF_MATCH_COUNT] = {0, 4, 5, 2, 1};
/* Fit lines (PLplot line styles): solid for the same area, a dash pattern per other rule; the
 * short dashes (2) stay for lines that only join points. */
static const int rule_line[SF_MATCH_COUNT] = {1, 3, 4, 5, 6};
static const char *const rule_words[SF_MATCH_COUNT] = {
    "same area", "same circumradius", "same perimeter", "side = d", "same apothem"};

sf_look sf_look_of(int shape, int rule)
{
    sf_look l;
    memset(&l, 0, sizeof l);
    const bool known = shape >= 0 && shape < SF_GRAIN_SHAPE_COUNT;
    const bool rule_known = rule >= 0 && rule < SF_MATCH_COUNT;
    if (!known) {
        /* Outside the table: grey, the down triangle, a solid line. */
        l.style = 7;
        l.marker = SF_MARKER_DOWN;
        l.line = 1;
        l.shape_label = "other grains";
        l.rule_label = "";
        snprintf(l.label, sizeof l.label, "other grains");
        return l;
    }
    l.marker = shapes[shape].marker;
    l.shape_label = shapes[shape].plural;
    l.rule_label = "";
    if (shape == SF_GRAIN_DISK) {
        /* Every rule gives the disk itself: one look. */
        l.style = 0;
        l.line = 1;
        snprintf(l.label, sizeof l.label, "disks");
        return l;
    }
    const int r = rule_known ? rule : SF_MATCH_AREA;
    l.style = 1 + (shape - 1 + rule_shift[r]) % 7;
    l.line = rule_line[r];
    l.rule_label = rule_words[r];
    snprintf(l.label, sizeof l.label, "%s, %s", shapes[shape].plural, rule_words[r]);
    return l;
}

int sf_look_find(const char *shape, const char *rule, sf_look *out)
{
    int s = -1, r = SF_MATCH_AREA;
    for (int i = 0; shape && sf_grain_shape_names[i]; i++)
        if (strcmp(shape, sf_grain_shape_names[i]) == 0)
            s = i;
    bool rule_ok = !rule || !rule[0];
    for (int i = 0; rule && sf_size_match_names[i]; i++)
        if (strcmp(rule, sf_size_match_names[i]) == 0) {
            r = i;
            rule_ok = true;
        }
    *out = sf_look_of(s, r);
    return s >= 0 && rule_ok ? SF_OK : SF_ERR_INVALID;
}

void sf_look_apply(const sf_look *l, sf_plot_series *s)
{
    s->style = l->style;
    s->marker = l->marker;
    s->line = l->line;
}

bool sf_look_same(const sf_look *a, const sf_look *b)
{
    return a->style == b->style && a->marker == b->marker && a->line == b->line;
}
