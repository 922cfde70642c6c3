/* Cross-character retargeting against an exact reference: snoutx10k and
 * mrfixit share one 75-joint rig (identical bind joints) but not their
 * bodies, so a cube2 clip skinned onto the target through its own rig is
 * what the retarget of the source's skinned clip should produce. */
#include "check.h"

/* These tests measure the paper's harmonic method. */
static const mimic_retarget_options HARMONIC = {.method = MIMIC_METHOD_HARMONIC};

static double mean_error(int nv, const float *a, const float *b, double h)
{
    double s = 0;
    for (int i = 0; i < nv; i++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++) d2 += (a[3 * i + k] - b[3 * i + k]) * (a[3 * i + k] - b[3 * i + k]);
        s += sqrt(d2);
    }
    return s / nv / h;
}

/* Mean vertex error (fraction of the target's height) of retargeting clip
 * `anim` from src onto tgt, every `step`-th frame; *rest gets the error of
 * leaving the target in its bind pose. */
static double cross_error(const char *src_path, const char *tgt_path, const char *anim, int step,
                          double *rest)
{
    mimic_character s, t;
    mimic_clip *cs = NULL, *ct = NULL;
    int ns = 0, nt = 0;
    mimic_anim a = {0}, ref = {0};
    double e = INFINITY;
    *rest = 0;
    CHECK_OK(mimic_load(src_path, NULL, &s, &e_));
    CHECK_OK(mimic_load(tgt_path, NULL, &t, &e_));
    CHECK_OK(mimic_load_iqm_clips(anim, &s.skel, &cs, &ns, &e_));
    CHECK_OK(mimic_load_iqm_clips(anim, &t.skel, &ct, &nt, &e_));
    if (ns < 1 || nt < 1) return e;
    CHECK_OK(mimic_bake_clip(&s, &cs[0], 0, &a, &e_));
    CHECK_OK(mimic_bake_clip(&t, &ct[0], 0, &ref, &e_));
    CHECK(a.frames == ref.frames && a.frames > 0);
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &s, &t, &HARMONIC, &e_));
    if (rt && a.frames == ref.frames) {
        double h = mimic_height(t.mesh.v, t.mesh.nv, t.up);
        float *out = malloc(sizeof(float) * 3 * t.mesh.nv);
        float *bind = malloc(sizeof(float) * 3 * t.mesh.nv);
        for (int i = 0; i < 3 * t.mesh.nv; i++) bind[i] = (float)t.mesh.v[i];
        double sum = 0;
        int n = 0;
        for (int k = 0; k < a.frames; k += step, n++) {
            CHECK_OK(mimic_retarget_frame(rt, a.pos + (size_t)k * 3 * a.nv, out, NULL, &e_));
            const float *r = ref.pos + (size_t)k * 3 * ref.nv;
            sum += mean_error(t.mesh.nv, out, r, h);
            *rest += mean_error(t.mesh.nv, bind, r, h);
        }
        e = sum / n;
        *rest /= n;
        free(out);
        free(bind);
    }
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a);
    mimic_anim_free(&ref);
    for (int i = 0; i < ns; i++) mimic_clip_free(&cs[i]);
    for (int i = 0; i < nt; i++) mimic_clip_free(&ct[i]);
    free(cs);
    free(ct);
    mimic_character_free(&s);
    mimic_character_free(&t);
    return e;
}

static int frame_step(void) { return getenv("MIMIC_ASAN") ? 5 : 1; }

/* snoutx10k → mrfixit, punch (26 frames): measured 1.46% of the height
 * (1.43% on every 5th frame); with Jacobians at the skeleton alone it was
 * 10.2% (max 244%); the bind pose scores 19.8%. Bar 2%. */
TEST(snout_to_mrfixit_punch)
{
    double rest;
    double e = cross_error(cube2_model("snoutx10k/snoutx10k.iqm"), assimp_model("IQM/mrfixit.iqm"),
                           cube2_model("snoutx10k/punch.md5anim.iqm"), frame_step(), &rest);
    fprintf(stderr, "snoutx10k -> mrfixit punch: %.3f%% of height (bind pose %.3f%%)\n", 100 * e,
            100 * rest);
    CHECK(e < 0.02);
    CHECK(rest > 0.05);
}

/* mrfixit → snoutx10k (10 overlapping pieces, open seams), punch: measured
 * 3.46%, 3.38% on every 5th frame (22.5% before, max 588%); bind pose
 * 17.6%. Bar 4.5%. */
TEST(mrfixit_to_snout_punch)
{
    double rest;
    double e = cross_error(assimp_model("IQM/mrfixit.iqm"), cube2_model("snoutx10k/snoutx10k.iqm"),
                           cube2_model("snoutx10k/punch.md5anim.iqm"), frame_step(), &rest);
    fprintf(stderr, "mrfixit -> snoutx10k punch: %.3f%% of height (bind pose %.3f%%)\n", 100 * e,
            100 * rest);
    CHECK(e < 0.045);
    CHECK(rest > 0.05);
}

int main(void)
{
    RUN(snout_to_mrfixit_punch);
    RUN(mrfixit_to_snout_punch);
    DONE("cross");
}
