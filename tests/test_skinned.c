/* The skinned method (rig/): transforms read back from skinned frames, the
 * pose transfer between skeletons, and the whole method between snoutx10k
 * and mrfixit (one rig, identical bind joints, other bodies: the target
 * skinned by the same clip is the exact answer). */
#include "check.h"
#include "context/segment.h"
#include "eval/metrics.h"
#include "eval/variants.h"
#include "inflated_taunt.h"
#include "rig/pose_transfer.h"
#include "rig/skin_fit.h"
#include "rig/skin_trust.h"
#include "rig/skinned.h"

static const char *snout(void) { return cube2_model("snoutx10k/snoutx10k.iqm"); }
static const char *taunt(void) { return cube2_model("snoutx10k/taunt.md5anim.iqm"); }

/* Skinning matrices of the rig at time t (njoints×16). */
static void rig_matrices(const mimic_character *c, const mimic_clip *clip, double t, double *S)
{
    int n = c->skel.njoints;
    double *g = malloc(sizeof(double) * 16 * n);
    mimic_pose_globals(&c->skel, clip, t, g);
    for (int j = 0; j < n; j++) mimic_mat4_mul(S + 16 * j, g + 16 * j, c->skel.joints[j].inv_bind);
    free(g);
}

/* snoutx10k with taunt as its clips (freed with the character); 0 if the
 * clip did not load. */
static int load_snout_taunt(mimic_character *c)
{
    CHECK_OK(mimic_load(snout(), NULL, c, &e_));
    CHECK_OK(mimic_load_iqm_clips(taunt(), &c->skel, &c->clips, &c->nclips, &e_));
    return c->nclips > 0;
}

/* A rigged frame gives back its rig's matrices (joints that move vertices)
 * and the frame itself when re-skinned. */
TEST(fit_reads_the_rig_back)
{
    mimic_character c;
    if (!load_snout_taunt(&c)) return;
    const mimic_clip *cl = c.clips;
    int n = c.skel.njoints;
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    double *S = malloc(sizeof(double) * 16 * n), *M = malloc(sizeof(double) * 16 * n);
    float *fr = malloc(sizeof(float) * 3 * c.mesh.nv), *re = malloc(sizeof(float) * 3 * c.mesh.nv);
    mimic_skin_fit f;
    CHECK_OK(mimic_skin_fit_prepare(&f, &c.mesh, NULL, &c.skin, &c.skel, &e_));
    rig_matrices(&c, &cl[0], 0.5 * cl[0].duration, S);
    double *g = malloc(sizeof(double) * 16 * n);
    mimic_pose_globals(&c.skel, &cl[0], 0.5 * cl[0].duration, g);
    mimic_skin_positions(&c, g, fr);
    mimic_skin_fit_frame(&f, fr, M);
    double worst_rot = 0, worst_pos = 0, refit = 0;
    for (int j = 0; j < n; j++) {
        if (!f.supported[j]) continue;
        for (int r = 0; r < 3; r++) {
            for (int q = 0; q < 3; q++) worst_rot = fmax(worst_rot, fabs(S[16 * j + 4 * r + q] - M[16 * j + 4 * r + q]));
            worst_pos = fmax(worst_pos, fabs(S[16 * j + 4 * r + 3] - M[16 * j + 4 * r + 3]) / h);
        }
    }
    mimic_lbs(c.mesh.v, c.mesh.nv, &c.skin, M, re);
    for (int i = 0; i < 3 * c.mesh.nv; i++) refit = fmax(refit, fabs(re[i] - fr[i]) / h);
    if (getenv("VERBOSE"))
        fprintf(stderr, "skin fit: rotation %.3g, position %.3g, refit %.3g\n", worst_rot, worst_pos, refit);
    /* measured: 2.5e-5, 2.2e-5, 3.6e-7 */
    CHECK(worst_rot < 4.5e-5);
    CHECK(worst_pos < 4e-5);
    CHECK(refit < 7e-7);
    mimic_skin_fit_free(&f);
    free(S), free(M), free(g), free(fr), free(re);
    mimic_character_free(&c);
}

/* One skeleton onto itself: the transfer is the identity on the rig's own
 * matrices (every joint, IK goals included). */
