/* A Slurm job array over a manifest's shards: the sbatch script, and its
 * submission; see mimic.h. */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "batch/job.h"
#include "util/util.h"

/* s in single quotes for sh ('\'' for a quote). */
static void put_quoted(FILE *f, const char *s)
{
    fputc('\'', f);
    for (; *s; s++)
        if (*s == '\'') fputs("'\\''", f);
        else fputc(*s, f);
    fputc('\'', f);
}

mimic_result mimic_batch_slurm_script(const mimic_batch *b, const char *mimic_exe,
                                      const char *cache_dir, int ntasks,
                                      const char *sbatch_options, char *path, size_t pathsize,
                                      mimic_error *err)
{
    if (ntasks < 1 || ntasks > b->njobs)
        return mimic_fail(err, MIMIC_ERR_USAGE, "the array needs 1 to %d tasks (one job each at least), not %d",
                          b->njobs, ntasks);
    /* Array tasks start in the submitting folder, perhaps on another node:
     * absolute paths. */
    char exe[PATH_MAX], man[PATH_MAX], dir[PATH_MAX], cache[1024];
    if (!mimic_batch_cache_path(b, cache_dir, cache, sizeof cache))
        return mimic_fail(err, MIMIC_ERR_INPUT, "cannot create cache folder %s: %s", cache, strerror(errno));
    if (!realpath(mimic_exe, exe)) return mimic_fail(err, MIMIC_ERR_USAGE, "%s: %s", mimic_exe, strerror(errno));
    if (!realpath(b->manifest, man)) return mimic_fail(err, MIMIC_ERR_INPUT, "%s: %s", b->manifest, strerror(errno));
    if (!realpath(cache, dir)) return mimic_fail(err, MIMIC_ERR_INPUT, "%s: %s", cache, strerror(errno));
    if (snprintf(path, pathsize, "%s/batch.sbatch", dir) >= (int)pathsize)
        return mimic_fail(err, MIMIC_ERR_USAGE, "path too long");
    mimic_atomic out;
    mimic_result r = mimic_atomic_begin(&out, path, err);
    if (r) return r;
    FILE *f = out.f;
    fprintf(f, "#!/bin/sh\n# mimic batch over %d shards of %s (written by mimic %s).\n"
               "#SBATCH --job-name=mimic-batch\n#SBATCH --array=0-%d\n#SBATCH --output=%s/slurm-%%A_%%a.out\n",
            ntasks, man, MIMIC_VERSION, ntasks - 1, dir);
    if (sbatch_options) {
        char buf[1024];
        snprintf(buf, sizeof buf, "%s", sbatch_options);
        for (char *w = strtok(buf, " \t"); w; w = strtok(NULL, " \t")) fprintf(f, "#SBATCH %s\n", w);
    }
    fprintf(f, "# A task's finished outputs are kept: rerunning the array (or one task,\n"
               "# sbatch --array=K) completes what a killed task left.\nexec ");
    put_quoted(f, exe);
    fputs(" batch ", f);
    put_quoted(f, man);
    fprintf(f, " --shard \"$SLURM_ARRAY_TASK_ID/%d\" --jobs 1 --threads \"${SLURM_CPUS_PER_TASK:-1}\" --cache ", ntasks);
    put_quoted(f, dir);
    fputs(" --quiet\n", f);
    return mimic_atomic_end(&out, ferror(f), err);
}

mimic_result mimic_batch_slurm_submit(const char *script, char *job_id, size_t n, mimic_error *err)
{
    int fd[2];
    if (pipe(fd) != 0) return mimic_fail(err, MIMIC_ERR_INTERNAL, "pipe: %s", strerror(errno));
    fflush(NULL);
    pid_t p = fork();
    if (p < 0) {
        close(fd[0]);
        close(fd[1]);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "fork: %s", strerror(errno));
    }
    if (p == 0) {
        dup2(fd[1], 1);
        close(fd[0]);
        close(fd[1]);
        execlp("sbatch", "sbatch", "--parsable", script, (char *)NULL);
        fprintf(stderr, "mimic: sbatch: %s\n", strerror(errno));
        _exit(127);
    }
    close(fd[1]);
    size_t k = 0;
    ssize_t got;
    char buf[256];
    while (k < sizeof buf - 1 && (got = read(fd[0], buf + k, sizeof buf - 1 - k)) > 0) k += (size_t)got;
    close(fd[0]);
    buf[k] = 0;
    int status;
    while (waitpid(p, &status, 0) < 0 && errno == EINTR) {}
    if (!WIFEXITED(status) || WEXITSTATUS(status))
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "sbatch failed (exit %d)", WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    buf[strcspn(buf, ";\n")] = 0;   /* --parsable: "ID[;cluster]" */
    snprintf(job_id, n, "%s", buf);
    return MIMIC_OK;
}
