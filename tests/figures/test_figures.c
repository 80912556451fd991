/* Figures layer: CSV tables, curve pages, field averages and maps, PNG checks, montages. */
#include <cairo.h>
#include <math.h>
#include <setjmp.h>
#include <stdbool.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <dirent.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "siloflow/status.h"
#include "siloflow/figures.h"

static char tmpdir[256];

static const char *tmp(const char *name)
{
    static char buf[8][512];
    static int k = 0;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", tmpdir, name);
    return buf[k];
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

static long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

static int setup(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/sf_test_figures_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
    return system(cmd) == 0 ? 0 : -1;
}

/* ---- tables ---------------------------------------------------------------------------------- */

static void table_reads_quotes_and_numbers(void **state)
{
    (void)state;
    const char *p = tmp("t.csv");
    write_text(p, "shape,note,aperture\r\ndisk,\"a, \"\"quoted\"\" cell\",6\n\ntriangle,,7.5\n");
    sf_table *t = NULL;
    char msg[256];
    assert_int_equal(sf_table_read(p, &t, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_table_rows(t), 2);
    assert_int_equal(sf_table_cols(t), 3);
    assert_string_equal(sf_table_text_by(t, 0, "note"), "a, \"quoted\" cell");
    assert_true(sf_table_num_by(t, 1, "aperture") == 7.5);
    assert_true(isnan(sf_table_num_by(t, 1, "note")));
    assert_true(isnan(sf_table_num_by(t, 0, "shape")));
    assert_true(isnan(sf_table_num_by(t, 0, "missing")));
    assert_int_equal(sf_table_find(t, "missing"), -1);

    /* Written back and read again, the cells are the same. */
    const char *q = tmp("t2.csv");
    assert_int_equal(sf_table_write(t, q, msg, sizeof msg), SF_OK);
    sf_table *u = NULL;
    assert_int_equal(sf_table_read(q, &u, msg, sizeof msg), SF_OK);
    for (int r = 0; r < 2; r++)
        for (int c = 0; c < 3; c++)
            assert_string_equal(sf_table_cell(t, r, c), sf_table_cell(u, r, c));
    sf_table_free(u);

    /* The file honours the umask as any file the user creates (0666 less the mask). */
    mode_t old = umask(022);
    const char *m = tmp("t3.csv");
    int rc = sf_table_write(t, m, msg, sizeof msg);
    umask(old);
    assert_int_equal(rc, SF_OK);
    struct stat st;
    assert_int_equal(stat(m, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0644);
    sf_table_free(t);
}

static void table_errors_name_the_line(void **state)
{
    (void)state;
    const char *p = tmp("bad.csv");
    write_text(p, "a,b\n1,2\n3\n");
    sf_table *t = NULL;
    char msg[256] = "";
    assert_int_equal(sf_table_read(p, &t, msg, sizeof msg), SF_ERR_IO);
    assert_null(t);
    assert_non_null(strstr(msg, ":3:"));
    assert_int_equal(sf_table_read(tmp("absent.csv"), &t, msg, sizeof msg), SF_ERR_IO);
    write_text(p, "a,b\n\"open,2\n");
    assert_int_equal(sf_table_read(p, &t, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "unterminated"));
}

static void table_append_matches_columns_by_name(void **state)
{
    (void)state;
    const char *ca[] = {"x", "y"}, *cb[] = {"y", "z", "x"};
    sf_table *a = NULL, *b = NULL;
    assert_int_equal(sf_table_create(2, ca, &a), SF_OK);
    assert_int_equal(sf_table_create(3, cb, &b), SF_OK);
    const char *row[] = {"2", "3", "1"};
    assert_int_equal(sf_table_add_row(b, row), SF_OK);
    assert_int_equal(sf_table_append(a, b), SF_OK);
    assert_int_equal(sf_table_rows(a), 1);
    assert_string_equal(sf_table_text_by(a, 0, "x"), "1");
    assert_string_equal(sf_table_text_by(a, 0, "y"), "2");
    sf_table_free(a);
    sf_table_free(b);
}

/* ---- PNG checks ------------------------------------------------------------------------------ */

static void write_png(const char *path, int w, int h, bool blank)
{
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
    cairo_t *cr = cairo_create(s);
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    if (!blank) {
        for (int i = 0; i < 10; i++) {
            cairo_set_source_rgb(cr, 0.1 * i, 0.5, 1.0 - 0.1 * i);
            cairo_rectangle(cr, i * w / 10.0, 0, w / 10.0, h / 2.0);
            cairo_fill(cr);
        }
    }
    cairo_destroy(cr);
    assert_int_equal(cairo_surface_write_to_png(s, path), CAIRO_STATUS_SUCCESS);
    cairo_surface_destroy(s);
}

static void png_inspect_tells_blank_from_drawn(void **state)
{
    (void)state;
    sf_png_info in;
    char msg[256];
    write_png(tmp("blank.png"), 64, 48, true);
    assert_int_equal(sf_png_inspect(tmp("blank.png"), &in, msg, sizeof msg), SF_OK);
    assert_int_equal(in.width, 64);
    assert_int_equal(in.height, 48);
    assert_int_equal(in.distinct_colors, 1);
    assert_true(in.nonwhite_fraction == 0.0);
    write_png(tmp("drawn.png"), 64, 48, false);
    assert_int_equal(sf_png_inspect(tmp("drawn.png"), &in, msg, sizeof msg), SF_OK);
    assert_true(in.distinct_colors >= 10);
    assert_true(fabs(in.nonwhite_fraction - 0.5) < 0.05);
    write_text(tmp("fake.png"), "not a png at all");
    assert_int_equal(sf_png_inspect(tmp("fake.png"), &in, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "signature"));
}

/* A figure is valid when it is a PNG of the page size whose pixels are not all alike. */
static void assert_figure_png(const char *path, int w, int h)
{
    sf_png_info in;
    char msg[256];
    assert_int_equal(sf_png_inspect(path, &in, msg, sizeof msg), SF_OK);
    assert_int_equal(in.width, w);
    assert_int_equal(in.height, h);
    assert_true(in.distinct_colors > 20);
    assert_true(in.nonwhite_fraction > 0.01);
    assert_true(in.nonwhite_fraction < 0.9);
}

static void assert_prefix(const char *path, const char *prefix, long min_size)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    char buf[64] = "";
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = '\0';
    assert_non_null(strstr(buf, prefix));
    assert_true(file_size(path) > min_size);
}

/* ---- curves ------------------------------------------------------------------------------------ */

static void curves_draw_png_pdf_svg(void **state)
{
    (void)state;
    double D[6] = {5, 6, 7, 8, 9, 10}, q[2][6], e[2][6];
    const double C[2] = {0.92, 0.70}, k[2] = {2.01, 2.30}, scale = 0.01 * sqrt(9.81);
    sf_plot_series s[2];
    for (int j = 0; j < 2; j++) {
        for (int i = 0; i < 6; i++) {
            q[j][i] = C[j] * scale * pow(D[i] - k[j], 1.5);
            e[j][i] = 0.03 * q[j][i];
        }
        memset(&s[j], 0, sizeof s[j]);
        s[j].label = j ? "triangles" : "disks";
        s[j].n = 6;
        s[j].x = D;
        s[j].y = q[j];
        s[j].yerr = e[j];
        s[j].style = j;
        s[j].has_fit = true;
        s[j].fit_scale = C[j] * scale;
        s[j].fit_shift = k[j];
        s[j].fit_exponent = 1.5;
        s[j].fit_x0 = 4.5;
        s[j].fit_x1 = 10.5;
    }
    sf_plot_panel p = {"panel", "D/d", "Q (kg/s)", 2, s, NAN, NAN, NAN, NAN, true, "note", NULL, NULL,
                       false};
    char msg[256];
    sf_page page = {SF_PLOT_PNG, 800, 600, 1, 1, "title", 0};
    assert_int_equal(sf_plot_curves(tmp("c.png"), &page, &p, 1, msg, sizeof msg), SF_OK);
    assert_figure_png(tmp("c.png"), 800, 600);
    page.format = SF_PLOT_PDF;
    assert_int_equal(sf_plot_curves(tmp("c.pdf"), &page, &p, 1, msg, sizeof msg), SF_OK);
    assert_prefix(tmp("c.pdf"), "%PDF", 2000);
    page.format = SF_PLOT_SVG;
    assert_int_equal(sf_plot_curves(tmp("c.svg"), &page, &p, 1, msg, sizeof msg), SF_OK);
    assert_prefix(tmp("c.svg"), "<?xml", 2000);

    /* Several panels, one of them empty with its note. */
    sf_plot_panel ps[3] = {p, p, p};
    ps[2].series_count = 0;
    sf_page grid = {SF_PLOT_PNG, 900, 500, 2, 2, NULL, 0.7};
    assert_int_equal(sf_plot_curves(tmp("g.png"), &grid, ps, 3, msg, sizeof msg), SF_OK);
    assert_figure_png(tmp("g.png"), 900, 500);
}

/* The x positions (SVG units) of the crosses (×) of an SVG written by PLplot, in the order
 * drawn. */
static int svg_cross_x(const char *path, double *x, int cap)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char text[1 << 21];
    const size_t n = fread(text, 1, sizeof text - 1, f);
    fclose(f);
    text[n] = '\0';
    int k = 0;
    for (char *p = text; k < cap && (p = strstr(p, "<text")) != NULL; p++) {
        char *end = strstr(p, "</text>");
        assert_non_null(end);
        const char *m = strstr(p, "matrix(");
        /* PLplot writes characters as entities: U+00D7 is the cross */
        const char *cross = strstr(p, "&#xd7;") ? strstr(p, "&#xd7;") : strstr(p, "&#xD7;");
        double a, b, c, d, e, g;
        if (m && m < end && cross && cross < end &&
            sscanf(m + 7, "%lf %lf %lf %lf %lf %lf", &a, &b, &c, &d, &e, &g) == 6)
            x[k++] = e;
        p = end;
    }
    return k;
}

/* Four curves that all clogged at D = 5 and at D = 6: the two groups of crosses stay apart,
 * each group nearer to itself than to the other, and no two crosses of a group coincide. */
static void clogged_groups_stay_apart(void **state)
{
    (void)state;
    static const double px[2] = {8, 10}, py[2] = {0.3, 0.5}, cx[2] = {5, 6};
    sf_plot_series s[4];
    for (int j = 0; j < 4; j++) {
        memset(&s[j], 0, sizeof s[j]);
        s[j].label = (const char *[]){"a", "b", "c", "d"}[j];
        s[j].n = 2;
        s[j].x = px;
        s[j].y = py;
        s[j].style = j + 1;
        s[j].clogged_n = 2;
        s[j].clogged_x = cx;
    }
    sf_plot_panel p = {"panel", "D/d", "Q (kg/s)", 4, s, 4, 13, NAN, NAN, true, NULL, NULL, NULL,
                       false};
    char msg[256];
    sf_page page = {SF_PLOT_SVG, 1000, 750, 1, 1, NULL, 0};
    assert_int_equal(sf_plot_curves(tmp("groups.svg"), &page, &p, 1, msg, sizeof msg), SF_OK);
    double x[64];
    /* The plot's 8 crosses, then the legend's. */
    assert_true(svg_cross_x(tmp("groups.svg"), x, 64) >= 8);
    double max5 = -HUGE_VAL, min6 = HUGE_VAL, min5 = HUGE_VAL, max6 = -HUGE_VAL;
    for (int j = 0; j < 4; j++) { /* each series draws its cross at 5, then at 6 */
        max5 = fmax(max5, x[2 * j]);
        min5 = fmin(min5, x[2 * j]);
        min6 = fmin(min6, x[2 * j + 1]);
        max6 = fmax(max6, x[2 * j + 1]);
    }
    const double step = (max5 - min5) / 3; /* the spacing inside a group */
    if (!(min6 - max5 > 1.5 * step))
        fail_msg("the groups at D = 5 (%.1f to %.1f) and D = 6 (%.1f to %.1f) run together "
                 "(spacing %.1f)", min5, max5, min6, max6, step);
    assert_true(step > 1.0);
    assert_true(fabs((max6 - min6) / 3 - step) < 0.01 * step);
}

static void curves_reject_bad_pages(void **state)
{
    (void)state;
    double x[1] = {1}, y[1] = {1};
    sf_plot_series s = {.label = "a", .n = 1, .x = x, .y = y};
    sf_plot_panel p = {NULL, "x", "y", 1, &s, NAN, NAN, NAN, NAN, false, NULL, NULL, NULL, false};
    char msg[256] = "";
    sf_page page = {SF_PLOT_PNG, 50, 600, 1, 1, NULL, 0};
    assert_int_equal(sf_plot_curves(tmp("x.png"), &page, &p, 1, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "page size"));
    page.width = 400;
    assert_int_equal(sf_plot_curves(tmp("x.png"), &page, &p, 2, msg, sizeof msg), SF_ERR_INVALID);
    assert_int_equal(sf_plot_curves("/nonexistent-dir/x.png", &page, &p, 1, msg, sizeof msg),
                     SF_ERR_IO);
    assert_non_null(strstr(msg, "cannot write"));
    s.x = NULL;
    assert_int_equal(sf_plot_curves(tmp("x.png"), &page, &p, 1, msg, sizeof msg), SF_ERR_INVALID);
}

/* Geometric sizes P(s) = (1 - q) q^(s - 1) for five shapes (one look each), their n_s on a
 * semi-log panel: log bins, an empty bin and an error bar reaching below zero included. */
static void size_distributions_semilog(void **state)
{
    (void)state;
    enum { shapes = 5, n = 3000, bins = 10 };
    const char *const names[shapes] = {"disk", "triangle", "square", "pentagon", "hexagon"};
    double e[bins + 1];
    assert_int_equal(sf_size_edges(1.0, 400.0, bins, true, e), SF_OK);
    sf_size_bin b[shapes][bins];
    sf_size_curve c[shapes];
    uint64_t seed = 99;
    double *s = malloc(n * sizeof *s);
    assert_non_null(s);
    for (int k = 0; k < shapes; k++) {
        const double q = 0.80 + 0.035 * k;
        for (int i = 0; i < n; i++) {
            seed = seed * 6364136223846793005ull + 1442695040888963407ull;
            const double u = ((double)(seed >> 11) + 0.5) * 0x1.0p-53;
            s[i] = 1.0 + floor(log(u) / log(q));
        }
        assert_int_equal(sf_size_distribution(s, NULL, n, e, bins, b[k], NULL), SF_OK);
        c[k] = (sf_size_curve){.label = names[k], .style = k, .bins = b[k], .bin_count = bins};
    }
    free(s);
    /* at least one bin is empty (left out: no logarithm) */
    int empty = 0;
    for (int j = 0; j < bins; j++)
        empty += b[0][j].count == 0;
    assert_true(empty > 0);
    /* a bin of one event: its error bar reaches nearly to zero (and does not stretch the axis) */
    const double one[] = {1, 1, 1, 2, 3, 4, 9};
    sf_size_bin lone[4];
    assert_int_equal(sf_size_distribution(one, NULL, 7, (const double[]){1, 2, 4, 8, 16}, 4, lone,
                                          NULL),
                     SF_OK);
    assert_int_equal(lone[3].count, 1);
    assert_true(lone[3].n_s - lone[3].n_s_se < 0.1 * lone[3].n_s);
    c[shapes - 1].bins = lone;
    c[shapes - 1].bin_count = 4;
    sf_plot_panel p = {.title = "n_s at D = 4", .xmin = NAN, .xmax = NAN, .ymin = NAN,
                       .ymax = NAN, .legend = true};
    char msg[256];
    sf_page page = {SF_PLOT_PNG, 800, 600, 1, 1, NULL, 0};
    assert_int_equal(sf_plot_size_distributions(tmp("ns.png"), &page, &p, c, shapes, msg,
                                                sizeof msg),
                     SF_OK);
    assert_figure_png(tmp("ns.png"), 800, 600);
    page.format = SF_PLOT_SVG;
    assert_int_equal(sf_plot_size_distributions(tmp("ns.svg"), &page, &p, c, shapes, msg,
                                                sizeof msg),
                     SF_OK);
    assert_prefix(tmp("ns.svg"), "<?xml", 2000);
    /* a curve claiming bins it does not have */
    c[1].bins = NULL;
    page.format = SF_PLOT_PNG;
    assert_int_equal(sf_plot_size_distributions(tmp("bad.png"), &page, &p, c, shapes, msg,
                                                sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "size distribution 1"));
    struct stat st;
    assert_int_not_equal(stat(tmp("bad.png"), &st), 0);
}

/* Whether some pixel of a PNG has exactly this colour. */
static bool png_has_rgb(const char *path, int r, int g, int b)
{
    cairo_surface_t *img = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
    cairo_surface_flush(img);
    const unsigned char *px = cairo_image_surface_get_data(img);
    const int w = cairo_image_surface_get_width(img), h = cairo_image_surface_get_height(img);
    const int stride = cairo_image_surface_get_stride(img);
    bool found = false;
    for (int y = 0; y < h && !found; y++)
        for (int x = 0; x < w && !found; x++) {
            const uint32_t v = *(const uint32_t *)(px + (size_t)y * (size_t)stride + 4 * (size_t)x);
            found = (int)((v >> 16) & 255) == r && (int)((v >> 8) & 255) == g && (int)(v & 255) == b;
        }
    cairo_surface_destroy(img);
    return found;
}

/* Box plots: a page of two panels in PNG and SVG, an empty box named, bad boxes refused. */
static void box_plots(void **state)
{
    (void)state;
    enum { n = 200 };
    double a[n], b[n];
    uint64_t seed = 7;
    for (int i = 0; i < n; i++) {
        seed = seed * 6364136223846793005ull + 1442695040888963407ull;
        const double u = ((double)(seed >> 11) + 0.5) * 0x1.0p-53;
        a[i] = 1.0 + u;                /* uniform on [1, 2] */
        b[i] = -log(u);                /* exponential: a long tail with outliers */
    }
    b[0] = NAN;
    sf_box_summary sb;
    assert_int_equal(sf_box_summary_of(b, n, &sb), SF_OK);
    assert_true(sb.outliers > 0);
    const sf_box boxes[3] = {{"uniform", 0, a, n}, {"exponential", 1, b, n}, {"empty", 2, NULL, 0}};
    const sf_box_panel panels[2] = {
        {"(a) three samples", "value", 3, boxes, NAN, NAN, "a note"},
        {"(b) one", "value", 1, boxes + 1, NAN, NAN, NULL},
    };
    char msg[256];
    sf_page page = {SF_PLOT_PNG, 1000, 500, 2, 1, "boxes", 0};
    assert_int_equal(sf_plot_boxes(tmp("box.png"), &page, panels, 2, msg, sizeof msg), SF_OK);
    assert_figure_png(tmp("box.png"), 1000, 500);
    page.format = SF_PLOT_SVG;
    assert_int_equal(sf_plot_boxes(tmp("box.svg"), &page, panels, 2, msg, sizeof msg), SF_OK);
    assert_prefix(tmp("box.svg"), "<?xml", 2000);
    /* the box colours are in the picture: vermillion (style 1) is there, blue (2) is not */
    page.format = SF_PLOT_PNG;
    const sf_box_panel one = {NULL, "value", 1, boxes + 1, NAN, NAN, NULL};
    assert_int_equal(sf_plot_boxes(tmp("box1.png"), &page, &one, 1, msg, sizeof msg), SF_OK);
    assert_true(png_has_rgb(tmp("box1.png"), 213, 94, 0));
    assert_false(png_has_rgb(tmp("box1.png"), 0, 114, 178));
    /* a box claiming values it does not have, and a panel without boxes */
    sf_box bad = {"bad", 0, NULL, 3};
    const sf_box_panel badp = {NULL, NULL, 1, &bad, NAN, NAN, NULL};
    assert_int_equal(sf_plot_boxes(tmp("bad_box.png"), &page, &badp, 1, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "box 0"));
    const sf_box_panel nob = {NULL, NULL, 0, NULL, NAN, NAN, NULL};
    assert_int_equal(sf_plot_boxes(tmp("bad_box.png"), &page, &nob, 1, msg, sizeof msg),
                     SF_ERR_INVALID);
    struct stat st;
    assert_int_not_equal(stat(tmp("bad_box.png"), &st), 0);
}

/* ---- fields ------------------------------------------------------------------------------------ */

/* A 4 x 3 grid whose cell (i, j) holds base + i + 10 j, with `samples` per cell (0 for the
 * top-right cell). */
static void write_fields(const char *path, double base, int samples)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "x,y,phi,vx,vy,kt,kr,samples\n");
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 4; i++) {
            double v = base + i + 10 * j;
            if (i == 3 && j == 2)
                fprintf(f, "%g,%g,%g,,,,,0\n", -1.5 + i, 0.5 + j, 0.0);
            else
                fprintf(f, "%g,%g,%g,%g,%g,%g,%g,%d\n", -1.5 + i, 0.5 + j, v / 100, v, -v,
                        2 * v, 3 * v, samples);
        }
    fclose(f);
}

