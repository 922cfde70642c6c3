/* The skinned method's per-frame path (rig/skin_fit.c, rig/skinned.c): the
 * rigid sweeps run to convergence on joint moments, the target is skinned
 * once per welded vertex and copied to its raw copies, and batches run over
 * two threads. snoutx10k and mrfixit share one rig, so a rigged frame has
 * an exact answer. */
#include "check.h"
#include "rig/pose_transfer.h"
#include "rig/skin_fit.h"
#include "rig/skinned.h"

static const char *snout(void) { return cube2_model("snoutx10k/snoutx10k.iqm"); }
static const char *taunt(void) { return cube2_model("snoutx10k/taunt.md5anim.iqm"); }

/* snoutx10k with taunt as its clips; 0 if the clip did not load. */
static int load_snout_taunt(mimic_character *c)
{
    CHECK_OK(mimic_load(snout(), NULL, c, &e_));
    CHECK_OK(mimic_load_iqm_clips(taunt(), &c->skel, &c->clips, &c->nclips, &e_));
    return c->nclips > 0;
}

/* Rigged frames over the clip: the converged sweeps give the rig's own
 * matrices back far closer than the 8 fixed sweeps did (1.7e-4), in a
 * bounded number of sweeps; a shared copy of the fit reads the same. */
TEST(sweeps_converge_to_the_rig)
{
    mimic_character c;
    if (!load_snout_taunt(&c)) return;
    int n = c.skel.njoints;
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    double *S = malloc(sizeof(double) * 16 * n), *M = malloc(sizeof(double) * 16 * n);
    double *M2 = malloc(sizeof(double) * 16 * n), *g = malloc(sizeof(double) * 16 * n);
    float *fr = malloc(sizeof(float) * 3 * c.mesh.nv);
    mimic_skin_fit f, copy;
    CHECK_OK(mimic_skin_fit_prepare(&f, &c.mesh, NULL, &c.skin, &c.skel, &e_));
    CHECK_OK(mimic_skin_fit_share(&copy, &f, &e_));
    double worst_rot = 0, worst_pos = 0;
    int most = 0, same = 1;
    for (int q = 0; q < 10; q++) {
        double t = (q + 0.5) / 10 * c.clips[0].duration;
        mimic_pose_globals(&c.skel, &c.clips[0], t, g);
        for (int j = 0; j < n; j++) mimic_mat4_mul(S + 16 * j, g + 16 * j, c.skel.joints[j].inv_bind);
        mimic_skin_positions(&c, g, fr);
        mimic_skin_fit_frame(&f, fr, M);
        mimic_skin_fit_frame(&copy, fr, M2);
        same = same && !memcmp(M, M2, sizeof(double) * 16 * n);
        most = f.sweeps > most ? f.sweeps : most;
        for (int j = 0; j < n; j++) {
            if (!f.supported[j]) continue;
            for (int r = 0; r < 3; r++) {
                for (int k = 0; k < 3; k++) worst_rot = fmax(worst_rot, fabs(S[16 * j + 4 * r + k] - M[16 * j + 4 * r + k]));
                worst_pos = fmax(worst_pos, fabs(S[16 * j + 4 * r + 3] - M[16 * j + 4 * r + 3]) / h);
            }
        }
    }
    /* measured: 3.6e-6, 3.4e-6, at most 18 sweeps */
    CHECK(worst_rot < 7e-6);
    CHECK(worst_pos < 7e-6);
    CHECK(most > 1 && most <= 30);
    CHECK(same);
    mimic_skin_fit_free(&copy);
    mimic_skin_fit_free(&f);
    free(S), free(M), free(M2), free(g), free(fr);
    mimic_character_free(&c);
}

/* A joint holding a sliver of weight between heavy neighbours (Red
 * Eclipse's neck, once automatic weights gave the head piece to the head)
 * is not fitted to its few vertices: it is placed by its parent and its
 * bone turned at its child. snoutx10k with all but 3.5 of its Neck's weight
 * moved to the Head: the Neck is unsupported, and over taunt its bone
 * points at where the Head's transform carries the Head joint. */
