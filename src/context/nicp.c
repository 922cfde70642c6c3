/* Optimal-step non-rigid ICP with joint landmarks and an automatic initial
 * alignment. See nicp.h for the method. */
#include "context/nicp.h"
#include <cholmod.h>
#include <float.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "context/simplify.h"
#include "geometry/normals.h"
#include "util/util.h"

static const double default_alpha[] = { 50, 20, 5, 2, 0.8 };

void mimic_nicp_free(mimic_nicp *r) {
    if (!r) return;
    free(r->pos);
    free(r->xf);
    free(r->weld);
    free(r->tri);
    mimic_bvh_free(&r->target);
    memset(r, 0, sizeof *r);
}

/* up, or when UNKNOWN the longer extent of y and z, upward. */
static mimic_up resolve_up(const mimic_mesh *m, mimic_up up) {
    if (up) return up;
    double lo[3] = { DBL_MAX, DBL_MAX, DBL_MAX }, hi[3] = { -DBL_MAX, -DBL_MAX, -DBL_MAX };
    for (int i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], m->v[3 * (size_t)i + k]);
            hi[k] = fmax(hi[k], m->v[3 * (size_t)i + k]);
        }
    return hi[2] - lo[2] > hi[1] - lo[1] ? MIMIC_UP_Z : MIMIC_UP_Y;
}

static void xform(const double M[16], const double p[3], double o[3]) {
    for (int r = 0; r < 3; r++) o[r] = M[4 * r] * p[0] + M[4 * r + 1] * p[1] + M[4 * r + 2] * p[2] + M[4 * r + 3];
}

static double dist2(const double *a, const double *b) {
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

/* Welded positions (first raw vertex of each welded id). */
static double *welded_positions(const mimic_mesh *m) {
    double *w = mimic_calloc(3 * (size_t)m->nwelded, sizeof *w);
    unsigned char *set = mimic_calloc((size_t)m->nwelded, 1);
    if (!w || !set) { free(w); free(set); return NULL; }
    for (int i = 0; i < m->nv; i++) {
        int k = m->weld[i];
        if (!set[k]) { set[k] = 1; memcpy(w + 3 * (size_t)k, m->v + 3 * (size_t)i, 3 * sizeof *w); }
    }
    free(set);
    return w;
}

/* Area-weighted vertex normals over welded triangles wt (ntri×3). */
static void vertex_normals(const double *p, int n, const int *wt, int ntri, double *nrm) {
    mimic_normal_sums(p, NULL, wt, ntri, NULL, n, nrm);
    for (int i = 0; i < n; i++) {
        double *v = nrm + 3 * (size_t)i, l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (l > 0) { v[0] /= l; v[1] /= l; v[2] /= l; }
    }
}

static void face_normal(const double *p, const int *t, double f[3]) {
    const double *a = p + 3 * (size_t)t[0], *b = p + 3 * (size_t)t[1], *c = p + 3 * (size_t)t[2];
    double e1[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] }, e2[3] = { c[0] - a[0], c[1] - a[1], c[2] - a[2] };
    f[0] = e1[1] * e2[2] - e1[2] * e2[1]; f[1] = e1[2] * e2[0] - e1[0] * e2[2]; f[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double l = sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
    if (l > 0) { f[0] /= l; f[1] /= l; f[2] /= l; }
}

static double signed_volume(const double *v, const int *tri, int ntri) {
    double s = 0;
    for (int t = 0; t < ntri; t++) {
        const double *a = v + 3 * (size_t)tri[3 * t], *b = v + 3 * (size_t)tri[3 * t + 1], *c = v + 3 * (size_t)tri[3 * t + 2];
        s += a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) + a[2] * (b[0] * c[1] - b[1] * c[0]);
    }
    return s / 6;
}

/* ------------------------------------------------------------ joint support */

int mimic_joint_support_compute(const mimic_mesh *m, const mimic_bvh *b, const double p[3],
                                mimic_joint_support *sup) {
    memset(sup, 0, sizeof *sup);
    if (m->ntri == 0) return 0;
    double ht[26], hd[26][3];
    int htri[26], nh = 0;
    double tmin = DBL_MAX;
    for (int dx = -1; dx <= 1; dx++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dz = -1; dz <= 1; dz++) {
                if (!dx && !dy && !dz) continue;
                double d[3] = { dx, dy, dz }, l = sqrt(dx * dx + dy * dy + dz * dz), t;
                int tri;
                for (int k = 0; k < 3; k++) d[k] /= l;
                if (!mimic_bvh_ray(b, p, d, 0, 1e30, &t, &tri)) continue;
                ht[nh] = t; htri[nh] = tri; memcpy(hd[nh], d, sizeof d); nh++;
                tmin = fmin(tmin, t);
            }
    int vert[26 * 3], nvx = 0;
    double w[26 * 3];
    if (nh == 0) {
        /* Outside every closed part: the nearest surface point. */
        int tri;
        double bary[3];
        if (!mimic_bvh_closest(b, p, 0, NULL, &tri, bary, NULL)) return 0;
        for (int k = 0; k < 3; k++) { vert[nvx] = m->weld[m->tri[3 * tri + k]]; w[nvx++] = bary[k]; }
    }
    double floor_t = fmax(tmin, 1e-12);
    for (int h = 0; h < nh; h++) {
        if (ht[h] > 2.5 * floor_t) continue;
        double q[3] = { p[0] + ht[h] * hd[h][0], p[1] + ht[h] * hd[h][1], p[2] + ht[h] * hd[h][2] }, c[3], bary[3];
        const int *f = m->tri + 3 * (size_t)htri[h];
        mimic_closest_on_triangle(q, b->v + 3 * (size_t)f[0], b->v + 3 * (size_t)f[1], b->v + 3 * (size_t)f[2], c, bary);
        double wt = 1 / fmax(ht[h], 1e-12);
        for (int k = 0; k < 3; k++) {
            int v = m->weld[f[k]], s = 0;
            while (s < nvx && vert[s] != v) s++;
            if (s == nvx) { vert[nvx] = v; w[nvx++] = 0; }
            w[s] += wt * bary[k];
        }
    }
    /* The heaviest MIMIC_NICP_SUPPORT vertices. */
    double total = 0;
    for (int k = 0; k < MIMIC_NICP_SUPPORT; k++) {
        int best = -1;
        for (int s = 0; s < nvx; s++)
            if (w[s] > 0 && (best < 0 || w[s] > w[best])) best = s;
        if (best < 0) break;
        sup->vertex[sup->n] = vert[best];
        sup->weight[sup->n++] = w[best];
        total += w[best];
        w[best] = 0;
    }
    if (!(total > 0)) { sup->n = 0; return 0; }
    for (int k = 0; k < sup->n; k++) sup->weight[k] /= total;
    return nh;
}

