/* report.md and report.html: every item with its image, Table I, and the runs behind each. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "paper/paper_internal.h"
#include "siloflow/io.h"
#include "siloflow/status.h"

static void set_msg(char *msg, size_t len, const char *fmt, ...)
{
    if (!msg || len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, len, fmt, ap);
    va_end(ap);
}

/* A growing text buffer. */
typedef struct text {
    char *s;
    size_t n, cap;
    bool failed;
} text;

static void put(text *t, const char *fmt, ...)
{
    if (t->failed)
        return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        size_t room = t->cap - t->n;
        int w = vsnprintf(t->s ? t->s + t->n : NULL, t->s ? room : 0, fmt, ap);
        va_end(ap);
        if (w < 0) {
            t->failed = true;
            return;
        }
        if (t->s && (size_t)w < room) {
            t->n += (size_t)w;
            return;
        }
        size_t cap = t->cap ? t->cap : 4096;
        while (cap < t->n + (size_t)w + 1)
            cap *= 2;
        char *ns = realloc(t->s, cap);
        if (!ns) {
            t->failed = true;
            return;
        }
        t->s = ns;
        t->cap = cap;
    }
}

static void put_html(text *t, const char *s)
{
    for (; s && *s; s++) {
        switch (*s) {
        case '<':
            put(t, "&lt;");
            break;
        case '>':
            put(t, "&gt;");
            break;
        case '&':
            put(t, "&amp;");
            break;
        case '"':
            put(t, "&quot;");
            break;
        default:
            put(t, "%c", *s);
        }
    }
}

static void fmt_time(char *buf, size_t len, double s)
{
    if (!isfinite(s))
        snprintf(buf, len, "not recorded");
    else if (s < 120)
        snprintf(buf, len, "%.1f s", s);
    else if (s < 7200)
        snprintf(buf, len, "%.1f min (%.0f s)", s / 60, s);
    else
        snprintf(buf, len, "%.2f h (%.0f s)", s / 3600, s);
}

/* Which paper a report is of. */
typedef struct report_kind {
    const char *title;
    const char *items;      /* "Table I and Figures 1 to 8" */
    const char *quick_note; /* NULL: none */
    bool table1;            /* Table I and its aperture table first */
    bool avalanches;        /* items count avalanches (the clogging paper) */
    const char *(*name)(int item);
    const char *(*caption)(int item);
} report_kind;

static const char *item_name(const report_kind *k, const sf_paper_item_info *it)
{
    return it->name[0] ? it->name : k->name(it->item);
}

static const char *first_png(const report_kind *k, const sf_paper_item_info *it, char *buf,
                             size_t len)
{
    const char *name = item_name(k, it);
    char want[32];
    snprintf(want, sizeof want, "%s.png", name ? name : "");
    if (strstr(it->files, want)) {
        snprintf(buf, len, "%s", want);
        return buf;
    }
    return NULL;
}

static const char *vector_file(const report_kind *k, const sf_paper_item_info *it, char *buf,
                               size_t len)
{
    const char *name = item_name(k, it);
    const char *ext[2] = {"pdf", "svg"};
    for (int i = 0; i < 2; i++) {
        char want[32];
        snprintf(want, sizeof want, "%s.%s", name ? name : "", ext[i]);
        if (strstr(it->files, want)) {
            snprintf(buf, len, "%s", want);
            return buf;
        }
    }
    return NULL;
}

static void provenance_lines(text *t, const sf_paper_item_info *it, bool avalanches, bool html)
{
    char wall[64];
    fmt_time(wall, sizeof wall, it->run_wall_time);
    const char *li = html ? "<li>" : "- ";
    const char *end = html ? "</li>\n" : "\n";
    if (avalanches)
        put(t,
            "%sconditions: %d; runs: %d; avalanches: %d, of which censored (emptied or time "
            "limit): %d%s",
            li, it->conditions, it->runs, it->avalanches, it->censored, end);
    else
        put(t, "%sconditions: %d; runs: %d, of which clogged: %d (left out of the means)%s", li,
            it->conditions, it->runs, it->clogged, end);
    put(t, "%sseeds: %d distinct", li, it->seed_count);
    if (it->seed_count > 0) {
        put(t, " (");
        html ? put_html(t, it->seeds) : put(t, "%s", it->seeds);
        put(t, ")");
    }
    put(t, "%s", end);
    put(t, "%sengine: ", li);
    html ? put_html(t, it->engines[0] ? it->engines : "not recorded")
         : put(t, "%s", it->engines[0] ? it->engines : "not recorded");
    put(t, "; version: ");
    html ? put_html(t, it->versions[0] ? it->versions : "not recorded")
         : put(t, "%s", it->versions[0] ? it->versions : "not recorded");
    put(t, "%s", end);
    put(t, "%swall time of those runs (sum over runs): %s%s", li, wall, end);
    if (it->notes[0]) {
        put(t, "%snotes: ", li);
        html ? put_html(t, it->notes) : put(t, "%s", it->notes);
        put(t, "%s", end);
    }
}

