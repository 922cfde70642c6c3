/* make bench: calibration time and per-frame analysis / synthesis
 * milliseconds of mimic_retarget on real characters, 2 threads.
 * Prints a table, then one stable line per configuration:
 *   bench NAME source_vertices=N target_vertices=N frames=N calib_s=X
 *         analysis_ms=X synthesis_ms=X total_ms=X
 * (per-frame medians over RUNS passes of the clip; skinning the source clip
 * is not counted). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mimic.h"
#include "refine.h"

#define RUNS 3

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* NAME: the source (refined to ≥ 20K vertices) retargeted onto the target
 * (refined likewise; joints from tgt_joints when not NULL). */
static int bench(const char *name, const char *src_path, const char *tgt_path,
                 const char *tgt_joints)
{
    mimic_character src, tgt;
    mimic_error err = {{0}};
    if (mimic_load(src_path, NULL, &src, &err) || mimic_load(tgt_path, NULL, &tgt, &err)) {
        fprintf(stderr, "bench: %s\n", err.msg);
        return 1;
    }
    if (tgt_joints) {
        mimic_up up;
        mimic_skeleton_free(&tgt.skel);
        if (mimic_read_joints(tgt_joints, &tgt.skel, &up, &err)) {
            fprintf(stderr, "bench: %s: %s\n", tgt_joints, err.msg);
            return 1;
        }
    }
    if (bench_refine(&src, 20000) || bench_refine(&tgt, 20000)) {
        fprintf(stderr, "bench: refinement failed\n");
        return 1;
    }
    mimic_anim a;
    if (mimic_bake_clip(&src, &src.clips[0], 0, &a, &err)) {
        fprintf(stderr, "bench: %s\n", err.msg);
        return 1;
    }
    mimic_retarget_options o = {.threads = 2};
    mimic_retarget *rt;
    double calib[RUNS], an[RUNS], sy[RUNS];
    float *out = malloc(sizeof(float) * 3 * (size_t)tgt.mesh.nv);
    for (int run = 0; run < RUNS; run++) {
        if (mimic_retarget_create(&rt, &src, &tgt, &o, &err)) {
            fprintf(stderr, "bench: %s\n", err.msg);
            return 1;
        }
        for (int k = 0; k < a.frames; k++)
            if (mimic_retarget_frame(rt, a.pos + (size_t)k * 3 * a.nv, out, NULL, &err)) {
                fprintf(stderr, "bench: %s\n", err.msg);
                return 1;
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
    printf("%-12s %8d %8d %6d %8.2f %10.3f %11.3f %9.3f\n", name, src.mesh.nv, tgt.mesh.nv,
           a.frames, calib[RUNS / 2], an[RUNS / 2], sy[RUNS / 2], an[RUNS / 2] + sy[RUNS / 2]);
    printf("bench %s source_vertices=%d target_vertices=%d frames=%d calib_s=%.3f analysis_ms=%.3f "
           "synthesis_ms=%.3f total_ms=%.3f\n", name, src.mesh.nv, tgt.mesh.nv, a.frames,
           calib[RUNS / 2], an[RUNS / 2], sy[RUNS / 2], an[RUNS / 2] + sy[RUNS / 2]);
    free(out);
    mimic_anim_free(&a);
    mimic_character_free(&src);
    mimic_character_free(&tgt);
    return 0;
}

int main(void)
{
    const char *models = getenv("MIMIC_ASSIMP_MODELS");
    char bcn[1024], human[1024];
    snprintf(bcn, sizeof bcn, "%s/X/BCN_Epileptic.X", models ? models : "/usr/share/assimp/models");
    snprintf(human, sizeof human, "%s/Collada/human.zae", models ? models : "/usr/share/assimp/models");
    printf("%-12s %8s %8s %6s %8s %10s %11s %9s\n", "config", "src_v", "tgt_v", "frames", "calib_s",
           "analysis_ms", "synthesis_ms", "total_ms");
    return bench("bcn_human_stream", bcn, human, "data/human.joints.json");
}
