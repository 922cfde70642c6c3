/* Orientation-free geometry (src/geometry/orient.c): a character, its
 * reversed copy (every polygon wound the other way), a copy with every other
 * shell reversed and one with every other polygon reversed give the same
 * winding numbers, joints inside, body parts, penetration and retarget. */
#include "check.h"
#include "context/segment.h"
#include "eval/metrics.h"
#include "geometry/winding_number.h"
#include "util/util.h"

enum { ORIGINAL, REVERSED, HALF_SHELLS, ALTERNATE, NVARIANT };
static const char *variant_name[NVARIANT] = {"original", "reversed", "half shells",
                                             "every other polygon"};

/* Polygon p wound the other way around its first corner, so its fan has the
 * same triangles, each reversed. */
static void reverse_poly(mimic_mesh *m, int p)
{
    int *q = m->poly_idx + m->poly_start[p] + 1;
    for (int a = 0, b = m->poly_start[p + 1] - m->poly_start[p] - 2; a < b; a++, b--) {
        int s = q[a];
        q[a] = q[b];
        q[b] = s;
    }
}

static int find_root(int *up, int i)
{
    while (up[i] != i) i = up[i] = up[up[i]];
    return i;
}

/* The polygons of every other shell (connected through welded vertices, in
 * order of first polygon) reversed; returns the number of shells. */
static int reverse_half_shells(mimic_mesh *m)
{
    int *up = mimic_calloc((size_t)m->nwelded, sizeof *up);
    int *id = mimic_calloc((size_t)m->nwelded, sizeof *id);
    for (int i = 0; i < m->nwelded; i++) up[i] = i, id[i] = -1;
    for (int p = 0; p < m->npoly; p++)
        for (int k = m->poly_start[p] + 1; k < m->poly_start[p + 1]; k++) {
            int a = find_root(up, m->weld[m->poly_idx[m->poly_start[p]]]);
            int b = find_root(up, m->weld[m->poly_idx[k]]);
            up[a] = b;
        }
    int nshell = 0;
    for (int p = 0; p < m->npoly; p++) {
        int r = find_root(up, m->weld[m->poly_idx[m->poly_start[p]]]);
        if (id[r] < 0) id[r] = nshell++;
        if (id[r] % 2) reverse_poly(m, p);
    }
    free(up);
    free(id);
    return nshell;
}

/* The triangles as the file winds them (mimic_mesh_finish's fan before it
 * orients them), ntri×3. */
static int *file_fan(const mimic_mesh *m)
{
    int *t = mimic_calloc(3 * (size_t)m->ntri, sizeof *t), k = 0;
    for (int p = 0; p < m->npoly; p++) {
        const int *q = m->poly_idx + m->poly_start[p];
        for (int j = 1; j + 1 < m->poly_start[p + 1] - m->poly_start[p]; j++, k++) {
            t[3 * k] = q[0];
            t[3 * k + 1] = q[j];
            t[3 * k + 2] = q[j + 1];
        }
    }
    return t;
}

typedef struct subject {
    const char *path, *joints, *anim;   /* joints file, .iqm clip: NULL if none */
    int joints_inside, grid_inside;     /* measured on the original */
    double pushed;                      /* penetration with the hand pushed in, measured */
} subject;

static void load_variant(const subject *s, int variant, mimic_character *c)
{
    memset(c, 0, sizeof *c);
    CHECK_OK(mimic_load(s->path, NULL, c, &e_));
    if (s->joints) {
        mimic_up up;
        mimic_skeleton_free(&c->skel);
        mimic_skin_free(&c->skin);
        CHECK_OK(mimic_read_joints(s->joints, &c->skel, &up, &e_));
    }
    if (s->anim) CHECK_OK(mimic_load_iqm_clips(s->anim, &c->skel, &c->clips, &c->nclips, &e_));
    mimic_mesh *m = &c->mesh;
    if (variant == REVERSED || variant == ALTERNATE)
        for (int p = variant == REVERSED ? 0 : 1; p < m->npoly; p += variant == REVERSED ? 1 : 2)
            reverse_poly(m, p);
    if (variant == HALF_SHELLS) reverse_half_shells(m);
    if (variant != ORIGINAL) CHECK_OK(mimic_mesh_finish(m, &e_));
}

/* Winding numbers at the joints and on a 9×9×9 grid over the bounding box
 * (nq = njoints + 729 points into q). */
