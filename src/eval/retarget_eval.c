/* The Context Graph's measurements (issue 4, `mimic eval retarget`): the
 * method and its baselines on one source motion and one target. Every
 * number is defined in eval/metrics.h; the LBS baseline in
 * eval/lbs_baseline.h; the target's variants in eval/variants.h. */
#include <stdlib.h>
#include <string.h>

#include "context/nicp.h"
#include "context/segment.h"
#include "eval/lbs_baseline.h"
#include "eval/metrics.h"
#include "eval/variants.h"
#include "geometry/bvh.h"
#include "util/util.h"

static const char *const method_label[MIMIC_EVAL_METHODS] = {"mimic", "harmonic", "no_context", "lbs"};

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

/* The corner of largest barycentric. */
static int corner(const double bary[3])
{
    return bary[1] > bary[0] ? (bary[2] > bary[1] ? 2 : 1) : (bary[2] > bary[0] ? 2 : 0);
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
        double p[3];
        memcpy(p, reg->pos + 3 * (size_t)sb->rep[i], sizeof p);
        if (!mimic_bvh_closest(&reg->target, p, 0, NULL, &tri, bary, NULL)) tri = 0, bary[0] = 1;
        s2t[i] = tgt->mesh.weld[tgt->mesh.tri[3 * tri + corner(bary)]];
    }
    mimic_bvh bvh = {0};
    mimic_result r = mimic_bvh_build(&bvh, reg->pos, reg->nv, reg->tri, reg->ntri, err);
    for (int i = 0; i < tb->nw && !r; i++) {
        int tri;
        double bary[3];
        if (!mimic_bvh_closest(&bvh, tgt->mesh.v + 3 * (size_t)tb->rep[i], 0, NULL, &tri, bary, NULL))
            tri = 0, bary[0] = 1;
        t2s[i] = src->mesh.weld[reg->tri[3 * tri + corner(bary)]];
    }
    mimic_bvh_free(&bvh);
    return r;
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

/* Everything one evaluation holds, freed together. */
typedef struct work {
    side ss, ts;
    mimic_nicp reg;
    mimic_lbs_baseline lbs;
    mimic_joint_carrier carrier;
    mimic_character src_u, tgt_u;
    mimic_proportions prop;
    mimic_skeleton orig_skel;       /* the target's rig before re-proportioning */
    float *out[MIMIC_EVAL_METHODS], *ref;
    int *s2t, *t2s, *bones;
    double *joints, *globals, *vglobals, *rest_carried;
} work;

static void work_free(work *w)
{
    for (int m = 0; m < MIMIC_EVAL_METHODS; m++) free(w->out[m]);
    free(w->ref);
    free(w->globals);
    free(w->vglobals);
    free(w->orig_skel.joints);
    mimic_proportions_free(&w->prop);
    free(w->s2t);
    free(w->t2s);
    free(w->bones);
    free(w->joints);
    free(w->rest_carried);
    mimic_joint_carrier_free(&w->carrier);
    mimic_lbs_baseline_free(&w->lbs);
    mimic_nicp_free(&w->reg);
    side_free(&w->ss);
    side_free(&w->ts);
    mimic_character_free(&w->src_u);
    mimic_character_free(&w->tgt_u);
}

/* The progress of one method: its name as the label. */
typedef struct relabel {
    const mimic_eval_retarget_options *opt;
    const char *label;
} relabel;

static void progress_as(const char *label, int done, int total, void *user)
{
    (void)label;
    const relabel *rl = user;
    rl->opt->progress(rl->label, done, total, rl->opt->user);
}

/* The target posed as the reference: on the source's rig, by its clip; a
 * re-proportioned target by the original rig's poses carried through the
 * new proportions. */
static mimic_result reference(work *w, const mimic_character *src, const mimic_character *tgt,
                              const mimic_clip *clip, const mimic_anim *motion,
                              const mimic_eval_retarget_options *opt, mimic_error *err)
{
    int nf = motion->frames;
    if (!opt->proportions) {
        mimic_anim ref;
        mimic_result r = mimic_reference_anim(src, tgt, clip, motion->fps, opt->first_frame, nf, &ref, err);
        w->ref = ref.pos;   /* owned by w now */
        return r;
    }
    size_t fst = 3 * (size_t)tgt->mesh.nv;
    w->ref = mimic_calloc((size_t)nf * fst + 1, sizeof(float));
    w->globals = mimic_calloc((size_t)tgt->skel.njoints * 16, sizeof(double));
    w->vglobals = mimic_calloc((size_t)tgt->skel.njoints * 16, sizeof(double));
    if (!w->ref || !w->globals || !w->vglobals) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int f = 0; f < nf; f++) {
        mimic_pose_globals(&w->orig_skel, clip, (opt->first_frame + f) / motion->fps, w->globals);
        mimic_proportions_globals(&w->prop, w->globals, w->vglobals);
        mimic_skin_positions(tgt, w->vglobals, w->ref + f * fst);
    }
    return MIMIC_OK;
}

