/* Up directions with their sign: names, rotations, detection, and characters
 * turned to all six directions rendering and exporting upright. */
#include "check.h"
#include "context/segment.h"
#include "render/raster.h"

static const mimic_up all_ups[6] = {MIMIC_UP_X, MIMIC_UP_Y, MIMIC_UP_Z,
                                    MIMIC_UP_NEG_X, MIMIC_UP_NEG_Y, MIMIC_UP_NEG_Z};

TEST(names_round_trip) {
    const char *names[6] = {"x", "y", "z", "-x", "-y", "-z"};
    for (int i = 0; i < 6; i++) {
        CHECK(mimic_up_parse(names[i]) == all_ups[i]);
        CHECK(!strcmp(mimic_up_name(all_ups[i]), names[i]));
        CHECK(mimic_up_make(mimic_up_axis(all_ups[i]), mimic_up_sign(all_ups[i])) == all_ups[i]);
    }
    CHECK(mimic_up_parse("+z") == MIMIC_UP_Z);
    CHECK(MIMIC_UP_Y == 1 && MIMIC_UP_Z == 2);
    const char *bad[] = {"", "w", "-", "yy", "--y", "Y"};
    for (int i = 0; i < 6; i++) CHECK(mimic_up_parse(bad[i]) == MIMIC_UP_UNKNOWN);
    CHECK(!strcmp(mimic_up_name(MIMIC_UP_UNKNOWN), "y"));
}

static double det3(const double m[9]) {
    return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
           m[2] * (m[3] * m[7] - m[4] * m[6]);
}

/* Every from → to is a rotation (det +1) taking from's up vector to to's,
 * and the inverse of to → from; z → y is (x, y, z) → (x, z, −y) as before. */
