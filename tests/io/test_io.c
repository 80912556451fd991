/* Output files: atomic replacement, folders, CSV that reads back exactly, JSON, snapshots whose
 * pixels show each grain where it is, with the colour of its speed. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include <cairo.h>
#include <dirent.h>
#include <math.h>
#include <sys/stat.h>
#include <unistd.h>

#include "sf_test.h"
#include "siloflow/io.h"

static char msg[1024];

#define assert_contains(hay, needle)                                                              \
    do {                                                                                          \
        if (!strstr((hay), (needle)))                                                             \
            fail_msg("expected \"%s\" in:\n%s", (needle), (hay));                                 \
    } while (0)

static char *make_tmpdir(void)
{
    static char buf[64];
    strcpy(buf, "/tmp/sf_test_io_XXXXXX");
    assert_non_null(mkdtemp(buf));
    char *d = malloc(strlen(buf) + 1);
    strcpy(d, buf);
    return d;
}

static void remove_tree(const char *dir)
{
    char cmd[512];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    assert_int_equal(system(cmd), 0);
}

static char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    size_t got = fread(s, 1, (size_t)n, f);
    fclose(f);
    s[got] = '\0';
    if (len)
        *len = got;
    return s;
}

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

static void test_atomic_write_and_replace(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "a.txt");
    assert_int_equal(sf_atomic_write(path, "first\n", 6, msg, sizeof msg), SF_OK);
    char *s = read_all(path, NULL);
    assert_string_equal(s, "first\n");
    free(s);
    assert_int_equal(sf_atomic_write(path, "second", 6, msg, sizeof msg), SF_OK);
    s = read_all(path, NULL);
    assert_string_equal(s, "second");
    free(s);
    /* only the destination is left: no temporary file */
    assert_int_equal(count_entries(dir), 1);
    /* permissions as for any file the user creates */
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    mode_t mask = umask(0);
    umask(mask);
    assert_int_equal(st.st_mode & 0777, 0666 & ~mask);
    remove_tree(dir);
    free(dir);
}

static void test_atomic_invisible_until_commit(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "result.json");
    sf_atomic_file *f;
    assert_int_equal(sf_atomic_open(path, &f, msg, sizeof msg), SF_OK);
    fprintf(sf_atomic_stream(f), "{\"partial\": ");
    struct stat st;
    assert_int_not_equal(stat(path, &st), 0); /* not there while being written */
    /* the temporary file is a dot file beside it */
    DIR *d = opendir(dir);
    struct dirent *e;
    int dots = 0;
    while ((e = readdir(d)) != NULL)
        if (strncmp(e->d_name, ".result.json.", 13) == 0)
            dots++;
    closedir(d);
    assert_int_equal(dots, 1);
    fprintf(sf_atomic_stream(f), "1}\n");
    assert_int_equal(sf_atomic_commit(f, msg, sizeof msg), SF_OK);
    char *s = read_all(path, NULL);
    assert_string_equal(s, "{\"partial\": 1}\n");
    free(s);
    /* abort leaves the old file as it was, and nothing else */
    assert_int_equal(sf_atomic_open(path, &f, msg, sizeof msg), SF_OK);
    fprintf(sf_atomic_stream(f), "garbage");
    sf_atomic_abort(f);
    s = read_all(path, NULL);
    assert_string_equal(s, "{\"partial\": 1}\n");
    free(s);
    assert_int_equal(count_entries(dir), 1);
    remove_tree(dir);
    free(dir);
}

static void test_atomic_errors(void **state)
{
    (void)state;
    assert_int_equal(sf_atomic_write("/nonexistent_dir_sf/x.txt", "x", 1, msg, sizeof msg),
                     SF_ERR_IO);
    assert_contains(msg, "/nonexistent_dir_sf/x.txt");
    assert_int_equal(sf_atomic_write("", "x", 1, msg, sizeof msg), SF_ERR_INVALID);
}

