/* Spatial queries on a triangle mesh through Embree: closest surface point,
 * first ray hit and segment-crossing tests. Used by the segmentation
 * (visibility of a bone from a vertex), the non-rigid ICP (closest points),
 * the Context Graph (edges through the body), automatic weights, joint
 * placement and the evaluation's measures. */
#ifndef MIMIC_GEOMETRY_BVH_H
#define MIMIC_GEOMETRY_BVH_H
#include "mimic.h"

typedef struct mimic_bvh {
    void *device;           /* RTCDevice */
    void *scene;            /* RTCScene */
    void *geom;             /* RTCGeometry (kept to update vertices) */
    int nv, ntri;
    double *v;              /* nv×3 copy of the positions, double precision */
    int *tri;               /* ntri×3 copy of the vertex indices */
    float *fv;              /* Embree's vertex buffer (nv×3, padded) */
} mimic_bvh;

/* Builds the structure over `ntri` triangles `tri` (ntri×3 indices into the
 * nv×3 positions v). Triangles with an index outside [0, nv) are refused.
 * Degenerate triangles are allowed (Embree skips them for rays, the closest
 * point query handles them). Free with mimic_bvh_free. */
mimic_result mimic_bvh_build(mimic_bvh *b, const double *v, int nv, const int *tri, int ntri,
                             mimic_error *err);

/* Replaces the positions (nv×3, same count and triangles) and rebuilds. */
void mimic_bvh_update(mimic_bvh *b, const double *v);

void mimic_bvh_free(mimic_bvh *b);

/* Closest point on the surface to p within max_dist (<= 0: unbounded).
 * Returns 1 and fills out_p (3), *out_tri (triangle index), out_bary (3
 * barycentrics of the triangle's vertices, summing to 1) and *out_dist when
 * found (any output may be NULL); 0 when no triangle lies within max_dist. */
int mimic_bvh_closest(const mimic_bvh *b, const double p[3], double max_dist, double out_p[3],
                      int *out_tri, double out_bary[3], double *out_dist);

/* First hit of the ray o + t·d (d need not be unit), t in (tmin, tmax).
 * Returns 1 and fills *t, *tri (either may be NULL) on a hit, else 0. */
int mimic_bvh_ray(const mimic_bvh *b, const double o[3], const double d[3], double tmin,
                  double tmax, double *t, int *tri);

/* 1 if the open segment a→c crosses the surface, ignoring `eps` (model
 * units) at both ends so that segments starting or ending on the surface do
 * not count their own endpoints. */
int mimic_bvh_segment_hits(const mimic_bvh *b, const double a[3], const double c[3], double eps);

/* Closest point to p on triangle (a, b, c): fills q (3) and bary (3) with
 * q = bary[0]·a + bary[1]·b + bary[2]·c; returns the squared distance.
 * Degenerate triangles give the closest point on their edges. */
double mimic_closest_on_triangle(const double p[3], const double a[3], const double b[3],
                                 const double c[3], double q[3], double bary[3]);
#endif
