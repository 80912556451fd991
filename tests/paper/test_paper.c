#define _GNU_SOURCE /* memmem */
/* Paper layer: built-in studies, every item drawn from a synthetic study with known Beverloo
 * parameters, Table I recovering them, the provenance of each item, and the report. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cairo.h>
#include <cmocka.h>
#include <stdint.h>

#include "siloflow/status.h"
#include "siloflow/figures.h"
#include "siloflow/paper.h"
#include "siloflow/study.h"
#include "synth.h"

static char root[256];

static int setup(void **state)
{
    (void)state;
    snprintf(root, sizeof root, "/tmp/sf_test_paper_XXXXXX");
    return mkdtemp(root) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", root);
    return system(cmd) == 0 ? 0 : -1;
}

static const char *path_in(const char *dir, const char *name)
{
    static char buf[8][600];
    static int k = 0;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", dir, name);
    return buf[k];
}

static void make_dir(const char *p)
{
    assert_true(mkdir(p, 0777) == 0 || access(p, F_OK) == 0);
}

static void built_in_studies_load(void **state)
{
    (void)state;
    assert_int_equal(sf_paper_study_count(), 5);
    for (int q = 0; q < 2; q++)
        for (int i = 0; i < sf_paper_study_count(); i++) {
            const char *name = sf_paper_study_name(i);
            const char *text = sf_paper_study_ini(name, q == 1);
            assert_non_null(text);
            sf_study *st = NULL;
            char msg[4096];
            int rc = sf_study_load_string(text, name, &st, msg, sizeof msg);
            if (rc != SF_OK)
                fail_msg("%s%s: %s", q ? "quick/" : "", name, msg);
            /* The full studies use the paper's 15 realisations, the quick ones 2. */
            if (strcmp(name, "fig1") != 0)
                assert_int_equal(st->realizations, q ? 2 : 15);
            assert_true(sf_study_run_count(st) >= 3);
            sf_study_free(st);
        }
    assert_null(sf_paper_study_ini("fig4", false));
    int item = 0;
    assert_int_equal(sf_paper_item_parse("fig5", &item), SF_OK);
    assert_int_equal(item, 5);
    assert_int_equal(sf_paper_item_parse("table1", &item), SF_OK);
    assert_int_equal(item, SF_PAPER_TABLE1);
    assert_int_equal(sf_paper_item_parse("fig9", &item), SF_ERR_INVALID);
}

/* The clogging paper's studies load: full ones with the paper's setup (2000 grains, six
 * shapes, D = 1.5 ... 7 d, restarts), quick ones small; its items parse. */
static void clog_studies_load(void **state)
{
    (void)state;
    assert_int_equal(sf_clog_study_count(), 3);
    for (int q = 0; q < 2; q++)
        for (int i = 0; i < sf_clog_study_count(); i++) {
            const char *name = sf_clog_study_name(i);
            const char *text = sf_clog_study_ini(name, q == 1);
            assert_non_null(text);
            sf_study *st = NULL;
            char msg[4096];
            int rc = sf_study_load_string(text, name, &st, msg, sizeof msg);
            if (rc != SF_OK)
                fail_msg("clogging %s%s: %s", q ? "quick/" : "", name, msg);
            assert_int_equal(st->realizations, q ? 1 : 10);
            /* full: 12 apertures of 6 shapes (1 for apothem); quick: 3 of 3 (1) */
            const int shapes = strcmp(name, "apothem") == 0 ? 1 : (q ? 3 : 6);
            assert_int_equal(sf_study_run_count(st), shapes * (q ? 3 : 12) * (q ? 1 : 10));
            sf_study_free(st);
        }
    assert_null(sf_clog_study_ini("fig2", false));
    int item = 0;
    assert_int_equal(sf_clog_item_parse("fig9", &item), SF_OK);
    assert_int_equal(item, 9);
    assert_int_equal(sf_clog_item_parse("table1", &item), SF_ERR_INVALID);
    assert_null(sf_clog_item_name(10));
    assert_non_null(strstr(sf_clog_item_caption(8), "4.5"));
}