static void test_make_dirs(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256], file[256];
    snprintf(path, sizeof path, "%s/a/b/c", dir);
    assert_int_equal(sf_make_dirs(path, msg, sizeof msg), SF_OK);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_true(S_ISDIR(st.st_mode));
    assert_int_equal(sf_make_dirs(path, msg, sizeof msg), SF_OK); /* existing is fine */
    snprintf(file, sizeof file, "%s/plain", dir);
    assert_int_equal(sf_atomic_write(file, "x", 1, msg, sizeof msg), SF_OK);
    snprintf(path, sizeof path, "%s/plain/sub", dir);
    assert_int_not_equal(sf_make_dirs(path, msg, sizeof msg), SF_OK);
    assert_contains(msg, "plain");
    remove_tree(dir);
    free(dir);
}

static void test_path_join(void **state)
{
    (void)state;
    char buf[16];
    assert_int_equal(sf_path_join(buf, sizeof buf, "out", "a.csv"), SF_OK);
    assert_string_equal(buf, "out/a.csv");
    assert_int_equal(sf_path_join(buf, sizeof buf, "out/", "a.csv"), SF_OK);
    assert_string_equal(buf, "out/a.csv");
    assert_int_equal(sf_path_join(buf, sizeof buf, "a_long_folder", "name.csv"), SF_ERR_INVALID);
}

/* The header names exactly the fields of every row, and the numbers read back bit for bit. */
/* Only the atomic writer's temporaries of the listed names go; everything else stays. */
static void test_atomic_clear_leftovers(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    const char *gone[] = {".table.csv.0a1b2c", ".table.csv.ABCDEF12", ".config.ini.000000"};
    const char *kept[] = {"table.csv", ".table.csv.0a1b2", ".table.csv.0a1b2g", ".other.csv.0a1b2c",
                          ".table.csv", "x.table.csv.0a1b2c", ".table.csvx.0a1b2c"};
    char p[512];
    for (size_t k = 0; k < 3; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, gone[k]);
        assert_int_equal(sf_atomic_write(p, "x", 1, msg, sizeof msg), SF_OK);
    }
    for (size_t k = 0; k < sizeof kept / sizeof kept[0]; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, kept[k]);
        assert_int_equal(sf_atomic_write(p, "x", 1, msg, sizeof msg), SF_OK);
    }
    static const char *const names[] = {"table.csv", "config.ini", NULL};
    assert_int_equal(sf_atomic_clear_leftovers(dir, names, msg, sizeof msg), SF_OK);
    for (size_t k = 0; k < 3; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, gone[k]);
        if (access(p, F_OK) == 0)
            fail_msg("%s was left", gone[k]);
    }
    for (size_t k = 0; k < sizeof kept / sizeof kept[0]; k++) {
        snprintf(p, sizeof p, "%s/%s", dir, kept[k]);
        if (access(p, F_OK) != 0)
            fail_msg("%s was removed", kept[k]);
    }
    snprintf(p, sizeof p, "%s/missing", dir);
    assert_int_equal(sf_atomic_clear_leftovers(p, names, msg, sizeof msg), SF_ERR_IO);
    assert_contains(msg, "cannot read the folder");
    remove_tree(dir);
    free(dir);
}

static void test_exits_csv_reads_back(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "exits.csv");
    sf_exit_event ev[3] = {
        {7, 0.1, -1.0 / 3.0, 1e-17, -2.5, 3.0e5, 0.0078539816339744835},
        {0, 1.0 / 7.0, 4.25, -0.0, -9.81, -1.0 / 9.0, 0.01},
        {1999, 123.456789012345678, 0.0, 5.0, -6.0, 0.0, 1e-300},
    };
    assert_int_equal(sf_csv_write_exits(path, ev, 3, msg, sizeof msg), SF_OK);
    char *s = read_all(path, NULL);
    char *save = NULL;
    char *line = strtok_r(s, "\n", &save);
    assert_string_equal(line, "grain,t,x,vx,vy,omega,mass");
    assert_int_equal(sf_exits_csv_column_count, 7);
    for (int i = 0; i < 3; i++) {
        line = strtok_r(NULL, "\n", &save);
        assert_non_null(line);
        assert_true(line[0] != '#');
        double v[7];
        int fields = 0;
        char *save2 = NULL;
        for (char *tok = strtok_r(line, ",", &save2); tok; tok = strtok_r(NULL, ",", &save2))
            v[fields < 7 ? fields : 6] = strtod(tok, NULL), fields++;
        assert_int_equal(fields, sf_exits_csv_column_count);
        assert_int_equal((int)v[0], ev[i].grain);
        assert_true(v[1] == ev[i].t && v[2] == ev[i].x && v[3] == ev[i].vx && v[4] == ev[i].vy &&
                    v[5] == ev[i].omega && v[6] == ev[i].mass);
    }
    assert_null(strtok_r(NULL, "\n", &save));
    free(s);
    /* no events: the header alone */
    assert_int_equal(sf_csv_write_exits(path, NULL, 0, msg, sizeof msg), SF_OK);
    s = read_all(path, NULL);
    assert_string_equal(s, "grain,t,x,vx,vy,omega,mass\n");
    free(s);
    remove_tree(dir);
    free(dir);
}

