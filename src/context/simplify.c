/* Welded-surface simplification through meshoptimizer; see simplify.h. */
#include "context/simplify.h"

#include <meshoptimizer.h>
#include <stdlib.h>

#include "util/util.h"

mimic_result mimic_simplify_welded(const mimic_mesh *m, int target, int **vid, int *nvid, int **tri,
                                   int *ntri, mimic_error *err)
{
    *vid = *tri = NULL;
    *nvid = *ntri = 0;
    int nw = m->nwelded;
    float *p = mimic_calloc(3 * (size_t)nw + 1, sizeof *p);
    unsigned *idx = mimic_calloc(3 * (size_t)m->ntri + 1, sizeof *idx);
    unsigned *out = mimic_calloc(3 * (size_t)m->ntri + 1, sizeof *out);
    int *map = mimic_calloc((size_t)nw + 1, sizeof *map);
    mimic_result r = MIMIC_OK;
    if (!p || !idx || !out || !map) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++) p[3 * (size_t)m->weld[i] + k] = (float)m->v[3 * (size_t)i + k];
    size_t ni = 0;
    for (int t = 0; t < m->ntri; t++) {
        unsigned a = m->weld[m->tri[3 * t]], b = m->weld[m->tri[3 * t + 1]], c = m->weld[m->tri[3 * t + 2]];
        if (a == b || b == c || a == c) continue;
        idx[ni++] = a;
        idx[ni++] = b;
        idx[ni++] = c;
    }
    size_t no = ni;
    if (nw > target) {
        /* Closed surfaces have about two triangles a vertex; the error bound
         * (a fraction of the mesh's extent) only stops collapses that would
         * move the surface by more than that. */
        size_t want = (size_t)((double)ni * target / nw) / 3 * 3;
        no = meshopt_simplify(out, idx, ni, p, (size_t)nw, 3 * sizeof *p, want < 12 ? 12 : want, 0.02f, 0,
                              NULL);
    } else {
        for (size_t k = 0; k < ni; k++) out[k] = idx[k];
    }
    for (int i = 0; i < nw; i++) map[i] = -1;
    for (size_t k = 0; k < no; k++) map[out[k]] = 0;
    int n = 0;
    for (int i = 0; i < nw; i++)
        if (map[i] == 0) map[i] = n++;
    *vid = mimic_calloc((size_t)n + 1, sizeof **vid);
    *tri = mimic_calloc(no + 1, sizeof **tri);
    if (!*vid || !*tri) {
        free(*vid);
        free(*tri);
        *vid = *tri = NULL;
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int i = 0; i < nw; i++)
        if (map[i] >= 0) (*vid)[map[i]] = i;
    for (size_t k = 0; k < no; k++) (*tri)[k] = map[out[k]];
    *nvid = n;
    *ntri = (int)(no / 3);
done:
    free(p);
    free(idx);
    free(out);
    free(map);
    return r;
}
