/* The retargeting measurements (src/eval/metrics.h) and the LBS baseline on
 * real characters: penetration of a rest pose and of a mesh pushed through
 * itself, contacts and jerk of a clip against itself, the LBS baseline on
 * the same rig against the rig's own skinning, volumes of a closed mesh;
 * the evidence's target variants (inflation, re-proportioned limbs). */
#include "check.h"
#include "eval/lbs_baseline.h"
#include "eval/metrics.h"
#include "eval/variants.h"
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
    CHECK(rest == 0);   /* measured: no vertex of the rest pose inside another part */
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
    /* measured: the rise is the hand's share exactly (14.23%) */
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
    /* Brute force on the frame with the most pairs (the middle one has none):
     * the grid finds every pair. */
    int *pairs = NULL, n = -1, best = 0;
    for (int f = 0; f < frames; f++) {
        int *pf, nf;
        CHECK_OK(mimic_eval_contact_pairs(&s.b, a.pos + (size_t)f * 3 * a.nv, 0, &pf, &nf, &e_));
        if (nf > n) free(pairs), pairs = pf, n = nf, best = f;
        else free(pf);
    }
    CHECK(n > 0);
    const float *p0 = a.pos + (size_t)best * 3 * a.nv;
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
                frames, best, n);
    free(pairs);
    double j = mimic_eval_jerk(&s.b, a.pos, a.frames);
    CHECK(j > 0);
    CHECK_NEAR(j / mimic_eval_jerk(&s.b, a.pos, a.frames), 1, 0);
    CHECK(mimic_eval_jerk(&s.b, a.pos, 3) == -1);
    CHECK_NEAR(mimic_eval_reference_error(&s.b, a.pos, a.pos, a.frames, NULL), 0, 0);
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
     * vertex itself; float skinning rounding: measured 3.2e-5 h (2.9e-5 h
     * over ASan's 6 frames). */
    CHECK(worst < 4.5e-5 * h);
    double dev = mimic_eval_bone_length_dev(jl, frames, m, rest, bones, nb);
    double carried = mimic_eval_bone_length_dev(jc, frames, m, rest, bones, nb);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  lbs same rig: max vertex error %.2e h, bone dev %.2e, carried %.4f\n",
                worst / h, dev, carried);
    /* bone lengths of a clip of rigid bones; md5 tracks carry float
     * positions: measured 1.87e-6 (1.96e-6 over ASan's 6 frames) */
    CHECK(dev < 2.8e-6);
    CHECK(carried < 0.03);  /* the carrier's floor: measured 0.0249 (blended finger vertices) */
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
    /* the float positions round 1.1: measured 8.65e-8 off */
    CHECK_NEAR(mimic_eval_volume_change(&b, pos), 1.1 * 1.1 * 1.1 - 1, 1.3e-7);
    for (int i = 0; i < 24; i++) pos[i] = (float)(v[i / 3][i % 3] + 3);
    CHECK_NEAR(mimic_eval_volume_change(&b, pos), 0, 1e-12);   /* measured 3.3e-16 */
    double pen;
    CHECK_OK(mimic_eval_penetration(&b, NULL, 1, &pen, &e_));
    CHECK(pen == 0);    /* one part: nothing is "another part" */
    mimic_eval_body_free(&b);
    mimic_mesh_free(&m);
}

/* Inflation by 3% of the height: every vertex with a normal moves by exactly
 * 0.03·h, along its welded area-weighted normal (outward: the moved vertex
 * lies on the normal's side of its incident triangles' plane), and copies of
 * one welded vertex stay together. */
