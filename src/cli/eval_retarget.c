/* mimic eval retarget: the Context Graph's measurements (issue 4) for the
 * method and its baselines on one source clip and one target, measured by
 * mimic_eval_retarget (src/eval/retarget_eval.c), printed here. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "util/util.h"

int eval_retarget(int argc, char **argv);

static const char *help =
    "usage: mimic eval retarget SOURCE TARGET [-o OUT.json] [--json] [--eval-frames N]\n"
    "                           [--target-inflate F] [--target-proportions legs=A,arms=B]\n"
    "                           [--source-as rigged|sequence] [--target-as rigged|unrigged]\n"
    "                           [--methods LIST] [retarget options]\n\n"
    "Retargets the source clip onto TARGET with\n"
    "  mimic       the method as the options choose (default: skinned)\n"
    "  harmonic    the paper's harmonic method with the Context Graph (left out\n"
    "              when mimic is already --method harmonic)\n"
    "  no_context  the harmonic method without the Context Graph\n"
    "  lbs         the target skinned with weights transferred from the source\n"
    "              (closest point after registration), driven by the source's bones\n"
    "              (rigged sources only)\n"
    "and measures per method (fractions of the height / of the welded vertices):\n"
    "penetration_mean/max, contact_precision/recall/f1, contact_error,\n"
    "bone_length_dev, volume_change, jerk_ratio and, when TARGET shares the source's\n"
    "rig (same joint names, skinned), reference_error against TARGET skinned by the\n"
    "same clip, with its largest value reference_error_max and jerk_ratio_reference\n"
    "(jerk over the reference's own; target.reference_jerk_ratio: the reference's\n"
    "over the source's). Definitions: src/eval/metrics.h.\n"
    "  --source-as sequence   retarget from what a user without the source's rig has:\n"
    "                         its bind mesh, its joints' positions (a joints file) and\n"
    "                         the clip baked to a vertex cache (rigged: as loaded)\n"
    "  --target-as unrigged   retarget onto the target's bind mesh and joint positions\n"
    "                         alone (its weights unused); the measures and the\n"
    "                         reference still come from the rigged target\n"
    "  --methods LIST         comma-separated subset of mimic,harmonic,no_context,lbs\n"
    "                         (default: all)\n"
    "  -o OUT.json            also write the JSON report to OUT.json\n"
    "  --eval-frames N        frames (evenly spaced) for the penetration measure (32)\n"
    "  --target-inflate F     first move every target vertex along its welded\n"
    "                         area-weighted normal by F times the height (e.g. 0.03);\n"
    "                         rig and skin kept; no reference_error (none is exact)\n"
    "  --target-proportions legs=A,arms=B\n"
    "                         first re-proportion a rigged target through its rig:\n"
    "                         the bones below the thighs scaled by A, those below the\n"
    "                         upper arms by B (limbs by joint names; IK-chain hands\n"
    "                         follow the forearm), joint rotations kept, the bind mesh\n"
    "                         re-skinned, weights kept; the reference is the new rig\n"
    "                         posed with the clip's rotations. The joints scaled are\n"
    "                         listed in target.scaled_joints. Both options: proportions\n"
    "                         first. Definitions: src/eval/variants.h\n\n"
    "options:\n";

static const char *const method_name[MIMIC_EVAL_METHODS] = {"mimic", "harmonic", "no_context", "lbs"};

static cJSON *measures_json(const mimic_eval_measures *m)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "penetration_mean", m->penetration_mean);
    cJSON_AddNumberToObject(o, "penetration_max", m->penetration_max);
    cJSON_AddNumberToObject(o, "contact_precision", m->contact_precision);
    cJSON_AddNumberToObject(o, "contact_recall", m->contact_recall);
    cJSON_AddNumberToObject(o, "contact_f1", m->contact_f1);
    cJSON_AddNumberToObject(o, "contact_error", m->contact_error);
    if (m->has_bone_length) cJSON_AddNumberToObject(o, "bone_length_dev", m->bone_length_dev);
    else cJSON_AddNullToObject(o, "bone_length_dev");
    if (m->has_volume) cJSON_AddNumberToObject(o, "volume_change", m->volume_change);
    else cJSON_AddNullToObject(o, "volume_change");
    if (m->has_jerk) cJSON_AddNumberToObject(o, "jerk_ratio", m->jerk_ratio);
    else cJSON_AddNullToObject(o, "jerk_ratio");
    if (m->has_reference) {
        cJSON_AddNumberToObject(o, "reference_error", m->reference_error);
        cJSON_AddNumberToObject(o, "reference_error_max", m->reference_error_max);
        if (m->jerk_ratio_reference > 0) cJSON_AddNumberToObject(o, "jerk_ratio_reference", m->jerk_ratio_reference);
    }
    return o;
}

/* "legs=A,arms=B" (either part may be left out, then 1). Returns 0 when valid. */
static int parse_proportions(const char *v, double *legs, double *arms)
{
    while (*v) {
        double *dst = !strncmp(v, "legs=", 5) ? legs : !strncmp(v, "arms=", 5) ? arms : NULL;
        if (!dst) return 1;
        char *end;
        *dst = strtod(v + 5, &end);
        if (end == v + 5 || !(*dst > 0 && *dst < 10) || (*end && *end != ',')) return 1;
        v = *end ? end + 1 : end;
    }
    return 0;
}