/* A study table as Markdown and HTML: a shape column, then `ncol` columns of t under head[1..]. */
static void table_rows(text *md, text *h, const sf_table *t, const char *const *head,
                       const char *const *col, int ncol)
{
    put(md, "|");
    put(h, "<table>\n<tr>");
    for (int i = 0; i <= ncol; i++) {
        put(md, " %s |", head[i]);
        put(h, "<th>%s</th>", head[i]);
    }
    put(md, "\n|");
    for (int i = 0; i <= ncol; i++)
        put(md, "---|");
    put(md, "\n");
    put(h, "</tr>\n");
    for (int r = 0; r < sf_table_rows(t); r++) {
        const char *shape = paper_shape_label(sf_table_text_by(t, r, "shape"));
        put(md, "| %s |", shape);
        put(h, "<tr><td>");
        put_html(h, shape);
        put(h, "</td>");
        for (int i = 0; i < ncol; i++) {
            const char *v = sf_table_text_by(t, r, col[i]);
            put(md, " %s |", v[0] ? v : "–");
            put(h, "<td>");
            put_html(h, v[0] ? v : "–");
            put(h, "</td>");
        }
        put(md, "\n");
        put(h, "</tr>\n");
    }
    put(md, "\n");
    put(h, "</table>\n");
}

/* Table I from table1.csv, as Markdown or HTML rows. */
static void table1_block(text *md, text *h, const char *out_dir)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/table1.csv", out_dir);
    sf_table *t = NULL;
    char err[256];
    if (sf_table_read(path, &t, err, sizeof err) != SF_OK) {
        put(md, "Table I was not made: %s\n\n", err);
        put(h, "<p>Table I was not made: ");
        put_html(h, err);
        put(h, "</p>\n");
        return;
    }
    static const char *const head[] = {"Shape",       "C",           "± C",     "k",
                                       "± k",         "χ²/dof",      "C paper", "k paper",
                                       "C / C paper", "k / k paper", "note"};
    static const char *const col[] = {"C",       "C_stderr", "k",       "k_stderr", "chi2_dof",
                                      "C_paper", "k_paper",  "C_ratio", "k_ratio",  "note"};
    table_rows(md, h, t, head, col, 10);
    sf_table_free(t);
}

/* The measured rate at each aperture against the published curve, from table1_apertures.csv. */
static void apertures_block(text *md, text *h, const char *out_dir)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/table1_apertures.csv", out_dir);
    sf_table *t = NULL;
    char err[256];
    if (sf_table_read(path, &t, err, sizeof err) != SF_OK)
        return; /* drawn by an older version, or Table I failed (said above) */
    static const char *const head[] = {"Shape", "D / d", "runs",        "clogged",
                                       "Q̃",     "± Q̃",   "Q̃ paper fit", "Q̃ / paper"};
    static const char *const col[] = {"aperture",         "runs",    "clogged", "Q_dimless",
                                      "Q_dimless_stderr", "Q_paper", "Q_ratio"};
    const char *intro = "The dimensionless rate Q̃ = Q / (ρ √g d^(3/2)) at each aperture (mean and "
                        "standard error over the runs that did not clog) against the paper's "
                        "curve C (D/d − k)^(3/2) with its published C and k. C and k are strongly "
                        "correlated over this narrow range of D, so this is the closer comparison.";
    const char *title = "Flow rate at each aperture against the published fit";
    put(md, "### %s\n\n%s\n\n", title, intro);
    put(h, "<h3 id=\"table1-apertures\">%s</h3>\n<p>", title);
    put_html(h, intro);
    put(h, "</p>\n");
    table_rows(md, h, t, head, col, 7);
    put(md, "[table1_apertures.csv](table1_apertures.csv)\n\n");
    put(h, "<p><a href=\"table1_apertures.csv\">table1_apertures.csv</a></p>\n");
    sf_table_free(t);
}