/* avalanches.csv reads back as sizes and censored flags; a broken file is refused, naming it. */
static void test_avalanche_sizes_read_back(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "avalanches.csv");
    sf_avalanche a[3] = {{.size = 0, .end = SF_AVALANCHE_CLOGGED},
                         {.size = 1234, .start_time = 1.5, .end_time = 9.25,
                          .end = SF_AVALANCHE_EMPTIED},
                         {.size = 7, .end = SF_AVALANCHE_TIME_LIMIT}};
    assert_int_equal(sf_csv_write_avalanches(path, a, NULL, 3, msg, sizeof msg), SF_OK);
    double *sz;
    bool *cens;
    int n;
    assert_int_equal(sf_csv_read_avalanche_sizes(path, &sz, &cens, &n, msg, sizeof msg), SF_OK);
    assert_int_equal(n, 3);
    assert_true(sz[0] == 0 && sz[1] == 1234 && sz[2] == 7);
    assert_true(!cens[0] && cens[1] && cens[2]);
    free(sz);
    free(cens);
    /* no avalanches: the header alone */
    assert_int_equal(sf_csv_write_avalanches(path, NULL, NULL, 0, msg, sizeof msg), SF_OK);
    assert_int_equal(sf_csv_read_avalanche_sizes(path, &sz, &cens, &n, msg, sizeof msg), SF_OK);
    assert_int_equal(n, 0);
    assert_null(sz);
    char *head = read_all(path, NULL);
    const char *bad[] = {"0,5,0,1,stuck,,,,,1,0\n", "0,-5,0,1,clogged,,,,,1,0\n",
                         "1,5,0,1,clogged,,,,,1,0\n", "0,5.5,0,1,clogged,,,,,1,0\n", "0,5\n"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char text[1024];
        snprintf(text, sizeof text, "%s%s", head, bad[k]);
        sf_test_write_file(path, text);
        assert_int_equal(sf_csv_read_avalanche_sizes(path, &sz, &cens, &n, msg, sizeof msg),
                         SF_ERR_INVALID);
        assert_contains(msg, "avalanches.csv:2: expected row 0");
        assert_null(sz);
        assert_int_equal(n, 0);
    }
    free(head);
    sf_test_write_file(path, "index,size\n0,5\n");
    assert_int_equal(sf_csv_read_avalanche_sizes(path, &sz, &cens, &n, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_contains(msg, "avalanches.csv:1: expected the header index,size,start_time");
    sf_path_join(path, sizeof path, dir, "missing.csv");
    assert_int_equal(sf_csv_read_avalanche_sizes(path, &sz, &cens, &n, msg, sizeof msg), SF_ERR_IO);
    assert_contains(msg, "missing.csv: cannot be read");
    remove_tree(dir);
    free(dir);
}

/* avalanches.csv: every column reads back bit for bit (empty arch cells as NAN); a cell that
 * is not a number is refused, naming its line. */
static void test_avalanches_csv_reads_back(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "avalanches.csv");
    const sf_avalanche a[3] = {
        {.size = 12, .start_time = 0.0, .end_time = 6.25, .last_exit_time = 1.0 / 3.0,
         .restarted = 0, .triggers = 1, .end = SF_AVALANCHE_CLOGGED},
        {.size = 0, .start_time = 6.25, .end_time = 11.5, .last_exit_time = 6.25,
         .restarted = 7, .triggers = 3, .end = SF_AVALANCHE_CLOGGED},
        {.size = 1500, .start_time = 11.5, .end_time = 90.125, .last_exit_time = 90.0,
         .restarted = 3, .triggers = 1, .end = SF_AVALANCHE_EMPTIED},
    };
    const sf_avalanche_arch m[3] = {
        {5, 1.0 / 7.0, 0.0123, 0.25}, {NAN, NAN, NAN, 0.5}, {NAN, NAN, NAN, NAN}};
    assert_int_equal(sf_csv_write_avalanches(path, a, m, 3, msg, sizeof msg), SF_OK);
    sf_avalanche *ra = NULL;
    sf_avalanche_arch *rm = NULL;
    int n = -1;
    assert_int_equal(sf_csv_read_avalanches(path, &ra, &rm, &n, msg, sizeof msg), SF_OK);
    assert_int_equal(n, 3);
    for (int i = 0; i < 3; i++) {
        assert_int_equal(ra[i].size, a[i].size);
        assert_int_equal(ra[i].end, a[i].end);
        assert_int_equal(ra[i].restarted, a[i].restarted);
        assert_int_equal(ra[i].triggers, a[i].triggers);
        assert_true(ra[i].start_time == a[i].start_time && ra[i].end_time == a[i].end_time &&
                    ra[i].last_exit_time == a[i].last_exit_time);
        const double w[4] = {m[i].size, m[i].aspect_ratio, m[i].ycm, m[i].side_to_side};
        const double g[4] = {rm[i].size, rm[i].aspect_ratio, rm[i].ycm, rm[i].side_to_side};
        for (int k = 0; k < 4; k++)
            assert_true(isnan(w[k]) ? isnan(g[k]) : g[k] == w[k]);
    }
    free(ra);
    free(rm);
    /* an arch cell that is not a number, a missing time, a missing cell: refused, the line named */
    char *head = read_all(path, NULL);
    *(strchr(head, '\n') + 1) = '\0';
    const char *bad[] = {"0,5,0,1,clogged,x,,,,1,0,1\n", "0,5,,1,clogged,,,,,1,0,1\n",
                         "0,5,0,1,clogged,,,,,1,0\n"};
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++) {
        char text[1024];
        snprintf(text, sizeof text, "%s%s", head, bad[k]);
        sf_test_write_file(path, text);
        assert_int_equal(sf_csv_read_avalanches(path, &ra, &rm, &n, msg, sizeof msg),
                         SF_ERR_INVALID);
        assert_contains(msg, "avalanches.csv:2: expected row 0");
        assert_null(ra);
        assert_int_equal(n, 0);
    }
    free(head);
    /* a file written before the triggers column: read with one trigger each */
    sf_test_write_file(path, "index,size,start_time,end_time,end,arch_size,arch_aspect_ratio,"
                             "arch_ycm,side_to_side_fraction,last_exit_time,restarted\n"
                             "0,5,0,1.5,clogged,4,1.25,0.75,0.5,1,0\n");
    assert_int_equal(sf_csv_read_avalanches(path, &ra, &rm, &n, msg, sizeof msg), SF_OK);
    assert_int_equal(n, 1);
    assert_int_equal(ra[0].size, 5);
    assert_int_equal(ra[0].triggers, 1);
    assert_true(rm[0].aspect_ratio == 1.25 && rm[0].ycm == 0.75);
    free(ra);
    free(rm);
    /* but its rows must then have as many cells */
    sf_test_write_file(path, "index,size,start_time,end_time,end,arch_size,arch_aspect_ratio,"
                             "arch_ycm,side_to_side_fraction,last_exit_time,restarted\n"
                             "0,5,0,1.5,clogged,4,1.25,0.75,0.5,1,0,1\n");
    assert_int_equal(sf_csv_read_avalanches(path, &ra, &rm, &n, msg, sizeof msg), SF_ERR_INVALID);
    remove_tree(dir);
    free(dir);
}

