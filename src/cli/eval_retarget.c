/* mimic eval retarget: the Context Graph's measurements (issue 4) for the
 * method and its baselines on one source clip and one target. Definitions of
 * every number: src/eval/metrics.h; the LBS baseline: src/eval/lbs_baseline.h. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "context/nicp.h"
#include "eval/lbs_baseline.h"
#include "eval/metrics.h"
#include "eval/variants.h"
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
    "same clip, with its largest value reference_error_max. Definitions:\n"
    "src/eval/metrics.h.\n"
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

enum { M_MIMIC, M_HARMONIC, M_NO_CONTEXT, M_LBS, M_COUNT };
static const char *method_name[M_COUNT] = {"mimic", "harmonic", "no_context", "lbs"};

typedef struct side {
    mimic_parts parts;
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    mimic_eval_body body;
} side;

static mimic_result side_init(side *s, const mimic_character *c, mimic_error *err)
{
    unsigned char *def = mimic_calloc((size_t)c->skel.njoints + 1, 1);
    if (!def) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    mimic_deforming_joints(c, def);
    mimic_result r = mimic_segment(&c->mesh, &c->skel, def, c->up, &s->parts, err);
    free(def);
    if (!r) r = mimic_parts_adjacency(&s->parts, &c->mesh, &c->skel, 0, s->adj, err);
    if (!r) r = mimic_eval_body_init(&s->body, &c->mesh, &s->parts, s->adj,
                                     mimic_height(c->mesh.v, c->mesh.nv, c->up), err);
    return r;
}

static void side_free(side *s)
{
    mimic_eval_body_free(&s->body);
    mimic_parts_free(&s->parts);
}

/* Welded-vertex correspondence from the registration: a source vertex goes
 * to the corner of largest barycentric of its closest target point; a target
 * vertex to that of its closest point on the registered source. */
static mimic_result correspondence(const mimic_nicp *reg, const mimic_character *src,
                                   const mimic_character *tgt, const mimic_eval_body *sb,
                                   const mimic_eval_body *tb, int *s2t, int *t2s, mimic_error *err)
{
    for (int i = 0; i < sb->nw; i++) {
        int tri;
        double bary[3];
        int raw = sb->rep[i];
        double p[3];
        memcpy(p, reg->pos + 3 * (size_t)raw, sizeof p);
        if (!mimic_bvh_closest(&reg->target, p, 0, NULL, &tri, bary, NULL)) tri = 0, bary[0] = 1;
        int k = bary[1] > bary[0] ? (bary[2] > bary[1] ? 2 : 1) : (bary[2] > bary[0] ? 2 : 0);
        s2t[i] = tgt->mesh.weld[tgt->mesh.tri[3 * tri + k]];
    }
    mimic_bvh bvh = {0};
    mimic_result r = mimic_bvh_build(&bvh, reg->pos, reg->nv, reg->tri, reg->ntri, err);
    for (int i = 0; i < tb->nw && !r; i++) {
        int tri;
        double bary[3];
        if (!mimic_bvh_closest(&bvh, tgt->mesh.v + 3 * (size_t)tb->rep[i], 0, NULL, &tri, bary, NULL))
            tri = 0, bary[0] = 1;
        int k = bary[1] > bary[0] ? (bary[2] > bary[1] ? 2 : 1) : (bary[2] > bary[0] ? 2 : 0);
        t2s[i] = src->mesh.weld[reg->tri[3 * tri + k]];
    }
    mimic_bvh_free(&bvh);
    return r;
}

/* The skeletal clip behind the baked motion, or NULL (vertex animations). */
static mimic_clip *find_clip(const cli_pair *p, mimic_character *src, mimic_clip **own, int *nown,
                             mimic_error *err, mimic_result *r)
{
    *r = MIMIC_OK;
    if (p->motion.anim) {
        char ext[16];
        mimic_path_ext(p->motion.anim, ext, sizeof ext);
        if (strcmp(ext, "iqm")) return NULL;
        if ((*r = mimic_load_iqm_clips(p->motion.anim, &src->skel, own, nown, err))) return NULL;
        for (int i = 0; i < *nown; i++)
            if (!p->motion.clip || !strcmp((*own)[i].name, p->motion.clip)) return &(*own)[i];
        return NULL;
    }
    if (!p->motion.clip) return src->nclips ? &src->clips[0] : NULL;
    for (int i = 0; i < src->nclips; i++)
        if (!strcmp(src->clips[i].name, p->motion.clip)) return &src->clips[i];
    return NULL;
}