static double *queries(const mimic_character *c, int *nq)
{
    mimic_mesh_stats st;
    CHECK_OK(mimic_mesh_stats_compute(&c->mesh, &st, &e_));
    int nj = c->skel.njoints;
    *nq = nj + 729;
    double *q = mimic_calloc(3 * (size_t)*nq, sizeof *q);
    for (int j = 0; j < nj; j++) memcpy(q + 3 * j, c->skel.joints[j].pos, 3 * sizeof *q);
    for (int i = 0; i < 729; i++) {
        int g[3] = {i % 9, i / 9 % 9, i / 81};
        for (int k = 0; k < 3; k++)
            q[3 * (nj + i) + k] = st.bbox_min[k] + (st.bbox_max[k] - st.bbox_min[k]) * (g[k] + 0.5) / 9;
    }
    return q;
}

static void check_subject(const subject *s, int retarget)
{
    mimic_character c[NVARIANT];
    for (int v = 0; v < NVARIANT; v++) load_variant(s, v, &c[v]);
    int nq, nj = c[0].skel.njoints;
    double *q = queries(&c[0], &nq), *w[NVARIANT], *wf = mimic_calloc((size_t)nq, sizeof *wf);
    double h = mimic_height(c[0].mesh.v, c[0].mesh.nv, c[0].up);
    for (int v = 0; v < NVARIANT; v++) {
        w[v] = mimic_calloc((size_t)nq, sizeof **w);
        CHECK_OK(mimic_winding_numbers(c[v].mesh.v, c[v].mesh.tri, c[v].mesh.ntri, q, nq, 2, w[v], &e_));
    }
    /* Not vacuous: wound as the file says, the reversed copy is -1 inside. */
    int *fan = file_fan(&c[REVERSED].mesh);
    CHECK_OK(mimic_winding_numbers(c[REVERSED].mesh.v, fan, c[REVERSED].mesh.ntri, q, nq, 2, wf, &e_));
    int inside[NVARIANT] = {0}, grid_inside = 0, negated = 0;
    double dmax = 0;
    for (int i = 0; i < nq; i++) {
        for (int v = 0; v < NVARIANT; v++) {
            if (i < nj) inside[v] += w[v][i] >= 0.5;
            dmax = fmax(dmax, fabs(w[v][i] - w[ORIGINAL][i]));
        }
        grid_inside += i >= nj && w[ORIGINAL][i] >= 0.5;
        negated += w[ORIGINAL][i] >= 0.5 && wf[i] <= -0.5;
    }
    CHECK(inside[ORIGINAL] == s->joints_inside);
    for (int v = 1; v < NVARIANT; v++) CHECK(inside[v] == inside[ORIGINAL]);
    CHECK(dmax < 1e-12);   /* rounding: measured 0, 1.6e-15 on human */
    CHECK(grid_inside == s->grid_inside);
    CHECK(negated == inside[ORIGINAL] + grid_inside);
    free(fan);

    /* Body parts, and the penetration of the rest pose with the right hand
       moved into the chest (its centroid onto the torso's). */
    mimic_parts parts[NVARIANT];
    double pen[NVARIANT];
    mimic_anim a = {0};
    if (c[0].nclips) CHECK_OK(mimic_bake_clip(&c[0], &c[0].clips[0], 0, &a, &e_));
    size_t fs = 3 * (size_t)c[0].mesh.nv;
    for (int v = 0; v < NVARIANT; v++) {
        unsigned char *def = mimic_calloc((size_t)c[v].skel.njoints, 1);
        mimic_deforming_joints(&c[v], def);
        CHECK_OK(mimic_segment(&c[v].mesh, &c[v].skel, def, c[v].up, &parts[v], &e_));
        free(def);
        if (v) CHECK(!memcmp(parts[v].vertex_part, parts[0].vertex_part, (size_t)c[0].mesh.nv * sizeof(int)));
    }
    float *pushed = mimic_calloc(fs, sizeof *pushed);
    double hc[3] = {0}, tc[3] = {0};
    int nh = 0, nt = 0;
    for (int i = 0; i < c[0].mesh.nv; i++) {
        int part = parts[0].vertex_part[i];
        for (int k = 0; k < 3; k++) {
            hc[k] += part == MIMIC_PART_HAND_R ? c[0].mesh.v[3 * i + k] : 0;
            tc[k] += part == MIMIC_PART_TORSO ? c[0].mesh.v[3 * i + k] : 0;
        }
        nh += part == MIMIC_PART_HAND_R;
        nt += part == MIMIC_PART_TORSO;
    }
    CHECK(nh > 0 && nt > 0);
    for (int i = 0; i < c[0].mesh.nv; i++)
        for (int k = 0; k < 3; k++)
            pushed[3 * i + k] = (float)(c[0].mesh.v[3 * i + k] + (parts[0].vertex_part[i] == MIMIC_PART_HAND_R
                                                                  ? tc[k] / (nt ? nt : 1) - hc[k] / (nh ? nh : 1) : 0));
    for (int v = 0; v < NVARIANT; v++) {
        unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
        mimic_eval_body b;
        CHECK_OK(mimic_parts_adjacency(&parts[v], &c[v].mesh, &c[v].skel, 0, adj, &e_));
        CHECK_OK(mimic_eval_body_init(&b, &c[v].mesh, &parts[v], adj, h, &e_));
        CHECK_OK(mimic_eval_penetration(&b, pushed, 2, &pen[v], &e_));
        mimic_eval_body_free(&b);
        if (v) CHECK(pen[v] == pen[0]);
    }
    CHECK_NEAR(pen[0], s->pushed, 0.3 * s->pushed);
    free(pushed);

    /* Retarget onto itself, both sides the variant: 3 frames of the clip. */
    if (retarget) {
        int f[3] = {0, a.frames / 2, a.frames - 1};
        float *in = mimic_calloc(3 * fs, sizeof *in), *out[NVARIANT];
        for (int k = 0; k < 3; k++) memcpy(in + k * fs, a.pos + (size_t)f[k] * fs, fs * sizeof *in);
        for (int v = 0; v < NVARIANT - 1; v++) { /* ALTERNATE: geometry only, for time */
            mimic_retarget *rt = NULL;
            out[v] = mimic_calloc(3 * fs, sizeof **out);
            CHECK_OK(mimic_retarget_create(&rt, &c[v], &c[v], NULL, &e_));
            if (!rt) continue;
            CHECK_OK(mimic_retarget_frames(rt, 3, in, out[v], &e_));
            mimic_retarget_info info;
            mimic_retarget_get_info(rt, &info);
            if (v == 0) CHECK(info.matched >= 4);
            mimic_retarget_destroy(rt);
            double d = 0;
            for (size_t i = 0; i < 3 * fs; i++) d = fmax(d, fabs(out[v][i] - out[0][i]));
            CHECK(d == 0);   /* measured: the same triangles give the same floats */
            if (getenv("VERBOSE"))
                fprintf(stderr, "  %s, %s: %d joints matched, max difference %.3g of the height\n",
                        s->path, variant_name[v], info.matched, d / h);
        }
        for (int v = 0; v < NVARIANT - 1; v++) free(out[v]);
        free(in);
    }
    mimic_anim_free(&a);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  %s: %d of %d joints inside, %d grid points inside, penetration %.4f%%\n",
                s->path, inside[0], nj, grid_inside, 100 * pen[0]);
    for (int v = 0; v < NVARIANT; v++) {
        mimic_parts_free(&parts[v]);
        mimic_character_free(&c[v]);
        free(w[v]);
    }
    free(q);
    free(wf);
}

