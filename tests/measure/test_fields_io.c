/* Field outputs read back: fields.csv, fields.vtk, profiles.csv and the heat maps. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <cairo.h>
#include <math.h>
#include <unistd.h>

#include "siloflow/fields_io.h"
#include "siloflow/io.h"

typedef struct fixture {
    char dir[64];
    sf_fields *f;
} fixture;

/* 4 x 3 cells of 1 m; one disk wholly in cell (1, 1) moving at (0.5, -2), one straddling the
 * corner of cells (2..3, 0..1). */
static int setup(void **state)
{
    fixture *fx = calloc(1, sizeof *fx);
    snprintf(fx->dir, sizeof fx->dir, "/tmp/sf_fields_io_XXXXXX");
    if (mkdtemp(fx->dir) == NULL)
        return -1;
    sf_fields_def def = sf_default_fields_def();
    char msg[256];
    if (sf_fields_create(&def, 1.0, 0.0, 4.0, 0.0, 3.0, &fx->f, msg, sizeof msg) != SF_OK)
        return -1;
    sf_body_view b[2];
    memset(b, 0, sizeof b);
    for (int k = 0; k < 2; ++k) {
        b[k].type = SF_SHAPE_DISK;
        b[k].radius = 0.4;
        b[k].mass = 0.01;
        b[k].inertia = 0.0008;
    }
    b[0].position = (sf_vec2){1.5, 1.5};
    b[0].velocity = (sf_vec2){0.5, -2.0};
    b[1].position = (sf_vec2){3.0, 1.0};
    sf_fields_sample_bodies(fx->f, b, 2);
    *state = fx;
    return 0;
}

static int teardown(void **state)
{
    fixture *fx = *state;
    const char *names[] = {"fields.csv", "fields.vtk", "profiles.csv", "fields_phi.png",
                           "fields_vx.png"};
    for (size_t k = 0; k < sizeof names / sizeof names[0]; ++k) {
        char p[128];
        snprintf(p, sizeof p, "%s/%s", fx->dir, names[k]);
        unlink(p);
    }
    rmdir(fx->dir);
    sf_fields_destroy(fx->f);
    free(fx);
    return 0;
}

static void csv_reads_back(void **state)
{
    fixture *fx = *state;
    char path[128], msg[256], line[512];
    snprintf(path, sizeof path, "%s/fields.csv", fx->dir);
    assert_int_equal(sf_fields_write_csv(fx->f, path, msg, sizeof msg), SF_OK);
    FILE *s = fopen(path, "r");
    assert_non_null(s);
    assert_non_null(fgets(line, sizeof line, s));
    assert_string_equal(line, "x,y,phi,vx,vy,kt,kr,samples\n");
    int rows = 0;
    while (fgets(line, sizeof line, s)) {
        int i = rows % 4, j = rows / 4;
        sf_field_cell c;
        sf_fields_cell(fx->f, i, j, &c);
        char *p = line;
        double x = strtod(p, &p);
        ++p;
        double y = strtod(p, &p);
        ++p;
        double phi = strtod(p, &p);
        assert_true(x == c.x && y == c.y && phi == c.phi); /* 17 digits read back exactly */
        if (c.count == 0)
            assert_non_null(strstr(p, ",,,,,0")); /* empty averages, zero samples */
        else
            assert_true(strtod(p + 1, NULL) == c.vx);
        ++rows;
    }
    fclose(s);
    assert_int_equal(rows, 12);
}

static double get_be_double(const unsigned char *b)
{
    uint64_t u = 0;
    for (int k = 0; k < 8; ++k)
        u = (u << 8) | b[k];
    double v;
    memcpy(&v, &u, sizeof v);
    return v;
}

