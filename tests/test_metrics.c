/* The retargeting measurements (src/eval/metrics.h) and the LBS baseline on
 * real characters: penetration of a rest pose and of a mesh pushed through
 * itself, contacts and jerk of a clip against itself, the LBS baseline on
 * the same rig against the rig's own skinning, volumes of a closed mesh. */
#include "check.h"
#include "eval/lbs_baseline.h"
#include "eval/metrics.h"
#include "util/util.h"

typedef struct body {
    mimic_character c;
    mimic_parts parts;
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    mimic_eval_body b;
} body;

static int load_body(body *s, const char *path, const char *anim) {
    memset(s, 0, sizeof *s);
    CHECK_OK(mimic_load(path, NULL, &s->c, &e_));
    if (!s->c.skel.njoints) return 0;
    if (anim) CHECK_OK(mimic_load_iqm_clips(anim, &s->c.skel, &s->c.clips, &s->c.nclips, &e_));
    unsigned char *def = mimic_calloc((size_t)s->c.skel.njoints, 1);
    mimic_deforming_joints(&s->c, def);
    CHECK_OK(mimic_segment(&s->c.mesh, &s->c.skel, def, s->c.up, &s->parts, &e_));
    free(def);
    CHECK_OK(mimic_parts_adjacency(&s->parts, &s->c.mesh, &s->c.skel, 0, s->adj, &e_));
    double h = mimic_height(s->c.mesh.v, s->c.mesh.nv, s->c.up);
    mimic_error e = {{0}};
    return mimic_eval_body_init(&s->b, &s->c.mesh, &s->parts, s->adj, h, &e) == MIMIC_OK;
}

static void free_body(body *s) {
    mimic_eval_body_free(&s->b);
    mimic_parts_free(&s->parts);
    mimic_character_free(&s->c);
}

/* Rest penetration of mrfixit, then the right hand moved into the chest:
 * every hand vertex that lands inside the torso counts, so the share rises
 * by about the hand's share of the vertices. */
TEST(penetration_rest_and_pushed) {
    body s;
    if (!load_body(&s, assimp_model("IQM/mrfixit.iqm"), NULL)) { CHECK(0); return; }
    double rest, again, pushed;
    CHECK_OK(mimic_eval_penetration(&s.b, NULL, 2, &rest, &e_));
    int nv = s.c.mesh.nv;
    float *pos = mimic_calloc(3 * (size_t)nv, sizeof(float));
    for (int i = 0; i < 3 * nv; i++) pos[i] = (float)s.c.mesh.v[i];
    CHECK_OK(mimic_eval_penetration(&s.b, pos, 2, &again, &e_));
    CHECK_NEAR(again, rest, 1e-12);
    CHECK(rest < 0.01);
    /* Chest: the centroid of the torso's vertices; the hand is moved so that
     * its centroid lands there (the hand is far smaller than the chest). */
    double hc[3] = {0}, tc[3] = {0};
    int nh = 0, nt = 0;
    for (int w = 0; w < s.b.nw; w++) {
        const double *p = s.c.mesh.v + 3 * s.b.rep[w];
        if (s.b.part[w] == MIMIC_PART_HAND_R) { for (int k = 0; k < 3; k++) hc[k] += p[k]; nh++; }
        if (s.b.part[w] == MIMIC_PART_TORSO) { for (int k = 0; k < 3; k++) tc[k] += p[k]; nt++; }
    }
    CHECK(nh > 10 && nt > 100);
    for (int i = 0; i < nv; i++)
        if (s.parts.vertex_part[i] == MIMIC_PART_HAND_R)
            for (int k = 0; k < 3; k++) pos[3 * i + k] += (float)(tc[k] / nt - hc[k] / nh);
    CHECK_OK(mimic_eval_penetration(&s.b, pos, 2, &pushed, &e_));
    double hand_share = (double)nh / s.b.nw;
    if (getenv("VERBOSE"))
        fprintf(stderr, "  mrfixit rest penetration %.4f%%, hand in chest %.4f%% (hand %.4f%%)\n",
                100 * rest, 100 * pushed, 100 * hand_share);
    CHECK(pushed - rest > 0.8 * hand_share);
    CHECK(pushed - rest <= hand_share + 0.01);  /* only the hand moved; its wrist may graze */
    free(pos);
    free_body(&s);
}

/* A clip against itself with the identity correspondence: every pair is
 * recalled and precise, distances agree; the jerk ratio is 1. */
