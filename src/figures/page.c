/* One PLplot stream per page: device, size, palette, and the panel grid. */
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <plplot.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include "figures/page.h"
#include "siloflow/io.h"
#include "siloflow/status.h"

void sf_page_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

void sf_page_panel_viewport(const sf_page *page, int k, double bottom, double *cx, double *cy)
{
    double x0, x1, y0, y1;
    sf_page_cell(page, k, &x0, &x1, &y0, &y1);
    sf_page_char_ndc(cx, cy);
    /* Characters scale with the page: keep the margins within half of a small cell. */
    if (9.5 * *cx > 0.5 * (x1 - x0))
        *cx = 0.5 * (x1 - x0) / 9.5;
    if (7.5 * *cy > 0.5 * (y1 - y0))
        *cy = 0.5 * (y1 - y0) / 7.5;
    plvpor(x0 + 7.5 * *cx, x1 - 2.0 * *cx, y0 + bottom * *cy, y1 - 3.0 * *cy);
}

const char *sf_plot_format_ext(sf_plot_format f)
{
    switch (f) {
    case SF_PLOT_PNG: return "png";
    case SF_PLOT_PDF: return "pdf";
    case SF_PLOT_SVG: return "svg";
    }
    return "?";
}

int sf_plot_format_parse(const char *name, sf_plot_format *out)
{
    if (!name || !out)
        return SF_ERR_INVALID;
    for (int f = SF_PLOT_PNG; f <= SF_PLOT_SVG; f++)
        if (strcmp(name, sf_plot_format_ext((sf_plot_format)f)) == 0) {
            *out = (sf_plot_format)f;
            return SF_OK;
        }
    return SF_ERR_INVALID;
}

/* Okabe-Ito colours: distinguishable with the common colour-vision deficiencies; then the
 * ordered ramp. */
