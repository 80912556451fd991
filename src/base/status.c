/* Status codes and the version. */
#include "siloflow/status.h"

#include "revision.h" /* generated at build time: SILOFLOW_REVISION */

#ifndef SILOFLOW_VERSION
#define SILOFLOW_VERSION "unknown"
#endif
#ifndef SILOFLOW_REVISION
#define SILOFLOW_REVISION "unknown"
#endif

const char *sf_status_str(int status)
{
    switch (status) {
    case SF_OK: return "ok";
    case SF_ERR_INVALID: return "invalid argument";
    case SF_ERR_NONFINITE: return "non-finite number";
    case SF_ERR_NOMEM: return "out of memory";
    case SF_ERR_UNSUPPORTED: return "unsupported";
    case SF_ERR_NOT_FOUND: return "not found";
    case SF_ERR_IO: return "input/output error";
    case SF_ERR_INTERRUPTED: return "interrupted";
    case SF_ERR_NO_CONVERGENCE: return "fit did not converge";
    case SF_ERR_RUNS_FAILED: return "some runs failed";
    default: return "unknown error";
    }
}

const char *sf_version(void) { return SILOFLOW_VERSION; }

const char *sf_revision(void) { return SILOFLOW_REVISION; }