static int same_rig(const mimic_character *a, const mimic_character *b)
{
    if (a->skel.njoints != b->skel.njoints || b->skin.nv != b->mesh.nv || !b->skin.nv) return 0;
    for (int j = 0; j < a->skel.njoints; j++)
        if (strcmp(a->skel.joints[j].name, b->skel.joints[j].name) ||
            a->skel.joints[j].parent != b->skel.joints[j].parent)
            return 0;
    return 1;
}

typedef struct measures {
    double pen_mean, pen_max, prec, rec, f1, cerr, bone, vol, jerk, ref, ref_max;
    int has_jerk, has_ref, has_vol, has_bone;
} measures;

static cJSON *measures_json(const measures *m)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "penetration_mean", m->pen_mean);
    cJSON_AddNumberToObject(o, "penetration_max", m->pen_max);
    cJSON_AddNumberToObject(o, "contact_precision", m->prec);
    cJSON_AddNumberToObject(o, "contact_recall", m->rec);
    cJSON_AddNumberToObject(o, "contact_f1", m->f1);
    cJSON_AddNumberToObject(o, "contact_error", m->cerr);
    if (m->has_bone) cJSON_AddNumberToObject(o, "bone_length_dev", m->bone);
    else cJSON_AddNullToObject(o, "bone_length_dev");
    if (m->has_vol) cJSON_AddNumberToObject(o, "volume_change", m->vol);
    else cJSON_AddNullToObject(o, "volume_change");
    if (m->has_jerk) cJSON_AddNumberToObject(o, "jerk_ratio", m->jerk);
    else cJSON_AddNullToObject(o, "jerk_ratio");
    if (m->has_ref) {
        cJSON_AddNumberToObject(o, "reference_error", m->ref);
        cJSON_AddNumberToObject(o, "reference_error_max", m->ref_max);
    }
    return o;
}

