/* make bench: calibration time, per-frame analysis / synthesis milliseconds
 * and peak memory of mimic_retarget on real characters, 2 threads.
 *
 * Section 1 (20K/20K): source BCN_Epileptic and target the MakeHuman body
 * (human.zae, joints data/human.joints.json), each welded and refined to
 * 20,000 vertices by longest-edge splitting (skin weights interpolated).
 * Configurations: the skinned method (the default), the harmonic method
 * alone (--no-context) and with the Context Graph, frames streamed one at a
 * time and in batches of 16.
 * Section 2 (scale, the default method unless named): BCN_Epileptic as loaded (15,378 raw
 * vertices, its own rig) onto the body welded (human15k: 14,444 vertices),
 * as loaded (human57k: 57,592 raw vertices, 14,444 welded) and welded and
 * refined to 230,000 vertices (human230k); and the harmonic method with
 * the Context Graph (registration and segmentation included in calib_s) onto
 * the body as loaded (context_human57k). Last, the default method over the
 * whole clip at once (mimic_retarget_anim, what the CLI runs) onto the body
 * as loaded, without and with its contact response (skinned_human57k_clip,
 * skinned_contact_human57k_clip: the response's preparation is in calib_s,
 * its whole-clip solve and smoothing in synthesis_ms), and the response on
 * frames streamed one at a time (skinned_contact_human57k_stream: each
 * frame's field solved, carried and evaluated on its own).
 *
 * Each configuration runs in a child process of its own, so peak_mb (its
 * peak resident memory: inputs, calibration and frames) is its own.
 * Prints a table, then one stable line per configuration:
 *   bench NAME source_vertices=N target_vertices=N frames=N calib_s=X
 *         analysis_ms=X synthesis_ms=X total_ms=X peak_mb=X
 * (section 2 adds target_welded=N). Per-frame medians over RUNS passes of
 * the clip; skinning the source clip is not counted; calib_s is all
 * one-time work for the pair.
 *
 * `bench_mimic [NAME…]` runs the configurations whose names start with one
 * of the NAMEs; `--export DIR` also writes the scale inputs for
 * bench/peers.py (source.obj, source.pc2, human15k.obj, human57k.obj,
 * human230k.obj, inputs.txt) and every bench line to DIR/mimic.txt. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "mimic.h"
#include "refine.h"

#define RUNS 3
#define BATCH 16

static FILE *copy_to;   /* DIR/mimic.txt under --export */

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int fail(const char *what, const mimic_error *err)
{
    fprintf(stderr, "bench: %s: %s\n", what, err->msg);
    return 1;
}

/* Peak resident memory of this process so far, MiB. */
static double peak_mb(void)
{
    struct rusage u;
    return getrusage(RUSAGE_SELF, &u) ? 0 : u.ru_maxrss / 1024.0;
}

/* One configuration: RUNS calibrations, each followed by the whole clip. */
/* batch: 0 frames one at a time, 1 BATCH at a time, CLIP the whole clip. */
#define CLIP 2
static int bench(const char *name, const mimic_character *src, const mimic_character *tgt,
                 const mimic_anim *a, mimic_method method, int no_context, int contact, int batch,
                 int welded_key)
{
    mimic_error err = {{0}};
    mimic_retarget_options o = {.threads = 2, .no_context = no_context, .method = method, .contact = contact};
    double calib[RUNS], an[RUNS], sy[RUNS];
    size_t fs = 3 * (size_t)a->nv, ft = 3 * (size_t)tgt->mesh.nv;
    float *out = malloc(sizeof(float) * ft * (batch ? BATCH : 1));
    if (!out) return 1;
    for (int run = 0; run < RUNS; run++) {
        mimic_retarget *rt;
        if (mimic_retarget_create(&rt, src, tgt, &o, &err)) return fail(name, &err);
        if (batch == CLIP) {
            mimic_anim res;
            if (mimic_retarget_anim(rt, a, 0, NULL, NULL, &res, &err)) return fail(name, &err);
            mimic_anim_free(&res);
        }
        for (int k = 0; batch != CLIP && k < a->frames; k += batch ? BATCH : 1) {
            int n = batch ? (a->frames - k < BATCH ? a->frames - k : BATCH) : 1;
            mimic_result r = batch ? mimic_retarget_frames(rt, n, a->pos + (size_t)k * fs, out, &err)
                                   : mimic_retarget_frame(rt, a->pos + (size_t)k * fs, out, NULL, &err);
            if (r) return fail(name, &err);
        }
        mimic_retarget_info info;
        mimic_retarget_get_info(rt, &info);
        calib[run] = info.calib_s;
        an[run] = 1e3 * info.analysis_s / info.frames;
        sy[run] = 1e3 * info.synthesis_s / info.frames;
        mimic_retarget_destroy(rt);
    }
    qsort(calib, RUNS, sizeof(double), cmp_d);
    qsort(an, RUNS, sizeof(double), cmp_d);
    qsort(sy, RUNS, sizeof(double), cmp_d);
    double c = calib[RUNS / 2], x = an[RUNS / 2], y = sy[RUNS / 2], pk = peak_mb();
    printf("%-26s %8d %8d %6d %8.2f %12.3f %12.3f %9.3f %8.0f\n", name, src->mesh.nv, tgt->mesh.nv,
           a->frames, c, x, y, x + y, pk);
    char line[512], welded[64] = "";
    if (welded_key) snprintf(welded, sizeof welded, " target_welded=%d", tgt->mesh.nwelded);
    snprintf(line, sizeof line,
             "bench %s source_vertices=%d target_vertices=%d%s frames=%d calib_s=%.3f analysis_ms=%.3f "
             "synthesis_ms=%.3f total_ms=%.3f peak_mb=%.0f\n",
             name, src->mesh.nv, tgt->mesh.nv, welded, a->frames, c, x, y, x + y, pk);
    fputs(line, stdout);
    if (copy_to) fputs(line, copy_to);
    fflush(stdout);
    if (copy_to) fflush(copy_to);
    free(out);
    return 0;
}