static void vtk_reads_back(void **state)
{
    fixture *fx = *state;
    char path[128], msg[256];
    snprintf(path, sizeof path, "%s/fields.vtk", fx->dir);
    assert_int_equal(sf_fields_write_vtk(fx->f, path, msg, sizeof msg), SF_OK);
    FILE *s = fopen(path, "rb");
    assert_non_null(s);
    static unsigned char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf, s);
    fclose(s);
    buf[n < sizeof buf ? n : sizeof buf - 1] = 0;
    assert_true(memcmp(buf, "# vtk DataFile Version 3.0\n", 27) == 0);
    assert_non_null(strstr((char *)buf, "\nBINARY\nDATASET STRUCTURED_POINTS\nDIMENSIONS 5 4 1\n"));
    assert_non_null(strstr((char *)buf, "\nORIGIN 0 0 0\nSPACING 1 1 1\nCELL_DATA 12\n"));
    /* every array in order, each followed by 12 big-endian doubles */
    const char *arrays[] = {"SCALARS phi double 1\nLOOKUP_TABLE default\n",
                            "SCALARS vx double 1\nLOOKUP_TABLE default\n",
                            "SCALARS samples double 1\nLOOKUP_TABLE default\n"};
    for (int a = 0; a < 3; ++a) {
        unsigned char *h = NULL;
        for (size_t k = 0; k + strlen(arrays[a]) < n && !h; ++k)
            if (memcmp(buf + k, arrays[a], strlen(arrays[a])) == 0)
                h = buf + k + strlen(arrays[a]);
        assert_non_null(h);
        for (int c = 0; c < 12; ++c) {
            sf_field_cell cell;
            sf_fields_cell(fx->f, c % 4, c / 4, &cell);
            double v = get_be_double(h + 8 * c);
            double want = a == 0 ? cell.phi : a == 1 ? cell.vx : (double)cell.count;
            if (isnan(want))
                assert_true(isnan(v));
            else
                assert_true(v == want);
        }
    }
    unsigned char *vec = NULL;
    const char *vh = "VECTORS velocity double\n";
    for (size_t k = 0; k + strlen(vh) < n && !vec; ++k)
        if (memcmp(buf + k, vh, strlen(vh)) == 0)
            vec = buf + k + strlen(vh);
    assert_non_null(vec);
    /* cell (1, 1) is the 6th cell: (0.5, -2, 0) */
    assert_true(get_be_double(vec + 24 * 5) == 0.5 && get_be_double(vec + 24 * 5 + 8) == -2.0);
    assert_true(vec + 24 * 12 + 1 == buf + n); /* the vectors end the file, with a newline */
}

static void profiles_csv(void **state)
{
    fixture *fx = *state;
    sf_profiles_def def = sf_default_profiles_def();
    sf_profiles *p = NULL;
    char path[128], msg[256], line[512];
    assert_int_equal(sf_profiles_create(&def, 1.0, -1.0, 1.0, &p, msg, sizeof msg), SF_OK);
    sf_outlet_fit fit;
    memset(&fit, 0, sizeof fit);
    fit.velocity_ok = 1;
    fit.v0 = 2.0;
    snprintf(path, sizeof path, "%s/profiles.csv", fx->dir);
    assert_int_equal(sf_profiles_write_csv(p, &fit, path, msg, sizeof msg), SF_OK);
    FILE *s = fopen(path, "r");
    assert_non_null(fgets(line, sizeof line, s));
    assert_string_equal(line, "x,phi,v,vx,samples,flux,exits,v_fit,phi_fit\n");
    int rows = 0;
    while (fgets(line, sizeof line, s)) {
        double x = strtod(line, NULL);
        assert_true(fabs(x - (-0.75 + 0.5 * rows)) < 1e-15);
        /* no samples: phi 0, no v, vx; no exits counted: no flux; v_fit from v0; no phi_fit */
        char want[160];
        snprintf(want, sizeof want, ",0,,,0,,0,%.17g,\n", sf_profile_velocity_model(2.0, 2.0, x));
        assert_non_null(strstr(line, want));
        ++rows;
    }
    fclose(s);
    assert_int_equal(rows, 4);
    sf_profiles_destroy(p);
}

