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
    double *N;          /* 4nj × 4nj Cholesky factor of the normal matrix */
    double *rhs;        /* 4nj × 3 scratch */
    double c[3], h;     /* normalisation: p' = (p - c) / h */
    unsigned char *supported;   /* nj: 1 if the joint's weights sum to 3 or more */
    int *parent;        /* nj parents (roots -1) */
    double lam;         /* coupling weight */
    /* the rigid refinement (model space) */
    double *rest;       /* n×3 rest positions of the rows */
    double *pred;       /* n×3 scratch: the rows as the transforms skin them */
    double *vweight;    /* the weight of each entry */
    int *jstart, *jrow, *jentry;   /* per joint (CSC): its rows and entries */
    double *q;          /* per entry ×3 scratch */
    double *centre;     /* nj×3 weighted centroid of each joint's rows */
    double *joint0;     /* nj×3 rest joint positions */
} mimic_skin_fit;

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

/* One frame (nv×3 float, raw order) → M (nj×16 row-major 4×4, model space:
 * frame ≈ Σ w M_j rest). */
void mimic_skin_fit_frame(mimic_skin_fit *f, const float *frame, double *M);

void mimic_skin_fit_free(mimic_skin_fit *f);
#endif
