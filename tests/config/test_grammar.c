/* One table of INI inputs through both parsers, the configuration loader and the study parser:
 * each row is accepted or refused by both, with the same message, and read the same way. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>

#include "config/ini.h"
#include "siloflow/config.h"
#include "siloflow/study.h"

typedef struct row {
    const char *text;
    size_t len;           /* 0: strlen(text) */
    int ok;               /* accepted by both */
    const char *fragment; /* in both messages when refused */
    const char *key;      /* when accepted: this key ... */
    const char *value;    /* ... reads this value in both */
} row;

static const row rows[] = {
    /* Section headers: blanks inside the brackets are trimmed, never a silent unknown section. */
    {"[ grains ]\ncount = 150\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains ]\ncount = 150\n", 0, 1, NULL, "grains.count", "150"},
    {"[\tgrains\f]\ncount = 150\n", 0, 1, NULL, "grains.count", "150"},
    {"  [grains]  ; the grains\ncount = 150\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains]# the grains\ncount = 150\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains];\ncount = 150\n", 0, 1, NULL, "grains.count", "150"},
    /* Text after ']' is refused by both. */
    {"[silo] aperture = 6, 8\n", 0, 0, "nothing may follow a section name", NULL, NULL},
    {"[silo] aperture = 6\n", 0, 0, "\"aperture = 6\" after [silo]", NULL, NULL},
    {"[silo\naperture = 6\n", 0, 0, "a section line must end with ']'", NULL, NULL},
    {"[]\n", 0, 0, "empty section name", NULL, NULL},
    /* Unknown sections, empty or not, are refused. */
    {"[nosuch]\n", 0, 0, "unknown section [nosuch]", NULL, NULL},
    {"[grain]\ncount = 150\n", 0, 0, "unknown section [grain] (did you mean [grains]?)", NULL,
     NULL},
    /* A key given twice. */
    {"[grains]\ncount = 150\ncount = 160\n", 0, 0,
     "s.ini:3: grains.count is given twice (first at line 2)", NULL, NULL},
    {"[grains]\ncount = 150\n[silo]\n[grains]\ncount = 160\n", 0, 0, "given twice", NULL, NULL},
    /* Indented keys are keys, not continuations of the previous value. */
    {"[grains]\n  count = 150\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains]\ncount = 150\n    friction = 0.3\n", 0, 1, NULL, "grains.friction", "0.3"},
    {"[grains]\ncount = 150\n\tfriction = 0.3\n", 0, 1, NULL, "grains.count", "150"},
    /* Integers are integers as written. */
    {"[grains]\ncount = 200.0\n", 0, 0, "\"200.0\" is not an integer", NULL, NULL},
    {"[grains]\ncount = 1e2\n", 0, 0, "\"1e2\" is not an integer", NULL, NULL},
    {"[grains]\ncount = 0x10\n", 0, 0, "\"0x10\" is not an integer", NULL, NULL},
    {"[grains]\ncount = +150\n", 0, 1, NULL, "grains.count", "150"},
    {"[silo]\naperture = 0x6\n", 0, 0, "\"0x6\" is not a decimal number", NULL, NULL},
    {"[silo]\naperture = 6.0\n", 0, 1, NULL, "silo.aperture", "6"},
    /* Booleans in any case. */
    {"[fields]\nenabled = TRUE\n", 0, 1, NULL, "fields.enabled", "true"},
    {"[output]\nsnapshots = Off\n", 0, 1, NULL, "output.snapshots", "false"},
    {"[output]\nsnapshots = maybe\n", 0, 0, "\"maybe\" is not a boolean", NULL, NULL},
    /* Numbers a double cannot hold are named as such. */
    {"[grains]\ndensity = 1e-320\n", 0, 0, "too close to zero", NULL, NULL},
    {"[grains]\ndensity = 1e400\n", 0, 0, "too large to be represented", NULL, NULL},
    {"[grains]\ndensity = nan\n", 0, 0, "is not a finite number", NULL, NULL},
    /* Lines of any length are read whole: a long comment never ends in a key ... */
    {"; xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx"
     "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx"
     "xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx aperture = 9\n[silo]\n",
     0, 1, NULL, "silo.aperture", "10"},
    /* ... and a long value line is one value. */
    {"[silo]\naperture = 6                                                                     "
     "                                                                                         "
     "                                                                                  ; D\n",
     0, 1, NULL, "silo.aperture", "6"},
    /* Line ends: LF, CRLF, CR alone; a byte order mark. */
    {"[grains]\r\ncount = 150\r\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains]\rcount = 150\rfriction = 0.25\r", 0, 1, NULL, "grains.friction", "0.25"},
    {"\xEF\xBB\xBF[grains]\ncount = 150\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains]\n\ncount = 150", 0, 1, NULL, "grains.count", "150"},
    /* NUL and control bytes: not text. */
    {"[grains]\ncount = 15\0 0\n", 22, 0, "s.ini:2: byte 0x00 (a NUL)", NULL, NULL},
    {"[grains]\ncount = 1\x01\n", 0, 0, "byte 0x01 (a control character): not a text file", NULL,
     NULL},
    {"\x7f" "ELF\x02\x01\x01", 0, 0, "not a text file", NULL, NULL},
    /* Lines that are neither. */
    {"count = 150\n", 0, 0, "s.ini:1: key \"count\" is outside any section (did you mean [grains]?)",
     NULL, NULL},
    {"[grains]\ncount 150\n", 0, 0, "\"count 150\": expected \"key = value\"", NULL, NULL},
    {"[grains]\n= 150\n", 0, 0, "no key name before '='", NULL, NULL},
    {"[grains]\ncount: 150\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains]\ncount =\n", 0, 0, "grains.count", NULL, NULL},
    {"[grains]\ncuont = 150\n", 0, 0, "unknown key grains.cuont (did you mean grains.count?)", NULL,
     NULL},
    {"[grains]\nshape = Disk\n", 0, 0, "\"Disk\" is not allowed (did you mean \"disk\"?)", NULL,
     NULL},
    {"[grains]\ncount = 150 ; inline\n", 0, 1, NULL, "grains.count", "150"},
    {"[grains]\ncount = 150;not a comment\n", 0, 0, "\"150;not a comment\" is not an integer",
     NULL, NULL},
    {"", 0, 1, NULL, "grains.count", "2000"},
};