/* The quick variant's warning that its numbers are not the paper's. */
static void quick_block(text *md, text *h, const report_kind *k, bool quick)
{
    if (!quick || !k->quick_note)
        return;
    put(md, "**%s**\n\n", k->quick_note);
    put(h, "<p><strong>");
    put_html(h, k->quick_note);
    put(h, "</strong></p>\n");
}

/* Table I first, as in the paper's discussion of Figure 2. */
static void table1_section(text *md, text *h, const report_kind *k, const char *out_dir,
                           const sf_paper_item_info *items, int item_count, bool quick)
{
    const sf_paper_item_info *t1 = NULL;
    for (int i = 0; i < item_count; i++)
        if (items[i].item == SF_PAPER_TABLE1)
            t1 = &items[i];
    put(md, "## Table I\n\n%s\n\n", sf_paper_item_caption(SF_PAPER_TABLE1));
    put(h, "<h2 id=\"table1\">Table I</h2>\n<p>%s</p>\n", sf_paper_item_caption(SF_PAPER_TABLE1));
    quick_block(md, h, k, quick);
    table1_block(md, h, out_dir);
    if (t1) {
        put(md, "Runs behind it:\n\n");
        provenance_lines(md, t1, false, false);
        put(md, "\n[table1.csv](table1.csv)\n\n");
        put(h, "<ul class=\"prov\">\n");
        provenance_lines(h, t1, false, true);
        put(h, "</ul>\n<p><a href=\"table1.csv\">table1.csv</a></p>\n");
    }
    apertures_block(md, h, out_dir);
}