TEST(transfer_onto_the_same_skeleton)
{
    mimic_character c;
    if (!load_snout_taunt(&c)) return;
    const mimic_clip *cl = c.clips;
    int n = c.skel.njoints;
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    double *j0 = malloc(sizeof(double) * 3 * n), *S = malloc(sizeof(double) * 16 * n),
           *T = malloc(sizeof(double) * 16 * n);
    int *match = malloc(sizeof(int) * n);
    for (int j = 0; j < n; j++) {
        memcpy(j0 + 3 * j, c.skel.joints[j].pos, 3 * sizeof(double));
        match[j] = j;
    }
    static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    mimic_pose_transfer pt;
    CHECK_OK(mimic_pose_transfer_prepare(&pt, &c.skel, j0, &c.skel, j0, match, I, 1, &e_));
    CHECK(pt.max_disagreement_deg < 1e-4);
    double worst = 0;
    for (int k = 0; k < cl[0].frames; k += 7) {
        rig_matrices(&c, &cl[0], k / cl[0].fps, S);
        mimic_pose_transfer_apply(&pt, S, T);
        for (int j = 0; j < n; j++)
            for (int q = 0; q < 12; q++) worst = fmax(worst, fabs(S[16 * j + q] - T[16 * j + q]) / (q % 4 == 3 ? h : 1));
    }
    CHECK(worst < 1e-4);   /* measured 2.2e-5: IK goals leaving their link */
    mimic_pose_transfer_free(&pt);
    free(j0), free(S), free(T), free(match);
    mimic_character_free(&c);
}

/* Rigged onto rigged across bodies, the default method, against the exact
 * answer: the whole clip through mimic_retarget_frames. */
TEST(snout_onto_mrfixit_is_exact)
{
    mimic_character s, t;
    mimic_clip *cs = NULL, *ct = NULL;
    int ns = 0, nt = 0;
    mimic_anim a = {0}, ref = {0};
    CHECK_OK(mimic_load(snout(), NULL, &s, &e_));
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &t, &e_));
    CHECK_OK(mimic_load_iqm_clips(taunt(), &s.skel, &cs, &ns, &e_));
    CHECK_OK(mimic_load_iqm_clips(taunt(), &t.skel, &ct, &nt, &e_));
    if (ns < 1 || nt < 1) return;
    CHECK_OK(mimic_bake_clip(&s, &cs[0], 0, &a, &e_));
    CHECK_OK(mimic_bake_clip(&t, &ct[0], 0, &ref, &e_));
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &s, &t, NULL, &e_));
    if (!rt) return;
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    CHECK(info.method == MIMIC_METHOD_SKINNED && !info.source_auto_skin && !info.target_auto_skin);
    CHECK(info.pose_aligned_deg < 1e-3 && info.matched == 75);
    float *out = malloc(sizeof(float) * (size_t)a.frames * 3 * t.mesh.nv);
    CHECK_OK(mimic_retarget_frames(rt, a.frames, a.pos, out, &e_));
    double h = mimic_height(t.mesh.v, t.mesh.nv, t.up), sum = 0, mx = 0;
    for (size_t i = 0; i < (size_t)a.frames * t.mesh.nv; i++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++) d2 += pow(out[3 * i + k] - ref.pos[3 * i + k], 2);
        sum += sqrt(d2);
        mx = fmax(mx, sqrt(d2));
    }
    double mean = sum / ((double)a.frames * t.mesh.nv) / h;
    if (getenv("VERBOSE")) fprintf(stderr, "snout->mrfixit taunt: mean %.3g max %.3g\n", mean, mx / h);
    /* measured 1.4e-4 mean; max 2.3e-2 at the vertices mrfixit skins to a
     * joint no snoutx10k vertex moves (Finger.R.003) */
    CHECK(mean < 2.5e-4);
    CHECK(mx / h < 3.5e-2);
    /* The whole baked clip (mimic_retarget_anim) carries the rig's own
     * transforms: exact to float rounding, Finger.R.003 included (7.6e-7 mean,
     * 1.4e-5 max), and the same whatever the frame range. */
    mimic_anim res = {0};
    CHECK(a.globals != NULL && a.njoints == s.skel.njoints);
    CHECK_OK(mimic_retarget_anim(rt, &a, 0, NULL, NULL, &res, &e_));
    sum = mx = 0;
    for (size_t i = 0; i < (size_t)a.frames * t.mesh.nv; i++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++) d2 += pow(res.pos[3 * i + k] - ref.pos[3 * i + k], 2);
        sum += sqrt(d2);
        mx = fmax(mx, sqrt(d2));
    }
    mean = sum / ((double)a.frames * t.mesh.nv) / h;
    if (getenv("VERBOSE")) fprintf(stderr, "the rig's transforms: mean %.3g max %.3g\n", mean, mx / h);
    CHECK(mean < 2e-6 && mx / h < 5e-5);
    int f0 = 3, f1 = a.frames - 2;
    size_t nt3 = 3 * (size_t)t.mesh.nv;
    mimic_anim_slice(&a, f0, f1);
    mimic_anim part = {0};
    CHECK(a.frames == f1 - f0);
    CHECK_OK(mimic_retarget_anim(rt, &a, 0, NULL, NULL, &part, &e_));
    CHECK(part.frames == f1 - f0 && !memcmp(part.pos, res.pos + f0 * nt3, (size_t)part.frames * nt3 * sizeof(float)));
    mimic_anim_free(&part);
    mimic_anim_free(&res);
    free(out);
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a);
    mimic_anim_free(&ref);
    for (int i = 0; i < ns; i++) mimic_clip_free(&cs[i]);
    for (int i = 0; i < nt; i++) mimic_clip_free(&ct[i]);
    free(cs), free(ct);
    mimic_character_free(&s);
    mimic_character_free(&t);
}

