/* The Context Graph on mrfixit (source and target alike, then snoutx10k as
 * the target): pruning properties of every kept edge, the rows reproducing
 * the source's Laplacian coordinates under the identity map, the polar
 * rotation. */
#include "check.h"
#include "geometry/bvh.h"
#include "context/graph.h"
#include "geometry/polar.h"
#include "harmonic/singularities.h"
#include "util/util.h"

typedef struct side {
    mimic_character c;
    double *joints;
    unsigned char *def;
    mimic_harmonic_basis basis;
} side;

static int load_side(side *s, const char *path) {
    memset(s, 0, sizeof *s);
    CHECK_OK(mimic_load(path, NULL, &s->c, &e_));
    int m = s->c.skel.njoints;
    if (!m) return 0;
    s->joints = mimic_calloc(3 * (size_t)m, sizeof(double));
    s->def = mimic_calloc((size_t)m, 1);
    for (int j = 0; j < m; j++) memcpy(s->joints + 3 * j, s->c.skel.joints[j].pos, 3 * sizeof(double));
    mimic_deforming_joints(&s->c, s->def);
    mimic_basis_options bo = {.na = getenv("MIMIC_ASAN") ? 128 : 0,
                              .height = mimic_height(s->c.mesh.v, s->c.mesh.nv, s->c.up)};
    mimic_error e = {{0}};
    return mimic_harmonic_basis_build(&s->basis, s->c.mesh.v, s->c.mesh.nv, s->c.mesh.tri,
                                      s->c.mesh.ntri, &bo, &e) == MIMIC_OK;
}

static void free_side(side *s) {
    free(s->joints);
    free(s->def);
    mimic_harmonic_basis_free(&s->basis);
    mimic_character_free(&s->c);
}

static mimic_context_input input(const side *a, const side *b) {
    return (mimic_context_input){
        .src_mesh = &a->c.mesh, .tgt_mesh = &b->c.mesh, .src_calib = a->c.mesh.v,
        .tgt_calib = b->c.mesh.v, .src_skel = &a->c.skel, .tgt_skel = &b->c.skel,
        .src_joints = a->joints, .tgt_joints = b->joints, .src_deforming = a->def,
        .tgt_deforming = b->def, .src_up = a->c.up, .tgt_up = b->c.up, .src_basis = &a->basis,
        .tgt_basis = &b->basis, .points = b->joints, .np = b->c.skel.njoints};
}

/* Every kept edge: parts differ, length within the maximum, the open
 * segment crosses no triangle and leaves both nodes outwards. */
static void check_edges(const mimic_context_graph *g, const side *s, double max_edge) {
    mimic_bvh b = {0};
    CHECK_OK(mimic_bvh_build(&b, s->c.mesh.v, s->c.mesh.nv, s->c.mesh.tri, s->c.mesh.ntri, &e_));
    double h = s->basis.height;
    int same = 0, long_ = 0, cross = 0;
    for (int e = 0; e < g->nedges; e++) {
        int i = g->edges[2 * e], j = g->edges[2 * e + 1];
        const double *p = g->node_pos + 3 * i, *q = g->node_pos + 3 * j;
        same += g->node_part[i] == g->node_part[j];
        double d = sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]));
        long_ += d > max_edge * h;
        cross += mimic_bvh_segment_hits(&b, p, q, 1e-3 * h);
    }
    CHECK(same == 0);
    CHECK(long_ == 0);
    CHECK(cross == 0);
    /* The projection keeps the nodes on the surface. */
    double worst = 0;
    for (int i = 0; i < g->nnodes; i++) {
        double dist;
        mimic_bvh_closest(&b, g->node_pos + 3 * i, 0, NULL, NULL, NULL, &dist);
        if (dist > worst) worst = dist;
    }
    CHECK(worst < 1e-12 * h);   /* rounding: measured 2.4e-16 h (a bar at rounding level, not closer: other CPUs round otherwise) */
    mimic_bvh_free(&b);
}

/* Source = target: the identity map's weights (linear terms x, y, z) make
 * the rows reproduce the source's rest Laplacian coordinates up to rounding
 * (the self-registration puts every node where it was), and the volume rows
 * their own rest coordinates with identity Jacobians exactly. */
