/* The whole pipeline on real characters: self-retargeting reproduces the
 * clip (the paper's Table 1 set-up), rigid motions are exact, bad pairs are
 * refused. */
#include "check.h"
#include "context/segment.h"
#include "eval/metrics.h"
#include "eval/variants.h"
#include "inflated_taunt.h"

/* These tests measure the paper's harmonic method. */
static const mimic_retarget_options HARMONIC = {.method = MIMIC_METHOD_HARMONIC};


static double mean_error(const mimic_character *c, const float *a, const float *b, double h)
{
    double s = 0;
    for (int i = 0; i < c->mesh.nv; i++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++) d2 += (a[3 * i + k] - b[3 * i + k]) * (a[3 * i + k] - b[3 * i + k]);
        s += sqrt(d2);
    }
    return s / c->mesh.nv / h;
}

/* BCN_Epileptic onto itself: measured 0.146% (analysis) and 0.162% (full
 * retarget) of the height over these frames; bars 0.22% and 0.24%. Every 10th
 * frame keeps the test short (and under ASan). */
TEST(self_retarget_bcn)
{
    mimic_character c;
    mimic_anim a;
    CHECK_OK(mimic_load(assimp_model("X/BCN_Epileptic.X"), NULL, &c, &e_));
    CHECK_OK(mimic_bake_clip(&c, &c.clips[0], 0, &a, &e_));
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &c, &c, &HARMONIC, &e_));
    if (!rt) return;
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    CHECK(info.matched >= 40);
    CHECK(info.source_limbs_reposed == 4);
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    float *out = malloc(sizeof(float) * 3 * c.mesh.nv), *fit = malloc(sizeof(float) * 3 * c.mesh.nv);
    double ea = 0, eb = 0;
    int n = 0;
    for (int k = 0; k < a.frames; k += 10, n++) {
        const float *f = a.pos + (size_t)k * 3 * a.nv;
        CHECK_OK(mimic_retarget_frame(rt, f, out, fit, &e_));
        ea += mean_error(&c, fit, f, h);
        eb += mean_error(&c, out, f, h);
    }
    ea /= n;
    eb /= n;
    fprintf(stderr, "BCN self: analysis %.4f%%, retarget %.4f%% of height\n", 100 * ea, 100 * eb);
    CHECK(ea < 0.0022);
    CHECK(eb < 0.0024);
    /* Doing nothing would score the clip's own motion: far above the bar. */
    CHECK(mean_error(&c, a.pos, a.pos + (size_t)(a.frames / 2) * 3 * a.nv, h) > 0.02);
    free(out);
    free(fit);
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

/* A rigid motion of the whole source (a turn about the up axis and a
 * translation) is represented exactly by the analysis (linear terms in the
 * basis), and the target follows it. */
TEST(rigid_motion_is_exact)
{
    mimic_character c;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &c, &e_));
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &c, &c, &HARMONIC, &e_));
    if (!rt) return;
    const double *cal = mimic_retarget_calibration(rt, 0);
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    float *f = malloc(sizeof(float) * 3 * c.mesh.nv), *fit = malloc(sizeof(float) * 3 * c.mesh.nv);
    float *out = malloc(sizeof(float) * 3 * c.mesh.nv);
    double th = 0.7, cs = cos(th), sn = sin(th);
    for (int i = 0; i < c.mesh.nv; i++) { /* z-up: rotate about z */
        const double *p = cal + 3 * i;
        f[3 * i] = (float)(cs * p[0] - sn * p[1] + 0.3 * h);
        f[3 * i + 1] = (float)(sn * p[0] + cs * p[1]);
        f[3 * i + 2] = (float)(p[2] + 0.1 * h);
    }
    CHECK_OK(mimic_retarget_frame(rt, f, out, fit, &e_));
    double emax = 0;
    for (int i = 0; i < 3 * c.mesh.nv; i++) emax = fmax(emax, fabs(fit[i] - f[i]));
    /* float output: measured 6.0e-8 of the height, one ulp of the
     * coordinates; bar 4 ulps */
    CHECK(emax < 2.5e-7 * h);
    fprintf(stderr, "rigid: analysis max %.3g of height, retarget mean %.3g\n", emax / h,
            mean_error(&c, out, f, h));
    CHECK(mean_error(&c, out, f, h) < 1e-7);   /* measured 1.3e-9 */
    free(f);
    free(fit);
    free(out);
    mimic_retarget_destroy(rt);
    mimic_character_free(&c);
}