static void check_row(const row *r)
{
    const size_t len = r->len ? r->len : strlen(r->text);
    char cmsg[8192], smsg[8192];
    sf_config c;
    sf_config_default(&c);
    int crc = sf_config_load_buffer(&c, r->text, len, "s.ini", cmsg, sizeof cmsg);
    if (crc == SF_OK)
        crc = sf_config_resolve(&c, cmsg, sizeof cmsg);
    sf_study *st = NULL;
    int src = sf_study_load_buffer(r->text, len, "s.ini", &st, smsg, sizeof smsg);
    if ((crc == SF_OK) != r->ok || (src == SF_OK) != r->ok)
        fail_msg("row \"%s\": expected %s; configuration %d (%s), study %d (%s)", r->text,
                 r->ok ? "accepted" : "refused", crc, cmsg, src, smsg);
    if (!r->ok) {
        if (r->fragment && (!strstr(cmsg, r->fragment) || !strstr(smsg, r->fragment)))
            fail_msg("row \"%s\": expected \"%s\" in both messages:\n%s\n--\n%s", r->text,
                     r->fragment, cmsg, smsg);
        return;
    }
    sf_study_run run;
    sf_config sc;
    char m[2048];
    assert_int_equal(sf_study_run_at(st, 0, &run), SF_OK);
    assert_int_equal(sf_study_run_config(st, &run, &sc, m, sizeof m), SF_OK);
    const int i = sf_config_key_find(strtok(strcpy(m, r->key), "."), strchr(r->key, '.') + 1);
    assert_true(i >= 0);
    char cv[64], sv[64];
    sf_config_value_string(&c, i, cv, sizeof cv);
    sf_config_value_string(&sc, i, sv, sizeof sv);
    if (strcmp(cv, r->value) != 0 || strcmp(sv, r->value) != 0)
        fail_msg("row \"%s\": %s is %s (configuration) and %s (study), expected %s", r->text,
                 r->key, cv, sv, r->value);
    sf_study_free(st);
}

static void test_table_through_both_parsers(void **state)
{
    (void)state;
    for (size_t k = 0; k < sizeof rows / sizeof rows[0]; k++)
        check_row(&rows[k]);
}

/* Study-only keys follow the same value rules. */
static void test_sweep_keys(void **state)
{
    (void)state;
    char msg[4096];
    sf_study *st = NULL;
    assert_int_equal(sf_study_load_string("[sweep]\nreuse_packing = FALSE\n[silo]\naperture = 5, 6\n",
                                          "s.ini", &st, msg, sizeof msg),
                     SF_OK);
    assert_int_equal(sf_study_reuses_packing(st), 0);
    sf_study_free(st);
    assert_int_equal(sf_study_load_string("[sweep]\nrealizations = 2\nrealizations = 3\n", "s.ini",
                                          &st, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "s.ini:3: sweep.realizations is given twice (first at line 2)"));
    /* A list longer than any line buffer is read whole. */
    char text[4096] = "[grains]\nfriction = ";
    for (int k = 0; k < 100; k++)
        snprintf(text + strlen(text), sizeof text - strlen(text), "%s0.%03d", k ? ", " : "",
                 k + 100);
    strcat(text, "\n");
    assert_true(strlen(text) > 600);
    assert_int_equal(sf_study_load_string(text, "s.ini", &st, msg, sizeof msg), SF_OK);
    assert_int_equal(st->condition_count, 100);
    sf_study_free(st);
    /* A range with a tiny step: the count is short. */
    assert_int_equal(sf_study_load_string("[grains]\nfriction = 0:1:1e-300\n", "s.ini", &st, msg,
                                          sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "range gives about 1e+300 values"));
    assert_true(strlen(msg) < 200);
}

