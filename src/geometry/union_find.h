/* Disjoint sets over 0..n-1 in a parent array (components of meshes,
 * welded shells, colour labels). */
#ifndef MIMIC_GEOMETRY_UNION_FIND_H
#define MIMIC_GEOMETRY_UNION_FIND_H

/* parent[i] = i for the n elements. */
void mimic_uf_init(int *parent, int n);
/* The root of x's set, halving the path on the way. */
int mimic_uf_find(int *parent, int x);
#endif
