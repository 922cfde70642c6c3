/* Up-direction detection: from a skeleton's root-to-head direction, else
 * from the shape of the mesh (mimic_detect_up_mesh, see mimic.h). */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "mimic.h"

/* Occupancy grid cells along the longest extent, for the mirror test. */
#define GRID 24

static int name_has(const char *name, const char *word)
{
    char low[MIMIC_NAME_MAX];
    size_t k = 0;
    for (; name[k] && k + 1 < sizeof low; k++) low[k] = (char)tolower((unsigned char)name[k]);
    low[k] = 0;
    return strstr(low, word) != NULL;
}

mimic_up mimic_detect_up_mesh(const double *v, int nv)
{
    if (nv <= 0) return MIMIC_UP_Y;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    double mean[3] = {0, 0, 0};
    for (int i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++) {
            double x = v[3 * (size_t)i + k];
            lo[k] = fmin(lo[k], x);
            hi[k] = fmax(hi[k], x);
            mean[k] += x / nv;
        }
    double emax = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2]));
    if (!(emax > 0) || !isfinite(emax)) return MIMIC_UP_Y;
    /* Occupancy of cubic cells; its mirror image across each axis's middle
     * overlaps it (IoU) much more for the lateral axis than for the up axis. */
    double cell = emax / GRID;
    int n[3];
    for (int k = 0; k < 3; k++) n[k] = (int)((hi[k] - lo[k]) / cell) + 1;
    unsigned char *occ = calloc((size_t)n[0] * n[1] * n[2], 1);
    double score[3];
    for (int a = 0; a < 3; a++) score[a] = (hi[a] - lo[a]) / emax;
    if (occ) {
        for (int i = 0; i < nv; i++) {
            int c[3];
            for (int k = 0; k < 3; k++) {
                c[k] = (int)((v[3 * (size_t)i + k] - lo[k]) / cell);
                if (c[k] >= n[k]) c[k] = n[k] - 1;
            }
            occ[((size_t)c[0] * n[1] + c[1]) * n[2] + c[2]] = 1;
        }
        for (int a = 0; a < 3; a++) {
            long inter = 0, uni = 0;
            for (int x = 0; x < n[0]; x++)
                for (int y = 0; y < n[1]; y++)
                    for (int z = 0; z < n[2]; z++) {
                        int c[3] = {x, y, z};
                        int o = occ[((size_t)x * n[1] + y) * n[2] + z];
                        c[a] = n[a] - 1 - c[a];
                        int m = occ[((size_t)c[0] * n[1] + c[1]) * n[2] + c[2]];
                        inter += o && m;
                        uni += o || m;
                    }
            score[a] *= 1 - (double)inter / (double)(uni ? uni : 1);
        }
        free(occ);
    }
    /* Long and asymmetric: a T-pose's arm span may exceed its height, but
     * its mirror image is nearly itself. */
    int a = 0;
    for (int k = 1; k < 3; k++)
        if (score[k] > score[a]) a = k;
    /* The vertices' mean lies on the head's side of the middle. */
    return mimic_up_make(a, mean[a] >= 0.5 * (lo[a] + hi[a]) ? 1 : -1);
}

mimic_up mimic_detect_up(const mimic_character *c)
{
    const mimic_skeleton *s = &c->skel;
    if (s->njoints >= 2) {
        int head = -1;
        for (int j = 0; j < s->njoints && head < 0; j++)
            if (name_has(s->joints[j].name, "head")) head = j;
        if (head > 0) {
            double d[3];
            int a = 0;
            for (int k = 0; k < 3; k++) d[k] = s->joints[head].pos[k] - s->joints[0].pos[k];
            for (int k = 1; k < 3; k++)
                if (fabs(d[k]) > fabs(d[a])) a = k;
            if (d[a] != 0) return mimic_up_make(a, d[a] > 0 ? 1 : -1);
        }
    }
    if (c->mesh.nv > 0) return mimic_detect_up_mesh(c->mesh.v, c->mesh.nv);
    /* A joints file alone: its joints stand for the mesh. */
    double *p = s->njoints ? malloc((size_t)s->njoints * 3 * sizeof *p) : NULL;
    if (!p) return MIMIC_UP_Y;
    for (int j = 0; j < s->njoints; j++) memcpy(p + 3 * j, s->joints[j].pos, sizeof s->joints[j].pos);
    mimic_up up = mimic_detect_up_mesh(p, s->njoints);
    free(p);
    return up;
}