/* Reads table1.csv and checks every fitted shape against the synthetic truth. */
static void check_table1(const char *dir, double tol_sigma, double tol_abs)
{
    sf_table *t = NULL;
    char msg[256];
    assert_int_equal(sf_table_read(path_in(dir, "table1.csv"), &t, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_table_rows(t), 5);
    int count = 0;
    const sf_paper_published *pub = sf_paper_table1_published(&count);
    assert_int_equal(count, 5);
    for (int r = 0; r < 5; r++) {
        assert_string_equal(sf_table_text_by(t, r, "shape"), synth_shapes[r]);
        double C = sf_table_num_by(t, r, "C"), Ce = sf_table_num_by(t, r, "C_stderr");
        double k = sf_table_num_by(t, r, "k"), ke = sf_table_num_by(t, r, "k_stderr");
        if (!(isfinite(C) && isfinite(k) && Ce > 0 && ke > 0))
            fail_msg("%s: C = %g +- %g, k = %g +- %g (%s)", synth_shapes[r], C, Ce, k, ke,
                     sf_table_text_by(t, r, "note"));
        double tc = fmax(tol_sigma * Ce, tol_abs), tk = fmax(tol_sigma * ke, tol_abs);
        if (fabs(C - synth_C[r]) > tc || fabs(k - synth_k[r]) > tk)
            fail_msg("%s: C = %g +- %g (true %g), k = %g +- %g (true %g)", synth_shapes[r], C, Ce,
                     synth_C[r], k, ke, synth_k[r]);
        if (isfinite(pub[r].C)) {
            assert_true(fabs(sf_table_num_by(t, r, "C_paper") - pub[r].C) < 1e-9);
            assert_true(fabs(sf_table_num_by(t, r, "C_ratio") - C / pub[r].C) < 2e-3);
            assert_true(fabs(sf_table_num_by(t, r, "k_ratio") - k / pub[r].k) < 2e-3);
        } else {
            assert_string_equal(sf_table_text_by(t, r, "C_paper"), "");
            assert_string_equal(sf_table_text_by(t, r, "C_ratio"), "");
        }
    }
    /* Squares clog at D <= 6 in the synthetic study: the table says so. */
    assert_non_null(strstr(sf_table_text_by(t, 2, "note"), "clogged at 2 of 6"));
    sf_table_free(t);
}

/* Reads table1_apertures.csv: every unclogged synthetic point, beside the published curve.
 * The synthetic rates carry a relative scatter of at most `noise`. */
static void check_apertures(const char *dir, double noise)
{
    sf_table *t = NULL;
    char msg[256];
    assert_int_equal(sf_table_read(path_in(dir, "table1_apertures.csv"), &t, msg, sizeof msg),
                     SF_OK);
    int count = 0;
    const sf_paper_published *pub = sf_paper_table1_published(&count);
    /* D = 5 ... 10 for every shape in order of D, the squares' D <= 6 (every run clogged)
     * too, without a measured rate. */
    assert_int_equal(sf_table_rows(t), 5 * 6);
    int seen[5] = {0};
    for (int r = 0; r < sf_table_rows(t); r++) {
        const char *shape = sf_table_text_by(t, r, "shape");
        int s = -1;
        for (int i = 0; i < 5; i++)
            if (strcmp(shape, synth_shapes[i]) == 0)
                s = i;
        assert_true(s >= 0);
        const double D = sf_table_num_by(t, r, "aperture");
        assert_true(fabs(D - (5 + seen[s])) < 1e-12);
        seen[s]++;
        assert_int_equal((int)sf_table_num_by(t, r, "runs"), 3);
        if (s == 2 && D <= 6) {
            assert_int_equal((int)sf_table_num_by(t, r, "clogged"), 3);
            assert_string_equal(sf_table_text_by(t, r, "Q_dimless"), "");
            assert_string_equal(sf_table_text_by(t, r, "Q_dimless_stderr"), "");
            assert_string_equal(sf_table_text_by(t, r, "Q_ratio"), "");
            continue;
        }
        assert_int_equal((int)sf_table_num_by(t, r, "clogged"), 0);
        const double q = sf_table_num_by(t, r, "Q_dimless");
        const double truth = synth_C[s] * pow(D - synth_k[s], 1.5);
        if (fabs(q - truth) > (noise + 1e-4) * truth)
            fail_msg("%s D = %g: Q = %g, true %g", shape, D, q, truth);
        if (isfinite(pub[s].C)) {
            const double qp = pub[s].C * pow(D - pub[s].k, 1.5);
            assert_true(fabs(sf_table_num_by(t, r, "Q_paper") - qp) < 1e-3);
            assert_true(fabs(sf_table_num_by(t, r, "Q_ratio") - q / qp) < 2e-3);
        } else {
            assert_string_equal(sf_table_text_by(t, r, "Q_paper"), "");
            assert_string_equal(sf_table_text_by(t, r, "Q_ratio"), "");
        }
    }
    for (int i = 0; i < 5; i++)
        assert_int_equal(seen[i], 6);
    sf_table_free(t);
}

static void table1_recovers_known_parameters(void **state)
{
    (void)state;
    char msg[512], exact[300], noisy[300];
    snprintf(exact, sizeof exact, "%s/exact", root);
    snprintf(noisy, sizeof noisy, "%s/noisy", root);
    assert_int_equal(synth_study(exact, 1e-4, msg, sizeof msg), 0);
    const char *dirs[1] = {exact};
    sf_paper_item_info info;
    assert_int_equal(sf_paper_draw(SF_PAPER_TABLE1, dirs, 1, exact, NULL, &info, msg, sizeof msg),
                     SF_OK);
    /* Nearly exact rates (0.01 % scatter): the fit lands on the truth within its errors, which
     * are themselves tiny. */
    check_table1(exact, 4.0, 0.0);
    check_apertures(exact, 1e-4);

    assert_int_equal(synth_study(noisy, 0.02, msg, sizeof msg), 0);
    dirs[0] = noisy;
    assert_int_equal(sf_paper_draw(SF_PAPER_TABLE1, dirs, 1, noisy, NULL, &info, msg, sizeof msg),
                     SF_OK);
    check_table1(noisy, 4.0, 0.0);
    check_apertures(noisy, 0.02);
}

static void assert_png(const char *path)
{
    sf_png_info in;
    char msg[256];
    if (sf_png_inspect(path, &in, msg, sizeof msg) != SF_OK)
        fail_msg("%s", msg);
    assert_true(in.width >= 300 && in.height >= 200);
    assert_true(in.distinct_colors > 20);
    assert_true(in.nonwhite_fraction > 0.01);
}

/* Every curve of every item: the same condition (shape, size rule) has the same look in every
 * figure (the looks table's), two different conditions never share one; curves coloured by
 * friction keep the shape's marker and one colour per friction. */
static void check_looks(const sf_paper_item_info *infos, int count)
{
    const sf_paper_series *all[SF_PAPER_ITEM_COUNT * SF_PAPER_MAX_SERIES];
    const char *where[SF_PAPER_ITEM_COUNT * SF_PAPER_MAX_SERIES];
    int n = 0, by_rule = 0;
    for (int i = 0; i < count; i++) {
        assert_true(infos[i].series_count <= SF_PAPER_MAX_SERIES);
        for (int k = 0; k < infos[i].series_count; k++) {
            where[n] = sf_paper_item_name(infos[i].item);
            all[n++] = &infos[i].series[k];
        }
    }
    for (int a = 0; a < n; a++) {
        const sf_paper_series *x = all[a];
        sf_look lx;
        assert_int_equal(sf_look_find(x->shape, x->rule, &lx), SF_OK);
        assert_int_equal(x->marker, lx.marker);
        if (isnan(x->friction)) {
            by_rule += strcmp(x->rule, "area") != 0 && strcmp(x->shape, "disk") != 0;
            if (x->style != lx.style || x->line != lx.line)
                fail_msg("%s: %s/%s drawn in style %d line %d, the table's %d %d", where[a],
                         x->shape, x->rule, x->style, x->line, lx.style, lx.line);
        }
        for (int b = 0; b < n; b++) {
            const sf_paper_series *y = all[b];
            if (isnan(x->friction) != isnan(y->friction))
                continue;
            const bool same_shape = strcmp(x->shape, y->shape) == 0;
            if (!isnan(x->friction)) {
                if ((fabs(x->friction - y->friction) < 1e-9) != (x->style == y->style))
                    fail_msg("%s, %s: frictions %g and %g in styles %d and %d", where[a], where[b],
                             x->friction, y->friction, x->style, y->style);
                continue;
            }
            const bool same = same_shape &&
                              (strcmp(x->rule, y->rule) == 0 || strcmp(x->shape, "disk") == 0);
            const bool look = x->style == y->style && x->marker == y->marker && x->line == y->line;
            if (same != look)
                fail_msg("%s %s/%s and %s %s/%s: looks %s", where[a], x->shape, x->rule, where[b],
                         y->shape, y->rule, same ? "differ" : "are the same");
        }
    }
    /* the walk saw the figures that compare size rules (7 and 8) and those by friction (3) */
    assert_true(by_rule >= 8);
    bool friction = false;
    for (int a = 0; a < n; a++)
        friction = friction || !isnan(all[a]->friction);
    assert_true(friction);
}

static void every_item_draws_with_its_provenance(void **state)
{
    (void)state;
    char msg[512], study[300], out[300];
    snprintf(study, sizeof study, "%s/study", root);
    snprintf(out, sizeof out, "%s/out", root);
    assert_int_equal(synth_study(study, 0.01, msg, sizeof msg), 0);
    make_dir(out);
    const char *dirs[1] = {study};
    sf_paper_item_info infos[SF_PAPER_ITEM_COUNT];
    sf_paper_draw_options o = {true, true, true};
    for (int i = 0; i < SF_PAPER_ITEM_COUNT; i++) {
        int rc = sf_paper_draw(sf_paper_item_at(i), dirs, 1, out, &o, &infos[i], msg, sizeof msg);
        if (rc != SF_OK)
            fail_msg("%s: %s", sf_paper_item_name(sf_paper_item_at(i)), msg);
        if (sf_paper_item_at(i) != SF_PAPER_TABLE1) {
            char name[32];
            snprintf(name, sizeof name, "%s.png", sf_paper_item_name(sf_paper_item_at(i)));
            assert_png(path_in(out, name));
            snprintf(name, sizeof name, "%s.pdf", sf_paper_item_name(sf_paper_item_at(i)));
            assert_non_null(strstr(infos[i].files, name));
        }
    }
    /* Figure 2: five shapes at six apertures, three runs each; squares clog at two. */
    const sf_paper_item_info *f2 = &infos[2];
    assert_int_equal(f2->item, 2);
    assert_int_equal(f2->conditions, 30);
    assert_int_equal(f2->runs, 90);
    assert_int_equal(f2->clogged, 6);
    assert_int_equal(f2->seed_count, 3);
    assert_true(f2->seed_min == 1000 && f2->seed_max == 1002);
    assert_string_equal(f2->engines, "native");
    assert_string_equal(f2->versions, "0.1.0");
    assert_true(fabs(f2->run_wall_time - 90 * 1.5) < 1e-9);
    assert_non_null(strstr(f2->notes, "squares: every run clogged at 2 of 6"));
    /* Figures 4 to 6: the three unclogged disk and three triangle runs at D = 10. */
    for (int i = 4; i <= 6; i++) {
        assert_int_equal(infos[i].runs, 6);
        assert_int_equal(infos[i].clogged, 0);
    }
    /* Figure 1: one run per shape, at print quality: a PNG over 1600 px across, and a PDF of
     * vector grains (paths, no embedded picture). */
    assert_int_equal(infos[1].runs, 3);
    sf_png_info f1;
    assert_int_equal(sf_png_inspect(path_in(out, "fig1.png"), &f1, msg, sizeof msg), SF_OK);
    assert_true(f1.width >= 1600);
    FILE *pdf = fopen(path_in(out, "fig1.pdf"), "rb");
    assert_non_null(pdf);
    static char pdf_text[1 << 22];
    size_t pdf_len = fread(pdf_text, 1, sizeof pdf_text - 1, pdf);
    fclose(pdf);
    assert_true(pdf_len > 1000);
    assert_null(memmem(pdf_text, pdf_len, "/Image", 6));
    assert_non_null(strstr(infos[1].caption, "10 d"));
    /* Figure 1 has no SVG; the others do. */
    assert_non_null(strstr(infos[1].notes, "PNG and PDF only"));
    assert_non_null(strstr(infos[3].files, "fig3.svg"));

    check_looks(infos, SF_PAPER_ITEM_COUNT);
    /* Figure 7's fits of the other size rules are dashed, and its caption says so */
    assert_int_equal(infos[7].item, SF_PAPER_FIG7);
    assert_non_null(strstr(infos[7].caption, "solid for disks and the same area, one dash pattern"));
    assert_null(strstr(infos[7].caption, "Solid lines"));

    sf_paper_report_meta meta = {"0.1.0", true, 2, 12.5, "siloflow paper --quick"};
    assert_int_equal(sf_paper_report(out, infos, SF_PAPER_ITEM_COUNT, &meta, msg, sizeof msg),
                     SF_OK);
    /* Every image the report shows exists, and every figure is shown. */
    FILE *f = fopen(path_in(out, "report.html"), "r");
    assert_non_null(f);
    static char html[1 << 20];
    size_t n = fread(html, 1, sizeof html - 1, f);
    fclose(f);
    html[n] = '\0';
    int images = 0;
    for (const char *p = html; (p = strstr(p, "<img src=\"")) != NULL; p++) {
        p += strlen("<img src=\"");
        char name[64];
        size_t len = strcspn(p, "\"");
        assert_true(len < sizeof name);
        memcpy(name, p, len);
        name[len] = '\0';
        assert_true(access(path_in(out, name), R_OK) == 0);
        images++;
    }
    assert_int_equal(images, 8);
    assert_non_null(strstr(html, "<table>"));
    assert_non_null(strstr(html, "clogged: 6"));
    assert_true(access(path_in(out, "report.md"), R_OK) == 0);
}

/* Pixels near an RGB colour in the rows from `above` to `nearest` pixels above the x axis of a
 * one-panel figure (the frame's bottom line is the lowest row that is mostly dark); `above` < 0
 * counts in that fraction of the panel's height instead. */
static long colour_in_rows(const char *path, int r0, int g0, int b0, double above, int nearest)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    cairo_surface_flush(s);
    const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char *data = cairo_image_surface_get_data(s);
    int top = -1, bottom = -1;
    for (int y = 0; y < h; y++) {
        int dark = 0;
        for (int x = 0; x < w; x++) {
            uint32_t v;
            memcpy(&v, data + (long)y * stride + 4L * x, 4);
            dark += ((v >> 16) & 255) < 80 && ((v >> 8) & 255) < 80 && (v & 255) < 80;
        }
        if (dark > w / 2) {
            if (top < 0)
                top = y;
            bottom = y;
        }
    }
    assert_true(top >= 0 && bottom > top + 100);
    long count = 0;
    const int from = bottom - (int)(above < 0 ? -above * (bottom - top) : above);
    for (int y = from; y < bottom - nearest + 1; y++)
        for (int x = 0; x < w; x++) {
            uint32_t v;
            memcpy(&v, data + (long)y * stride + 4L * x, 4);
            int r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
            count += abs(r - r0) < 40 && abs(g - g0) < 40 && abs(b - b0) < 40;
        }
    cairo_surface_destroy(s);
    return count;
}