int eval_retarget(int argc, char **argv)
{
    const char *paths[2] = {NULL, NULL}, *out_path = NULL, *v;
    int eval_frames = 32, reprop = 0, src_seq = 0, tgt_unrigged = 0;
    unsigned want = 0;
    double inflate = 0, legs = 1, arms = 1;
    cli_pair p = {.frame_b = -1};
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            printf("%s%s", help, cli_pair_help);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "-o"))) out_path = v;
        else if ((v = cli_opt(argc, argv, &i, "--eval-frames"))) {
            eval_frames = cli_int("--eval-frames", v);
            if (eval_frames < 1) return cli_usage("eval", "--eval-frames must be >= 1");
        } else if ((v = cli_opt(argc, argv, &i, "--target-inflate"))) {
            char *end;
            inflate = strtod(v, &end);
            if (*end || !(inflate > -0.5 && inflate < 0.5))
                return cli_usage("eval", "--target-inflate needs a number between -0.5 and 0.5");
        } else if ((v = cli_opt(argc, argv, &i, "--target-proportions"))) {
            if (parse_proportions(v, &legs, &arms))
                return cli_usage("eval", "--target-proportions needs legs=A,arms=B (factors > 0)");
            reprop = 1;
        } else if ((v = cli_opt(argc, argv, &i, "--source-as"))) {
            if (strcmp(v, "rigged") && strcmp(v, "sequence"))
                return cli_usage("eval", "--source-as takes rigged or sequence");
            src_seq = !strcmp(v, "sequence");
        } else if ((v = cli_opt(argc, argv, &i, "--target-as"))) {
            if (strcmp(v, "rigged") && strcmp(v, "unrigged"))
                return cli_usage("eval", "--target-as takes rigged or unrigged");
            tgt_unrigged = !strcmp(v, "unrigged");
        } else if ((v = cli_opt(argc, argv, &i, "--methods"))) {
            want = 0;
            for (const char *q = v; *q;) {
                size_t n = strcspn(q, ",");
                int found = 0;
                for (int m = 0; m < MIMIC_EVAL_METHODS; m++)
                    if (strlen(method_name[m]) == n && !strncmp(q, method_name[m], n)) want |= 1u << m, found = 1;
                if (!found) return cli_usage("eval", "--methods takes mimic, harmonic, no_context, lbs");
                q += n + (q[n] == ',');
            }
        } else if (cli_pair_opt(argc, argv, &i, &p)) continue;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("eval", "unknown option %s", argv[i]);
        else if (paths[1]) return cli_usage("eval", "SOURCE and TARGET only");
        else paths[paths[0] ? 1 : 0] = argv[i];
    }
    if (!paths[1]) return cli_usage("eval", "retarget needs SOURCE and TARGET");
    mimic_character src, tgt;
    mimic_anim anim;
    int rc = cli_pair_load(&p, paths[0], paths[1], &src, &anim, &tgt);
    if (rc) {
        cli_pair_free(&p);
        return rc;
    }
    mimic_error err = {{0}};
    mimic_eval_retarget_options eo = {.retarget = p.ro, .methods = want, .eval_frames = eval_frames,
                                      .inflate = inflate, .proportions = reprop, .legs = legs,
                                      .arms = arms, .source_as_sequence = src_seq,
                                      .target_as_unrigged = tgt_unrigged, .first_frame = p.frame_a,
                                      .progress = cli_progress_fn};
    mimic_eval_retarget_report e;
    mimic_result r = mimic_eval_retarget(&src, &tgt, &anim, &p.clip, &eo, &e, &err);
    const char *what = e.create_failed ? cli_pair_culprit(&p, paths[0], paths[1], &err)
                       : err.side == 0 ? paths[0] : paths[1];
    cJSON *report = NULL;
    if (r) goto done;
    report = cJSON_CreateObject();
    cJSON_AddStringToObject(report, "clip", e.clip);
    cJSON_AddNumberToObject(report, "frames", e.frames);
    cJSON_AddNumberToObject(report, "penetration_frame_step", e.penetration_frame_step);
    cJSON_AddStringToObject(report, "source_as", src_seq ? "sequence" : "rigged");
    cJSON_AddStringToObject(report, "target_as", tgt_unrigged ? "unrigged" : "rigged");
    cJSON *so = cJSON_AddObjectToObject(report, "source");
    cJSON_AddNumberToObject(so, "penetration_mean", e.source_penetration_mean);
    cJSON_AddNumberToObject(so, "penetration_max", e.source_penetration_max);
    cJSON_AddNumberToObject(so, "first_frame_contact_pairs", e.source_contact_pairs);
    cJSON_AddNumberToObject(so, "vertices", e.source_vertices);
    cJSON *to = cJSON_AddObjectToObject(report, "target");
    cJSON_AddNumberToObject(to, "rest_penetration", e.target_rest_penetration);
    cJSON_AddNumberToObject(to, "vertices", e.target_vertices);
    cJSON_AddBoolToObject(to, "reference", e.reference);
    if (e.reference_jerk_ratio > 0) cJSON_AddNumberToObject(to, "reference_jerk_ratio", e.reference_jerk_ratio);
    if (inflate != 0) cJSON_AddNumberToObject(to, "inflate", inflate);
    if (reprop) {
        cJSON_AddNumberToObject(to, "legs", legs);
        cJSON_AddNumberToObject(to, "arms", arms);
        cJSON *sj = cJSON_AddArrayToObject(to, "scaled_joints");
        for (int j = 0; j < e.nscaled; j++) cJSON_AddItemToArray(sj, cJSON_CreateString(e.scaled[j]));
    }
    cJSON *mo = cJSON_AddObjectToObject(report, "methods");
    if (!p.json)
        printf("%-11s %8s %8s %6s %6s %6s %8s %8s %8s %6s %8s\n", "method", "pen%", "penmax%",
               "prec", "recall", "F1", "c_err", "bone", "volume", "jerk", "ref_err");
    for (int m = 0; m < MIMIC_EVAL_METHODS; m++) {
        if (!e.ran[m]) continue;
        const mimic_eval_measures *me = &e.methods[m];
        cJSON_AddItemToObject(mo, method_name[m], measures_json(me));
        if (!p.json) {
            printf("%-11s %8.3f %8.3f %6.3f %6.3f %6.3f %8.4f %8.4f %8.4f ", method_name[m],
                   100 * me->penetration_mean, 100 * me->penetration_max, me->contact_precision,
                   me->contact_recall, me->contact_f1, me->contact_error, me->bone_length_dev,
                   me->volume_change);
            if (me->has_jerk) printf("%6.3f ", me->jerk_ratio);
            else printf("%6s ", "-");
            if (me->has_reference) printf("%8.4f\n", me->reference_error);
            else printf("%8s\n", "-");
        }
    }
    char *text = cJSON_PrintUnformatted(report);
    if (!text) {
        r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    if (p.json) puts(text);
    else
        printf("source penetration %.3f%% (max %.3f%%), target rest penetration %.3f%%\n",
               100 * e.source_penetration_mean, 100 * e.source_penetration_max,
               100 * e.target_rest_penetration);
    if (out_path) {
        mimic_atomic f;
        what = out_path;
        if (!(r = mimic_atomic_begin(&f, out_path, &err)))
            r = mimic_atomic_end(&f, fprintf(f.f, "%s\n", text) < 0, &err);
    }
    free(text);
done:
    if (r) rc = cli_report(what, r, &err);
    cJSON_Delete(report);
    mimic_eval_retarget_report_free(&e);
    mimic_anim_free(&anim);
    mimic_character_free(&src);
    mimic_character_free(&tgt);
    cli_pair_free(&p);
    return rc;
}