/* Penetration over the evaluated frames (every `step`-th) of anim. */
static mimic_result penetration(side *s, const float *anim, int frames, int step, int threads,
                                double *mean, double *max, mimic_error *err)
{
    size_t fs = 3 * (size_t)s->body.mesh->nv;
    double sum = 0;
    int n = 0;
    *max = 0;
    for (int f = 0; f < frames; f += step) {
        double sh;
        mimic_result r = mimic_eval_penetration(&s->body, anim + f * fs, threads, &sh, err);
        if (r) return r;
        sum += sh;
        if (sh > *max) *max = sh;
        n++;
    }
    *mean = n ? sum / n : 0;
    return MIMIC_OK;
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
    int want[M_COUNT] = {1, 1, 1, 1};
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
            for (int m = 0; m < M_COUNT; m++) want[m] = 0;
            for (const char *q = v; *q;) {
                size_t n = strcspn(q, ",");
                int found = 0;
                for (int m = 0; m < M_COUNT; m++)
                    if (strlen(method_name[m]) == n && !strncmp(q, method_name[m], n)) want[m] = found = 1;
                if (!found) return cli_usage("eval", "--methods takes mimic, harmonic, no_context, lbs");
                q += n + (q[n] == ',');
            }
        } else if (cli_pair_opt(argc, argv, &i, &p)) continue;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("eval", "unknown option %s", argv[i]);
        else if (paths[1]) return cli_usage("eval", "SOURCE and TARGET only");
        else paths[paths[0] ? 1 : 0] = argv[i];
    }
    if (!paths[1]) return cli_usage("eval", "retarget needs SOURCE and TARGET");
    mimic_character src, tgt, src_u = {0}, tgt_u = {0};
    mimic_anim anim;
    int rc = cli_pair_load(&p, paths[0], paths[1], &src, &anim, &tgt);
    if (rc) {
        cli_pair_free(&p);
        return rc;
    }
    mimic_error err = {{0}};
    mimic_result r = MIMIC_OK;
    side ss = {0}, ts = {0};
    mimic_nicp reg = {0};
    mimic_lbs_baseline lbs = {0};
    mimic_joint_carrier carrier = {0};
    mimic_clip *own = NULL;
    int nown = 0, nf = anim.frames, nvs = src.mesh.nv, nvt = tgt.mesh.nv;
    size_t fst = 3 * (size_t)nvt;
    float *out[M_COUNT] = {NULL}, *ref = NULL;
    int *s2t = NULL, *t2s = NULL, *bones = NULL;
    double *joints = NULL, *globals = NULL, *vglobals = NULL;
    mimic_proportions prop = {0};
    mimic_skeleton orig_skel = {0};     /* the target's rig before re-proportioning */
    cJSON *report = NULL;
    const char *what = paths[1];
    int threads = p.ro.threads > 0 ? p.ro.threads : MIMIC_DEFAULT_THREADS;
    if (!tgt.skel.njoints) {
        r = mimic_fail(&err, MIMIC_ERR_INPUT, "the target needs joints (a rig or --target-joints)");
        goto done;
    }
    if (reprop) {
        orig_skel.joints = mimic_calloc((size_t)tgt.skel.njoints, sizeof(mimic_joint));
        if (!orig_skel.joints) {
            r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
            goto done;
        }
        orig_skel.njoints = tgt.skel.njoints;
        memcpy(orig_skel.joints, tgt.skel.joints, (size_t)tgt.skel.njoints * sizeof(mimic_joint));
        if ((r = mimic_proportions_init(&prop, &tgt.skel, tgt.up, legs, arms, &err)) ||
            (r = mimic_proportions_apply(&prop, &tgt, &err)))
            goto done;
    }
    if (inflate != 0 && (r = mimic_variant_inflate(&tgt, inflate, &err))) goto done;
    what = paths[0];
    if ((r = side_init(&ss, &src, &err))) goto done;
    what = paths[1];
    if ((r = side_init(&ts, &tgt, &err))) goto done;
    if ((r = mimic_nicp_register(&src.mesh, src.up, &src.skel, &tgt.mesh, tgt.up, &tgt.skel, NULL,
                                 &reg, &err)))
        goto done;
    s2t = mimic_calloc((size_t)ss.body.nw + 1, sizeof(int));
    t2s = mimic_calloc((size_t)ts.body.nw + 1, sizeof(int));
    if (!s2t || !t2s) {
        r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    if ((r = correspondence(&reg, &src, &tgt, &ss.body, &ts.body, s2t, t2s, &err))) goto done;
    mimic_clip *clip = find_clip(&p, &src, &own, &nown, &err, &r);
    if (r) goto done;
    int rigged = clip && src.skel.njoints && src.skin.nv == nvs;
    int has_ref = rigged && same_rig(&src, &tgt) && inflate == 0;

    /* What a user without the rigs would give mimic. */
    what = paths[0];
    if (src_seq && (r = mimic_character_unrigged_copy(&src, &src_u, &err))) goto done;
    what = paths[1];
    if (tgt_unrigged && (r = mimic_character_unrigged_copy(&tgt, &tgt_u, &err))) goto done;
    const mimic_character *src_in = src_seq ? &src_u : &src, *tgt_in = tgt_unrigged ? &tgt_u : &tgt;

    /* The methods' animations. */
    for (int m = 0; m < M_COUNT; m++) {
        if (!want[m] || (m == M_LBS && (!rigged || src_seq))) continue;
        /* "harmonic" would repeat "mimic" */
        if (m == M_HARMONIC && p.ro.method == MIMIC_METHOD_HARMONIC) continue;
        out[m] = mimic_calloc((size_t)nf * fst + 1, sizeof(float));
        if (!out[m]) {
            r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
            goto done;
        }
        if (m == M_LBS) {
            if ((r = mimic_lbs_baseline_build(&lbs, &src, &tgt, &reg, p.ro.joint_map,
                                              p.ro.joint_map_pairs, &err)))
                goto done;
            for (int f = 0; f < nf; f++)
                mimic_lbs_baseline_frame(&lbs, clip, (p.frame_a + f) / anim.fps, out[m] + f * fst, NULL);
            continue;
        }
        mimic_retarget_options ro = p.ro;
        ro.source_motion = &anim;
        if (m != M_MIMIC) ro.method = MIMIC_METHOD_HARMONIC;
        if (m == M_NO_CONTEXT) ro.no_context = 1;
        mimic_retarget *rt = NULL;
        if ((r = mimic_retarget_create(&rt, src_in, tgt_in, &ro, &err))) {
            what = cli_pair_culprit(&p, paths[0], paths[1], &err);
            goto done;
        }
        for (int f = 0; f < nf && !r; f++) {
            r = mimic_retarget_frame(rt, anim.pos + f * 3 * (size_t)nvs, out[m] + f * fst, NULL, &err);
            cli_progress(method_name[m], f + 1, nf);
        }
        mimic_retarget_destroy(rt);
        if (r) goto done;
    }
    if (has_ref) {
        ref = mimic_calloc((size_t)nf * fst + 1, sizeof(float));
        globals = mimic_calloc((size_t)tgt.skel.njoints * 16, sizeof(double));
        vglobals = mimic_calloc((size_t)tgt.skel.njoints * 16, sizeof(double));
        if (!ref || !globals || !vglobals) {
            r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
            goto done;
        }
        for (int f = 0; f < nf; f++) {
            mimic_pose_globals(reprop ? &orig_skel : &tgt.skel, clip, (p.frame_a + f) / anim.fps,
                               globals);
            if (reprop) mimic_proportions_globals(&prop, globals, vglobals);
            mimic_skin_positions(&tgt, reprop ? vglobals : globals, ref + f * fst);
        }
    }

    /* Joints carried by the deformation and the bones measured (metrics.h). */
    int mt = tgt.skel.njoints, nbones = 0;
    double *rest_j = mimic_calloc(3 * (size_t)mt, sizeof(double));
    unsigned char *def = mimic_calloc((size_t)mt, 1);
    bones = mimic_calloc(2 * (size_t)mt, sizeof(int));
    joints = mimic_calloc((size_t)nf * 3 * mt, sizeof(double));
    if (!rest_j || !def || !bones || !joints) {
        free(rest_j), free(def);
        r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    mimic_deforming_joints(&tgt, def);
    for (int j = 0; j < mt; j++) memcpy(rest_j + 3 * j, tgt.skel.joints[j].pos, 3 * sizeof(double));
    nbones = mimic_eval_bones(&tgt.skel, def, 0.02 * ts.body.height, bones);
    free(def);
    /* the target's own skin, else the weights transferred for the LBS baseline */
    const mimic_skin *skin = tgt.skin.nv == nvt ? &tgt.skin : lbs.skin.nv == nvt ? &lbs.skin : NULL;
    if (skin && !(r = mimic_joint_carrier_build(&carrier, &tgt.mesh, skin, rest_j, mt, &err)))
        nbones = mimic_joint_carrier_filter(&carrier, bones, nbones, 12);
    if (!skin) nbones = 0;
    double *rest_carried = mimic_calloc(3 * (size_t)mt, sizeof(double));
    float *restf = mimic_calloc(fst, sizeof(float));
    if (!r && (!rest_carried || !restf)) r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r && skin) {
        for (size_t i = 0; i < fst; i++) restf[i] = (float)tgt.mesh.v[i];
        mimic_joint_carrier_apply(&carrier, restf, rest_carried);
    }
    free(rest_j);
    free(restf);
    if (r) {
        free(rest_carried);
        goto done;
    }

    int step = nf > eval_frames ? (nf + eval_frames - 1) / eval_frames : 1;
    report = cJSON_CreateObject();
    cJSON_AddStringToObject(report, "clip", anim.name);
    cJSON_AddNumberToObject(report, "frames", nf);
    cJSON_AddNumberToObject(report, "penetration_frame_step", step);
    cJSON_AddStringToObject(report, "source_as", src_seq ? "sequence" : "rigged");
    cJSON_AddStringToObject(report, "target_as", tgt_unrigged ? "unrigged" : "rigged");
    double sj = mimic_eval_jerk(&ss.body, anim.pos, nf);
    {
        double pm, px;
        int *pairs, npairs;
        what = paths[0];
        if ((r = penetration(&ss, anim.pos, nf, step, threads, &pm, &px, &err)) ||
            (r = mimic_eval_contact_pairs(&ss.body, anim.pos, 0, &pairs, &npairs, &err))) {
            free(rest_carried);
            goto done;
        }
        free(pairs);
        cJSON *so = cJSON_AddObjectToObject(report, "source");
        cJSON_AddNumberToObject(so, "penetration_mean", pm);
        cJSON_AddNumberToObject(so, "penetration_max", px);
        cJSON_AddNumberToObject(so, "first_frame_contact_pairs", npairs);
        cJSON_AddNumberToObject(so, "vertices", ss.body.nw);
        double rest;
        what = paths[1];
        if ((r = mimic_eval_penetration(&ts.body, NULL, threads, &rest, &err))) {
            free(rest_carried);
            goto done;
        }
        cJSON *to = cJSON_AddObjectToObject(report, "target");
        cJSON_AddNumberToObject(to, "rest_penetration", rest);
        cJSON_AddNumberToObject(to, "vertices", ts.body.nw);
        cJSON_AddBoolToObject(to, "reference", has_ref);
        if (inflate != 0) cJSON_AddNumberToObject(to, "inflate", inflate);
        if (reprop) {
            cJSON_AddNumberToObject(to, "legs", legs);
            cJSON_AddNumberToObject(to, "arms", arms);
            cJSON *sj = cJSON_AddArrayToObject(to, "scaled_joints");
            for (int j = 0; j < prop.njoints; j++)
                if (prop.scale[j] != 1)
                    cJSON_AddItemToArray(sj, cJSON_CreateString(orig_skel.joints[j].name));
        }
    }
    cJSON *mo = cJSON_AddObjectToObject(report, "methods");
    if (!p.json)
        printf("%-11s %8s %8s %6s %6s %6s %8s %8s %8s %6s %8s\n", "method", "pen%", "penmax%",
               "prec", "recall", "F1", "c_err", "bone", "volume", "jerk", "ref_err");
    for (int m = 0; m < M_COUNT && !r; m++) {
        if (!out[m]) continue;
        measures me = {0};
        mimic_contact_stats cs = {0};
        if ((r = penetration(&ts, out[m], nf, step, threads, &me.pen_mean, &me.pen_max, &err))) break;
        for (int f = 0; f < nf && !r; f++)
            r = mimic_eval_contacts(&ss.body, anim.pos + f * 3 * (size_t)nvs, &ts.body, out[m] + f * fst,
                                    s2t, t2s, 0, &cs, &err);
        if (r) break;
        mimic_contact_summary(&cs, &me.prec, &me.rec, &me.f1, &me.cerr);
        for (int f = 0; f < nf; f++) {
            if (skin) mimic_joint_carrier_apply(&carrier, out[m] + f * fst, joints + (size_t)f * 3 * mt);
            me.vol += mimic_eval_volume_change(&ts.body, out[m] + f * fst) / nf;
        }
        me.has_bone = nbones > 0;
        me.has_vol = ts.body.ncomp > 0;
        me.bone = mimic_eval_bone_length_dev(joints, nf, mt, rest_carried, bones, nbones);
        double tj = mimic_eval_jerk(&ts.body, out[m], nf);
        me.has_jerk = sj > 0 && tj >= 0;
        me.jerk = me.has_jerk ? tj / sj : 0;
        me.has_ref = has_ref;
        if (has_ref) me.ref = mimic_eval_reference_error(&ts.body, out[m], ref, nf, &me.ref_max);
        cJSON_AddItemToObject(mo, method_name[m], measures_json(&me));
        if (!p.json) {
            printf("%-11s %8.3f %8.3f %6.3f %6.3f %6.3f %8.4f %8.4f %8.4f ", method_name[m],
                   100 * me.pen_mean, 100 * me.pen_max, me.prec, me.rec, me.f1, me.cerr, me.bone,
                   me.vol);
            if (me.has_jerk) printf("%6.3f ", me.jerk);
            else printf("%6s ", "-");
            if (has_ref) printf("%8.4f\n", me.ref);
            else printf("%8s\n", "-");
        }
    }
    free(rest_carried);
    if (r) goto done;
    char *text = cJSON_PrintUnformatted(report);
    if (!text) {
        r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    if (p.json) puts(text);
    else {
        cJSON *so = cJSON_GetObjectItem(report, "source"), *to = cJSON_GetObjectItem(report, "target");
        printf("source penetration %.3f%% (max %.3f%%), target rest penetration %.3f%%\n",
               100 * cJSON_GetObjectItem(so, "penetration_mean")->valuedouble,
               100 * cJSON_GetObjectItem(so, "penetration_max")->valuedouble,
               100 * cJSON_GetObjectItem(to, "rest_penetration")->valuedouble);
    }
    if (out_path) {
        size_t tn = strlen(out_path) + 32;
        char *tmp = malloc(tn);
        FILE *f = tmp ? mimic_atomic_open(out_path, tmp, tn, &err) : NULL;
        what = out_path;
        if (!f) r = tmp ? MIMIC_ERR_INPUT : mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
        else r = mimic_atomic_finish(f, tmp, out_path, fprintf(f, "%s\n", text) < 0, &err);
        free(tmp);
    }
    free(text);
done:
    if (r) rc = cli_report(what, r, &err);
    cJSON_Delete(report);
    for (int m = 0; m < M_COUNT; m++) free(out[m]);
    free(ref);
    free(globals);
    free(vglobals);
    free(orig_skel.joints);
    mimic_proportions_free(&prop);
    free(s2t);
    free(t2s);
    free(bones);
    free(joints);
    for (int i = 0; i < nown; i++) mimic_clip_free(&own[i]);
    free(own);
    mimic_joint_carrier_free(&carrier);
    mimic_lbs_baseline_free(&lbs);
    mimic_nicp_free(&reg);
    side_free(&ss);
    side_free(&ts);
    mimic_anim_free(&anim);
    mimic_character_free(&src);
    mimic_character_free(&tgt);
    mimic_character_free(&src_u);
    mimic_character_free(&tgt_u);
    cli_pair_free(&p);
    return rc;
}
