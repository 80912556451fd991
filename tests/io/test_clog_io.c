/* Saving a clog: the JSON reads back to the measured network and arch, the picture draws the
 * arch where its grains are, bad input leaves nothing behind. */
#include <cairo.h>
#include <dirent.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "siloflow/clog_io.h"
#include "siloflow/io.h"
#include "sf_test.h"

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0)
            n++;
    closedir(d);
    return n;
}

static cJSON *read_json(const char *path)
{
    char *text = sf_test_read_file(path, NULL);
    assert_non_null(text);
    cJSON *j = cJSON_Parse(text);
    free(text);
    assert_non_null(j);
    return j;
}

/* A small silo of triangles run until it clogs (as in test_contacts). */
static sf_silo *clogged_silo(void)
{
    sf_silo_def def = sf_default_silo_def();
    def.sides = 3;
    def.grain_count = 300;
    def.width = 12.0;
    def.height = 60.0;
    def.aperture = 3.0;
    def.seed = 1;
    def.clog_timeout = 1.0;
    def.settle_max_time = 8.0;
    def.max_time = 60.0;
    sf_silo *s = NULL;
    char msg[256];
    assert_int_equal(sf_silo_create(&def, &s, msg, sizeof msg), SF_OK);
    while (sf_silo_phase(s) != SF_PHASE_DONE)
        assert_int_equal(sf_silo_step(s), SF_OK);
    assert_int_equal(sf_silo_end_reason(s), SF_END_CLOGGED);
    return s;
}

static double item_number(const cJSON *o, const char *key)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, key);
    assert_non_null(it);
    assert_true(cJSON_IsNumber(it));
    return it->valuedouble;
}

