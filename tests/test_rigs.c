/* Rigged characters on real data: X (BCN_Epileptic), IQM (mrfixit, the
 * snoutx10k model and its 33 animation-only clips), Collada (human.zae), and
 * the joints JSON file. */
#include <assimp/cimport.h>
#include <assimp/scene.h>
#include "check.h"


/* Parents precede children, pos is bind_global's translation and inv_bind is
 * its inverse. */
static void check_skeleton_shape(const mimic_skeleton *s, double h) {
    for (int j = 0; j < s->njoints; j++) {
        const mimic_joint *jt = &s->joints[j];
        CHECK(jt->parent >= -1 && jt->parent < j);
        CHECK_NEAR(jt->pos[0], jt->bind_global[3], 0);
        CHECK_NEAR(jt->pos[2], jt->bind_global[11], 0);
        double id[16];
        mimic_mat4_mul(id, jt->bind_global, jt->inv_bind);
        for (int k = 0; k < 16; k++) CHECK_NEAR(id[k], k % 5 == 0, 1e-9 * (1 + h));
    }
}

/* Max distance between the rest-pose skin and the bind mesh. */
static double rest_skin_error(const mimic_character *c) {
    double *g = calloc((size_t)c->skel.njoints * 16, sizeof *g);
    float *o = calloc((size_t)c->mesh.nv * 3, sizeof *o);
    mimic_pose_globals(&c->skel, NULL, 0, g);
    mimic_skin_positions(c, g, o);
    double e = 0;
    for (int i = 0; i < 3 * c->mesh.nv; i++) e = fmax(e, fabs(o[i] - c->mesh.v[i]));
    free(g);
    free(o);
    return e;
}

/* Largest relative change of a bone length (joint to parent, from the
 * globals) over the frames of `clip`, against the rest pose; over the bones
 * ending at the joints named in `only` (NULL-terminated), or all if NULL. */
static double bone_length_drift(const mimic_skeleton *s, const mimic_clip *clip, double h,
                                const char *const *only) {
    double *g0 = calloc((size_t)s->njoints * 16, sizeof *g0);
    double *g = calloc((size_t)s->njoints * 16, sizeof *g);
    mimic_pose_globals(s, NULL, 0, g0);
    double worst = 0;
    for (int k = 0; k < clip->frames; k++) {
        mimic_pose_globals(s, clip, k / clip->fps, g);
        for (int j = 0; j < s->njoints; j++) {
            int p = s->joints[j].parent;
            if (p < 0) continue;
            int listed = !only;
            for (int q = 0; only && only[q]; q++) listed |= !strcmp(only[q], s->joints[j].name);
            if (!listed) continue;
            double d0 = 0, d = 0;
            for (int a = 0; a < 3; a++) {
                double e0 = g0[16 * j + 4 * a + 3] - g0[16 * p + 4 * a + 3];
                double e = g[16 * j + 4 * a + 3] - g[16 * p + 4 * a + 3];
                d0 += e0 * e0;
                d += e * e;
            }
            d0 = sqrt(d0);
            d = sqrt(d);
            /* Relative to the bone, floored at 1e-3 height for joints that coincide. */
            worst = fmax(worst, fabs(d - d0) / fmax(d0, 1e-3 * h));
        }
    }
    free(g0);
    free(g);
    return worst;
}

/* Global transform of the first node (preorder) that references mesh i. */
static int node_of_mesh(const struct aiNode *nd, unsigned i, const struct aiMatrix4x4 *parent,
                        struct aiMatrix4x4 *out) {
    struct aiMatrix4x4 g = nd->mTransformation;
    if (parent) {
        g = *parent;
        aiMultiplyMatrix4(&g, &nd->mTransformation);
    }
    for (unsigned q = 0; q < nd->mNumMeshes; q++)
        if (nd->mMeshes[q] == i) {
            *out = g;
            return 1;
        }
    for (unsigned k = 0; k < nd->mNumChildren; k++)
        if (node_of_mesh(nd->mChildren[k], i, &g, out)) return 1;
    return 0;
}