static int write_report(const report_kind *k, const char *out_dir, const sf_paper_item_info *items,
                        int item_count, const sf_paper_report_meta *meta, char *msg, size_t msg_len)
{
    if (!out_dir || (!items && item_count > 0)) {
        set_msg(msg, msg_len, "report: an output folder is required");
        return SF_ERR_INVALID;
    }
    sf_paper_report_meta m = {0};
    if (meta)
        m = *meta;
    text md = {0}, h = {0};
    char wall[64];
    fmt_time(wall, sizeof wall, m.wall_time);
    const char *title = k->title;

    put(&md, "# %s\n\n", title);
    put(&md, "Goldberg, Carlevaro and Pugnaloni's %s, regenerated by siloflow %s%s.\n\n", k->items,
        m.version ? m.version : "",
        m.quick ? " (quick, CI-sized variant: fewer grains, "
                  "apertures and realisations)"
                : "");
    if (isfinite(m.wall_time)) {
        put(&md, "- wall time of the studies and the drawing: %s", wall);
        if (m.jobs > 0)
            put(&md, " with %d worker process%s", m.jobs, m.jobs == 1 ? "" : "es");
        put(&md, "\n");
    } else {
        put(&md, "- drawn from existing study folders (nothing run by this command)\n");
    }
    if (m.command)
        put(&md, "- command: `%s`\n", m.command);
    put(&md, "\n");

    put(&h, "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    put(&h, "<title>%s</title>\n", title);
    put(&h, "<style>\nbody{font-family:DejaVu Sans,sans-serif;max-width:1100px;margin:2em auto;"
            "padding:0 1em;color:#111}\nimg{max-width:100%%;height:auto;border:1px solid #ccc}\n"
            "table{border-collapse:collapse;margin:1em 0}\ntd,th{border:1px solid #bbb;"
            "padding:.3em "
            ".6em;text-align:right}\ntd:first-child,th:first-child,td:last-child,th:last-child{"
            "text-align:left}"
            "\nfigure{margin:2em 0}\nfigcaption{margin:.5em 0;font-style:italic}\n"
            ".prov{font-size:90%%;color:#333}\n</style>\n</head>\n<body>\n");
    put(&h, "<h1>%s</h1>\n<p>Goldberg, Carlevaro and Pugnaloni's %s, regenerated by siloflow ",
        title, k->items);
    put_html(&h, m.version ? m.version : "");
    if (m.quick)
        put(&h, " (quick, CI-sized variant: fewer grains, apertures and realisations)");
    put(&h, ".</p>\n<ul>\n");
    if (isfinite(m.wall_time)) {
        put(&h, "<li>wall time of the studies and the drawing: %s", wall);
        if (m.jobs > 0)
            put(&h, " with %d worker process%s", m.jobs, m.jobs == 1 ? "" : "es");
        put(&h, "</li>\n");
    } else {
        put(&h, "<li>drawn from existing study folders (nothing run by this command)</li>\n");
    }
    if (m.command) {
        put(&h, "<li>command: <code>");
        put_html(&h, m.command);
        put(&h, "</code></li>\n");
    }
    put(&h, "</ul>\n");

    if (k->table1)
        table1_section(&md, &h, k, out_dir, items, item_count, m.quick);
    else
        quick_block(&md, &h, k, m.quick);

    for (int i = 0; i < item_count; i++) {
        const sf_paper_item_info *it = &items[i];
        if (k->table1 && it->item == SF_PAPER_TABLE1)
            continue;
        const char *name = item_name(k, it);
        if (!name)
            continue;
        char png[64], vec[64];
        const char *img = first_png(k, it, png, sizeof png);
        const char *vf = vector_file(k, it, vec, sizeof vec);
        put(&md, "## Figure %d\n\n", it->item);
        put(&h, "<h2 id=\"%s\">Figure %d</h2>\n<figure>\n", name, it->item);
        if (img) {
            put(&md, "![Figure %d](%s)\n\n", it->item, img);
            put(&h, "<img src=\"%s\" alt=\"Figure %d\">\n", img, it->item);
        } else {
            put(&md, "Not drawn.\n\n");
            put(&h, "<p><strong>Not drawn.</strong></p>\n");
        }
        const char *caption = it->caption[0] ? it->caption : k->caption(it->item);
        put(&md, "*%s*", caption);
        put(&h, "<figcaption>");
        put_html(&h, caption);
        if (vf) {
            put(&md, " ([%s](%s))", vf, vf);
            put(&h, " (<a href=\"%s\">%s</a>)", vf, vf);
        }
        put(&md, "\n\nRuns behind it:\n\n");
        put(&h, "</figcaption>\n</figure>\n<ul class=\"prov\">\n");
        provenance_lines(&md, it, k->avalanches, false);
        provenance_lines(&h, it, k->avalanches, true);
        put(&md, "\n");
        put(&h, "</ul>\n");
    }
    put(&h, "</body>\n</html>\n");

    int rc = SF_OK;
    if (md.failed || h.failed) {
        set_msg(msg, msg_len, "report: out of memory");
        rc = SF_ERR_NOMEM;
    }
    char path[1200];
    if (rc == SF_OK) {
        snprintf(path, sizeof path, "%s/report.md", out_dir);
        rc = sf_atomic_write(path, md.s, md.n, msg, msg_len);
    }
    if (rc == SF_OK) {
        snprintf(path, sizeof path, "%s/report.html", out_dir);
        rc = sf_atomic_write(path, h.s, h.n, msg, msg_len);
    }
    free(md.s);
    free(h.s);
    return rc;
}

int sf_paper_report(const char *out_dir, const sf_paper_item_info *items, int item_count,
                    const sf_paper_report_meta *meta, char *msg, size_t msg_len)
{
    const report_kind k = {"Flow rate of polygonal grains through a bottleneck: reproduction",
                           "Table I and Figures 1 to 8",
                           sf_paper_quick_note(),
                           true,
                           false,
                           sf_paper_item_name,
                           sf_paper_item_caption};
    return write_report(&k, out_dir, items, item_count, meta, msg, msg_len);
}

int sf_clog_report(const char *out_dir, const sf_paper_item_info *items, int item_count,
                   const sf_paper_report_meta *meta, char *msg, size_t msg_len)
{
    const report_kind k = {"Clogging in two dimensions: effect of particle shape: reproduction",
                           "Figures 1 to 9 of \"Clogging in two-dimensions: effect of particle "
                           "shape\" (J. Stat. Mech. 2018, 113201)",
                           sf_clog_quick_note(),
                           false,
                           true,
                           sf_clog_item_name,
                           sf_clog_item_caption};
    return write_report(&k, out_dir, items, item_count, meta, msg, msg_len);
}