static long colour_above_axis(const char *path, int r0, int g0, int b0, double band)
{
    return colour_in_rows(path, r0, g0, b0, -band, 2);
}

/* Squares clog at D <= 6 in the synthetic study: Figure 2 marks those conditions with crosses
 * standing on the D axis (in the squares' colour), names them in its legend and caption, and
 * the same figure without those conditions has nothing of that colour there. */
static void clogged_conditions_are_marked(void **state)
{
    (void)state;
    char msg[512], study[300], bare[300], out_a[300], out_b[300], cmd[1400];
    snprintf(study, sizeof study, "%s/marks", root);
    snprintf(bare, sizeof bare, "%s/marks_bare", root);
    snprintf(out_a, sizeof out_a, "%s/marks_a", root);
    snprintf(out_b, sizeof out_b, "%s/marks_b", root);
    assert_int_equal(synth_study(study, 0.01, msg, sizeof msg), 0);
    make_dir(bare);
    make_dir(out_a);
    make_dir(out_b);
    /* The same study without the rows where every run clogged. */
    snprintf(cmd, sizeof cmd, "grep -v '^square,.*,3,3,0,0,' '%s/table.csv' > '%s/table.csv'",
             study, bare);
    assert_int_equal(system(cmd), 0);
    sf_paper_draw_options o = {true, false, false};
    sf_paper_item_info a, b;
    const char *dirs[1] = {study};
    assert_int_equal(sf_paper_draw(SF_PAPER_FIG2, dirs, 1, out_a, &o, &a, msg, sizeof msg), SF_OK);
    dirs[0] = bare;
    assert_int_equal(sf_paper_draw(SF_PAPER_FIG2, dirs, 1, out_b, &o, &b, msg, sizeof msg), SF_OK);
    /* The squares' colour (Okabe-Ito blue) in the lowest 8 % of the panel. */
    long marked = colour_above_axis(path_in(out_a, "fig2.png"), 0, 114, 178, 0.08);
    long plain = colour_above_axis(path_in(out_b, "fig2.png"), 0, 114, 178, 0.08);
    if (!(marked > 30 && plain == 0))
        fail_msg("pixels of the squares' colour above the axis: %ld with the clogged conditions, "
                 "%ld without",
                 marked, plain);
    /* On the axis: in the three rows right above its line. */
    marked = colour_in_rows(path_in(out_a, "fig2.png"), 0, 114, 178, 4, 2);
    plain = colour_in_rows(path_in(out_b, "fig2.png"), 0, 114, 178, 4, 2);
    if (!(marked > 0 && plain == 0))
        fail_msg("pixels of the squares' colour on the axis: %ld with the clogged conditions, "
                 "%ld without",
                 marked, plain);
    assert_non_null(strstr(a.caption, "every run clogged"));
    assert_null(strstr(b.caption, "every run clogged"));
    /* Squares have a fit at D = 7 ... 10; the caption names the fitted shapes only when some
     * shape has none, and here every shape has one. */
    assert_non_null(strstr(a.caption, "Solid lines: fits"));
    assert_null(strstr(a.caption, "Dashed"));
}