TEST(contacts_and_jerk_self) {
    body s;
    if (!load_body(&s, cube2_model("snoutx10k/snoutx10k.iqm"),
                   cube2_model("snoutx10k/punch.md5anim.iqm"))) { CHECK(0); return; }
    mimic_clip *clip = &s.c.clips[s.c.nclips - 1];
    mimic_anim a = {0};
    CHECK_OK(mimic_bake_clip(&s.c, clip, 0, &a, &e_));
    int *id = mimic_calloc((size_t)s.b.nw, sizeof(int));
    for (int i = 0; i < s.b.nw; i++) id[i] = i;
    mimic_contact_stats cs = {0};
    int frames = getenv("MIMIC_ASAN") && a.frames > 12 ? 12 : a.frames;
    for (int f = 0; f < frames; f++) {
        const float *p = a.pos + (size_t)f * 3 * a.nv;
        CHECK_OK(mimic_eval_contacts(&s.b, p, &s.b, p, id, id, 0, &cs, &e_));
    }
    double P, R, F, E;
    mimic_contact_summary(&cs, &P, &R, &F, &E);
    CHECK(cs.source_pairs > 0);
    CHECK_NEAR(cs.source_pairs, cs.target_pairs, 0);
    CHECK_NEAR(F, 1, 1e-12);
    CHECK_NEAR(E, 0, 1e-12);
    /* Brute force on one frame: the grid finds every pair. */
    int *pairs, n;
    const float *p0 = a.pos + (size_t)(frames / 2) * 3 * a.nv;
    CHECK_OK(mimic_eval_contact_pairs(&s.b, p0, 0, &pairs, &n, &e_));
    long brute = 0;
    double r = 0.02 * s.b.height;
    for (int i = 0; i < s.b.nw; i++)
        for (int j = i + 1; j < s.b.nw; j++) {
            if (s.adj[s.b.part[i] * MIMIC_PART_COUNT + s.b.part[j]]) continue;
            const float *x = p0 + 3 * s.b.rep[i], *y = p0 + 3 * s.b.rep[j];
            double d2 = (x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]);
            brute += d2 < r * r;
        }
    CHECK(n == brute);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  punch: %.0f pairs over %d frames, frame %d: %d\n", cs.source_pairs,
                frames, frames / 2, n);
    free(pairs);
    double j = mimic_eval_jerk(&s.b, a.pos, a.frames);
    CHECK(j > 0);
    CHECK_NEAR(j / mimic_eval_jerk(&s.b, a.pos, a.frames), 1, 0);
    CHECK(mimic_eval_jerk(&s.b, a.pos, 3) == -1);
    CHECK_NEAR(mimic_eval_reference_error(&s.b, a.pos, a.pos, a.frames), 0, 0);
    free(id);
    mimic_anim_free(&a);
    free_body(&s);
}

/* The LBS baseline on the same rig is the rig's own skinning, and its joints
 * keep the bone lengths; the carried joints come close. */
TEST(lbs_same_rig) {
    body s;
    if (!load_body(&s, cube2_model("snoutx10k/snoutx10k.iqm"),
                   cube2_model("snoutx10k/punch.md5anim.iqm"))) { CHECK(0); return; }
    const mimic_character *c = &s.c;
    mimic_clip *clip = &s.c.clips[s.c.nclips - 1];
    mimic_nicp reg = {0};
    mimic_nicp_options no = {.nstages = 1, .alpha = {50}, .steps = 1};
    CHECK_OK(mimic_nicp_register(&c->mesh, c->up, &c->skel, &c->mesh, c->up, &c->skel, &no, &reg, &e_));
    mimic_lbs_baseline lbs = {0};
    CHECK_OK(mimic_lbs_baseline_build(&lbs, c, c, &reg, NULL, 0, &e_));
    int m = c->skel.njoints, nv = c->mesh.nv, frames = getenv("MIMIC_ASAN") ? 6 : 24;
    float *out = mimic_calloc(3 * (size_t)nv, sizeof(float)), *ref = mimic_calloc(3 * (size_t)nv, sizeof(float));
    double *g = mimic_calloc((size_t)m * 16, sizeof(double));
    double *jl = mimic_calloc((size_t)frames * 3 * m, sizeof(double)), *jc = mimic_calloc((size_t)frames * 3 * m, sizeof(double));
    double *rest = mimic_calloc(3 * (size_t)m, sizeof(double));
    int *bones = mimic_calloc(2 * (size_t)m, sizeof(int));
    unsigned char *def = mimic_calloc((size_t)m, 1);
    mimic_deforming_joints(c, def);
    for (int j = 0; j < m; j++) memcpy(rest + 3 * j, c->skel.joints[j].pos, 3 * sizeof(double));
    int nb = mimic_eval_bones(&c->skel, def, 0.02 * s.b.height, bones);
    free(def);
    CHECK(nb > 20);
    mimic_joint_carrier car;
    CHECK_OK(mimic_joint_carrier_build(&car, &c->mesh, &c->skin, rest, m, &e_));
    nb = mimic_joint_carrier_filter(&car, bones, nb, 12);
    CHECK(nb >= 14);    /* spine, neck, head, arms, legs, some fingers */
    double worst = 0, h = s.b.height;
    for (int f = 0; f < frames; f++) {
        double t = clip->duration * f / (frames - 1);
        mimic_lbs_baseline_frame(&lbs, clip, t, out, jl + (size_t)f * 3 * m);
        mimic_pose_globals(&c->skel, clip, t, g);
        mimic_skin_positions(c, g, ref);
        for (int i = 0; i < 3 * nv; i++) if (fabs(out[i] - ref[i]) > worst) worst = fabs(out[i] - ref[i]);
        mimic_joint_carrier_apply(&car, out, jc + (size_t)f * 3 * m);
    }
    /* Transferred weights equal the source's where the closest point is the
     * vertex itself; float skinning rounding: 1e-5 h. */
    CHECK(worst < 1e-4 * h);
    double dev = mimic_eval_bone_length_dev(jl, frames, m, rest, bones, nb);
    double carried = mimic_eval_bone_length_dev(jc, frames, m, rest, bones, nb);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  lbs same rig: max vertex error %.2e h, bone dev %.2e, carried %.4f\n",
                worst / h, dev, carried);
    CHECK(dev < 1e-3);      /* bone lengths of a clip of rigid bones; md5 tracks carry float positions */
    CHECK(carried < 0.03);  /* the carrier's floor: 0.025 here (blended finger vertices) */
    free(out), free(ref), free(g), free(jl), free(jc), free(rest), free(bones);
    mimic_joint_carrier_free(&car);
    mimic_lbs_baseline_free(&lbs);
    mimic_nicp_free(&reg);
    free_body(&s);
}