TEST(inflate_moves_along_normals) {
    mimic_character c = {0}, o = {0};
    const char *path = cube2_model("snoutx10k/snoutx10k.iqm");
    CHECK_OK(mimic_load(path, NULL, &c, &e_));
    CHECK_OK(mimic_load(path, NULL, &o, &e_));
    double h = mimic_height(o.mesh.v, o.mesh.nv, o.up);
    CHECK_OK(mimic_variant_inflate(&c, 0.03, &e_));
    int moved = 0, exact = 0, apart = 0, outward = 0;
    double *first = mimic_calloc(3 * (size_t)o.mesh.nwelded, sizeof(double));
    unsigned char *seen = mimic_calloc((size_t)o.mesh.nwelded, 1);
    for (int i = 0; i < o.mesh.nv; i++) {
        double d[3], l = 0;
        for (int k = 0; k < 3; k++) d[k] = c.mesh.v[3 * i + k] - o.mesh.v[3 * i + k], l += d[k] * d[k];
        l = sqrt(l);
        moved += l > 0;
        exact += fabs(l - 0.03 * h) < 1e-9 * h;
        int w = o.mesh.weld[i];
        if (!seen[w]) seen[w] = 1, memcpy(first + 3 * w, c.mesh.v + 3 * i, 3 * sizeof(double));
        else apart += memcmp(first + 3 * w, c.mesh.v + 3 * i, 3 * sizeof(double)) != 0;
    }
    for (int t = 0; t < o.mesh.ntri; t++) {
        const int *f = o.mesh.tri + 3 * t;
        const double *a = o.mesh.v + 3 * f[0], *b = o.mesh.v + 3 * f[1], *e = o.mesh.v + 3 * f[2];
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {e[0] - a[0], e[1] - a[1], e[2] - a[2]};
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
        double s = 0;
        for (int k = 0; k < 3; k++) s += n[k] * (c.mesh.v[3 * f[0] + k] - a[k]);
        outward += s > 0;
    }
    CHECK(moved == o.mesh.nv);
    CHECK(exact == o.mesh.nv);
    CHECK(apart == 0);
    /* a corner's area-weighted normal can lean away from a sliver's plane,
     * but on a body surface almost every corner moves out of it */
    CHECK(outward > 0.985 * o.mesh.ntri);   /* measured 3483 of 3520 (37 not; the bar 52) */
    free(first);
    free(seen);
    mimic_character_free(&c);
    mimic_character_free(&o);
}

