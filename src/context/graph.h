/* The Context Graph (METHOD.md §5, paper §6): E_spatial keeps the spatial
 * layout of the source's body parts relative to one another (a palm on the
 * belly, crossed legs), E_volume keeps each target part's own shape. Both
 * are constant rows R (nr×nb, over the target basis) with a per-frame
 * right-hand side, the form mimic_synthesis_add_rows takes:
 *   w ‖R Wt − rhs(k)‖²  summed over the three output coordinates.
 *
 * Spatial graph.
 *  - Nodes: every source singularity point (src_basis->q) projected onto the
 *    source calibration surface (closest point: triangle + barycentrics, so a
 *    node follows every deformed source frame exactly), Pa. Target nodes Va:
 *    the same surface points mapped through the registration (mimic_nicp_map_point).
 *  - Edges: all pairs, pruned once on the calibration pose (the rows then
 *    stay constant, so the normal matrix is factored once) when
 *      1. both nodes lie on the same body part (the source's segmentation);
 *      2. the edge is longer than max_edge · h_s (default 1: no length
 *         pruning in practice; the paper's 0.5 measured worse here, see
 *         add_context in src/synthesis/retarget.c; the facts: 0.5 h
 *         pruned once gave 26–40% lower error on
 *         pairs of equal proportions);
 *      3. the segment passes through the body: it crosses the source surface
 *         (Embree, ignoring 1e-3 h at both ends) or leaves either node
 *         towards the inside (its direction against the node triangle's
 *         outward normal), which catches segments lying wholly inside.
 *  - Rows: the uniform Laplacian L = I − Deg⁻¹Adj of the target nodes'
 *    values in the target basis, row i = K(Va_i) − mean_{j~i} K(Va_j), for
 *    the nodes with at least one edge.
 *  - Right-hand side of frame k: T · (L P̂a(k))_i, the source Laplacian
 *    coordinates in the source's normalized coordinates (height 1). Both
 *    bases are normalized by their own mesh heights h, so the model-unit
 *    ratio of skeleton heights H_t/H_s becomes T = (H_t/h_t) / (H_s/h_s)
 *    (1 for characters of equal proportions); H is the extent of the
 *    calibration joints along the up axis.
 *
 * Volume graph.
 *  - Nodes: a farthest-point sample of the target calibration vertices
 *    (volume_samples); edges: every pair of samples on the same target part
 *    (across its interior: the very edges rule 1 removes above).
 *  - Rows: the uniform Laplacian of those samples' values in the target
 *    basis; right-hand side of frame k: R_p(k) δ_i, the rest Laplacian
 *    coordinate δ_i (target normalized) rotated by the polar factor R_p of
 *    the source Jacobian at the Jacobian point p nearest the sample (the
 *    synthesis's point list, so G is the analysis's output).
 *
 * Near edges (per frame, mimic_context_graph_near_rows): over a denser node
 * set, pairs of parts that may not touch, closer than a short length in the
 * source frame and facing each other, keep the source's offset. They carry a
 * contact (a palm on the belly) to a body of another shape, which the long,
 * once-pruned edges above only average; their rows change every frame, so
 * they go to mimic_synthesis_rows_solve, with the contact response
 * (context/contact.h). */
#ifndef MIMIC_CONTEXT_GRAPH_H
#define MIMIC_CONTEXT_GRAPH_H
#include "context/nicp.h"
#include "context/segment.h"
#include "harmonic/mfs.h"

typedef struct mimic_context_options {
    double max_edge;        /* longest spatial edge, fraction of the source height (0: 1) */
    int volume_samples;     /* target samples of the volume graph (0: 256; < 0: no volume rows) */
} mimic_context_options;

/* Everything the graph needs, all in the calibration pose of each side. */
typedef struct mimic_context_input {
    const mimic_mesh *src_mesh, *tgt_mesh;      /* topology (raw order, tri, weld) */
    const double *src_calib, *tgt_calib;        /* nv×3 calibration vertices, model units */
    const mimic_skeleton *src_skel, *tgt_skel;  /* names and parents */
    const double *src_joints, *tgt_joints;      /* njoints×3 calibration joint positions */
    const unsigned char *src_deforming, *tgt_deforming; /* per joint, or NULL (all) */
    mimic_up src_up, tgt_up;
    const mimic_harmonic_basis *src_basis, *tgt_basis;
    const double *points;   /* np×3 target Jacobian points, model units (volume rotations) */
    int np;
    const mimic_nicp *reg;  /* registration of src_calib onto tgt_calib, or NULL: computed here */
} mimic_context_input;