static void test_save_and_read_back(void **state)
{
    (void)state;
    sf_silo *s = clogged_silo();
    sf_clog_record rec;
    char msg[512] = "";
    assert_int_equal(sf_clog_measure(s, NULL, &rec, msg, sizeof msg), SF_OK);
    assert_true(rec.arch.found);
    char *tmp = sf_test_tmpdir("clog");
    char dir[256], path[300];
    snprintf(dir, sizeof dir, "%s/arches", tmp);
    if (sf_clog_save(s, &rec, dir, 7, NULL, msg, sizeof msg) != SF_OK) {
        print_error("sf_clog_save: %s\n", msg);
        fail();
    }
    assert_int_equal(count_entries(dir), 2); /* the JSON and the PNG, no temporary left */

    snprintf(path, sizeof path, "%s/clog_0007.json", dir);
    cJSON *j = read_json(path);
    assert_int_equal((int)item_number(j, "index"), 7);
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(j, "seed")->valuestring, "1");
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(j, "engine")->valuestring, "native");
    assert_true(item_number(j, "time") == sf_silo_time(s));
    const cJSON *grain = cJSON_GetObjectItemCaseSensitive(j, "grain");
    assert_string_equal(cJSON_GetObjectItemCaseSensitive(grain, "shape")->valuestring,
                        "triangle");
    /* grains: every centre reads back bit for bit */
    const cJSON *g = cJSON_GetObjectItemCaseSensitive(j, "grains");
    const cJSON *ids = cJSON_GetObjectItemCaseSensitive(g, "id"),
                *xs = cJSON_GetObjectItemCaseSensitive(g, "x"),
                *ys = cJSON_GetObjectItemCaseSensitive(g, "y"),
                *base = cJSON_GetObjectItemCaseSensitive(g, "base");
    assert_int_equal(cJSON_GetArraySize(ids), rec.net.node_count);
    int left = 0, right = 0;
    for (int i = 0; i < rec.net.node_count; i++) {
        assert_int_equal(cJSON_GetArrayItem(ids, i)->valueint, rec.net.grain[i]);
        assert_true(cJSON_GetArrayItem(xs, i)->valuedouble == rec.net.position[i].x);
        assert_true(cJSON_GetArrayItem(ys, i)->valuedouble == rec.net.position[i].y);
        const cJSON *b = cJSON_GetArrayItem(base, i);
        if (rec.net.base[i] == SF_ARCH_BASE_LEFT) {
            assert_string_equal(b->valuestring, "left");
            left++;
        } else if (rec.net.base[i] == SF_ARCH_BASE_RIGHT) {
            assert_string_equal(b->valuestring, "right");
            right++;
        } else {
            assert_true(cJSON_IsNull(b));
        }
    }
    assert_true(left > 0 && right > 0);
    /* contacts: as many, same pairs, side-to-side flags summing to the count */
    const cJSON *c = cJSON_GetObjectItemCaseSensitive(j, "contacts");
    const cJSON *ca = cJSON_GetObjectItemCaseSensitive(c, "a"),
                *cb = cJSON_GetObjectItemCaseSensitive(c, "b"),
                *kind = cJSON_GetObjectItemCaseSensitive(c, "kind"),
                *sts = cJSON_GetObjectItemCaseSensitive(c, "side_to_side"),
                *pts = cJSON_GetObjectItemCaseSensitive(c, "points");
    assert_int_equal(cJSON_GetArraySize(ca), rec.net.contact_count);
    int n_sts = 0, n_grain = 0;
    for (int k = 0; k < rec.net.contact_count; k++) {
        const sf_silo_contact *e = &rec.net.contacts[k];
        assert_int_equal(cJSON_GetArrayItem(ca, k)->valueint, e->a);
        if (e->kind == SF_CONTACT_GRAIN) {
            assert_string_equal(cJSON_GetArrayItem(kind, k)->valuestring, "grain");
            assert_int_equal(cJSON_GetArrayItem(cb, k)->valueint, e->b);
            n_grain++;
        } else {
            assert_true(cJSON_IsNull(cJSON_GetArrayItem(cb, k)));
        }
        assert_int_equal(cJSON_GetArraySize(cJSON_GetArrayItem(pts, k)), e->point_count);
        n_sts += cJSON_IsTrue(cJSON_GetArrayItem(sts, k));
    }
    assert_int_equal(n_grain, rec.net.grain_contacts);
    assert_int_equal(n_sts, rec.net.side_to_side);
    const cJSON *st = cJSON_GetObjectItemCaseSensitive(j, "side_to_side");
    assert_true(item_number(st, "fraction") == rec.net.side_to_side_fraction);
    /* the arch */
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(j, "arch");
    assert_true(cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(a, "found")));
    assert_int_equal((int)item_number(a, "size"), rec.arch.size);
    const cJSON *aid = cJSON_GetObjectItemCaseSensitive(a, "ids"),
                *chain = cJSON_GetObjectItemCaseSensitive(a, "chain");
    assert_int_equal(cJSON_GetArraySize(aid), rec.arch.size);
    for (int k = 0; k < rec.arch.size; k++)
        assert_int_equal(cJSON_GetArrayItem(aid, k)->valueint, rec.arch.ids[k]);
    assert_int_equal(cJSON_GetArraySize(chain), rec.arch.path_length);
    assert_true(item_number(a, "aspect_ratio") == rec.arch.aspect_ratio);
    assert_true(item_number(a, "y_cm") == rec.arch.y_cm);
    cJSON_Delete(j);

    /* the picture: the arch's grain centres carry its red dots, where the view puts them */
    snprintf(path, sizeof path, "%s/clog_0007.png", dir);
    cairo_surface_t *img = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
    const sf_silo_def *sd = sf_silo_get_def(s);
    const sf_clog_save_def cd = sf_default_clog_save_def();
    const double scale = cd.px_per_d / sd->d, top = fmax(rec.arch.y_max / sd->d + 8.0, 10.0);
    assert_int_equal(cairo_image_surface_get_width(img),
                     (int)ceil((sd->width + 2.0) * cd.px_per_d));
    assert_int_equal(cairo_image_surface_get_height(img),
                     (int)ceil((top + 2.0) * cd.px_per_d + 30.0));
    const unsigned char *data = cairo_image_surface_get_data(img);
    const int stride = cairo_image_surface_get_stride(img);
    for (int k = 0; k < rec.arch.size; k++) {
        const sf_vec2 p = rec.net.position[rec.arch.nodes[k]];
        const int px = (int)lround((p.x + 0.5 * sd->width * sd->d + sd->d) * scale);
        const int py = (int)lround(30.0 + (top * sd->d - p.y) * scale);
        const uint32_t pix = *(const uint32_t *)(data + (size_t)py * stride + 4 * (size_t)px);
        const int r = (pix >> 16) & 255, gg = (pix >> 8) & 255, b = pix & 255;
        assert_true(r > 180 && gg < 60 && b < 60);
    }
    cairo_surface_destroy(img);

    /* no PNG on request, another index */
    sf_clog_save_def nopng = sf_default_clog_save_def();
    nopng.png = false;
    assert_int_equal(sf_clog_save(s, &rec, dir, 12345, &nopng, msg, sizeof msg), SF_OK);
    snprintf(path, sizeof path, "%s/clog_12345.json", dir);
    cJSON_Delete(read_json(path));
    assert_int_equal(count_entries(dir), 3);

    /* bad input: nothing written */
    assert_int_equal(sf_clog_save(s, &rec, dir, -1, NULL, msg, sizeof msg), SF_ERR_INVALID);
    assert_non_null(strstr(msg, "clog index -1"));
    sf_clog_save_def bad = sf_default_clog_save_def();
    bad.px_per_d = 0.0;
    snprintf(path, sizeof path, "%s/x.png", dir);
    assert_int_equal(sf_clog_write_png(s, &rec, &bad, 1, path, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "scale 0 px/d"));
    assert_int_equal(count_entries(dir), 3);
    snprintf(path, sizeof path, "%s/clog_0007.json/sub", dir);
    assert_int_equal(sf_clog_save(s, &rec, path, 1, NULL, msg, sizeof msg), SF_ERR_IO);
    assert_int_equal(count_entries(dir), 3);

    sf_test_rmtree(tmp);
    sf_clog_record_free(&rec);
    sf_silo_destroy(s);
}

