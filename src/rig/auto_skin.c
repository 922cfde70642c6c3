/* Automatic weights, nearest bone only: a placeholder that the bone-heat
 * implementation replaces (same contract, include/mimic.h). */
#include <math.h>
#include <stdlib.h>
#include "mimic.h"
#include "util/util.h"
mimic_result mimic_auto_skin(const mimic_mesh *m, const double *verts, const mimic_skeleton *s,
                             const double *joints, const unsigned char *deforming,
                             const mimic_auto_skin_options *opt, mimic_skin *out, mimic_error *err)
{
    (void)opt;
    if (!verts) verts = m->v;
    int nj = s->njoints;
    out->nv = m->nv;
    out->start = mimic_calloc((size_t)m->nv + 1, sizeof(int));
    out->joint = mimic_calloc((size_t)m->nv, sizeof(int));
    out->weight = mimic_calloc((size_t)m->nv, sizeof(float));
    for (int i = 0; i < m->nv; i++) {
        double best = INFINITY; int bj = 0;
        for (int c = 0; c < nj; c++) {
            int p = s->joints[c].parent; if (p < 0) continue;
            if (deforming && !deforming[p]) continue;
            const double *a = joints ? joints + 3 * p : s->joints[p].pos, *b = joints ? joints + 3 * c : s->joints[c].pos;
            double ab[3], ap[3], l2 = 0, t = 0;
            for (int k = 0; k < 3; k++) { ab[k] = b[k] - a[k]; ap[k] = verts[3 * i + k] - a[k]; l2 += ab[k] * ab[k]; t += ab[k] * ap[k]; }
            t = l2 > 0 ? t / l2 : 0; t = t < 0 ? 0 : t > 1 ? 1 : t;
            double d = 0; for (int k = 0; k < 3; k++) { double q = ap[k] - t * ab[k]; d += q * q; }
            if (d < best) { best = d; bj = p; }
        }
        out->joint[i] = bj; out->weight[i] = 1; out->start[i + 1] = i + 1;
    }
    (void)err;
    return MIMIC_OK;
}