/* A closed cube scaled by 1.1 changes volume by 1.1³ − 1; translated, not at all. */
TEST(volume_of_closed_cube) {
    static const double v[8][3] = {{0,0,0},{1,0,0},{1,1,0},{0,1,0},{0,0,1},{1,0,1},{1,1,1},{0,1,1}};
    static const int q[6][4] = {{0,3,2,1},{4,5,6,7},{0,1,5,4},{1,2,6,5},{2,3,7,6},{3,0,4,7}};
    mimic_mesh m = {0};
    m.nv = 8;
    m.v = mimic_calloc(24, sizeof(double));
    memcpy(m.v, v, sizeof v);
    m.npoly = 6;
    m.poly_start = mimic_calloc(7, sizeof(int));
    m.poly_idx = mimic_calloc(24, sizeof(int));
    for (int p = 0; p < 6; p++) { m.poly_start[p + 1] = 4 * (p + 1); memcpy(m.poly_idx + 4 * p, q[p], sizeof q[p]); }
    m.nsub = 1;
    m.sub = mimic_calloc(1, sizeof(mimic_submesh));
    m.sub[0].vertex_count = 8;
    m.sub[0].poly_count = 6;
    CHECK_OK(mimic_mesh_finish(&m, &e_));
    int part[8] = {0};
    mimic_parts p = {.nv = 8, .vertex_part = part};
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT] = {0};
    for (int k = 0; k < MIMIC_PART_COUNT; k++) adj[k * MIMIC_PART_COUNT + k] = 1;
    mimic_eval_body b;
    CHECK_OK(mimic_eval_body_init(&b, &m, &p, adj, 1, &e_));
    CHECK(b.ncomp == 1);
    CHECK_NEAR(fabs(b.rest_volume[0]), 1, 1e-12);
    float pos[24];
    for (int i = 0; i < 24; i++) pos[i] = (float)(1.1 * v[i / 3][i % 3]);
    CHECK_NEAR(mimic_eval_volume_change(&b, pos), 1.1 * 1.1 * 1.1 - 1, 1e-6);
    for (int i = 0; i < 24; i++) pos[i] = (float)(v[i / 3][i % 3] + 3);
    CHECK_NEAR(mimic_eval_volume_change(&b, pos), 0, 1e-5);
    double pen;
    CHECK_OK(mimic_eval_penetration(&b, NULL, 1, &pen, &e_));
    CHECK(pen == 0);    /* one part: nothing is "another part" */
    mimic_eval_body_free(&b);
    mimic_mesh_free(&m);
}

int main(void) {
    RUN(penetration_rest_and_pushed);
    RUN(contacts_and_jerk_self);
    RUN(lbs_same_rig);
    RUN(volume_of_closed_cube);
    DONE("test_metrics");
}
