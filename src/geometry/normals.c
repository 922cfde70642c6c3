/* Area-weighted vertex normals (see normals.h). */
#include "geometry/normals.h"

#include <string.h>

void mimic_normal_sums(const double *p, const float *pf, const int *tri, int ntri, const int *slot,
                       int nslots, double *acc)
{
    memset(acc, 0, 3 * (size_t)nslots * sizeof *acc);
    for (int t = 0; t < ntri; t++) {
        const int *f = tri + 3 * (size_t)t;
        double e1[3], e2[3];
        for (int d = 0; d < 3; d++) {
            double a = p ? p[3 * (size_t)f[0] + d] : pf[3 * (size_t)f[0] + d];
            e1[d] = (p ? p[3 * (size_t)f[1] + d] : pf[3 * (size_t)f[1] + d]) - a;
            e2[d] = (p ? p[3 * (size_t)f[2] + d] : pf[3 * (size_t)f[2] + d]) - a;
        }
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]};
        for (int k = 0; k < 3; k++) {
            double *s = acc + 3 * (size_t)(slot ? slot[f[k]] : f[k]);
            for (int d = 0; d < 3; d++) s[d] += n[d];
        }
    }
}
