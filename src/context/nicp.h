/* Non-rigid registration of the source calibration surface onto the
 * target's: optimal-step non-rigid ICP (Amberg, Romdhani, Vetter, CVPR 2007),
 * giving the Context Graph its node correspondence (METHOD.md §5) and
 * joints for an unrigged target.
 *
 * Method. Every welded source vertex i carries an affine transform X_i
 * (4×3: v' = X_iᵀ [v; 1]). Each step solves, for fixed correspondences,
 *
 *   E = α² Σ_edges ‖G (X_i − X_j)‖²_F                         stiffness
 *     + Σ_i w_i ‖X_iᵀ[x_i;1] − c_i‖²                          source → target
 *     + ρ Σ_t w_t ‖Σ_k b_tk X_kᵀ[x_k;1] − y_t‖²               target → source
 *     + β² Σ_j ‖Σ_k s_jk X_kᵀ[J_j;1] − J'_j‖²                 joint landmarks
 *
 * with G = diag(1,1,1,γ), as sparse normal equations (4n×4n, 3 right-hand
 * sides) factored by CHOLMOD. c_i is the closest target point to the
 * deformed vertex (Embree point query); y_t are target vertices and b_tk the
 * barycentrics of their closest points on the deformed source (this second
 * direction, ρ = n_source/n_target, is our addition to Amberg's one-way data
 * term: without it a source limb shorter than the target's never reaches the
 * target's extremity). Pairs farther than max_dist or whose normals differ by
 * more than max_angle get w = 0. α decreases over the stages; each stage runs
 * a few steps (correspondences recomputed each step). All of it runs in the
 * target's frame scaled to height 1, so α, γ, β and max_dist are unitless.
 *
 * Joints are inside the body, so a joint J is tied to the surface around
 * it: 26 rays from J (cube directions) hit the source surface; hits no
 * farther than 2.5× the nearest are kept, weighted by 1/distance, each
 * spread over its triangle's vertices by barycentrics; the 16 heaviest
 * vertices k with weights s_jk summing to 1 are the joint's support. The
 * deformed joint is Σ_k s_jk X_kᵀ[J;1] = Σ_k s_jk (x'_k + L_k (J − x_k)):
 * each support vertex's new position plus its offset to the joint carried
 * by the vertex's own linear map L_k. That is both the landmark term (when
 * both characters have joints) and the joint transfer.
 *
 * Initial alignment: with joints on both sides, the similarity (Umeyama
 * 1991) mapping the source joints onto the target joints of the same names.
 * Otherwise: the up axes are matched (rotation about x), heights made equal,
 * floors (lowest point along up) and horizontal area centroids made to
 * coincide, and the facing (rotation about up, 8 steps of 45°) chosen by the
 * smallest symmetric mean closest-point distance — extremities (feet
 * pointing forward, hands, head) decide it. A mirror is never applied.
 *
 * Measured (tests/test_nicp.c; mrfixit onto snoutx10k, same skeleton,
 * different surfaces; errors in fractions of the target's height, mean over
 * the 41 deforming joints): onto snoutx10k itself, joints transferred
 * without landmarks are off by 0.0128 (the two surfaces do not sit alike
 * around the same joints: the neck 0.061); onto snoutx10k with legs 20%
 * longer and arms 15% shorter, copying the joints is off by 0.0329, the
 * transfer without landmarks by 0.0147 (3 steps a stage: 0.0183; Amberg's
 * one-way data term: 0.0153 but a worse surface fit), with landmarks β = 10
 * by 0.0007 (β = 1: 0.0117, β = 3: 0.0043) at a surface RMS of 0.0064
 * (without: 0.0054). 1.8 s of CPU for 1504 → 1812 welded vertices with the
 * normal equations rebuilt and reordered every step (the default), 0.4 s
 * with their pattern kept (opt->fast: equal up to rounding, which the
 * iterations amplify to ~1e-4 of the height).
 *
 * Coarse to fine (opt->coarse, the Context Graph's: 2000): the cost grows
 * faster than the vertex count (25 factorisations of a 4n×4n system), so a
 * larger mesh is registered through copies simplified by edge collapse
 * (meshoptimizer, topology kept) and the source's affine maps are carried to
 * its full mesh by the barycentrics of each vertex's closest point on the
 * coarse copy. BCN_Epileptic refined to 20,000 vertices onto the MakeHuman
 * body refined to 20,000: 21.9 s of CPU in full, 0.9–1.1 s through 2000
 * vertices; the surface RMS of the carried vertices 0.0108 of the height
 * instead of 0.0038 (the coarse maps carry the full vertices off the
 * surface by the simplification's error; the graph projects its points
 * onto the target anyway). mrfixit onto the re-proportioned snoutx10k
 * through 800 vertices: joints off by 0.0008 instead of 0.0007. */
