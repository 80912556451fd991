/* What every family of the paper's items shares: curves gathered from the merged conditions,
 * their Beverloo fits and notes, the provenance of an item, and its output files. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "paper/item.h"
#include "paper/paper_studies.h"
#include "siloflow/status.h"

const char *const paper_shapes[PAPER_SHAPE_COUNT] = {"disk", "triangle", "square", "pentagon",
                                                     "hexagon"};

/* ---- looks ------------------------------------------------------------------------------------
 */

/* The paper's frictions, dark (slippery) to light (rough) on the ramp. */
static const double friction_looks[SF_PLOT_RAMP_COUNT] = {0.1, 0.3, 0.5, 1.0, 2.0};

sf_look paper_look(const char *shape, const char *match)
{
    sf_look l;
    sf_look_find(shape, match, &l); /* a name outside the table: its own grey look */
    return l;
}

void paper_record_series(sf_paper_item_info *info, const char *shape, const char *match,
                         double friction, const sf_plot_series *s)
{
    if (info->series_count >= SF_PAPER_MAX_SERIES) {
        info->series_count++;
        return;
    }
    sf_paper_series *r = &info->series[info->series_count++];
    snprintf(r->shape, sizeof r->shape, "%s", shape);
    snprintf(r->rule, sizeof r->rule, "%s", match ? match : "");
    r->friction = friction;
    r->style = s->style;
    r->marker = s->marker;
    r->line = s->line;
}

int paper_friction_style(double friction, int rank)
{
    for (int i = 0; i < SF_PLOT_RAMP_COUNT; i++)
        if (paper_near(friction, friction_looks[i]))
            return SF_PLOT_RAMP + i;
    return SF_PLOT_RAMP + rank % SF_PLOT_RAMP_COUNT;
}

void paper_set_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

bool paper_near(double a, double b)
{
    return fabs(a - b) <= 1e-9 * fmax(1.0, fabs(b));
}

bool paper_file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0;
}

static void use_row(paper_used *u, int i)
{
    for (int k = 0; k < u->n; k++)
        if (u->idx[k] == i)
            return;
    if (u->n < (int)(sizeof u->idx / sizeof u->idx[0]))
        u->idx[u->n++] = i;
}

void paper_gather(const paper_data *d, const char *shape, const char *match, double friction,
                  paper_rate rate, paper_curve *c, paper_used *u)
{
    c->n = 0;
    c->rows = c->clogged_rows = 0;
    c->clogged_n = 0;
    c->scale = NAN;
    for (int i = 0; i < d->row_count; i++) {
        const paper_row *r = &d->rows[i];
        if (strcmp(r->shape, shape) != 0 || !paper_same_match(shape, r->size_match, match))
            continue;
        if (isfinite(friction) && !paper_near(r->friction, friction))
            continue;
        bool dup = false;
        for (int k = 0; k < c->n && !dup; k++)
            dup = paper_near(c->x[k], r->aperture);
        for (int k = 0; k < c->clogged_n && !dup; k++)
            dup = paper_near(c->clogged_x[k], r->aperture);
        if (dup)
            continue; /* a disk row under another size matching: the same grain */
        use_row(u, i);
        c->rows++;
        double y = rate == PAPER_RATE_MASS ? r->mass_rate : r->particle_rate;
        double e = rate == PAPER_RATE_MASS ? r->mass_rate_stderr : r->particle_rate_stderr;
        if (!isfinite(y)) {
            c->clogged_rows++;
            if (c->clogged_n < PAPER_MAX_POINTS) {
                c->clogged_runs[c->clogged_n] = r->runs;
                c->clogged_x[c->clogged_n++] = r->aperture;
            }
            continue;
        }
        if (c->n >= PAPER_MAX_POINTS)
            continue;
        int k = c->n++;
        while (k > 0 && c->x[k - 1] > r->aperture) {
            c->x[k] = c->x[k - 1];
            c->y[k] = c->y[k - 1];
            c->e[k] = c->e[k - 1];
            c->dq[k] = c->dq[k - 1];
            c->de[k] = c->de[k - 1];
            c->runs[k] = c->runs[k - 1];
            c->clogged[k] = c->clogged[k - 1];
            k--;
        }
        c->x[k] = r->aperture;
        c->y[k] = y;
        c->e[k] = e;
        c->dq[k] = r->rate_dimless;
        c->de[k] = r->rate_dimless_stderr;
        c->runs[k] = r->runs;
        c->clogged[k] = r->clogged;
        if (isfinite(r->rate_scale) && !isfinite(c->scale))
            c->scale = r->rate_scale;
    }
    for (int k = 0; k < c->n; k++)
        c->single[k] = c->runs[k] - c->clogged[k] == 1;
}

