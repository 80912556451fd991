/* Study values: comma lists and start:stop:step ranges; realisation seeds. */
#include "siloflow/study.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/status.h"
#include "study_internal.h"

uint64_t sf_study_seed(uint64_t base_seed, int realization)
{
    /* SplitMix64: consecutive outputs are well mixed even for small, related base seeds. */
    uint64_t z = base_seed + (uint64_t)(realization + 1) * UINT64_C(0x9E3779B97F4A7C15);
    z = (z ^ (z >> 30)) * UINT64_C(0xBF58476D1CE4E5B9);
    z = (z ^ (z >> 27)) * UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

void sf_study_free_values(char **values, int count)
{
    if (!values)
        return;
    for (int i = 0; i < count; i++)
        free(values[i]);
    free(values);
}

/* Whole text is one finite number. */
static int parse_number(const char *s, double *out)
{
    if (!*s)
        return -1;
    char *end = NULL;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || end == s || *end || !isfinite(v))
        return -1;
    *out = v;
    return 0;
}

static int is_integer_literal(const char *s)
{
    if (*s == '+' || *s == '-')
        s++;
    if (!*s)
        return 0;
    for (; *s; s++)
        if (!isdigit((unsigned char)*s))
            return 0;
    return 1;
}

/* Shortest text that reads back to exactly x, in plain notation when that is not longer than
 * a few digits ("20", "0.5", "1e-07"), so "6.0" and "6" name the same value. */
void sf_study_format_number(double x, char *buf, size_t len)
{
    if (!buf || len == 0)
        return;
    if (x == 0.0)
        x = 0.0; /* no "-0" */
    double ax = fabs(x);
    if (ax >= 1e-4 && ax < 1e15) {
        for (int prec = 0; prec <= 17; prec++) {
            snprintf(buf, len, "%.*f", prec, x);
            if (strtod(buf, NULL) == x)
                return;
        }
    }
    for (int prec = 1; prec <= 17; prec++) {
        snprintf(buf, len, "%.*g", prec, x);
        if (strtod(buf, NULL) == x)
            return;
    }
}