/* The text of an SVG written by PLplot (characters as &#xHEX; entities) as UTF-8. */
static char *svg_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char raw[1 << 22];
    size_t n = fread(raw, 1, sizeof raw - 1, f);
    fclose(f);
    raw[n] = '\0';
    char *out = malloc(n + 1);
    assert_non_null(out);
    size_t k = 0;
    for (const char *p = raw; *p;) {
        unsigned c = 0;
        int used = 0;
        if (sscanf(p, "&#x%x;%n", &c, &used) == 1 && used > 0) {
            p += used;
            if (c < 0x80) {
                out[k++] = (char)c;
            } else if (c < 0x800) {
                out[k++] = (char)(0xC0 | (c >> 6));
                out[k++] = (char)(0x80 | (c & 0x3F));
            } else {
                out[k++] = (char)(0xE0 | (c >> 12));
                out[k++] = (char)(0x80 | ((c >> 6) & 0x3F));
                out[k++] = (char)(0x80 | (c & 0x3F));
            }
        } else {
            out[k++] = *p++;
        }
    }
    out[k] = '\0';
    return out;
}

static int count_of(const char *text, const char *word)
{
    int n = 0;
    for (const char *p = text; (p = strstr(p, word)) != NULL; p += strlen(word))
        n++;
    return n;
}