/* sf_clog_clear removes the saved clogs and only them, then the folder once it is empty. */
static void test_clear(void **state)
{
    (void)state;
    char *tmp = sf_test_tmpdir("clogclear");
    char dir[512], p[600], msg[512];
    snprintf(dir, sizeof dir, "%s/arches", tmp);
    assert_int_equal(sf_clog_clear(dir, msg, sizeof msg), SF_OK); /* missing: fine */
    assert_int_equal(sf_make_dirs(dir, msg, sizeof msg), SF_OK);
    const char *gone[] = {"clog_0000.json", "clog_0000.png", "clog_12345.json",
                          ".clog_0001.png.0a1b2c", ".clog_0002.json.ABCDEF12"};
    const char *kept[] = {"clog_001.json", "clog_0001.jsonx", "clog_0001.txt", "clog_0001.json~",
                          "xclog_0001.json", ".clog_0001.json.0a1b2", ".clog_0001.json.0a1b2g",
                          "notes.txt"};
    for (size_t k = 0; k < sizeof gone / sizeof gone[0]; k++)
        sf_test_write_file(sf_test_path(p, sizeof p, dir, gone[k]), "x");
    for (size_t k = 0; k < sizeof kept / sizeof kept[0]; k++)
        sf_test_write_file(sf_test_path(p, sizeof p, dir, kept[k]), "x");
    assert_int_equal(sf_clog_clear(dir, msg, sizeof msg), SF_OK);
    for (size_t k = 0; k < sizeof gone / sizeof gone[0]; k++)
        if (access(sf_test_path(p, sizeof p, dir, gone[k]), F_OK) == 0)
            fail_msg("%s was left", gone[k]);
    for (size_t k = 0; k < sizeof kept / sizeof kept[0]; k++) {
        if (access(sf_test_path(p, sizeof p, dir, kept[k]), F_OK) != 0)
            fail_msg("%s was removed", kept[k]);
        unlink(p);
    }
    /* nothing but clogs: the folder goes too */
    sf_test_write_file(sf_test_path(p, sizeof p, dir, "clog_0003.png"), "x");
    assert_int_equal(sf_clog_clear(dir, msg, sizeof msg), SF_OK);
    assert_int_equal(access(dir, F_OK), -1);
    sf_test_rmtree(tmp);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_save_and_read_back),
        cmocka_unit_test(test_clear),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