/* The four combinations on one clip: what a user without the rigs gives
 * (bind meshes, joint positions with helpers marked, the clip as a vertex
 * cache), against the exact answer. */
static double combo_error_clip(const char *clip, int src_seq, int tgt_unrigged, int refine, double *max)
{
    mimic_character s, t, su = {0}, tu = {0};
    mimic_clip *cs = NULL, *ct = NULL;
    int ns = 0, nt = 0;
    mimic_anim a = {0}, ref = {0};
    double mean = INFINITY;
    CHECK_OK(mimic_load(snout(), NULL, &s, &e_));
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &t, &e_));
    CHECK_OK(mimic_load_iqm_clips(clip, &s.skel, &cs, &ns, &e_));
    CHECK_OK(mimic_load_iqm_clips(clip, &t.skel, &ct, &nt, &e_));
    if (ns < 1 || nt < 1) return mean;
    CHECK_OK(mimic_bake_clip(&s, &cs[0], 0, &a, &e_));
    CHECK_OK(mimic_bake_clip(&t, &ct[0], 0, &ref, &e_));
    CHECK_OK(mimic_character_unrigged_copy(&s, &su, &e_));
    CHECK_OK(mimic_character_unrigged_copy(&t, &tu, &e_));
    mimic_retarget_options o = {.source_motion = &a, .refine_iterations = refine};
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, src_seq ? &su : &s, tgt_unrigged ? &tu : &t, &o, &e_));
    if (!rt) return mean;
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    CHECK(info.source_auto_skin == src_seq && info.target_auto_skin == tgt_unrigged);
    CHECK(info.source_refined == (src_seq && refine >= 0));
    float *out = malloc(sizeof(float) * (size_t)a.frames * 3 * t.mesh.nv);
    CHECK_OK(mimic_retarget_frames(rt, a.frames, a.pos, out, &e_));
    double h = mimic_height(t.mesh.v, t.mesh.nv, t.up), sum = 0, mx = 0;
    for (size_t i = 0; i < (size_t)a.frames * t.mesh.nv; i++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++) d2 += pow(out[3 * i + k] - ref.pos[3 * i + k], 2);
        sum += sqrt(d2);
        mx = fmax(mx, sqrt(d2));
    }
    mean = sum / ((double)a.frames * t.mesh.nv) / h;
    *max = mx / h;
    free(out);
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a);
    mimic_anim_free(&ref);
    for (int i = 0; i < ns; i++) mimic_clip_free(&cs[i]);
    for (int i = 0; i < nt; i++) mimic_clip_free(&ct[i]);
    free(cs), free(ct);
    mimic_character_free(&s), mimic_character_free(&t);
    mimic_character_free(&su), mimic_character_free(&tu);
    return mean;
}

static double combo_error(int src_seq, int tgt_unrigged, int refine, double *max)
{
    return combo_error_clip(taunt(), src_seq, tgt_unrigged, refine, max);
}