/* A point measured by a single unclogged run (no error bar) is drawn with the open marker of its
 * shape at its place, never left out: here the pentagons at D = 7 of Figure 2 with two of
 * their three runs clogged. The legend and the caption say what the open marker means; the same
 * figure with three runs there has no open pentagon and says nothing of single runs. */
/* The synthetic study in dir/NAME, and in dir/NAME_one its table with two of the three runs of
 * the pentagons at D = 7 and mu = 0.5 clogged (a point from a single run). */
static void single_run_study(const char *study, const char *one)
{
    char msg[512], cmd[1400];
    assert_int_equal(synth_study(study, 0.01, msg, sizeof msg), 0);
    make_dir(one);
    snprintf(cmd, sizeof cmd,
             "sed 's/^pentagon,area,0.5,7,3,0,0,3,\\([^,]*\\),[^,]*,\\([^,]*\\),[^,]*,"
             "\\([^,]*\\),[^,]*$/pentagon,area,0.5,7,3,2,0,1,\\1,,\\2,,\\3,/' '%s/table.csv' > "
             "'%s/table.csv' && grep -q '^pentagon,area,0.5,7,3,2,0,1,' '%s/table.csv'",
             study, one, one);
    assert_int_equal(system(cmd), 0);
}

static void single_run_points_are_marked(void **state)
{
    (void)state;
    char msg[512], study[300], one[300], out_a[300], out_b[300];
    snprintf(study, sizeof study, "%s/single", root);
    snprintf(one, sizeof one, "%s/single_one", root);
    snprintf(out_a, sizeof out_a, "%s/single_a", root);
    snprintf(out_b, sizeof out_b, "%s/single_b", root);
    single_run_study(study, one);
    make_dir(out_a);
    make_dir(out_b);
    sf_paper_draw_options o = {false, false, true};
    sf_paper_item_info a, b;
    const char *dirs[1] = {one};
    assert_int_equal(sf_paper_draw(SF_PAPER_FIG2, dirs, 1, out_a, &o, &a, msg, sizeof msg), SF_OK);
    dirs[0] = study;
    assert_int_equal(sf_paper_draw(SF_PAPER_FIG2, dirs, 1, out_b, &o, &b, msg, sizeof msg), SF_OK);
    char *ta = svg_text(path_in(out_a, "fig2.svg")), *tb = svg_text(path_in(out_b, "fig2.svg"));
    /* six filled pentagons (points) and one in the legend; with the single run, one of the
     * points open */
    assert_int_equal(count_of(tb, "⬟"), 7);
    assert_int_equal(count_of(tb, "⬠"), 0);
    assert_int_equal(count_of(ta, "⬟"), 6);
    assert_int_equal(count_of(ta, "⬠"), 1);
    assert_non_null(strstr(ta, "one run only"));
    assert_null(strstr(tb, "one run only"));
    assert_non_null(strstr(a.caption, "points from a single unclogged run"));
    assert_null(strstr(b.caption, "single unclogged run"));
    /* the pentagons keep their fit over the other five apertures */
    assert_null(strstr(a.caption, "Dashed"));
    free(ta);
    free(tb);
}

