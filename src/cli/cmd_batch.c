/* mimic batch: a manifest of retargeting jobs, locally or as a Slurm array
 * (the work is the library's, src/batch/). */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"

static const char *help =
    "usage: mimic batch MANIFEST [options]\n\n"
    "Retargets every job of MANIFEST (a motion of a source onto a target, written\n"
    "to an output). Jobs of one (source, target, options) pair share one\n"
    "calibration; the automatic weights of unrigged sides are cached on disk by\n"
    "content hash. Jobs whose output exists are skipped (outputs are written\n"
    "atomically), so an interrupted or failed run resumes where it stopped; a\n"
    "failed job is reported and the others go on (exit 2 at the end). Each job\n"
    "is logged to CACHE/batch.log.\n\n"
    "MANIFEST  .csv: a header naming the columns, then one job a line:\n"
    "            source,clip,anim,target,output,source_joints,target_joints,\n"
    "            joint_map,options\n"
    "          (source, target, output required; the others optional; \"quoted\"\n"
    "          fields; # comments). .json: {\"defaults\": {…}, \"jobs\": [{…}…]}\n"
    "          with the same keys. Paths are relative to the manifest's folder.\n"
    "          options: key=value words (JSON: also an object): method=skinned|\n"
    "          harmonic refine=N fps=R frames=A:B up=UP target_up=UP (x y z\n"
    "          -x -y -z) contact=1 context_smooth=S no_context=1 singularities=N\n"
    "          offset=D svd_cutoff=R bone_points=N calibration=bind|apose|auto\n"
    "          threads=N (as mimic retarget's)\n\n"
    "options:\n"
    "  --cache DIR        cache folder (default: .mimic-cache beside MANIFEST)\n"
    "  --jobs N           worker processes (default 1)\n"
    "  --threads N        threads per worker (default: CPUs / jobs)\n"
    "  --force            redo jobs whose output exists\n"
    "  --shard K/N        run only shard K (0-based) of N: what each Slurm array\n"
    "                     task runs\n"
    "  --slurm            write CACHE/batch.sbatch, a job array over --array shards,\n"
    "                     and submit it with sbatch (rerun it to finish what a\n"
    "                     killed task left)\n"
    "  --array N          array tasks (default: 4, at most the jobs)\n"
    "  --sbatch-options S extra sbatch options for the script, e.g.\n"
    "                     \"--time=30 --mem=4G --cpus-per-task=2\"\n"
    "  --no-submit        with --slurm: write the script and print the sbatch line\n"
    "  --json             print a JSON summary (one result per job run)\n"
    "  --quiet            no progress on stderr\n";

static void progress(const mimic_batch_progress *p, void *user)
{
    int *ended = user;
    if (cli_quiet || !isatty(2) || *ended) return;
    int ran = p->done + p->failed;
    fprintf(stderr, "\rbatch: %d/%d jobs (%d skipped, %d failed), %ld frames, %.1f frames/s",
            ran + p->skipped, p->total, p->skipped, p->failed, p->frames,
            p->elapsed_s > 0 ? p->frames / p->elapsed_s : 0);
    if (p->eta_s >= 0) fprintf(stderr, ", %.0f s left", p->eta_s);
    fputs("      ", stderr);
    if (ran + p->skipped >= p->total) fputc('\n', stderr), *ended = 1;
}

static const char *status_name(mimic_batch_status s)
{
    static const char *const names[] = {"pending", "done", "skipped", "failed"};
    return names[s];
}

static int slurm(const mimic_batch *b, const char *exe, const char *cache, int ntasks, const char *sopts,
                 int submit, int json)
{
    char script[1200], id[64] = "";
    mimic_error err = {{0}};
    if (ntasks <= 0) ntasks = b->njobs < 4 ? b->njobs : 4;
    mimic_result r = mimic_batch_slurm_script(b, exe, cache, ntasks, sopts, script, sizeof script, &err);
    if (r) return cli_report(b->manifest, r, &err);
    if (submit && (r = mimic_batch_slurm_submit(script, id, sizeof id, &err)))
        return cli_report(script, r, &err);
    if (json) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "script", script);
        cJSON_AddNumberToObject(o, "tasks", ntasks);
        if (submit) cJSON_AddStringToObject(o, "job_id", id);
        char *s = cJSON_PrintUnformatted(o);
        puts(s ? s : "{}");
        free(s);
        cJSON_Delete(o);
    } else if (submit) {
        printf("%s\n", id);
        if (!cli_quiet) fprintf(stderr, "mimic: submitted job array %s (%d tasks) of %s\n", id, ntasks, script);
    } else {
        printf("sbatch %s\n", script);
    }
    return 0;
}

