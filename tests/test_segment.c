/* Body-part segmentation on real characters and on a synthetic case where
 * the nearest bone is the wrong one. */
#include "check.h"
#include "context/segment.h"
#include "util/util.h"

static double dist3(const double *a, const double *b) {
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* Raw vertex nearest to p. */
static int nearest_vertex(const mimic_mesh *m, const double p[3]) {
    int best = 0;
    for (int i = 1; i < m->nv; i++)
        if (dist3(m->v + 3 * i, p) < dist3(m->v + 3 * best, p)) best = i;
    return best;
}

/* Segments a rigged character; checks coverage, sides and the hands.
 * hand_l/hand_r: joint names; lat: the expected lateral axis. */
static void check_character(const char *path, const char *hand_l, const char *hand_r, int lat,
                            const char *finger_l) {
    mimic_character c = { 0 };
    CHECK_OK(mimic_load(path, NULL, &c, &e_));
    if (c.skel.njoints == 0) return;
    unsigned char *def = mimic_calloc((size_t)c.skel.njoints, 1);
    mimic_deforming_joints(&c, def);
    mimic_parts p = { 0 };
    CHECK_OK(mimic_segment(&c.mesh, &c.skel, def, c.up, &p, &e_));
    CHECK(p.from_names == 1);
    CHECK(p.lateral_axis == lat);
    int total = 0, bad = 0;
    for (int k = 0; k < MIMIC_PART_COUNT; k++) {
        CHECK(p.counts[k] > 0);
        total += p.counts[k];
    }
    for (int i = 0; i < c.mesh.nv; i++) bad += p.vertex_part[i] < 0 || p.vertex_part[i] >= MIMIC_PART_COUNT;
    CHECK(total == c.mesh.nv);
    CHECK(bad == 0);
    /* Hands on their joints' sides of the root, opposite to each other. */
    int jl = mimic_skeleton_find(&c.skel, hand_l), jr = mimic_skeleton_find(&c.skel, hand_r);
    CHECK(jl >= 0 && jr >= 0);
    if (jl < 0 || jr < 0) goto done;
    double root = c.skel.joints[0].pos[lat], cl = 0, cr = 0;
    for (int i = 0; i < c.mesh.nv; i++) {
        if (p.vertex_part[i] == MIMIC_PART_HAND_L) cl += c.mesh.v[3 * i + lat];
        if (p.vertex_part[i] == MIMIC_PART_HAND_R) cr += c.mesh.v[3 * i + lat];
    }
    cl = cl / p.counts[MIMIC_PART_HAND_L] - root;
    cr = cr / p.counts[MIMIC_PART_HAND_R] - root;
    double sl = c.skel.joints[jl].pos[lat] - root;
    CHECK(cl * sl > 0);
    CHECK(cr * sl < 0);
    /* Every hand vertex lies on its side; the vertex nearest a finger joint
     * and the one nearest the hand joint are hand vertices. */
    int wrong = 0;
    for (int i = 0; i < c.mesh.nv; i++)
        if ((p.vertex_part[i] == MIMIC_PART_HAND_L && (c.mesh.v[3 * i + lat] - root) * sl <= 0) ||
            (p.vertex_part[i] == MIMIC_PART_HAND_R && (c.mesh.v[3 * i + lat] - root) * sl >= 0))
            wrong++;
    CHECK(wrong == 0);
    int jf = mimic_skeleton_find(&c.skel, finger_l);
    CHECK(jf >= 0);
    if (jf >= 0) CHECK(p.vertex_part[nearest_vertex(&c.mesh, c.skel.joints[jf].pos)] == MIMIC_PART_HAND_L);
    CHECK(p.vertex_part[nearest_vertex(&c.mesh, c.skel.joints[jl].pos)] == MIMIC_PART_HAND_L);
    CHECK(p.vertex_part[nearest_vertex(&c.mesh, c.skel.joints[jr].pos)] == MIMIC_PART_HAND_R);

    /* Adjacency: chains touch, far limbs do not. */
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    CHECK_OK(mimic_parts_adjacency(&p, &c.mesh, &c.skel, 0, adj, &e_));
#define ADJ(a, b) adj[(a) * MIMIC_PART_COUNT + (b)]
    CHECK(ADJ(MIMIC_PART_THIGH_L, MIMIC_PART_SHIN_L) && ADJ(MIMIC_PART_SHIN_L, MIMIC_PART_THIGH_L));
    CHECK(ADJ(MIMIC_PART_FOREARM_R, MIMIC_PART_HAND_R));
    CHECK(ADJ(MIMIC_PART_TORSO, MIMIC_PART_HEAD));
    CHECK(!ADJ(MIMIC_PART_HAND_L, MIMIC_PART_HAND_R));
    CHECK(!ADJ(MIMIC_PART_HAND_L, MIMIC_PART_FOOT_L));
    CHECK(!ADJ(MIMIC_PART_HEAD, MIMIC_PART_FOOT_R));
    for (int a = 0; a < MIMIC_PART_COUNT; a++)
        for (int b = 0; b < MIMIC_PART_COUNT; b++) CHECK(ADJ(a, b) == ADJ(b, a));
#undef ADJ
    /* The PLY reads back: same vertices and polygons; its part column. */
    char out[512];
    snprintf(out, sizeof out, "%s/parts.ply", test_tmpdir());
    CHECK_OK(mimic_parts_write_ply(out, &c.mesh, &p, &e_));
    mimic_mesh back = { 0 };
    CHECK_OK(mimic_read_ply(out, &back, &e_));
    CHECK(back.nv == c.mesh.nv && back.npoly == c.mesh.npoly);
    unsigned char *buf = NULL;
    size_t len = 0;
    CHECK_OK(mimic_read_file(out, 1 << 26, 0, &buf, &len, &e_));
    if (buf) {
        const char *end = strstr((const char *)buf, "end_header\n");
        CHECK(end != NULL);
        size_t off = end ? (size_t)(end - (const char *)buf) + 11 : len;
        int same = off + 19 * (size_t)c.mesh.nv <= len;
        for (int i = 0; same && i < c.mesh.nv; i++) {
            const unsigned char *r = buf + off + 19 * (size_t)i;
            int part = (int)(r[15] | r[16] << 8 | r[17] << 16 | (unsigned)r[18] << 24);
            same = part == p.vertex_part[i] && !memcmp(r + 12, mimic_part_colors[part], 3);
        }
        CHECK(same);
    }
    free(buf);
    mimic_mesh_free(&back);
    if (getenv("VERBOSE")) {
        fprintf(stderr, "%s:", path);
        for (int k = 0; k < MIMIC_PART_COUNT; k++) fprintf(stderr, " %s=%d", mimic_part_name(k), p.counts[k]);
        fprintf(stderr, "\n");
    }
done:
    free(def);
    mimic_parts_free(&p);
    mimic_character_free(&c);
}

TEST(test_bcn_epileptic) {
    check_character(assimp_model("X/BCN_Epileptic.X"), "B_Hand_Left", "B_Hand_Right", 0,
                    "B_Finger2_Left");
}
TEST(test_mrfixit) {
    check_character(assimp_model("IQM/mrfixit.iqm"), "HandGoal.L", "HandGoal.R", 1, "Finger2.L");
}
TEST(test_snoutx10k) {
    check_character(cube2_model("snoutx10k/snoutx10k.iqm"), "HandGoal.L", "HandGoal.R", 1,
                    "Finger2.L");
}

/* Names: sides and kinds across naming conventions; ambiguous "arm"/"leg"
 * resolved by the parent. */
TEST(test_joint_names) {
    static const char *names[] = { "mixamorig:Hips", "mixamorig:Spine", "mixamorig:LeftShoulder",
        "mixamorig:LeftArm", "mixamorig:LeftForeArm", "mixamorig:LeftHand", "mixamorig:LeftHandIndex1",
        "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:LeftFoot", "mixamorig:Neck",
        "mixamorig:Head", "rShldr", "rForeArm", "rHand", "Bip01 R Thigh", "Bip01 R Calf", "Bip01 R Toe0" };
    static const int parent[] = { -1, 0, 1, 2, 3, 4, 5, 0, 7, 8, 1, 10, 1, 12, 13, 0, 15, 16 };
    static const int expect[] = { MIMIC_PART_TORSO, MIMIC_PART_TORSO, MIMIC_PART_TORSO,
        MIMIC_PART_UPPER_ARM_L, MIMIC_PART_FOREARM_L, MIMIC_PART_HAND_L, MIMIC_PART_HAND_L,
        MIMIC_PART_THIGH_L, MIMIC_PART_SHIN_L, MIMIC_PART_FOOT_L, MIMIC_PART_HEAD, MIMIC_PART_HEAD,
        MIMIC_PART_UPPER_ARM_R, MIMIC_PART_FOREARM_R, MIMIC_PART_HAND_R, MIMIC_PART_THIGH_R,
        MIMIC_PART_SHIN_R, MIMIC_PART_FOOT_R };
    enum { N = sizeof parent / sizeof parent[0] };
    mimic_joint j[N];
    memset(j, 0, sizeof j);
    for (int i = 0; i < N; i++) {
        snprintf(j[i].name, sizeof j[i].name, "%s", names[i]);
        j[i].parent = parent[i];
        j[i].pos[0] = (i % 2 ? 1 : -1) * 0.1 * i;   /* sides come from the names here */
        j[i].pos[1] = 1.0 - 0.05 * i;
    }
    mimic_skeleton s = { N, j };
    int jp[N];
    CHECK(mimic_joint_parts(&s, MIMIC_UP_Y, 0, jp) == 1);
    for (int i = 0; i < N; i++) {
        if (jp[i] != expect[i]) fprintf(stderr, "  %s -> %s\n", names[i], mimic_part_name(jp[i]));
        CHECK(jp[i] == expect[i]);
    }
}

/* The fallback without names: topology and geometry alone reproduce the
 * named parts of most joints of BCN_Epileptic (54 joints). */
TEST(test_geometric_fallback) {
    mimic_character c = { 0 };
    CHECK_OK(mimic_load(assimp_model("X/BCN_Epileptic.X"), NULL, &c, &e_));
    int n = c.skel.njoints;
    if (n == 0) return;
    int *named = mimic_calloc((size_t)n, sizeof(int)), *geo = mimic_calloc((size_t)n, sizeof(int));
    CHECK(mimic_joint_parts(&c.skel, c.up, 0, named) == 1);
    CHECK(mimic_joint_parts(&c.skel, c.up, 1, geo) == 0);
    int agree = 0;
    for (int j = 0; j < n; j++) {
        agree += named[j] == geo[j];
        if (named[j] != geo[j] && getenv("VERBOSE"))
            fprintf(stderr, "  %s: named %s, geometric %s\n", c.skel.joints[j].name,
                    mimic_part_name(named[j]), mimic_part_name(geo[j]));
    }
    if (getenv("VERBOSE")) fprintf(stderr, "fallback agrees on %d of %d joints\n", agree, n);
    CHECK(agree >= (int)(0.9 * n));
    /* Both hands and feet found, on the right sides. */
    CHECK(geo[mimic_skeleton_find(&c.skel, "B_Hand_Left")] == MIMIC_PART_HAND_L);
    CHECK(geo[mimic_skeleton_find(&c.skel, "B_Hand_Right")] == MIMIC_PART_HAND_R);
    CHECK(geo[mimic_skeleton_find(&c.skel, "B_Ankle_Left")] == MIMIC_PART_FOOT_L);
    CHECK(geo[mimic_skeleton_find(&c.skel, "B_Ankle_Right")] == MIMIC_PART_FOOT_R);
    free(named);
    free(geo);
    mimic_character_free(&c);
}

/* Adds an open cylinder (axis along y from y0 to y1, centre cx) as quads. */
static void add_cylinder(double *v, int *ps, int *pi, int *nv, int *np, double cx, double r,
                         double y0, double y1) {
    enum { SEG = 24, RINGS = 9 };
    int base = *nv;
    for (int k = 0; k < RINGS; k++)
        for (int s = 0; s < SEG; s++) {
            double a = 2 * M_PI * s / SEG;
            v[3 * *nv] = cx + r * cos(a); v[3 * *nv + 1] = y0 + (y1 - y0) * k / (RINGS - 1); v[3 * *nv + 2] = r * sin(a);
            (*nv)++;
        }
    for (int k = 0; k + 1 < RINGS; k++)
        for (int s = 0; s < SEG; s++) {
            int a = base + k * SEG + s, b = base + k * SEG + (s + 1) % SEG;
            int idx[4] = { a, a + SEG, b + SEG, b };
            memcpy(pi + ps[*np], idx, sizeof idx);
            ps[*np + 1] = ps[*np] + 4;
            (*np)++;
        }
}

/* A thick limb beside a thin, longer one 0.05 away: the thick one's inner
 * side is nearer the thin bone (0.3) than its own (0.8), but cannot see it. */
TEST(test_touching_limbs) {
    mimic_mesh m = { 0 };
    m.v = mimic_calloc(2 * 9 * 24 * 3, sizeof(double));
    m.poly_start = mimic_calloc(2 * 8 * 24 + 1, sizeof(int));
    m.poly_idx = mimic_calloc(2 * 8 * 24 * 4, sizeof(int));
    int nv = 0, np = 0;
    add_cylinder(m.v, m.poly_start, m.poly_idx, &nv, &np, -1.0, 0.8, 0, 2);
    add_cylinder(m.v, m.poly_start, m.poly_idx, &nv, &np, 0.1, 0.15, -0.5, 2.5);
    m.nv = nv; m.npoly = np;
    m.nsub = 1;
    m.sub = mimic_calloc(1, sizeof *m.sub);
    m.sub[0].vertex_count = nv; m.sub[0].poly_count = np;
    CHECK_OK(mimic_mesh_finish(&m, &e_));
    mimic_joint j[4];
    memset(j, 0, sizeof j);
    double pos[4][3] = { { -1, 0, 0 }, { -1, 2, 0 }, { 0.1, -0.5, 0 }, { 0.1, 2.5, 0 } };
    int parent[4] = { -1, 0, -1, 2 };
    for (int i = 0; i < 4; i++) {
        snprintf(j[i].name, sizeof j[i].name, "bone%d", i);
        j[i].parent = parent[i];
        memcpy(j[i].pos, pos[i], sizeof pos[i]);
    }
    mimic_skeleton s = { 4, j };
    mimic_parts p = { 0 };
    CHECK_OK(mimic_segment(&m, &s, NULL, MIMIC_UP_Y, &p, &e_));
    int wrong = 0, near_thin = 0;
    for (int i = 0; i < m.nv; i++) {
        int thick = i < 9 * 24;
        int owner_thick = p.vertex_joint[i] <= 1;
        wrong += thick != owner_thick;
        near_thin += thick && m.v[3 * i] > -0.5;   /* inner side of the thick limb */
    }
    CHECK(near_thin > 0);
    CHECK(wrong == 0);
    mimic_parts_free(&p);
    mimic_mesh_free(&m);
}

int main(void) {
    RUN(test_joint_names);
    RUN(test_touching_limbs);
    RUN(test_geometric_fallback);
    RUN(test_bcn_epileptic);
    RUN(test_mrfixit);
    RUN(test_snoutx10k);
    DONE("test_segment");
}
