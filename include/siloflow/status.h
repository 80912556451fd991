/*
 * siloflow base: status codes and the version, shared by every layer (the bottom of the order).
 *
 * Functions return SF_OK (0) or a negative sf_status; messages, where a function gives one, go
 * to a caller's buffer. Nothing here allocates, prints or depends on any other part.
 */
#ifndef SILOFLOW_STATUS_H
#define SILOFLOW_STATUS_H

#ifdef __cplusplus
extern "C" {
#endif

/** Status codes: 0 is success, every error is negative. */
typedef enum sf_status {
    SF_OK = 0,
    SF_ERR_INVALID = -1,        /**< an argument or an input is out of its allowed range */
    SF_ERR_NONFINITE = -2,      /**< a number is NaN or infinite (input or world state) */
    SF_ERR_NOMEM = -3,          /**< an allocation failed */
    SF_ERR_UNSUPPORTED = -4,    /**< this back end cannot do what was asked */
    SF_ERR_NOT_FOUND = -5,      /**< no such body, key or file */
    SF_ERR_IO = -6,             /**< a file could not be read or written */
    SF_ERR_INTERRUPTED = -7,    /**< stopped on request */
    SF_ERR_NO_CONVERGENCE = -8, /**< an iterative fit did not converge, or its parameters are not
                                     determined by the data (singular covariance) */
    SF_ERR_RUNS_FAILED = -9     /**< some runs of a sweep ended with an error; the others are
                                     complete */
} sf_status;

/** A short constant description of a status code. */
const char *sf_status_str(int status);

/** The release version of the program ("0.1.0"). */
const char *sf_version(void);

/**
 * The source revision the program was built from: `git describe --always --dirty` at build
 * time (e.g. "f18ff58" or "f18ff58-dirty"), "unknown" when the sources were not a git checkout.
 */
const char *sf_revision(void);

#ifdef __cplusplus
}
#endif

#endif
