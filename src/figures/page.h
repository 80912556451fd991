/* Private: opening and closing one PLplot stream per page, shared by the curve and field pages. */
#ifndef SILOFLOW_FIGURES_PAGE_H
#define SILOFLOW_FIGURES_PAGE_H

#include <cairo.h>
#include <stddef.h>

#include "siloflow/figures.h"

/* Palette indices of cmap0 after sf_page_open. */
enum { SF_COL_WHITE = 0, SF_COL_BLACK = 1, SF_COL_GREY = 2, SF_COL_LIGHT = 3, SF_COL_SERIES = 4 };
#define SF_SERIES_COLORS (SF_PLOT_RAMP + SF_PLOT_RAMP_COUNT)

/* Opens a stream drawing into a temporary file beside path (the io layer's atomic files: a dot
 * name, mode 0666 less the umask); on failure nothing is left open or written. One page at a
 * time, as PLplot has one current stream. */
int sf_page_open(const char *path, const sf_page *page, char *msg, size_t msg_len);
/* Ends the stream, checks that the file was written and renames it to path (a failure leaves
 * neither the temporary nor a file at path). */
int sf_page_close(const char *path, char *msg, size_t msg_len);
/* Ends the stream of a page whose drawing failed and removes its temporary; path is untouched. */
void sf_page_discard(void);
/* cairo's write function for its *_stream writers, closure a FILE * (an atomic file's stream). */
cairo_status_t sf_page_cairo_write(void *closure, const unsigned char *data, unsigned int length);
/* Normalised device coordinates of panel k of the page grid: [x0, x1] x [y0, y1] (with a
 * stream open: the band of the page title follows its character size). */
void sf_page_cell(const sf_page *page, int k, double *x0, double *x1, double *y0, double *y1);
/* The current character height in normalised device units of the whole page, horizontally and
 * vertically (for margins counted in characters). */
void sf_page_char_ndc(double *cx, double *cy);
/* Sets the PLplot viewport of panel k: its cell less margins of 7.5 characters on the left, 2 on
 * the right, `bottom` below and 3 above, the character size first held to what fits half of a
 * small cell. Gives that character size in cx, cy. */
void sf_page_panel_viewport(const sf_page *page, int k, double bottom, double *cx, double *cy);
/* printf into msg[len] (nothing when msg is NULL or len is 0). */
void sf_page_msg(char *msg, size_t len, const char *fmt, ...);
/* A round step for about `parts` intervals over span (> 0): 1, 2 or 5 times a power of ten,
 * for ticks at round values. */
double sf_page_round_step(double span, int parts);

#endif
