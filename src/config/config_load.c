/*
 * Reading configuration files: the shared INI grammar (ini.h) feeding sf_config_apply, so every
 * message names its line and every problem of the file is reported.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config_keys.h"
#include "config_load.h"
#include "ini.h"

typedef struct loader {
    sf_config *c;
    sf_msg *m;
} loader;

static int on_section(void *user, const char *section, const char *where)
{
    loader *L = user;
    if (sf_config_section_known(section))
        return 0;
    char hint[80], sections[200], q[80];
    sf_config_suggest_section(section, hint, sizeof hint);
    sf_config_all_sections(sections, sizeof sections);
    sf_ini_quote(q, sizeof q, section, 60);
    sf_msg_add(L->m, "%s: unknown section [%s]%s; sections: %s", where, q, hint, sections);
    return 1;
}

static int on_entry(void *user, const char *section, const char *name, const char *value,
                    const char *where, int line)
{
    (void)line;
    loader *L = user;
    return sf_config_apply(L->c, section, name, value, where, L->m) == SF_OK ? 0 : 1;
}

static void on_error(void *user, const char *message)
{
    loader *L = user;
    sf_msg_add(L->m, "%s", message);
}

static int load_text(sf_config *c, const char *text, size_t len, const char *name, sf_msg *m)
{
    loader L = {c, m};
    const sf_ini_sink sink = {&L, on_section, on_entry, on_error};
    int rc = sf_ini_parse(text, len, name, &sink);
    if (rc < 0)
        return SF_ERR_NOMEM;
    return m->count ? SF_ERR_INVALID : SF_OK;
}

int sf_config_load_buffer(sf_config *c, const char *text, size_t len, const char *name,
                          char *msg, size_t msg_len)
{
    sf_msg m;
    sf_msg_init(&m, msg, msg_len);
    if (!c || (!text && len)) {
        sf_msg_add(&m, "internal: missing argument");
        return SF_ERR_INVALID;
    }
    return load_text(c, text ? text : "", len, name ? name : "(text)", &m);
}

int sf_config_load_string(sf_config *c, const char *text, const char *name, char *msg,
                          size_t msg_len)
{
    return sf_config_load_buffer(c, text, text ? strlen(text) : 0, name, msg, msg_len);
}

int sf_config_load_file(sf_config *c, const char *path, char *msg, size_t msg_len)
{
    sf_msg m;
    sf_msg_init(&m, msg, msg_len);
    if (!c || !path) {
        sf_msg_add(&m, "internal: missing argument");
        return SF_ERR_INVALID;
    }
    char *text;
    size_t len;
    int rc = sf_ini_read_file(path, "configuration file", &text, &len, msg, msg_len);
    if (rc != SF_OK)
        return rc;
    rc = load_text(c, text, len, path, &m);
    free(text);
    return rc;
}