/* A batch gives the frames one call at a time gives (the kernel products are
 * summed in another order: float rounding, a few ulps of the coordinates). */
TEST(batch_equals_stream)
{
    mimic_character c;
    mimic_anim a;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &c, &e_));
    CHECK_OK(mimic_bake_clip(&c, &c.clips[0], 0, &a, &e_));
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &c, &c, &HARMONIC, &e_));
    if (!rt) return;
    int n = 8;
    size_t fs = 3 * (size_t)c.mesh.nv;
    float *one = malloc(sizeof(float) * fs * n), *all = malloc(sizeof(float) * fs * n);
    for (int k = 0; k < n; k++) CHECK_OK(mimic_retarget_frame(rt, a.pos + k * 10 * fs, one + k * fs, NULL, &e_));
    float *src = malloc(sizeof(float) * fs * n);
    for (int k = 0; k < n; k++) memcpy(src + k * fs, a.pos + k * 10 * fs, fs * sizeof(float));
    CHECK_OK(mimic_retarget_frames(rt, n, src, all, &e_));
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up), dmax = 0;
    for (size_t i = 0; i < fs * n; i++) dmax = fmax(dmax, fabs(one[i] - all[i]));
    CHECK(dmax < 1e-6 * h);   /* measured 2.4e-7 h (plain and ASan); OpenBLAS sums in another order on other CPUs */
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    CHECK(info.frames == 2 * n);
    free(one);
    free(all);
    free(src);
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

/* Target = source with only the Jacobian rows (and the root anchor): the
 * source's weights are an exact solution, so the synthesis must return them
 * and the output equal the analysis fit. This holds only when the surface
 * Jacobian points of identical bodies are identical (an asymmetric ray
 * length once made them differ, costing 0.1% of the height on snoutx10k). */
TEST(jacobians_alone_reproduce_the_analysis)
{
    mimic_character c;
    mimic_anim a;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &c, &e_));
    CHECK_OK(mimic_bake_clip(&c, &c.clips[0], 0, &a, &e_));
    mimic_retarget_options o = {.method = MIMIC_METHOD_HARMONIC, .no_context = 1, .w_smooth = -1, .w_bone = -1};
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &c, &c, &o, &e_));
    if (!rt) return;
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up), dmax = 0, moved = 0;
    size_t fs = 3 * (size_t)c.mesh.nv;
    float *out = malloc(sizeof(float) * fs), *fit = malloc(sizeof(float) * fs);
    for (int k = 0; k < a.frames; k += 25) {
        const float *f = a.pos + (size_t)k * fs;
        CHECK_OK(mimic_retarget_frame(rt, f, out, fit, &e_));
        for (size_t i = 0; i < fs; i++) dmax = fmax(dmax, fabs(out[i] - fit[i]));
        moved = fmax(moved, mean_error(&c, f, a.pos, h));
    }
    fprintf(stderr, "Jacobians alone: max |retarget − analysis| %.3g of height\n", dmax / h);
    /* the solve is in double; float output and the 1e-12 ridge: ~1e-6 */
    CHECK(dmax < 3e-7 * h);   /* measured 6.0e-8 h (rounding through two solves) */
    CHECK(moved > 0.005);   /* the frames compared do move */
    free(out);
    free(fit);
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

/* Each Context Graph term alone is a valid configuration (the volume term
 * without the spatial one once wrote through a missing right-hand side). */
