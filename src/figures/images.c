/* PNG checks and side-by-side montages of snapshot images (cairo). */
#include <cairo-pdf.h>
#include <cairo.h>
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "figures/page.h"
#include "siloflow/figures.h"
#include "siloflow/io.h"
#include "siloflow/status.h"

static int check_signature(const char *path, char *msg, size_t len)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char head[8];
    FILE *f = fopen(path, "rb");
    if (!f) {
        sf_page_msg(msg, len, "%s: cannot open: %s", path, strerror(errno));
        return SF_ERR_IO;
    }
    size_t n = fread(head, 1, sizeof head, f);
    fclose(f);
    if (n != sizeof head || memcmp(head, sig, sizeof sig) != 0) {
        sf_page_msg(msg, len, "%s: not a PNG file (bad signature)", path);
        return SF_ERR_IO;
    }
    return SF_OK;
}

static int load_png(const char *path, cairo_surface_t **out, char *msg, size_t len)
{
    int rc = check_signature(path, msg, len);
    if (rc != SF_OK)
        return rc;
    cairo_surface_t *s = cairo_image_surface_create_from_png(path);
    if (cairo_surface_status(s) != CAIRO_STATUS_SUCCESS) {
        sf_page_msg(msg, len, "%s: unreadable PNG: %s", path,
                cairo_status_to_string(cairo_surface_status(s)));
        cairo_surface_destroy(s);
        return SF_ERR_IO;
    }
    *out = s;
    return SF_OK;
}

static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