TEST(bcn_epileptic) {
    const char *path = assimp_model("X/BCN_Epileptic.X");
    mimic_character c = {0};
    CHECK_OK(mimic_read_assimp(path, &c, &e_));
    CHECK(c.skel.njoints == 54);
    CHECK(c.nclips == 1);
    CHECK(c.mesh.nsub == 3);
    CHECK(c.mesh.nv == 15378);
    CHECK(c.mesh.npoly == 5126);
    CHECK(c.mesh.nwelded == 2632);
    CHECK(c.skin.nv == c.mesh.nv);
    CHECK(c.up == MIMIC_UP_UNKNOWN && !c.up_from_format);  /* X does not say */
    double h = mimic_height(c.mesh.v, c.mesh.nv, MIMIC_UP_Y);
    CHECK_NEAR(h, 1.8144, 1e-3);
    check_skeleton_shape(&c.skel, h);
    for (int i = 0; i < c.skin.nv; i++) {
        double w = 0;
        for (int e = c.skin.start[i]; e < c.skin.start[i + 1]; e++) w += c.skin.weight[e];
        CHECK_NEAR(w, 1, 1e-6);   /* float weights summed */
        if (fabs(w - 1) > 1e-6) break;
    }
    /* Rest skin = bind mesh: both are Σw·G·offset·v evaluated in double,
     * the skin rounded to float (2^-24 relative). */
    CHECK_NEAR(rest_skin_error(&c), 0, 1e-5 * h);

    /* In this file G(j)·offset(j) is the identity (to 3e-6) while the mesh
     * nodes carry a -90° x rotation: the bind mesh is the stored vertices,
     * not the node placement M·v (1.2 away). */
    const struct aiScene *sc = aiImportFile(path, 0);
    CHECK(sc != NULL);
    if (sc) {
        double worst = 0;
        int v0 = 0;
        for (unsigned i = 0; i < sc->mNumMeshes; i++) {
            const struct aiMesh *m = sc->mMeshes[i];
            struct aiMatrix4x4 M;
            int found = node_of_mesh(sc->mRootNode, i, NULL, &M);
            CHECK(found);
            if (!found) break;
            double placed = 0;
            for (unsigned k = 0; k < m->mNumVertices; k++) {
                struct aiVector3D p = m->mVertices[k], pm = p;
                aiTransformVecByMatrix4(&pm, &M);
                const double *q = c.mesh.v + 3 * (size_t)(v0 + (int)k);
                worst = fmax(worst, fmax(fabs(p.x - q[0]), fmax(fabs(p.y - q[1]), fabs(p.z - q[2]))));
                placed = fmax(placed, fmax(fabs(pm.x - q[0]), fmax(fabs(pm.y - q[1]), fabs(pm.z - q[2]))));
            }
            CHECK(placed > 0.1 * h);
            v0 += (int)m->mNumVertices;
        }
        if (getenv("VERBOSE")) fprintf(stderr, "  BCN bind mesh vs stored vertices: %.3g\n", worst);
        CHECK_NEAR(worst, 0, 1e-5 * h);
        aiReleaseImport(sc);
    }

    if (c.nclips == 1) {
        const mimic_clip *cl = &c.clips[0];
        CHECK(strcmp(cl->name, "Epileptisch") == 0);
        CHECK_NEAR(cl->duration, 3.3, 1e-9);
        CHECK_NEAR(cl->fps, 30, 0);
        CHECK(cl->frames == 100);
        CHECK(cl->ntracks == 54);
        double drift = bone_length_drift(&c.skel, cl, h, NULL);
        if (getenv("VERBOSE")) fprintf(stderr, "  BCN bone length drift: %.3g\n", drift);
        /* Keys are float: lengths move by rounding only. */
        CHECK_NEAR(drift, 0, 1e-4);
        mimic_anim a = {0};
        CHECK_OK(mimic_bake_clip(&c, cl, 0, &a, &e_));
        CHECK(a.frames == 100 && a.nv == c.mesh.nv);
        /* The clip moves the mesh: some vertex travels over 1% of the height. */
        double moved = 0;
        for (int k = 0; k < a.frames; k++)
            for (int i = 0; i < 3 * a.nv; i++)
                moved = fmax(moved, fabs(a.pos[(size_t)k * 3 * a.nv + i] - c.mesh.v[i]));
        CHECK(moved > 0.01 * h);
        mimic_anim_free(&a);
    }
    mimic_character_free(&c);
}

