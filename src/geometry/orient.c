#include "geometry/orient.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

/* A half-edge: corner e of triangle t (id 3t+e) to corner e+1, keyed by the
 * welded ids of its ends (lo < hi); up records which way t runs along it. */
typedef struct half_edge {
    int lo, hi, id, up;
} half_edge;

static int half_edge_cmp(const void *pa, const void *pb)
{
    const half_edge *a = pa, *b = pb;
    if (a->lo != b->lo) return a->lo < b->lo ? -1 : 1;
    if (a->hi != b->hi) return a->hi < b->hi ? -1 : 1;
    return (a->id > b->id) - (a->id < b->id);
}

/* (a - o) · ((b - o) × (c - o)): six times the signed volume of the
 * tetrahedron (o, a, b, c). Swapping b and c negates it exactly. */
static double tet6(const double *a, const double *b, const double *c, const double *o)
{
    double p[3], q[3], r[3];
    for (int k = 0; k < 3; k++) {
        p[k] = a[k] - o[k];
        q[k] = b[k] - o[k];
        r[k] = c[k] - o[k];
    }
    return p[0] * (q[1] * r[2] - q[2] * r[1]) + p[1] * (q[2] * r[0] - q[0] * r[2]) +
           p[2] * (q[0] * r[1] - q[1] * r[0]);
}

/* Whether triangle a's sorted welded ids come before triangle b's. */
static int tri_less(const int *weld, const int *tri, int a, int b)
{
    int s[2][3];
    for (int i = 0; i < 2; i++) {
        int *x = s[i], t = i ? b : a;
        for (int k = 0; k < 3; k++) x[k] = weld[tri[3 * t + k]];
        for (int j = 0; j < 2; j++)
            for (int k = 0; k < 2 - j; k++)
                if (x[k] > x[k + 1]) {
                    int w = x[k];
                    x[k] = x[k + 1];
                    x[k + 1] = w;
                }
    }
    for (int k = 0; k < 3; k++)
        if (s[0][k] != s[1][k]) return s[0][k] < s[1][k];
    return a < b;
}