static const unsigned char series_rgb[SF_SERIES_COLORS][3] = {
    {0, 0, 0}, {213, 94, 0}, {0, 114, 178}, {0, 158, 115},
    {204, 121, 167}, {230, 159, 0}, {86, 180, 233}, {120, 120, 120},
    /* The ordered ramp (viridis-like, its light end darkened to read on white). */
    {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {53, 183, 121}, {170, 175, 20}};

/* The temporary file of the page being drawn (PLplot has one current stream) and its format. */
static sf_atomic_file *current = NULL;
static sf_plot_format current_format = SF_PLOT_PNG;

int sf_page_open(const char *path, const sf_page *page, char *msg, size_t msg_len)
{
    if (!path || !page) {
        sf_page_msg(msg, msg_len, "figure: path and page are required");
        return SF_ERR_INVALID;
    }
    if (page->width < 100 || page->height < 100 || page->width > 20000 || page->height > 20000) {
        sf_page_msg(msg, msg_len, "figure %s: page size %dx%d (allowed 100..20000 pixels)", path,
                page->width, page->height);
        return SF_ERR_INVALID;
    }
    if (page->cols < 1 || page->rows < 1 || page->cols * page->rows > 64) {
        sf_page_msg(msg, msg_len, "figure %s: panel grid %dx%d (allowed 1..64 panels)", path,
                page->cols, page->rows);
        return SF_ERR_INVALID;
    }
    const char *dev = page->format == SF_PLOT_PNG   ? "pngcairo"
                      : page->format == SF_PLOT_PDF ? "pdfcairo"
                      : page->format == SF_PLOT_SVG ? "svg"
                                                    : NULL;
    if (!dev) {
        sf_page_msg(msg, msg_len, "figure %s: unknown format %d (allowed png, pdf, svg)", path,
                (int)page->format);
        return SF_ERR_INVALID;
    }
    if (current) {
        sf_page_msg(msg, msg_len, "figure %s: another page is being drawn", path);
        return SF_ERR_INVALID;
    }
    /* PLplot exits the process when it cannot open its output, so the temporary it writes is
     * made first (and any failure to make it is ours to report). */
    char why[600];
    if (sf_atomic_open(path, &current, why, sizeof why) != SF_OK) {
        sf_page_msg(msg, msg_len, "figure %s: cannot write: %s", path, why);
        return SF_ERR_IO;
    }

    PLINT strm = -1;
    plmkstrm(&strm);
    if (strm < 0) {
        sf_atomic_abort(current);
        current = NULL;
        sf_page_msg(msg, msg_len, "figure %s: PLplot has no free stream", path);
        return SF_ERR_NOMEM;
    }
    plsdev(dev);
    plsfnam(sf_atomic_temp_path(current));
    current_format = page->format;
    /* Vector pages in points at 1/2 of the pixel size keep the text proportions of the PNG. */
    int w = page->width, h = page->height;
    if (page->format != SF_PLOT_PNG) {
        w = w / 2;
        h = h / 2;
    }
    plspage(0.0, 0.0, w, h, 0, 0);
    plscolbg(255, 255, 255);
    plscmap0n(SF_COL_SERIES + SF_SERIES_COLORS);
    plscol0(SF_COL_WHITE, 255, 255, 255);
    plscol0(SF_COL_BLACK, 0, 0, 0);
    plscol0(SF_COL_GREY, 110, 110, 110);
    plscol0(SF_COL_LIGHT, 215, 215, 215);
    for (int i = 0; i < SF_SERIES_COLORS; i++)
        plscol0(SF_COL_SERIES + i, series_rgb[i][0], series_rgb[i][1], series_rgb[i][2]);
    plinit();
    pladv(0);
    plcol0(SF_COL_BLACK);
    double ts = page->text_scale > 0 ? page->text_scale : 1.0;
    if (page->title && page->title[0]) {
        plvpor(0.0, 1.0, 0.0, 1.0);
        plwind(0.0, 1.0, 0.0, 1.0);
        plschr(0.0, 1.3);
        plmtex("t", -1.6, 0.5, 0.5, page->title);
    }
    plschr(0.0, ts);
    return SF_OK;
}

/* Whether the file ends as a whole file of its format ends (PLplot does not report a failed
 * write, so a file cut short, e.g. by a full disk, is told by its end): PNG's IEND chunk, PDF's
 * %%EOF, SVG's closing tag. */
static bool complete(const char *tmp, sf_plot_format format)
{
    FILE *f = fopen(tmp, "rb");
    if (!f)
        return false;
    char tail[64] = "";
    size_t n = 0;
    if (fseek(f, -(long)(sizeof tail - 1), SEEK_END) != 0)
        rewind(f);
    n = fread(tail, 1, sizeof tail - 1, f);
    fclose(f);
    while (n > 0 && (tail[n - 1] == '\n' || tail[n - 1] == '\r' || tail[n - 1] == ' '))
        n--;
    static const char png_end[] = "IEND\xae\x42\x60\x82";
    const char *end = format == SF_PLOT_PNG   ? png_end
                      : format == SF_PLOT_PDF ? "%%EOF"
                                              : "</svg>";
    size_t m = strlen(end);
    return n >= m && memcmp(tail + n - m, end, m) == 0;
}

int sf_page_close(const char *path, char *msg, size_t msg_len)
{
    plend1();
    sf_atomic_file *f = current;
    current = NULL;
    struct stat st;
    if (stat(sf_atomic_temp_path(f), &st) != 0 || st.st_size == 0) {
        sf_atomic_abort(f);
        sf_page_msg(msg, msg_len, "figure %s: PLplot wrote nothing", path);
        return SF_ERR_IO;
    }
    if (!complete(sf_atomic_temp_path(f), current_format)) {
        sf_atomic_abort(f);
        sf_page_msg(msg, msg_len, "figure %s: the file was cut short at %lld bytes (disk full?)",
                path, (long long)st.st_size);
        return SF_ERR_IO;
    }
    char why[600];
    if (sf_atomic_commit(f, why, sizeof why) != SF_OK) {
        sf_page_msg(msg, msg_len, "figure %s", why);
        return SF_ERR_IO;
    }
    return SF_OK;
}

void sf_page_discard(void)
{
    if (!current)
        return;
    plend1();
    sf_atomic_abort(current);
    current = NULL;
}

cairo_status_t sf_page_cairo_write(void *closure, const unsigned char *data, unsigned int length)
{
    FILE *s = closure;
    return fwrite(data, 1, length, s) == length ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

void sf_page_cell(const sf_page *page, int k, double *x0, double *x1, double *y0, double *y1)
{
    int c = k % page->cols, r = k / page->cols;
    /* Below a page title: 6 % of the page, and at least 2.5 default character heights (the
     * title's line is 1.3 of them, its baseline 1.6 of them below the top; the panels' own
     * titles then stand clear of it). */
    double top = 1.0;
    if (page->title && page->title[0]) {
        PLFLT xmin, xmax, ymin, ymax, def, ht;
        plgspa(&xmin, &xmax, &ymin, &ymax);
        plgchr(&def, &ht);
        top = 1.0 - fmax(0.06, ymax > ymin ? 2.5 * def / (ymax - ymin) : 0.0);
    }
    double cw = 1.0 / page->cols, rh = top / page->rows;
    *x0 = c * cw;
    *x1 = (c + 1) * cw;
    *y1 = top - r * rh;
    *y0 = top - (r + 1) * rh;
}

void sf_page_char_ndc(double *cx, double *cy)
{
    PLFLT xmin, xmax, ymin, ymax, def, ht;
    plgspa(&xmin, &xmax, &ymin, &ymax);
    plgchr(&def, &ht);
    double w = xmax - xmin, h = ymax - ymin;
    *cx = w > 0 ? ht / w : 0.02;
    *cy = h > 0 ? ht / h : 0.02;
}

double sf_page_round_step(double span, int parts)
{
    double raw = span / (parts > 0 ? parts : 1);
    if (!(raw > 0) || !isfinite(raw))
        return 1.0;
    double p = pow(10.0, floor(log10(raw)));
    static const double m[3] = {1.0, 2.0, 5.0};
    for (int i = 0; i < 3; i++)
        if (m[i] * p >= raw * (1 - 1e-9))
            return m[i] * p;
    return 10.0 * p;
}
