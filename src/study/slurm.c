/* A Slurm job-array script for a study: each task runs its share of the runs. */
#include "siloflow/study.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/status.h"
#include "siloflow/io.h"

/* Single-quoted for the shell: ' becomes '\''. */
static void quote(char *out, size_t len, const char *s)
{
    size_t n = 0;
    if (n + 1 < len)
        out[n++] = '\'';
    for (; *s && n + 5 < len; s++) {
        if (*s == '\'') {
            memcpy(out + n, "'\\''", 4);
            n += 4;
        } else {
            out[n++] = *s;
        }
    }
    if (n + 1 < len)
        out[n++] = '\'';
    out[n] = '\0';
}

static int safe_word(const char *s)
{
    for (; *s; s++)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') ||
              *s == '-' || *s == '_' || *s == '.' || *s == ':'))
            return 0;
    return 1;
}

int sf_study_slurm_script(const sf_slurm_options *o, char *script_path, size_t path_len, char *msg,
                          size_t msg_len)
{
    char dummy[1];
    if (!msg || !msg_len) {
        msg = dummy;
        msg_len = sizeof dummy;
    }
    msg[0] = '\0';
    if (!o || !o->siloflow || !o->study_path || !o->dir || o->tasks < 1 || o->cpus_per_task < 1) {
        snprintf(msg, msg_len, "slurm: need the program, study and folder, tasks >= 1, cpus >= 1");
        return SF_ERR_INVALID;
    }
    if (o->siloflow[0] != '/' || o->study_path[0] != '/' || o->dir[0] != '/') {
        snprintf(msg, msg_len, "slurm: paths must be absolute (tasks start elsewhere)");
        return SF_ERR_INVALID;
    }
    const char *job = o->job_name ? o->job_name : "siloflow-sweep";
    if (!safe_word(job) || (o->partition && !safe_word(o->partition)) ||
        (o->time_limit && !safe_word(o->time_limit))) {
        snprintf(msg, msg_len, "slurm: job name, partition and time may hold only letters, digits "
                               "and -_.:");
        return SF_ERR_INVALID;
    }
    char sdir[4096], path[4200];
    int rc = sf_path_join(sdir, sizeof sdir, o->dir, "slurm");
    if (rc == SF_OK)
        rc = sf_make_dirs(sdir, msg, msg_len);
    if (rc)
        return rc;
    snprintf(path, sizeof path, "%s/sweep.sbatch", sdir);
    char qprog[8192], qstudy[8192], qdir[8192];
    quote(qprog, sizeof qprog, o->siloflow);
    quote(qstudy, sizeof qstudy, o->study_path);
    quote(qdir, sizeof qdir, o->dir);
    char log[4200];
    snprintf(log, sizeof log, "%s/task-%%a.log", sdir);
    /* #SBATCH lines are not shell: the log path must be written without quotes. */
    if (strpbrk(log, " \t\n\"'")) {
        snprintf(msg, msg_len, "slurm: the output folder's path may not contain spaces or quotes "
                               "(it goes into #SBATCH --output)");
        return SF_ERR_INVALID;
    }
    char text[40000];
    int n = snprintf(text, sizeof text,
                     "#!/bin/sh\n"
                     "# A study as a Slurm job array, written by `siloflow sweep --slurm`.\n"
                     "# Task I of %d runs the study's packing groups g with g modulo %d = I;\n"
                     "# complete runs are skipped, so resubmitting after a failure redoes only\n"
                     "# what is missing. Afterwards `siloflow table DIR` (or any sweep) rebuilds\n"
                     "# table.csv.\n"
                     "#SBATCH --job-name=%s\n"
                     "#SBATCH --array=0-%d\n"
                     "#SBATCH --ntasks=1\n"
                     "#SBATCH --cpus-per-task=%d\n"
                     "#SBATCH --output=%s\n"
                     "%s%s%s"
                     "%s%s%s"
                     "set -eu\n"
                     "exec %s sweep %s --out %s --task \"$SLURM_ARRAY_TASK_ID\" --tasks %d -j %d "
                     "--quiet\n",
                     o->tasks, o->tasks, job, o->tasks - 1, o->cpus_per_task, log,
                     o->partition ? "#SBATCH --partition=" : "", o->partition ? o->partition : "",
                     o->partition ? "\n" : "", o->time_limit ? "#SBATCH --time=" : "",
                     o->time_limit ? o->time_limit : "", o->time_limit ? "\n" : "", qprog, qstudy,
                     qdir, o->tasks, o->cpus_per_task);
    if (n < 0 || (size_t)n >= sizeof text) {
        snprintf(msg, msg_len, "slurm: script too long");
        return SF_ERR_INVALID;
    }
    rc = sf_atomic_write(path, text, (size_t)n, msg, msg_len);
    if (rc)
        return rc;
    if (script_path)
        snprintf(script_path, path_len, "%s", path);
    return SF_OK;
}
