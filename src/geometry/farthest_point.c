#include "geometry/farthest_point.h"
#include <stdlib.h>
#include "util/util.h"

static double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

mimic_result mimic_farthest_point_sample(const double *p, int n, int k, int *out, int *count,
                                         mimic_error *err)
{
    *count = 0;
    if (n < 0 || k < 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "farthest-point sampling: negative count");
    if (n == 0 || k == 0) return MIMIC_OK;
    double *d = mimic_calloc((size_t)n, sizeof *d);
    if (!d) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (%d points)", n);
    double c[3] = {0, 0, 0};
    for (int i = 0; i < n; i++)
        for (int j = 0; j < 3; j++) c[j] += p[3 * i + j] / n;
    int best = 0;
    for (int i = 0; i < n; i++) {
        d[i] = dist2(p + 3 * i, c);
        if (d[i] > d[best]) best = i;
    }
    int m = 0;
    while (m < k) {
        out[m++] = best;
        const double *s = p + 3 * best;
        int next = -1;
        double far = 0.0;
        for (int i = 0; i < n; i++) {
            double e = dist2(p + 3 * i, s);
            if (m == 1 || e < d[i]) d[i] = e;
            if (d[i] > far) { far = d[i]; next = i; }
        }
        if (next < 0) break;        /* every point coincides with a sample */
        best = next;
    }
    free(d);
    *count = m;
    return MIMIC_OK;
}
