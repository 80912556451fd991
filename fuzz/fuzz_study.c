/*
 * libFuzzer target: the study parser (sf_study_load_buffer), every run's name and
 * configuration, and the differential property against the configuration loader: a file with
 * one value per key (no ',' or ':' anywhere, no [sweep], no seed) is accepted by the study
 * parser exactly when the configuration loader accepts and resolves it, and then both read
 * every key the same.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/config.h"
#include "siloflow/study.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

static size_t count_of(const uint8_t *data, size_t size, char ch)
{
    size_t n = 0;
    for (size_t i = 0; i < size; i++)
        n += data[i] == (uint8_t)ch;
    return n;
}

static int contains(const uint8_t *data, size_t size, const char *word)
{
    const size_t n = strlen(word);
    for (size_t i = 0; i + n <= size; i++)
        if (memcmp(data + i, word, n) == 0)
            return 1;
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char msg[16384], cmsg[16384];
    const size_t colons = count_of(data, size, ':'), commas = count_of(data, size, ',');
    /* Keep every input fast: a range and a long list make up to 10^7 combinations, each of
     * which the parser resolves. */
    if (colons > 2 || (colons > 0 && commas > 4) || commas > 64)
        return 0;
    sf_study *st = NULL;
    const int src = sf_study_load_buffer((const char *)data, size, "fuzz.ini", &st, msg,
                                         sizeof msg);
    if (src == SF_OK) {
        const int n = sf_study_run_count(st);
        for (int i = 0; i < n && i < 64; i++) {
            sf_study_run r;
            sf_config c;
            if (sf_study_run_at(st, i, &r) != SF_OK ||
                sf_study_run_config(st, &r, &c, msg, sizeof msg) != SF_OK) {
                fprintf(stderr, "run %d of an accepted study fails: %s\n", i, msg);
                abort();
            }
        }
    }
    if (colons == 0 && commas == 0 && !contains(data, size, "sweep") &&
        !contains(data, size, "seed")) {
        sf_config c;
        sf_config_default(&c);
        int crc = sf_config_load_buffer(&c, (const char *)data, size, "fuzz.ini", cmsg,
                                        sizeof cmsg);
        if (crc == SF_OK)
            crc = sf_config_resolve(&c, cmsg, sizeof cmsg);
        if ((crc == SF_OK) != (src == SF_OK)) {
            fprintf(stderr, "the parsers disagree: configuration %d (%s), study %d (%s)\n", crc,
                    cmsg, src, msg);
            abort();
        }
        if (src == SF_OK) {
            sf_study_run r;
            sf_config s;
            sf_study_run_at(st, 0, &r);
            sf_study_run_config(st, &r, &s, msg, sizeof msg);
            for (int i = 0; i < sf_config_key_count(); i++) {
                const sf_config_key *k = sf_config_key_at(i);
                if (strcmp(k->section, "run") == 0 && strcmp(k->name, "seed") == 0)
                    continue;
                char x[64], y[64];
                sf_config_value_string(&c, i, x, sizeof x);
                sf_config_value_string(&s, i, y, sizeof y);
                if (strcmp(x, y) != 0) {
                    fprintf(stderr, "%s.%s: %s in the configuration, %s in the study\n",
                            k->section, k->name, x, y);
                    abort();
                }
            }
        }
    }
    sf_study_free(st);
    return 0;
}
