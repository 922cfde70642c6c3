/* Farthest-point sampling: a deterministic, near-uniform subset of a point
 * set (each new sample is the point farthest from those already chosen). */
#ifndef MIMIC_FARTHEST_POINT_H
#define MIMIC_FARTHEST_POINT_H
#include "mimic.h"

/* Chooses up to k of the n points p (n×3, row-major) and writes their indices
 * to out (room for k), in the order chosen; *count receives how many. The
 * first sample is the point farthest from the centroid; ties go to the lowest
 * index. Sampling stops early once every point coincides with a sample
 * (duplicated positions are never chosen twice), so *count <= min(k, number
 * of distinct positions). O(n·k) time, O(n) extra memory. */
mimic_result mimic_farthest_point_sample(const double *p, int n, int k, int *out, int *count,
                                         mimic_error *err);
#endif