static double bone_len(const mimic_skeleton *s, int j) {
    const double *a = s->joints[j].pos, *b = s->joints[s->joints[j].parent].pos;
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* Legs 1.2, arms 0.85 on snoutx10k (whose hand hangs off an IK chain) and
 * BCN_Epileptic: the leg and arm bones below the limb roots change length by
 * exactly the factors, the hips and shoulders do not move, the hand joint
 * follows the shortened forearm, the re-skinned bind mesh keeps its welding
 * and topology, and the new rig's bind pose reproduces it; factors 1 change
 * nothing. */
TEST(proportions_scale_limbs) {
    const char *paths[2] = {cube2_model("snoutx10k/snoutx10k.iqm"), assimp_model("X/BCN_Epileptic.X")};
    const char *shin[2] = {"Shin.L", "B_Knee_Left"}, *thigh[2] = {"Thigh.L", "B_Hip_Left"};
    const char *fore[2] = {"LowerArm.R", "B_ForeArm_Right"}, *upper[2] = {"UpperArm.R", "B_UpperArm_Right"};
    const char *hand[2] = {"HandGoal.R", "B_Hand_Right"}, *wrist[2] = {"Hand.R", "B_Hand_Right"};
    for (int ci = 0; ci < 2; ci++) {
        mimic_character c = {0}, o = {0};
        CHECK_OK(mimic_load(paths[ci], NULL, &c, &e_));
        CHECK_OK(mimic_load(paths[ci], NULL, &o, &e_));
        mimic_proportions p = {0}, one = {0};
        CHECK_OK(mimic_proportions_init(&one, &o.skel, o.up, 1, 1, &e_));
        int n = o.skel.njoints;
        double *G = mimic_calloc(16 * (size_t)n, sizeof(double)), *Gn = mimic_calloc(16 * (size_t)n, sizeof(double));
        mimic_pose_globals(&o.skel, NULL, 0, G);
        mimic_proportions_globals(&one, G, Gn);
        double dmax = 0;
        for (int k = 0; k < 16 * n; k++) dmax = fmax(dmax, fabs(G[k] - Gn[k]));
        CHECK(dmax == 0);
        CHECK_OK(mimic_proportions_init(&p, &o.skel, o.up, 1.2, 0.85, &e_));
        CHECK_OK(mimic_proportions_apply(&p, &c, &e_));
        int js = mimic_skeleton_find(&o.skel, shin[ci]), jt = mimic_skeleton_find(&o.skel, thigh[ci]);
        int jf = mimic_skeleton_find(&o.skel, fore[ci]), ju = mimic_skeleton_find(&o.skel, upper[ci]);
        int jh = mimic_skeleton_find(&o.skel, hand[ci]), jw = mimic_skeleton_find(&o.skel, wrist[ci]);
        CHECK(js >= 0 && jt >= 0 && jf >= 0 && ju >= 0 && jh >= 0 && jw >= 0);
        if (js < 0 || jt < 0 || jf < 0 || ju < 0 || jh < 0 || jw < 0) return;
        /* double rounding: measured 2.2e-16 */
        CHECK_NEAR(bone_len(&c.skel, js) / bone_len(&o.skel, js), 1.2, 1e-13);
        CHECK_NEAR(bone_len(&c.skel, jf) / bone_len(&o.skel, jf), 0.85, 1e-13);
        for (int k = 0; k < 3; k++) {   /* measured: the roots exact, the hand 2.2e-16 off */
            CHECK_NEAR(c.skel.joints[jt].pos[k], o.skel.joints[jt].pos[k], 0);
            CHECK_NEAR(c.skel.joints[ju].pos[k], o.skel.joints[ju].pos[k], 0);
            /* the skinned hand stays at the wrist, 0.85 of the way along the arm */
            CHECK_NEAR(c.skel.joints[jh].pos[k] - c.skel.joints[jw].pos[k],
                       0.85 * (o.skel.joints[jh].pos[k] - o.skel.joints[jw].pos[k]), 1e-13);
        }
        mimic_mesh_stats so, sc;
        CHECK_OK(mimic_mesh_stats_compute(&o.mesh, &so, &e_));
        mimic_mesh m2 = {0};
        CHECK_OK(mimic_mesh_copy(&m2, &c.mesh, &e_));
        CHECK_OK(mimic_mesh_finish(&m2, &e_));   /* welded again from the new positions */
        CHECK_OK(mimic_mesh_stats_compute(&m2, &sc, &e_));
        CHECK(m2.nwelded == o.mesh.nwelded);
        CHECK(sc.components == so.components);
        CHECK(sc.boundary_edges == so.boundary_edges);
        CHECK(sc.nonmanifold_edges == so.nonmanifold_edges);
        /* the legs grew: the height along the up axis grows by the leg share,
         * measured 7.19% (snoutx10k) and 9.57% (BCN_Epileptic) */
        static const double grown[2] = {1.0719, 1.0957};
        double ho = mimic_height(o.mesh.v, o.mesh.nv, o.up), hc = mimic_height(c.mesh.v, c.mesh.nv, c.up);
        CHECK_NEAR(hc / ho, grown[ci], 0.02);
        /* the new rig's bind pose gives back its bind mesh */
        float *pos = mimic_calloc(3 * (size_t)c.mesh.nv, sizeof(float));
        for (int j = 0; j < n; j++) memcpy(G + 16 * j, c.skel.joints[j].bind_global, 16 * sizeof(double));
        mimic_skin_positions(&c, G, pos);
        double e = 0;
        for (int i = 0; i < 3 * c.mesh.nv; i++) e = fmax(e, fabs(pos[i] - c.mesh.v[i]));
        CHECK(e < 4e-8 * hc);   /* float skinning: measured 2.8e-8 (snoutx10k), 0 */
        /* and its rest pose (from rest_local) is that bind pose */
        mimic_pose_globals(&c.skel, NULL, 0, Gn);
        dmax = 0;
        for (int k = 0; k < 16 * n; k++) dmax = fmax(dmax, fabs(G[k] - Gn[k]));
        CHECK(dmax < 1e-13 * hc);   /* double rounding: measured 3.4e-16 */
        free(pos);
        free(G);
        free(Gn);
        mimic_mesh_free(&m2);
        mimic_proportions_free(&p);
        mimic_proportions_free(&one);
        mimic_character_free(&c);
        mimic_character_free(&o);
    }
}

int main(void) {
    RUN(penetration_rest_and_pushed);
    RUN(contacts_and_jerk_self);
    RUN(lbs_same_rig);
    RUN(volume_of_closed_cube);
    RUN(inflate_moves_along_normals);
    RUN(proportions_scale_limbs);
    DONE("test_metrics");
}