#ifndef MIMIC_CONTEXT_NICP_H
#define MIMIC_CONTEXT_NICP_H
#include "mimic.h"
#include "geometry/bvh.h"

#define MIMIC_NICP_MAX_STAGES 16
#define MIMIC_NICP_SUPPORT 16

typedef struct mimic_nicp_options {
    int nstages;            /* 0: the default schedule α = 50, 20, 5, 2, 0.8 */
    double alpha[MIMIC_NICP_MAX_STAGES];
    int steps;              /* steps per stage (0: 5) */
    double gamma;           /* weight of the translation column (0: 1) */
    double beta;            /* landmark weight (0: 10; < 0: landmarks off) */
    double max_dist;        /* correspondence cut-off, fraction of height (0: 0.1) */
    double max_angle;       /* normal cut-off in degrees (0: 60) */
    int one_way;            /* 1: source → target data term only (Amberg's) */
    int fast;               /* 1: the normal equations' pattern kept across
                               steps (nicp.c); 0: rebuilt every step */
    int coarse;             /* > 0: when either mesh has more welded vertices,
                               register copies simplified to about this many
                               and carry the maps to the source (nicp.c) */
    const double *init;     /* 16: the initial alignment (source → target space,
                               a similarity); NULL: from the joints or automatic */
} mimic_nicp_options;

/* The support of a joint on the source surface (see above). */
typedef struct mimic_joint_support {
    int n;
    int vertex[MIMIC_NICP_SUPPORT];     /* welded source vertices */
    double weight[MIMIC_NICP_SUPPORT];  /* sum 1 */
} mimic_joint_support;

typedef struct mimic_nicp {
    int nv;             /* raw source vertices */
    int nwelded;        /* welded source vertices */
    double *pos;        /* nv×3 registered source vertices, target space */
    double *xf;         /* nwelded×12: per welded vertex the 3×4 row-major affine
                           map (source space → target space) */
    int *weld;          /* nv: raw → welded (copy of the source's) */
    int ntri;           /* source triangles */
    int *tri;           /* ntri×3 raw source indices (copy) */
    double init[16];    /* initial alignment, source → target space (similarity) */
    int used_landmarks; /* number of joint landmarks used (0: none) */
    double rms;         /* RMS distance of the registered source vertices to
                           the target surface, target units */
    double height;      /* target height (target units) */
    mimic_bvh target;   /* the target surface, for mimic_nicp_map_point */
} mimic_nicp;

void mimic_nicp_free(mimic_nicp *r);

/* Registers src onto dst. src_up/dst_up: up axes (UNKNOWN: the larger extent
 * of y and z). src_skel/dst_skel: joints in each mesh's space, or NULL; when
 * both are given, joints of equal names give the initial alignment and (if
 * opt->beta >= 0) the landmark term. opt may be NULL (defaults). Fills *out
 * (free with mimic_nicp_free). */
mimic_result mimic_nicp_register(const mimic_mesh *src, mimic_up src_up,
                                 const mimic_skeleton *src_skel, const mimic_mesh *dst,
                                 mimic_up dst_up, const mimic_skeleton *dst_skel,
                                 const mimic_nicp_options *opt, mimic_nicp *out,
                                 mimic_error *err);

/* Maps a point of source triangle `tri` (index into src->tri) with
 * barycentrics bary (3) to the target surface: the closest target point to
 * its registered position. Fills *out_tri (index into dst->tri), out_bary
 * (3) and out_p (3, may be NULL). Returns 0, or 1 when tri is out of range. */
int mimic_nicp_map_point(const mimic_nicp *r, int tri, const double bary[3], int *out_tri,
                         double out_bary[3], double out_p[3]);

/* Applies the registration to a point p near the source surface through the
 * transforms of its support (as a joint): fills out (target space). sup
 * from mimic_joint_support_compute on the same source. */
void mimic_nicp_apply_support(const mimic_nicp *r, const mimic_joint_support *sup,
                              const double p[3], double out[3]);

/* The support of point p (usually a joint, inside the mesh) on mesh m with
 * BVH b built over m's raw positions and triangles. Falls back to the
 * nearest surface point's triangle when no ray hits. Returns 0 when m has no
 * triangles. */
int mimic_joint_support_compute(const mimic_mesh *m, const mimic_bvh *b, const double p[3],
                                mimic_joint_support *sup);

/* Transfers src_skel (joints inside the source mesh src, the mesh given to
 * mimic_nicp_register) to the target: out gets the same names and parents,
 * positions moved through the registration, identity rotations (rest_local
 * and bind_global translations set, inv_bind its inverse, pre identity), as
 * mimic_read_joints builds them. */
mimic_result mimic_nicp_transfer_joints(const mimic_nicp *r, const mimic_mesh *src,
                                        const mimic_skeleton *src_skel, mimic_skeleton *out,
                                        mimic_error *err);
#endif