TEST(context_terms_alone)
{
    mimic_character c;
    mimic_anim a;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &c, &e_));
    CHECK_OK(mimic_bake_clip(&c, &c.clips[0], 0, &a, &e_));
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    size_t fs = 3 * (size_t)c.mesh.nv;
    float *out = malloc(sizeof(float) * fs);
    for (int t = 0; t < 2; t++) {
        mimic_retarget_options o = {.method = MIMIC_METHOD_HARMONIC, .w_spatial = t ? 0 : -1, .w_volume = t ? -1 : 0};
        mimic_retarget *rt = NULL;
        CHECK_OK(mimic_retarget_create(&rt, &c, &c, &o, &e_));
        if (!rt) continue;
        const float *f = a.pos + (size_t)(a.frames / 2) * fs;
        CHECK_OK(mimic_retarget_frame(rt, f, out, NULL, &e_));
        double e = mean_error(&c, out, f, h);
        fprintf(stderr, "%s term alone: self-retarget %.3f%% of height\n", t ? "spatial" : "volume", 100 * e);
        CHECK(e < 0.003);   /* measured 0.200% (volume), 0.203% (spatial) */
        mimic_retarget_destroy(rt);
    }
    free(out);
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

/* The contact response and near edges on a bulkier body: mrfixit's taunt
 * (the fist comes to the face) onto mrfixit inflated by 3% of its height.
 * Measured over the whole clip (mimic eval retarget): 0.89 points of
 * penetration beyond the rest pose with them, 4.87 without the Context
 * Graph, 3.36 for skinning. Here frames 0-16 in order, penetration at three
 * frames around the contact (measured 12.4% of the vertices without, 3.0%
 * with) must fall below 3.5%, and the jerk the per-frame rows add over those
 * frames (measured 4.04 times that without; 4.68 when rows switched on and
 * off) below 4.5. */
TEST(contact_keeps_the_fist_out)
{
    inflated_taunt x;
    if (!inflated_taunt_load(&x)) return;
    size_t nt = 3 * (size_t)x.t.mesh.nv;
    float *all = malloc(sizeof(float) * nt * 17);
    double pen[2] = {0, 0}, jerk[2] = {0, 0};
    for (int on = 0; on < 2; on++) {
        mimic_retarget_options o = {.method = MIMIC_METHOD_HARMONIC, .w_contact = on ? 0 : -1, .w_near = on ? 0 : -1};
        mimic_retarget *rt = NULL;
        CHECK_OK(mimic_retarget_create(&rt, &x.s, &x.t, &o, &e_));
        if (!rt) break;
        for (int k = 0; k <= 16; k++) {   /* in order: the response carries over */
            float *out = all + (size_t)k * nt;
            CHECK_OK(mimic_retarget_frame(rt, x.a.pos + (size_t)k * 3 * x.a.nv, out, NULL, &e_));
            if (k >= 3)   /* the mean third difference of the vertices */
                for (size_t i = 0; i < nt; i += 3) {
                    double d2 = 0;
                    for (int c = 0; c < 3; c++) {
                        size_t q = (size_t)k * nt + i + c;
                        double d = all[q] - 3.0 * all[q - nt] + 3.0 * all[q - 2 * nt] - all[q - 3 * nt];
                        d2 += d * d;
                    }
                    jerk[on] += sqrt(d2);
                }
            if (k >= 12 && k % 2 == 0) pen[on] += inflated_taunt_penetration(&x, out) / 3;
        }
        mimic_retarget_info info;
        mimic_retarget_get_info(rt, &info);
        CHECK(on ? info.contact_rows > 0 && info.near_rows > 0 : info.contact_rows == 0);
        mimic_retarget_destroy(rt);
    }
    fprintf(stderr, "inflated taunt: penetration beyond rest %.2f%% without, %.2f%% with contacts and near edges\n",
            100 * pen[0], 100 * pen[1]);
    CHECK(pen[0] > 0.02);   /* the frames do penetrate without them */
    CHECK(pen[1] < 0.035);
    /* and the response does not pop: jerk over frames 0-16 with the
       Context Graph's per-frame rows over without */
    fprintf(stderr, "inflated taunt: jerk with them / without %.3f (%.4g, %.4g)\n", jerk[1] / jerk[0], jerk[1], jerk[0]);
    CHECK(jerk[1] < 4.5 * jerk[0]);
    free(all);
    inflated_taunt_free(&x);
}