static void field_average_weights_by_samples(void **state)
{
    (void)state;
    write_fields(tmp("f1.csv"), 0, 1);
    write_fields(tmp("f2.csv"), 100, 3);
    const char *paths[2] = {tmp("f1.csv"), tmp("f2.csv")};
    sf_field_grid g;
    char msg[256];
    assert_int_equal(sf_field_average(paths, 2, SF_FIELD_VX, &g, msg, sizeof msg), SF_OK);
    assert_int_equal(g.nx, 4);
    assert_int_equal(g.ny, 3);
    assert_true(fabs(g.cell - 1.0) < 1e-12);
    assert_true(fabs(g.x0 + 1.5) < 1e-12 && fabs(g.y0 - 0.5) < 1e-12);
    for (int j = 0; j < 3; j++)
        for (int i = 0; i < 4; i++) {
            double v = g.values[j * 4 + i];
            if (i == 3 && j == 2) {
                assert_true(isnan(v));
                continue;
            }
            /* (1 * a + 3 * (a + 100)) / 4 */
            double a = i + 10 * j;
            assert_true(fabs(v - (a + 75.0)) < 1e-9);
        }
    sf_field_grid_free(&g);
    /* phi: plain mean over the files, and the empty cell keeps its 0. */
    assert_int_equal(sf_field_average(paths, 2, SF_FIELD_PHI, &g, msg, sizeof msg), SF_OK);
    assert_true(fabs(g.values[0] - 0.5) < 1e-12);
    assert_true(g.values[2 * 4 + 3] == 0.0);
    sf_field_grid_free(&g);

    /* Grids that differ are refused. */
    write_text(tmp("f3.csv"), "x,y,phi,vx,vy,kt,kr,samples\n0.5,0.5,0.1,0,0,0,0,1\n");
    const char *bad[2] = {tmp("f1.csv"), tmp("f3.csv")};
    assert_int_equal(sf_field_average(bad, 2, SF_FIELD_VX, &g, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "differs"));
    write_text(tmp("f4.csv"), "x,y,phi\n0.5,0.5,0.1\n");
    const char *nosamples[1] = {tmp("f4.csv")};
    assert_int_equal(sf_field_average(nosamples, 1, SF_FIELD_VX, &g, msg, sizeof msg), SF_ERR_IO);
}

