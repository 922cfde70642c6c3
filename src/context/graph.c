/* The Context Graph's rows and right-hand sides; see graph.h. */
#include "context/graph.h"
#include "geometry/polar.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "geometry/bvh.h"
#include "geometry/farthest_point.h"
#include "util/util.h"

/* Near edges fade in over the last NEAR_FADE of their length and while the
 * cosine between the edge and either node's normal rises from 0 to
 * NEAR_FACING. */
#define NEAR_FADE 0.25
#define NEAR_FACING 0.2

/* No length pruning in practice (1 h): on the evidence (docs/evidence.md,
 * weights 30–200) the long edges lowered both penetration and reference error,
 * see add_context in src/synthesis/retarget.c for the measurements:
 * MIMIC_DEFAULT_GRAPH_MAX_EDGE. */
#define GRAPH_DEFAULT_VOLUME_SAMPLES 256
/* The registration runs on meshes simplified to this many welded vertices
 * when larger (src/context/nicp.c): its cost grows faster than the vertex
 * count, and the graph reads it at a few thousand points. */
#define GRAPH_NICP_COARSE 2000

void mimic_context_graph_free(mimic_context_graph *g)
{
    free(g->node_tri);
    free(g->node_bary);
    free(g->node_pos);
    free(g->node_part);
    free(g->tnode_pos);
    free(g->edges);
    free(g->adj_start);
    free(g->adj);
    free(g->row_node);
    free(g->R_spatial);
    free(g->R_volume);
    free(g->vol_delta);
    free(g->vol_point);
    free(g->scratch);
    free(g->tgt_part);
    free(g->near_tri);
    free(g->near_bary);
    free(g->near_part);
    free(g->near_K);
    free(g->near_p);
    free(g->near_n);
    memset(g, 0, sizeof *g);
}

/* A copy of s with joint positions (and bind translations) from pos. */
static mimic_result posed_skeleton(const mimic_skeleton *s, const double *pos, mimic_skeleton *out,
                                   mimic_error *err)
{
    out->njoints = s->njoints;
    out->joints = mimic_calloc((size_t)s->njoints + 1, sizeof(mimic_joint));
    if (!out->joints) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    memcpy(out->joints, s->joints, (size_t)s->njoints * sizeof(mimic_joint));
    for (int j = 0; j < s->njoints; j++) {
        mimic_joint *J = &out->joints[j];
        memcpy(J->pos, pos + 3 * j, 3 * sizeof(double));
        J->bind_global[3] = pos[3 * j];
        J->bind_global[7] = pos[3 * j + 1];
        J->bind_global[11] = pos[3 * j + 2];
        if (!mimic_mat4_invert(J->inv_bind, J->bind_global)) mimic_mat4_identity(J->inv_bind);
    }
    return MIMIC_OK;
}

static double joint_extent(const double *J, int m, mimic_up up)
{
    int a = mimic_up_axis(up);
    double lo = INFINITY, hi = -INFINITY;
    for (int j = 0; j < m; j++) {
        if (J[3 * j + a] < lo) lo = J[3 * j + a];
        if (J[3 * j + a] > hi) hi = J[3 * j + a];
    }
    return m ? hi - lo : 0;
}