/* The rig's deforming limbs and spine (bones ending at these joints). Its IK
 * targets (ArmIK.*, HandGoal.*, fingers under them) and Hips (root motion)
 * are translated by the clips, so their "bones" change length. */
static const char *const deform_bones[] = {
    "Spine2", "Neck", "Head", "LowerArm.L", "Hand.L", "LowerArm.R", "Hand.R",
    "Shin.L", "UpperFoot.L", "LowerFoot.L", "Shin.R", "UpperFoot.R", "LowerFoot.R", NULL};

TEST(mrfixit) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_iqm(assimp_model("IQM/mrfixit.iqm"), &c, &e_));
    CHECK(c.skel.njoints == 75);
    CHECK(c.mesh.nv == 1861 && c.mesh.npoly == 2988 && c.mesh.ntri == 2988);
    CHECK(c.mesh.nwelded == 1504);
    CHECK(c.mesh.nsub == 2 && !strcmp(c.mesh.sub[0].name, "Body") && !strcmp(c.mesh.sub[1].name, "Head"));
    CHECK(c.up == MIMIC_UP_Z && c.up_from_format == 1);
    CHECK(c.skin.nv == c.mesh.nv);
    CHECK(!strcmp(c.skel.joints[0].name, "Root") && c.skel.joints[0].parent == -1);
    double h = mimic_height(c.mesh.v, c.mesh.nv, MIMIC_UP_Z);
    CHECK_NEAR(h, 7.9032, 1e-3);
    check_skeleton_shape(&c.skel, h);
    CHECK_NEAR(rest_skin_error(&c), 0, 1e-5 * h);
    /* Counter-clockwise outward triangles: positive signed volume. */
    double vol = 0;
    for (int t = 0; t < c.mesh.ntri; t++) {
        const double *a = c.mesh.v + 3 * c.mesh.tri[3 * t], *b = c.mesh.v + 3 * c.mesh.tri[3 * t + 1],
                     *d = c.mesh.v + 3 * c.mesh.tri[3 * t + 2];
        vol += (a[0] * (b[1] * d[2] - b[2] * d[1]) - a[1] * (b[0] * d[2] - b[2] * d[0]) +
                a[2] * (b[0] * d[1] - b[1] * d[0])) / 6;
    }
    CHECK(vol > 0);
    CHECK(c.nclips == 1);
    if (c.nclips == 1) {
        const mimic_clip *cl = &c.clips[0];
        CHECK(!strcmp(cl->name, "idle"));
        CHECK(cl->frames == 101);
        CHECK_NEAR(cl->fps, 24, 0);
        CHECK_NEAR(cl->duration, 100.0 / 24, 1e-12);
        CHECK(cl->ntracks == 75);
        double all = bone_length_drift(&c.skel, cl, h, NULL);
        double drift = bone_length_drift(&c.skel, cl, h, deform_bones);
        if (getenv("VERBOSE"))
            fprintf(stderr, "  mrfixit idle bone length drift: deform bones %.3g, all %.3g\n",
                    drift, all);
        /* Rigid bones: float keys, 16-bit quantized channels (measured 2e-6). */
        CHECK_NEAR(drift, 0, 1e-4);
    }
    mimic_character_free(&c);
}

static const char *snout_clips[] = {
    "backward", "chainsaw_attack", "chainsaw_idle", "dead", "dead2", "dying", "dying2", "edit",
    "forward", "gl_idle", "gl_shoot", "idle", "jump", "lag", "left", "lose", "minigun_idle",
    "minigun_shoot", "pain", "pain2", "punch", "right", "rl_idle", "rl_shoot", "shoot",
    "shotgun_idle", "shotgun_shoot", "sink", "sniper_idle", "sniper_shoot", "swim", "taunt", "win"};
static const int snout_frames[] = {78, 11, 1, 1, 1, 26, 29, 1, 78, 1, 11, 101, 1, 1, 78, 20, 1,
                                   11, 20, 20, 26, 78, 1, 11, 10, 1, 11, 20, 1, 11, 20, 40, 20};
#define NSNOUT ((int)(sizeof snout_clips / sizeof snout_clips[0]))