TEST(reorient_rotates) {
    for (int a = 0; a < 6; a++)
        for (int b = 0; b < 6; b++) {
            double m[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, u[3] = {0, 0, 0}, w[3] = {0, 0, 0};
            mimic_reorient_d(m, 3, all_ups[a], all_ups[b]);
            CHECK_NEAR(det3(m), 1, 0);
            u[mimic_up_axis(all_ups[a])] = mimic_up_sign(all_ups[a]);
            w[mimic_up_axis(all_ups[b])] = mimic_up_sign(all_ups[b]);
            mimic_reorient_d(u, 1, all_ups[a], all_ups[b]);
            for (int k = 0; k < 3; k++) CHECK_NEAR(u[k], w[k], 0);
            mimic_reorient_d(m, 3, all_ups[b], all_ups[a]);
            for (int k = 0; k < 9; k++) CHECK_NEAR(m[k], k % 4 == 0, 0);
        }
    float p[3] = {1, 2, 3};
    mimic_reorient_f(p, 1, MIMIC_UP_Z, MIMIC_UP_Y);
    CHECK(p[0] == 1 && p[1] == 3 && p[2] == -2);
    mimic_reorient_f(p, 1, MIMIC_UP_Y, MIMIC_UP_Z);
    CHECK(p[0] == 1 && p[1] == 2 && p[2] == 3);
}

/* A character turned from its own up to `to`, joints included. */
static int load_turned(const char *path, mimic_up to, mimic_character *c) {
    mimic_error err;
    if (mimic_load(path, NULL, c, &err)) {
        fprintf(stderr, "%s: %s\n", path, err.msg);
        return 0;
    }
    mimic_reorient_d(c->mesh.v, (size_t)c->mesh.nv, c->up, to);
    for (int j = 0; j < c->skel.njoints; j++) mimic_reorient_d(c->skel.joints[j].pos, 1, c->up, to);
    return 1;
}

/* Front and side silhouettes (foreground mask) of a mesh, 96×128 a view. */
static unsigned char *silhouette(const mimic_mesh *m, mimic_up up) {
    float *f = malloc((size_t)m->nv * 3 * sizeof *f);
    for (int i = 0; i < 3 * m->nv; i++) f[i] = (float)m->v[i];
    mimic_actor a = {.mesh = m, .frames = f, .nframes = 1};
    mimic_render_options o = {.panel_w = 96, .panel_h = 128, .up = up,
                              .views = MIMIC_VIEW_FRONT | MIMIC_VIEW_SIDE};
    mimic_scene sc;
    mimic_image im = {0};
    unsigned char *mask = NULL;
    mimic_error err;
    if (!mimic_scene_init(&sc, &a, 1, &o, &err) && !mimic_render_frame(&sc, 0, 0, &im, &err)) {
        mask = calloc((size_t)im.w * im.h, 1);
        for (int i = 0; i < im.w * im.h; i++) mask[i] = memcmp(im.rgb + 3 * i, mimic_render_bg, 3) != 0;
        CHECK(im.w == 192 && im.h == 128);
    }
    mimic_image_free(&im);
    mimic_scene_free(&sc);
    free(f);
    return mask;
}

static double iou(const unsigned char *a, const unsigned char *b, int n) {
    long in = 0, un = 0;
    for (int i = 0; i < n; i++) in += a[i] && b[i], un += a[i] || b[i];
    return un ? (double)in / un : 0;
}

/* For each character and each of the six directions: the turned copy's up
 * is detected (skeleton, and the mesh alone), it renders like the upright
 * one, and its GLB decodes to the upright GLB's vertices, head up. */
static void turned_six_ways(const char *path) {
    mimic_character up0;
    if (!load_turned(path, MIMIC_UP_UNKNOWN, &up0)) { CHECK(0); return; }
    double h = mimic_height(up0.mesh.v, up0.mesh.nv, up0.up);
    unsigned char *ref = silhouette(&up0.mesh, up0.up);
    char glb0[512], glb[512];
    snprintf(glb0, sizeof glb0, "%s/upright.glb", test_tmpdir());
    mimic_glb_options go = {.up = up0.up};
    CHECK_OK(mimic_write_glb(glb0, &up0.mesh, NULL, &go, NULL, &e_));
    mimic_character d0;
    CHECK_OK(mimic_load(glb0, NULL, &d0, &e_));
    CHECK(d0.mesh.nv == up0.mesh.nv);
    CHECK(mimic_detect_up_mesh(d0.mesh.v, d0.mesh.nv) == MIMIC_UP_Y);
    double worst_iou = 1, worst_glb = 0;
    for (int i = 0; i < 6 && ref; i++) {
        mimic_character c;
        if (!load_turned(path, all_ups[i], &c)) { CHECK(0); continue; }
        mimic_up det = mimic_detect_up(&c);
        CHECK(det == all_ups[i]);
        CHECK(mimic_detect_up_mesh(c.mesh.v, c.mesh.nv) == all_ups[i]);
        if (det != all_ups[i]) fprintf(stderr, "%s turned to %s: detected %s\n", path,
                                       mimic_up_name(all_ups[i]), mimic_up_name(det));
        unsigned char *s = silhouette(&c.mesh, det);
        CHECK(s != NULL);
        if (s) worst_iou = fmin(worst_iou, iou(ref, s, 192 * 128));
        free(s);
        /* The wrong sign draws it upside down: the comparison can tell. */
        mimic_up flip = mimic_up_make(mimic_up_axis(det), -mimic_up_sign(det));
        s = silhouette(&c.mesh, flip);
        if (s) CHECK(iou(ref, s, 192 * 128) < 0.8);
        free(s);
        snprintf(glb, sizeof glb, "%s/turned_%d.glb", test_tmpdir(), i);
        go.up = det;
        CHECK_OK(mimic_write_glb(glb, &c.mesh, NULL, &go, NULL, &e_));
        mimic_character d;
        CHECK_OK(mimic_load(glb, NULL, &d, &e_));
        CHECK(d.mesh.nv == d0.mesh.nv);
        for (int k = 0; d.mesh.nv == d0.mesh.nv && k < 3 * d.mesh.nv; k++)
            worst_glb = fmax(worst_glb, fabs(d.mesh.v[k] - d0.mesh.v[k]));
        mimic_character_free(&d);
        mimic_character_free(&c);
    }
    fprintf(stderr, "  %s: silhouette IoU >= %.4f, GLB max diff %.2g h\n", path, worst_iou,
            worst_glb / h);
    /* Measured 1 and 0: the cameras turn with the character exactly. */
    CHECK(worst_iou >= 0.98);
    CHECK_NEAR(worst_glb / h, 0, 1e-6);
    free(ref);
    mimic_character_free(&d0);
    mimic_character_free(&up0);
}

TEST(bcn_six_ways) { turned_six_ways(assimp_model("X/BCN_Epileptic.X")); }
TEST(mrfixit_six_ways) { turned_six_ways(assimp_model("IQM/mrfixit.iqm")); }

/* The mesh path alone, on meshes without joints and on the rigs' A-poses
 * (arms out) in all six directions. */
TEST(mesh_detection_six_ways) {
    const char *paths[] = {"MD2/sydney.md2", "MD2/faerie.md2", "Collada/human.zae",
                           "X/BCN_Epileptic.X", "IQM/mrfixit.iqm", "snoutx10k/snoutx10k.iqm"};
    for (int p = 0; p < 6; p++) {
        mimic_character c;
        CHECK_OK(mimic_load(p < 5 ? assimp_model(paths[p]) : cube2_model(paths[p]), NULL, &c, &e_));
        double *v = malloc((size_t)c.mesh.nv * 3 * sizeof *v), *w = malloc((size_t)c.mesh.nv * 3 * sizeof *w);
        int poses = c.skel.njoints ? 2 : 1;
        for (int pose = 0; pose < poses; pose++) {
            if (pose == 0) memcpy(v, c.mesh.v, (size_t)c.mesh.nv * 3 * sizeof *v);
            else CHECK(mimic_apose(&c, NULL, v) > 0);
            for (int i = 0; i < 6; i++) {
                memcpy(w, v, (size_t)c.mesh.nv * 3 * sizeof *w);
                mimic_reorient_d(w, (size_t)c.mesh.nv, c.up, all_ups[i]);
                mimic_up d = mimic_detect_up_mesh(w, c.mesh.nv);
                CHECK(d == all_ups[i]);
                if (d != all_ups[i])
                    fprintf(stderr, "%s pose %d turned to %s: detected %s\n", paths[p], pose,
                            mimic_up_name(all_ups[i]), mimic_up_name(d));
            }
        }
        free(v);
        free(w);
        mimic_character_free(&c);
    }
}

/* The whole rig turned from c->up to `to`: roots' pre, bind transforms,
 * positions and the mesh, so every pose turns with it. */
static void turn_rig(mimic_character *c, mimic_up to) {
    double R[16] = {0}, Ri[16], img[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1}, t[16];
    mimic_reorient_d(img, 3, c->up, to);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) R[4 * r + k] = img[3 * k + r];
    R[15] = 1;
    mimic_mat4_invert(Ri, R);
    for (int j = 0; j < c->skel.njoints; j++) {
        mimic_joint *jt = &c->skel.joints[j];
        if (jt->parent < 0) memcpy(t, jt->pre, sizeof t), mimic_mat4_mul(jt->pre, R, t);
        memcpy(t, jt->bind_global, sizeof t), mimic_mat4_mul(jt->bind_global, R, t);
        memcpy(t, jt->inv_bind, sizeof t), mimic_mat4_mul(jt->inv_bind, t, Ri);
        mimic_reorient_d(jt->pos, 1, c->up, to);
    }
    mimic_reorient_d(c->mesh.v, (size_t)c->mesh.nv, c->up, to);
    c->up = to;
}