static char *trim(char *s)
{
    while (isspace((unsigned char)*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && isspace((unsigned char)e[-1]))
        *--e = '\0';
    return s;
}

typedef struct value_list {
    char **v;
    int n, cap;
} value_list;

static int push(value_list *l, const char *text)
{
    if (l->n == l->cap) {
        int cap = l->cap ? 2 * l->cap : 8;
        char **v = realloc(l->v, (size_t)cap * sizeof *v);
        if (!v)
            return SF_ERR_NOMEM;
        l->v = v;
        l->cap = cap;
    }
    l->v[l->n] = strdup(text);
    if (!l->v[l->n])
        return SF_ERR_NOMEM;
    l->n++;
    return SF_OK;
}

static int expand_range(char *item, value_list *l, char *msg, size_t msg_len)
{
    char *parts[3];
    int np = 0;
    char *p = item;
    for (;;) {
        char *colon = strchr(p, ':');
        if (np == 3) {
            np = 4;
            break;
        }
        parts[np++] = p;
        if (!colon)
            break;
        *colon = '\0';
        p = colon + 1;
    }
    double v[3];
    if (np != 3) {
        snprintf(msg, msg_len, "a range is start:stop:step (three numbers)");
        return SF_ERR_INVALID;
    }
    for (int i = 0; i < 3; i++) {
        char *t = trim(parts[i]);
        if (parse_number(t, &v[i]) != 0) {
            static const char *const what[] = {"start", "stop", "step"};
            snprintf(msg, msg_len, "range %s '%s' is not a number (a range is start:stop:step)",
                     what[i], t);
            return SF_ERR_INVALID;
        }
    }
    if (!(v[2] > 0.0)) {
        snprintf(msg, msg_len, "range step %g must be > 0", v[2]);
        return SF_ERR_INVALID;
    }
    if (v[1] < v[0]) {
        snprintf(msg, msg_len, "range stop %g is below its start %g", v[1], v[0]);
        return SF_ERR_INVALID;
    }
    /* Relative slack so 0.1:0.5:0.1 includes 0.5 despite rounding. */
    double steps = floor((v[1] - v[0]) / v[2] + 1e-9);
    if (steps + 1.0 > SF_STUDY_MAX_VALUES - l->n) {
        if (steps + 1.0 < 1e9)
            snprintf(msg, msg_len, "range gives %.0f values, more than the %d allowed",
                     steps + 1.0, SF_STUDY_MAX_VALUES);
        else
            snprintf(msg, msg_len, "range gives about %.3g values, more than the %d allowed",
                     steps + 1.0, SF_STUDY_MAX_VALUES);
        return SF_ERR_INVALID;
    }
    for (long i = 0; i <= (long)steps; i++) {
        char buf[64];
        double x = v[0] + (double)i * v[2];
        /* Values a hair past stop come from the slack above: use stop itself. */
        if (x > v[1])
            x = v[1];
        /* Round to 12 significant digits so 0.1*3 prints as 0.3, not 0.30000000000000004. */
        char tmp[64];
        snprintf(tmp, sizeof tmp, "%.12g", x);
        sf_study_format_number(strtod(tmp, NULL), buf, sizeof buf);
        int rc = push(l, buf);
        if (rc)
            return rc;
    }
    return SF_OK;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

int sf_study_expand_value(const char *text, char ***values, int *count, char *msg, size_t msg_len)
{
    char dummy[1];
    if (!msg || !msg_len) {
        msg = dummy;
        msg_len = sizeof dummy;
    }
    msg[0] = '\0';
    if (!text || !values || !count) {
        snprintf(msg, msg_len, "null argument");
        return SF_ERR_INVALID;
    }
    *values = NULL;
    *count = 0;
    char *copy = strdup(text);
    if (!copy)
        return SF_ERR_NOMEM;
    value_list l = {0};
    int rc = SF_OK;
    int item_no = 0;
    char *p = copy;
    for (;;) {
        char *comma = strchr(p, ',');
        if (comma)
            *comma = '\0';
        char *item = trim(p);
        item_no++;
        if (!*item) {
            snprintf(msg, msg_len, "item %d of the list is empty", item_no);
            rc = SF_ERR_INVALID;
            break;
        }
        double x;
        if (strchr(item, ':')) {
            rc = expand_range(item, &l, msg, msg_len);
        } else if (!is_integer_literal(item) && parse_number(item, &x) == 0) {
            char buf[64];
            sf_study_format_number(x, buf, sizeof buf);
            rc = push(&l, buf);
        } else {
            rc = l.n < SF_STUDY_MAX_VALUES ? push(&l, item) : SF_ERR_INVALID;
            if (rc == SF_ERR_INVALID)
                snprintf(msg, msg_len, "more than %d values", SF_STUDY_MAX_VALUES);
        }
        if (rc || !comma)
            break;
        p = comma + 1;
    }
    free(copy);
    if (rc == SF_OK && l.n > 1) {
        /* Repeats would make two runs of one condition under one name. */
        char **sorted = malloc((size_t)l.n * sizeof *sorted);
        if (!sorted) {
            rc = SF_ERR_NOMEM;
        } else {
            memcpy(sorted, l.v, (size_t)l.n * sizeof *sorted);
            qsort(sorted, (size_t)l.n, sizeof *sorted, cmp_str);
            for (int i = 1; i < l.n; i++)
                if (strcmp(sorted[i - 1], sorted[i]) == 0) {
                    snprintf(msg, msg_len, "value '%s' is listed twice", sorted[i]);
                    rc = SF_ERR_INVALID;
                    break;
                }
            free(sorted);
        }
    }
    if (rc == SF_ERR_NOMEM)
        snprintf(msg, msg_len, "out of memory");
    if (rc) {
        sf_study_free_values(l.v, l.n);
        return rc;
    }
    *values = l.v;
    *count = l.n;
    return SF_OK;
}
