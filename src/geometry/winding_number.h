/* Generalized winding number (Jacobson, Kavan, Sorkine-Hornung 2013): the
 * signed solid angle of a triangle soup seen from a point, divided by 4π.
 * It is 1 inside and 0 outside a closed, consistently oriented surface, 1/2
 * on it, and degrades gracefully on holes, overlaps and non-manifold soups
 * (two overlapping closed meshes give 2 where both contain the point), so
 * "inside" is w >= 1/2. A mesh wound inward gives -1 inside, so
 * mimic_mesh_finish winds every mesh's triangles outward first
 * (geometry/orient.h). */
#ifndef MIMIC_WINDING_NUMBER_H
#define MIMIC_WINDING_NUMBER_H
#include "mimic.h"

/* Winding number at p of the triangles tri (ntri×3 indices into v, nv×3
 * row-major positions). Exact sum over all triangles, O(ntri). A triangle
 * whose plane contains p (to a relative 1e-12, including p on it)
 * contributes 0, the average of its two one-sided limits, so a point inside a
 * face of a closed mesh gets 1/2 (at a vertex or an edge: the solid angle the
 * rest of the mesh subtends). */
double mimic_winding_number(const double *v, const int *tri, int ntri, const double p[3]);

/* Winding numbers of nq query points q (nq×3) into out (nq), split over
 * `threads` POSIX threads (<= 1: the calling thread only). From 2048
 * triangles on, a triangle tree with far nodes taken as dipoles (Barill et
 * al. 2018, order 1) replaces the exact sum: near the surface leaves are
 * summed exactly; nodes are opened within 4 radii, and the error measured on
 * a real soup stays below 0.02, far inside the 1/2 margin of an
 * inside/outside test. */
mimic_result mimic_winding_numbers(const double *v, const int *tri, int ntri, const double *q,
                                   int nq, int threads, double *out, mimic_error *err);
/* The same, for queries one at a time: a tree over the triangles (exact sums
 * below 2048 triangles). v and tri must outlive it. */
typedef struct mimic_winding_tree mimic_winding_tree;
mimic_result mimic_winding_tree_build(mimic_winding_tree **t, const double *v, const int *tri,
                                      int ntri, mimic_error *err);
double mimic_winding_tree_query(const mimic_winding_tree *t, const double p[3]);
void mimic_winding_tree_free(mimic_winding_tree *t);
#endif