static void test_csv_table(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "t.csv");
    const char *cols[] = {"a", "b"};
    const double vals[] = {1.5, NAN, -2.0, 0.25};
    assert_int_equal(sf_csv_write_table(path, cols, 2, vals, 2, msg, sizeof msg), SF_OK);
    char *s = read_all(path, NULL);
    assert_string_equal(s, "a,b\n1.5,\n-2,0.25\n");
    free(s);
    assert_int_equal(sf_csv_write_table(path, cols, 0, vals, 2, msg, sizeof msg), SF_ERR_INVALID);
    remove_tree(dir);
    free(dir);
}

static void test_json_write(void **state)
{
    (void)state;
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "s.json");
    cJSON *o = cJSON_CreateObject();
    assert_non_null(sf_json_add_number(o, "rate", 0.1 + 0.2));
    assert_non_null(sf_json_add_number(o, "count", 2000.0));
    assert_non_null(sf_json_add_number(o, "none", NAN));
    cJSON_AddStringToObject(o, "status", "completed");
    assert_int_equal(sf_json_write(path, o, msg, sizeof msg), SF_OK);
    cJSON_Delete(o);
    char *s = read_all(path, NULL);
    assert_true(s[strlen(s) - 1] == '\n');
    cJSON *back = cJSON_Parse(s);
    assert_non_null(back);
    assert_true(cJSON_GetObjectItem(back, "rate")->valuedouble == 0.1 + 0.2);
    assert_string_equal(cJSON_GetObjectItem(back, "status")->valuestring, "completed");
    assert_true(cJSON_GetObjectItem(back, "count")->valuedouble == 2000.0);
    assert_true(cJSON_IsNull(cJSON_GetObjectItem(back, "none")));
    assert_non_null(strstr(s, "2000,") ? s : strstr(s, "2000\n"));
    cJSON_Delete(back);
    free(s);
    remove_tree(dir);
    free(dir);
}

