#include "geometry/winding_number.h"
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

double mimic_winding_number(const double *v, const int *tri, int ntri, const double p[3])
{
    double sum = 0.0;
    for (int t = 0; t < ntri; t++) {
        double a[3], b[3], c[3];
        const double *pa = v + 3 * tri[3 * t], *pb = v + 3 * tri[3 * t + 1],
                     *pc = v + 3 * tri[3 * t + 2];
        for (int k = 0; k < 3; k++) {
            a[k] = pa[k] - p[k];
            b[k] = pb[k] - p[k];
            c[k] = pc[k] - p[k];
        }
        double det = a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
                     a[2] * (b[0] * c[1] - b[1] * c[0]);
        double la = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
        double lb = sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
        double lc = sqrt(c[0] * c[0] + c[1] * c[1] + c[2] * c[2]);
        /* p in the triangle's plane (to rounding): the one-sided limits ±2π
           average to 0, so a point on a closed surface gets exactly 1/2. */
        if (fabs(det) <= 1e-12 * la * lb * lc) continue;
        double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
        double bc = b[0] * c[0] + b[1] * c[1] + b[2] * c[2];
        double ca = c[0] * a[0] + c[1] * a[1] + c[2] * a[2];
        /* Van Oosterom & Strackee: tan(Ω/2) = det / denominator. */
        sum += 2.0 * atan2(det, la * lb * lc + ab * lc + bc * la + ca * lb);
    }
    return sum / (4.0 * M_PI);
}

/* Many queries on a large mesh use the hierarchy of Barill et al. 2018
 * ("Fast winding numbers for soups and clouds"), order 1: a node of the
 * triangle tree seen from farther than BETA times its radius contributes its
 * dipole, N·(c − p)/(4π|c − p|³), with N the sum of the triangles' area
 * vectors and c their area-weighted centre; nearer nodes are opened, leaves
 * summed exactly. Against the exact sum on BCN_Epileptic (5126 triangles),
 * max difference: BETA 2: 0.10, 3: 0.034, 4: 0.014 (tests/test_harmonic.c). */
#define WN_TREE_MIN 2048    /* fewer triangles: the exact sum is as fast */
#define WN_LEAF 8
#define WN_BETA 4.0

typedef struct wn_node {
    double c[3], n[3], r;
    int first, count;       /* triangles order[first .. first+count) */
    int left, right;        /* children, -1 for a leaf */
} wn_node;

struct mimic_winding_tree {
    const double *v;
    const int *tri;
    int ntri;
    wn_node *node;          /* NULL below WN_TREE_MIN triangles: exact sums */
    int nnode;
    int *order;             /* triangle ids, grouped by leaf */
    double *cen;            /* ntri×3 centroids */
};
typedef struct mimic_winding_tree wn_tree;

static int wn_build(wn_tree *t, const double *v, const int *tri, int first, int count)
{
    int id = t->nnode++;
    wn_node *nd = &t->node[id];
    memset(nd, 0, sizeof *nd);
    nd->first = first;
    nd->count = count;
    nd->left = nd->right = -1;
    double area = 0, lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = first; i < first + count; i++) {
        const int *f = tri + 3 * t->order[i];
        const double *a = v + 3 * f[0], *b = v + 3 * f[1], *c = v + 3 * f[2];
        double u[3], w[3];
        for (int k = 0; k < 3; k++) {
            u[k] = b[k] - a[k];
            w[k] = c[k] - a[k];
        }
        double an[3] = {0.5 * (u[1] * w[2] - u[2] * w[1]), 0.5 * (u[2] * w[0] - u[0] * w[2]),
                        0.5 * (u[0] * w[1] - u[1] * w[0])};
        double ar = sqrt(an[0] * an[0] + an[1] * an[1] + an[2] * an[2]);
        const double *ce = t->cen + 3 * t->order[i];
        for (int k = 0; k < 3; k++) {
            nd->n[k] += an[k];
            nd->c[k] += ar * ce[k];
            lo[k] = fmin(lo[k], ce[k]);
            hi[k] = fmax(hi[k], ce[k]);
        }
        area += ar;
    }
    for (int k = 0; k < 3; k++)
        nd->c[k] = area > 0 ? nd->c[k] / area : 0.5 * (lo[k] + hi[k]);
    for (int i = first; i < first + count; i++) {
        const int *f = tri + 3 * t->order[i];
        for (int j = 0; j < 3; j++) {
            const double *p = v + 3 * f[j];
            double d = sqrt((p[0] - nd->c[0]) * (p[0] - nd->c[0]) + (p[1] - nd->c[1]) * (p[1] - nd->c[1]) +
                            (p[2] - nd->c[2]) * (p[2] - nd->c[2]));
            if (d > nd->r) nd->r = d;
        }
    }
    if (count <= WN_LEAF) return id;
    /* Split at the middle of the widest centroid extent (partition in place). */
    int ax = 0;
    for (int k = 1; k < 3; k++)
        if (hi[k] - lo[k] > hi[ax] - lo[ax]) ax = k;
    double mid = 0.5 * (lo[ax] + hi[ax]);
    int i = first, j = first + count - 1;
    while (i <= j) {
        if (t->cen[3 * t->order[i] + ax] < mid) i++;
        else {
            int s = t->order[i];
            t->order[i] = t->order[j];
            t->order[j--] = s;
        }
    }
    int nl = i - first;
    if (nl == 0 || nl == count) nl = count / 2; /* equal centroids */
    int l = wn_build(t, v, tri, first, nl);
    int r = wn_build(t, v, tri, first + nl, count - nl);
    t->node[id].left = l;
    t->node[id].right = r;
    return id;
}

