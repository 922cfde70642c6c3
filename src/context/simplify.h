/* A coarse copy of a mesh for coarse-to-fine work (the non-rigid ICP):
 * meshoptimizer's edge-collapse simplification (quadric error, topology
 * kept: collapses run along edges, so separate parts never merge) of the
 * welded surface. */
#ifndef MIMIC_CONTEXT_SIMPLIFY_H
#define MIMIC_CONTEXT_SIMPLIFY_H
#include "mimic.h"

/* Simplifies the welded surface of m (positions m->v, nv×3 raw) to about
 * `target` vertices (target ≥ 4). Fills *vid (*nvid welded ids of m that
 * remain, ascending) and *tri (*ntri×3 indices into vid, degenerate
 * triangles dropped); free both. A mesh with no more than `target` welded
 * vertices comes back whole. */
mimic_result mimic_simplify_welded(const mimic_mesh *m, int target, int **vid, int *nvid, int **tri,
                                   int *ntri, mimic_error *err);
#endif