/* ------------------------------------------------------------ initial alignment */

/* 4×4 from a 3×3 linear part and a translation. */
static void affine(double M[16], const double L[9], const double t[3]) {
    mimic_mat4_identity(M);
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) M[4 * r + c] = L[3 * r + c];
        M[4 * r + 3] = t[r];
    }
}

/* Umeyama's least-squares similarity mapping P onto Q (n×3 each). */
static int umeyama(const double *P, const double *Q, int n, double M[16]) {
    if (n < 3) return 0;
    double mp[3] = { 0 }, mq[3] = { 0 }, S[9] = { 0 }, vp = 0;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) { mp[k] += P[3 * i + k] / n; mq[k] += Q[3 * i + k] / n; }
    for (int i = 0; i < n; i++) {
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++) S[3 * r + c] += (Q[3 * i + r] - mq[r]) * (P[3 * i + c] - mp[c]) / n;
        vp += dist2(P + 3 * i, mp) / n;
    }
    double U[9], Vt[9], D[3], sup[2];
    if (!(vp > 0) || LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'A', 'A', 3, 3, S, 3, D, U, 3, Vt, 3, sup) != 0) return 0;
    double detU = U[0] * (U[4] * U[8] - U[5] * U[7]) - U[1] * (U[3] * U[8] - U[5] * U[6]) + U[2] * (U[3] * U[7] - U[4] * U[6]);
    double detV = Vt[0] * (Vt[4] * Vt[8] - Vt[5] * Vt[7]) - Vt[1] * (Vt[3] * Vt[8] - Vt[5] * Vt[6]) + Vt[2] * (Vt[3] * Vt[7] - Vt[4] * Vt[6]);
    double sg[3] = { 1, 1, detU * detV < 0 ? -1 : 1 }, R[9], L[9], t[3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            R[3 * r + c] = 0;
            for (int k = 0; k < 3; k++) R[3 * r + c] += U[3 * r + k] * sg[k] * Vt[3 * k + c];
        }
    double s = (D[0] * sg[0] + D[1] * sg[1] + D[2] * sg[2]) / vp;
    for (int k = 0; k < 9; k++) L[k] = s * R[k];
    for (int r = 0; r < 3; r++) t[r] = mq[r] - (L[3 * r] * mp[0] + L[3 * r + 1] * mp[1] + L[3 * r + 2] * mp[2]);
    affine(M, L, t);
    return 1;
}

/* Rotation taking up axis a (1 y, 2 z) to b, about x (as mimic_reorient_d). */
/* The rotation L (row-major 3×3) of mimic_reorient_d from up a to up b. */
static void up_rotation(mimic_up a, mimic_up b, double L[9]) {
    double img[9] = { 1, 0, 0, 0, 1, 0, 0, 0, 1 };   /* row k: the image of e_k */
    mimic_reorient_d(img, 3, a, b);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) L[3 * r + k] = img[3 * k + r];
}

/* Horizontal area centroid and floor of positions v (triangles tri). */
static void centroid_floor(const double *v, int nv, const int *tri, int ntri, int upax,
                           double c[3], double *lo, double *hi) {
    double area = 0;
    c[0] = c[1] = c[2] = 0;
    for (int t = 0; t < ntri; t++) {
        double f[3];
        const double *a = v + 3 * (size_t)tri[3 * t], *b = v + 3 * (size_t)tri[3 * t + 1], *d = v + 3 * (size_t)tri[3 * t + 2];
        double e1[3] = { b[0] - a[0], b[1] - a[1], b[2] - a[2] }, e2[3] = { d[0] - a[0], d[1] - a[1], d[2] - a[2] };
        f[0] = e1[1] * e2[2] - e1[2] * e2[1]; f[1] = e1[2] * e2[0] - e1[0] * e2[2]; f[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double ar = 0.5 * sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]);
        for (int k = 0; k < 3; k++) c[k] += ar * (a[k] + b[k] + d[k]) / 3;
        area += ar;
    }
    for (int k = 0; k < 3; k++) c[k] = area > 0 ? c[k] / area : 0;
    *lo = DBL_MAX; *hi = -DBL_MAX;
    for (int i = 0; i < nv; i++) {
        *lo = fmin(*lo, v[3 * (size_t)i + upax]);
        *hi = fmax(*hi, v[3 * (size_t)i + upax]);
    }
}

/* Mean distance of up to `cap` of the n points p (under M) to surface b. */
static double mean_dist(const double *p, int n, const double M[16], const mimic_bvh *b, int cap) {
    int stride = n > cap ? n / cap : 1, cnt = 0;
    double s = 0;
    for (int i = 0; i < n; i += stride) {
        double q[3], d;
        xform(M, p + 3 * (size_t)i, q);
        if (mimic_bvh_closest(b, q, 0, NULL, NULL, NULL, &d)) { s += d; cnt++; }
    }
    return cnt ? s / cnt : DBL_MAX;
}

static mimic_result auto_align(const mimic_mesh *src, mimic_up sup, const mimic_mesh *dst,
                               mimic_up dup_dir, const mimic_bvh *tb, double M[16], mimic_error *err) {
    double L[9], R[16], cs[3], ct[3], ls, hs, lt, ht;
    int dup = mimic_up_axis(dup_dir);
    up_rotation(sup, dup_dir, L);
    double zero[3] = { 0, 0, 0 };
    affine(R, L, zero);
    double *rv = mimic_calloc(3 * (size_t)src->nv, sizeof *rv);
    if (!rv) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int i = 0; i < src->nv; i++) xform(R, src->v + 3 * (size_t)i, rv + 3 * (size_t)i);
    centroid_floor(rv, src->nv, src->tri, src->ntri, dup, cs, &ls, &hs);
    centroid_floor(dst->v, dst->nv, dst->tri, dst->ntri, dup, ct, &lt, &ht);
    if (!(hs > ls) || !(ht > lt)) { free(rv); return mimic_fail(err, MIMIC_ERR_INPUT, "nicp: a mesh has no height"); }
    double s = (ht - lt) / (hs - ls);
    /* Scale about the source's floor centre, then move it onto the target's. */
    double S[16], t[3];
    double Ls[9] = { s, 0, 0, 0, s, 0, 0, 0, s };
    double fs[3] = { cs[0], cs[1], cs[2] }, ft[3] = { ct[0], ct[1], ct[2] };
    /* The floor: the lowest point along the up direction. */
    fs[dup] = mimic_up_sign(dup_dir) > 0 ? ls : hs;
    ft[dup] = mimic_up_sign(dup_dir) > 0 ? lt : ht;
    for (int k = 0; k < 3; k++) t[k] = ft[k] - s * fs[k];
    affine(S, Ls, t);
    double base[16];
    mimic_mat4_mul(base, S, R);
    free(rv);
    /* Facing: the rotation about up (through the target's floor centre)
     * with the smallest symmetric mean distance. */
    mimic_bvh sb;
    mimic_result r = mimic_bvh_build(&sb, src->v, src->nv, src->tri, src->ntri, err);
    if (r) return r;
    int a1 = (dup + 1) % 3, a2 = (dup + 2) % 3;
    double best = DBL_MAX;
    for (int k = 0; k < 8; k++) {
        double th = k * M_PI / 4, Lr[9] = { 0 }, T[16], Ti[16], Mk[16], tr[3];
        Lr[3 * dup + dup] = 1;
        Lr[3 * a1 + a1] = cos(th); Lr[3 * a1 + a2] = -sin(th);
        Lr[3 * a2 + a1] = sin(th); Lr[3 * a2 + a2] = cos(th);
        for (int q = 0; q < 3; q++) tr[q] = ft[q] - (Lr[3 * q] * ft[0] + Lr[3 * q + 1] * ft[1] + Lr[3 * q + 2] * ft[2]);
        affine(T, Lr, tr);
        mimic_mat4_mul(Mk, T, base);
        if (!mimic_mat4_invert(Ti, Mk)) continue;
        double e = mean_dist(src->v, src->nv, Mk, tb, 1500) + mean_dist(dst->v, dst->nv, Ti, &sb, 1500) * s;
        if (e < best) { best = e; memcpy(M, Mk, sizeof Mk); }
    }
    mimic_bvh_free(&sb);
    return MIMIC_OK;
}