/* Rows [top, bottom] of the rightmost block of columns holding coloured (not grey) pixels: the
 * colour bar of a one-panel field page. */
static void bar_rows(const char *path, int *top, int *bottom, int *right)
{
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    cairo_surface_flush(s);
    const int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char *data = cairo_image_surface_get_data(s);
    int x1 = -1, x0 = -1;
    for (int x = w - 1; x >= 0; x--) {
        int n = 0;
        for (int y = 0; y < h; y++) {
            uint32_t v;
            memcpy(&v, data + (long)y * stride + 4L * x, 4);
            int r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
            int hi = r > g ? (r > b ? r : b) : (g > b ? g : b);
            int lo = r < g ? (r < b ? r : b) : (g < b ? g : b);
            n += hi - lo > 60;
        }
        if (n > 10 && x1 < 0)
            x1 = x;
        if (n <= 10 && x1 >= 0) {
            x0 = x + 1;
            break;
        }
    }
    assert_true(x1 > 0 && x0 > 0 && x0 <= x1);
    if (right)
        *right = x1;
    *top = h;
    *bottom = -1;
    for (int y = 0; y < h; y++)
        for (int x = x0; x <= x1; x++) {
            uint32_t v;
            memcpy(&v, data + (long)y * stride + 4L * x, 4);
            int r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
            int hi = r > g ? (r > b ? r : b) : (g > b ? g : b);
            int lo = r < g ? (r < b ? r : b) : (g < b ? g : b);
            if (hi - lo > 60) {
                *top = y < *top ? y : *top;
                *bottom = y > *bottom ? y : *bottom;
            }
        }
    cairo_surface_destroy(s);
}

