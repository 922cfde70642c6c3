/* Deformation analysis (METHOD.md §2–3): fits the harmonic map of each source
 * frame on the collocation points and measures its Jacobians at chosen
 * points (the joints, points along the bones). */
#ifndef MIMIC_ANALYSIS_H
#define MIMIC_ANALYSIS_H
#include "harmonic/mfs.h"

typedef struct mimic_analysis {
    int nb, nc, np, nv;
    int np_frame;       /* points whose G and fp each frame computes: the first
                           np_frame (mimic_analysis_prepare sets np; lower it
                           when only some are read per frame) */
    int *coll;          /* nc collocation vertex indices (copied from the basis) */
    double center[3], scale;    /* the basis's normalization */
    double *pinv;       /* nb×nc: W = pinv · B */
    double *D;          /* 3np×nb: gradients at the points (3 rows per point) */
    double *Kp;         /* np×nb: values at the points */
    double *rest_p;     /* np×3: the points, normalized */
    double *B;          /* nc×3 scratch: one frame at the collocation points */
    double up_min[3];   /* basis bmin: lowest rest vertex per axis, normalized */
    double up_max[3];   /* basis bmax: highest rest vertex per axis, normalized */
    int rank;           /* singular values kept for the kernel block */
    double sigma_max, sigma_min_kept;
} mimic_analysis;

/* Prepares the analysis of frames of the mesh basis b was built on.
 * points: np×3 rest positions (model units) where Jacobians are measured.
 * svd_cutoff: singular values below svd_cutoff·σ_max are dropped (<= 0:
 * 1e-6).
 *
 * The pseudo-inverse treats the linear terms exactly: with A = [K L]
 * (kernels, linear terms 1 x y z at the collocation points), the kernel
 * weights are the truncated-SVD solution on the complement of L's range
 * (K' = (I − P_L) K), and the linear weights the exact least-squares rest.
 * An affine frame therefore gets zero kernel weights and its exact affine
 * map, whatever the cutoff. Cost: one SVD of nc×na (dgesdd). */
mimic_result mimic_analysis_prepare(mimic_analysis *an, const mimic_harmonic_basis *b,
                                    const double *points, int np, double svd_cutoff,
                                    mimic_error *err);

/* Analyzes one frame: frame is nv×3 float positions (model units) with the
 * basis mesh's vertex order. Writes
 *   W  (nb×3)  the map's weights (normalized rest → normalized deformed),
 *   G  (np×9)  per point its transposed Jacobian, row-major 3×3:
 *              G[p·9 + c·3 + r] = ∂f_r/∂x_c (the first np_frame points),
 *   fp (np×3)  the map's image of each point, normalized (the first
 *              np_frame; may be NULL).
 * Three matrix products; uses an's scratch (one call at a time). */
void mimic_analysis_frame(mimic_analysis *an, const float *frame, double *W, double *G,
                          double *fp);

void mimic_analysis_free(mimic_analysis *an);

/* Truncated-SVD pseudo-inverse of the m×n row-major matrix a (destroyed):
 * out (n×m) = V S⁺ Uᵀ with singular values below cutoff·σ_max treated as
 * zero. rank, smax, smin_kept may be NULL. */
mimic_result mimic_pinv(double *a, int m, int n, double cutoff, double *out, int *rank,
                        double *smax, double *smin_kept, mimic_error *err);
#endif
