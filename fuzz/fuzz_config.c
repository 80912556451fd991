/*
 * libFuzzer target: the configuration loader (sf_config_load_buffer, then resolve).
 * Properties besides "no crash, no sanitizer report": a loaded and resolved configuration
 * prints (sf_config_to_ini) to text that loads and resolves again to the same values.
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/config.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static char msg[16384];
    sf_config c;
    sf_config_default(&c);
    if (sf_config_load_buffer(&c, (const char *)data, size, "fuzz.ini", msg, sizeof msg) != SF_OK)
        return 0;
    if (sf_config_resolve(&c, msg, sizeof msg) != SF_OK)
        return 0;
    char *ini = sf_config_to_ini(&c);
    if (!ini)
        abort();
    sf_config b;
    sf_config_default(&b);
    if (sf_config_load_string(&b, ini, "printed.ini", msg, sizeof msg) != SF_OK ||
        sf_config_resolve(&b, msg, sizeof msg) != SF_OK) {
        fprintf(stderr, "printed configuration refused: %s\n%s\n", msg, ini);
        abort();
    }
    for (int i = 0; i < sf_config_key_count(); i++) {
        char x[64], y[64];
        sf_config_value_string(&c, i, x, sizeof x);
        sf_config_value_string(&b, i, y, sizeof y);
        if (strcmp(x, y) != 0) {
            fprintf(stderr, "%s.%s: %s printed, %s read back\n", sf_config_key_at(i)->section,
                    sf_config_key_at(i)->name, x, y);
            abort();
        }
    }
    free(ini);
    return 0;
}
