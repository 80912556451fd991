/*
 * The INI grammar shared by configuration and study files (see ini.h).
 *
 * libinih, used before, reads through a fixed 200-byte line buffer, takes indented lines as
 * continuations of the previous value and gives no line numbers; the rules below are the ones
 * the two parsers had each added around it, now in one place and without those limits.
 */
#include "ini.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "siloflow/config.h"

/* ---- messages ------------------------------------------------------------------------------ */

void sf_ini_where(char *buf, size_t len, const char *name, int line)
{
    if (!buf || len == 0)
        return;
    char num[24];
    snprintf(num, sizeof num, ":%d", line);
    size_t nn = strlen(name), ln = strlen(num);
    if (nn + ln + 1 <= len) {
        snprintf(buf, len, "%s%s", name, num);
        return;
    }
    if (len < ln + 4 + 1) {
        snprintf(buf, len, "%s", num + 1);
        return;
    }
    size_t keep = len - 1 - ln - 3;
    snprintf(buf, len, "...%s%s", name + nn - keep, num);
}

void sf_ini_quote(char *buf, size_t len, const char *text, size_t max)
{
    if (!buf || len == 0)
        return;
    size_t o = 0, i = 0;
    for (; text[i] && o + 5 < len && i < max; i++) {
        unsigned char ch = (unsigned char)text[i];
        if (ch < 0x20 || ch == 0x7f)
            o += (size_t)snprintf(buf + o, len - o, "\\x%02X", ch);
        else
            buf[o++] = (char)ch;
    }
    if (text[i] && o + 4 <= len) {
        memcpy(buf + o, "...", 3);
        o += 3;
    }
    buf[o < len ? o : len - 1] = '\0';
}

/* ---- reading a file ------------------------------------------------------------------------ */

static void put_msg(char *msg, size_t msg_len, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void put_msg(char *msg, size_t msg_len, const char *fmt, ...)
{
    if (!msg || msg_len == 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, msg_len, fmt, ap);
    va_end(ap);
}

static const char *kind_of(mode_t m)
{
    if (S_ISDIR(m))
        return "a directory";
    if (S_ISCHR(m))
        return "a character device";
    if (S_ISBLK(m))
        return "a block device";
    if (S_ISFIFO(m))
        return "a pipe";
    if (S_ISSOCK(m))
        return "a socket";
    return "not a regular file";
}

int sf_ini_read_file(const char *path, const char *what, char **text, size_t *len, char *msg,
                     size_t msg_len)
{
    *text = NULL;
    *len = 0;
    /* O_NONBLOCK so that opening a pipe does not wait for a writer. */
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) {
        put_msg(msg, msg_len, "%s: cannot read the %s: %s", path, what, strerror(errno));
        return SF_ERR_IO;
    }
    struct stat st;
    if (fstat(fd, &st) != 0) {
        put_msg(msg, msg_len, "%s: cannot read the %s: %s", path, what, strerror(errno));
        close(fd);
        return SF_ERR_IO;
    }
    if (!S_ISREG(st.st_mode)) {
        put_msg(msg, msg_len, "%s: is %s; a %s must be a regular file", path, kind_of(st.st_mode),
                what);
        close(fd);
        return SF_ERR_IO;
    }
    if (st.st_size > SF_INI_MAX_BYTES) {
        put_msg(msg, msg_len, "%s: is %lld bytes; a %s is at most %d bytes", path,
                (long long)st.st_size, what, SF_INI_MAX_BYTES);
        close(fd);
        return SF_ERR_IO;
    }
    /* One byte more than allowed, so a file that grew since fstat is seen to be too long. */
    char *buf = malloc((size_t)SF_INI_MAX_BYTES + 2);
    if (!buf) {
        put_msg(msg, msg_len, "%s: out of memory reading the %s", path, what);
        close(fd);
        return SF_ERR_NOMEM;
    }
    size_t n = 0;
    while (n <= (size_t)SF_INI_MAX_BYTES) {
        ssize_t r = read(fd, buf + n, (size_t)SF_INI_MAX_BYTES + 1 - n);
        if (r < 0 && errno == EINTR)
            continue;
        if (r < 0) {
            put_msg(msg, msg_len, "%s: read error: %s", path, strerror(errno));
            free(buf);
            close(fd);
            return SF_ERR_IO;
        }
        if (r == 0)
            break;
        n += (size_t)r;
    }
    close(fd);
    if (n > (size_t)SF_INI_MAX_BYTES) {
        put_msg(msg, msg_len, "%s: is more than %d bytes; a %s is at most %d bytes", path,
                SF_INI_MAX_BYTES, what, SF_INI_MAX_BYTES);
        free(buf);
        return SF_ERR_IO;
    }
    buf[n] = '\0';
    char *shrunk = realloc(buf, n + 1);
    *text = shrunk ? shrunk : buf;
    *len = n;
    return SF_OK;
}

