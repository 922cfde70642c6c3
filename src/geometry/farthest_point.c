#include "geometry/farthest_point.h"
#include <math.h>
#include <stdlib.h>
#include "util/util.h"

static double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* The points are bucketed in a uniform grid, and each cell keeps its largest
 * distance to the samples (and the lowest index reaching it). A new sample
 * can only lower the distances of cells whose box is nearer to it than their
 * largest distance, so most cells are skipped once the samples are dense;
 * the choice is the same as the plain O(n·k) scan's, tie for tie. */
typedef struct cell {
    int first, count;       /* into the sorted point order */
    double lo[3], hi[3];    /* box of its points */
    double maxd;            /* largest distance² to the samples */
    int arg;                /* lowest index with that distance */
} cell;

static void cell_scan(cell *c, const int *order, const double *d)
{
    c->maxd = 0;
    c->arg = -1;
    for (int k = c->first; k < c->first + c->count; k++) {
        int i = order[k];   /* ascending within the cell */
        if (d[i] > c->maxd) {
            c->maxd = d[i];
            c->arg = i;
        }
    }
}

static double box_dist2(const cell *c, const double *s)
{
    double e = 0;
    for (int k = 0; k < 3; k++) {
        double t = s[k] < c->lo[k] ? c->lo[k] - s[k] : s[k] > c->hi[k] ? s[k] - c->hi[k] : 0;
        e += t * t;
    }
    return e;
}

mimic_result mimic_farthest_point_sample(const double *p, int n, int k, int *out, int *count,
                                         mimic_error *err)
{
    *count = 0;
    if (n < 0 || k < 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "farthest-point sampling: negative count");
    if (n == 0 || k == 0) return MIMIC_OK;
    double lo[3], hi[3];
    for (int j = 0; j < 3; j++) lo[j] = hi[j] = p[j];
    for (int i = 1; i < n; i++)
        for (int j = 0; j < 3; j++) {
            lo[j] = fmin(lo[j], p[3 * i + j]);
            hi[j] = fmax(hi[j], p[3 * i + j]);
        }
    /* About 16 points a cell for points spread through the box; a surface
     * fills fewer cells, more densely. */
    int dim[3], ncell = 1;
    double ext = fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2])), step;
    int g = (int)ceil(cbrt(n / 16.0));
    step = ext > 0 && isfinite(ext) ? ext / (g > 0 ? g : 1) : 1;
    for (int j = 0; j < 3; j++) {
        double e = (hi[j] - lo[j]) / step;
        dim[j] = isfinite(e) ? (int)fmin(fmax(e, 0.0), 1023.0) + 1 : 1;
        ncell *= dim[j];
    }
    double *d = mimic_calloc((size_t)n, sizeof *d);
    int *cid = mimic_calloc((size_t)n, sizeof *cid);
    int *order = mimic_calloc((size_t)n, sizeof *order);
    int *start = mimic_calloc((size_t)ncell + 1, sizeof *start);
    cell *cells = NULL;
    if (!d || !cid || !order || !start) goto oom;
    for (int i = 0; i < n; i++) {
        int c = 0;
        for (int j = 2; j >= 0; j--) {
            int q = (int)((p[3 * i + j] - lo[j]) / step);
            q = q < 0 ? 0 : q >= dim[j] ? dim[j] - 1 : q;
            c = c * dim[j] + q;
        }
        cid[i] = c;
        start[c + 1]++;
    }
    int nc = 0;
    for (int c = 0; c < ncell; c++) nc += start[c + 1] > 0;
    for (int c = 0; c < ncell; c++) start[c + 1] += start[c];
    cells = mimic_calloc((size_t)nc + 1, sizeof *cells);
    if (!cells) goto oom;
    for (int i = 0; i < n; i++) order[start[cid[i]]++] = i;   /* stable: ascending per cell */
    for (int c = ncell; c > 0; c--) start[c] = start[c - 1];
    start[0] = 0;
    int m = 0;
    for (int c = 0; c < ncell; c++) {
        if (start[c + 1] == start[c]) continue;
        cell *C = &cells[m++];
        C->first = start[c];
        C->count = start[c + 1] - start[c];
        for (int j = 0; j < 3; j++) C->lo[j] = C->hi[j] = p[3 * order[C->first] + j];
        for (int q = C->first + 1; q < C->first + C->count; q++)
            for (int j = 0; j < 3; j++) {
                C->lo[j] = fmin(C->lo[j], p[3 * order[q] + j]);
                C->hi[j] = fmax(C->hi[j], p[3 * order[q] + j]);
            }
    }
    double c[3] = {0, 0, 0};
    for (int i = 0; i < n; i++)
        for (int j = 0; j < 3; j++) c[j] += p[3 * i + j] / n;
    int best = 0;
    for (int i = 0; i < n; i++) {
        d[i] = dist2(p + 3 * i, c);
        if (d[i] > d[best]) best = i;
    }
    m = 0;
    while (m < k) {
        out[m++] = best;
        const double *s = p + 3 * best;
        int next = -1;
        double far = 0.0;
        for (int q = 0; q < nc; q++) {
            cell *C = &cells[q];
            /* The margin covers rounding: a skipped cell's points are surely
             * no nearer to s than their distance already is. */
            if (m == 1 || box_dist2(C, s) * (1 - 1e-9) < C->maxd) {
                for (int t = C->first; t < C->first + C->count; t++) {
                    int i = order[t];
                    double e = dist2(p + 3 * i, s);
                    if (m == 1 || e < d[i]) d[i] = e;
                }
                cell_scan(C, order, d);
            }
            if (C->maxd > far || (C->maxd == far && C->arg >= 0 && C->arg < next)) {
                far = C->maxd;
                next = C->arg;
            }
        }
        if (next < 0) break;        /* every point coincides with a sample */
        best = next;
    }
    free(d);
    free(cid);
    free(order);
    free(start);
    free(cells);
    *count = m;
    return MIMIC_OK;
oom:
    free(d);
    free(cid);
    free(order);
    free(start);
    return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (%d points)", n);
}