bool paper_fit_curve(paper_curve *c, char *why, size_t why_len)
{
    c->fitted = false;
    double D[PAPER_MAX_POINTS], q[PAPER_MAX_POINTS], e[PAPER_MAX_POINTS];
    int m = 0;
    for (int i = 0; i < c->n; i++) {
        double qi = c->dq[i], ei = c->de[i];
        /* Older tables without the dimensionless error: scale the dimensional one. */
        if (!isfinite(ei) && isfinite(qi) && qi > 0 && c->y[i] > 0)
            ei = c->e[i] * qi / c->y[i];
        if (!(isfinite(qi) && qi > 0 && isfinite(ei) && ei > 0))
            continue;
        D[m] = c->x[i];
        q[m] = qi;
        e[m] = ei;
        m++;
    }
    if (!isfinite(c->scale) || c->scale <= 0) {
        snprintf(why, why_len, "no fit: the table has no mass_rate_dimensionless");
        return false;
    }
    if (m < 3) {
        snprintf(why, why_len,
                 "no fit: %d aperture(s) with a flow rate and its standard error, "
                 "3 needed",
                 m);
        return false;
    }
    char err[256] = "";
    if (sf_beverloo_fit(D, q, e, (size_t)m, SF_BEVERLOO_FIXED, &c->fit, err, sizeof err) != SF_OK) {
        snprintf(why, why_len, "no fit: %s", err);
        return false;
    }
    c->fitted = true;
    return true;
}

void paper_note_curve(const paper_curve *c, const char *label, const char *why, char *notes,
                      size_t len)
{
    if (c->rows == 0)
        paper_append(notes, len, "%s: no condition in the study folders. ", label);
    else if (c->n == 0)
        paper_append(notes, len, "%s: every run clogged at all %d aperture(s). ", label, c->rows);
    else if (c->clogged_rows > 0)
        paper_append(notes, len, "%s: every run clogged at %d of %d aperture(s). ", label,
                     c->clogged_rows, c->rows);
    if (why && why[0] && c->n > 0)
        paper_append(notes, len, "%s: %s. ", label, why);
}

/* ---- provenance ----------------------------------------------------------------------------- */

static void add_word(char *list, size_t len, const char *w)
{
    if (!w || !w[0])
        return;
    /* whole-word membership test on a comma-separated list */
    size_t wl = strlen(w);
    for (const char *p = list; (p = strstr(p, w)) != NULL; p += wl) {
        bool start = p == list || p[-1] == ' ';
        bool end = p[wl] == '\0' || p[wl] == ',';
        if (start && end)
            return;
    }
    paper_append(list, len, "%s%s", list[0] ? ", " : "", w);
}

static int cmp_ull(const void *a, const void *b)
{
    unsigned long long x = *(const unsigned long long *)a, y = *(const unsigned long long *)b;
    return (x > y) - (x < y);
}

