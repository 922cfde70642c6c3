/* Area-weighted vertex normals, the one implementation behind the
 * registration, the contact response, the inflated variant, GLB normals and
 * smooth rendering. */
#ifndef MIMIC_GEOMETRY_NORMALS_H
#define MIMIC_GEOMETRY_NORMALS_H

/* Sums each triangle's cross product (b − a) × (c − a), twice its area along
 * its normal, into the slots of its corners: acc[3·slot(v)..] for each
 * corner v, slot(v) = slot[v] (a mesh's weld: one normal per welded vertex,
 * so split corners agree) or v when slot is NULL. Positions: p (double) or,
 * when p is NULL, pf (float, each coordinate promoted before differencing);
 * tri: ntri×3 indices into them. acc: nslots×3, zeroed first; sums are left
 * unnormalised (a vertex of no triangle keeps 0). */
void mimic_normal_sums(const double *p, const float *pf, const int *tri, int ntri, const int *slot,
                       int nslots, double *acc);
#endif