typedef struct mimic_context_graph {
    int nb;                 /* target basis functions (columns of the rows) */
    /* spatial graph */
    int nnodes;
    int *node_tri;          /* nnodes source triangles (index into src_mesh->tri) */
    double *node_bary;      /* nnodes×3 */
    double *node_pos;       /* nnodes×3 source calibration positions, model units */
    int *node_part;         /* nnodes source parts */
    double *tnode_pos;      /* nnodes×3 target nodes Va, model units */
    int nedges;
    int *edges;             /* nedges×2 node indices, i < j */
    int *adj_start, *adj;   /* CSR neighbours of each node (nnodes+1, 2·nedges) */
    int nr_spatial;         /* rows: nodes with an edge */
    int *row_node;          /* nr_spatial node of each row */
    double *R_spatial;      /* nr_spatial×nb */
    double T;               /* Laplacian scale (see above) */
    const mimic_mesh *src_mesh;
    double src_center[3], src_scale;    /* the source basis's normalization */
    /* volume graph */
    int nr_volume;
    double *R_volume;       /* nr_volume×nb */
    double *vol_delta;      /* nr_volume×3 rest Laplacian coordinates, target normalized */
    int *vol_point;         /* nr_volume nearest Jacobian point */
    int np;
    double *scratch;        /* nnodes×3 normalized source nodes of a frame */
    /* near edges, found per frame (mimic_context_graph_near_rows), over a
       denser node set: the first nnear of the source's collocation vertices
       (a farthest-point order), mapped to the target by the registration */
    int nnear;
    int *near_tri;          /* nnear source triangles */
    double *near_bary;      /* nnear×3 */
    int *near_part;         /* nnear source parts */
    double *near_K;         /* nnear×nb basis values at the target's points */
    double *near_p, *near_n;    /* nnear×3 positions (source normalized) and normals of a frame */
    unsigned char src_adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];   /* source parts that may
                               touch (as tgt_adj below) */
    /* the target's parts, for the contact response (context/contact.h) */
    int *tgt_part;          /* tgt_mesh->nv part of every raw target vertex */
    unsigned char tgt_adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];   /* parts that may touch:
                               parent and child, or closer than 2% of the height at rest */
    double build_s;         /* seconds spent in mimic_context_graph_build */
} mimic_context_graph;

/* The registration mimic_context_graph_build makes when in->reg is NULL
 * (src_calib onto tgt_calib with the calibration joints, on meshes simplified
 * to a few thousand welded vertices when larger), for a caller that runs it
 * beside other work: it reads only in's meshes, calibration positions,
 * skeletons, joints and up axes. Free *reg with mimic_nicp_free. */
mimic_result mimic_context_register(const mimic_context_input *in, mimic_nicp *reg, mimic_error *err);

/* Builds both graphs and their rows (see above). opt may be NULL. Free with
 * mimic_context_graph_free. Fails on meshes without triangles, a skeleton
 * that cannot be segmented, or a failed registration. */
mimic_result mimic_context_graph_build(mimic_context_graph *g, const mimic_context_input *in,
                                       const mimic_context_options *opt, mimic_error *err);

/* Right-hand sides of one frame: src_frame (source nv×3 float, model units,
 * raw order), G (np×9, mimic_analysis_frame's transposed Jacobians at the
 * points given to the build; may be NULL when nr_volume is 0). Writes
 * rhs_spatial (nr_spatial×3) and rhs_volume (nr_volume×3), target
 * normalized; either may be NULL (that term is off): it is then skipped. */
void mimic_context_graph_rhs(mimic_context_graph *g, const float *src_frame, const double *G,
                             double *rhs_spatial, double *rhs_volume);

/* Near edges of one source frame: the pairs of near nodes on parts that may not
 * touch (src_adj) closer than max_len (fraction of the source height) in
 * src_frame (source nv×3 float, model units, raw order), facing each other
 * (the edge leaves each node along its frame normal's side). Each gives a row
 *     (K(Va_i) − K(Va_j)) Wt = T (P̂a_i(k) − P̂a_j(k))
 * the source's offset between the two, scaled into the target's normalized
 * frame: what keeps a palm on the belly, a fist at the face, on a body of
 * another shape. Writes at most cap rows: Kx (cap×nb), y (cap×3). Returns
 * the number written. */
int mimic_context_graph_near_rows(mimic_context_graph *g, const float *src_frame, double max_len,
                                  double *Kx, double *y, int cap);

void mimic_context_graph_free(mimic_context_graph *g);

#endif