int cmd_batch(int argc, char **argv)
{
    const char *manifest = NULL, *v, *sopts = NULL;
    int ended = 0;
    mimic_batch_options o = {.progress = progress, .user = &ended};
    int json = 0, use_slurm = 0, ntasks = 0, submit = 1;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "--cache"))) o.cache_dir = v;
        else if ((v = cli_opt(argc, argv, &i, "--jobs"))) {
            o.jobs = cli_int("--jobs", v);
            if (o.jobs < 1 || o.jobs > 256) return cli_usage("batch", "--jobs must be in [1, 256]");
        } else if ((v = cli_opt(argc, argv, &i, "--threads"))) {
            o.threads = cli_int("--threads", v);
            if (o.threads < 1 || o.threads > 256) return cli_usage("batch", "--threads must be in [1, 256]");
        } else if ((v = cli_opt(argc, argv, &i, "--shard"))) {
            char *end;
            o.shard = (int)strtol(v, &end, 10);
            if (*end != '/' || end == v) return cli_usage("batch", "--shard takes K/N, not '%s'", v);
            o.nshards = cli_int("--shard", end + 1);
            if (o.nshards < 1 || o.shard < 0 || o.shard >= o.nshards)
                return cli_usage("batch", "--shard K/N needs 0 <= K < N, not '%s'", v);
        } else if ((v = cli_opt(argc, argv, &i, "--array"))) {
            ntasks = cli_int("--array", v);
            if (ntasks < 1 || ntasks > 100000) return cli_usage("batch", "--array must be in [1, 100000]");
        } else if ((v = cli_opt(argc, argv, &i, "--sbatch-options"))) sopts = v;
        else if (!strcmp(argv[i], "--slurm")) use_slurm = 1;
        else if (!strcmp(argv[i], "--no-submit")) submit = 0;
        else if (!strcmp(argv[i], "--force")) o.force = 1;
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("batch", "unknown option %s", argv[i]);
        else if (!manifest) manifest = argv[i];
        else return cli_usage("batch", "too many arguments");
    }
    if (!manifest) return cli_usage("batch", "need a MANIFEST");
    if (use_slurm && o.nshards) return cli_usage("batch", "--slurm and --shard exclude each other");
    mimic_batch b;
    mimic_error err = {{0}};
    mimic_result r = mimic_batch_read(manifest, &b, &err);
    if (r) return cli_report(manifest, r, &err);
    if (use_slurm) {
        /* The array tasks run this same executable. */
        char exe[1024];
        ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
        exe[n > 0 ? n : 0] = 0;
        int rc = slurm(&b, n > 0 ? exe : argv[-1], o.cache_dir, ntasks, sopts, submit, json);
        mimic_batch_free(&b);
        return rc;
    }
    mimic_batch_result *res = calloc((size_t)b.njobs, sizeof *res);
    if (!res) {
        mimic_batch_free(&b);
        return cli_report("batch", MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
    }
    r = mimic_batch_run(&b, &o, res, &err);
    if (r) {
        free(res);
        mimic_batch_free(&b);
        return cli_report(manifest, r, &err);
    }
    int count[4] = {0}, hits = 0, misses = 0, calibrations = 0;
    long frames = 0;
    double seconds = 0;
    const char *unit = strcmp(b.manifest + (strlen(b.manifest) > 5 ? strlen(b.manifest) - 5 : 0), ".json") ? "line" : "job";
    cJSON *o_json = json ? cJSON_CreateObject() : NULL, *list = json ? cJSON_CreateArray() : NULL;
    for (int i = 0; i < b.njobs; i++) {
        const mimic_batch_result *x = &res[i];
        if (x->status == MIMIC_BATCH_PENDING) continue;
        count[x->status]++;
        hits += x->cache_hits;
        misses += x->cache_misses;
        calibrations += x->calibrated;
        frames += x->frames;
        seconds += x->seconds;
        if (x->status == MIMIC_BATCH_FAILED)
            fprintf(stderr, "mimic: %s: %s %d: %s\n", manifest, unit, b.jobs[i].line, x->error);
        if (!json) continue;
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, unit, b.jobs[i].line);
        cJSON_AddStringToObject(e, "output", b.jobs[i].output);
        cJSON_AddStringToObject(e, "status", status_name(x->status));
        if (x->status == MIMIC_BATCH_DONE) {
            cJSON_AddNumberToObject(e, "frames", x->frames);
            cJSON_AddNumberToObject(e, "seconds", x->seconds);
            cJSON_AddBoolToObject(e, "calibrated", x->calibrated);
            cJSON_AddNumberToObject(e, "calib_s", x->calib_s);
            cJSON_AddNumberToObject(e, "cache_hits", x->cache_hits);
            cJSON_AddNumberToObject(e, "cache_misses", x->cache_misses);
        }
        if (x->status == MIMIC_BATCH_FAILED) cJSON_AddStringToObject(e, "error", x->error);
        cJSON_AddItemToArray(list, e);
    }
    if (json) {
        cJSON_AddStringToObject(o_json, "manifest", manifest);
        cJSON_AddNumberToObject(o_json, "jobs", count[1] + count[2] + count[3]);
        cJSON_AddNumberToObject(o_json, "done", count[MIMIC_BATCH_DONE]);
        cJSON_AddNumberToObject(o_json, "skipped", count[MIMIC_BATCH_SKIPPED]);
        cJSON_AddNumberToObject(o_json, "failed", count[MIMIC_BATCH_FAILED]);
        cJSON_AddNumberToObject(o_json, "frames", (double)frames);
        cJSON_AddNumberToObject(o_json, "job_seconds", seconds);
        cJSON_AddNumberToObject(o_json, "calibrations", calibrations);
        cJSON_AddNumberToObject(o_json, "cache_hits", hits);
        cJSON_AddNumberToObject(o_json, "cache_misses", misses);
        cJSON_AddItemToObject(o_json, "results", list);
        char *s = cJSON_PrintUnformatted(o_json);
        puts(s ? s : "{}");
        free(s);
        cJSON_Delete(o_json);
    } else if (!cli_quiet) {
        fprintf(stderr, "mimic: batch: %d done, %d skipped, %d failed; %ld frames, %d calibrations, "
                "cache %d hits, %d misses\n", count[1], count[2], count[3], frames, calibrations, hits, misses);
    }
    free(res);
    mimic_batch_free(&b);
    return count[MIMIC_BATCH_FAILED] ? EXIT_INPUT : 0;
}