/* A whole clip (mimic_retarget_anim) smooths the per-frame rows'
 * correction in time, keeping each frame's push: mrfixit's taunt, frames
 * 0-24, onto mrfixit inflated by 3%. Measured: penetration beyond the rest
 * pose (mean over the frames) 6.85 points without the per-frame rows, 1.37
 * frame by frame, 0.34 smoothed; jerk over that without them 4.79 frame by
 * frame, 1.04 smoothed. */
TEST(whole_clip_contact_smoothed)
{
    inflated_taunt x;
    if (!inflated_taunt_load(&x)) return;
    /* 0: no per-frame rows; 1: frame by frame; 2: smoothed (the default) */
    const mimic_retarget_options opts[3] = {
        {.method = MIMIC_METHOD_HARMONIC, .w_contact = -1, .w_near = -1},
        {.method = MIMIC_METHOD_HARMONIC, .context_smooth = -1},
        {.method = MIMIC_METHOD_HARMONIC}};
    double pen[3] = {0, 0, 0}, jerk[3] = {0, 0, 0};
    for (int m = 0; m < 3; m++) {
        mimic_retarget_info info;
        if (!inflated_taunt_clip(&x, &opts[m], 25, &pen[m], &jerk[m], &info)) break;
        CHECK(m == 2 ? info.context_smooth_s == MIMIC_DEFAULT_CONTEXT_SMOOTH : info.context_smooth_s == 0);
    }
    fprintf(stderr, "inflated taunt, whole clip: penetration beyond rest %.2f / %.2f / %.2f points, "
            "jerk over the first %.2f / %.2f (no rows / frame by frame / smoothed)\n",
            100 * pen[0], 100 * pen[1], 100 * pen[2], jerk[1] / jerk[0], jerk[2] / jerk[0]);
    CHECK(pen[0] > 0.05);                 /* the frames do penetrate without the rows */
    CHECK(pen[2] < 0.005);
    CHECK(pen[2] < pen[1]);               /* smoothing lets nothing further in */
    CHECK(jerk[1] > 3 * jerk[0]);         /* frame by frame pops... */
    CHECK(jerk[2] < 1.15 * jerk[0]);      /* ...smoothed it does not */
    inflated_taunt_free(&x);
}

TEST(refuses_without_joints)
{
    mimic_character s, t;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &s, &e_));
    CHECK_OK(mimic_load(assimp_model("MD2/sydney.md2"), NULL, &t, &e_));
    mimic_retarget *rt = NULL;
    mimic_error err = {{0}};
    CHECK(mimic_retarget_create(&rt, &s, &t, &HARMONIC, &err) == MIMIC_ERR_INPUT);
    CHECK(strstr(err.msg, "joints") != NULL);
    CHECK(rt == NULL);
    mimic_character_free(&s);
    mimic_character_free(&t);
}

/* Another frame and size: mrfixit onto a copy of itself scaled by 1.3 and
 * moved (mesh + joints, no rig; bind calibration on both sides). The output
 * must be the source's motion scaled by 1.3 about the root's path:
 * measured 0.541% of the height, bound 0.8%. */