static void test_colour_scale(void **state)
{
    (void)state;
    double lo[3], hi[3], below[3], above[3], mid[3];
    sf_snapshot_colour(0.0, lo);
    sf_snapshot_colour(1.0, hi);
    sf_snapshot_colour(-3.0, below);
    sf_snapshot_colour(7.0, above);
    sf_snapshot_colour(0.5, mid);
    for (int c = 0; c < 3; c++) {
        assert_true(lo[c] == below[c]);
        assert_true(hi[c] == above[c]);
    }
    /* lightness grows along the scale, so slow and fast grains stand apart in grey too */
    double l0 = 0.3 * lo[0] + 0.59 * lo[1] + 0.11 * lo[2];
    double l5 = 0.3 * mid[0] + 0.59 * mid[1] + 0.11 * mid[2];
    double l1 = 0.3 * hi[0] + 0.59 * hi[1] + 0.11 * hi[2];
    assert_true(l0 < l5 && l5 < l1);
}

/* Pixel at world point (x, y) of a snapshot drawn with y_max given. */
static void pixel_at(cairo_surface_t *img, const sf_silo_def *def, const sf_snapshot_def *sd,
                     double x, double y, double rgb[3])
{
    const double scale = sd->px_per_d / def->d;
    const double x0 = -0.5 * def->width * def->d - def->d;
    int px = (int)floor((x - x0) * scale);
    int py = (int)floor(22.0 + (sd->y_max * def->d - y) * scale);
    const unsigned char *data = cairo_image_surface_get_data(img);
    int stride = cairo_image_surface_get_stride(img);
    uint32_t v;
    memcpy(&v, data + (size_t)py * (size_t)stride + (size_t)px * 4, 4);
    rgb[0] = ((v >> 16) & 0xff) / 255.0;
    rgb[1] = ((v >> 8) & 0xff) / 255.0;
    rgb[2] = (v & 0xff) / 255.0;
}

static bool close_colour(const double a[3], const double b[3])
{
    return fabs(a[0] - b[0]) < 0.02 && fabs(a[1] - b[1]) < 0.02 && fabs(a[2] - b[2]) < 0.02;
}

