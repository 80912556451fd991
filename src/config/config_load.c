/*
 * Reading INI text with libinih.
 *
 * The lines are fed to inih through our own reader so that every message can name its line
 * (the packaged inih does not pass line numbers to the handler), so that lines longer than
 * inih's fixed buffer are reported instead of being split, and so that syntax errors and
 * unknown sections are found on every line, not only the first one inih would report.
 */
#include <ctype.h>
#include <errno.h>
#include <ini.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "config_keys.h"
#include "config_load.h"

typedef struct loader {
    sf_config *c;
    const char *name; /* file label in messages */
    FILE *file;       /* source: a file ... */
    const char *text; /* ... or text in memory */
    size_t pos;
    char *line_buf;
    size_t line_cap;
    int line;
    bool read_error;
    sf_msg *m;
    int first_line[SF_CONFIG_MAX_KEYS]; /* where each key was given in this source, 0 = not */
} loader;

/* Next physical line without its end of line, or NULL at the end. */
static char *next_line(loader *L)
{
    if (L->file) {
        errno = 0;
        ssize_t n = getline(&L->line_buf, &L->line_cap, L->file);
        if (n < 0) {
            if (ferror(L->file))
                L->read_error = true;
            return NULL;
        }
    } else {
        if (L->text[L->pos] == '\0')
            return NULL;
        const char *start = L->text + L->pos;
        const char *end = strchr(start, '\n');
        size_t n = end ? (size_t)(end - start) + 1 : strlen(start);
        if (n + 1 > L->line_cap) {
            char *b = realloc(L->line_buf, n + 1);
            if (!b) {
                L->read_error = true;
                return NULL;
            }
            L->line_buf = b;
            L->line_cap = n + 1;
        }
        memcpy(L->line_buf, start, n);
        L->line_buf[n] = '\0';
        L->pos += n;
    }
    char *s = L->line_buf;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == '\r'))
        s[--n] = '\0';
    return s;
}

static char *reader(char *str, int num, void *stream)
{
    loader *L = stream;
    char *s = next_line(L);
    if (!s)
        return NULL;
    L->line++;
    if (L->line == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB &&
        (unsigned char)s[2] == 0xBF)
        s += 3;
    while (isspace((unsigned char)*s))
        s++;
    str[0] = '\0';
    if (*s == '\0' || *s == ';' || *s == '#')
        return str;
    /* Inline comments as inih reads them: ';' after whitespace. */
    for (char *p = s + 1; *p; p++)
        if (*p == ';' && isspace((unsigned char)p[-1])) {
            *p = '\0';
            break;
        }
    size_t n = strlen(s);
    while (n > 0 && isspace((unsigned char)s[n - 1]))
        s[--n] = '\0';
    if (s[0] == '[') {
        if (s[n - 1] != ']') {
            sf_msg_add(L->m, "%s:%d: \"%s\": a section name must end with ']'", L->name, L->line,
                       s);
            return str;
        }
        char section[128];
        size_t k = n - 2 < sizeof section - 1 ? n - 2 : sizeof section - 1;
        memcpy(section, s + 1, k);
        section[k] = '\0';
        char *a = section;
        while (isspace((unsigned char)*a))
            a++;
        size_t an = strlen(a);
        while (an > 0 && isspace((unsigned char)a[an - 1]))
            a[--an] = '\0';
        if (!sf_config_section_known(a)) {
            char hint[80], sections[200];
            sf_config_suggest_section(a, hint, sizeof hint);
            sf_config_all_sections(sections, sizeof sections);
            sf_msg_add(L->m, "%s:%d: unknown section [%s]%s; sections: %s", L->name, L->line, a,
                       hint, sections);
        }
    } else {
        const char *eq = strpbrk(s, "=:");
        if (!eq) {
            sf_msg_add(L->m, "%s:%d: \"%s\": expected \"key = value\", \"[section]\" or a comment",
                       L->name, L->line, s);
            return str;
        }
        if (eq == s) {
            sf_msg_add(L->m, "%s:%d: \"%s\": no key name before '%c'", L->name, L->line, s, *eq);
            return str;
        }
    }
    if (n + 2 > (size_t)num) {
        sf_msg_add(L->m, "%s:%d: line too long (%zu characters; at most %d)", L->name, L->line, n,
                   num - 2);
        return str;
    }
    memcpy(str, s, n + 1);
    return str;
}

static int handler(void *user, const char *section, const char *name, const char *value)
{
    loader *L = user;
    char where[SF_CONFIG_WHERE_LEN];
    snprintf(where, sizeof where, "%s:%d", L->name, L->line);
    if (section[0] == '\0') {
        for (int i = 0; i < sf_config_key_count(); i++) {
            if (strcmp(sf_config_key_at(i)->name, name) == 0) {
                sf_msg_add(L->m, "%s: key \"%s\" is outside any section (did you mean [%s]?)",
                           where, name, sf_config_key_at(i)->section);
                return 1;
            }
        }
        sf_msg_add(L->m, "%s: key \"%s\" is outside any section; put it under a [section]", where,
                   name);
        return 1;
    }
    if (!sf_config_section_known(section))
        return 1; /* reported once, at the section line */
    int i = sf_config_key_find(section, name);
    if (i >= 0 && L->first_line[i] > 0) {
        sf_msg_add(L->m, "%s: %s.%s given twice (first at line %d); give each key once", where,
                   section, name, L->first_line[i]);
        return 1;
    }
    if (sf_config_apply(L->c, section, name, value, where, L->m) == SF_OK && i >= 0)
        L->first_line[i] = L->line;
    return 1;
}

static int run_loader(loader *L)
{
    int rc = ini_parse_stream(reader, L, handler, L);
    free(L->line_buf);
    L->line_buf = NULL;
    if (L->read_error) {
        sf_msg_add(L->m, "%s: read error after line %d: %s", L->name, L->line, strerror(errno));
        return SF_ERR_IO;
    }
    if (rc == -2) {
        sf_msg_add(L->m, "%s: out of memory", L->name);
        return SF_ERR_NOMEM;
    }
    if (rc > 0 && L->m->count == 0)
        sf_msg_add(L->m, "%s:%d: syntax error", L->name, rc);
    return L->m->count ? SF_ERR_INVALID : SF_OK;
}

int sf_config_load_string(sf_config *c, const char *text, const char *name, char *msg,
                          size_t msg_len)
{
    sf_msg m;
    sf_msg_init(&m, msg, msg_len);
    if (!c || !text) {
        sf_msg_add(&m, "internal: missing argument");
        return SF_ERR_INVALID;
    }
    loader L;
    memset(&L, 0, sizeof L);
    L.c = c;
    L.name = name ? name : "(text)";
    L.text = text;
    L.m = &m;
    return run_loader(&L);
}

int sf_config_load_file(sf_config *c, const char *path, char *msg, size_t msg_len)
{
    sf_msg m;
    sf_msg_init(&m, msg, msg_len);
    if (!c || !path) {
        sf_msg_add(&m, "internal: missing argument");
        return SF_ERR_INVALID;
    }
    FILE *f = fopen(path, "r");
    if (!f) {
        sf_msg_add(&m, "%s: cannot read the configuration file: %s", path, strerror(errno));
        return SF_ERR_IO;
    }
    struct stat st;
    if (fstat(fileno(f), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(f);
        sf_msg_add(&m, "%s: is a directory, not a configuration file", path);
        return SF_ERR_IO;
    }
    loader L;
    memset(&L, 0, sizeof L);
    L.c = c;
    L.name = path;
    L.file = f;
    L.m = &m;
    int rc = run_loader(&L);
    fclose(f);
    return rc;
}