static void tri_normal(const mimic_mesh *m, const double *v, int t, double n[3])
{
    const double *a = v + 3 * m->tri[3 * t], *b = v + 3 * m->tri[3 * t + 1], *c = v + 3 * m->tri[3 * t + 2];
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

/* Uniform Laplacian rows of points x (n×3 model units of basis b): for each
 * node i with neighbours nbr[start[i]..start[i+1]), K(x_i) − mean K(x_j). */
static void laplacian_rows(const mimic_harmonic_basis *b, const double *x, int n, const int *start,
                           const int *nbr, const int *row_node, int nr, double *R, double *tmp)
{
    (void)n;
    for (int r = 0; r < nr; r++) {
        int i = row_node[r];
        double *row = R + (size_t)r * b->nb, xn[3];
        mimic_harmonic_normalize(b, x + 3 * i, xn);
        mimic_mfs_values(b->q, b->na, xn, row);
        int deg = start[i + 1] - start[i];
        for (int k = start[i]; k < start[i + 1]; k++) {
            mimic_harmonic_normalize(b, x + 3 * nbr[k], xn);
            mimic_mfs_values(b->q, b->na, xn, tmp);
            for (int c = 0; c < b->nb; c++) row[c] -= tmp[c] / deg;
        }
    }
}

/* CSR from an edge list (ne×2) over n nodes; rows for nodes of degree > 0. */
static mimic_result csr(const int *edges, int ne, int n, int **start, int **nbr, int **row_node,
                        int *nr, mimic_error *err)
{
    *start = mimic_calloc((size_t)n + 1, sizeof(int));
    *nbr = mimic_calloc(2 * (size_t)ne + 1, sizeof(int));
    *row_node = mimic_calloc((size_t)n + 1, sizeof(int));
    int *fill = mimic_calloc((size_t)n + 1, sizeof(int));
    if (!*start || !*nbr || !*row_node || !fill) {
        free(fill);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int e = 0; e < ne; e++) {
        (*start)[edges[2 * e] + 1]++;
        (*start)[edges[2 * e + 1] + 1]++;
    }
    for (int i = 0; i < n; i++) (*start)[i + 1] += (*start)[i];
    for (int e = 0; e < ne; e++) {
        int a = edges[2 * e], b = edges[2 * e + 1];
        (*nbr)[(*start)[a] + fill[a]++] = b;
        (*nbr)[(*start)[b] + fill[b]++] = a;
    }
    free(fill);
    *nr = 0;
    for (int i = 0; i < n; i++)
        if ((*start)[i + 1] > (*start)[i]) (*row_node)[(*nr)++] = i;
    return MIMIC_OK;
}

#define GRAPH_NEAR_NODES 1536

/* The near-edge nodes (see graph.h): source collocation vertices, each on
 * one of its triangles, mapped to the target through the registration. */
static mimic_result near_nodes(mimic_context_graph *g, const mimic_context_input *in,
                               const mimic_parts *sp, const mimic_nicp *reg, mimic_error *err)
{
    const mimic_mesh *sm = in->src_mesh;
    const mimic_harmonic_basis *sb = in->src_basis, *tb = in->tgt_basis;
    int n = sb->nc < GRAPH_NEAR_NODES ? sb->nc : GRAPH_NEAR_NODES;
    int *vtri = mimic_calloc((size_t)sm->nv, sizeof(int));
    g->near_tri = mimic_calloc((size_t)n + 1, sizeof(int));
    g->near_bary = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    g->near_part = mimic_calloc((size_t)n + 1, sizeof(int));
    g->near_K = mimic_calloc((size_t)n * tb->nb + 1, sizeof(double));
    g->near_p = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    g->near_n = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    if (!vtri || !g->near_tri || !g->near_bary || !g->near_part || !g->near_K || !g->near_p ||
        !g->near_n) {
        free(vtri);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int i = 0; i < sm->nv; i++) vtri[i] = -1;
    for (int t = 0; t < sm->ntri; t++)
        for (int k = 0; k < 3; k++)
            if (vtri[sm->tri[3 * t + k]] < 0) vtri[sm->tri[3 * t + k]] = t;
    int m = 0;
    for (int i = 0; i < n; i++) {
        int v = sb->coll[i], t = vtri[v];
        if (t < 0) continue;   /* a vertex on no triangle */
        double bary[3] = {0, 0, 0}, tp[3], tbary[3], x[3];
        for (int k = 0; k < 3; k++) bary[k] = sm->tri[3 * t + k] == v;
        int tt;
        mimic_nicp_map_point(reg, t, bary, &tt, tbary, tp);
        g->near_tri[m] = t;
        memcpy(g->near_bary + 3 * m, bary, sizeof bary);
        g->near_part[m] = sp->vertex_part[v];
        mimic_harmonic_normalize(tb, tp, x);
        mimic_mfs_values(tb->q, tb->na, x, g->near_K + (size_t)m * tb->nb);
        m++;
    }
    g->nnear = m;
    free(vtri);
    return MIMIC_OK;
}

static mimic_result spatial_graph(mimic_context_graph *g, const mimic_context_input *in,
                                  const mimic_context_options *opt, const mimic_parts *sp,
                                  const mimic_nicp *reg, mimic_error *err)
{
    const mimic_mesh *sm = in->src_mesh;
    const mimic_harmonic_basis *sb = in->src_basis, *tb = in->tgt_basis;
    int n = sb->na;
    mimic_bvh bvh = {0};
    mimic_result r = mimic_bvh_build(&bvh, in->src_calib, sm->nv, sm->tri, sm->ntri, err);
    if (r) return r;
    g->nnodes = n;
    g->node_tri = mimic_calloc((size_t)n + 1, sizeof(int));
    g->node_bary = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    g->node_pos = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    g->node_part = mimic_calloc((size_t)n + 1, sizeof(int));
    g->tnode_pos = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    g->scratch = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    double *nrm = mimic_calloc(3 * (size_t)n + 1, sizeof(double));
    size_t cap = (size_t)n * (n - 1) / 2 + 1;
    g->edges = mimic_calloc(2 * cap, sizeof(int));
    double *tmp = mimic_calloc((size_t)tb->nb, sizeof(double));
    if (!g->node_tri || !g->node_bary || !g->node_pos || !g->node_part || !g->tnode_pos ||
        !g->scratch || !nrm || !g->edges || !tmp) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int i = 0; i < n; i++) {
        double x[3];
        for (int k = 0; k < 3; k++) x[k] = sb->q[3 * i + k] * sb->height + sb->center[k];
        int t = 0;
        double bary[3] = {1, 0, 0};
        if (!mimic_bvh_closest(&bvh, x, 0, g->node_pos + 3 * i, &t, bary, NULL)) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "the source surface has no triangle");
            goto done;
        }
        g->node_tri[i] = t;
        memcpy(g->node_bary + 3 * i, bary, sizeof bary);
        int corner = bary[1] > bary[0] ? (bary[2] > bary[1] ? 2 : 1) : (bary[2] > bary[0] ? 2 : 0);
        g->node_part[i] = sp->vertex_part[sm->tri[3 * t + corner]];
        tri_normal(sm, in->src_calib, t, nrm + 3 * i);
        int tt;
        double tbary[3];
        mimic_nicp_map_point(reg, t, bary, &tt, tbary, g->tnode_pos + 3 * i);
    }
    double hs = sb->height, maxlen = (opt->max_edge > 0 ? opt->max_edge : MIMIC_DEFAULT_GRAPH_MAX_EDGE) * hs;
    for (int i = 0; i < n; i++)
        for (int j = i + 1; j < n; j++) {
            if (g->node_part[i] == g->node_part[j]) continue;
            const double *a = g->node_pos + 3 * i, *b = g->node_pos + 3 * j;
            double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            double len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
            if (len > maxlen || !(len > 1e-9 * hs)) continue;
            const double *na = nrm + 3 * i, *nb = nrm + 3 * j;
            if (d[0] * na[0] + d[1] * na[1] + d[2] * na[2] < 0) continue;
            if (d[0] * nb[0] + d[1] * nb[1] + d[2] * nb[2] > 0) continue;
            if (mimic_bvh_segment_hits(&bvh, a, b, 1e-3 * hs)) continue;
            g->edges[2 * g->nedges] = i;
            g->edges[2 * g->nedges + 1] = j;
            g->nedges++;
        }
    if ((r = csr(g->edges, g->nedges, n, &g->adj_start, &g->adj, &g->row_node, &g->nr_spatial, err)))
        goto done;
    g->R_spatial = mimic_calloc((size_t)g->nr_spatial * tb->nb + 1, sizeof(double));
    if (!g->R_spatial) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    laplacian_rows(tb, g->tnode_pos, n, g->adj_start, g->adj, g->row_node, g->nr_spatial,
                   g->R_spatial, tmp);
    r = near_nodes(g, in, sp, reg, err);
