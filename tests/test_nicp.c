/* Non-rigid ICP: exact cases (a character onto a moved copy of itself) and
 * a case with known truth: mrfixit onto snoutx10k re-proportioned through
 * its own rig (legs 20% longer, arms 15% shorter), joints transferred. */
#include "check.h"
#include "context/nicp.h"
#include "context/segment.h"
#include "util/util.h"


static double dist3(const double *a, const double *b) {
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* Under ASan the exact cases run a short schedule (their answer is exact
 * after any number of steps). */
static int asan(void) { return getenv("MIMIC_ASAN") != NULL; }

/* Coarse to fine, snoutx10k through 800 vertices (fractions of the height;
 * measured 7.2e-5, 1.4e-4, 1.2e-4). */
#define COARSE_MEAN 1.4e-4
#define COARSE_RMS 2.5e-4
#define COARSE_JOINTS 2.2e-4

/* Applies the similarity M (4×4) to a mesh's positions and joints. */
static void move_character(mimic_character *c, const double M[16]) {
    for (int i = 0; i < c->mesh.nv; i++) {
        double p[3];
        mimic_mat4_apply(M, c->mesh.v + 3 * i, p);
        memcpy(c->mesh.v + 3 * i, p, sizeof p);
    }
    for (int j = 0; j < c->skel.njoints; j++) {
        double p[3];
        mimic_mat4_apply(M, c->skel.joints[j].pos, p);
        memcpy(c->skel.joints[j].pos, p, sizeof p);
    }
}

/* A character onto a copy of itself turned 90° about its up axis (z),
 * scaled 2 and moved: with and without joints, every vertex lands on its
 * own image and the joints transfer to their images. */
static void self_case(int with_joints, int coarse) {
    mimic_character a = { 0 }, b = { 0 };
    CHECK_OK(mimic_load(cube2_model("snoutx10k/snoutx10k.iqm"), NULL, &a, &e_));
    CHECK_OK(mimic_load(cube2_model("snoutx10k/snoutx10k.iqm"), NULL, &b, &e_));
    if (a.mesh.nv == 0) return;
    double M[16] = { 0, -2, 0, 3, 2, 0, 0, -1, 0, 0, 2, 0.5, 0, 0, 0, 1 };
    move_character(&b, M);
    mimic_nicp_options o = { .fast = coarse > 0, .coarse = coarse };
    if (asan()) { o.nstages = 2; o.alpha[0] = 50; o.alpha[1] = 5; o.steps = 1; }
    mimic_nicp r = { 0 };
    CHECK_OK(mimic_nicp_register(&a.mesh, a.up, with_joints ? &a.skel : NULL, &b.mesh, b.up,
                                 with_joints ? &b.skel : NULL, &o, &r, &e_));
    if (!r.pos) goto done;
    double h = r.height, worst = 0, mean = 0;
    for (int i = 0; i < a.mesh.nv; i++) {
        double q[3];
        mimic_mat4_apply(M, a.mesh.v + 3 * i, q);
        double d = dist3(q, r.pos + 3 * i);
        mean += d / a.mesh.nv;
        worst = fmax(worst, d);
    }
    /* The initial alignment is exact here (heights, floors, area centroids
     * and the 90° facing step all commute with the similarity), and the
     * exact answer is a fixed point of every step (zero residuals, zero
     * stiffness energy): only rounding remains. Coarse to fine it is not
     * (the coarse source surface is not the target's): COARSE_*. */
    double bar = coarse ? COARSE_MEAN : 1e-6, rms_bar = coarse ? COARSE_RMS : 1e-6, jbar = coarse ? COARSE_JOINTS : 1e-6;
    CHECK(mean < bar * h);
    CHECK(r.rms < rms_bar * h);
    mimic_skeleton out = { 0 };
    CHECK_OK(mimic_nicp_transfer_joints(&r, &a.mesh, &a.skel, &out, &e_));
    double jmean = 0;
    for (int j = 0; j < out.njoints; j++) jmean += dist3(out.joints[j].pos, b.skel.joints[j].pos) / out.njoints;
    CHECK(jmean < jbar * h);
    /* A source surface point maps onto the image of itself. */
    int tri;
    double bary[3], p[3], third[3] = { 1.0 / 3, 1.0 / 3, 1.0 / 3 };
    CHECK(mimic_nicp_map_point(&r, 100, third, &tri, bary, p) == 0);
    double src_pt[3] = { 0, 0, 0 }, img[3];
    for (int k = 0; k < 3; k++)
        for (int d = 0; d < 3; d++) src_pt[d] += a.mesh.v[3 * a.mesh.tri[300 + k] + d] / 3;
    mimic_mat4_apply(M, src_pt, img);
    CHECK(dist3(p, img) < 0.01 * h);
    CHECK(bary[0] >= 0 && bary[1] >= 0 && bary[2] >= 0 && fabs(bary[0] + bary[1] + bary[2] - 1) < 1e-9);
    CHECK(mimic_nicp_map_point(&r, -1, third, &tri, bary, p) == 1);
    if (getenv("VERBOSE"))
        fprintf(stderr, "self (%s joints, coarse %d): vertex mean %.2e, max %.2e, joints %.2e, rms %.2e (fractions of height)\n",
                with_joints ? "with" : "without", coarse, mean / h, worst / h, jmean / h, r.rms / h);
    mimic_skeleton_free(&out);
done:
    mimic_nicp_free(&r);
    mimic_character_free(&a);
    mimic_character_free(&b);
}

TEST(test_self_auto) { self_case(0, 0); }
TEST(test_self_joints) { self_case(1, 0); }
/* snoutx10k's 1,812 welded vertices registered through 800, the normal
 * equations kept across steps (the Context Graph's options). */
TEST(test_self_coarse) { self_case(1, 800); }

/* Sets joint `name`'s rest_local translation to `s` times itself. */
static void scale_bone(mimic_skeleton *s, const char *name, double k) {
    int j = mimic_skeleton_find(s, name);
    CHECK(j >= 0);
    if (j < 0) return;
    for (int r = 0; r < 3; r++) s->joints[j].rest_local[4 * r + 3] *= k;
}

/* Moves joint `name` (in the rest pose, globals g) by d in model space by
 * changing its rest_local. */
static void shift_joint(mimic_skeleton *s, const double *g, const char *name, const double d[3]) {
    int j = mimic_skeleton_find(s, name);
    CHECK(j >= 0);
    if (j < 0) return;
    int p = s->joints[j].parent;
    double parent[16], base[16], inv[16], want[16], loc[16];
    if (p >= 0) memcpy(parent, g + 16 * p, sizeof parent);
    else mimic_mat4_identity(parent);
    mimic_mat4_mul(base, parent, s->joints[j].pre);
    CHECK(mimic_mat4_invert(inv, base));
    memcpy(want, g + 16 * j, sizeof want);
    for (int r = 0; r < 3; r++) want[4 * r + 3] += d[r];
    mimic_mat4_mul(loc, inv, want);
    memcpy(s->joints[j].rest_local, loc, sizeof loc);
}

/* snoutx10k with legs 20% longer and arms 15% shorter, skinned by its own
 * rig; truth = the modified joints' rest positions. */
static void reproportion(mimic_character *c, double *truth) {
    int n = c->skel.njoints;
    double *g0 = mimic_calloc(16 * (size_t)n, sizeof *g0), *g1 = mimic_calloc(16 * (size_t)n, sizeof *g1);
    mimic_pose_globals(&c->skel, NULL, 0, g0);
    for (int j = 0; j < n; j++)   /* the rest pose is the bind pose */
        for (int r = 0; r < 3; r++) CHECK_NEAR(g0[16 * j + 4 * r + 3], c->skel.joints[j].pos[r], 1e-4);
    static const char *legs[] = { "Shin.L", "UpperFoot.L", "LowerFoot.L", "Shin.R", "UpperFoot.R", "LowerFoot.R" };
    static const char *arms[] = { "LowerArm.L", "Hand.L", "LowerArm.R", "Hand.R" };
    for (int k = 0; k < 6; k++) scale_bone(&c->skel, legs[k], 1.2);
    for (int k = 0; k < 4; k++) scale_bone(&c->skel, arms[k], 0.85);
    mimic_pose_globals(&c->skel, NULL, 0, g1);
    /* This rig's hands and fingers hang off IK joints (ArmIK.* under Spine1)
     * that sit on the hands: move them with the hands. */
    for (int side = 0; side < 2; side++) {
        int hj = mimic_skeleton_find(&c->skel, side ? "Hand.R" : "Hand.L");
        if (hj < 0) continue;
        double d[3];
        for (int r = 0; r < 3; r++) d[r] = g1[16 * hj + 4 * r + 3] - g0[16 * hj + 4 * r + 3];
        shift_joint(&c->skel, g0, side ? "ArmIK.R" : "ArmIK.L", d);
    }
    mimic_pose_globals(&c->skel, NULL, 0, g1);
    float *pos = mimic_calloc(3 * (size_t)c->mesh.nv, sizeof *pos);
    mimic_skin_positions(c, g1, pos);
    for (int i = 0; i < 3 * c->mesh.nv; i++) c->mesh.v[i] = pos[i];
    for (int j = 0; j < n; j++)
        for (int r = 0; r < 3; r++) truth[3 * j + r] = g1[16 * j + 4 * r + 3];
    free(pos);
    free(g0);
    free(g1);
}

/* mrfixit (source, bind joints = snoutx10k's) onto the re-proportioned
 * snoutx10k. Copying the joints would leave the leg and arm joints off by
 * up to the changes themselves; the registration has to find them. */
static void truth_case(int landmarks, int coarse) {
    mimic_character s = { 0 }, t = { 0 };
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &s, &e_));
    CHECK_OK(mimic_load(cube2_model("snoutx10k/snoutx10k.iqm"), NULL, &t, &e_));
    if (s.skel.njoints == 0 || t.skel.njoints != s.skel.njoints) { CHECK(0); goto out; }
    int n = t.skel.njoints;
    double *truth = mimic_calloc(3 * (size_t)n, sizeof *truth);
    unsigned char *def = mimic_calloc((size_t)n, 1);
    mimic_deforming_joints(&t, def);
    reproportion(&t, truth);
    mimic_skeleton tj = { 0 };
    if (landmarks) {   /* target joints as a joints file would give them */
        tj.njoints = n;
        tj.joints = mimic_calloc((size_t)n, sizeof *tj.joints);
        for (int j = 0; j < n; j++) {
            tj.joints[j] = t.skel.joints[j];
            memcpy(tj.joints[j].pos, truth + 3 * j, 3 * sizeof *truth);
        }
    }
    double h = mimic_height(t.mesh.v, t.mesh.nv, t.up);
    /* Baseline: the source joints copied as they are. */
    double copy_err = 0;
    int ndef = 0;
    for (int j = 0; j < n; j++)
        if (def[j]) { copy_err += dist3(s.skel.joints[j].pos, truth + 3 * j); ndef++; }
    copy_err /= ndef * h;
    mimic_nicp r = { 0 };
    mimic_nicp_options o = { .fast = coarse > 0, .coarse = coarse };
    CHECK_OK(mimic_nicp_register(&s.mesh, s.up, landmarks ? &s.skel : NULL, &t.mesh, t.up,
                                 landmarks ? &tj : NULL, &o, &r, &e_));
    mimic_skeleton out = { 0 };
    if (r.pos) CHECK_OK(mimic_nicp_transfer_joints(&r, &s.mesh, &s.skel, &out, &e_));
    if (out.njoints == n) {
        double mean = 0, all = 0, worst = 0;
        int wj = 0;
        for (int j = 0; j < n; j++) {
            double d = dist3(out.joints[j].pos, truth + 3 * j) / h;
            all += d / n;
            if (!def[j]) continue;
            mean += d / ndef;
            if (d > worst) { worst = d; wj = j; }
        }
        if (getenv("VERBOSE"))
            fprintf(stderr, "mrfixit -> snoutx10k re-proportioned (%s landmarks, %d used, coarse %d): "
                    "deforming joints mean %.4f max %.4f (%s), all joints %.4f, copy %.4f, "
                    "surface rms %.4f (fractions of height)\n",
                    landmarks ? "with" : "without", r.used_landmarks, coarse, mean, worst,
                    s.skel.joints[wj].name, all, copy_err, r.rms / h);
        /* Onto the unmodified snoutx10k the transfer is off by 0.0128: the
         * surfaces differ around the same joints, a floor for this pair. */
        /* measured: mean 0.0147 without landmarks, 0.0007 with; rms 0.0053,
         * 0.0064 (fractions of the height); coarse to fine through 800
         * vertices with landmarks: mean 0.0008, rms 0.0092 (the full
         * vertices carried off the surface by the coarse maps) */
        CHECK(mean <= (landmarks ? 0.0012 : 0.02));
        CHECK(mean < copy_err);
        CHECK(r.rms / h < (coarse ? 0.012 : 0.009));
        if (landmarks) CHECK(r.used_landmarks > 20);
    }
    mimic_skeleton_free(&out);
    mimic_skeleton_free(&tj);
    mimic_nicp_free(&r);
    free(truth);
    free(def);
out:
    mimic_character_free(&s);
    mimic_character_free(&t);
}

TEST(test_truth_auto) { truth_case(0, 0); }
TEST(test_truth_landmarks) { truth_case(1, 0); }
TEST(test_truth_coarse) { truth_case(1, 800); }

int main(void) {
    RUN(test_self_auto);
    RUN(test_self_joints);
    RUN(test_truth_auto);
    RUN(test_truth_landmarks);
    RUN(test_self_coarse);
    RUN(test_truth_coarse);
    DONE("test_nicp");
}
