/*
 * The one INI grammar of configuration files and study files (docs/cli.md, "File format").
 *
 * A file is read whole (a regular file of at most SF_INI_MAX_BYTES bytes), then split into
 * lines at "\n", "\r\n" or a lone "\r". Each line, trimmed of blanks (space, tab, form feed,
 * vertical tab), is one of:
 *   - empty, or a comment: starts with ';' or '#';
 *   - "[name]": a section header; blanks around the name are ignored, nothing may follow ']'
 *     but a comment (';' or '#');
 *   - "key = value" (or "key: value"): split at the first '=' or ':'; key and value trimmed.
 * Anything after a ';' that follows a blank is a comment. There are no continuation lines (an
 * indented line is a line like any other). A NUL or other control character makes the file
 * refused as a whole (not text). A key given twice in one section is refused. Lines may be of
 * any length.
 *
 * The grammar knows nothing of which sections and keys exist: the two parsers (config_load.c,
 * study_file.c) are told of every section and entry and report what they refuse.
 */
#ifndef SILOFLOW_CONFIG_INI_H
#define SILOFLOW_CONFIG_INI_H

#include <stddef.h>

/** Largest configuration or study file read, in bytes. */
#define SF_INI_MAX_BYTES (1024 * 1024)
/** Parsing stops after this many errors. */
#define SF_INI_MAX_ERRORS 100

typedef struct sf_ini_sink {
    void *user;
    /* A section header. Returns 0 when the section is known; otherwise it has reported it,
     * and the entries under it are skipped without more messages. */
    int (*section)(void *user, const char *name, const char *where);
    /* One entry of a known section (or of section "" before any header). Returns 0, or 1
     * when it reported an error. */
    int (*entry)(void *user, const char *section, const char *key, const char *value,
                 const char *where, int line);
    /* One error message (no trailing newline). */
    void (*error)(void *user, const char *message);
} sf_ini_sink;

/**
 * Parses len bytes of text (which may hold NUL bytes; they are refused). `name` labels the
 * lines in messages ("NAME:LINE"). Returns the number of errors reported (0 = clean), or -1
 * when memory ran out (reported too).
 */
int sf_ini_parse(const char *text, size_t len, const char *name, const sf_ini_sink *sink);

/**
 * Reads a configuration or study file whole. Refuses (with a message naming the path, and
 * `what`, e.g. "configuration file") anything but a regular file of at most SF_INI_MAX_BYTES
 * bytes. Returns SF_OK with *text malloc'ed and NUL-terminated and *len its length (the text
 * may hold NUL bytes before that), SF_ERR_IO or SF_ERR_NOMEM.
 */
int sf_ini_read_file(const char *path, const char *what, char **text, size_t *len, char *msg,
                     size_t msg_len);

/** "NAME:LINE" in at most len bytes, shortening NAME from the left ("...tail:LINE"). */
void sf_ini_where(char *buf, size_t len, const char *name, int line);

/** Text for quoting in messages: control bytes as \xNN, cut to about max bytes with "...". */
void sf_ini_quote(char *buf, size_t len, const char *text, size_t max);

#endif
