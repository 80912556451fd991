/* Private: opening and closing one PLplot stream per page, shared by the curve and field pages. */
#ifndef SILOFLOW_FIGURES_PAGE_H
#define SILOFLOW_FIGURES_PAGE_H

#include <stddef.h>

#include "siloflow/figures.h"

/* Palette indices of cmap0 after sf_page_open. */
enum { SF_COL_WHITE = 0, SF_COL_BLACK = 1, SF_COL_GREY = 2, SF_COL_LIGHT = 3, SF_COL_SERIES = 4 };
#define SF_SERIES_COLORS (SF_PLOT_RAMP + SF_PLOT_RAMP_COUNT)

/* Opens a stream drawing into path; on failure nothing is left open. */
int sf_page_open(const char *path, const sf_page *page, char *msg, size_t msg_len);
/* Ends the stream and checks that the file was written. */
int sf_page_close(const char *path, char *msg, size_t msg_len);
/* Normalised device coordinates of panel k of the page grid: [x0, x1] x [y0, y1]. */
void sf_page_cell(const sf_page *page, int k, double *x0, double *x1, double *y0, double *y1);
/* The current character height in normalised device units of the whole page, horizontally and
 * vertically (for margins counted in characters). */
void sf_page_char_ndc(double *cx, double *cy);
/* A round step for about `parts` intervals over span (> 0): 1, 2 or 5 times a power of ten,
 * for ticks at round values. */
double sf_page_round_step(double span, int parts);

#endif
