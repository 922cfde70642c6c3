/* A fixture for contact tests: snoutx10k's taunt (the fist comes to the
 * face) played by mrfixit onto mrfixit inflated by 3% of its height, with
 * the target's body parts for measuring penetration. Include after check.h. */
#ifndef MIMIC_TEST_INFLATED_TAUNT_H
#define MIMIC_TEST_INFLATED_TAUNT_H
#include "context/segment.h"
#include "eval/metrics.h"
#include "eval/variants.h"

typedef struct inflated_taunt {
    mimic_character s, t;   /* mrfixit with taunt as its clip; mrfixit inflated */
    mimic_anim a;           /* the clip baked on s */
    mimic_parts parts;
    mimic_eval_body body;   /* t's parts, for mimic_eval_penetration */
    double rest;            /* t's own penetration at rest */
} inflated_taunt;

static void inflated_taunt_free(inflated_taunt *x);

/* 1 when loaded (every step CHECKed; the clip has at least 20 frames); 0
 * with everything freed. */
static int inflated_taunt_fill(inflated_taunt *x)
{
    memset(x, 0, sizeof *x);
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &x->s, &e_));
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &x->t, &e_));
    CHECK_OK(mimic_load_iqm_clips(cube2_model("snoutx10k/taunt.md5anim.iqm"), &x->s.skel, &x->s.clips,
                                  &x->s.nclips, &e_));
    CHECK_OK(mimic_variant_inflate(&x->t, 0.03, &e_));
    CHECK_OK(mimic_bake_clip(&x->s, &x->s.clips[x->s.nclips - 1], 0, &x->a, &e_));
    CHECK(x->a.frames >= 20);
    if (x->a.frames < 20) return 0;
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    unsigned char *def = calloc((size_t)x->t.skel.njoints, 1);
    if (!def) return 0;
    mimic_deforming_joints(&x->t, def);
    CHECK_OK(mimic_segment(&x->t.mesh, &x->t.skel, def, x->t.up, &x->parts, &e_));
    free(def);
    CHECK_OK(mimic_parts_adjacency(&x->parts, &x->t.mesh, &x->t.skel, 0, adj, &e_));
    CHECK_OK(mimic_eval_body_init(&x->body, &x->t.mesh, &x->parts, adj,
                                  mimic_height(x->t.mesh.v, x->t.mesh.nv, x->t.up), &e_));
    CHECK_OK(mimic_eval_penetration(&x->body, NULL, 2, &x->rest, &e_));
    return 1;
}

static int inflated_taunt_load(inflated_taunt *x)
{
    if (inflated_taunt_fill(x)) return 1;
    inflated_taunt_free(x);
    return 0;
}

/* Penetration beyond the rest pose of one target frame (nv×3). */
static double inflated_taunt_penetration(inflated_taunt *x, const float *frame)
{
    double sh = 0;
    CHECK_OK(mimic_eval_penetration(&x->body, frame, 2, &sh, &e_));
    return sh - x->rest;
}

/* The whole clip (its first `frames`) retargeted with o by
 * mimic_retarget_anim: mean penetration beyond rest over its frames and its
 * jerk (mimic_eval_jerk), and the handle's info. 0 when it failed. */
static int inflated_taunt_clip(inflated_taunt *x, const mimic_retarget_options *o, int frames,
                               double *pen, double *jerk, mimic_retarget_info *info)
{
    mimic_retarget *rt = NULL;
    mimic_anim a = x->a, out = {0};
    a.frames = frames;
    CHECK_OK(mimic_retarget_create(&rt, &x->s, &x->t, o, &e_));
    if (!rt) return 0;
    CHECK_OK(mimic_retarget_anim(rt, &a, 0, NULL, NULL, &out, &e_));
    mimic_retarget_get_info(rt, info);
    mimic_retarget_destroy(rt);
    if (!out.pos) return 0;
    *jerk = mimic_eval_jerk(&x->body, out.pos, out.frames);
    *pen = 0;
    for (int k = 0; k < out.frames; k++)
        *pen += inflated_taunt_penetration(x, out.pos + (size_t)k * 3 * out.nv) / out.frames;
    mimic_anim_free(&out);
    return 1;
}

static void inflated_taunt_free(inflated_taunt *x)
{
    mimic_eval_body_free(&x->body);
    mimic_parts_free(&x->parts);
    mimic_anim_free(&x->a);
    mimic_character_free(&x->s);
    mimic_character_free(&x->t);
}
#endif