/* One text item of an SVG written by PLplot: its characters, colour and place (points, y up). */
typedef struct svg_item {
    char text[64];
    char fill[8];
    double x, y;
} svg_item;

/* The text items of an SVG in the order drawn. */
static int svg_items(const char *path, svg_item *items, int cap)
{
    char *t = svg_text(path);
    int n = 0;
    for (char *p = t; n < cap && (p = strstr(p, "<text")) != NULL;) {
        char *end = strstr(p, "</text>");
        if (!end)
            break;
        *end = '\0';
        svg_item *o = &items[n++];
        memset(o, 0, sizeof *o);
        const char *f = strstr(p, "fill=\"");
        if (f)
            sscanf(f + 6, "%7[^\"]", o->fill);
        const char *m = strstr(p, "matrix(");
        double a, b, c, d;
        if (m)
            assert_int_equal(sscanf(m + 7, "%lf %lf %lf %lf %lf %lf", &a, &b, &c, &d, &o->x, &o->y),
                             6);
        size_t k = 0;
        bool tag = false;
        for (const char *q = p; *q && k + 1 < sizeof o->text; q++) {
            if (*q == '<' || *q == '>')
                tag = *q == '<';
            else if (!tag)
                o->text[k++] = *q;
        }
        o->text[k] = '\0';
        p = end + 7;
    }
    free(t);
    return n;
}