static void pixel(cairo_surface_t *img, double x, double y, int rgb[3])
{
    const unsigned char *data = cairo_image_surface_get_data(img);
    int stride = cairo_image_surface_get_stride(img);
    uint32_t v = *(const uint32_t *)(data + (int)y * stride + 4 * (int)x);
    rgb[0] = (int)((v >> 16) & 255);
    rgb[1] = (int)((v >> 8) & 255);
    rgb[2] = (int)(v & 255);
}

/* The heat map paints each cell in its own colour at equal aspect: a cell's centre pixel has
 * the colour of its value on the bar, cells without grains are grey in velocity maps. */
static void heat_maps(void **state)
{
    fixture *fx = *state;
    char path[128], msg[256];
    sf_heatmap_def def = sf_default_heatmap_def();
    def.px_per_d = 20.0;
    def.y_max = 3.0;
    def.outlet_left = 1.0;
    def.outlet_right = 2.0;
    snprintf(path, sizeof path, "%s/fields_phi.png", fx->dir);
    assert_int_equal(sf_fields_write_heatmap(fx->f, SF_HEATMAP_PHI, &def, path, msg, sizeof msg),
                     SF_OK);
    cairo_surface_t *img = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
    /* plot area 4 d x 3 d at 20 px/d, after a 48 px left margin and a 30 px top margin */
    int rgb[3], want[3];
    double c[3];
    sf_field_cell cell;
    sf_fields_cell(fx->f, 1, 1, &cell);
    double hi = cell.phi; /* the fullest cell tops the scale */
    for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 4; ++i) {
            sf_fields_cell(fx->f, i, j, &cell);
            assert_true(cell.phi <= hi);
            sf_snapshot_colour(cell.phi / hi, c);
            for (int k = 0; k < 3; ++k)
                want[k] = (int)lround(c[k] * 255.0);
            pixel(img, 48 + 20 * i + 10, 30 + 60 - 20 * j - 10, rgb);
            for (int k = 0; k < 3; ++k)
                assert_true(abs(rgb[k] - want[k]) <= 1);
        }
    cairo_surface_destroy(img);

    snprintf(path, sizeof path, "%s/fields_vx.png", fx->dir);
    assert_int_equal(sf_fields_write_heatmap(fx->f, SF_HEATMAP_VX, &def, path, msg, sizeof msg),
                     SF_OK);
    img = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
    pixel(img, 48 + 10, 30 + 50, rgb); /* cell (0, 0): no grain centre */
    assert_true(rgb[0] == 217 && rgb[1] == 217 && rgb[2] == 217);
    pixel(img, 48 + 30, 30 + 30, rgb); /* cell (1, 1): vx = +0.5 is the top of a +-0.5 bar */
    assert_true(rgb[0] > 150 && rgb[2] < 80);
    cairo_surface_destroy(img);

    def.px_per_d = 1000.0;
    assert_int_equal(sf_fields_write_heatmap(fx->f, SF_HEATMAP_VX, &def, path, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_int_equal(sf_fields_write_heatmap(fx->f, SF_HEATMAP_PHI, NULL, "/nonexistent/x.png", msg,
                                             sizeof msg),
                     SF_ERR_IO);
    assert_int_equal(sf_fields_write_csv(fx->f, "/nonexistent/f.csv", msg, sizeof msg), SF_ERR_IO);
    assert_int_equal(sf_fields_write_vtk(fx->f, "/nonexistent/f.vtk", msg, sizeof msg), SF_ERR_IO);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(csv_reads_back, setup, teardown),
        cmocka_unit_test_setup_teardown(vtk_reads_back, setup, teardown),
        cmocka_unit_test_setup_teardown(profiles_csv, setup, teardown),
        cmocka_unit_test_setup_teardown(heat_maps, setup, teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