/* ------------------------------------------------------------ normal equations */

/* The normal equations' pattern is the same every step (stiffness edges,
 * which hold the target → source triangles' pairs too, and the landmarks'
 * support pairs), so it is laid out once as an upper CSC matrix of 4×4
 * blocks, analysed once, and each step only refills and refactors it:
 * rebuilding it from triplets and reordering it every step cost more than
 * the factorisation. Block column j holds its off-diagonal block rows
 * i < j (ascending, brow[bstart[j]..bstart[j+1])), then its diagonal
 * block's upper triangle. Without opt->fast the equations are rebuilt from
 * triplets and reordered every step as they first were: the iterations
 * amplify rounding (to ~1e-4 of the height), and that path reproduces what
 * was made with it (data/human.joints.json by `mimic joints`). */
typedef struct normal_eq {
    cholmod_triplet *T; /* rebuilt mode (opt->fast 0): this step's entries */
    int *bstart, *brow; /* off-diagonal block rows per block column */
    size_t *base;       /* first entry of block column j */
    cholmod_sparse *A;  /* stype 1 (upper), sorted */
    cholmod_factor *L;  /* analysed once */
    double *rhs;        /* 4n×3 row-major */
} normal_eq;

static int cmp_pair(const void *a, const void *b) {
    const int *x = a, *y = b;   /* (column, row) */
    return x[0] != y[0] ? (x[0] > y[0]) - (x[0] < y[0]) : (x[1] > y[1]) - (x[1] < y[1]);
}

/* The pattern from the edges (nedge×2) and the landmark supports. */
static int normal_eq_init(normal_eq *S, int n, const int *edges, int nedge,
                          const mimic_joint_support *lsup, int nland, int fast, cholmod_common *cc) {
    if (!fast) return (S->rhs = mimic_calloc(12 * (size_t)n, sizeof *S->rhs)) != NULL;
    size_t np = (size_t)nedge;
    for (int j = 0; j < nland; j++) np += (size_t)lsup[j].n * (lsup[j].n - 1) / 2;
    int *pr = mimic_calloc(2 * np + 2, sizeof *pr);
    S->bstart = mimic_calloc((size_t)n + 1, sizeof *S->bstart);
    S->base = mimic_calloc((size_t)n + 1, sizeof *S->base);
    S->rhs = mimic_calloc(12 * (size_t)n, sizeof *S->rhs);
    if (!pr || !S->bstart || !S->base || !S->rhs) { free(pr); return 0; }
    size_t m = 0;
    for (int e = 0; e < nedge; e++) { pr[2 * m] = edges[2 * e + 1]; pr[2 * m + 1] = edges[2 * e]; m++; }
    for (int j = 0; j < nland; j++)
        for (int k = 0; k < lsup[j].n; k++)
            for (int l = k + 1; l < lsup[j].n; l++) {
                int a = lsup[j].vertex[k], b = lsup[j].vertex[l];
                pr[2 * m] = a > b ? a : b; pr[2 * m + 1] = a > b ? b : a; m++;
            }
    qsort(pr, m, 2 * sizeof *pr, cmp_pair);
    size_t u = 0;
    for (size_t k = 0; k < m; k++)
        if (pr[2 * k] != pr[2 * k + 1] && (u == 0 || pr[2 * k] != pr[2 * (u - 1)] || pr[2 * k + 1] != pr[2 * (u - 1) + 1])) {
            pr[2 * u] = pr[2 * k]; pr[2 * u + 1] = pr[2 * k + 1]; u++;
        }
    S->brow = mimic_calloc(u + 1, sizeof *S->brow);
    if (!S->brow) { free(pr); return 0; }
    for (size_t k = 0; k < u; k++) { S->bstart[pr[2 * k] + 1]++; S->brow[k] = pr[2 * k + 1]; }
    free(pr);
    for (int j = 0; j < n; j++) S->bstart[j + 1] += S->bstart[j];
    for (int j = 0; j < n; j++) S->base[j + 1] = S->base[j] + 16 * (size_t)(S->bstart[j + 1] - S->bstart[j]) + 10;
    S->A = cholmod_allocate_sparse(4 * (size_t)n, 4 * (size_t)n, S->base[n], 1, 1, 1, CHOLMOD_REAL, cc);
    if (!S->A) return 0;
    int *Ap = S->A->p, *Ai = S->A->i;
    for (int j = 0; j < n; j++) {
        int noff = S->bstart[j + 1] - S->bstart[j];
        for (int b = 0; b < 4; b++) {
            size_t c = S->base[j] + 4 * (size_t)noff * b + (size_t)b * (b + 1) / 2;
            Ap[4 * j + b] = (int)c;
            for (int k = S->bstart[j]; k < S->bstart[j + 1]; k++)
                for (int a = 0; a < 4; a++) Ai[c++] = 4 * S->brow[k] + a;
            for (int a = 0; a <= b; a++) Ai[c++] = 4 * j + a;
        }
    }
    Ap[4 * n] = (int)S->base[n];
    return 1;
}