/* The A-pose, the body parts (from names and from the skeleton's shape) and
 * the rigged GLB of a rig turned to each direction are the upright ones: the
 * A-pose's arms hang below horizontal and the legs find the floor whichever
 * way the head points. */
static void rig_turns(const char *path) {
    mimic_character up0;
    CHECK_OK(mimic_load(path, NULL, &up0, &e_));
    int nv = up0.mesh.nv, nj = up0.skel.njoints;
    double h = mimic_height(up0.mesh.v, nv, up0.up);
    double *a0 = malloc((size_t)nv * 3 * sizeof *a0), *a = malloc((size_t)nv * 3 * sizeof *a);
    int *jp0 = malloc((size_t)nj * sizeof *jp0), *jp = malloc((size_t)nj * sizeof *jp);
    int *gp0 = malloc((size_t)nj * sizeof *gp0), *gp = malloc((size_t)nj * sizeof *gp);
    CHECK(mimic_apose(&up0, NULL, a0) > 0);
    mimic_joint_parts(&up0.skel, up0.up, 0, jp0);
    mimic_joint_parts(&up0.skel, up0.up, 1, gp0);
    mimic_parts p0;
    CHECK_OK(mimic_segment(&up0.mesh, &up0.skel, NULL, up0.up, &p0, &e_));
    char glb0[512], glb[512];
    snprintf(glb0, sizeof glb0, "%s/rig_upright.glb", test_tmpdir());
    CHECK_OK(mimic_write_glb_skinned(glb0, &up0.mesh, NULL, &up0.skel, &up0.skin, up0.up, &e_));
    mimic_character d0;
    CHECK_OK(mimic_load(glb0, NULL, &d0, &e_));
    double worst = 0, worst_glb = 0;
    for (int i = 0; i < 6; i++) {
        mimic_character c;
        CHECK_OK(mimic_load(path, NULL, &c, &e_));
        turn_rig(&c, all_ups[i]);
        CHECK(mimic_detect_up(&c) == all_ups[i]);
        CHECK(mimic_apose(&c, NULL, a) > 0);
        mimic_reorient_d(a, (size_t)nv, all_ups[i], up0.up);
        for (int k = 0; k < 3 * nv; k++) worst = fmax(worst, fabs(a[k] - a0[k]));
        mimic_joint_parts(&c.skel, c.up, 0, jp);
        mimic_joint_parts(&c.skel, c.up, 1, gp);
        CHECK(!memcmp(jp, jp0, (size_t)nj * sizeof *jp));
        CHECK(!memcmp(gp, gp0, (size_t)nj * sizeof *gp));
        mimic_parts pp;
        CHECK_OK(mimic_segment(&c.mesh, &c.skel, NULL, c.up, &pp, &e_));
        CHECK(pp.nv == nv && !memcmp(pp.vertex_part, p0.vertex_part, (size_t)nv * sizeof(int)));
        mimic_parts_free(&pp);
        /* The rigged GLB of the turned rig decodes to the upright one's. */
        snprintf(glb, sizeof glb, "%s/rig_turned_%d.glb", test_tmpdir(), i);
        CHECK_OK(mimic_write_glb_skinned(glb, &c.mesh, NULL, &c.skel, &c.skin, c.up, &e_));
        mimic_character d;
        CHECK_OK(mimic_load(glb, NULL, &d, &e_));
        CHECK(d.mesh.nv == d0.mesh.nv);
        for (int k = 0; d.mesh.nv == d0.mesh.nv && k < 3 * d.mesh.nv; k++)
            worst_glb = fmax(worst_glb, fabs(d.mesh.v[k] - d0.mesh.v[k]));
        mimic_character_free(&d);
        mimic_character_free(&c);
    }
    fprintf(stderr, "  %s: turned rigged GLBs within %.2g h of the upright one\n", path, worst_glb / h);
    CHECK_NEAR(worst_glb / h, 0, 1e-6);
    mimic_character_free(&d0);
    fprintf(stderr, "  %s: turned A-poses within %.2g h of the upright one\n", path, worst / h);
    CHECK_NEAR(worst / h, 0, 1e-9);
    mimic_parts_free(&p0);
    free(a0), free(a), free(jp0), free(jp), free(gp0), free(gp);
    mimic_character_free(&up0);
}

TEST(bcn_rig_turns) { rig_turns(assimp_model("X/BCN_Epileptic.X")); }
TEST(mrfixit_rig_turns) { rig_turns(assimp_model("IQM/mrfixit.iqm")); }

/* `mimic info --up -z` reports it; the JSON key stays "up". */
TEST(cli_info_signed_up) {
    char cmd[1024], out[8192] = {0};
    snprintf(cmd, sizeof cmd, "%s info %s --up -z --json", getenv("MIMIC_ASAN") ? "build-asan/mimic" : "build/mimic",
             assimp_model("MD2/sydney.md2"));
    FILE *p = popen(cmd, "r");
    CHECK(p != NULL);
    if (!p) return;
    size_t n = fread(out, 1, sizeof out - 1, p);
    CHECK(pclose(p) == 0 && n > 0);
    CHECK(strstr(out, "\"up\":\"-z\"") != NULL);
}

int main(void) {
    RUN(names_round_trip);
    RUN(reorient_rotates);
    RUN(bcn_six_ways);
    RUN(mrfixit_six_ways);
    RUN(mesh_detection_six_ways);
    RUN(bcn_rig_turns);
    RUN(mrfixit_rig_turns);
    RUN(cli_info_signed_up);
    DONE("test_up");
}
