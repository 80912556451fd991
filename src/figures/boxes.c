/* Box plots: Tukey's boxes of several samples side by side, one colour per box. */
#include <math.h>
#include <plplot.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figures/page.h"
#include "siloflow/status.h"

/* Half the width of a box, in units of the spacing between boxes. */
static const double HALF = 0.3;

static int box_color(int style)
{
    int s = style < 0 ? -style : style;
    return SF_COL_SERIES + s % SF_SERIES_COLORS;
}

/* The y range holding every box's whiskers and outliers. */
static void box_limits(const sf_box_panel *p, double *ymin, double *ymax)
{
    double lo = HUGE_VAL, hi = -HUGE_VAL;
    for (int b = 0; b < p->box_count; b++) {
        const sf_box *bx = &p->boxes[b];
        for (int i = 0; i < bx->n; i++)
            if (isfinite(bx->values[i])) {
                lo = fmin(lo, bx->values[i]);
                hi = fmax(hi, bx->values[i]);
            }
    }
    if (!(hi >= lo)) {
        lo = 0.0;
        hi = 1.0;
    }
    double span = hi - lo;
    if (span <= 0)
        span = fabs(lo) > 0 ? 0.2 * fabs(lo) : 1.0;
    *ymin = isfinite(p->ymin) ? p->ymin : (lo >= 0 && lo < 0.3 * span ? 0.0 : lo - 0.08 * span);
    *ymax = isfinite(p->ymax) ? p->ymax : hi + 0.12 * span;
    if (!(*ymax > *ymin))
        *ymax = *ymin + 1.0;
}

static void draw_box(double x, const sf_box *bx, const sf_box_summary *s, double ts)
{
    const int col = box_color(bx->style);
    double px[5] = {x - HALF, x + HALF, x + HALF, x - HALF, x - HALF};
    double py[5] = {s->q1, s->q1, s->q3, s->q3, s->q1};
    plcol0(SF_COL_LIGHT);
    plfill(4, px, py);
    plcol0(col);
    plwidth(2.0);
    plline(5, px, py);
    /* whiskers and their caps */
    plwidth(1.5);
    const double wx[2] = {x, x}, cap[2] = {x - 0.5 * HALF, x + 0.5 * HALF};
    double wy[2] = {s->q3, s->whisker_hi};
    plline(2, wx, wy);
    wy[0] = s->q1;
    wy[1] = s->whisker_lo;
    plline(2, wx, wy);
    double cy[2] = {s->whisker_hi, s->whisker_hi};
    plline(2, cap, cy);
    cy[0] = cy[1] = s->whisker_lo;
    plline(2, cap, cy);
    /* the median */
    plcol0(SF_COL_BLACK);
    plwidth(3.0);
    const double mx[2] = {x - HALF, x + HALF}, my[2] = {s->median, s->median};
    plline(2, mx, my);
    /* the values beyond the whiskers, and the mean */
    plcol0(col);
    plwidth(1.0);
    plschr(0.0, 0.8 * ts);
    for (int i = 0; i < bx->n; i++) {
        double v = bx->values[i];
        if (isfinite(v) && (v < s->whisker_lo || v > s->whisker_hi))
            plstring(1, &x, &v, "○");
    }
    double mean = s->mean;
    plstring(1, &x, &mean, "◆");
    plschr(0.0, ts);
}

static int draw_panel(const sf_page *page, int k, const sf_box_panel *p)
{
    sf_box_summary *sum = calloc((size_t)p->box_count + 1, sizeof *sum);
    if (!sum)
        return SF_ERR_NOMEM;
    for (int b = 0; b < p->box_count; b++)
        if (sf_box_summary_of(p->boxes[b].values, (size_t)p->boxes[b].n, &sum[b]) != SF_OK) {
            free(sum);
            return SF_ERR_NOMEM;
        }
    const double ts = page->text_scale > 0 ? page->text_scale : 1.0;
    double cx, cy;
    sf_page_panel_viewport(page, k, 5.0, &cx, &cy);
    double ymin, ymax;
    box_limits(p, &ymin, &ymax);
    const double xmin = 0.4, xmax = p->box_count + 0.6;
    plwind(xmin, xmax, ymin, ymax);
    plcol0(SF_COL_BLACK);
    plwidth(1.0);
    plbox("bc", 0.0, 0, "bcnstv", 0.0, 0);
    if (p->ylabel)
        plmtex("l", 5.5, 0.5, 0.5, p->ylabel);
    if (p->title)
        plmtex("t", 1.0, 0.5, 0.5, p->title);
    for (int b = 0; b < p->box_count; b++) {
        const double x = b + 1.0, at = (x - xmin) / (xmax - xmin);
        char count[48];
        if (sum[b].n > 0) {
            draw_box(x, &p->boxes[b], &sum[b], ts);
            snprintf(count, sizeof count, "n = %zu", sum[b].n);
        } else {
            snprintf(count, sizeof count, "no data");
        }
        plcol0(SF_COL_BLACK);
        plschr(0.0, 0.85 * ts);
        if (p->boxes[b].label)
            plmtex("b", 1.5, at, 0.5, p->boxes[b].label);
        plschr(0.0, 0.75 * ts);
        plmtex("b", 3.2, at, 0.5, count);
        plschr(0.0, ts);
    }
    if (p->note) {
        plcol0(SF_COL_BLACK);
        plschr(0.0, 0.75 * ts);
        plmtex("t", -1.5, 0.98, 1.0, p->note);
        plschr(0.0, ts);
    }
    free(sum);
    return SF_OK;
}

int sf_plot_boxes(const char *path, const sf_page *page, const sf_box_panel *panels,
                  int panel_count, char *msg, size_t msg_len)
{
    if (!panels || panel_count < 1 || !page || panel_count > page->cols * page->rows) {
        sf_page_msg(msg, msg_len, "figure %s: %d box panels for a %dx%d grid", path ? path : "?",
                panel_count, page ? page->cols : 0, page ? page->rows : 0);
        return SF_ERR_INVALID;
    }
    for (int k = 0; k < panel_count; k++) {
        if (panels[k].box_count < 1 || !panels[k].boxes) {
            sf_page_msg(msg, msg_len, "figure %s: box panel %d has no boxes", path ? path : "?", k);
            return SF_ERR_INVALID;
        }
        for (int b = 0; b < panels[k].box_count; b++) {
            const sf_box *bx = &panels[k].boxes[b];
            if (bx->n < 0 || (bx->n > 0 && !bx->values)) {
                sf_page_msg(msg, msg_len, "figure %s: panel %d box %d has no values", path, k, b);
                return SF_ERR_INVALID;
            }
        }
    }
    int rc = sf_page_open(path, page, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    for (int k = 0; k < panel_count && rc == SF_OK; k++)
        rc = draw_panel(page, k, &panels[k]);
    if (rc != SF_OK) {
        sf_page_discard();
        sf_page_msg(msg, msg_len, "figure %s: out of memory", path);
        return rc;
    }
    return sf_page_close(path, msg, msg_len);
}