static void normal_eq_free(normal_eq *S, cholmod_common *cc) {
    if (S->T) cholmod_free_triplet(&S->T, cc);
    if (S->L) cholmod_free_factor(&S->L, cc);
    if (S->A) cholmod_free_sparse(&S->A, cc);
    free(S->bstart); free(S->brow); free(S->base); free(S->rhs);
    memset(S, 0, sizeof *S);
}

/* Adds s·p qᵀ at block (vi, vj) (upper triangle only); (vi, vj) is in the pattern. */
static void add_block(normal_eq *S, int vi, int vj, double s, const double p[4], const double q[4]) {
    if (vi > vj) { int t = vi; vi = vj; vj = t; const double *u = p; p = q; q = u; }
    if (S->T) {
        cholmod_triplet *T = S->T;
        for (int a = 0; a < 4; a++)
            for (int b = vi == vj ? a : 0; b < 4; b++) {
                size_t k = T->nnz++;
                ((int *)T->i)[k] = 4 * vi + a; ((int *)T->j)[k] = 4 * vj + b;
                ((double *)T->x)[k] = s * p[a] * q[b];
            }
        return;
    }
    double *X = S->A->x;
    int noff = S->bstart[vj + 1] - S->bstart[vj];
    if (vi == vj) {
        for (int b = 0; b < 4; b++) {
            double *col = X + S->base[vj] + 4 * (size_t)noff * b + (size_t)b * (b + 1) / 2 + 4 * (size_t)noff;
            for (int a = 0; a <= b; a++) col[a] += s * p[a] * q[b];
        }
        return;
    }
    int k = S->bstart[vj];
    while (S->brow[k] != vi) k++;
    size_t off = 4 * (size_t)(k - S->bstart[vj]);
    for (int b = 0; b < 4; b++) {
        double *col = X + S->base[vj] + 4 * (size_t)noff * b + (size_t)b * (b + 1) / 2 + off;
        for (int a = 0; a < 4; a++) col[a] += s * p[a] * q[b];
    }
}

/* Adds x at scalar entry (r, c), r ≤ c, (r, c) in the pattern. */
static void add_entry(normal_eq *S, int r, int c, double x) {
    if (S->T) {
        size_t k = S->T->nnz++;
        ((int *)S->T->i)[k] = r; ((int *)S->T->j)[k] = c; ((double *)S->T->x)[k] = x;
        return;
    }
    int vi = r / 4, a = r % 4, vj = c / 4, b = c % 4, noff = S->bstart[vj + 1] - S->bstart[vj];
    size_t at = S->base[vj] + 4 * (size_t)noff * b + (size_t)b * (b + 1) / 2 + (size_t)a;
    if (vi == vj) at += 4 * (size_t)noff;
    else {
        int k = S->bstart[vj];
        while (S->brow[k] != vi) k++;
        at += 4 * (size_t)(k - S->bstart[vj]);
    }
    ((double *)S->A->x)[at] += x;
}

/* One weighted row: ‖Σ_k c_k X_{v_k}ᵀ p_k − target‖² · w. */
static void add_row(normal_eq *S, int n, const int *v, const double *c, const double (*p)[4],
                    const double target[3], double w) {
    for (int k = 0; k < n; k++) {
        add_block(S, v[k], v[k], w * c[k] * c[k], p[k], p[k]);
        for (int l = k + 1; l < n; l++) add_block(S, v[k], v[l], w * c[k] * c[l], p[k], p[l]);
        for (int a = 0; a < 4; a++)
            for (int d = 0; d < 3; d++) S->rhs[3 * (size_t)(4 * v[k] + a) + d] += w * c[k] * p[k][a] * target[d];
    }
}

/* ------------------------------------------------------------ registration */

typedef struct ctx {
    int nw, nedge, ntw;           /* source welded vertices, edges, welded triangles */
    double *xs;                   /* nw×3 source, normalised and pre-aligned */
    int *edges;                   /* nedge×2 */
    int *wt;                      /* ntw×3 welded triangles */
    double *X;                    /* nw×12: X_i (4×3 row-major) */
    double *u, *un;               /* deformed positions and normals */
    int ntv;                      /* target welded vertices */
    double *yv, *yn;              /* their normalised positions and normals */
    double *tv;                   /* target raw positions normalised */
    int nland;
    mimic_joint_support *lsup;
    double (*lsrc)[3], (*ldst)[3];
} ctx;

static int cmp_edge(const void *a, const void *b) {
    const int *x = a, *y = b;
    return x[0] != y[0] ? (x[0] > y[0]) - (x[0] < y[0]) : (x[1] > y[1]) - (x[1] < y[1]);
}

static void deform(ctx *C) {
    for (int i = 0; i < C->nw; i++) {
        const double *x = C->xs + 3 * (size_t)i, *X = C->X + 12 * (size_t)i;
        for (int d = 0; d < 3; d++)
            C->u[3 * (size_t)i + d] = X[d] * x[0] + X[3 + d] * x[1] + X[6 + d] * x[2] + X[9 + d];
    }
    vertex_normals(C->u, C->nw, C->wt, C->ntw, C->un);
}