TEST(four_combinations)
{
    double mx[4], e[4];
    e[0] = combo_error(0, 1, 0, &mx[0]);    /* rigged -> unrigged */
    e[1] = combo_error(1, 0, 0, &mx[1]);    /* sequence -> rigged */
    e[2] = combo_error(1, 1, 0, &mx[2]);    /* sequence -> unrigged */
    e[3] = combo_error(1, 0, -1, &mx[3]);   /* sequence -> rigged, weights not refitted */
    if (getenv("VERBOSE"))
        for (int k = 0; k < 4; k++) fprintf(stderr, "combination %d: mean %.4g max %.4g\n", k, e[k], mx[k]);
    /* measured (raw vertices, every frame): 0.195% / 6.2%, 0.095% / 2.5%,
     * 0.245% / 6.2%, and without the refit 0.094% / 2.6% (counting blended
     * vertices in the fit, two refits: 0.120%, 0.266%, 0.121%; before trusted
     * vertices and bone rigidity, with the automatic weights before their
     * helper pivots kept a link: 0.200%, 0.326%, 0.198%; the refit pays on
     * other clips: snoutx10k's punch and forward as caches onto mrfixit
     * 0.278% -> 0.241%, 0.514% -> 0.427%; mrfixit's forward onto snoutx10k
     * 0.320% -> 0.349%) */
    CHECK(e[0] < 0.0027 && mx[0] < 0.085);
    CHECK(e[1] < 0.0012 && mx[1] < 0.032);
    CHECK(e[2] < 0.0029 && mx[2] < 0.08);
    CHECK(e[3] < 0.0012 && fabs(e[3] - e[1]) > 1e-6);   /* the refit changes the weights */
}

/* snoutx10k's swim as a mesh sequence: its refitted weights once gave the
 * Neck (empty in its automatic weights) a thin share of the head, whose
 * transform read from the frames turned half a turn (161% of the height
 * from the exact answer); a joint is fitted only when its weights add up
 * to 3 vertices (skin_fit.c, MIN_SUPPORT). */
TEST(sequence_with_a_thin_joint)
{
    double mx[2], e[2];
    e[0] = combo_error_clip(cube2_model("snoutx10k/swim.md5anim.iqm"), 1, 0, 0, &mx[0]);
    e[1] = combo_error_clip(cube2_model("snoutx10k/swim.md5anim.iqm"), 1, 1, 0, &mx[1]);
    if (getenv("VERBOSE")) fprintf(stderr, "swim: %.4g / %.4g, %.4g / %.4g\n", e[0], mx[0], e[1], mx[1]);
    /* measured: 0.126% / 2.9%, 0.397% / 6.9% (0.154%, 0.402% counting
     * blended vertices in the fit, two refits; before trusted vertices and
     * bone rigidity, with the earlier automatic weights: 0.393% / 3.1%,
     * 0.598% / 6.0%) */
    CHECK(e[0] < 0.0016 && mx[0] < 0.037);
    CHECK(e[1] < 0.0049 && mx[1] < 0.085);
}

/* Mean angle (degrees) between the rotations of M and the rig's S over the
 * joints named in `names` (NULL-terminated). */
static double rotation_error(const mimic_skeleton *sk, const double *M, const double *S, const char *const *names)
{
    double sum = 0;
    int n = 0;
    for (int k = 0; names[k]; k++) {
        int j = mimic_skeleton_find(sk, names[k]);
        if (j < 0) continue;
        double tr = 0;
        for (int r = 0; r < 3; r++)
            for (int q = 0; q < 3; q++) tr += S[16 * j + 4 * r + q] * M[16 * j + 4 * r + q];
        sum += acos(fmax(-1, fmin(1, (tr - 1) / 2))) * 180 / M_PI;
        n++;
    }
    return n ? sum / n : INFINITY;
}

/* snoutx10k's taunt as a mesh sequence, automatic weights: they hand some
 * vertices to a bone they do not follow (the neck's to the head, the
 * knees' and ankles' across the joint), which bends the transforms read
 * through all vertices; read through the vertices their dominant joint
 * follows (skin_trust.h) and with the bones kept whole
 * (MIMIC_SKIN_FIT_BONE), they come closer to the rig's. Some vertices, not
 * most, lose their trust. */