TEST(graph_self) {
    side s;
    if (!load_side(&s, assimp_model("IQM/mrfixit.iqm"))) { CHECK(0); return; }
    mimic_context_input in = input(&s, &s);
    mimic_context_graph g;
    CHECK_OK(mimic_context_graph_build(&g, &in, NULL, &e_));
    CHECK(g.nnodes == s.basis.na);
    CHECK(g.nedges > g.nnodes);
    CHECK(g.nr_spatial > g.nnodes / 2);
    CHECK(g.nr_volume > 100);
    CHECK_NEAR(g.T, 1, 1e-12);
    check_edges(&g, &s, 1.0);   /* the default max_edge */
    int nb = g.nb, na = s.basis.na;
    double *W = mimic_calloc((size_t)nb * 3, sizeof(double));
    for (int c = 0; c < 3; c++) W[(na + 1 + c) * 3 + c] = 1;
    float *rest = mimic_calloc(3 * (size_t)s.c.mesh.nv, sizeof(float));
    for (int i = 0; i < 3 * s.c.mesh.nv; i++) rest[i] = (float)s.c.mesh.v[i];
    int np = s.c.skel.njoints;
    double *G = mimic_calloc(9 * (size_t)np, sizeof(double));
    for (int p = 0; p < np; p++) G[9 * p] = G[9 * p + 4] = G[9 * p + 8] = 1;
    double *rs = mimic_calloc(3 * (size_t)g.nr_spatial, sizeof(double));
    double *rv = mimic_calloc(3 * (size_t)g.nr_volume, sizeof(double));
    mimic_context_graph_rhs(&g, rest, G, rs, rv);
    double es = 0, ns = 0, ev = 0;
    for (int r = 0; r < g.nr_spatial; r++)
        for (int c = 0; c < 3; c++) {
            double v = 0;
            for (int k = 0; k < nb; k++) v += g.R_spatial[(size_t)r * nb + k] * W[3 * k + c];
            es += (v - rs[3 * r + c]) * (v - rs[3 * r + c]);
            ns += rs[3 * r + c] * rs[3 * r + c];
        }
    for (int r = 0; r < g.nr_volume; r++)
        for (int c = 0; c < 3; c++) {
            double v = 0;
            for (int k = 0; k < nb; k++) v += g.R_volume[(size_t)r * nb + k] * W[3 * k + c];
            ev = fmax(ev, fabs(v - rv[3 * r + c]));
        }
    if (getenv("VERBOSE"))
        fprintf(stderr, "  self: %d nodes, %d edges, %d spatial rows, %d volume rows, rel. error %.2e, "
                        "volume %.2e, %.2f s\n", g.nnodes, g.nedges, g.nr_spatial, g.nr_volume,
                sqrt(es / ns), ev, g.build_s);
    CHECK(sqrt(es / ns) < 1e-12);   /* rounding: measured 1.0e-14 (1.07e-14 under ASan) */
    CHECK(ev == 0);                 /* measured */
    /* Near edges of the rest pose under the identity map: each row's target
       is the source's offset between the two nodes (T = 1), which the
       target's nodes (the self-registration's) have up to rounding. */
    {
        int cap = 4 * g.nnear;
        double *Kx = mimic_calloc((size_t)cap * nb, sizeof(double)), *y = mimic_calloc(3 * (size_t)cap, sizeof(double));
        int nr = mimic_context_graph_near_rows(&g, rest, 0.3, Kx, y, cap);
        double e = 0, n = 0;
        for (int r = 0; r < nr; r++)
            for (int c = 0; c < 3; c++) {
                double v = 0;
                for (int k = 0; k < nb; k++) v += Kx[(size_t)r * nb + k] * W[3 * k + c];
                e += (v - y[3 * r + c]) * (v - y[3 * r + c]);
                n += y[3 * r + c] * y[3 * r + c];
            }
        if (getenv("VERBOSE")) fprintf(stderr, "  near: %d nodes, %d rows within 0.3 h, rel. error %.2e\n", g.nnear, nr, nr ? sqrt(e / n) : 0);
        CHECK(g.nnear == (s.basis.nc < 1536 ? s.basis.nc : 1536));
        CHECK(nr > 0);
        CHECK(nr > 0 && sqrt(e / n) < 1e-12);   /* measured 2.1e-14 */
        CHECK(mimic_context_graph_near_rows(&g, rest, 1e-6, Kx, y, cap) == 0);
        free(Kx), free(y);
    }
    /* Shorter edges: a subset, all within 0.1 h. */
    mimic_context_options o = {.max_edge = 0.1, .volume_samples = -1};
    mimic_context_graph g2;
    CHECK_OK(mimic_context_graph_build(&g2, &in, &o, &e_));
    CHECK(g2.nedges > 0 && g2.nedges < g.nedges);
    CHECK(g2.nr_volume == 0);
    check_edges(&g2, &s, 0.1);
    mimic_context_graph_free(&g2);
    free(W), free(rest), free(G), free(rs), free(rv);
    mimic_context_graph_free(&g);
    free_side(&s);
}