TEST(starved_joint_follows_its_child)
{
    mimic_character c;
    if (!load_snout_taunt(&c)) return;
    int n = c.skel.njoints, neck = -1, head = -1;
    for (int j = 0; j < n; j++) {
        if (!strcmp(c.skel.joints[j].name, "Neck")) neck = j;
        if (!strcmp(c.skel.joints[j].name, "Head")) head = j;
    }
    CHECK(neck >= 0 && head >= 0 && c.skel.joints[head].parent == neck);
    if (neck < 0 || head < 0) return;
    mimic_skin w = c.skin;
    w.weight = malloc(sizeof(float) * (size_t)c.skin.start[c.mesh.nv]);
    w.joint = malloc(sizeof(int) * (size_t)c.skin.start[c.mesh.nv]);
    memcpy(w.weight, c.skin.weight, sizeof(float) * (size_t)c.skin.start[c.mesh.nv]);
    memcpy(w.joint, c.skin.joint, sizeof(int) * (size_t)c.skin.start[c.mesh.nv]);
    double kept = 0;
    unsigned char *seen = calloc((size_t)c.mesh.nwelded, 1);
    for (int i = 0; i < c.mesh.nv; i++) {
        int first = !seen[c.mesh.weld[i]];
        seen[c.mesh.weld[i]] = 1;
        for (int k = w.start[i]; k < w.start[i + 1]; k++) {
            if (w.joint[k] != neck) continue;
            if (first && kept < 3.5) kept += w.weight[k];
            else w.joint[k] = head;
        }
    }
    CHECK(kept >= 3.5);   /* enough for MIN_SUPPORT alone */
    mimic_skin_fit f;
    CHECK_OK(mimic_skin_fit_prepare(&f, &c.mesh, NULL, &w, &c.skel, &e_));
    CHECK(!f.supported[neck] && f.supported[head]);
    double *M = malloc(sizeof(double) * 16 * n), *g = malloc(sizeof(double) * 16 * n), worst = 0;
    float *fr = malloc(sizeof(float) * 3 * c.mesh.nv);
    for (int q = 0; q < 10; q++) {
        mimic_pose_globals(&c.skel, &c.clips[0], (q + 0.5) / 10 * c.clips[0].duration, g);
        mimic_skin_positions(&c, g, fr);
        mimic_skin_fit_frame(&f, fr, M);
        double a[3], b[3], t[3], d1[3], d2[3], l1 = 0, l2 = 0, dot = 0;
        const double *pn = c.skel.joints[neck].pos, *ph = c.skel.joints[head].pos;
        for (int r = 0; r < 3; r++) {
            a[r] = M[16 * neck + 4 * r + 3], b[r] = M[16 * neck + 4 * r + 3], t[r] = M[16 * head + 4 * r + 3];
            for (int k = 0; k < 3; k++) {
                a[r] += M[16 * neck + 4 * r + k] * pn[k];
                b[r] += M[16 * neck + 4 * r + k] * ph[k];
                t[r] += M[16 * head + 4 * r + k] * ph[k];
            }
        }
        for (int r = 0; r < 3; r++) d1[r] = b[r] - a[r], d2[r] = t[r] - a[r], l1 += d1[r] * d1[r], l2 += d2[r] * d2[r];
        for (int r = 0; r < 3; r++) dot += d1[r] * d2[r];
        worst = fmax(worst, acos(fmin(1, dot / sqrt(l1 * l2))) * 180 / M_PI);
    }
    printf("  starved Neck: its bone at most %.3f deg from the Head's joint\n", worst);
    CHECK(worst < 1);
    mimic_skin_fit_free(&f);
    free(M), free(g), free(fr), free(seen), free(w.weight), free(w.joint);
    mimic_character_free(&c);
}

/* snoutx10k → mrfixit: the target skinned once per welded vertex is the
 * target skinned vertex by vertex (mimic_lbs), and mrfixit's seams make
 * fewer rows than raw vertices. */
TEST(welded_rows_skin_every_raw_vertex)
{
    mimic_character s, t;
    if (!load_snout_taunt(&s)) return;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &t, &e_));
    int ms = s.skel.njoints, *match = malloc(sizeof(int) * ms);
    for (int j = 0; j < ms; j++) match[j] = mimic_skeleton_find(&t.skel, s.skel.joints[j].name);
    mimic_anim a;
    CHECK_OK(mimic_bake_clip(&s, &s.clips[0], 0, &a, &e_));
    mimic_retarget_options o = {.threads = 2};
    mimic_retarget_info info = {0};
    mimic_skinned sk;
    CHECK_OK(mimic_skinned_create(&sk, &s, &t, match, &o, &info, &e_));
    CHECK(t.mesh.nwelded < t.mesh.nv);
    CHECK(sk.nrow >= t.mesh.nwelded && sk.nrow < t.mesh.nv);
    CHECK(sk.nrow + sk.ncopy == t.mesh.nv);
    float *out = malloc(sizeof(float) * 3 * t.mesh.nv), *ref = malloc(sizeof(float) * 3 * t.mesh.nv);
    double h = mimic_height(t.mesh.v, t.mesh.nv, t.up), worst = 0;
    for (int f = 0; f < a.frames; f += 7) {
        CHECK_OK(mimic_skinned_frame(&sk, a.pos + (size_t)f * 3 * a.nv, out, NULL, &e_));
        mimic_lbs(t.mesh.v, t.mesh.nv, sk.skin[1], sk.lane[0].Mt, ref);
        for (int i = 0; i < 3 * t.mesh.nv; i++) worst = fmax(worst, fabs(out[i] - ref[i]) / h);
    }
    CHECK(worst < 1e-6);   /* measured 0; float rounding allowed */
    mimic_skinned_free(&sk);
    free(out), free(ref), free(match);
    mimic_anim_free(&a);
    mimic_character_free(&s);
    mimic_character_free(&t);
}