/* A character's clip as a mesh sequence with automatic weights: the mean
 * rotation error of the joints `names` read through all vertices (*plain)
 * and through the trusted ones with bone rigidity (*trusted); returns the
 * trusted share of the vertices (0 if nothing loaded). */
static double trusted_fit(const char *model, const char *clip, const char *const *names, double *plain_err,
                          double *trusted_err)
{
    mimic_character c, u = {0};
    mimic_clip *cl = NULL;
    int ncl = 0;
    *plain_err = *trusted_err = INFINITY;
    CHECK_OK(mimic_load(model, NULL, &c, &e_));
    CHECK_OK(mimic_load_iqm_clips(clip, &c.skel, &cl, &ncl, &e_));
    if (ncl < 1) return 0;
    mimic_mark_helper_joints(&c);
    CHECK_OK(mimic_character_unrigged_copy(&c, &u, &e_));
    mimic_anim a = {0};
    mimic_skin w = {0};
    CHECK_OK(mimic_bake_clip(&c, &cl[0], 0, &a, &e_));
    CHECK_OK(mimic_retarget_auto_weights(&u, 2, &w, &e_));
    int n = c.skel.njoints, nv = c.mesh.nv;
    double *trust = malloc(sizeof(double) * nv), *S = malloc(sizeof(double) * 16 * n), *M = malloc(sizeof(double) * 16 * n);
    CHECK_OK(mimic_skin_trust(&u.mesh, &w, &u.skel, a.pos, a.frames, trust, &e_));
    int kept = 0, binary = 1;
    for (int i = 0; i < nv; i++) kept += trust[i] == 1, binary = binary && (trust[i] == 0 || trust[i] == 1);
    CHECK(binary);
    mimic_skin_fit plain, trusted;
    CHECK_OK(mimic_skin_fit_prepare(&plain, &u.mesh, NULL, &w, &u.skel, &e_));
    CHECK_OK(mimic_skin_fit_prepare_trusted(&trusted, &u.mesh, NULL, &w, &u.skel, trust, &e_));
    plain.steady = trusted.steady = MIMIC_SKIN_FIT_STEADY;
    trusted.bone = MIMIC_SKIN_FIT_BONE;
    *plain_err = *trusted_err = 0;
    for (int f = 0; f < a.frames; f++) {
        mimic_skin_fit_frame(&plain, a.pos + (size_t)f * 3 * nv, M);
        rig_matrices(&c, &cl[0], f / cl[0].fps, S);
        *plain_err += rotation_error(&c.skel, M, S, names) / a.frames;
        mimic_skin_fit_frame(&trusted, a.pos + (size_t)f * 3 * nv, M);
        *trusted_err += rotation_error(&c.skel, M, S, names) / a.frames;
    }
    mimic_skin_fit_free(&plain);
    mimic_skin_fit_free(&trusted);
    mimic_skin_free(&w);
    mimic_anim_free(&a);
    free(trust), free(S), free(M);
    for (int i = 0; i < ncl; i++) mimic_clip_free(&cl[i]);
    free(cl);
    mimic_character_free(&u);
    mimic_character_free(&c);
    return (double)kept / nv;
}

/* snoutx10k's taunt: its automatic weights hand some vertices to a bone
 * they do not follow (the neck's to the head, the knees' and ankles' across
 * the joint), which bends the transforms read through all vertices; read
 * through the vertices their dominant joint follows (skin_trust.h) and with
 * the bones kept whole (MIMIC_SKIN_FIT_BONE), they come closer to the
 * rig's. Some vertices, not most, lose their trust. */
TEST(trusted_vertices_straighten_the_limbs)
{
    static const char *const limbs[] = {"Hips", "Head", "Shin.L", "Shin.R", "UpperFoot.L", "UpperFoot.R", NULL};
    double plain, trusted;
    double kept = trusted_fit(snout(), taunt(), limbs, &plain, &trusted);
    if (getenv("VERBOSE"))
        fprintf(stderr, "snoutx10k taunt limbs: %.2f deg through all vertices, %.2f through %.1f%% trusted\n", plain,
                trusted, 100 * kept);
    /* measured: 0.81°, 0.07°, 79.6% (0.10°, 89.2% counting blends too,
     * skin_trust.c's MIMIC_SKIN_TRUST_RIGID) */
    CHECK(plain > 0.7);
    CHECK(trusted < 0.09);
    CHECK(kept > 0.5 && kept < 0.95);
}