/* ---- the grammar --------------------------------------------------------------------------- */

typedef struct seen_key {
    char *section, *key;
    int line;
} seen_key;

typedef struct parser {
    const char *name;
    const sf_ini_sink *sink;
    int errors;
    bool nomem;
    seen_key *seen;
    int nseen, cap;
} parser;

static void report(parser *P, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void report(parser *P, const char *fmt, ...)
{
    P->errors++;
    char text[1024];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    P->sink->error(P->sink->user, text);
}

static bool blank(char ch)
{
    return ch == ' ' || ch == '\t' || ch == '\f' || ch == '\v';
}

static char *trim(char *s)
{
    while (blank(*s))
        s++;
    size_t n = strlen(s);
    while (n > 0 && blank(s[n - 1]))
        s[--n] = '\0';
    return s;
}

/* First line of `key` in `section`, or 0; remembers it at `line` when new. */
static int seen_before(parser *P, const char *section, const char *key, int line)
{
    for (int i = 0; i < P->nseen; i++)
        if (strcmp(P->seen[i].section, section) == 0 && strcmp(P->seen[i].key, key) == 0)
            return P->seen[i].line;
    if (P->nseen == P->cap) {
        int cap = P->cap ? 2 * P->cap : 16;
        seen_key *s = realloc(P->seen, (size_t)cap * sizeof *s);
        if (!s) {
            P->nomem = true;
            return 0;
        }
        P->seen = s;
        P->cap = cap;
    }
    char *a = strdup(section), *b = strdup(key);
    if (!a || !b) {
        free(a);
        free(b);
        P->nomem = true;
        return 0;
    }
    P->seen[P->nseen++] = (seen_key){a, b, line};
    return 0;
}

/* A key before any [section]: name the section it belongs to when it is a known key name. */
static void outside_section(parser *P, const char *where, const char *key)
{
    for (int i = 0; i < sf_config_key_count(); i++) {
        const sf_config_key *k = sf_config_key_at(i);
        if (strcmp(k->name, key) == 0) {
            report(P, "%s: key \"%s\" is outside any section (did you mean [%s]?)", where, key,
                   k->section);
            return;
        }
    }
    char q[80];
    sf_ini_quote(q, sizeof q, key, 60);
    report(P, "%s: key \"%s\" is outside any section; put it under a [section]", where, q);
}

static void parse_line(parser *P, char *s, int line, char **section, bool *section_ok)
{
    char where[SF_CONFIG_WHERE_LEN];
    sf_ini_where(where, sizeof where, P->name, line);
    s = trim(s);
    if (*s == '\0' || *s == ';' || *s == '#')
        return;
    for (char *p = s + 1; *p; p++)
        if (*p == ';' && blank(p[-1])) {
            *p = '\0';
            break;
        }
    s = trim(s);
    char q[96];
    sf_ini_quote(q, sizeof q, s, 72);
    if (s[0] == '[') {
        char *close = strchr(s, ']');
        if (!close) {
            report(P, "%s: \"%s\": a section line must end with ']'", where, q);
            return;
        }
        *close = '\0';
        char *after = trim(close + 1);
        char *name = trim(s + 1);
        if (*after && *after != ';' && *after != '#') {
            char qa[96];
            sf_ini_quote(qa, sizeof qa, after, 60);
            report(P, "%s: \"%s\" after [%s]: nothing may follow a section name on its line; "
                      "put each key = value on a line of its own",
                   where, qa, name);
            /* The section still applies, so its keys are checked (and not reported as
             * outside any section). */
        }
        if (*name == '\0') {
            report(P, "%s: \"%s\": empty section name", where, q);
            *section_ok = false;
            return;
        }
        char *copy = strdup(name);
        if (!copy) {
            P->nomem = true;
            return;
        }
        free(*section);
        *section = copy;
        int bad = P->sink->section(P->sink->user, copy, where);
        if (bad)
            P->errors++;
        *section_ok = !bad;
        return;
    }
    char *eq = strpbrk(s, "=:");
    if (!eq) {
        report(P, "%s: \"%s\": expected \"key = value\", \"[section]\" or a comment", where, q);
        return;
    }
    if (eq == s) {
        report(P, "%s: \"%s\": no key name before '%c'", where, q, *eq);
        return;
    }
    *eq = '\0';
    char *key = trim(s);
    char *value = trim(eq + 1);
    if (!*section) {
        outside_section(P, where, key);
        return;
    }
    if (!*section_ok)
        return; /* reported once, at the section line */
    int first = seen_before(P, *section, key, line);
    if (first > 0) {
        char qk[80];
        sf_ini_quote(qk, sizeof qk, key, 60);
        report(P, "%s: %s.%s is given twice (first at line %d); give each key once", where,
               *section, qk, first);
        return;
    }
    if (P->sink->entry(P->sink->user, *section, key, value, where, line))
        P->errors++;
}

int sf_ini_parse(const char *text, size_t len, const char *name, const sf_ini_sink *sink)
{
    parser P = {.name = name ? name : "(text)", .sink = sink};
    char *section = NULL;
    bool section_ok = false;
    char *buf = NULL;
    size_t cap = 0;
    size_t pos = 0;
    int line = 0;
    /* A UTF-8 byte order mark is not part of the first line. */
    if (len >= 3 && memcmp(text, "\xEF\xBB\xBF", 3) == 0)
        pos = 3;
    while (pos < len && !P.nomem) {
        line++;
        size_t end = pos;
        int bad = -1;
        while (end < len && text[end] != '\n' && text[end] != '\r') {
            unsigned char ch = (unsigned char)text[end];
            if (bad < 0 && ((ch < 0x20 && !blank((char)ch)) || ch == 0x7f))
                bad = (int)ch;
            end++;
        }
        if (bad >= 0) {
            char where[SF_CONFIG_WHERE_LEN];
            sf_ini_where(where, sizeof where, P.name, line);
            report(&P,
                   "%s: byte 0x%02X (a %s): not a text file; NUL and control characters other "
                   "than tab and form feed are refused",
                   where, (unsigned)bad, bad == 0 ? "NUL" : "control character");
            break;
        }
        size_t n = end - pos;
        if (n + 1 > cap) {
            char *b = realloc(buf, n + 1);
            if (!b) {
                P.nomem = true;
                break;
            }
            buf = b;
            cap = n + 1;
        }
        memcpy(buf, text + pos, n);
        buf[n] = '\0';
        parse_line(&P, buf, line, &section, &section_ok);
        pos = end;
        if (pos < len && text[pos] == '\r')
            pos++;
        if (pos < len && text[pos] == '\n' && (pos == end || text[end] == '\r'))
            pos++;
        if (P.errors >= SF_INI_MAX_ERRORS && pos < len) {
            char where[SF_CONFIG_WHERE_LEN];
            sf_ini_where(where, sizeof where, P.name, line);
            report(&P, "%s: too many errors; the rest of the file was not read", where);
            break;
        }
    }
    free(buf);
    free(section);
    for (int i = 0; i < P.nseen; i++) {
        free(P.seen[i].section);
        free(P.seen[i].key);
    }
    free(P.seen);
    if (P.nomem) {
        report(&P, "%s: out of memory while parsing", P.name);
        return -1;
    }
    return P.errors;
}
