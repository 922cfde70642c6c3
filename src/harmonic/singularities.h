/* Placement of the MFS singularity points and collocation points of a mesh
 * (METHOD.md §1). */
#ifndef MIMIC_SINGULARITIES_H
#define MIMIC_SINGULARITIES_H
#include "harmonic/mfs.h"

/* Defaults, measured on the self-retarget of mrfixit's idle clip (1861
 * vertices; mean / max error in % of the height; "analysis" is the fit alone,
 * "retarget" the full synthesis with target = source):
 *   d (na 384)   0.02: analysis 0.50, retarget 1.03/8.3   0.04: 0.43, 0.68/5.4
 *                0.08: 0.45, 0.72/33    0.15: 0.45, 0.78/8.8
 *   na (d 0.04)  256: 0.56, 0.70   320: 0.52, 0.72   384: 0.43, 0.68/5.4
 *                448: 0.38, 0.82/65   512: 0.32, 0.84/53 (the synthesis starts to
 *                leave surface regions far from every joint unconstrained)
 *   nc factor    2: 0.52, 0.74   3: 0.43, 0.66   5: 0.43, 0.68
 * The kernel block's condition number (linear terms projected out) is 4e2 at
 * d 0.02, 1.9e3 at 0.04, 1.3e4 at 0.08, 1.5e5 at 0.15, so the analysis's
 * default SVD cutoff 1e-6 truncates nothing at d 0.04; 1e-4 at d 0.15 keeps
 * 309 of 384. A smooth field on a sphere (test_harmonic) instead wants d near
 * the singularity spacing: interior error 2.4e-3 at d 0.04, 3.8e-5 at 0.15. */
typedef struct mimic_basis_options {
    int na;             /* singularity points wanted; 0: 384 */
    double offset;      /* offset distance d as a fraction of the height; 0: 0.04 */
    double nc_factor;   /* collocation points = nc_factor·na (capped at the vertex
                           count); 0: 5 (NC_FACTOR) */
    double height;      /* model-unit height used to normalize; 0: the largest
                           bounding-box extent */
    int threads;        /* threads for the winding numbers; 0: 2 */
} mimic_basis_options;

/* Builds the harmonic basis of a rest mesh: v (nv×3 model units), tri
 * (ntri×3 indices into v; any triangle soup). Normalizes to height 1 about
 * the bounding-box centre, then
 *  - candidates: surface samples (vertices with area-weighted normals and
 *    triangle centroids with face normals, thinned by farthest-point
 *    sampling to 6·na) pushed by ±d along the normal; a candidate is kept
 *    when its distance to the surface is at least 0.8·d (it did not land near
 *    another part of the body) and its generalized winding number is < 1/2
 *    (outside; correct on soups, and both sides of an open sheet qualify);
 *  - singularities: farthest-point sample of the kept candidates, na of them
 *    (fewer only if fewer candidates exist: b->na says how many);
 *  - collocation: farthest-point sample of the vertices, nc_factor·na of
 *    them (all distinct positions when there are fewer).
 * Deterministic. opt may be NULL (defaults). Cost: O((nv+ntri)·na) for the
 * sampling plus O(6·na·ntri) for the winding numbers. */
mimic_result mimic_harmonic_basis_build(mimic_harmonic_basis *b, const double *v, int nv,
                                        const int *tri, int ntri,
                                        const mimic_basis_options *opt, mimic_error *err);

/* Squared distance from p to triangle (a, b, c) (any of them may be
 * degenerate). */
double mimic_point_triangle_dist2(const double p[3], const double a[3], const double b[3],
                                  const double c[3]);
#endif
