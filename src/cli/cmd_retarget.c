/* mimic retarget: the source's motion onto the target's surface. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli/cli.h"
#include "util/util.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

int cmd_retarget(int argc, char **argv)
{
    const char *in[2] = {NULL, NULL}, *out = NULL, *v;
    cli_pair p = {0};
    p.frame_b = -1;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            printf("usage: mimic retarget SOURCE TARGET -o OUT [options]\n\n"
                   "Moves TARGET's surface the way SOURCE moves. By default (--method skinned)\n"
                   "each source frame's joint transforms are read back from its vertices through\n"
                   "its weights (its rig's, or automatic ones from its joints), carried onto the\n"
                   "target's joints (bones pointing the same way, the target's lengths) and\n"
                   "applied by skinning (the target's weights, or automatic ones). With\n"
                   "--method harmonic (the paper's), a harmonic map is fitted from SOURCE's\n"
                   "calibration mesh to each of its frames, and the target's harmonic map with\n"
                   "the same Jacobians at the matched joints (plus smoothness, root position,\n"
                   "bone lengths and the Context Graph) is evaluated on every target vertex.\n\n"
                   "SOURCE  a rigged character (its clip, or --anim), or a mesh with\n"
                   "        --source-joints and --anim\n"
                   "TARGET  a rigged character (joints from its bind pose), or a mesh with\n"
                   "        --target-joints\n"
                   "OUT     .pc2, .mdd, .glb, or a folder of OBJ frames, in TARGET's raw\n"
                   "        vertex order\n\noptions:\n%s", cli_pair_help);
            return 0;
        } else if (cli_pair_opt(argc, argv, &i, &p)) continue;
        else if ((v = cli_opt(argc, argv, &i, "-o"))) out = v;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("retarget", "unknown option %s", argv[i]);
        else if (!in[0]) in[0] = argv[i];
        else if (!in[1]) in[1] = argv[i];
        else return cli_usage("retarget", "too many arguments");
    }
    if (!in[1]) return cli_usage("retarget", "need SOURCE and TARGET");
    if (!out) return cli_usage("retarget", "missing -o OUT");
    mimic_character src, tgt;
    mimic_anim a, res = {0};
    int rc = cli_pair_load(&p, in[0], in[1], &src, &a, &tgt);
    if (rc) {
        cli_pair_free(&p);
        return rc;
    }
    mimic_retarget *rt = NULL;
    mimic_error err = {{0}};
    p.ro.source_motion = &a;   /* an unrigged source's weights are refitted to it */
    mimic_result r = mimic_retarget_create(&rt, &src, &tgt, &p.ro, &err);
    if (r) {
        rc = cli_report(r == MIMIC_ERR_INPUT ? cli_pair_culprit(&p, in[0], in[1], &err) : "retarget",
                        r, &err);
        goto done;
    }
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    if (!cli_quiet && (info.source_unmatched || info.target_unmatched))
        fprintf(stderr, "mimic: %d joints matched; unmatched: %s\n", info.matched, info.unmatched);
    double t0 = now_s();
    if ((r = mimic_retarget_anim(rt, &a, 0, cli_progress_fn, NULL, &res, &err))) {
        rc = cli_report(in[0], r, &err);
        goto done;
    }
    double per_frame_ms = 1e3 * (now_s() - t0) / a.frames;
    mimic_retarget_get_info(rt, &info);   /* with the frames' counts */
    if ((rc = cli_write_anim(out, &tgt.mesh, &res, tgt.up))) goto done;
    if (p.json) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "source", in[0]);
        cJSON_AddStringToObject(o, "target", in[1]);
        cJSON_AddStringToObject(o, "output", out);
        cJSON_AddStringToObject(o, "clip", a.name);
        cJSON_AddNumberToObject(o, "frames", a.frames);
        cJSON_AddNumberToObject(o, "fps", a.fps);
        cJSON_AddNumberToObject(o, "source_vertices", src.mesh.nv);
        cJSON_AddNumberToObject(o, "target_vertices", tgt.mesh.nv);
        cJSON_AddNumberToObject(o, "joints_matched", info.matched);
        cJSON_AddStringToObject(o, "joints_unmatched", info.unmatched);
        cJSON_AddNumberToObject(o, "source_singularities", info.source_na);
        cJSON_AddNumberToObject(o, "target_singularities", info.target_na);
        cJSON_AddNumberToObject(o, "source_limbs_reposed", info.source_limbs_reposed);
        cJSON_AddNumberToObject(o, "target_limbs_reposed", info.target_limbs_reposed);
        cJSON_AddNumberToObject(o, "calib_s", info.calib_s);
        cJSON_AddNumberToObject(o, "frame_ms", per_frame_ms);
        cJSON_AddNumberToObject(o, "near_rows", (double)info.near_rows);
        cJSON_AddNumberToObject(o, "contact_rows", (double)info.contact_rows);
        cJSON_AddNumberToObject(o, "context_smooth_s", info.context_smooth_s);
        cJSON_AddStringToObject(o, "method", info.method == MIMIC_METHOD_HARMONIC ? "harmonic" : "skinned");
        cJSON_AddNumberToObject(o, "calibration_pose_disagreement_deg", info.pose_aligned_deg);
        if (info.method == MIMIC_METHOD_SKINNED) {
            cJSON_AddBoolToObject(o, "source_auto_skin", info.source_auto_skin);
            cJSON_AddBoolToObject(o, "target_auto_skin", info.target_auto_skin);
            cJSON_AddBoolToObject(o, "source_weights_refined", info.source_refined);
            cJSON_AddNumberToObject(o, "rest_pose_disagreement_deg", info.pose_disagreement_deg);
        }
        if (p.placed) {
            cJSON *pl = cJSON_AddObjectToObject(o, "target_joints_placed");
            cJSON_AddNumberToObject(pl, "joints", p.place.joints);
            cJSON_AddStringToObject(pl, "up", mimic_axis_name(p.place.up_axis));
            cJSON_AddNumberToObject(pl, "registration_rms", p.place.residual);
            cJSON_AddNumberToObject(pl, "rigid_fit", p.place.rigid_fit);
            cJSON_AddNumberToObject(pl, "arm_deg", p.place.arm_deg);
        }
        char *s = cJSON_PrintUnformatted(o);
        puts(s ? s : "{}");
        free(s);
        cJSON_Delete(o);
    } else if (!cli_quiet) {
        fprintf(stderr, "mimic: retargeted %d frames of '%s' onto %d vertices (%d joints, "
                "calibration %.2f s, %.2f ms/frame) -> %s\n", a.frames, a.name, tgt.mesh.nv,
                info.matched, info.calib_s, per_frame_ms, out);
    }
done:
    mimic_retarget_destroy(rt);
    mimic_anim_free(&res);
    mimic_anim_free(&a);
    mimic_character_free(&src);
    mimic_character_free(&tgt);
    cli_pair_free(&p);
    return rc;
}