done:
    mimic_bvh_free(&bvh);
    free(nrm);
    free(tmp);
    return r;
}

static mimic_result volume_graph(mimic_context_graph *g, const mimic_context_input *in,
                                 int samples, const mimic_parts *tp, mimic_error *err)
{
    const mimic_mesh *tm = in->tgt_mesh;
    const mimic_harmonic_basis *tb = in->tgt_basis;
    int *idx = mimic_calloc((size_t)samples + 1, sizeof(int));
    int ns = 0;
    mimic_result r = idx ? mimic_farthest_point_sample(in->tgt_calib, tm->nv, samples, idx, &ns, err)
                         : mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    int *edges = NULL, *start = NULL, *nbr = NULL, *row_node = NULL;
    double *x = NULL, *tmp = NULL;
    if (r) goto done;
    edges = mimic_calloc((size_t)ns * ns + 1, sizeof(int));
    x = mimic_calloc(3 * (size_t)ns + 1, sizeof(double));
    tmp = mimic_calloc((size_t)tb->nb, sizeof(double));
    if (!edges || !x || !tmp) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    int ne = 0;
    for (int i = 0; i < ns; i++) {
        memcpy(x + 3 * i, in->tgt_calib + 3 * (size_t)idx[i], 3 * sizeof(double));
        for (int j = i + 1; j < ns; j++)
            if (tp->vertex_part[idx[i]] == tp->vertex_part[idx[j]]) {
                edges[2 * ne] = i;
                edges[2 * ne + 1] = j;
                ne++;
            }
    }
    int nr;
    if ((r = csr(edges, ne, ns, &start, &nbr, &row_node, &nr, err))) goto done;
    g->nr_volume = nr;
    g->R_volume = mimic_calloc((size_t)nr * tb->nb + 1, sizeof(double));
    g->vol_delta = mimic_calloc(3 * (size_t)nr + 1, sizeof(double));
    g->vol_point = mimic_calloc((size_t)nr + 1, sizeof(int));
    if (!g->R_volume || !g->vol_delta || !g->vol_point) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    laplacian_rows(tb, x, ns, start, nbr, row_node, nr, g->R_volume, tmp);
    for (int rr = 0; rr < nr; rr++) {
        int i = row_node[rr], deg = start[i + 1] - start[i];
        double xi[3], xj[3];
        mimic_harmonic_normalize(tb, x + 3 * i, xi);
        double *d = g->vol_delta + 3 * rr;
        memcpy(d, xi, sizeof xi);
        for (int k = start[i]; k < start[i + 1]; k++) {
            mimic_harmonic_normalize(tb, x + 3 * nbr[k], xj);
            for (int c = 0; c < 3; c++) d[c] -= xj[c] / deg;
        }
        double best = INFINITY;
        for (int p = 0; p < in->np; p++) {
            const double *q = in->points + 3 * p, *v = x + 3 * i;
            double e = (q[0] - v[0]) * (q[0] - v[0]) + (q[1] - v[1]) * (q[1] - v[1]) + (q[2] - v[2]) * (q[2] - v[2]);
            if (e < best) best = e, g->vol_point[rr] = p;
        }
    }
done:
    free(idx);
    free(edges);
    free(start);
    free(nbr);
    free(row_node);
    free(x);
    free(tmp);
    return r;
}