static void model_path(char *buf, size_t n, const char *rel)
{
    const char *models = getenv("MIMIC_ASSIMP_MODELS");
    snprintf(buf, n, "%s/%s", models ? models : "/usr/share/assimp/models", rel);
}

/* The source (BCN_Epileptic) and its clip baked, refined to `refine`
 * vertices first when refine > 0. */
static int load_source(mimic_character *src, mimic_anim *a, int refine)
{
    char bcn[1024];
    mimic_error err = {{0}};
    model_path(bcn, sizeof bcn, "X/BCN_Epileptic.X");
    if (mimic_load(bcn, NULL, src, &err)) return fail(bcn, &err);
    if (refine > 0 && bench_refine(src, refine)) {
        fprintf(stderr, "bench: refinement failed\n");
        return 1;
    }
    if (mimic_bake_clip(src, &src->clips[0], 0, a, &err)) return fail(bcn, &err);
    return 0;
}

/* The MakeHuman body with its joints file: as loaded (refine < 0), welded
 * (0) or welded and refined to `refine` vertices. */
static int load_target(mimic_character *tgt, int refine)
{
    char human[1024];
    mimic_error err = {{0}};
    mimic_up up;
    model_path(human, sizeof human, "Collada/human.zae");
    if (mimic_load(human, NULL, tgt, &err)) return fail(human, &err);
    mimic_skeleton_free(&tgt->skel);
    if (mimic_read_joints("data/human.joints.json", &tgt->skel, &up, &err))
        return fail("data/human.joints.json", &err);
    if (refine >= 0 && bench_refine(tgt, refine)) {
        fprintf(stderr, "bench: refinement failed\n");
        return 1;
    }
    return 0;
}

typedef struct config {
    const char *name;
    mimic_method method;
    int no_context, contact, batch;
    int src_refine, tgt_refine;   /* as load_source / load_target take them */
    int scale;                    /* section 2: target_welded= */
} config;

/* One configuration in the calling process (a child): 0 on success. */
static int run_config(const config *c)
{
    mimic_character src, tgt;
    mimic_anim a;
    if (load_source(&src, &a, c->src_refine) || load_target(&tgt, c->tgt_refine)) return 1;
    int rc = bench(c->name, &src, &tgt, &a, c->method, c->no_context, c->contact, c->batch, c->scale);
    mimic_anim_free(&a);
    mimic_character_free(&src);
    mimic_character_free(&tgt);
    return rc;
}

/* The peers' inputs: the source mesh (raw order) and its clip, the three
 * scale targets, and what bench/peers.py needs to know about them. */
static int export_inputs(const char *dir)
{
    char path[1200];
    mimic_error err = {{0}};
    mimic_character src;
    mimic_anim a;
    if (load_source(&src, &a, 0)) return 1;
    snprintf(path, sizeof path, "%s/source.obj", dir);
    if (mimic_write_obj(path, &src.mesh, NULL, &err)) return fail(path, &err);
    snprintf(path, sizeof path, "%s/source.pc2", dir);
    if (mimic_write_pc2(path, &a, &err)) return fail(path, &err);
    snprintf(path, sizeof path, "%s/inputs.txt", dir);
    FILE *f = fopen(path, "w");
    if (!f) return 1;
    fprintf(f, "source source.obj vertices=%d frames=%d fps=%g up=%s\n", src.mesh.nv, a.frames, a.fps,
            mimic_up_name(src.up));
    static const struct { const char *name; int refine; } t[] = {{"human15k", 0}, {"human57k", -1}, {"human230k", 230000}};
    for (int i = 0; i < 3; i++) {
        mimic_character tgt;
        if (load_target(&tgt, t[i].refine)) return 1;
        snprintf(path, sizeof path, "%s/%s.obj", dir, t[i].name);
        if (mimic_write_obj(path, &tgt.mesh, NULL, &err)) return fail(path, &err);
        fprintf(f, "target %s.obj vertices=%d welded=%d up=%s joints=data/human.joints.json\n", t[i].name,
                tgt.mesh.nv, tgt.mesh.nwelded, mimic_up_name(tgt.up));
        mimic_character_free(&tgt);
    }
    mimic_anim_free(&a);
    mimic_character_free(&src);
    return fclose(f) != 0;
}