static mimic_result solve_step(ctx *C, normal_eq *S, const mimic_bvh *tb, mimic_bvh *sb, double alpha,
                               double gamma, double beta, double dmax, double cosmax, int one_way,
                               double tflip, cholmod_common *cc, mimic_error *err) {
    int n = C->nw;
    if (S->A) memset(S->A->x, 0, S->base[n] * sizeof(double));
    else {
        size_t cap = (size_t)C->nedge * 12 + (size_t)n * 14 + (size_t)C->ntv * 78 +
                     (size_t)C->nland * (MIMIC_NICP_SUPPORT * 10 + MIMIC_NICP_SUPPORT * (MIMIC_NICP_SUPPORT - 1) / 2 * 16);
        if (!(S->T = cholmod_allocate_triplet(4 * (size_t)n, 4 * (size_t)n, cap, 1, CHOLMOD_REAL, cc)))
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    memset(S->rhs, 0, 12 * (size_t)n * sizeof *S->rhs);
    /* Stiffness: α² G² on (i,i), (j,j); −α² G² on (i,j). */
    double g2[4] = { 1, 1, 1, gamma * gamma }, a2 = alpha * alpha;
    for (int e = 0; e < C->nedge; e++) {
        int i = C->edges[2 * e], j = C->edges[2 * e + 1];
        for (int a = 0; a < 4; a++) {
            add_entry(S, 4 * i + a, 4 * i + a, a2 * g2[a]);
            add_entry(S, 4 * j + a, 4 * j + a, a2 * g2[a]);
            add_entry(S, 4 * i + a, 4 * j + a, -a2 * g2[a]);
        }
    }
    /* A faint pull to the current transforms keeps unconstrained pieces put. */
    const double mu = 1e-6;
    for (int i = 0; i < n; i++)
        for (int a = 0; a < 4; a++) {
            add_entry(S, 4 * i + a, 4 * i + a, mu);
            for (int d = 0; d < 3; d++) S->rhs[3 * (size_t)(4 * i + a) + d] += mu * C->X[12 * (size_t)i + 3 * a + d];
        }
    /* Source → target. */
    for (int i = 0; i < n; i++) {
        double q[3], bary[3], dist, fn[3];
        int t;
        const double *ui = C->u + 3 * (size_t)i;
        if (!mimic_bvh_closest(tb, ui, dmax, q, &t, bary, &dist)) continue;
        face_normal(tb->v, tb->tri + 3 * (size_t)t, fn);
        const double *ni = C->un + 3 * (size_t)i;
        if (tflip * (fn[0] * ni[0] + fn[1] * ni[1] + fn[2] * ni[2]) < cosmax) continue;
        const double *x = C->xs + 3 * (size_t)i;
        double p[1][4] = { { x[0], x[1], x[2], 1 } }, c1 = 1;
        add_row(S, 1, &i, &c1, p, q, 1);
    }
    /* Target → source. */
    if (!one_way) {
        mimic_bvh_update(sb, C->u);
        double w = (double)n / C->ntv;
        for (int t = 0; t < C->ntv; t++) {
            double q[3], bary[3], dist, fn[3];
            int f;
            const double *y = C->yv + 3 * (size_t)t;
            if (!mimic_bvh_closest(sb, y, dmax, q, &f, bary, &dist)) continue;
            const int *tv = C->wt + 3 * (size_t)f;
            if (tv[0] == tv[1] || tv[1] == tv[2] || tv[0] == tv[2]) continue;
            face_normal(C->u, tv, fn);
            const double *yn = C->yn + 3 * (size_t)t;
            if (tflip * (fn[0] * yn[0] + fn[1] * yn[1] + fn[2] * yn[2]) < cosmax) continue;
            double p[3][4];
            for (int k = 0; k < 3; k++) {
                const double *x = C->xs + 3 * (size_t)tv[k];
                p[k][0] = x[0]; p[k][1] = x[1]; p[k][2] = x[2]; p[k][3] = 1;
            }
            add_row(S, 3, tv, bary, (const double (*)[4])p, y, w);
        }
    }
    /* Landmarks. */
    for (int j = 0; j < C->nland; j++) {
        const mimic_joint_support *s = &C->lsup[j];
        double p[MIMIC_NICP_SUPPORT][4];
        for (int k = 0; k < s->n; k++) {
            p[k][0] = C->lsrc[j][0]; p[k][1] = C->lsrc[j][1]; p[k][2] = C->lsrc[j][2]; p[k][3] = 1;
        }
        add_row(S, s->n, s->vertex, s->weight, (const double (*)[4])p, C->ldst[j], beta * beta);
    }
    cholmod_sparse *A = S->A;
    if (S->T) {
        A = cholmod_triplet_to_sparse(S->T, S->T->nnz, cc);
        cholmod_free_triplet(&S->T, cc);
        if (S->L) cholmod_free_factor(&S->L, cc);
    }
    if (A && !S->L) S->L = cholmod_analyze(A, cc);
    mimic_result r = MIMIC_OK;
    int ok = A && S->L && cholmod_factorize(A, S->L, cc) && cc->status == CHOLMOD_OK;
    if (A != S->A) cholmod_free_sparse(&A, cc);
    if (!ok)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "nicp: the normal equations are singular (CHOLMOD status %d)",
                          cc->status);
    cholmod_dense *B = cholmod_zeros(4 * (size_t)n, 3, CHOLMOD_REAL, cc);
    if (!B) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    double *bx = B->x;
    for (size_t row = 0; row < 4 * (size_t)n; row++)
        for (int d = 0; d < 3; d++) bx[row + (size_t)d * B->d] = S->rhs[3 * row + d];
    cholmod_dense *Xs = cholmod_solve(CHOLMOD_A, S->L, B, cc);
    if (!Xs) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "nicp: solve failed");
    else {
        const double *xx = Xs->x;
        for (size_t row = 0; row < 4 * (size_t)n; row++)
            for (int d = 0; d < 3; d++) C->X[3 * row + d] = xx[row + (size_t)d * Xs->d];
        if (!mimic_all_finite_d(C->X, 12 * (size_t)n))
            r = mimic_fail(err, MIMIC_ERR_INTERNAL, "nicp: non-finite solution");
        cholmod_free_dense(&Xs, cc);
    }
    cholmod_free_dense(&B, cc);
    return r;
}

static void ctx_free(ctx *C) {
    free(C->xs); free(C->edges); free(C->wt); free(C->X); free(C->u); free(C->un);
    free(C->yv); free(C->yn); free(C->tv); free(C->lsup); free(C->lsrc); free(C->ldst);
}

/* The registration of src itself; the target → source term uses the
 * target's welded vertices tsub (ntsub), or all of them when tsub is NULL. */