TEST(snoutx10k_and_clips) {
    mimic_character snout = {0}, fix = {0};
    CHECK_OK(mimic_read_iqm(cube2_model("snoutx10k/snoutx10k.iqm"), &snout, &e_));
    CHECK_OK(mimic_read_iqm(assimp_model("IQM/mrfixit.iqm"), &fix, &e_));
    CHECK(snout.skel.njoints == 75 && snout.nclips == 0);
    CHECK(snout.mesh.nv == 2451 && snout.mesh.npoly == 3520 && snout.mesh.nwelded == 1812);
    if (snout.skel.njoints != 75 || fix.skel.njoints != 75) goto out;
    double h = mimic_height(snout.mesh.v, snout.mesh.nv, MIMIC_UP_Z);
    CHECK_NEAR(h, 7.9924, 1e-3);
    CHECK_NEAR(rest_skin_error(&snout), 0, 1e-5 * h);
    /* One rig: same names and parents. Bind joints differ (different bodies). */
    double bind_diff = 0;
    for (int j = 0; j < 75; j++) {
        CHECK(!strcmp(snout.skel.joints[j].name, fix.skel.joints[j].name));
        CHECK(snout.skel.joints[j].parent == fix.skel.joints[j].parent);
        for (int a = 0; a < 3; a++)
            bind_diff = fmax(bind_diff, fabs(snout.skel.joints[j].pos[a] - fix.skel.joints[j].pos[a]));
    }
    if (getenv("VERBOSE")) fprintf(stderr, "  snoutx10k vs mrfixit bind joints: max %.4g (%.3g h)\n",
                                   bind_diff, bind_diff / h);

    mimic_clip *cs = NULL, *cf = NULL;
    int ns = 0, nf = 0;
    char rel[128];
    for (int i = 0; i < NSNOUT; i++) {
        snprintf(rel, sizeof rel, "snoutx10k/%s.md5anim.iqm", snout_clips[i]);
        CHECK_OK(mimic_load_iqm_clips(cube2_model(rel), &snout.skel, &cs, &ns, &e_));
        CHECK_OK(mimic_load_iqm_clips(cube2_model(rel), &fix.skel, &cf, &nf, &e_));
    }
    CHECK(ns == NSNOUT && nf == NSNOUT);
    double *gs = calloc(75 * 16, sizeof *gs), *gf = calloc(75 * 16, sizeof *gf);
    double joint_diff = 0, drift = 0;
    for (int i = 0; i < ns && i < nf; i++) {
        CHECK(!strcmp(cs[i].name, snout_clips[i]));
        CHECK(cs[i].frames == snout_frames[i]);
        CHECK_NEAR(cs[i].fps, 24, 0);
        CHECK_NEAR(cs[i].duration, (snout_frames[i] - 1) / 24.0, 1e-12);
        CHECK(cs[i].ntracks == 75);
        /* The same clip on both rigs: the globals agree frame by frame. */
        for (int k = 0; k < cs[i].frames; k++) {
            mimic_pose_globals(&snout.skel, &cs[i], k / 24.0, gs);
            mimic_pose_globals(&fix.skel, &cf[i], k / 24.0, gf);
            for (int j = 0; j < 75; j++)
                for (int a = 0; a < 3; a++)
                    joint_diff = fmax(joint_diff, fabs(gs[16 * j + 4 * a + 3] - gf[16 * j + 4 * a + 3]));
        }
        drift = fmax(drift, bone_length_drift(&snout.skel, &cs[i], h, deform_bones));
    }
    if (getenv("VERBOSE"))
        fprintf(stderr, "  same clip on snoutx10k and mrfixit: joints differ by %.3g; "
                        "bone drift vs snoutx10k rest %.3g\n", joint_diff, drift);
    /* Every IQM pose has all ten channels, so the clip alone sets the
     * globals: identical on both rigs. */
    CHECK_NEAR(joint_diff, 0, 1e-4 * h);
    CHECK_NEAR(drift, 0, 1e-4);
    /* Baked through the skin: a clip moves snoutx10k's mesh. */
    if (ns > 20) {
        mimic_anim a = {0};
        CHECK_OK(mimic_bake_clip(&snout, &cs[20], 0, &a, &e_));   /* punch */
        CHECK(a.frames == 26 && a.nv == snout.mesh.nv);
        mimic_anim_free(&a);
    }
    /* mrfixit's own idle is the snoutx10k idle clip: same frames. */
    if (fix.nclips == 1 && ns > 11) {
        double d = 0;
        for (int k = 0; k < 101; k++) {
            mimic_pose_globals(&fix.skel, &fix.clips[0], k / 24.0, gf);
            mimic_pose_globals(&fix.skel, &cf[11], k / 24.0, gs);
            for (int q = 0; q < 75 * 16; q++) d = fmax(d, fabs(gs[q] - gf[q]));
        }
        if (getenv("VERBOSE")) fprintf(stderr, "  mrfixit idle vs idle.md5anim.iqm: %.3g\n", d);
    }
    free(gs);
    free(gf);
    for (int i = 0; i < ns; i++) mimic_clip_free(&cs[i]);
    for (int i = 0; i < nf; i++) mimic_clip_free(&cf[i]);
    free(cs);
    free(cf);
out:
    mimic_character_free(&snout);
    mimic_character_free(&fix);
}