TEST(scaled_copy_target)
{
    mimic_character s, t;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &s, &e_));
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &t, &e_));
    const double k = 1.3, off[3] = {2, -1, 0.5};
    for (int i = 0; i < t.mesh.nv; i++)
        for (int c = 0; c < 3; c++) t.mesh.v[3 * i + c] = k * t.mesh.v[3 * i + c] + off[c];
    for (int j = 0; j < t.skel.njoints; j++)
        for (int c = 0; c < 3; c++) t.skel.joints[j].pos[c] = k * t.skel.joints[j].pos[c] + off[c];
    mimic_skin_free(&t.skin);
    mimic_clip *clips = NULL;
    int n = 0;
    CHECK_OK(mimic_load_iqm_clips(cube2_model("snoutx10k/punch.md5anim.iqm"), &s.skel, &clips, &n, &e_));
    if (n < 1) return;
    mimic_anim a;
    CHECK_OK(mimic_bake_clip(&s, &clips[0], 0, &a, &e_));
    mimic_retarget_options o = {.method = MIMIC_METHOD_HARMONIC, .calibration = MIMIC_CALIB_BIND};
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &s, &t, &o, &e_));
    if (!rt) return;
    double h = mimic_height(s.mesh.v, s.mesh.nv, s.up);
    float *out = malloc(sizeof(float) * 3 * t.mesh.nv);
    double e = 0;
    int frames = 0;
    for (int f = 0; f < a.frames; f += 5, frames++) {
        const float *src = a.pos + (size_t)f * 3 * a.nv;
        CHECK_OK(mimic_retarget_frame(rt, src, out, NULL, &e_));
        /* Compare shapes: both centred on their mean, the output unscaled. */
        double ms[3] = {0}, mo[3] = {0};
        for (int i = 0; i < a.nv; i++)
            for (int c = 0; c < 3; c++) {
                ms[c] += src[3 * i + c] / a.nv;
                mo[c] += out[3 * i + c] / a.nv;
            }
        double sum = 0;
        for (int i = 0; i < a.nv; i++) {
            double d2 = 0;
            for (int c = 0; c < 3; c++) {
                double d = (out[3 * i + c] - mo[c]) / k - (src[3 * i + c] - ms[c]);
                d2 += d * d;
            }
            sum += sqrt(d2);
        }
        e += sum / a.nv / h;
    }
    e /= frames;
    fprintf(stderr, "scaled copy: %.3f%% of height\n", 100 * e);
    CHECK(e < 0.008);
    free(out);
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a);
    for (int i = 0; i < n; i++) mimic_clip_free(&clips[i]);
    free(clips);
    mimic_character_free(&s);
    mimic_character_free(&t);
}

/* Mean error over frames 0, 10, … 40 of mrfixit's clip onto itself, with
 * its root "Root" left unmatched (mapped to a name the target lacks) or not,
 * by method. Returns -1 when creation fails. */
static double self_error_root(const mimic_character *c, const mimic_anim *a, mimic_method method,
                              int unmatch_root, mimic_retarget_info *info)
{
    static const char *const map[] = {"Root", "no such joint"};
    mimic_retarget_options o = {.method = method};
    if (unmatch_root) o.joint_map = map, o.joint_map_pairs = 1;
    mimic_retarget *rt = NULL;
    mimic_error err = {{0}};
    if (mimic_retarget_create(&rt, c, c, &o, &err)) {
        fprintf(stderr, "  create: %s\n", err.msg);
        return -1;
    }
    double h = mimic_height(c->mesh.v, c->mesh.nv, c->up), e = 0;
    float *out = malloc(sizeof(float) * 3 * c->mesh.nv);
    int n = 0;
    for (int k = 0; k <= 40 && k < a->frames; k += 10, n++) {
        const float *f = a->pos + (size_t)k * 3 * a->nv;
        CHECK_OK(mimic_retarget_frame(rt, f, out, NULL, &e_));
        e += mean_error(c, out, f, h);
    }
    mimic_retarget_get_info(rt, info);
    free(out);
    mimic_retarget_destroy(rt);
    return e / n;
}

/* The root rule (mimic_retarget_create): an unmatched root is no error; the
 * harmonic method anchors the first matched joint inside both meshes, the
 * skinned method moves the unmatched target root with source joint 0.
 * Measured on mrfixit onto itself (mean, % of the height): harmonic 0.2156
 * matched, 0.2159 root unmatched; skinned 0.0000 and 2.28 (SpineTwist and
 * Torso, the joints under the root, then have no matched ancestor and are
 * placed rigidly from it). */