static int svg_find(const svg_item *it, int n, const char *text, int from)
{
    for (int i = from; i < n; i++)
        if (strcmp(it[i].text, text) == 0)
            return i;
    return -1;
}

/* The legend's symbol in the row of label `text`. */
static const char *legend_symbol(const svg_item *it, int n, const char *text)
{
    int i = svg_find(it, n, text, 0);
    assert_true(i >= 0);
    for (int j = 0; j < n; j++)
        if (j != i && fabs(it[j].y - it[i].y) < 0.5 && it[j].x < it[i].x)
            return it[j].text;
    fail_msg("no legend symbol beside '%s'", text);
    return "";
}

/* A condition where every run clogged and a point from one run never look alike: Figure 2 with
 * both (the squares at D = 5 and 6, the pentagons at D = 7) draws crosses in the squares'
 * colour as its lowest items, in one row, and the pentagon open, over every filled marker; its
 * legend explains the two with different symbols. */
static void clogged_and_single_marks_differ(void **state)
{
    (void)state;
    char msg[512], study[300], one[300], out[300];
    snprintf(study, sizeof study, "%s/both", root);
    snprintf(one, sizeof one, "%s/both_one", root);
    snprintf(out, sizeof out, "%s/both_out", root);
    single_run_study(study, one);
    make_dir(out);
    sf_paper_draw_options o = {false, false, true};
    sf_paper_item_info info;
    const char *dirs[1] = {one};
    assert_int_equal(sf_paper_draw(SF_PAPER_FIG2, dirs, 1, out, &o, &info, msg, sizeof msg), SF_OK);
    static svg_item it[2000];
    const int n = svg_items(path_in(out, "fig2.svg"), it, 2000);
    const char *clog = legend_symbol(it, n, "all runs clogged");
    const char *single = legend_symbol(it, n, "one run only");
    if (strcmp(clog, single) == 0)
        fail_msg("the legend shows '%s' for both all runs clogged and one run only", clog);
    /* The plot's items come before the legend's, which starts with the disks. */
    const int legend = svg_find(it, n, "disks", 0);
    assert_true(legend > 0);
    int crosses = 0, last_filled = -1, open = -1;
    double cross_y = NAN, lowest_point = HUGE_VAL;
    static const char *const filled[] = {"●", "▲", "■", "⬟", "⬢"};
    for (int i = 0; i < legend; i++) {
        if (strcmp(it[i].text, clog) == 0) {
            assert_string_equal(it[i].fill, "#0072B2"); /* the squares' colour */
            if (crosses++ > 0)
                assert_true(fabs(it[i].y - cross_y) < 0.01);
            cross_y = it[i].y;
        }
        for (int k = 0; k < 5; k++)
            if (strcmp(it[i].text, filled[k]) == 0) {
                last_filled = i;
                lowest_point = fmin(lowest_point, it[i].y);
            }
        if (strcmp(it[i].text, "⬠") == 0) {
            assert_int_equal(open, -1);
            open = i;
            lowest_point = fmin(lowest_point, it[i].y);
        }
    }
    assert_int_equal(crosses, 2);
    assert_true(cross_y < lowest_point);
    assert_true(open > last_filled);
    assert_non_null(strstr(info.caption, "Crosses on the D axis: conditions where every run "
                                         "clogged"));
    assert_non_null(strstr(info.caption, "Open markers: points from a single unclogged run"));
}