static void test_snapshot_pixels(void **state)
{
    (void)state;
    sf_silo_def def = sf_default_silo_def();
    def.width = 12.0;
    def.height = 20.0;
    def.aperture = 4.0;
    def.grain_count = 25;
    def.sides = 4; /* squares: corners show the true shape */
    sf_silo *silo;
    assert_int_equal(sf_silo_create(&def, &silo, msg, sizeof msg), SF_OK);
    /* Put grain 0 somewhere known, fast; grain 1 at rest. */
    const double vmax = 2.0;
    assert_int_equal(sf_silo_set_grain_state(silo, 0, (sf_vec2){-3.0, 22.0}, 0.0,
                                             (sf_vec2){0.0, -vmax}, 0.0),
                     SF_OK);
    sf_body_view b1;
    const sf_world *w = sf_silo_world(silo);
    assert_int_equal(sf_world_find_body(w, sf_silo_grain_body(silo, 1), &b1), SF_OK);
    assert_int_equal(sf_world_find_body(w, sf_silo_grain_body(silo, 0), &(sf_body_view){0}), SF_OK);
    char *dir = make_tmpdir();
    char path[256];
    sf_path_join(path, sizeof path, dir, "snap.png");
    sf_snapshot_def sd = sf_default_snapshot_def();
    sd.px_per_d = 10.0;
    sd.speed_max = vmax;
    sd.y_max = 23.0; /* at most the column height plus 3 d */
    sd.title = "test";
    assert_int_equal(sf_snapshot_write_png(silo, &sd, path, msg, sizeof msg), SF_OK);
    cairo_surface_t *img = cairo_image_surface_create_from_png(path);
    assert_int_equal(cairo_surface_status(img), CAIRO_STATUS_SUCCESS);
    /* the whole width plus a margin of d on each side, and the colour bar */
    assert_int_equal(cairo_image_surface_get_width(img), (int)ceil((12.0 + 2.0) * 10.0 + 90.0));
    double rgb[3], fast[3], slow[3];
    sf_snapshot_colour(1.0, fast);
    sf_snapshot_colour(0.0, slow);
    /* the fast square, at its centre and near a corner (outside its inscribed disk): a square
     * with angle 0 has a horizontal bottom side, corners at (+-s/2, +-s/2) */
    const double half = 0.5 * sf_silo_grain(silo)->side;
    pixel_at(img, &def, &sd, -3.0, 22.0, rgb);
    if (!close_colour(rgb, fast))
        fail_msg("centre %g %g %g, fast %g %g %g", rgb[0], rgb[1], rgb[2], fast[0], fast[1], fast[2]);
    pixel_at(img, &def, &sd, -3.0 + 0.8 * half, 22.0 + 0.8 * half, rgb);
    assert_true(close_colour(rgb, fast));
    /* just outside its side: not the grain's colour */
    pixel_at(img, &def, &sd, -3.0 + 1.3 * half, 22.0, rgb);
    assert_false(close_colour(rgb, fast));
    /* a grain at rest */
    pixel_at(img, &def, &sd, b1.position.x, b1.position.y, rgb);
    assert_true(close_colour(rgb, slow));
    /* a wall: grey, left of the inner wall */
    pixel_at(img, &def, &sd, -6.5, 10.0, rgb);
    assert_true(fabs(rgb[0] - 0.35) < 0.02 && fabs(rgb[1] - 0.35) < 0.02);
    cairo_surface_destroy(img);
    assert_int_equal(count_entries(dir), 1);
    /* a scale that would make a huge picture is refused, and nothing is written */
    sd.px_per_d = 1000.0;
    assert_int_equal(sf_snapshot_write_png(silo, &sd, path, msg, sizeof msg), SF_ERR_INVALID);
    sf_silo_destroy(silo);
    remove_tree(dir);
    free(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_atomic_write_and_replace),
        cmocka_unit_test(test_atomic_invisible_until_commit),
        cmocka_unit_test(test_atomic_errors),
        cmocka_unit_test(test_make_dirs),
        cmocka_unit_test(test_path_join),
        cmocka_unit_test(test_atomic_clear_leftovers),
        cmocka_unit_test(test_exits_csv_reads_back),
        cmocka_unit_test(test_avalanche_sizes_read_back),
        cmocka_unit_test(test_avalanches_csv_reads_back),
        cmocka_unit_test(test_csv_table),
        cmocka_unit_test(test_json_write),
        cmocka_unit_test(test_colour_scale),
        cmocka_unit_test(test_snapshot_pixels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
