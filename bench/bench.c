/* make bench: calibration time and per-frame analysis / synthesis
 * milliseconds of mimic_retarget on real characters, 2 threads.
 * Source BCN_Epileptic and target the MakeHuman body (human.zae, joints
 * data/human.joints.json), each welded and refined to 20,000 vertices by
 * longest-edge splitting (skin weights interpolated). Configurations: the
 * harmonic method alone (--no-context) and with the Context Graph (the
 * default), frames streamed one at a time and in batches of 16.
 * Prints a table, then one stable line per configuration:
 *   bench NAME source_vertices=N target_vertices=N frames=N calib_s=X
 *         analysis_ms=X synthesis_ms=X total_ms=X
 * (per-frame medians over RUNS passes of the clip; skinning the source clip
 * is not counted; calib_s is all one-time work for the pair). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mimic.h"
#include "refine.h"

#define RUNS 3
#define BATCH 16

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

/* One configuration: RUNS calibrations, each followed by the whole clip. */
static int bench(const char *name, const mimic_character *src, const mimic_character *tgt,
                 const mimic_anim *a, mimic_method method, int no_context, int batch)
{
    mimic_error err = {{0}};
    mimic_retarget_options o = {.threads = 2, .no_context = no_context, .method = method};
    double calib[RUNS], an[RUNS], sy[RUNS];
    size_t fs = 3 * (size_t)a->nv, ft = 3 * (size_t)tgt->mesh.nv;
    float *out = malloc(sizeof(float) * ft * (batch ? BATCH : 1));
    if (!out) return 1;
    for (int run = 0; run < RUNS; run++) {
        mimic_retarget *rt;
        if (mimic_retarget_create(&rt, src, tgt, &o, &err)) return fail(name, &err);
        for (int k = 0; k < a->frames; k += batch ? BATCH : 1) {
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
    double c = calib[RUNS / 2], x = an[RUNS / 2], y = sy[RUNS / 2];
    printf("%-22s %8d %8d %6d %8.2f %12.3f %12.3f %9.3f\n", name, src->mesh.nv, tgt->mesh.nv,
           a->frames, c, x, y, x + y);
    printf("bench %s source_vertices=%d target_vertices=%d frames=%d calib_s=%.3f analysis_ms=%.3f "
           "synthesis_ms=%.3f total_ms=%.3f\n", name, src->mesh.nv, tgt->mesh.nv, a->frames, c, x, y,
           x + y);
    fflush(stdout);
    free(out);
    return 0;
}

/* No arguments: every configuration; else those whose name starts with one. */
static int wanted(int argc, char **argv, const char *name)
{
    for (int i = 1; i < argc; i++)
        if (!strncmp(name, argv[i], strlen(argv[i]))) return 1;
    return argc < 2;
}

int main(int argc, char **argv)
{
    const char *models = getenv("MIMIC_ASSIMP_MODELS");
    char bcn[1024], human[1024];
    snprintf(bcn, sizeof bcn, "%s/X/BCN_Epileptic.X", models ? models : "/usr/share/assimp/models");
    snprintf(human, sizeof human, "%s/Collada/human.zae", models ? models : "/usr/share/assimp/models");
    mimic_character src, tgt;
    mimic_error err = {{0}};
    mimic_up up;
    if (mimic_load(bcn, NULL, &src, &err)) return fail(bcn, &err);
    if (mimic_load(human, NULL, &tgt, &err)) return fail(human, &err);
    mimic_skeleton_free(&tgt.skel);
    if (mimic_read_joints("data/human.joints.json", &tgt.skel, &up, &err))
        return fail("data/human.joints.json", &err);
    if (bench_refine(&src, 20000) || bench_refine(&tgt, 20000)) {
        fprintf(stderr, "bench: refinement failed\n");
        return 1;
    }
    mimic_anim a;
    if (mimic_bake_clip(&src, &src.clips[0], 0, &a, &err)) return fail(bcn, &err);
    printf("%-22s %8s %8s %6s %8s %12s %12s %9s\n", "config", "src_v", "tgt_v", "frames",
           "calib_s", "analysis_ms", "synthesis_ms", "total_ms");
    /* The skinned method (the default) reads and skins each frame: it has
     * no analysis step, its whole frame is in synthesis_ms. */
    static const struct { const char *name; mimic_method method; int no_context, batch; } cfg[] = {
        {"skinned_stream", MIMIC_METHOD_SKINNED, 0, 0},   {"skinned_batch16", MIMIC_METHOD_SKINNED, 0, 1},
        {"harmonic_stream", MIMIC_METHOD_HARMONIC, 1, 0}, {"harmonic_batch16", MIMIC_METHOD_HARMONIC, 1, 1},
        {"context_stream", MIMIC_METHOD_HARMONIC, 0, 0},  {"context_batch16", MIMIC_METHOD_HARMONIC, 0, 1},
    };
    int rc = 0;
    for (size_t i = 0; i < sizeof cfg / sizeof cfg[0] && !rc; i++)
        if (wanted(argc, argv, cfg[i].name))
            rc = bench(cfg[i].name, &src, &tgt, &a, cfg[i].method, cfg[i].no_context, cfg[i].batch);
    mimic_anim_free(&a);
    mimic_character_free(&src);
    mimic_character_free(&tgt);
    return rc;
}