/* A study with a value the outputs cannot honour is refused when it is loaded (so by
 * `sweep --list`), naming the combination and the key. */
static void test_study_output_limits(void **state)
{
    (void)state;
    char msg[8192];
    sf_study *st = NULL;
    assert_int_equal(sf_study_load_string("[fields]\ncell = 1, 0.01\n", "s.ini", &st, msg,
                                          sizeof msg),
                     SF_ERR_INVALID);
    assert_null(st);
    assert_non_null(strstr(msg, "the combination fields.cell=0.01 is not a valid run"));
    assert_non_null(strstr(msg, "fields.cell = 0.01 from s.ini:2"));
    assert_int_equal(sf_study_load_string("[silo]\nwidth = 20, 2000\naperture = 8\n", "s.ini", &st,
                                          msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "silo.width: the heat maps"));
}

/* Files that are not regular or too large are refused before reading, by both loaders. */
static void test_files_refused(void **state)
{
    (void)state;
    char msg[4096];
    sf_config c;
    sf_study *st = NULL;
    sf_config_default(&c);
    assert_int_equal(sf_config_load_file(&c, "/dev/zero", msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "/dev/zero: is a character device; a configuration file must be a "
                                "regular file"));
    assert_int_equal(sf_study_load("/dev/zero", &st, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "/dev/zero: is a character device; a study file must be"));
    assert_int_equal(sf_config_load_file(&c, ".", msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "is a directory"));
    assert_int_equal(sf_study_load(".", &st, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "is a directory"));
    char fifo[] = "grammar_fifo";
    unlink(fifo);
    if (mkfifo(fifo, 0600) == 0) {
        assert_int_equal(sf_config_load_file(&c, fifo, msg, sizeof msg), SF_ERR_IO);
        assert_non_null(strstr(msg, "is a pipe"));
        unlink(fifo);
    }
    /* One byte over the limit: refused with the limit named. */
    const char *big = "grammar_big.ini";
    FILE *f = fopen(big, "w");
    assert_non_null(f);
    fputs("[grains]\ncount = 150\n", f);
    for (long k = (long)strlen("[grains]\ncount = 150\n"); k <= SF_INI_MAX_BYTES; k++)
        fputc(k % 64 == 63 ? '\n' : ';', f);
    assert_int_equal(ftell(f), SF_INI_MAX_BYTES + 1);
    fclose(f);
    assert_int_equal(sf_config_load_file(&c, big, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "bytes; a configuration file is at most 1048576 bytes"));
    assert_int_equal(sf_study_load(big, &st, msg, sizeof msg), SF_ERR_IO);
    assert_non_null(strstr(msg, "a study file is at most 1048576 bytes"));
    unlink(big);
}

/* A long path keeps its line number in FILE:LINE. */
static void test_long_path_keeps_line(void **state)
{
    (void)state;
    char name[400];
    memset(name, 'p', sizeof name - 1);
    name[sizeof name - 1] = '\0';
    memcpy(name + sizeof name - 9, "/run.ini", 8);
    char msg[4096];
    sf_config c;
    sf_config_default(&c);
    assert_int_equal(sf_config_load_string(&c, "[grains]\n\n\ncount = x\n", name, msg, sizeof msg),
                     SF_ERR_INVALID);
    assert_non_null(strstr(msg, "/run.ini:4: grains.count"));
    assert_true(strncmp(msg, "...", 3) == 0);
    char w[32];
    sf_ini_where(w, sizeof w, "short.ini", 12);
    assert_string_equal(w, "short.ini:12");
    sf_ini_where(w, 16, "a/very/long/name.ini", 123);
    assert_string_equal(w, "...name.ini:123");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_table_through_both_parsers),
        cmocka_unit_test(test_sweep_keys),
        cmocka_unit_test(test_study_output_limits),
        cmocka_unit_test(test_files_refused),
        cmocka_unit_test(test_long_path_keeps_line),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