/* Joints and grid points inside and the pushed hand's penetration, measured
 * on the bind meshes (IK goals and sockets lie outside the cube2 rigs). */
TEST(bcn_epileptic)
{
    check_subject(&(subject){assimp_model("X/BCN_Epileptic.X"), NULL, NULL, 54, 148, 0.08777},
                  !getenv("MIMIC_ASAN"));
}
TEST(mrfixit) { check_subject(&(subject){assimp_model("IQM/mrfixit.iqm"), NULL, NULL, 70, 42, 0.14229}, 1); }
TEST(snoutx10k)
{
    check_subject(&(subject){cube2_model("snoutx10k/snoutx10k.iqm"), NULL,
                             cube2_model("snoutx10k/punch.md5anim.iqm"), 48, 45, 0.09823},
                  !getenv("MIMIC_ASAN"));
}
/* Unrigged: inside/outside and the joints of its joints file. */
TEST(human)
{
    check_subject(&(subject){assimp_model("Collada/human.zae"), "data/human.joints.json", NULL, 50, 55,
                             0.11444}, 0);
}

/* A unit cube with three faces reversed, a tetrahedron wound inward and a
 * flat quad: each shell comes out outward (volumes +1 and +1/6), and the
 * flat quad's triangles are the same whichever way the file winds it. */