/* The skinned method's contact response (--contact): mrfixit's taunt onto
 * an inflated mrfixit, every frame in order (the response carries its field
 * from frame to frame), penetration beyond the target's rest with and
 * without it. */
TEST(contact_response_keeps_limbs_out)
{
    inflated_taunt x;
    if (!inflated_taunt_load(&x)) return;
    float *out = malloc(sizeof(float) * 3 * x.t.mesh.nv);
    double pen[2] = {0, 0};
    for (int on = 0; on < 2; on++) {
        mimic_retarget_options o = {.contact = on};
        mimic_retarget *rt = NULL;
        CHECK_OK(mimic_retarget_create(&rt, &x.s, &x.t, &o, &e_));
        if (!rt) break;
        int n = 0;
        for (int k = 0; k < x.a.frames; k++) {
            CHECK_OK(mimic_retarget_frame(rt, x.a.pos + (size_t)k * 3 * x.a.nv, out, NULL, &e_));
            if (k % 4) continue;
            pen[on] += inflated_taunt_penetration(&x, out);
            n++;
        }
        pen[on] /= n;
        mimic_retarget_info info;
        mimic_retarget_get_info(rt, &info);
        CHECK(on ? info.contact_rows > 0 : info.contact_rows == 0);
        mimic_retarget_destroy(rt);
    }
    if (getenv("VERBOSE"))
        fprintf(stderr, "inflated taunt, skinned: penetration beyond rest %.3f%% without, %.3f%% with\n",
                100 * pen[0], 100 * pen[1]);
    CHECK(pen[0] > 0.015);          /* measured 2.5%: the frames do penetrate */
    CHECK(pen[1] < 0.35 * pen[0]);  /* measured 0.69%, 0.28 of it (0.20% before each row's
                                       ask was held to the search radius, which
                                       threw a knee of snoutx10k's walk 25%) */
    free(out);
    inflated_taunt_free(&x);
}

/* The same over the whole clip (mimic_retarget_anim): each frame's field on
 * its own, smoothed in time keeping its push (the default for whole clips).
 * Penetration beyond rest over every frame and jerk, against no response
 * and the frame-by-frame one: measured 2.83 / 0.34 / 0.96 points and jerk
 * 1.02 / 1.24 of no response's. */
TEST(contact_response_whole_clip)
{
    inflated_taunt x;
    if (!inflated_taunt_load(&x)) return;
    /* no response; smoothed over the clip (the default); frame by frame */
    const mimic_retarget_options opts[3] = {{0}, {.contact = 1}, {.contact = 1, .context_smooth = -1}};
    double pen[3] = {0, 0, 0}, jerk[3] = {0, 0, 0};
    for (int m = 0; m < 3; m++) {
        mimic_retarget_info info;
        if (!inflated_taunt_clip(&x, &opts[m], x.a.frames, &pen[m], &jerk[m], &info)) break;
        CHECK(m ? info.contact_rows > 0 : info.contact_rows == 0);
        CHECK(m == 1 ? info.context_smooth_s == MIMIC_DEFAULT_CONTEXT_SMOOTH : info.context_smooth_s == 0);
    }
    fprintf(stderr, "inflated taunt, skinned, whole clip: penetration beyond rest %.2f / %.2f / %.2f points, "
            "jerk over none's %.3f / %.3f (none / smoothed / frame by frame)\n",
            100 * pen[0], 100 * pen[1], 100 * pen[2], jerk[1] / jerk[0], jerk[2] / jerk[0]);
    CHECK(pen[0] > 0.02);
    CHECK(pen[1] < 0.005);
    CHECK(pen[1] < 0.5 * pen[2]);
    CHECK(jerk[1] < 1.06 * jerk[0]);
    CHECK(jerk[2] > 1.15 * jerk[0]);
    inflated_taunt_free(&x);
}

int main(void)
{
    RUN(fit_reads_the_rig_back);
    RUN(transfer_onto_the_same_skeleton);
    RUN(snout_onto_mrfixit_is_exact);
    RUN(four_combinations);
    RUN(sequence_with_a_thin_joint);
    RUN(trusted_vertices_straighten_the_limbs);
    RUN(contact_response_keeps_limbs_out);
    RUN(contact_response_whole_clip);
    DONE("test_skinned");
}