/* The calibration A-pose moves whole limbs: no edge of the surface may be
 * torn. Rigid limb turns keep edges; blending at shoulders and hips
 * stretches a few short edges (measured worst: BCN_Epileptic 2.53, mrfixit
 * 2.00, snoutx10k 2.18). Before IK goals followed their limb, mrfixit's
 * and snoutx10k's hands (skinned to HandGoal, under ArmIK under the spine)
 * stayed up in the bind pose: wrist edges stretched 14× and 16×. */
TEST(apose_keeps_the_surface_whole) {
    const char *paths[3] = {assimp_model("X/BCN_Epileptic.X"), assimp_model("IQM/mrfixit.iqm"),
                            cube2_model("snoutx10k/snoutx10k.iqm")};
    char keep[3][512];
    for (int k = 0; k < 3; k++) snprintf(keep[k], sizeof keep[k], "%s", paths[k]);
    for (int k = 0; k < 3; k++) {
        mimic_character c;
        CHECK_OK(mimic_load(keep[k], NULL, &c, &e_));
        if (!c.mesh.nv) continue;
        double *v = malloc(sizeof(double) * 3 * c.mesh.nv);
        double *g = malloc(sizeof(double) * 16 * c.skel.njoints);
        CHECK(mimic_apose(&c, g, v) == 4);
        double worst = 0;
        for (int t = 0; t < c.mesh.ntri; t++)
            for (int e = 0; e < 3; e++) {
                int i = c.mesh.tri[3 * t + e], j = c.mesh.tri[3 * t + (e + 1) % 3];
                double l0 = 0, l1 = 0;
                for (int d = 0; d < 3; d++) {
                    double a = c.mesh.v[3 * i + d] - c.mesh.v[3 * j + d], b = v[3 * i + d] - v[3 * j + d];
                    l0 += a * a;
                    l1 += b * b;
                }
                if (l0 > 0) worst = fmax(worst, sqrt(l1 / l0));
            }
        fprintf(stderr, "    %s: worst edge stretch in the A-pose %.2f\n", keep[k], worst);
        CHECK(worst < 3.0);
        /* the IK goal sits on the hand it drives (as in the bind pose: 1e-5 apart) */
        double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
        int hg = mimic_skeleton_find(&c.skel, "HandGoal.L"), hd = mimic_skeleton_find(&c.skel, "Hand.L");
        if (hg >= 0 && hd >= 0)
            for (int d = 0; d < 3; d++) CHECK_NEAR(g[16 * hg + 4 * d + 3], g[16 * hd + 4 * d + 3], 1e-4 * h);
        free(v);
        free(g);
        mimic_character_free(&c);
    }
}