/* mrfixit → snoutx10k: the same pruning on the source; target nodes on the
 * target's surface; T near 1 (same skeleton, similar heights). */
TEST(graph_cross) {
    side a, b;
    if (!load_side(&a, assimp_model("IQM/mrfixit.iqm")) ||
        !load_side(&b, cube2_model("snoutx10k/snoutx10k.iqm"))) { CHECK(0); return; }
    mimic_context_input in = input(&a, &b);
    mimic_context_graph g;
    CHECK_OK(mimic_context_graph_build(&g, &in, NULL, &e_));
    check_edges(&g, &a, 1.0);
    mimic_bvh bt = {0};
    CHECK_OK(mimic_bvh_build(&bt, b.c.mesh.v, b.c.mesh.nv, b.c.mesh.tri, b.c.mesh.ntri, &e_));
    double worst = 0;
    for (int i = 0; i < g.nnodes; i++) {
        double d;
        mimic_bvh_closest(&bt, g.tnode_pos + 3 * i, 0, NULL, NULL, NULL, &d);
        worst = fmax(worst, d);
    }
    CHECK(worst < 1e-12 * b.basis.height);   /* rounding: measured 2.2e-16 h */
    CHECK_NEAR(g.T, 0.98884, 0.005);         /* measured 0.98884 */
    if (getenv("VERBOSE"))
        fprintf(stderr, "  cross: %d edges, %d rows, T %.4f, %.2f s\n", g.nedges, g.nr_spatial, g.T, g.build_s);
    mimic_bvh_free(&bt);
    mimic_context_graph_free(&g);
    free_side(&a);
    free_side(&b);
}

/* F = R S with R a rotation and S symmetric positive definite. */
TEST(polar) {
    double c = cos(0.7), s = sin(0.7);
    double R[9] = {c, -s, 0, s, c, 0, 0, 0, 1}, S[9] = {2, 0.3, 0, 0.3, 1, 0.1, 0, 0.1, 0.5}, F[9], out[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            F[3 * i + j] = 0;
            for (int k = 0; k < 3; k++) F[3 * i + j] += R[3 * i + k] * S[3 * k + j];
        }
    mimic_polar_rotation(F, out);
    for (int k = 0; k < 9; k++) CHECK_NEAR(out[k], R[k], 1e-12);
    double Z[9] = {0};
    mimic_polar_rotation(Z, out);
    CHECK(out[0] == 1 && out[4] == 1 && out[8] == 1 && out[1] == 0);
    /* A reflection: R times S with its least stretch negated (points in
     * a plane seen mirrored through it). The nearest rotation is R itself
     * (U diag(1, 1, -1) Vᵀ), not the half turn that -F's factor is. */
    double Sm[9] = {2, 0.3, 0, 0.3, 1, 0, 0, 0, -0.01};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            F[3 * i + j] = 0;
            for (int k = 0; k < 3; k++) F[3 * i + j] += R[3 * i + k] * Sm[3 * k + j];
        }
    mimic_polar_rotation(F, out);
    for (int k = 0; k < 9; k++) CHECK_NEAR(out[k], R[k], 1e-12);
}

int main(void) {
    RUN(polar);
    RUN(graph_self);
    RUN(graph_cross);
    DONE("test_graph");
}