TEST(unmatched_root_is_no_error)
{
    mimic_character c;
    mimic_anim a;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &c, &e_));
    CHECK_OK(mimic_bake_clip(&c, &c.clips[0], 0, &a, &e_));
    CHECK(mimic_skeleton_find(&c.skel, "Root") == 0);
    for (int m = 0; m < 2; m++) {
        mimic_method method = m ? MIMIC_METHOD_HARMONIC : MIMIC_METHOD_SKINNED;
        mimic_retarget_info all, cut;
        double e_all = self_error_root(&c, &a, method, 0, &all);
        double e_cut = self_error_root(&c, &a, method, 1, &cut);
        fprintf(stderr, "%s self, root matched %.4f%%, unmatched %.4f%% of height\n",
                m ? "harmonic" : "skinned", 100 * e_all, 100 * e_cut);
        CHECK(e_all >= 0 && e_cut >= 0);
        if (m) {
            CHECK(e_all < 0.003 && e_cut < 0.003);
            CHECK(fabs(e_cut - e_all) < 1e-4);   /* moving the anchor costs nothing */
        } else {
            CHECK(e_all < 1e-5);
            CHECK(e_cut > 0.01 && e_cut < 0.035);
        }
        CHECK(cut.source_unmatched == 1 && cut.target_unmatched == 1);
        CHECK(strstr(cut.unmatched, "source:Root") != NULL);
        /* The harmonic method counts only joints inside both meshes. */
        CHECK(m ? cut.matched <= all.matched : cut.matched == all.matched - 1);
    }
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

/* A frame's output depends on that frame alone (mimic_retarget_frame's
 * contract): frame 30 retargeted first and after frames 0..29 is the same,
 * bit for bit, by both methods (the skinned method without its contact
 * response, which carries state between frames). */
TEST(frames_do_not_depend_on_earlier_ones)
{
    mimic_character c;
    mimic_anim a;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &c, &e_));
    CHECK_OK(mimic_bake_clip(&c, &c.clips[0], 0, &a, &e_));
    size_t fs = 3 * (size_t)c.mesh.nv;
    float *first = malloc(sizeof(float) * fs), *later = malloc(sizeof(float) * fs);
    for (int m = 0; m < 2; m++) {
        mimic_retarget_options o = {.method = m ? MIMIC_METHOD_HARMONIC : MIMIC_METHOD_SKINNED};
        mimic_retarget *rt = NULL;
        CHECK_OK(mimic_retarget_create(&rt, &c, &c, &o, &e_));
        if (!rt) continue;
        CHECK_OK(mimic_retarget_frame(rt, a.pos + 30 * fs, first, NULL, &e_));
        for (int k = 0; k < 30; k += 3) CHECK_OK(mimic_retarget_frame(rt, a.pos + k * fs, later, NULL, &e_));
        CHECK_OK(mimic_retarget_frame(rt, a.pos + 30 * fs, later, NULL, &e_));
        CHECK(memcmp(first, later, sizeof(float) * fs) == 0);
        /* Not vacuous: the frames in between move the body. */
        CHECK(mean_error(&c, a.pos + 30 * fs, a.pos, mimic_height(c.mesh.v, c.mesh.nv, c.up)) > 0.005);
        mimic_retarget_destroy(rt);
    }
    free(first);
    free(later);
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

int main(void)
{
    RUN(self_retarget_bcn);
    RUN(rigid_motion_is_exact);
    RUN(batch_equals_stream);
    RUN(jacobians_alone_reproduce_the_analysis);
    RUN(context_terms_alone);
    RUN(contact_keeps_the_fist_out);
    RUN(whole_clip_contact_smoothed);
    RUN(refuses_without_joints);
    RUN(scaled_copy_target);
    RUN(unmatched_root_is_no_error);
    RUN(frames_do_not_depend_on_earlier_ones);
    DONE("retarget");
}
