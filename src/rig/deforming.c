/* Which joints of a joints file may take skin weight: see auto_skin.h. */
#include <stdlib.h>
#include <string.h>

#include "geometry/winding_number.h"
#include "rig/auto_skin.h"
#include "util/util.h"

mimic_result mimic_inside_joints(const mimic_mesh *m, const mimic_skeleton *s, int threads,
                                 unsigned char *def, mimic_error *err) {
    int n = s->njoints;
    /* Per joint: itself and 3 points of the segment from its parent. */
    double *q = mimic_calloc(12 * (size_t)n, sizeof *q), *wn = mimic_calloc(4 * (size_t)n, sizeof *wn);
    if (!q || !wn) {
        free(q); free(wn);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int j = 0; j < n; j++) {
        const double *a = s->joints[s->joints[j].parent >= 0 ? s->joints[j].parent : j].pos, *b = s->joints[j].pos;
        for (int t = 0; t < 4; t++)
            for (int k = 0; k < 3; k++) q[12 * j + 3 * t + k] = a[k] + (t + 1) * 0.25 * (b[k] - a[k]);
    }
    mimic_result r = mimic_winding_numbers(m->v, m->tri, m->ntri, q, 4 * n, threads > 0 ? threads : MIMIC_DEFAULT_THREADS, wn, err);
    int any = 0;
    for (int j = 0; j < n && !r; j++) {
        def[j] = 1;
        for (int t = 0; t < 4; t++) def[j] &= wn[4 * j + t] >= 0.5;
        any |= def[j];
    }
    if (!r && !any) memset(def, 1, (size_t)n);
    free(q);
    free(wn);
    return r;
}