int sf_png_inspect(const char *path, sf_png_info *out, char *msg, size_t msg_len)
{
    if (!path || !out)
        return SF_ERR_INVALID;
    memset(out, 0, sizeof *out);
    cairo_surface_t *s = NULL;
    int rc = load_png(path, &s, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    cairo_surface_flush(s);
    int w = cairo_image_surface_get_width(s), h = cairo_image_surface_get_height(s);
    int stride = cairo_image_surface_get_stride(s);
    const unsigned char *data = cairo_image_surface_get_data(s);
    out->width = w;
    out->height = h;
    /* Distinct colours from a sample of at most 65536 pixels (enough to tell a blank image). */
    enum { SAMPLE = 65536, CAP = 4096 };
    long total = (long)w * h;
    long step = total > SAMPLE ? total / SAMPLE : 1;
    uint32_t *px = malloc(SAMPLE * sizeof *px);
    if (!px) {
        cairo_surface_destroy(s);
        return SF_ERR_NOMEM;
    }
    long m = 0, nonwhite = 0, counted = 0;
    for (long i = 0; i < total; i++) {
        int x = (int)(i % w), y = (int)(i / w);
        uint32_t v;
        memcpy(&v, data + (long)y * stride + 4L * x, 4);
        uint32_t a = v >> 24, r = (v >> 16) & 255, g = (v >> 8) & 255, b = v & 255;
        counted++;
        if (a > 16 && (r < 235 || g < 235 || b < 235))
            nonwhite++;
        if (i % step == 0 && m < SAMPLE)
            px[m++] = v;
    }
    qsort(px, (size_t)m, sizeof *px, cmp_u32);
    long distinct = m > 0 ? 1 : 0;
    for (long i = 1; i < m && distinct < CAP; i++)
        if (px[i] != px[i - 1])
            distinct++;
    free(px);
    out->distinct_colors = distinct;
    out->nonwhite_fraction = counted ? (double)nonwhite / (double)counted : 0.0;
    cairo_surface_destroy(s);
    return SF_OK;
}

typedef struct montage {
    int count;
    cairo_surface_t **img;
    double scale;   /* common scale so that every image has the same height */
    double width;   /* total width, pixels */
    double height;  /* image height after scaling, pixels */
    double caption; /* caption band height, pixels */
    int *skip;      /* rows cut from the top of each image */
    int *wide;      /* columns kept from the left of each image */
    double bar_max; /* > 0: a speed colour bar, m/s */
    const char *bar_label;
} montage;

static void montage_free(montage *m)
{
    for (int i = 0; i < m->count; i++)
        if (m->img[i])
            cairo_surface_destroy(m->img[i]);
    free(m->img);
    free(m->skip);
    free(m->wide);
}

static int shown_height(const montage *m, int i)
{
    return cairo_image_surface_get_height(m->img[i]) - m->skip[i];
}

static const double BAR_W = 120.0; /* pixels for the colour bar and its numbers */

static int montage_load(montage *m, const char *const *images, int count, const sf_montage_def *def,
                        char *msg, size_t len)
{
    memset(m, 0, sizeof *m);
    if (!images || count < 1 || !def || def->max_height < 50) {
        sf_page_msg(msg, len, "montage: at least one image and a height of 50 pixels or more");
        return SF_ERR_INVALID;
    }
    const int max_height = def->max_height;
    const int *keep_bottom = def->keep_bottom;
    m->bar_max = def->bar_max;
    m->bar_label = def->bar_label;
    m->img = calloc((size_t)count, sizeof *m->img);
    m->skip = calloc((size_t)count, sizeof *m->skip);
    m->wide = calloc((size_t)count, sizeof *m->wide);
    if (!m->img || !m->skip || !m->wide) {
        free(m->img);
        free(m->skip);
        free(m->wide);
        return SF_ERR_NOMEM;
    }
    m->count = count;
    int hmax = 0;
    for (int i = 0; i < count; i++) {
        int rc = load_png(images[i], &m->img[i], msg, len);
        if (rc != SF_OK) {
            montage_free(m);
            return rc;
        }
        int h = cairo_image_surface_get_height(m->img[i]);
        if (keep_bottom && keep_bottom[i] > 0 && keep_bottom[i] < h)
            m->skip[i] = h - keep_bottom[i];
        int w = cairo_image_surface_get_width(m->img[i]);
        m->wide[i] = (def->keep_left && def->keep_left[i] > 0 && def->keep_left[i] < w)
                         ? def->keep_left[i]
                         : w;
        h = shown_height(m, i);
        if (h > hmax)
            hmax = h;
    }
    m->height = hmax < max_height ? hmax : max_height;
    m->caption = 36.0;
    m->width = 0;
    for (int i = 0; i < count; i++) {
        double s = m->height / shown_height(m, i);
        m->width += s * m->wide[i] + 16.0;
    }
    m->width += 16.0;
    if (m->bar_max > 0)
        m->width += BAR_W;
    return SF_OK;
}

static void montage_draw(cairo_t *cr, const montage *m, const char *const *captions)
{
    cairo_set_source_rgb(cr, 1, 1, 1);
    cairo_paint(cr);
    double x = 16.0;
    cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_set_font_size(cr, 20.0);
    for (int i = 0; i < m->count; i++) {
        double iw = m->wide[i];
        double s = m->height / shown_height(m, i);
        if (captions && captions[i]) {
            cairo_text_extents_t te;
            cairo_text_extents(cr, captions[i], &te);
            cairo_set_source_rgb(cr, 0, 0, 0);
            cairo_move_to(cr, x + 0.5 * s * iw - 0.5 * te.width - te.x_bearing, 26.0);
            cairo_show_text(cr, captions[i]);
        }
        cairo_save(cr);
        cairo_rectangle(cr, x, m->caption, s * iw, m->height);
        cairo_clip(cr);
        cairo_translate(cr, x, m->caption);
        cairo_scale(cr, s, s);
        cairo_set_source_surface(cr, m->img[i], 0, -m->skip[i]);
        cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_GOOD);
        cairo_paint(cr);
        cairo_restore(cr);
        cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
        cairo_set_line_width(cr, 1.0);
        cairo_rectangle(cr, x - 0.5, m->caption - 0.5, s * iw + 1.0, m->height + 1.0);
        cairo_stroke(cr);
        x += s * iw + 16.0;
    }
    if (m->bar_max > 0) {
        /* The snapshots' own speed scale, once for all the images. */
        double bx = x + 4.0, by = m->caption + 10.0, bw = 22.0, bh = m->height - 50.0;
        const int steps = 128;
        for (int k = 0; k < steps; k++) {
            double rgb[3];
            sf_snapshot_colour((k + 0.5) / steps, rgb);
            cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
            cairo_rectangle(cr, bx, by + bh * (1.0 - (double)(k + 1) / steps), bw, bh / steps + 0.5);
            cairo_fill(cr);
        }
        cairo_set_source_rgb(cr, 0, 0, 0);
        cairo_set_line_width(cr, 1.0);
        cairo_rectangle(cr, bx, by, bw, bh);
        cairo_stroke(cr);
        cairo_set_font_size(cr, 15.0);
        /* Ticks at round values, as on the vector page (grains.c). */
        const double step = sf_page_round_step(m->bar_max, 5);
        for (int k = 0; k * step <= m->bar_max * (1 + 1e-9); k++) {
            double v = k * step, y = by + bh * (1.0 - v / m->bar_max);
            char buf[32];
            snprintf(buf, sizeof buf, "%g", v);
            cairo_move_to(cr, bx + bw, y);
            cairo_line_to(cr, bx + bw + 5, y);
            cairo_stroke(cr);
            cairo_move_to(cr, bx + bw + 8, y + 5);
            cairo_show_text(cr, buf);
        }
        if (m->bar_label) {
            cairo_move_to(cr, bx - 2, by + bh + 24);
            cairo_show_text(cr, m->bar_label);
        }
    }
}