TEST(clip_binding_refuses_mismatch) {
    mimic_character bcn = {0}, fix = {0};
    CHECK_OK(mimic_read_assimp(assimp_model("X/BCN_Epileptic.X"), &bcn, &e_));
    CHECK_OK(mimic_read_iqm(assimp_model("IQM/mrfixit.iqm"), &fix, &e_));
    mimic_clip *cl = NULL;
    int n = 0;
    mimic_error e = {{0}};
    const char *punch = cube2_model("snoutx10k/punch.md5anim.iqm");
    CHECK(mimic_load_iqm_clips(punch, &bcn.skel, &cl, &n, &e) == MIMIC_ERR_INPUT);
    CHECK(strstr(e.msg, "animation has 75 joints") != NULL);
    CHECK(n == 0 && cl == NULL);
    if (fix.skel.njoints == 75) {
        fix.skel.joints[40].parent = 0;
        CHECK(mimic_load_iqm_clips(punch, &fix.skel, &cl, &n, &e) == MIMIC_ERR_INPUT);
        CHECK(strstr(e.msg, "parent of joint 40 differs") != NULL);
        CHECK(n == 0);
    }
    /* An animation-only file is not a character; a model without anims has no clips. */
    mimic_character c = {0};
    CHECK(mimic_read_iqm(punch, &c, &e) == MIMIC_ERR_INPUT);
    CHECK(strstr(e.msg, "no joints") != NULL);
    CHECK(mimic_load_iqm_clips(cube2_model("snoutx10k/snoutx10k.iqm"), &bcn.skel, &cl, &n, &e) ==
          MIMIC_ERR_INPUT);
    mimic_character_free(&bcn);
    mimic_character_free(&fix);
}

TEST(human_zae) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_assimp(assimp_model("Collada/human.zae"), &c, &e_));
    CHECK(c.mesh.nsub == 2);
    if (c.mesh.nsub == 2) {
        CHECK(!strcmp(c.mesh.sub[0].name, "human-baseMesh"));
        CHECK(c.mesh.sub[0].welded_count == 13380);
        CHECK(c.mesh.sub[0].vertex_count == 53512 && c.mesh.sub[0].poly_count == 13378);
        CHECK(c.mesh.sub[1].welded_count == 1064);
    }
    CHECK(c.skel.njoints == 0 && c.nclips == 0 && c.skin.nv == 0);
    CHECK(c.up == MIMIC_UP_Y && c.up_from_format == 1);
    mimic_character_free(&c);
}

static const char *write_text(const char *name, const char *text) {
    static char path[4][512];
    static int k;
    k = (k + 1) & 3;
    snprintf(path[k], sizeof path[k], "%s/%s", test_tmpdir(), name);
    FILE *f = fopen(path[k], "w");
    if (!f) return path[k];
    fputs(text, f);
    fclose(f);
    return path[k];
}

TEST(joints_json_round_trip) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_iqm(assimp_model("IQM/mrfixit.iqm"), &c, &e_));
    mimic_mark_helper_joints(&c);   /* "deform": false on the 27 without weight */
    int helpers = 0;
    for (int j = 0; j < c.skel.njoints; j++) helpers += c.skel.joints[j].no_deform;
    CHECK(helpers == 27);
    char path[512];
    snprintf(path, sizeof path, "%s/mrfixit.joints.json", test_tmpdir());
    CHECK_OK(mimic_write_joints(path, &c.skel, MIMIC_UP_Z, &e_));
    mimic_skeleton s = {0};
    mimic_up up = MIMIC_UP_UNKNOWN;
    CHECK_OK(mimic_read_joints(path, &s, &up, &e_));
    CHECK(up == MIMIC_UP_Z);
    CHECK(s.njoints == c.skel.njoints);
    for (int j = 0; j < s.njoints && j < c.skel.njoints; j++) {
        CHECK(!strcmp(s.joints[j].name, c.skel.joints[j].name));
        CHECK(s.joints[j].parent == c.skel.joints[j].parent);
        CHECK(s.joints[j].no_deform == c.skel.joints[j].no_deform);
        for (int a = 0; a < 3; a++) {
            /* %.9g keeps 9 significant digits. */
            double p = c.skel.joints[j].pos[a];
            CHECK_NEAR(s.joints[j].pos[a], p, 1e-8 * fabs(p) + 1e-300);
            CHECK_NEAR(s.joints[j].bind_global[4 * a + 3], s.joints[j].pos[a], 0);
            CHECK_NEAR(s.joints[j].inv_bind[4 * a + 3], -s.joints[j].pos[a], 0);
        }
        if (s.joints[j].parent >= 0) {
            const double *pp = s.joints[s.joints[j].parent].pos;
            CHECK_NEAR(s.joints[j].rest_local[3], s.joints[j].pos[0] - pp[0], 1e-12 * (1 + fabs(pp[0])));
        }
    }
    /* The rest pose of a joints-file skeleton puts joints at their positions. */
    double *g = calloc((size_t)s.njoints * 16, sizeof *g);
    mimic_pose_globals(&s, NULL, 0, g);
    for (int j = 0; j < s.njoints; j++) CHECK_NEAR(g[16 * j + 7], s.joints[j].pos[1], 1e-12 * 8);
    free(g);
    mimic_skeleton_free(&s);
    mimic_character_free(&c);
}

