/* Method of fundamental solutions: the harmonic basis of the analysis and the
 * synthesis (METHOD.md §2–4).
 *
 * A basis is Na singularity points q_j outside a mesh plus the linear terms
 * 1, x, y, z, so a map is
 *     f(x) = Σ_j k(x, q_j) W[j] + W[Na] + x W[Na+1] + y W[Na+2] + z W[Na+3]
 * with k(x, q) = 1/(4π|x − q|) and W an nb×3 row-major weight matrix,
 * nb = Na + 4 (column order: the Na kernels, then 1, x, y, z). Rigid and
 * affine maps are therefore represented exactly.
 *
 * Everything here works in the basis's normalized coordinates
 *     x_n = (x − center) · scale,   scale = 1 / height,
 * because the weights (and the conditioning) depend on units. A map takes
 * normalized rest positions to normalized deformed positions. */
#ifndef MIMIC_MFS_H
#define MIMIC_MFS_H
#include "mimic.h"

typedef struct mimic_harmonic_basis {
    int na;             /* singularity points */
    int nb;             /* basis functions: na + 4 */
    double *q;          /* na×3 singularity points, normalized */
    int nc;             /* collocation points */
    int *coll;          /* nc vertex indices into the mesh the basis was built on */
    double *c;          /* nc×3 collocation positions (rest), normalized */
    int nv;             /* vertex count of that mesh */
    double center[3];   /* normalization: x_n = (x − center) · scale */
    double scale;
    double height;      /* 1 / scale, in model units */
    double bmin[3], bmax[3];    /* bounding box of the rest vertices, normalized */
    double offset;      /* singularity offset distance actually used, normalized */
} mimic_harmonic_basis;

void mimic_harmonic_basis_free(mimic_harmonic_basis *b);

/* Normalizes one point: out = (x − center) · scale. */
void mimic_harmonic_normalize(const mimic_harmonic_basis *b, const double x[3], double out[3]);

/* Values of the nb basis functions at x (normalized) into row (nb). */
void mimic_mfs_values(const double *q, int na, const double x[3], double *row);

/* Gradients at x: rows is 3×nb row-major, rows[c·nb + j] = ∂φ_j/∂x_c, so for
 * weights W (nb×3) rows·W is the transposed Jacobian Fᵀ of the map
 * (Fᵀ[c][r] = ∂f_r/∂x_c). Kernel gradient: −(x − q)/(4π|x − q|³). */
void mimic_mfs_gradients(const double *q, int na, const double x[3], double *rows);

/* Second derivatives at x: rows is 6×nb row-major in the order
 * xx, yy, zz, xy, xz, yz; the three mixed rows are multiplied by √2 so that
 * ‖rows·W‖² is the sum of the squared Frobenius norms of the Hessians of the
 * three coordinates of f. Kernel Hessian: (3 r rᵀ/|r|⁵ − I/|r|³)/(4π),
 * r = x − q. The linear terms have zero Hessian. */
void mimic_mfs_hessians(const double *q, int na, const double x[3], double *rows);

/* Uses `threads` OpenBLAS threads for every later matrix product (<= 0:
 * leaves OpenBLAS's own choice). */
void mimic_harmonic_set_threads(int threads);

/* Precomputed evaluation of maps of one basis at fixed points, so each map
 * costs one matrix product. The kernel values are stored in float (halves the
 * memory traffic that bounds this product; their contribution is the small,
 * non-affine part of the motion, so float's 6e-8 relative rounding is far
 * below the fit's error) and the linear terms are applied in double, so an
 * affine map is still evaluated to double rounding. */
typedef struct mimic_mfs_eval {
    int n, na;
    float *K;           /* n×na kernel values */
    double *x;          /* n×3 normalized points (the linear terms) */
    float *Wk, *tmp;    /* scratch: na×3 kernel weights, n×3 kernel part */
    double *y;          /* n×3: the last map's normalized output, in double */
    double center[3], scale;    /* of the basis whose map's output is written */
    int batch_cap;              /* frames the batch scratch below holds */
    float *Wb, *tb;             /* na×3·batch_cap weights, n×3·batch_cap products */
} mimic_mfs_eval;

/* Builds the evaluator of basis b at the n points pts (n×3, model units of
 * b's mesh). Output positions are returned in b's model units. */
mimic_result mimic_mfs_eval_prepare(mimic_mfs_eval *ev, const mimic_harmonic_basis *b,
                                    const double *pts, int n, mimic_error *err);

/* out (n×3 float, model units) = the map of weights W (nb×3) at the points,
 * denormalized; ev->y keeps it normalized in double. out may be NULL. Uses
 * ev's scratch: one call at a time per evaluator. */
void mimic_mfs_eval_apply(mimic_mfs_eval *ev, const double *W, float *out);

/* Several maps at once: W is nf weight matrices (nf×nb×3, one after the
 * other), out receives nf×n×3 floats (model units). One n×na by na×3nf
 * product instead of nf thin ones, so the kernel matrix is read once.
 * Does not set ev->y. */
mimic_result mimic_mfs_eval_apply_batch(mimic_mfs_eval *ev, int nf, const double *W, float *out,
                                        mimic_error *err);

void mimic_mfs_eval_free(mimic_mfs_eval *ev);
#endif