/* A batch over two threads gives the frames one call at a time gives, bit
 * for bit, and counts them. */
TEST(batch_over_two_threads_equals_stream)
{
    mimic_character s, t;
    if (!load_snout_taunt(&s)) return;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &t, &e_));
    mimic_anim a;
    CHECK_OK(mimic_bake_clip(&s, &s.clips[0], 0, &a, &e_));
    mimic_retarget_options o = {.threads = 2};
    mimic_retarget *rb = NULL, *rs = NULL;
    CHECK_OK(mimic_retarget_create(&rb, &s, &t, &o, &e_));
    CHECK_OK(mimic_retarget_create(&rs, &s, &t, &o, &e_));
    if (!rb || !rs) return;
    size_t nt = 3 * (size_t)t.mesh.nv;
    float *batch = malloc(sizeof(float) * nt * a.frames), *one = malloc(sizeof(float) * nt * a.frames);
    CHECK_OK(mimic_retarget_frames(rb, a.frames, a.pos, batch, &e_));
    for (int f = 0; f < a.frames; f++)
        CHECK_OK(mimic_retarget_frame(rs, a.pos + (size_t)f * 3 * a.nv, one + (size_t)f * nt, NULL, &e_));
    CHECK(!memcmp(batch, one, sizeof(float) * nt * a.frames));
    mimic_retarget_info ib, is;
    mimic_retarget_get_info(rb, &ib);
    mimic_retarget_get_info(rs, &is);
    CHECK(ib.frames == a.frames && is.frames == a.frames);
    /* and the frames move: a batch that wrote nothing would match too */
    double spread = 0;
    for (size_t i = 0; i < nt; i++) spread = fmax(spread, fabs(batch[i] - batch[(size_t)(a.frames / 2) * nt + i]));
    CHECK(spread > 1e-3 * mimic_height(t.mesh.v, t.mesh.nv, t.up));
    free(batch), free(one);
    mimic_retarget_destroy(rb);
    mimic_retarget_destroy(rs);
    mimic_anim_free(&a);
    mimic_character_free(&s);
    mimic_character_free(&t);
}

/* A stream of rig poses (mimic_retarget_poses) gives what the whole baked
 * clip gives, bit for bit, one pose a call or all at once, and the exact
 * answer; the harmonic method skins the poses and retargets the vertices;
 * a source without its own skin is refused. */