/* Runs made before snapshot_mid.csv: Figure 1 shows their pictures and says so. */
static void figure1_without_outlines_uses_the_pictures(void **state)
{
    (void)state;
    char msg[512], study[300], out[300], cmd[700];
    snprintf(study, sizeof study, "%s/old_runs", root);
    snprintf(out, sizeof out, "%s/old_runs_out", root);
    assert_int_equal(synth_study(study, 0.01, msg, sizeof msg), 0);
    make_dir(out);
    snprintf(cmd, sizeof cmd, "rm '%s'/runs/square_*/snapshot_mid.csv", study);
    assert_int_equal(system(cmd), 0);
    const char *dirs[1] = {study};
    sf_paper_item_info info;
    assert_int_equal(sf_paper_draw(SF_PAPER_FIG1, dirs, 1, out, NULL, &info, msg, sizeof msg),
                     SF_OK);
    assert_non_null(strstr(info.notes, "no snapshot_mid.csv"));
    FILE *pdf = fopen(path_in(out, "fig1.pdf"), "rb");
    assert_non_null(pdf);
    static char text[1 << 22];
    size_t n = fread(text, 1, sizeof text - 1, pdf);
    fclose(pdf);
    assert_non_null(memmem(text, n, "/Image", 6));
}

static void missing_studies_are_reported(void **state)
{
    (void)state;
    char msg[512] = "", empty[300];
    snprintf(empty, sizeof empty, "%s/empty", root);
    make_dir(empty);
    const char *dirs[1] = {empty};
    sf_paper_item_info info;
    for (int item = 1; item <= SF_PAPER_ITEM_COUNT; item++) {
        msg[0] = '\0';
        assert_int_equal(sf_paper_draw(item, dirs, 1, empty, NULL, &info, msg, sizeof msg),
                         SF_ERR_INVALID);
        assert_true(strlen(msg) > 10);
    }
    const char *none[1] = {path_in(root, "does-not-exist")};
    assert_int_equal(sf_paper_draw(2, none, 1, empty, NULL, &info, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "does-not-exist"));
    assert_int_equal(sf_paper_draw(0, dirs, 1, empty, NULL, &info, msg, sizeof msg),
                     SF_ERR_INVALID);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(built_in_studies_load),
        cmocka_unit_test(clog_studies_load),
        cmocka_unit_test(table1_recovers_known_parameters),
        cmocka_unit_test(every_item_draws_with_its_provenance),
        cmocka_unit_test(clogged_conditions_are_marked),
        cmocka_unit_test(single_run_points_are_marked),
        cmocka_unit_test(clogged_and_single_marks_differ),
        cmocka_unit_test(figure1_without_outlines_uses_the_pictures),
        cmocka_unit_test(missing_studies_are_reported),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