TEST(joints_json_reorders_and_refuses) {
    mimic_skeleton s = {0};
    mimic_up up;
    /* A child before its parent is moved after it; unknown "up" is absent. */
    const char *ok = write_text("order.json",
        "{\"joints\":[{\"name\":\"hand\",\"position\":[2,1,0],\"parent\":\"arm\"},"
        "{\"name\":\"arm\",\"position\":[1,1,0],\"parent\":\"hips\"},"
        "{\"name\":\"hips\",\"position\":[0,1,0],\"parent\":null},"
        "{\"name\":\"head\",\"position\":[0,2,0]}]}");
    CHECK_OK(mimic_read_joints(ok, &s, &up, &e_));
    CHECK(up == MIMIC_UP_UNKNOWN);
    CHECK(s.njoints == 4);
    if (s.njoints == 4) {
        CHECK(!strcmp(s.joints[0].name, "hips") && s.joints[0].parent == -1);
        CHECK(!strcmp(s.joints[1].name, "arm") && s.joints[1].parent == 0);
        CHECK(!strcmp(s.joints[2].name, "hand") && s.joints[2].parent == 1);
        CHECK(!strcmp(s.joints[3].name, "head") && s.joints[3].parent == -1);
        CHECK_NEAR(s.joints[2].rest_local[3], 1, 0);
    }
    mimic_skeleton_free(&s);
    struct { const char *name, *text, *msg; } bad[] = {
        {"cycle.json", "{\"up\":\"y\",\"joints\":[{\"name\":\"a\",\"position\":[0,0,0],\"parent\":\"b\"},"
                       "{\"name\":\"b\",\"position\":[0,1,0],\"parent\":\"a\"}]}", "cycle"},
        {"self.json", "{\"joints\":[{\"name\":\"a\",\"position\":[0,0,0],\"parent\":\"a\"}]}", "cycle"},
        {"unknown.json", "{\"joints\":[{\"name\":\"a\",\"position\":[0,0,0],\"parent\":\"zz\"}]}",
         "unknown parent"},
        {"nan.json", "{\"joints\":[{\"name\":\"a\",\"position\":[NaN,0,0],\"parent\":null}]}", "JSON"},
        {"inf.json", "{\"joints\":[{\"name\":\"a\",\"position\":[1e999,0,0],\"parent\":null}]}",
         "non-finite"},
        {"dup.json", "{\"joints\":[{\"name\":\"a\",\"position\":[0,0,0]},"
                     "{\"name\":\"a\",\"position\":[0,1,0]}]}", "twice"},
        {"empty.json", "{\"joints\":[{\"name\":\"\",\"position\":[0,0,0]}]}", "no name"},
        {"short.json", "{\"joints\":[{\"name\":\"a\",\"position\":[0,0]}]}", "[x,y,z]"},
        {"up.json", "{\"up\":\"-w\",\"joints\":[{\"name\":\"a\",\"position\":[0,0,0]}]}", "up"},
        {"none.json", "{\"joints\":[]}", "entries"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        mimic_error e = {{0}};
        mimic_result r = mimic_read_joints(write_text(bad[i].name, bad[i].text), &s, &up, &e);
        CHECK(r == MIMIC_ERR_INPUT);
        if (!strstr(e.msg, bad[i].msg))
            fprintf(stderr, "%s: message '%s' lacks '%s'\n", bad[i].name, e.msg, bad[i].msg);
        CHECK(strstr(e.msg, bad[i].msg) != NULL);
        CHECK(s.njoints == 0 && s.joints == NULL);
    }
}

int main(void) {
    RUN(bcn_epileptic);
    RUN(mrfixit);
    RUN(snoutx10k_and_clips);
    RUN(apose_keeps_the_surface_whole);
    RUN(clip_binding_refuses_mismatch);
    RUN(human_zae);
    RUN(joints_json_round_trip);
    RUN(joints_json_reorders_and_refuses);
    DONE("test_rigs");
}