/* A colour bar of small numbers (rotational energies of 0.01 J) stands where one of large
 * numbers does, its ticks as plain numbers: PLplot's "(x10^-2)" over the top tick would shift it
 * down beside its map. */
static void field_bar_of_small_numbers_stays_in_place(void **state)
{
    (void)state;
    int top[2], bottom[2];
    for (int k = 0; k < 2; k++) {
        const double scale = k == 0 ? 1.0 : 0.01;
        sf_field_grid g = {20, 30, -9.5, 0.5, 1.0, malloc(600 * sizeof(double))};
        assert_non_null(g.values);
        for (int j = 0; j < 30; j++)
            for (int i = 0; i < 20; i++)
                g.values[j * 20 + i] = scale * (0.1 + 0.3 * exp(-(fabs(i - 9.5) + j) / 8.0));
        sf_field_panel p = {"map", "kr (J)", &g, NAN, NAN, false, 20, 10, NAN, NAN};
        sf_page page = {SF_PLOT_PNG, 500, 500, 1, 1, "bar", 0};
        char msg[256], name[32];
        snprintf(name, sizeof name, "bar%d.png", k);
        assert_int_equal(sf_plot_fields(tmp(name), &page, &p, 1, msg, sizeof msg), SF_OK);
        bar_rows(tmp(name), &top[k], &bottom[k], NULL);
        free(g.values);
    }
    if (abs(top[0] - top[1]) > 2 || abs(bottom[0] - bottom[1]) > 2)
        fail_msg("colour bar rows %d..%d for values near 0.3, %d..%d near 0.003", top[0],
                 bottom[0], top[1], bottom[1]);
    assert_true(bottom[0] - top[0] > 100);
}