/* The joints carried by the deformation and the bones measured (metrics.h):
 * *nbones bones into w->bones, the carried rest joints into w->rest_carried. */
static mimic_result bones_setup(work *w, const mimic_character *tgt, int *nbones, int *carried,
                                mimic_error *err)
{
    int mt = tgt->skel.njoints, nvt = tgt->mesh.nv;
    size_t fst = 3 * (size_t)nvt;
    mimic_result r = MIMIC_OK;
    double *rest_j = mimic_calloc(3 * (size_t)mt, sizeof(double));
    unsigned char *def = mimic_calloc((size_t)mt, 1);
    float *restf = mimic_calloc(fst, sizeof(float));
    w->bones = mimic_calloc(2 * (size_t)mt, sizeof(int));
    w->rest_carried = mimic_calloc(3 * (size_t)mt, sizeof(double));
    if (!rest_j || !def || !restf || !w->bones || !w->rest_carried) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    mimic_deforming_joints(tgt, def);
    for (int j = 0; j < mt; j++) memcpy(rest_j + 3 * j, tgt->skel.joints[j].pos, 3 * sizeof(double));
    *nbones = mimic_eval_bones(&tgt->skel, def, 0.02 * w->ts.body.height, w->bones);
    /* the target's own skin, else the weights transferred for the LBS baseline */
    const mimic_skin *skin = tgt->skin.nv == nvt ? &tgt->skin : w->lbs.skin.nv == nvt ? &w->lbs.skin : NULL;
    *carried = skin != NULL;
    if (!skin) {
        *nbones = 0;
        goto done;
    }
    if ((r = mimic_joint_carrier_build(&w->carrier, &tgt->mesh, skin, rest_j, mt, err))) goto done;
    *nbones = mimic_joint_carrier_filter(&w->carrier, w->bones, *nbones, 12);
    for (size_t i = 0; i < fst; i++) restf[i] = (float)tgt->mesh.v[i];
    mimic_joint_carrier_apply(&w->carrier, restf, w->rest_carried);
done:
    free(rest_j);
    free(def);
    free(restf);
    return r;
}

/* One method's measures of its animation out (nf frames of the target). */
static mimic_result measure(work *w, const mimic_character *tgt, const mimic_anim *motion,
                            const float *out, int step, int threads, int nbones, int carried,
                            double src_jerk, int has_ref, mimic_eval_measures *me, mimic_error *err)
{
    int nf = motion->frames, mt = tgt->skel.njoints;
    size_t fst = 3 * (size_t)tgt->mesh.nv, fss = 3 * (size_t)motion->nv;
    mimic_contact_stats cs = {0};
    memset(me, 0, sizeof *me);
    mimic_result r = penetration(&w->ts, out, nf, step, threads, &me->penetration_mean,
                                 &me->penetration_max, err);
    for (int f = 0; f < nf && !r; f++)
        r = mimic_eval_contacts(&w->ss.body, motion->pos + f * fss, &w->ts.body, out + f * fst, w->s2t,
                                w->t2s, 0, &cs, err);
    if (r) return r;
    mimic_contact_summary(&cs, &me->contact_precision, &me->contact_recall, &me->contact_f1,
                          &me->contact_error);
    for (int f = 0; f < nf; f++) {
        if (carried) mimic_joint_carrier_apply(&w->carrier, out + f * fst, w->joints + (size_t)f * 3 * mt);
        me->volume_change += mimic_eval_volume_change(&w->ts.body, out + f * fst) / nf;
    }
    me->has_bone_length = nbones > 0;
    me->has_volume = w->ts.body.ncomp > 0;
    me->bone_length_dev = mimic_eval_bone_length_dev(w->joints, nf, mt, w->rest_carried, w->bones, nbones);
    double tj = mimic_eval_jerk(&w->ts.body, out, nf);
    me->has_jerk = src_jerk > 0 && tj >= 0;
    me->jerk_ratio = me->has_jerk ? tj / src_jerk : 0;
    me->has_reference = has_ref;
    if (has_ref) {
        me->reference_error = mimic_eval_reference_error(&w->ts.body, out, w->ref, nf, &me->reference_error_max);
        double rj = mimic_eval_jerk(&w->ts.body, w->ref, nf);
        me->jerk_ratio_reference = rj > 0 && tj >= 0 ? tj / rj : 0;
    }
    return MIMIC_OK;
}