TEST(poses_stream_the_rig)
{
    mimic_character s, t, su = {0};
    if (!load_snout_taunt(&s)) return;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &t, &e_));
    mimic_clip *ct = NULL;
    int nct = 0;
    CHECK_OK(mimic_load_iqm_clips(taunt(), &t.skel, &ct, &nct, &e_));
    if (nct < 1) return;
    mimic_anim a, ref, whole;
    CHECK_OK(mimic_bake_clip(&s, &s.clips[0], 0, &a, &e_));
    CHECK_OK(mimic_bake_clip(&t, &ct[0], 0, &ref, &e_));
    CHECK(a.globals && a.njoints == s.skel.njoints && a.frames > 10);
    mimic_retarget *rt = NULL, *rp = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &s, &t, NULL, &e_));
    CHECK_OK(mimic_retarget_create(&rp, &s, &t, NULL, &e_));
    if (!rt || !rp) return;
    CHECK_OK(mimic_retarget_anim(rt, &a, 0, NULL, NULL, &whole, &e_));
    size_t nt = 3 * (size_t)t.mesh.nv, ng = 16 * (size_t)a.njoints;
    float *one = malloc(sizeof(float) * nt * a.frames), *all = malloc(sizeof(float) * nt * a.frames);
    for (int f = 0; f < a.frames; f++)
        CHECK_OK(mimic_retarget_poses(rp, 1, a.globals + f * ng, one + f * nt, &e_));
    CHECK_OK(mimic_retarget_poses(rt, a.frames, a.globals, all, &e_));
    CHECK(!memcmp(one, whole.pos, sizeof(float) * nt * a.frames));
    CHECK(!memcmp(all, whole.pos, sizeof(float) * nt * a.frames));
    double h = mimic_height(t.mesh.v, t.mesh.nv, t.up), mx = 0;
    for (size_t i = 0; i < nt * a.frames; i++) mx = fmax(mx, fabs(one[i] - ref.pos[i]));
    if (getenv("VERBOSE")) fprintf(stderr, "poses: max %.3g\n", mx / h);
    CHECK(mx / h < 5e-5);   /* measured 1.3e-5 per coordinate, float rounding */
    mimic_retarget_destroy(rp);
    rp = NULL;

    /* the harmonic method: the poses skin the clip's baked vertices */
    mimic_retarget_options o = {.method = MIMIC_METHOD_HARMONIC, .source_motion = &a};
    CHECK_OK(mimic_retarget_create(&rp, &s, &t, &o, &e_));
    if (!rp) return;
    int n = 3;
    float *hv = malloc(sizeof(float) * nt * n), *hp = malloc(sizeof(float) * nt * n);
    CHECK_OK(mimic_retarget_frames(rp, n, a.pos, hv, &e_));
    CHECK_OK(mimic_retarget_poses(rp, n, a.globals, hp, &e_));
    CHECK(!memcmp(hv, hp, sizeof(float) * nt * n));   /* the same vertices mimic_bake_clip wrote */
    mimic_retarget_destroy(rp);

    /* no skin of its own: nothing to pose */
    CHECK_OK(mimic_character_unrigged_copy(&s, &su, &e_));
    mimic_retarget_options ou = {.source_motion = &a};
    CHECK_OK(mimic_retarget_create(&rp, &su, &t, &ou, &e_));
    if (rp) {
        mimic_error pe = {{0}};
        CHECK(mimic_retarget_poses(rp, 1, a.globals, one, &pe) == MIMIC_ERR_USAGE && pe.msg[0]);
        mimic_retarget_destroy(rp);
    }
    free(one), free(all), free(hv), free(hp);
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a), mimic_anim_free(&ref), mimic_anim_free(&whole);
    for (int i = 0; i < nct; i++) mimic_clip_free(&ct[i]);
    free(ct);
    mimic_character_free(&s), mimic_character_free(&t), mimic_character_free(&su);
}

/* The skinned method's contact response, frame by frame, carries its field
 * from frame to frame; each whole clip starts without one
 * (mimic_retarget_anim resets), so a clip retargeted twice on one handle
 * comes out the same, and a stream after mimic_retarget_reset matches it
 * too. (Whole clips smoothed in time, the default, carry nothing.) */
TEST(contact_state_resets_between_clips)
{
    mimic_character s, t;
    if (!load_snout_taunt(&s)) return;
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &t, &e_));
    mimic_anim a, r1, r2;
    CHECK_OK(mimic_bake_clip(&s, &s.clips[0], 0, &a, &e_));
    mimic_retarget_options o = {.contact = 1, .context_smooth = -1};
    mimic_retarget *rt = NULL;
    CHECK_OK(mimic_retarget_create(&rt, &s, &t, &o, &e_));
    if (!rt) return;
    CHECK_OK(mimic_retarget_anim(rt, &a, 0, NULL, NULL, &r1, &e_));
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    CHECK(info.contact_rows > 0);   /* the fist does come to the face */
    CHECK_OK(mimic_retarget_anim(rt, &a, 0, NULL, NULL, &r2, &e_));
    size_t nt = 3 * (size_t)t.mesh.nv;
    CHECK(!memcmp(r1.pos, r2.pos, sizeof(float) * nt * a.frames));
    mimic_retarget_reset(rt);
    CHECK_OK(mimic_retarget_poses(rt, a.frames, a.globals, r2.pos, &e_));
    CHECK(!memcmp(r1.pos, r2.pos, sizeof(float) * nt * a.frames));
    mimic_retarget_destroy(rt);
    mimic_anim_free(&a), mimic_anim_free(&r1), mimic_anim_free(&r2);
    mimic_character_free(&s), mimic_character_free(&t);
}

int main(void)
{
    RUN(sweeps_converge_to_the_rig);
    RUN(starved_joint_follows_its_child);
    RUN(welded_rows_skin_every_raw_vertex);
    RUN(batch_over_two_threads_equals_stream);
    RUN(poses_stream_the_rig);
    RUN(contact_state_resets_between_clips);
    DONE("test_skinned_frames");
}
