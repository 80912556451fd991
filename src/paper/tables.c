/* Table I: the Beverloo fit of each shape's same-area rates at mu = 0.5 beside the published C
 * and k (table1.csv), and the measured rate at each aperture beside the published curve
 * (table1_apertures.csv). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "paper/item.h"
#include "siloflow/status.h"

static void fmt_num(char *buf, size_t len, double v, const char *fmt)
{
    if (isfinite(v))
        snprintf(buf, len, fmt, v);
    else
        buf[0] = '\0';
}

/* Writes OUT/NAME and lists it among the item's files. */
static int write_table(const sf_table *t, const char *out, const char *name,
                       sf_paper_item_info *info, char *msg, size_t len)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", out, name);
    int rc = sf_table_write(t, path, msg, len);
    if (rc == SF_OK)
        paper_append(info->files, sizeof info->files, "%s%s", info->files[0] ? " " : "", name);
    return rc;
}

/* One row of table1_apertures.csv; q and its error NAN where every run clogged. */
static int aperture_row(sf_table *by, sf_paper_published pub, double D, int runs, int clogged,
                        double q, double qe)
{
    char g[7][32];
    /* The published curve, through the analysis layer's law. */
    const double qp = isfinite(pub.C) && isfinite(pub.k) && D > pub.k
                          ? sf_beverloo_eval(pub.C, pub.k, 1.5, D)
                          : NAN;
    fmt_num(g[0], 32, D, "%g");
    snprintf(g[1], 32, "%d", runs);
    snprintf(g[2], 32, "%d", clogged);
    fmt_num(g[3], 32, q, "%.4f");
    fmt_num(g[4], 32, qe, "%.4f");
    fmt_num(g[5], 32, qp, "%.4f");
    fmt_num(g[6], 32, q / qp, "%.3f");
    const char *brow[8] = {pub.shape, g[0], g[1], g[2], g[3], g[4], g[5], g[6]};
    return sf_table_add_row(by, brow);
}

int paper_draw_table1(const paper_item *it, const paper_data *d, const char *out,
                      const sf_paper_draw_options *o, sf_paper_item_info *info, paper_used *u,
                      char *msg, size_t len)
{
    (void)o;
    static const char *const cols[] = {"shape",    "C",        "C_stderr", "k",
                                       "k_stderr", "chi2_dof", "points",   "C_paper",
                                       "k_paper",  "C_ratio",  "k_ratio",  "note"};
    /* Beside the fitted C and k (strongly correlated over a narrow range of D), the measured
     * rate at each aperture against the published curve shows where the two actually differ. */
    static const char *const by_cols[] = {"shape",     "aperture",         "runs",    "clogged",
                                          "Q_dimless", "Q_dimless_stderr", "Q_paper", "Q_ratio"};
    sf_table *t = NULL, *by = NULL;
    int rc = sf_table_create(12, cols, &t);
    if (rc == SF_OK)
        rc = sf_table_create(8, by_cols, &by);
    if (rc != SF_OK) {
        sf_table_free(t);
        paper_set_msg(msg, len, "%s: out of memory", it->rec.name);
        return rc;
    }
    int count = 0, any = 0;
    const sf_paper_published *pub = sf_paper_table1_published(&count);
    for (int i = 0; i < count; i++) {
        paper_curve cv;
        memset(&cv, 0, sizeof cv);
        snprintf(cv.label, sizeof cv.label, "%s", paper_shape_label(pub[i].shape));
        paper_gather(d, pub[i].shape, PAPER_MATCH, PAPER_FRICTION, PAPER_RATE_MASS, &cv, u);
        char note[512] = "";
        if (cv.rows == 0)
            snprintf(note, sizeof note, "no condition in the study folders");
        else if (cv.n == 0)
            snprintf(note, sizeof note, "every run clogged at all %d aperture(s)", cv.rows);
        else {
            any++;
            paper_fit_curve(&cv, note, sizeof note);
            if (cv.fitted && cv.clogged_rows > 0)
                snprintf(note, sizeof note, "every run clogged at %d of %d aperture(s)",
                         cv.clogged_rows, cv.rows);
        }
        char f[11][32];
        for (int k = 0; k < 11; k++)
            f[k][0] = '\0';
        if (cv.fitted) {
            fmt_num(f[0], 32, cv.fit.C, "%.4f");
            fmt_num(f[1], 32, cv.fit.C_stderr, "%.4f");
            fmt_num(f[2], 32, cv.fit.k, "%.4f");
            fmt_num(f[3], 32, cv.fit.k_stderr, "%.4f");
            fmt_num(f[4], 32, cv.fit.chi2_dof, "%.3f");
            snprintf(f[5], 32, "%d", cv.fit.points);
            fmt_num(f[8], 32, cv.fit.C / pub[i].C, "%.3f");
            fmt_num(f[9], 32, cv.fit.k / pub[i].k, "%.3f");
        }
        fmt_num(f[6], 32, pub[i].C, "%.2f");
        fmt_num(f[7], 32, pub[i].k, "%.2f");
        if (note[0])
            paper_append(info->notes, sizeof info->notes, "%s: %s. ", cv.label, note);
        const char *row[12] = {pub[i].shape, f[0], f[1], f[2], f[3], f[4],
                               f[5],         f[6], f[7], f[8], f[9], note};
        rc = sf_table_add_row(t, row);
        if (rc != SF_OK)
            break;
        /* Every aperture studied, in order of D: those where every run clogged too (with the
         * published rate and no measured one), so none is silently missing. */
        bool done_clog[PAPER_MAX_POINTS] = {false};
        for (int j = 0; j <= cv.n && rc == SF_OK; j++) {
            const double Dj = j < cv.n ? cv.x[j] : HUGE_VAL;
            for (;;) {
                int c = -1;
                for (int q = 0; q < cv.clogged_n; q++)
                    if (!done_clog[q] && cv.clogged_x[q] < Dj &&
                        (c < 0 || cv.clogged_x[q] < cv.clogged_x[c]))
                        c = q;
                if (c < 0 || rc != SF_OK)
                    break;
                done_clog[c] = true;
                rc = aperture_row(by, pub[i], cv.clogged_x[c], cv.clogged_runs[c],
                                  cv.clogged_runs[c], NAN, NAN);
            }
            if (j < cv.n && rc == SF_OK && isfinite(cv.dq[j]))
                rc = aperture_row(by, pub[i], cv.x[j], cv.runs[j], cv.clogged[j], cv.dq[j],
                                  cv.de[j]);
        }
        if (rc != SF_OK)
            break;
    }
    if (rc == SF_OK && any == 0) {
        paper_set_msg(msg, len, "%s: no same-area condition at friction 0.5 in the study folders",
                      it->rec.name);
        rc = SF_ERR_INVALID;
    }
    if (rc == SF_OK)
        rc = write_table(t, out, "table1.csv", info, msg, len);
    if (rc == SF_OK)
        rc = write_table(by, out, "table1_apertures.csv", info, msg, len);
    sf_table_free(t);
    sf_table_free(by);
    return rc;
}