void mimic_eval_retarget_report_free(mimic_eval_retarget_report *r)
{
    if (!r) return;
    free(r->scaled);
    memset(r, 0, sizeof *r);
}

/* Fails with the side at fault. */
static mimic_result at(mimic_error *err, int side, mimic_result r)
{
    if (r && err) err->side = side;
    return r;
}

mimic_result mimic_eval_retarget(const mimic_character *src, mimic_character *tgt,
                                 const mimic_anim *motion, const mimic_clip *clip_in,
                                 const mimic_eval_retarget_options *opt,
                                 mimic_eval_retarget_report *out, mimic_error *err)
{
    memset(out, 0, sizeof *out);
    work w = {0};
    mimic_result r = MIMIC_OK;
    const mimic_clip *clip = clip_in && clip_in->frames > 0 ? clip_in : NULL;
    int nf = motion->frames, nvs = src->mesh.nv, nvt = tgt->mesh.nv;
    size_t fst = 3 * (size_t)nvt;
    int threads = opt->retarget.threads > 0 ? opt->retarget.threads : MIMIC_DEFAULT_THREADS;
    int eval_frames = opt->eval_frames > 0 ? opt->eval_frames : 32;
    unsigned want = opt->methods ? opt->methods : (1u << MIMIC_EVAL_METHODS) - 1;
    if (!tgt->skel.njoints) {
        r = at(err, 1, mimic_fail(err, MIMIC_ERR_INPUT, "the target needs joints (a rig or --target-joints)"));
        goto done;
    }
    if (motion->nv != nvs || nf < 1) {
        r = at(err, 0, mimic_fail(err, MIMIC_ERR_USAGE, "eval retarget: the motion is not of the source's mesh"));
        goto done;
    }
    if (opt->proportions) {
        w.orig_skel.joints = mimic_calloc((size_t)tgt->skel.njoints, sizeof(mimic_joint));
        if (!w.orig_skel.joints) {
            r = at(err, 1, mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"));
            goto done;
        }
        w.orig_skel.njoints = tgt->skel.njoints;
        memcpy(w.orig_skel.joints, tgt->skel.joints, (size_t)tgt->skel.njoints * sizeof(mimic_joint));
        if ((r = mimic_proportions_init(&w.prop, &tgt->skel, tgt->up, opt->legs, opt->arms, err)) ||
            (r = mimic_proportions_apply(&w.prop, tgt, err))) {
            r = at(err, 1, r);
            goto done;
        }
        out->scaled = mimic_calloc((size_t)w.prop.njoints + 1, sizeof *out->scaled);
        if (!out->scaled) {
            r = at(err, 1, mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"));
            goto done;
        }
        for (int j = 0; j < w.prop.njoints; j++)
            if (w.prop.scale[j] != 1)
                snprintf(out->scaled[out->nscaled++], MIMIC_NAME_MAX, "%s", w.orig_skel.joints[j].name);
    }
    if (opt->inflate != 0 && (r = mimic_variant_inflate(tgt, opt->inflate, err))) {
        r = at(err, 1, r);
        goto done;
    }
    if ((r = side_init(&w.ss, src, err))) {
        r = at(err, 0, r);
        goto done;
    }
    if ((r = side_init(&w.ts, tgt, err)) ||
        (r = mimic_nicp_register(&src->mesh, src->up, &src->skel, &tgt->mesh, tgt->up, &tgt->skel, NULL,
                                 &w.reg, err))) {
        r = at(err, 1, r);
        goto done;
    }
    w.s2t = mimic_calloc((size_t)w.ss.body.nw + 1, sizeof(int));
    w.t2s = mimic_calloc((size_t)w.ts.body.nw + 1, sizeof(int));
    if (!w.s2t || !w.t2s) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r) r = correspondence(&w.reg, src, tgt, &w.ss.body, &w.ts.body, w.s2t, w.t2s, err);
    if (r) {
        r = at(err, 1, r);
        goto done;
    }
    int rigged = clip && src->skel.njoints && src->skin.nv == nvs;
    int has_ref = rigged && mimic_same_rig(src, tgt) && opt->inflate == 0;

    /* What a user without the rigs would give mimic. */
    if (opt->source_as_sequence && (r = mimic_character_unrigged_copy(src, &w.src_u, err))) {
        r = at(err, 0, r);
        goto done;
    }
    if (opt->target_as_unrigged && (r = mimic_character_unrigged_copy(tgt, &w.tgt_u, err))) {
        r = at(err, 1, r);
        goto done;
    }
    const mimic_character *src_in = opt->source_as_sequence ? &w.src_u : src;
    const mimic_character *tgt_in = opt->target_as_unrigged ? &w.tgt_u : tgt;

    /* The methods' animations. */
    for (int m = 0; m < MIMIC_EVAL_METHODS; m++) {
        if (!(want & 1u << m) || (m == MIMIC_EVAL_LBS && (!rigged || opt->source_as_sequence))) continue;
        /* "harmonic" would repeat "mimic" */
        if (m == MIMIC_EVAL_HARMONIC && opt->retarget.method == MIMIC_METHOD_HARMONIC) continue;
        if (m == MIMIC_EVAL_LBS) {
            w.out[m] = mimic_calloc((size_t)nf * fst + 1, sizeof(float));
            if (!w.out[m]) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
            if (!r) r = mimic_lbs_baseline_build(&w.lbs, src, tgt, &w.reg, opt->retarget.joint_map,
                                                 opt->retarget.joint_map_pairs, err);
            if (r) {
                r = at(err, 1, r);
                goto done;
            }
            for (int f = 0; f < nf; f++)
                mimic_lbs_baseline_frame(&w.lbs, clip, (opt->first_frame + f) / motion->fps,
                                         w.out[m] + f * fst, NULL);
            continue;
        }
        mimic_retarget_options ro = opt->retarget;
        ro.source_motion = motion;
        if (m != MIMIC_EVAL_MIMIC) ro.method = MIMIC_METHOD_HARMONIC;
        if (m == MIMIC_EVAL_NO_CONTEXT) ro.no_context = 1;
        mimic_retarget *rt = NULL;
        if ((r = mimic_retarget_create(&rt, src_in, tgt_in, &ro, err))) {
            out->create_failed = 1;
            goto done;
        }
        /* Frame by frame, as the measures were first taken. */
        relabel rl = {opt, method_label[m]};
        mimic_anim res;
        r = mimic_retarget_anim(rt, motion, 1, opt->progress ? progress_as : NULL, &rl, &res, err);
        mimic_retarget_destroy(rt);
        if (r) {
            r = at(err, 1, r);
            goto done;
        }
        w.out[m] = res.pos;   /* owned by w now */
    }
    if (has_ref && (r = reference(&w, src, tgt, clip, motion, opt, err))) {
        r = at(err, 1, r);
        goto done;
    }
    int nbones = 0, carried = 0;
    w.joints = mimic_calloc((size_t)nf * 3 * tgt->skel.njoints, sizeof(double));
    if (!w.joints) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r) r = bones_setup(&w, tgt, &nbones, &carried, err);
    if (r) {
        r = at(err, 1, r);
        goto done;
    }

    int step = nf > eval_frames ? (nf + eval_frames - 1) / eval_frames : 1;
    snprintf(out->clip, sizeof out->clip, "%s", motion->name);
    out->frames = nf;
    out->penetration_frame_step = step;
    double sj = mimic_eval_jerk(&w.ss.body, motion->pos, nf);
    int *pairs;
    if ((r = penetration(&w.ss, motion->pos, nf, step, threads, &out->source_penetration_mean,
                         &out->source_penetration_max, err)) ||
        (r = mimic_eval_contact_pairs(&w.ss.body, motion->pos, 0, &pairs, &out->source_contact_pairs, err))) {
        r = at(err, 0, r);
        goto done;
    }
    free(pairs);
    out->source_vertices = w.ss.body.nw;
    if ((r = mimic_eval_penetration(&w.ts.body, NULL, threads, &out->target_rest_penetration, err))) {
        r = at(err, 1, r);
        goto done;
    }
    out->target_vertices = w.ts.body.nw;
    out->reference = has_ref;
    if (has_ref && sj > 0) out->reference_jerk_ratio = mimic_eval_jerk(&w.ts.body, w.ref, nf) / sj;
    for (int m = 0; m < MIMIC_EVAL_METHODS; m++) {
        if (!w.out[m]) continue;
        if ((r = measure(&w, tgt, motion, w.out[m], step, threads, nbones, carried, sj, has_ref,
                         &out->methods[m], err))) {
            r = at(err, 1, r);
            goto done;
        }
        out->ran[m] = 1;
    }
done:
    work_free(&w);
    if (r) {
        int failed = out->create_failed;
        mimic_eval_retarget_report_free(out);
        out->create_failed = failed;
    }
    return r;
}