/* Ends a montage written through an atomic file: in place on success, else removed. */
static int montage_done(sf_atomic_file *file, cairo_status_t st, const char *path,
                        const char *what, char *msg, size_t msg_len)
{
    if (st != CAIRO_STATUS_SUCCESS) {
        sf_atomic_abort(file);
        sf_page_msg(msg, msg_len, "%s: cannot write %s: %s", path, what, cairo_status_to_string(st));
        return SF_ERR_IO;
    }
    return sf_atomic_commit(file, msg, msg_len);
}

int sf_png_montage(const char *path, const char *const *images, const char *const *captions,
                   int count, const sf_montage_def *def, char *msg, size_t msg_len)
{
    montage m;
    int rc = montage_load(&m, images, count, def, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_atomic_file *file = NULL;
    rc = sf_atomic_open(path, &file, msg, msg_len);
    if (rc != SF_OK) {
        montage_free(&m);
        return rc;
    }
    int w = (int)(m.width + 0.5), h = (int)(m.height + m.caption + 16.0 + 0.5);
    cairo_surface_t *out = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
    cairo_t *cr = cairo_create(out);
    montage_draw(cr, &m, captions);
    cairo_destroy(cr);
    cairo_status_t st = cairo_surface_write_to_png_stream(out, sf_page_cairo_write,
                                                          sf_atomic_stream(file));
    cairo_surface_destroy(out);
    montage_free(&m);
    return montage_done(file, st, path, "PNG", msg, msg_len);
}

int sf_pdf_montage(const char *path, const char *const *images, const char *const *captions,
                   int count, const sf_montage_def *def, char *msg, size_t msg_len)
{
    montage m;
    int rc = montage_load(&m, images, count, def, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    sf_atomic_file *file = NULL;
    rc = sf_atomic_open(path, &file, msg, msg_len);
    if (rc != SF_OK) {
        montage_free(&m);
        return rc;
    }
    /* Points at half the pixel size, as the PLplot vector pages. */
    cairo_surface_t *out =
        cairo_pdf_surface_create_for_stream(sf_page_cairo_write, sf_atomic_stream(file),
                                            0.5 * m.width, 0.5 * (m.height + m.caption + 16.0));
    cairo_t *cr = cairo_create(out);
    cairo_scale(cr, 0.5, 0.5);
    montage_draw(cr, &m, captions);
    cairo_destroy(cr);
    cairo_surface_finish(out);
    cairo_status_t st = cairo_surface_status(out);
    cairo_surface_destroy(out);
    montage_free(&m);
    return montage_done(file, st, path, "PDF", msg, msg_len);
}