/* Runs fn(arg) in a child process; its exit status. */
static int in_child(int (*fn)(const void *), const void *arg)
{
    fflush(stdout);
    if (copy_to) fflush(copy_to);
    pid_t pid = fork();
    if (pid < 0) return 1;
    if (pid == 0) _exit(fn(arg) ? 1 : 0);
    int st;
    if (waitpid(pid, &st, 0) != pid) return 1;
    return !(WIFEXITED(st) && WEXITSTATUS(st) == 0);
}

static int run_config_v(const void *c) { return run_config(c); }
static int export_v(const void *dir) { return export_inputs(dir); }

/* No names: every configuration; else those whose name starts with one. */
static int wanted(int argc, char **argv, const char *name)
{
    int any = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--export")) {
            i++;
            continue;
        }
        any = 1;
        if (!strncmp(name, argv[i], strlen(argv[i]))) return 1;
    }
    return !any;
}

int main(int argc, char **argv)
{
    const char *dir = NULL;
    for (int i = 1; i + 1 < argc; i++)
        if (!strcmp(argv[i], "--export")) dir = argv[i + 1];
    if (dir) {
        char path[1200];
        snprintf(path, sizeof path, "%s/mimic.txt", dir);
        if (!(copy_to = fopen(path, "w"))) {
            fprintf(stderr, "bench: cannot write %s\n", path);
            return 1;
        }
        if (in_child(export_v, dir)) {
            fprintf(stderr, "bench: cannot write the peers' inputs to %s\n", dir);
            return 1;
        }
    }
    static const config cfg[] = {
        {"skinned_stream", MIMIC_METHOD_SKINNED, 0, 0, 0, 20000, 20000, 0},
        {"skinned_batch16", MIMIC_METHOD_SKINNED, 0, 0, 1, 20000, 20000, 0},
        {"harmonic_stream", MIMIC_METHOD_HARMONIC, 1, 0, 0, 20000, 20000, 0},
        {"harmonic_batch16", MIMIC_METHOD_HARMONIC, 1, 0, 1, 20000, 20000, 0},
        {"context_stream", MIMIC_METHOD_HARMONIC, 0, 0, 0, 20000, 20000, 0},
        {"context_batch16", MIMIC_METHOD_HARMONIC, 0, 0, 1, 20000, 20000, 0},
        {"skinned_human15k_stream", MIMIC_METHOD_SKINNED, 0, 0, 0, 0, 0, 1},
        {"skinned_human15k_batch16", MIMIC_METHOD_SKINNED, 0, 0, 1, 0, 0, 1},
        {"skinned_human57k_stream", MIMIC_METHOD_SKINNED, 0, 0, 0, 0, -1, 1},
        {"skinned_human57k_batch16", MIMIC_METHOD_SKINNED, 0, 0, 1, 0, -1, 1},
        {"skinned_human230k_stream", MIMIC_METHOD_SKINNED, 0, 0, 0, 0, 230000, 1},
        {"skinned_human230k_batch16", MIMIC_METHOD_SKINNED, 0, 0, 1, 0, 230000, 1},
        {"context_human57k_stream", MIMIC_METHOD_HARMONIC, 0, 0, 0, 0, -1, 1},
        {"context_human57k_batch16", MIMIC_METHOD_HARMONIC, 0, 0, 1, 0, -1, 1},
        {"skinned_human57k_clip", MIMIC_METHOD_SKINNED, 0, 0, CLIP, 0, -1, 1},
        {"skinned_contact_human57k_clip", MIMIC_METHOD_SKINNED, 0, 1, CLIP, 0, -1, 1},
        {"skinned_contact_human57k_stream", MIMIC_METHOD_SKINNED, 0, 1, 0, 0, -1, 1},
    };
    /* The skinned method (the default) reads and skins each frame: it has
     * no analysis step, its whole frame is in synthesis_ms. */
    printf("%-26s %8s %8s %6s %8s %12s %12s %9s %8s\n", "config", "src_v", "tgt_v", "frames", "calib_s",
           "analysis_ms", "synthesis_ms", "total_ms", "peak_mb");
    int rc = 0;
    for (size_t i = 0; i < sizeof cfg / sizeof cfg[0] && !rc; i++)
        if (wanted(argc, argv, cfg[i].name)) rc = in_child(run_config_v, &cfg[i]);
    if (copy_to && fclose(copy_to)) rc = 1;
    return rc;
}