static mimic_result register_mesh(const mimic_mesh *src, mimic_up src_up,
                                  const mimic_skeleton *src_skel, const mimic_mesh *dst,
                                  mimic_up dst_up, const mimic_skeleton *dst_skel,
                                  mimic_nicp_options o, const int *tsub, int ntsub, mimic_nicp *out,
                                  mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (o.nstages <= 0 || o.nstages > MIMIC_NICP_MAX_STAGES) {
        o.nstages = (int)(sizeof default_alpha / sizeof *default_alpha);
        memcpy(o.alpha, default_alpha, sizeof default_alpha);
    }
    if (o.steps <= 0) o.steps = 5;
    if (o.gamma <= 0) o.gamma = 1;
    if (o.beta == 0) o.beta = 10;
    if (o.max_dist <= 0) o.max_dist = 0.1;
    if (o.max_angle <= 0) o.max_angle = 60;
    mimic_up sup = resolve_up(src, src_up), dup_e = resolve_up(dst, dst_up);

    ctx C = { 0 };
    mimic_bvh tb = { 0 }, sb = { 0 }, src_bvh = { 0 };
    double *ws = NULL;
    cholmod_common cc;
    normal_eq S = { 0 };
    int cc_started = 0;
    mimic_result r;
    out->nv = src->nv;
    out->nwelded = src->nwelded;
    out->ntri = src->ntri;
    out->height = mimic_height(dst->v, dst->nv, dup_e);
    double h = out->height;
    if (!(h > 0)) return mimic_fail(err, MIMIC_ERR_INPUT, "nicp: the target has no height");
    out->pos = mimic_calloc(3 * (size_t)src->nv, sizeof *out->pos);
    out->xf = mimic_calloc(12 * (size_t)src->nwelded, sizeof *out->xf);
    out->weld = mimic_calloc((size_t)src->nv, sizeof *out->weld);
    out->tri = mimic_calloc(3 * (size_t)src->ntri, sizeof *out->tri);
    ws = welded_positions(src);
    if (!out->pos || !out->xf || !out->weld || !out->tri || !ws) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    memcpy(out->weld, src->weld, (size_t)src->nv * sizeof *out->weld);
    memcpy(out->tri, src->tri, 3 * (size_t)src->ntri * sizeof *out->tri);
    if ((r = mimic_bvh_build(&out->target, dst->v, dst->nv, dst->tri, dst->ntri, err))) goto done;
    if ((r = mimic_bvh_build(&src_bvh, src->v, src->nv, src->tri, src->ntri, err))) goto done;

    /* Matched joints: initial alignment and landmarks. */
    int nmatch = 0;
    int *match = NULL;
    if (src_skel && dst_skel && src_skel->njoints > 0 && dst_skel->njoints > 0) {
        match = mimic_calloc((size_t)src_skel->njoints, sizeof *match);
        if (!match) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
        for (int j = 0; j < src_skel->njoints; j++) {
            match[j] = mimic_skeleton_find(dst_skel, src_skel->joints[j].name);
            nmatch += match[j] >= 0;
        }
    }
    int aligned = 0;
    if (o.init) {
        memcpy(out->init, o.init, sizeof out->init);
        aligned = 1;
    } else if (nmatch >= 3) {
        double *P = mimic_calloc(3 * (size_t)nmatch, sizeof *P), *Q = mimic_calloc(3 * (size_t)nmatch, sizeof *Q);
        if (!P || !Q) { free(P); free(Q); free(match); r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
        int k = 0;
        for (int j = 0; j < src_skel->njoints; j++)
            if (match[j] >= 0) {
                memcpy(P + 3 * k, src_skel->joints[j].pos, 3 * sizeof *P);
                memcpy(Q + 3 * k, dst_skel->joints[match[j]].pos, 3 * sizeof *Q);
                k++;
            }
        aligned = umeyama(P, Q, nmatch, out->init);
        free(P);
        free(Q);
    }
    if (!aligned && (r = auto_align(src, sup, dst, dup_e, &out->target, out->init, err))) { free(match); goto done; }

    /* Normalisation: target frame, bbox centre at the origin, height 1. */
    double lo[3] = { DBL_MAX, DBL_MAX, DBL_MAX }, hi[3] = { -DBL_MAX, -DBL_MAX, -DBL_MAX }, ctr[3];
    for (int i = 0; i < dst->nv; i++)
        for (int k = 0; k < 3; k++) { lo[k] = fmin(lo[k], dst->v[3 * (size_t)i + k]); hi[k] = fmax(hi[k], dst->v[3 * (size_t)i + k]); }
    for (int k = 0; k < 3; k++) ctr[k] = 0.5 * (lo[k] + hi[k]);
    double Nm[16], Ni[16], pre[16];
    double Ln[9] = { 1 / h, 0, 0, 0, 1 / h, 0, 0, 0, 1 / h }, tn[3] = { -ctr[0] / h, -ctr[1] / h, -ctr[2] / h };
    double Li[9] = { h, 0, 0, 0, h, 0, 0, 0, h };
    affine(Nm, Ln, tn);
    affine(Ni, Li, ctr);
    mimic_mat4_mul(pre, Nm, out->init);

    C.nw = src->nwelded;
    C.ntv = dst->nwelded;
    C.xs = mimic_calloc(3 * (size_t)C.nw, sizeof *C.xs);
    C.X = mimic_calloc(12 * (size_t)C.nw, sizeof *C.X);
    C.u = mimic_calloc(3 * (size_t)C.nw, sizeof *C.u);
    C.un = mimic_calloc(3 * (size_t)C.nw, sizeof *C.un);
    C.wt = mimic_calloc(3 * (size_t)src->ntri, sizeof *C.wt);
    C.edges = mimic_calloc(6 * (size_t)src->ntri, sizeof *C.edges);
    C.tv = mimic_calloc(3 * (size_t)dst->nv, sizeof *C.tv);
    C.yn = mimic_calloc(3 * (size_t)C.ntv, sizeof *C.yn);
    int *dwt = mimic_calloc(3 * (size_t)dst->ntri, sizeof *dwt);
    if (!C.xs || !C.X || !C.u || !C.un || !C.wt || !C.edges || !C.tv || !C.yn || !dwt) {
        free(dwt); free(match);
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int i = 0; i < C.nw; i++) {
        xform(pre, ws + 3 * (size_t)i, C.xs + 3 * (size_t)i);
        double *X = C.X + 12 * (size_t)i;
        X[0] = X[4] = X[8] = 1;
    }
    C.ntw = src->ntri;
    for (int t = 0; t < src->ntri; t++)
        for (int k = 0; k < 3; k++) C.wt[3 * t + k] = src->weld[src->tri[3 * t + k]];
    for (int t = 0; t < src->ntri; t++)
        for (int k = 0; k < 3; k++) {
            int a = C.wt[3 * t + k], b = C.wt[3 * t + (k + 1) % 3];
            if (a == b) continue;
            C.edges[2 * C.nedge] = a < b ? a : b;
            C.edges[2 * C.nedge + 1] = a < b ? b : a;
            C.nedge++;
        }
    qsort(C.edges, (size_t)C.nedge, 2 * sizeof *C.edges, cmp_edge);
    int ne = 0;
    for (int e = 0; e < C.nedge; e++)
        if (ne == 0 || C.edges[2 * e] != C.edges[2 * (ne - 1)] || C.edges[2 * e + 1] != C.edges[2 * (ne - 1) + 1]) {
            C.edges[2 * ne] = C.edges[2 * e];
            C.edges[2 * ne + 1] = C.edges[2 * e + 1];
            ne++;
        }
    C.nedge = ne;
    for (int i = 0; i < dst->nv; i++) xform(Nm, dst->v + 3 * (size_t)i, C.tv + 3 * (size_t)i);
    C.yv = welded_positions(dst);
    if (!C.yv) { free(dwt); free(match); r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    for (int i = 0; i < C.ntv; i++) xform(Nm, C.yv + 3 * (size_t)i, C.yv + 3 * (size_t)i);
    for (int t = 0; t < dst->ntri; t++)
        for (int k = 0; k < 3; k++) dwt[3 * t + k] = dst->weld[dst->tri[3 * t + k]];
    vertex_normals(C.yv, C.ntv, dwt, dst->ntri, C.yn);
    free(dwt);
    if (tsub) {
        for (int k = 0; k < ntsub; k++) {
            memmove(C.yv + 3 * (size_t)k, C.yv + 3 * (size_t)tsub[k], 3 * sizeof *C.yv);
            memmove(C.yn + 3 * (size_t)k, C.yn + 3 * (size_t)tsub[k], 3 * sizeof *C.yn);
        }
        C.ntv = ntsub;
    }
    /* Opposite global orientations (one mesh inside out): compare normals flipped. */
    double tflip = signed_volume(src->v, src->tri, src->ntri) * signed_volume(dst->v, dst->tri, dst->ntri) *
                   (out->init[0] * (out->init[5] * out->init[10] - out->init[6] * out->init[9]) -
                    out->init[1] * (out->init[4] * out->init[10] - out->init[6] * out->init[8]) +
                    out->init[2] * (out->init[4] * out->init[9] - out->init[5] * out->init[8])) < 0 ? -1 : 1;

    /* Landmarks: matched joints inside the source (most rays hit). */
    if (nmatch > 0 && o.beta > 0) {
        C.lsup = mimic_calloc((size_t)nmatch, sizeof *C.lsup);
        C.lsrc = mimic_calloc((size_t)nmatch, sizeof *C.lsrc);
        C.ldst = mimic_calloc((size_t)nmatch, sizeof *C.ldst);
        if (!C.lsup || !C.lsrc || !C.ldst) { free(match); r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
        for (int j = 0; j < src_skel->njoints; j++) {
            if (match[j] < 0) continue;
            mimic_joint_support s;
            if (mimic_joint_support_compute(src, &src_bvh, src_skel->joints[j].pos, &s) < 13) continue;
            C.lsup[C.nland] = s;
            xform(pre, src_skel->joints[j].pos, C.lsrc[C.nland]);
            xform(Nm, dst_skel->joints[match[j]].pos, C.ldst[C.nland]);
            C.nland++;
        }
    }
    free(match);
    out->used_landmarks = C.nland;

    /* Target in normalised space for the closest points; deformed source. */
    if ((r = mimic_bvh_build(&tb, C.tv, dst->nv, dst->tri, dst->ntri, err))) goto done;
    deform(&C);
    if ((r = mimic_bvh_build(&sb, C.u, C.nw, C.wt, C.ntw, err))) goto done;
    cholmod_start(&cc);
    /* Simplicial: the supernodal factorisation's threaded BLAS calls on
     * small supernodes spent more time waiting than working (measured). */
    if (o.fast) cc.supernodal = CHOLMOD_SIMPLICIAL;
    cc_started = 1;
    if (!normal_eq_init(&S, C.nw, C.edges, C.nedge, C.lsup, C.nland, o.fast, &cc)) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    double cosmax = cos(o.max_angle * M_PI / 180);
    for (int st = 0; st < o.nstages; st++)
        for (int it = 0; it < o.steps; it++) {
            if ((r = solve_step(&C, &S, &tb, &sb, o.alpha[st], o.gamma, o.beta, o.max_dist, cosmax, o.one_way,
                                tflip, &cc, err)))
                goto done;
            deform(&C);
        }

    /* Outputs in target space. */
    double se = 0;
    for (int i = 0; i < src->nv; i++) {
        int w = src->weld[i];
        xform(Ni, C.u + 3 * (size_t)w, out->pos + 3 * (size_t)i);
        double d;
        if (mimic_bvh_closest(&out->target, out->pos + 3 * (size_t)i, 0, NULL, NULL, NULL, &d)) se += d * d;
    }
    out->rms = sqrt(se / src->nv);
    for (int i = 0; i < C.nw; i++) {
        const double *X = C.X + 12 * (size_t)i;
        double Xt[16], t1[16], t2[16];
        mimic_mat4_identity(Xt);
        for (int rr = 0; rr < 3; rr++)
            for (int c = 0; c < 4; c++) Xt[4 * rr + c] = X[3 * c + rr];
        mimic_mat4_mul(t1, Xt, pre);
        mimic_mat4_mul(t2, Ni, t1);
        memcpy(out->xf + 12 * (size_t)i, t2, 12 * sizeof *t2);
    }
done:
    if (cc_started) {
        normal_eq_free(&S, &cc);
        cholmod_finish(&cc);
    }
    mimic_bvh_free(&tb);
    mimic_bvh_free(&sb);
    mimic_bvh_free(&src_bvh);
    ctx_free(&C);
    free(ws);
    if (r) mimic_nicp_free(out);
    return r;
}

/* Coarse to fine: src and dst simplified to about o.coarse welded vertices
 * (simplify.h); the coarse source registered (onto the whole target
 * surface, the target → source term from the coarse target's vertices);
 * each welded source vertex then takes the affine map interpolated
 * (barycentrics of its closest point on the coarse source) from the coarse
 * vertices' maps. The coarse vertices are source vertices, so they keep
 * their own maps. */
static mimic_result register_coarse(const mimic_mesh *src, mimic_up src_up,
                                    const mimic_skeleton *src_skel, const mimic_mesh *dst,
                                    mimic_up dst_up, const mimic_skeleton *dst_skel,
                                    const mimic_nicp_options *o, mimic_nicp *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    int *svid = NULL, *stri = NULL, *tvid = NULL, *ttri = NULL, nsv, nst, ntv, ntt;
    double *ws = NULL;
    mimic_nicp cr = { 0 };
    mimic_bvh cb = { 0 };
    mimic_mesh cs = { 0 };
    int *ident = NULL;
    mimic_result r;
    if ((r = mimic_simplify_welded(src, o->coarse, &svid, &nsv, &stri, &nst, err)) ||
        (r = mimic_simplify_welded(dst, o->coarse, &tvid, &ntv, &ttri, &ntt, err)))
        goto done;
    if (nst == 0 || ntt == 0) {   /* nothing left to register: the full meshes */
        mimic_nicp_options of = *o;
        of.coarse = 0;
        r = register_mesh(src, src_up, src_skel, dst, dst_up, dst_skel, of, NULL, 0, out, err);
        goto done;
    }
    ws = welded_positions(src);
    cs.v = mimic_calloc(3 * (size_t)nsv + 1, sizeof *cs.v);
    ident = mimic_calloc((size_t)nsv + 1, sizeof *ident);
    if (!ws || !cs.v || !ident) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    for (int k = 0; k < nsv; k++) {
        memcpy(cs.v + 3 * (size_t)k, ws + 3 * (size_t)svid[k], 3 * sizeof *cs.v);
        ident[k] = k;
    }
    cs.nv = cs.nwelded = nsv;
    cs.weld = ident;
    cs.tri = stri;
    cs.ntri = nst;
    mimic_nicp_options oc = *o;
    oc.coarse = 0;
    if ((r = register_mesh(&cs, src_up, src_skel, dst, dst_up, dst_skel, oc, tvid, ntv, &cr, err)) ||
        (r = mimic_bvh_build(&cb, cs.v, nsv, stri, nst, err)))
        goto done;
    out->nv = src->nv;
    out->nwelded = src->nwelded;
    out->ntri = src->ntri;
    out->pos = mimic_calloc(3 * (size_t)src->nv, sizeof *out->pos);
    out->xf = mimic_calloc(12 * (size_t)src->nwelded, sizeof *out->xf);
    out->weld = mimic_calloc((size_t)src->nv, sizeof *out->weld);
    out->tri = mimic_calloc(3 * (size_t)src->ntri, sizeof *out->tri);
    if (!out->pos || !out->xf || !out->weld || !out->tri) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    memcpy(out->weld, src->weld, (size_t)src->nv * sizeof *out->weld);
    memcpy(out->tri, src->tri, 3 * (size_t)src->ntri * sizeof *out->tri);
    memcpy(out->init, cr.init, sizeof out->init);
    out->used_landmarks = cr.used_landmarks;
    out->height = cr.height;
    for (int w = 0; w < src->nwelded; w++) {
        int t = 0;
        double bary[3] = { 1, 0, 0 }, *A = out->xf + 12 * (size_t)w;
        mimic_bvh_closest(&cb, ws + 3 * (size_t)w, 0, NULL, &t, bary, NULL);
        for (int k = 0; k < 3; k++)
            for (int e = 0; e < 12; e++) A[e] += bary[k] * cr.xf[12 * (size_t)stri[3 * t + k] + e];
    }
    double se = 0;
    for (int i = 0; i < src->nv; i++) {
        const double *A = out->xf + 12 * (size_t)src->weld[i], *p = src->v + 3 * (size_t)i;
        double *q = out->pos + 3 * (size_t)i, d;
        for (int e = 0; e < 3; e++) q[e] = A[4 * e] * p[0] + A[4 * e + 1] * p[1] + A[4 * e + 2] * p[2] + A[4 * e + 3];
        if (mimic_bvh_closest(&cr.target, q, 0, NULL, NULL, NULL, &d)) se += d * d;
    }
    out->rms = sqrt(se / src->nv);
    out->target = cr.target;   /* the whole target surface: moved */
    memset(&cr.target, 0, sizeof cr.target);
done:
    mimic_nicp_free(&cr);
    mimic_bvh_free(&cb);
    free(svid); free(stri); free(tvid); free(ttri); free(ws); free(cs.v); free(ident);
    if (r) mimic_nicp_free(out);
    return r;
}

mimic_result mimic_nicp_register(const mimic_mesh *src, mimic_up src_up,
                                 const mimic_skeleton *src_skel, const mimic_mesh *dst,
                                 mimic_up dst_up, const mimic_skeleton *dst_skel,
                                 const mimic_nicp_options *opt, mimic_nicp *out,
                                 mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (!src || !dst || src->ntri <= 0 || dst->ntri <= 0 || src->nwelded <= 0 || dst->nwelded <= 0)
        return mimic_fail(err, MIMIC_ERR_INPUT, "nicp: both meshes need triangles");
    mimic_nicp_options o = opt ? *opt : (mimic_nicp_options){ 0 };
    if (o.coarse > 0 && (src->nwelded > o.coarse || dst->nwelded > o.coarse))
        return register_coarse(src, src_up, src_skel, dst, dst_up, dst_skel, &o, out, err);
    return register_mesh(src, src_up, src_skel, dst, dst_up, dst_skel, o, NULL, 0, out, err);
}

int mimic_nicp_map_point(const mimic_nicp *r, int tri, const double bary[3], int *out_tri,
                         double out_bary[3], double out_p[3]) {
    if (tri < 0 || tri >= r->ntri) return 1;
    double p[3] = { 0, 0, 0 };
    for (int k = 0; k < 3; k++)
        for (int d = 0; d < 3; d++) p[d] += bary[k] * r->pos[3 * (size_t)r->tri[3 * (size_t)tri + k] + d];
    int t;
    double b[3], q[3];
    if (!mimic_bvh_closest(&r->target, p, 0, q, &t, b, NULL)) return 1;
    *out_tri = t;
    memcpy(out_bary, b, sizeof b);
    if (out_p) memcpy(out_p, q, sizeof q);
    return 0;
}

void mimic_nicp_apply_support(const mimic_nicp *r, const mimic_joint_support *sup,
                              const double p[3], double out[3]) {
    out[0] = out[1] = out[2] = 0;
    for (int k = 0; k < sup->n; k++) {
        const double *A = r->xf + 12 * (size_t)sup->vertex[k];
        for (int d = 0; d < 3; d++)
            out[d] += sup->weight[k] * (A[4 * d] * p[0] + A[4 * d + 1] * p[1] + A[4 * d + 2] * p[2] + A[4 * d + 3]);
    }
}

mimic_result mimic_nicp_transfer_joints(const mimic_nicp *r, const mimic_mesh *src,
                                        const mimic_skeleton *src_skel, mimic_skeleton *out,
                                        mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (src->nv != r->nv || src->nwelded != r->nwelded)
        return mimic_fail(err, MIMIC_ERR_USAGE, "nicp: the mesh is not the registered source");
    int n = src_skel->njoints;
    if (n <= 0) return MIMIC_OK;
    mimic_bvh b;
    mimic_result res = mimic_bvh_build(&b, src->v, src->nv, src->tri, src->ntri, err);
    if (res) return res;
    out->joints = mimic_calloc((size_t)n, sizeof *out->joints);
    if (!out->joints) { mimic_bvh_free(&b); return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); }
    out->njoints = n;
    for (int j = 0; j < n; j++) {
        mimic_joint *o = &out->joints[j];
        const mimic_joint *s = &src_skel->joints[j];
        memcpy(o->name, s->name, sizeof o->name);
        o->parent = s->parent;
        mimic_joint_support sup;
        if (mimic_joint_support_compute(src, &b, s->pos, &sup)) mimic_nicp_apply_support(r, &sup, s->pos, o->pos);
        else xform(r->init, s->pos, o->pos);
        mimic_mat4_identity(o->pre);
        mimic_mat4_identity(o->bind_global);
        mimic_mat4_identity(o->inv_bind);
        mimic_mat4_identity(o->rest_local);
        for (int k = 0; k < 3; k++) {
            o->bind_global[4 * k + 3] = o->pos[k];
            o->inv_bind[4 * k + 3] = -o->pos[k];
            o->rest_local[4 * k + 3] = o->pos[k] - (o->parent >= 0 && o->parent < j ? out->joints[o->parent].pos[k] : 0);
        }
    }
    mimic_bvh_free(&b);
    return MIMIC_OK;
}