mimic_result mimic_orient_triangles(const double *v, const int *weld, int *tri, int ntri,
                                    int *flipped, mimic_error *err)
{
    if (flipped) *flipped = 0;
    if (ntri <= 0) return MIMIC_OK;
    size_t n = (size_t)ntri;
    half_edge *he = mimic_calloc(3 * n, sizeof *he);
    int *nb = mimic_calloc(3 * n, sizeof *nb);      /* triangle across each edge, -1 */
    char *same = mimic_calloc(3 * n, 1);            /* it runs that edge our way */
    int *flip = mimic_calloc(n, sizeof *flip);      /* -1: not reached yet */
    int *shell = mimic_calloc(n, sizeof *shell);
    int *queue = mimic_calloc(n, sizeof *queue);
    double *box = mimic_calloc(6 * n, sizeof *box); /* per shell: lo[3], hi[3] */
    double *vol = mimic_calloc(2 * n, sizeof *vol);  /* per shell: signed, absolute sum */
    int *canon = mimic_calloc(n, sizeof *canon);     /* per shell: its canonical triangle */
    mimic_result rc = MIMIC_OK;
    if (!he || !nb || !same || !flip || !shell || !queue || !box || !vol || !canon) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (%d triangles)", ntri);
        goto done;
    }
    size_t nhe = 0;
    for (int t = 0; t < ntri; t++) {
        int w[3] = {weld[tri[3 * t]], weld[tri[3 * t + 1]], weld[tri[3 * t + 2]]};
        flip[t] = -1;
        for (int e = 0; e < 3; e++) nb[3 * t + e] = -1;
        if (w[0] == w[1] || w[1] == w[2] || w[2] == w[0]) continue;
        for (int e = 0; e < 3; e++) {
            int a = w[e], b = w[(e + 1) % 3];
            he[nhe++] = (half_edge){a < b ? a : b, a < b ? b : a, 3 * t + e, a < b};
        }
    }
    qsort(he, nhe, sizeof *he, half_edge_cmp);
    for (size_t i = 0; i < nhe;) {
        size_t j = i + 1;
        while (j < nhe && he[j].lo == he[i].lo && he[j].hi == he[i].hi) j++;
        if (j - i == 2) { /* manifold: exactly two triangles */
            nb[he[i].id] = he[i + 1].id / 3;
            nb[he[i + 1].id] = he[i].id / 3;
            same[he[i].id] = same[he[i + 1].id] = he[i].up == he[i + 1].up;
        }
        i = j;
    }
    /* Breadth first from the lowest unreached triangle: a neighbour that runs
       a shared edge the same way as its wound neighbour is wound the other
       way. Non-orientable shells keep the first winding found. */
    int nshell = 0;
    for (int seed = 0; seed < ntri; seed++) {
        if (flip[seed] >= 0) continue;
        int head = 0, tail = 0;
        flip[seed] = 0;
        queue[tail++] = seed;
        canon[nshell] = seed;
        while (head < tail) {
            int t = queue[head++];
            shell[t] = nshell;
            if (tri_less(weld, tri, t, canon[nshell])) canon[nshell] = t;
            for (int e = 0; e < 3; e++) {
                int u = nb[3 * t + e];
                if (u < 0 || flip[u] >= 0) continue;
                flip[u] = flip[t] ^ same[3 * t + e];
                queue[tail++] = u;
            }
        }
        nshell++;
    }
    for (int s = 0; s < nshell; s++)
        for (int k = 0; k < 3; k++) {
            box[6 * s + k] = INFINITY;
            box[6 * s + 3 + k] = -INFINITY;
        }
    for (int t = 0; t < ntri; t++)
        for (int c = 0; c < 3; c++)
            for (int k = 0; k < 3; k++) {
                double x = v[3 * (size_t)tri[3 * t + c] + k];
                double *b = box + 6 * (size_t)shell[t];
                b[k] = fmin(b[k], x);
                b[3 + k] = fmax(b[3 + k], x);
            }
    /* Signed volume as wound, about the shell's bounding-box centre (the same
       for any closed shell; for an open one a fair guess of "outward"), summed
       in triangle order so that a reversed copy gets exactly its negative. */
    for (int t = 0; t < ntri; t++) {
        const double *b = box + 6 * (size_t)shell[t];
        double o[3] = {0.5 * (b[0] + b[3]), 0.5 * (b[1] + b[4]), 0.5 * (b[2] + b[5])};
        const double *p0 = v + 3 * (size_t)tri[3 * t], *p1 = v + 3 * (size_t)tri[3 * t + 1],
                     *p2 = v + 3 * (size_t)tri[3 * t + 2];
        double d = flip[t] ? tet6(p0, p2, p1, o) : tet6(p0, p1, p2, o);
        vol[2 * shell[t]] += d;
        vol[2 * shell[t] + 1] += fabs(d);
    }
    /* A flat shell (its volume rounding noise, whose sign the order of the
       sum decides) is wound so that its canonical triangle, the one with the
       least sorted welded ids, runs through them in ascending cyclic order:
       arbitrary, but the same for any winding of the input. */
    for (int s = 0; s < nshell; s++) {
        int t = canon[s];
        if (fabs(vol[2 * s]) > 1e-9 * vol[2 * s + 1]) {
            vol[2 * s] = vol[2 * s] < 0 ? -1 : 1;
            continue;
        }
        int x = weld[tri[3 * t]], y = weld[tri[3 * t + 1 + flip[t]]], z = weld[tri[3 * t + 2 - flip[t]]];
        if (x == y || y == z || z == x) { /* a lone degenerate triangle: no area, left alone */
            vol[2 * s] = 1;
            continue;
        }
        vol[2 * s] = (x < y && y < z) || (y < z && z < x) || (z < x && x < y) ? 1 : -1;
    }
    int nflip = 0;
    for (int t = 0; t < ntri; t++) {
        if (flip[t] ^ (vol[2 * shell[t]] < 0)) {
            int s = tri[3 * t + 1];
            tri[3 * t + 1] = tri[3 * t + 2];
            tri[3 * t + 2] = s;
            nflip++;
        }
    }
    if (flipped) *flipped = nflip;
done:
    free(he);
    free(nb);
    free(same);
    free(flip);
    free(shell);
    free(queue);
    free(box);
    free(vol);
    free(canon);
    return rc;
}