static void small_mesh(mimic_mesh *m, int flat_reversed)
{
    static const double v[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1,
                               3, 0, 0, 4, 0, 0, 3, 1, 0, 3, 0, 1,          /* tetrahedron */
                               6, 0, 0, 7, 0, 0, 7, 1, 0, 6, 1, 0};         /* flat quad */
    static const int quad[] = {0, 3, 2, 1, /* bottom, outward */ 4, 7, 6, 5, /* top, reversed */
                               0, 1, 5, 4, 1, 2, 6, 5, /* front, right: outward */
                               2, 6, 7, 3, /* back, reversed */ 0, 3, 7, 4 /* left, reversed */};
    static const int tet[] = {8, 9, 10, 8, 11, 9, 8, 10, 11, 9, 11, 10}; /* all inward */
    memset(m, 0, sizeof *m);
    m->nv = 16;
    m->v = mimic_calloc(48, sizeof *m->v);
    memcpy(m->v, v, sizeof v);
    m->npoly = 11;
    m->poly_start = mimic_calloc(12, sizeof *m->poly_start);
    m->poly_idx = mimic_calloc(40, sizeof *m->poly_idx);
    int k = 0;
    for (int p = 0; p < 11; p++) {
        m->poly_start[p] = k;
        int n = p < 6 || p == 10 ? 4 : 3;
        for (int j = 0; j < n; j++)
            m->poly_idx[k + j] = p < 6 ? quad[4 * p + j] : p < 10 ? tet[3 * (p - 6) + j]
                                 : 12 + (flat_reversed ? (4 - j) % 4 : j);
        k += n;
    }
    m->poly_start[11] = k;
    CHECK_OK(mimic_mesh_finish(m, &e_));
}

TEST(cube_tetrahedron_flat_quad)
{
    mimic_mesh a, b;
    small_mesh(&a, 0);
    small_mesh(&b, 1);
    double vol[2] = {0, 0};
    for (int t = 0; t < a.ntri; t++) {
        const double *p = a.v + 3 * a.tri[3 * t], *q = a.v + 3 * a.tri[3 * t + 1], *r = a.v + 3 * a.tri[3 * t + 2];
        double d = (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) +
                    p[2] * (q[0] * r[1] - q[1] * r[0])) / 6;
        if (a.tri[3 * t] < 8) vol[0] += d;
        else if (a.tri[3 * t] < 12) vol[1] += d;
    }
    CHECK_NEAR(vol[0], 1, 1e-12);
    CHECK_NEAR(vol[1], 1.0 / 6, 1e-12);
    CHECK(a.ntri == 18 && b.ntri == 18);
    int same = 1;
    for (int t = 16; t < 18; t++) {   /* the flat quad's two triangles, either order */
        int found = 0;
        for (int u = 16; u < 18; u++) {
            int x = b.tri[3 * u], y = b.tri[3 * u + 1], z = b.tri[3 * u + 2];
            for (int rot = 0; rot < 3 && !found; rot++) {
                found = a.tri[3 * t] == x && a.tri[3 * t + 1] == y && a.tri[3 * t + 2] == z;
                int w = x;
                x = y, y = z, z = w;
            }
        }
        same &= found;
    }
    CHECK(same);
    mimic_mesh_free(&a);
    mimic_mesh_free(&b);
}

/* A file wound inward (assimp's OFF/Wuson.off): the mesh as read winds
 * outward, so its centre is inside. */
TEST(inward_file)
{
    mimic_character c = {0};
    CHECK_OK(mimic_load(assimp_model("OFF/Wuson.off"), NULL, &c, &e_));
    int *fan = file_fan(&c.mesh);
    mimic_mesh_stats st;
    CHECK_OK(mimic_mesh_stats_compute(&c.mesh, &st, &e_));
    double p[3];
    for (int k = 0; k < 3; k++) p[k] = 0.5 * (st.bbox_min[k] + st.bbox_max[k]);
    double w_file = mimic_winding_number(c.mesh.v, fan, c.mesh.ntri, p);
    CHECK_NEAR(w_file, -1.0466, 1e-4); /* not closed: not quite -1 */
    CHECK_NEAR(mimic_winding_number(c.mesh.v, c.mesh.tri, c.mesh.ntri, p), -w_file, 1e-12);
    free(fan);
    mimic_character_free(&c);
}

int main(void)
{
    RUN(bcn_epileptic);
    RUN(mrfixit);
    RUN(snoutx10k);
    RUN(human);
    RUN(inward_file);
    RUN(cube_tetrahedron_flat_quad);
    DONE("orientation");
}
