/* Per-joint transforms read back from a mesh frame: the affine matrices that
 * best explain the frame under linear blend skinning with known weights
 * ("inverse skinning"). For a frame that a rig with these weights produced,
 * the fit returns the rig's own skinning matrices (exactly, for every joint
 * whose vertices, four or more and not coplanar, have weights summing to 3
 * or more); for a mesh sequence with estimated weights, the least-squares
 * transforms. */
#ifndef MIMIC_RIG_SKIN_FIT_H
#define MIMIC_RIG_SKIN_FIT_H
#include "mimic.h"

typedef struct mimic_skin_fit {
    int nj;             /* joints */
    int n;              /* vertices used: one per welded vertex */
    int *vstart;        /* n+1: CSR rows of the design matrix, one per vertex */
    int *vjoint;        /* joint of each entry */
    double *vcoef;      /* weight · (normalised rest position, 1): 4 per entry */
    int *raw;           /* n: the raw vertex each row reads */
    /* the same entries by joint, for a frame's moments */
    int *jstart;        /* nj+1 */
    int *jraw;          /* per entry: 3 × the raw vertex it reads */
    double *jcoef;      /* per entry: 4 coefficients, as vcoef */
    double *jsum;       /* nj×4: Σ of each joint's coefficients */
    double *N;          /* 4nj × 4nj Cholesky factor of the normal matrix */
    double *rhs;        /* a frame's moments Σ w (p', 1) y'ᵀ (4nj × 3), then the
                           affine solve (column-major 4nj × 3) */
    double c[3], h;     /* normalisation: p' = (p - c) / h */
    double steady;      /* pull of each joint's rotation towards its parent's, in the
                           normalised moments' units (0 after prepare: a rig's own
                           frames are read back exactly); see MIMIC_SKIN_FIT_STEADY */
    double bone;        /* weight of bone rigidity (a supported joint and its
                           supported parent carry their joint to one place),
                           relative to the lighter one's Σ w²; 0 after prepare */
    unsigned char *supported;   /* nj: 1 if the joint's weights sum to 3 or more */
    int *parent;        /* nj parents (roots -1) */
    double lam;         /* coupling weight */
    /* The rigid refinement works on moments (normalised coordinates), so a
     * sweep costs per pair of joints that share vertices, not per vertex. */
    int *gstart, *gjoint;   /* per joint (CSR): the other joints sharing its vertices */
    double *G;          /* 16 per pair (j, a): Σ w_j w_a (p', 1)(p', 1)ᵀ */
    double *sw;         /* nj: Σ w_j² */
    double *centre;     /* nj×3: Σ w_j² p' / Σ w_j² */
    double *A;          /* nj×12 scratch: normalised 3×4 transforms */
    double *Rfixed;     /* nj×9 scratch: rotations of the unsupported joints' fits */
    unsigned char *stale;   /* nj scratch: joints to solve again */
    double *joint0;     /* nj×3 rest joint positions */
    int sweeps;         /* rigid sweeps the last frame took */
    int shared;         /* 1: a copy sharing another fit's data (own scratch) */
} mimic_skin_fit;

/* The pull (mimic_skin_fit.steady) for transforms read through estimated
 * weights: a joint that few vertices determine (a finger: moments ~1e-5)
 * follows its parent unless they say otherwise. snoutx10k → mrfixit, a
 * sequence onto the rig, 22 clips: the idle clip's jerk 1.35 times the exact
 * answer's (fingers jittering) → 1.02, mean error 0.322% either way (and
 * 0.304% → 0.304% the other way); 1e-5: 1.31, 3e-5: 1.17, 1e-4: 1.02 but
 * 0.333%. */
#define MIMIC_SKIN_FIT_STEADY 5e-5

/* The bone rigidity (mimic_skin_fit.bone) for transforms read through
 * estimated weights: a joint and its parent must carry the joint between
 * them to one place (the weights bend each transform towards a neighbour's
 * alone, the bone between them does not stretch). snoutx10k → mrfixit, a
 * sequence onto the rig, 22 clips, with trusted vertices (skin_trust.h):
 * 0.228% → 0.209% of the height from the exact answer, and 0.319% →
 * 0.288% the other way; 0.1: 0.216/0.297, 1: 0.208/0.291. With today's
 * automatic weights and the refit through trusted vertices: 0.172% →
 * 0.159% and 0.321% → 0.290%. */
#define MIMIC_SKIN_FIT_BONE 0.3

/* Prepares the fit for one mesh and skin.
 *   m        the mesh (rest positions `rest`, nv×3 raw; NULL: m->v)
 *   skin     CSR weights over m->nv raw vertices
 *   s        skeleton (parents): a joint that moves no vertex, or too few
 *            to determine it, takes its parent's transform (a root's: the
 *            identity) through a small coupling term
 * The normal matrix depends only on rest positions and weights, so it is
 * factored once here. */
mimic_result mimic_skin_fit_prepare(mimic_skin_fit *f, const mimic_mesh *m, const double *rest,
                                    const mimic_skin *skin, const mimic_skeleton *s,
                                    mimic_error *err);

/* The same with a trust per raw vertex (nv, ≥ 0; NULL: all 1): each
 * vertex's rows count t times in the least squares (an outlier's trust near
 * 0 lets the joints follow the others). */
mimic_result mimic_skin_fit_prepare_trusted(mimic_skin_fit *f, const mimic_mesh *m, const double *rest,
                                            const mimic_skin *skin, const mimic_skeleton *s,
                                            const double *trust, mimic_error *err);

/* One frame (nv×3 float, raw order) → M (nj×16 row-major 4×4, model space:
 * frame ≈ Σ w M_j rest). */
void mimic_skin_fit_frame(mimic_skin_fit *f, const float *frame, double *M);

/* A second fit over f's prepared data with scratch of its own, so that two
 * threads can read frames at once; f must outlive it. Free both with
 * mimic_skin_fit_free (the copy frees only its scratch). */
mimic_result mimic_skin_fit_share(mimic_skin_fit *copy, const mimic_skin_fit *f, mimic_error *err);

void mimic_skin_fit_free(mimic_skin_fit *f);
#endif