void paper_provenance(const paper_data *d, const paper_used *u, const int *runs, int run_count,
                      sf_paper_item_info *info)
{
    /* Runs are those given, or else those matching the rows used. */
    int cap = d->run_count > 0 ? d->run_count : 1;
    int *sel = malloc((size_t)cap * sizeof *sel);
    unsigned long long *seeds = malloc((size_t)cap * sizeof *seeds);
    if (!sel || !seeds) {
        free(sel);
        free(seeds);
        return;
    }
    int n = 0;
    if (runs) {
        for (int i = 0; i < run_count; i++)
            sel[n++] = runs[i];
    } else {
        for (int r = 0; r < d->run_count; r++)
            for (int k = 0; k < u->n; k++)
                if (d->runs[r].complete && paper_run_matches(&d->runs[r], &d->rows[u->idx[k]])) {
                    sel[n++] = r;
                    break;
                }
    }
    info->conditions = runs ? info->conditions : u->n;
    info->runs = 0;
    info->clogged = 0;
    if (n == 0) {
        /* Only a table: its counts are all there is. */
        for (int k = 0; k < u->n; k++) {
            info->runs += d->rows[u->idx[k]].runs;
            info->clogged += d->rows[u->idx[k]].clogged;
        }
        info->run_wall_time = NAN;
        free(sel);
        free(seeds);
        return;
    }
    double wall = 0;
    bool any_wall = false;
    for (int i = 0; i < n; i++) {
        const paper_run *r = &d->runs[sel[i]];
        info->runs++;
        info->clogged += r->clogged ? 1 : 0;
        seeds[i] = r->seed;
        add_word(info->engines, sizeof info->engines, r->engine);
        add_word(info->versions, sizeof info->versions, r->version);
        if (isfinite(r->wall_time)) {
            wall += r->wall_time;
            any_wall = true;
        }
    }
    info->run_wall_time = any_wall ? wall : NAN;
    qsort(seeds, (size_t)n, sizeof *seeds, cmp_ull);
    int distinct = 0;
    info->seeds[0] = '\0';
    for (int i = 0; i < n; i++) {
        if (i > 0 && seeds[i] == seeds[i - 1])
            continue;
        distinct++;
        if (distinct <= 3)
            paper_append(info->seeds, sizeof info->seeds, "%s%llu", distinct > 1 ? ", " : "",
                         seeds[i]);
    }
    if (distinct > 3)
        paper_append(info->seeds, sizeof info->seeds, ", ...");
    info->seed_count = distinct;
    info->seed_min = seeds[0];
    info->seed_max = seeds[n - 1];
    free(sel);
    free(seeds);
}

/* ---- output files --------------------------------------------------------------------------- */

int paper_write_formats(const char *out_dir, const char *name, const sf_paper_draw_options *o,
                        paper_page_fn fn, void *user, sf_paper_item_info *info, char *msg,
                        size_t len)
{
    const bool want[3] = {o->png, o->pdf, o->svg};
    for (int f = SF_PLOT_PNG; f <= SF_PLOT_SVG; f++) {
        if (!want[f])
            continue;
        char path[1200];
        snprintf(path, sizeof path, "%s/%s.%s", out_dir, name,
                 sf_plot_format_ext((sf_plot_format)f));
        int rc = fn(path, (sf_plot_format)f, user, msg, len);
        if (rc != SF_OK)
            return rc;
        paper_append(info->files, sizeof info->files, "%s%s.%s", info->files[0] ? " " : "", name,
                     sf_plot_format_ext((sf_plot_format)f));
    }
    return SF_OK;
}

/* ---- item records --------------------------------------------------------------------------- */

/* The record of the table's item i. */
static const paper_item_record *record_at(const paper_item_table *t, int i)
{
    return (const paper_item_record *)((const char *)t->items + (size_t)i * t->stride);
}

const paper_item_record *paper_record_find(const paper_item_table *t, int id)
{
    for (int i = 0; i < t->count; i++) {
        const paper_item_record *r = record_at(t, i);
        if (r->id == id)
            return r;
    }
    return NULL;
}

const char *paper_record_name(const paper_item_table *t, int id)
{
    const paper_item_record *r = paper_record_find(t, id);
    return r ? r->name : NULL;
}

const char *const *paper_record_studies(const paper_item_table *t, int id)
{
    static const char *const none[] = {NULL};
    const paper_item_record *r = paper_record_find(t, id);
    return r ? r->studies : none;
}

const char *paper_record_caption(const paper_item_table *t, int id)
{
    const paper_item_record *r = paper_record_find(t, id);
    return r ? r->caption : "";
}

int paper_record_parse(const paper_item_table *t, const char *name, int *id)
{
    if (!name || !id)
        return SF_ERR_INVALID;
    for (int i = 0; i < t->count; i++) {
        const paper_item_record *r = record_at(t, i);
        if (strcmp(name, r->name) == 0) {
            *id = r->id;
            return SF_OK;
        }
    }
    return SF_ERR_INVALID;
}

const char *paper_study_text(const sf_paper_study_text *texts, int count, const char *name,
                             bool quick)
{
    if (!name)
        return NULL;
    for (int i = 0; i < count; i++)
        if (strcmp(texts[i].name, name) == 0 && (texts[i].quick != 0) == quick)
            return texts[i].text;
    return NULL;
}