mimic_result mimic_context_register(const mimic_context_input *in, mimic_nicp *reg, mimic_error *err)
{
    memset(reg, 0, sizeof *reg);
    mimic_skeleton ss = {0}, ts = {0};
    mimic_mesh sm = *in->src_mesh, tm = *in->tgt_mesh;    /* shallow: calibration positions */
    sm.v = (double *)in->src_calib;
    tm.v = (double *)in->tgt_calib;
    mimic_nicp_options no = {.fast = 1, .coarse = GRAPH_NICP_COARSE};
    mimic_result r;
    if (!(r = posed_skeleton(in->src_skel, in->src_joints, &ss, err)) &&
        !(r = posed_skeleton(in->tgt_skel, in->tgt_joints, &ts, err)))
        r = mimic_nicp_register(&sm, in->src_up, &ss, &tm, in->tgt_up, &ts, &no, reg, err);
    free(ss.joints);
    free(ts.joints);
    return r;
}

mimic_result mimic_context_graph_build(mimic_context_graph *g, const mimic_context_input *in,
                                       const mimic_context_options *opt, mimic_error *err)
{
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    mimic_context_options def = {0};
    if (!opt) opt = &def;
    memset(g, 0, sizeof *g);
    if (!in->src_mesh->ntri || !in->tgt_mesh->ntri)
        return mimic_fail(err, MIMIC_ERR_INPUT, "the Context Graph needs triangles on both sides");
    if (in->src_basis->na < 2) return mimic_fail(err, MIMIC_ERR_INPUT, "too few singularity points");
    g->nb = in->tgt_basis->nb;
    g->np = in->np;
    g->src_mesh = in->src_mesh;
    memcpy(g->src_center, in->src_basis->center, sizeof g->src_center);
    g->src_scale = in->src_basis->scale;
    double hs = joint_extent(in->src_joints, in->src_skel->njoints, in->src_up);
    double ht = joint_extent(in->tgt_joints, in->tgt_skel->njoints, in->tgt_up);
    g->T = hs > 0 && ht > 0 ? (ht / in->tgt_basis->height) / (hs / in->src_basis->height) : 1;

    mimic_skeleton ss = {0}, ts = {0};
    mimic_parts sp = {0}, tp = {0};
    mimic_nicp reg = {0};
    mimic_mesh sm = *in->src_mesh, tm = *in->tgt_mesh;    /* shallow: calibration positions */
    sm.v = (double *)in->src_calib;
    tm.v = (double *)in->tgt_calib;
    mimic_result r;
    if ((r = posed_skeleton(in->src_skel, in->src_joints, &ss, err)) ||
        (r = posed_skeleton(in->tgt_skel, in->tgt_joints, &ts, err)))
        goto done;
    if ((r = mimic_segment(&sm, &ss, in->src_deforming, in->src_up, &sp, err)) ||
        (r = mimic_parts_adjacency(&sp, &sm, &ss, MIMIC_PARTS_TOUCH, g->src_adj, err)))
        goto done;
    int samples = opt->volume_samples ? opt->volume_samples : GRAPH_DEFAULT_VOLUME_SAMPLES;
    if ((r = mimic_segment(&tm, &ts, in->tgt_deforming, in->tgt_up, &tp, err)) ||
        (r = mimic_parts_adjacency(&tp, &tm, &ts, MIMIC_PARTS_TOUCH, g->tgt_adj, err)))
        goto done;
    if (!(g->tgt_part = mimic_calloc((size_t)tm.nv, sizeof(int)))) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    memcpy(g->tgt_part, tp.vertex_part, (size_t)tm.nv * sizeof(int));
    const mimic_nicp *R = in->reg;
    if (!R) {
        if ((r = mimic_context_register(in, &reg, err))) goto done;
        R = &reg;
    }
    if ((r = spatial_graph(g, in, opt, &sp, R, err))) goto done;
    if (samples > 0 && in->np > 0) r = volume_graph(g, in, samples, &tp, err);
done:
    free(ss.joints);
    free(ts.joints);
    mimic_parts_free(&sp);
    mimic_parts_free(&tp);
    mimic_nicp_free(&reg);
    if (r) {
        mimic_context_graph_free(g);
        return r;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    g->build_s = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    return MIMIC_OK;
}

/* A surface point (source triangle tri, barycentrics b) on a source frame:
 * its position in the source's normalized coordinates, and (n not NULL) the
 * frame triangle's unnormalized normal. */
static void frame_point(const mimic_context_graph *g, const float *src_frame, int tri,
                        const double b[3], double p[3], double n[3])
{
    const int *t = g->src_mesh->tri + 3 * tri;
    double v[3][3];
    for (int k = 0; k < 3; k++)
        for (int c = 0; c < 3; c++) v[k][c] = src_frame[3 * (size_t)t[k] + c];
    for (int c = 0; c < 3; c++)
        p[c] = (b[0] * v[0][c] + b[1] * v[1][c] + b[2] * v[2][c] - g->src_center[c]) * g->src_scale;
    if (!n) return;
    double e1[3], e2[3];
    for (int c = 0; c < 3; c++) {
        e1[c] = v[1][c] - v[0][c];
        e2[c] = v[2][c] - v[0][c];
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

int mimic_context_graph_near_rows(mimic_context_graph *g, const float *src_frame, double max_len,
                                  double *Kx, double *y, int cap)
{
    int n = g->nnear, nb = g->nb, nr = 0;
    for (int i = 0; i < n; i++)
        frame_point(g, src_frame, g->near_tri[i], g->near_bary + 3 * i, g->near_p + 3 * i,
                    g->near_n + 3 * i);
    double l2 = max_len * max_len;
    for (int i = 0; i < n && nr < cap; i++)
        for (int j = i + 1; j < n && nr < cap; j++) {
            if (g->src_adj[g->near_part[i] * MIMIC_PART_COUNT + g->near_part[j]]) continue;
            const double *a = g->near_p + 3 * i, *b = g->near_p + 3 * j;
            double d[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
            double d2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
            if (d2 >= l2) continue;
            const double *na = g->near_n + 3 * i, *nbv = g->near_n + 3 * j;
            double ca = d[0] * na[0] + d[1] * na[1] + d[2] * na[2];
            double cb = -(d[0] * nbv[0] + d[1] * nbv[1] + d[2] * nbv[2]);
            if (ca < 0 || cb < 0) continue;
            /* The row's weight fades in as the pair comes within the length
               and turns to face each other, so a pair never switches its
               row on or off between two frames (a pop). */
            double dl = sqrt(d2), la = sqrt(na[0] * na[0] + na[1] * na[1] + na[2] * na[2]),
                   lb = sqrt(nbv[0] * nbv[0] + nbv[1] * nbv[1] + nbv[2] * nbv[2]);
            double w = mimic_smoothstep((max_len - dl) / (NEAR_FADE * max_len));
            if (dl > 0 && la > 0 && lb > 0)
                w *= mimic_smoothstep(ca / (dl * la * NEAR_FACING)) * mimic_smoothstep(cb / (dl * lb * NEAR_FACING));
            if (!(w > 0)) continue;
            const double *ki = g->near_K + (size_t)i * nb, *kj = g->near_K + (size_t)j * nb;
            double *row = Kx + (size_t)nr * nb;
            for (int c = 0; c < nb; c++) row[c] = w * (ki[c] - kj[c]);
            for (int c = 0; c < 3; c++) y[3 * nr + c] = -w * g->T * d[c];
            nr++;
        }
    return nr;
}

void mimic_context_graph_rhs(mimic_context_graph *g, const float *src_frame, const double *G,
                             double *rhs_spatial, double *rhs_volume)
{
    for (int i = 0; i < g->nnodes; i++)
        frame_point(g, src_frame, g->node_tri[i], g->node_bary + 3 * i, g->scratch + 3 * i, NULL);
    for (int r = 0; r < g->nr_spatial && rhs_spatial; r++) {
        int i = g->row_node[r], deg = g->adj_start[i + 1] - g->adj_start[i];
        double d[3];
        for (int c = 0; c < 3; c++) d[c] = g->scratch[3 * i + c];
        for (int k = g->adj_start[i]; k < g->adj_start[i + 1]; k++)
            for (int c = 0; c < 3; c++) d[c] -= g->scratch[3 * g->adj[k] + c] / deg;
        for (int c = 0; c < 3; c++) rhs_spatial[3 * r + c] = g->T * d[c];
    }
    for (int r = 0; r < g->nr_volume && rhs_volume && G; r++) {
        const double *Gp = G + 9 * (size_t)g->vol_point[r];
        double F[9], R[9];
        for (int a = 0; a < 3; a++)
            for (int c = 0; c < 3; c++) F[3 * a + c] = Gp[3 * c + a];   /* F[r][c] = ∂f_r/∂x_c */
        mimic_polar_rotation(F, R);
        const double *d = g->vol_delta + 3 * r;
        for (int a = 0; a < 3; a++) rhs_volume[3 * r + a] = R[3 * a] * d[0] + R[3 * a + 1] * d[1] + R[3 * a + 2] * d[2];
    }
}
