/* Triangle orientation repair: every shell wound consistently and outward,
 * so inside/outside (winding numbers), normals and offsets give the same
 * answer for a mesh, its reversed copy and a copy whose shells are wound
 * differently. */
#ifndef MIMIC_ORIENT_H
#define MIMIC_ORIENT_H
#include "mimic.h"

/* Reorients the ntri triangles tri (ntri×3 indices into v, nv×3 positions) in
 * place. weld (one welded id per raw vertex) says which raw vertices share a
 * position: adjacency is by welded vertices, so seams of UVs or normals do not
 * split a surface. Shells are the sets of triangles connected through
 * manifold edges (exactly two triangles; degenerate triangles, with a
 * repeated welded vertex, join none and are left as they are). Within a shell
 * each triangle is wound like the first one (lowest index) reached through
 * the manifold edges, breadth first; then a shell whose signed volume about
 * the centre of its bounding box is negative is flipped whole; a flat shell
 * (|volume| <= 1e-9 of the sum of its triangles' |volumes|) is wound so that
 * its triangle of least sorted welded ids runs through them in ascending
 * cyclic order. Flipping (a, b, c) gives (a, c, b). The
 * result depends only on the triangles as unordered sets: a copy with any
 * triangles flipped gets the same winding back. *flipped (may be NULL)
 * receives the number of triangles flipped. */
mimic_result mimic_orient_triangles(const double *v, const int *weld, int *tri, int ntri,
                                    int *flipped, mimic_error *err);
#endif
