/* The discharge a sweep runs by default: the same library call as `siloflow run`. */
#include "siloflow/run.h"
#include "study_internal.h"

int sf_study_default_run(const sf_config *config, const char *run_dir, char *msg, size_t msg_len,
                         void *user)
{
    (void)user;
    sf_run_options o = sf_default_run_options();
    o.out_dir = run_dir;
    /* A run folder without summary.json holds only an interrupted or failed attempt. */
    o.force = true;
    return sf_run(config, &o, NULL, msg, msg_len);
}
