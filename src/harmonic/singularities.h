/* Placement of the MFS singularity points and collocation points of a mesh
 * (METHOD.md §1). */
#ifndef MIMIC_SINGULARITIES_H
#define MIMIC_SINGULARITIES_H
#include "harmonic/mfs.h"

typedef struct mimic_basis_options {
    int na;             /* singularity points wanted; 0: 384 */
    double offset;      /* offset distance d as a fraction of the height; 0: 0.04 */
    double nc_factor;   /* collocation points = nc_factor·na (capped at the vertex
                           count); 0: 5 */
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