static double wn_query(const wn_tree *t, const double *v, const int *tri, int id, const double p[3])
{
    const wn_node *nd = &t->node[id];
    double d[3] = {nd->c[0] - p[0], nd->c[1] - p[1], nd->c[2] - p[2]};
    double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
    if (r2 > WN_BETA * WN_BETA * nd->r * nd->r)
        return (nd->n[0] * d[0] + nd->n[1] * d[1] + nd->n[2] * d[2]) / (4.0 * M_PI * r2 * sqrt(r2));
    if (nd->left < 0) {
        double s = 0;
        for (int i = nd->first; i < nd->first + nd->count; i++)
            s += mimic_winding_number(v, tri + 3 * t->order[i], 1, p);
        return s;
    }
    return wn_query(t, v, tri, nd->left, p) + wn_query(t, v, tri, nd->right, p);
}

mimic_result mimic_winding_tree_build(mimic_winding_tree **out, const double *v, const int *tri,
                                      int ntri, mimic_error *err)
{
    wn_tree *t = calloc(1, sizeof *t);
    if (!t) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    t->v = v;
    t->tri = tri;
    t->ntri = ntri;
    if (ntri >= WN_TREE_MIN) {
        t->node = mimic_calloc(2 * (size_t)ntri, sizeof *t->node);
        t->order = mimic_calloc((size_t)ntri, sizeof *t->order);
        t->cen = mimic_calloc(3 * (size_t)ntri, sizeof *t->cen);
        if (!t->node || !t->order || !t->cen) {
            mimic_winding_tree_free(t);
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        }
        for (int i = 0; i < ntri; i++) {
            t->order[i] = i;
            for (int k = 0; k < 3; k++)
                t->cen[3 * i + k] = (v[3 * tri[3 * i] + k] + v[3 * tri[3 * i + 1] + k] +
                                     v[3 * tri[3 * i + 2] + k]) / 3.0;
        }
        wn_build(t, v, tri, 0, ntri);
    }
    *out = t;
    return MIMIC_OK;
}

double mimic_winding_tree_query(const mimic_winding_tree *t, const double p[3])
{
    return t->node ? wn_query(t, t->v, t->tri, 0, p) : mimic_winding_number(t->v, t->tri, t->ntri, p);
}

void mimic_winding_tree_free(mimic_winding_tree *t)
{
    if (!t) return;
    free(t->node);
    free(t->order);
    free(t->cen);
    free(t);
}

typedef struct wn_job {
    const double *q;
    int first, last;
    const wn_tree *tree;
    double *out;
} wn_job;

static void *wn_run(void *arg)
{
    wn_job *j = arg;
    for (int i = j->first; i < j->last; i++) j->out[i] = mimic_winding_tree_query(j->tree, j->q + 3 * i);
    return NULL;
}

mimic_result mimic_winding_numbers(const double *v, const int *tri, int ntri, const double *q,
                                   int nq, int threads, double *out, mimic_error *err)
{
    if (nq < 0 || ntri < 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "winding numbers: negative count");
    if (threads < 1) threads = 1;
    if (threads > 64) threads = 64;
    if (threads > nq) threads = nq > 0 ? nq : 1;
    if (nq <= 16) { /* a few queries: not worth a tree */
        for (int i = 0; i < nq; i++) out[i] = mimic_winding_number(v, tri, ntri, q + 3 * i);
        return MIMIC_OK;
    }
    wn_tree *tree;
    mimic_result r = mimic_winding_tree_build(&tree, v, tri, ntri, err);
    if (r) return r;
    wn_job jobs[64];
    pthread_t tid[64];
    int started[64] = {0};
    for (int t = 0; t < threads; t++)
        jobs[t] = (wn_job){q, (int)((long long)nq * t / threads),
                           (int)((long long)nq * (t + 1) / threads), tree, out};
    /* A thread that fails to start has its share run here instead. */
    for (int t = 1; t < threads; t++) {
        started[t] = pthread_create(&tid[t], NULL, wn_run, &jobs[t]) == 0;
        if (!started[t]) wn_run(&jobs[t]);
    }
    wn_run(&jobs[0]);
    for (int t = 1; t < threads; t++)
        if (started[t]) pthread_join(tid[t], NULL);
    mimic_winding_tree_free(tree);
    return MIMIC_OK;
}