static void field_maps_draw(void **state)
{
    (void)state;
    /* A silo-like grid: 20 x 50 cells above the base, a dilated fast region over the outlet. */
    FILE *f = fopen(tmp("silo.csv"), "w");
    assert_non_null(f);
    fprintf(f, "x,y,phi,vx,vy,kt,kr,samples\n");
    for (int j = 0; j < 50; j++)
        for (int i = 0; i < 20; i++) {
            double x = -9.5 + i, y = 0.5 + j, r = sqrt(x * x + y * y);
            fprintf(f, "%g,%g,%g,%g,%g,%g,%g,%d\n", x, y, 0.82 - 0.3 * exp(-r / 5),
                    -x / (r + 1) * exp(-r / 6), -2 * exp(-r / 6), 0.01 * exp(-r / 5),
                    0.001 * exp(-r / 3), 50);
        }
    fclose(f);
    const char *paths[1] = {tmp("silo.csv")};
    sf_field_grid phi, vx;
    char msg[256];
    assert_int_equal(sf_field_average(paths, 1, SF_FIELD_PHI, &phi, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_field_average(paths, 1, SF_FIELD_VX, &vx, msg, sizeof msg), SF_OK);
    double lo, hi;
    const sf_field_grid *gs[1] = {&vx};
    sf_field_range(gs, 1, true, &lo, &hi);
    assert_true(lo < 0 && fabs(lo + hi) < 1e-15);
    sf_field_panel p[2] = {
        {"phi", "φ", &phi, NAN, NAN, false, 20, 10, NAN, 40},
        {"vx", "vx (m/s)", &vx, lo, hi, true, 20, 10, NAN, 40},
    };
    /* The page comes down to the height its maps fill (no bands of white above and below
     * maps narrower than their cells are tall), the same however tall the page asked for;
     * a page lower than that stays as it is. */
    sf_page page = {SF_PLOT_PNG, 900, 1600, 2, 1, "fields", 0};
    assert_int_equal(sf_plot_fields(tmp("tall.png"), &page, p, 2, msg, sizeof msg), SF_OK);
    page.height = 800;
    assert_int_equal(sf_plot_fields(tmp("m.png"), &page, p, 2, msg, sizeof msg), SF_OK);
    sf_png_info tall, fitted;
    assert_int_equal(sf_png_inspect(tmp("tall.png"), &tall, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_png_inspect(tmp("m.png"), &fitted, msg, sizeof msg), SF_OK);
    assert_true(fitted.height < 800 && fitted.height > 300);
    if (abs(tall.height - fitted.height) > 8)
        fail_msg("fitted heights %d (asked 1600) and %d (asked 800)", tall.height, fitted.height);
    assert_figure_png(tmp("m.png"), 900, fitted.height);
    page.height = 250;
    assert_int_equal(sf_plot_fields(tmp("low.png"), &page, p, 2, msg, sizeof msg), SF_OK);
    assert_figure_png(tmp("low.png"), 900, 250);
    page.height = 800;
    page.format = SF_PLOT_PDF;
    assert_int_equal(sf_plot_fields(tmp("m.pdf"), &page, p, 2, msg, sizeof msg), SF_OK);
    assert_prefix(tmp("m.pdf"), "%PDF", 2000);
    sf_field_grid_free(&phi);
    sf_field_grid_free(&vx);
}

/* ---- montage ----------------------------------------------------------------------------------- */

static void montage_places_images_side_by_side(void **state)
{
    (void)state;
    write_png(tmp("a.png"), 100, 200, false);
    write_png(tmp("b.png"), 50, 100, false);
    char a[512], b[512];
    snprintf(a, sizeof a, "%s", tmp("a.png"));
    snprintf(b, sizeof b, "%s", tmp("b.png"));
    const char *imgs[2] = {a, b}, *caps[2] = {"a", "b"};
    char msg[256];
    sf_montage_def def = {400, NULL, NULL, 0.0, NULL};
    assert_int_equal(sf_png_montage(tmp("mo.png"), imgs, caps, 2, &def, msg, sizeof msg), SF_OK);
    sf_png_info in;
    assert_int_equal(sf_png_inspect(tmp("mo.png"), &in, msg, sizeof msg), SF_OK);
    /* Both scaled to 200 px high: widths 100 and 100, three 16 px gaps. */
    assert_int_equal(in.width, 100 + 100 + 3 * 16);
    assert_int_equal(in.height, 200 + 36 + 16);
    /* Keeping the lowest 100 rows of the first image halves the common height. */
    const int keep[2] = {100, 0};
    def.keep_bottom = keep;
    assert_int_equal(sf_png_montage(tmp("mo2.png"), imgs, caps, 2, &def, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_png_inspect(tmp("mo2.png"), &in, msg, sizeof msg), SF_OK);
    assert_int_equal(in.height, 100 + 36 + 16);
    /* Keeping the left 60 columns of the first, and a colour bar of 120 px beside them. */
    const int left[2] = {60, 0};
    def.keep_left = left;
    def.bar_max = 9.9;
    def.bar_label = "speed (m/s)";
    assert_int_equal(sf_png_montage(tmp("mo4.png"), imgs, caps, 2, &def, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_png_inspect(tmp("mo4.png"), &in, msg, sizeof msg), SF_OK);
    /* Heights 100: first image 60 x 100 (scale 1), second 50 x 100 (scale 1). */
    assert_int_equal(in.width, 60 + 50 + 3 * 16 + 120);
    if (sf_pdf_montage(tmp("mo.pdf"), imgs, caps, 2, &def, msg, sizeof msg) != SF_OK)
        fail_msg("%s", msg);
    assert_prefix(tmp("mo.pdf"), "%PDF", 1000);
    const char *missing[1] = {tmp("none.png")};
    assert_int_equal(sf_png_montage(tmp("mo3.png"), missing, NULL, 1, &def, msg, sizeof msg),
                     SF_ERR_IO);
    assert_non_null(strstr(msg, "none.png"));
}

/* The looks table: one look per shape and size rule, the disk's under every rule; two
 * different conditions never share colour, marker and line; one figure of one rule tells the
 * shapes apart by colour, one figure of one shape tells the rules apart by colour and line; the
 * marker always tells the shape. */
static void looks_one_per_shape_and_rule(void **state)
{
    (void)state;
    for (int s = 0; s < SF_GRAIN_SHAPE_COUNT; s++)
        for (int r = 0; r < SF_MATCH_COUNT; r++) {
            const sf_look a = sf_look_of(s, r);
            sf_look byname;
            assert_int_equal(sf_look_find(sf_grain_shape_name(s), sf_size_match_name(r), &byname),
                             SF_OK);
            assert_true(sf_look_same(&a, &byname));
            assert_string_equal(a.label, byname.label);
            assert_true(a.style >= 0 && a.style < SF_PLOT_RAMP);
            assert_true(a.marker >= SF_MARKER_DISK && a.marker <= SF_MARKER_STAR);
            assert_true(a.line >= 1 && a.line <= 8);
            assert_true(strlen(a.label) > 3 && strstr(a.label, a.shape_label) == a.label);
            for (int t = 0; t < SF_GRAIN_SHAPE_COUNT; t++)
                for (int q = 0; q < SF_MATCH_COUNT; q++) {
                    const sf_look b = sf_look_of(t, q);
                    const bool same_grain = s == t && (r == q || s == SF_GRAIN_DISK);
                    if (same_grain != sf_look_same(&a, &b))
                        fail_msg("%s/%s and %s/%s: looks %s", sf_grain_shape_name(s),
                                 sf_size_match_name(r), sf_grain_shape_name(t),
                                 sf_size_match_name(q), same_grain ? "differ" : "are the same");
                    if (same_grain)
                        assert_string_equal(a.label, b.label);
                    else
                        assert_string_not_equal(a.label, b.label);
                    assert_true((a.marker == b.marker) == (s == t));
                    if (r == q && s != t)
                        assert_int_not_equal(a.style, b.style);
                    if (s == t && r != q && s != SF_GRAIN_DISK) {
                        assert_int_not_equal(a.style, b.style);
                        assert_int_not_equal(a.line, b.line);
                    }
                }
        }
    /* the paper's rule: each shape its own colour and a solid fit line, disks black */
    sf_look l;
    assert_int_equal(sf_look_find("triangle", NULL, &l), SF_OK);
    assert_int_equal(l.line, 1);
    assert_int_equal(sf_look_find("disk", "perimeter", &l), SF_OK);
    assert_int_equal(l.style, 0);
    assert_string_equal(l.label, "disks");
    assert_int_equal(sf_look_find("triangle", "inradius", &l), SF_OK);
    assert_string_equal(l.label, "triangles, same apothem");
    assert_int_equal(sf_look_find("heptagon", "area", &l), SF_OK);
    assert_string_equal(l.shape_label, "heptagons");
    /* names outside the table: an error and a look of their own */
    assert_int_equal(sf_look_find("ellipse", "area", &l), SF_ERR_INVALID);
    assert_string_equal(l.label, "other grains");
    assert_int_equal(sf_look_find("square", "volume", &l), SF_ERR_INVALID);
    sf_plot_series se;
    memset(&se, 0, sizeof se);
    const sf_look sq = sf_look_of(SF_GRAIN_SQUARE, SF_MATCH_SIDE);
    sf_look_apply(&sq, &se);
    assert_true(se.style == sq.style && se.marker == SF_MARKER_SQUARE && se.line == sq.line);
}

/* The montage's speed bar (0 to 9.9 m/s) has its ticks at round values, 0, 2, 4, 6 and 8: five
 * dark tick marks just right of the bar, where the speeds put them. */
static void montage_bar_ticks_are_round(void **state)
{
    (void)state;
    write_png(tmp("tick_src.png"), 200, 300, false);
    char a[512], msg[256];
    snprintf(a, sizeof a, "%s", tmp("tick_src.png"));
    const char *imgs[1] = {a}, *caps[1] = {"a"};
    sf_montage_def def = {400, NULL, NULL, 9.9, "speed (m/s)"};
    assert_int_equal(sf_png_montage(tmp("ticks.png"), imgs, caps, 1, &def, msg, sizeof msg),
                     SF_OK);
    int top, bottom, right;
    bar_rows(tmp("ticks.png"), &top, &bottom, &right);
    cairo_surface_t *s = cairo_image_surface_create_from_png(tmp("ticks.png"));
    assert_int_equal(cairo_surface_status(s), CAIRO_STATUS_SUCCESS);
    const int stride = cairo_image_surface_get_stride(s), h = cairo_image_surface_get_height(s);
    const unsigned char *data = cairo_image_surface_get_data(s);
    int rows[16], n = 0;
    bool in = false;
    for (int y = 0; y < h; y++) {
        uint32_t v;
        memcpy(&v, data + (long)y * stride + 4L * (right + 4), 4);
        /* a tick is a 1 px line, half on two rows when antialiased: grey or darker */
        const bool dark = ((v >> 16) & 255) < 190 && ((v >> 8) & 255) < 190 && (v & 255) < 190;
        if (dark && !in && n < 16)
            rows[n++] = y;
        in = dark;
    }
    cairo_surface_destroy(s);
    assert_int_equal(n, 5);
    for (int k = 0; k < 5; k++) {
        /* from the bottom (0 m/s) up, tick k at 2 k m/s */
        const double want = bottom - (bottom - top) * (2.0 * (4 - k)) / 9.9;
        if (fabs(rows[k] - want) > 3)
            fail_msg("tick %d at row %d, %g expected (bar %d..%d)", 4 - k, rows[k], want, top,
                     bottom);
    }
}

/* ---- files ------------------------------------------------------------------------------------ */

static int file_mode(const char *path)
{
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    return (int)(st.st_mode & 0777);
}

static void assert_text(const char *path, const char *want)
{
    char got[64] = "";
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    size_t n = fread(got, 1, sizeof got - 1, f);
    fclose(f);
    got[n] = '\0';
    assert_string_equal(got, want);
}

/* Every entry of a folder but . and .. (a temporary left behind would be a dot name). */
static int entries(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    for (struct dirent *e; (e = readdir(d)) != NULL;)
        n += strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0;
    closedir(d);
    return n;
}

/* A small curve page in any format, and a montage of two pictures. */
static int draw_curve_page(const char *path, sf_plot_format format, char *msg, size_t len)
{
    static const double x[3] = {5, 7, 9}, y[3] = {1, 2, 3};
    sf_plot_series se;
    memset(&se, 0, sizeof se);
    se.label = "disks";
    se.n = 3;
    se.x = x;
    se.y = y;
    sf_plot_panel p = {"panel", "D/d", "Q (kg/s)", 1, &se, NAN, NAN, NAN, NAN, true, NULL, NULL,
                       NULL, false};
    sf_page page = {format, 800, 600, 1, 1, "title", 0};
    return sf_plot_curves(path, &page, &p, 1, msg, len);
}

static int draw_montage(const char *path, bool pdf, char *msg, size_t len)
{
    char a[512];
    snprintf(a, sizeof a, "%s", tmp("atomic_src.png"));
    const char *imgs[2] = {a, a}, *caps[2] = {"a", "b"};
    sf_montage_def def = {400, NULL, NULL, 2.0, "speed (m/s)"};
    return pdf ? sf_pdf_montage(path, imgs, caps, 2, &def, msg, len)
               : sf_png_montage(path, imgs, caps, 2, &def, msg, len);
}

/* Figure files are written to a temporary beside them and renamed: they honour the umask like
 * every output, and a write that fails (here: a file size limit, as a full disk would) leaves
 * the file that was there untouched and no temporary behind. */
static void figure_files_are_atomic_and_honour_the_umask(void **state)
{
    (void)state;
    char dir[512], msg[512];
    snprintf(dir, sizeof dir, "%s", tmp("atomic"));
    assert_int_equal(mkdir(dir, 0755), 0);
    write_png(tmp("atomic_src.png"), 300, 300, false);
    const char *const ext[3] = {"png", "pdf", "svg"};
    char path[3][600], mont[2][600];
    for (int f = 0; f < 3; f++)
        snprintf(path[f], sizeof path[f], "%s/page.%s", dir, ext[f]);
    snprintf(mont[0], sizeof mont[0], "%s/montage.png", dir);
    snprintf(mont[1], sizeof mont[1], "%s/montage.pdf", dir);

    const mode_t old = umask(022);
    for (int f = 0; f < 3; f++) {
        assert_int_equal(draw_curve_page(path[f], (sf_plot_format)f, msg, sizeof msg), SF_OK);
        assert_int_equal(file_mode(path[f]), 0644);
        assert_true(file_size(path[f]) > 4096);
    }
    for (int m = 0; m < 2; m++) {
        assert_int_equal(draw_montage(mont[m], m == 1, msg, sizeof msg), SF_OK);
        assert_int_equal(file_mode(mont[m]), 0644);
        assert_true(file_size(mont[m]) > 4096);
    }
    /* the mode follows the umask (it is not a fixed one) */
    umask(077);
    assert_int_equal(draw_curve_page(path[0], SF_PLOT_PNG, msg, sizeof msg), SF_OK);
    assert_int_equal(file_mode(path[0]), 0600);
    umask(old);
    assert_int_equal(entries(dir), 5);

    /* Writes cut short at 4 KiB: every drawing fails with a message, the earlier files stay. */
    for (int f = 0; f < 3; f++)
        write_text(path[f], "earlier");
    for (int m = 0; m < 2; m++)
        write_text(mont[m], "earlier");
    fflush(NULL);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        signal(SIGXFSZ, SIG_IGN);
        struct rlimit lim = {4096, 4096};
        setrlimit(RLIMIT_FSIZE, &lim);
        int bad = 0;
        for (int f = 0; f < 3; f++) {
            msg[0] = '\0';
            if (draw_curve_page(path[f], (sf_plot_format)f, msg, sizeof msg) != SF_ERR_IO ||
                !strstr(msg, path[f]))
                bad |= 1 << f;
        }
        for (int m = 0; m < 2; m++) {
            msg[0] = '\0';
            if (draw_montage(mont[m], m == 1, msg, sizeof msg) != SF_ERR_IO ||
                !strstr(msg, mont[m]))
                bad |= 8 << m;
        }
        _exit(bad);
    }
    int status = 0;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    assert_true(WIFEXITED(status));
    if (WEXITSTATUS(status) != 0)
        fail_msg("drawings that did not fail with SF_ERR_IO and a message naming the file: "
                 "mask %d (1 png, 2 pdf, 4 svg, 8 png montage, 16 pdf montage)",
                 WEXITSTATUS(status));
    for (int f = 0; f < 3; f++)
        assert_text(path[f], "earlier");
    for (int m = 0; m < 2; m++)
        assert_text(mont[m], "earlier");
    assert_int_equal(entries(dir), 5);

    /* a folder that does not exist: an error naming the file, nothing written */
    char nowhere[600];
    snprintf(nowhere, sizeof nowhere, "%s/none/page.png", dir);
    assert_int_equal(draw_curve_page(nowhere, SF_PLOT_PNG, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, nowhere));
    assert_int_equal(entries(dir), 5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(looks_one_per_shape_and_rule),
        cmocka_unit_test(table_reads_quotes_and_numbers),
        cmocka_unit_test(table_errors_name_the_line),
        cmocka_unit_test(table_append_matches_columns_by_name),
        cmocka_unit_test(png_inspect_tells_blank_from_drawn),
        cmocka_unit_test(curves_draw_png_pdf_svg),
        cmocka_unit_test(clogged_groups_stay_apart),
        cmocka_unit_test(size_distributions_semilog),
        cmocka_unit_test(box_plots),
        cmocka_unit_test(curves_reject_bad_pages),
        cmocka_unit_test(field_average_weights_by_samples),
        cmocka_unit_test(field_maps_draw),
        cmocka_unit_test(field_bar_of_small_numbers_stays_in_place),
        cmocka_unit_test(montage_places_images_side_by_side),
        cmocka_unit_test(montage_bar_ticks_are_round),
        cmocka_unit_test(figure_files_are_atomic_and_honour_the_umask),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
