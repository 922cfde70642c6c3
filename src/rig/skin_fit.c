/* Inverse linear blend skinning; see skin_fit.h. */
#include "rig/skin_fit.h"

#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geometry/polar.h"
#include "util/util.h"

/* Coupling of each joint's transform to its parent's, relative to the mean
 * diagonal of the data term. Small enough that a joint with support is
 * fitted to its vertices (the fit of rigged frames stays exact to ~1e-6 of
 * the height), large enough to define the joints with none. */
#define COUPLING 1e-6

/* Sweeps of the rigid refinement: each joint in turn is the rigid transform
 * that best explains what the other joints leave of its vertices. On
 * snoutx10k's taunt (rigged frames) the largest matrix error of a supported
 * joint is 2.8e-4 after 0 sweeps, 1.0e-6 after 3, 2e-7 after 20 (but 1.3e-3
 * for a finger after 3, 2e-6 after 20). */
#define RIGID_SWEEPS 8
/* Pull of a joint's rotation towards its parent's, relative to the trace of
 * its vertices' covariance: decides only what they leave undetermined (the
 * twist of a joint whose vertices lie on a line). 1e-3 biased an upper arm
 * by 1.2e-2 (matrix entries); 1e-6 leaves rigged frames exact. */
#define PRIOR 1e-6
/* A joint is fitted to its vertices when their weights add up to this many
 * vertices fully bound, else placed by its neighbours. Counting vertices
 * with any weight let refitted weights (skin_refine.c) hand the Neck of
 * snoutx10k, which its automatic weights leave empty, 1.5 vertices' worth
 * spread thin over the head: its transform, read from them in the swim
 * clip, turned 180° (mrfixit from snoutx10k's swim as a mesh sequence: 161%
 * of the height from the exact answer; 3.4% with the rule). 3 was chosen
 * on snoutx10k → mrfixit over the 22 clips (mean 0.645% → 0.544% as both
 * unrigged, taunt as a sequence onto the rig unchanged; 2: 0.549%, 4: 0.559%
 * and taunt's largest error 4.7% → 9.5%, the fingers). */
#define MIN_SUPPORT 3.0

void mimic_skin_fit_free(mimic_skin_fit *f)
{
    free(f->vstart);
    free(f->vjoint);
    free(f->vcoef);
    free(f->raw);
    free(f->N);
    free(f->rhs);
    free(f->supported);
    free(f->parent);
    free(f->rest);
    free(f->pred);
    free(f->vweight);
    free(f->jstart);
    free(f->jrow);
    free(f->jentry);
    free(f->q);
    free(f->centre);
    free(f->joint0);
    memset(f, 0, sizeof *f);
}

mimic_result mimic_skin_fit_prepare(mimic_skin_fit *f, const mimic_mesh *m, const double *rest,
                                    const mimic_skin *skin, const mimic_skeleton *s,
                                    mimic_error *err)
{
    memset(f, 0, sizeof *f);
    if (!rest) rest = m->v;
    int nj = s->njoints, nv = m->nv;
    if (nj <= 0 || skin->nv != nv) return mimic_fail(err, MIMIC_ERR_USAGE, "skin fit: no skin for this mesh");
    int nw = m->nwelded;
    size_t dim = 4 * (size_t)nj, nnz = (size_t)skin->start[nv];
    f->nj = nj;
    f->vstart = mimic_calloc((size_t)nw + 1, sizeof(int));
    f->vjoint = mimic_calloc(nnz + 1, sizeof(int));
    f->vcoef = mimic_calloc(4 * nnz + 1, sizeof(double));
    f->raw = mimic_calloc((size_t)nw + 1, sizeof(int));
    f->N = mimic_calloc(dim * dim, sizeof(double));
    f->rhs = mimic_calloc(dim * 3, sizeof(double));
    f->supported = mimic_calloc((size_t)nj, 1);
    f->parent = mimic_calloc((size_t)nj, sizeof(int));
    unsigned char *seen = mimic_calloc((size_t)nw + 1, 1);
    if (!f->vstart || !f->vjoint || !f->vcoef || !f->raw || !f->N || !f->rhs || !f->supported || !f->parent || !seen) {
        free(seen);
        mimic_skin_fit_free(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < nv; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], rest[3 * i + k]);
            hi[k] = fmax(hi[k], rest[3 * i + k]);
        }
    f->h = 0;
    for (int k = 0; k < 3; k++) {
        f->c[k] = 0.5 * (lo[k] + hi[k]);
        f->h = fmax(f->h, hi[k] - lo[k]);
    }
    if (!(f->h > 0)) f->h = 1;
    /* One row per welded vertex: duplicates along seams would count twice. */
    size_t e = 0;
    int n = 0;
    double *count = mimic_calloc((size_t)nj, sizeof(double));   /* summed weights */
    if (!count) {
        free(seen);
        mimic_skin_fit_free(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int i = 0; i < nv; i++) {
        int w = m->weld[i];
        if (seen[w]) continue;
        seen[w] = 1;
        f->raw[n] = i;
        double p[4] = {0, 0, 0, 1};
        for (int k = 0; k < 3; k++) p[k] = (rest[3 * i + k] - f->c[k]) / f->h;
        for (int q = skin->start[i]; q < skin->start[i + 1]; q++) {
            int j = skin->joint[q];
            double wt = skin->weight[q];
            if (j < 0 || j >= nj || !(wt > 0)) continue;
            f->vjoint[e] = j;
            for (int k = 0; k < 4; k++) f->vcoef[4 * e + k] = wt * p[k];
            count[j] += wt;
            e++;
        }
        f->vstart[++n] = (int)e;
    }
    f->n = n;
    free(seen);
    f->rest = mimic_calloc(3 * (size_t)n + 3, sizeof(double));
    f->pred = mimic_calloc(3 * (size_t)n + 3, sizeof(double));
    f->vweight = mimic_calloc(e + 1, sizeof(double));
    f->jstart = mimic_calloc((size_t)nj + 1, sizeof(int));
    f->jrow = mimic_calloc(e + 1, sizeof(int));
    f->jentry = mimic_calloc(e + 1, sizeof(int));
    f->q = mimic_calloc(3 * e + 3, sizeof(double));
    f->centre = mimic_calloc(3 * (size_t)nj, sizeof(double));
    f->joint0 = mimic_calloc(3 * (size_t)nj, sizeof(double));
    if (!f->rest || !f->pred || !f->vweight || !f->jstart || !f->jrow || !f->jentry || !f->q ||
        !f->centre || !f->joint0) {
        free(count);
        mimic_skin_fit_free(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int j = 0; j < nj; j++) memcpy(f->joint0 + 3 * j, s->joints[j].pos, 3 * sizeof(double));
    for (int r = 0; r < n; r++) {
        memcpy(f->rest + 3 * (size_t)r, rest + 3 * (size_t)f->raw[r], 3 * sizeof(double));
        for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++) {
            f->vweight[a] = f->vcoef[4 * a + 3];   /* weight · 1 */
            f->jstart[f->vjoint[a] + 1]++;
        }
    }
    for (int j = 0; j < nj; j++) f->jstart[j + 1] += f->jstart[j];
    {
        int *fill = mimic_calloc((size_t)nj, sizeof(int));
        double *sw = mimic_calloc((size_t)nj, sizeof(double));
        if (!fill || !sw) {
            free(fill), free(sw), free(count);
            mimic_skin_fit_free(f);
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        }
        for (int r = 0; r < n; r++)
            for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++) {
                int j = f->vjoint[a], k = f->jstart[j] + fill[j]++;
                f->jrow[k] = r;
                f->jentry[k] = a;
                double ww = f->vweight[a] * f->vweight[a];
                sw[j] += ww;
                for (int q = 0; q < 3; q++) f->centre[3 * j + q] += ww * f->rest[3 * (size_t)r + q];
            }
        for (int j = 0; j < nj; j++)
            for (int q = 0; q < 3; q++) f->centre[3 * j + q] = sw[j] > 0 ? f->centre[3 * j + q] / sw[j] : s->joints[j].pos[q];
        free(fill);
        free(sw);
    }
    /* Normal matrix AᵀA (upper triangle is all dpotrf reads; fill both). */
    for (int r = 0; r < n; r++)
        for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++)
            for (int b = f->vstart[r]; b < f->vstart[r + 1]; b++)
                for (int p = 0; p < 4; p++)
                    for (int q = 0; q < 4; q++)
                        f->N[(4 * (size_t)f->vjoint[a] + p) * dim + 4 * (size_t)f->vjoint[b] + q] +=
                            f->vcoef[4 * a + p] * f->vcoef[4 * b + q];
    double tr = 0;
    for (size_t d = 0; d < dim; d++) tr += f->N[d * dim + d];
    double lam = COUPLING * (tr > 0 ? tr / (double)dim : 1);
    /* Coupling to the parent: λ‖M_j − M_p‖², and roots λ‖M_j − I‖² (on the
     * right-hand side), so every joint is determined. */
    for (int j = 0; j < nj; j++) {
        f->supported[j] = count[j] >= MIN_SUPPORT;
        int p = s->joints[j].parent;
        f->parent[j] = p >= 0 && p < nj ? p : -1;
        for (int k = 0; k < 4; k++) {
            size_t dj = 4 * (size_t)j + k;
            f->N[dj * dim + dj] += lam;
            if (p >= 0 && p < nj) {
                size_t dp = 4 * (size_t)p + k;
                f->N[dp * dim + dp] += lam;
                f->N[dj * dim + dp] -= lam;
                f->N[dp * dim + dj] -= lam;
            }
        }
    }
    free(count);
    lapack_int info = LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', (lapack_int)dim, f->N, (lapack_int)dim);
    if (info != 0) {
        mimic_skin_fit_free(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "skin fit: normal matrix not positive definite");
    }
    f->lam = lam;
    return MIMIC_OK;
}

static void apply34(const double *M, const double p[3], double o[3])
{
    for (int r = 0; r < 3; r++) o[r] = M[4 * r] * p[0] + M[4 * r + 1] * p[1] + M[4 * r + 2] * p[2] + M[4 * r + 3];
}

/* Sets M to the rotation R about its own placement: M = [R | x − R x0]. */
static void set_rigid(double *M, const double R[9], const double x0[3], const double x[3])
{
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) M[4 * r + c] = R[3 * r + c];
        M[4 * r + 3] = x[r] - (R[3 * r] * x0[0] + R[3 * r + 1] * x0[1] + R[3 * r + 2] * x0[2]);
    }
    M[12] = M[13] = M[14] = 0, M[15] = 1;
}

static void rot_of(const double *M, double R[9])
{
    double L[9] = {M[0], M[1], M[2], M[4], M[5], M[6], M[8], M[9], M[10]};
    mimic_polar_rotation(L, R);
}

/* The affine fit made rigid: block Procrustes over the supported joints,
 * each against the frame minus the other joints' share, with a weak pull
 * towards the parent's rotation for joints whose vertices leave a twist
 * undetermined; then every unsupported joint placed by its parent and
 * turned so that its bones point at its supported children. */
static void rigid_refine(mimic_skin_fit *f, const float *frame, double *M)
{
    int nj = f->nj;
    double *pred = f->pred;
    for (int j = 0; j < nj; j++) {
        if (!f->supported[j]) continue;
        double R[9];
        rot_of(M + 16 * j, R);
        double c[3] = {0, 0, 0};
        apply34(M + 16 * j, f->centre + 3 * j, c);
        set_rigid(M + 16 * j, R, f->centre + 3 * j, c);
    }
    for (int sweep = 0; sweep < RIGID_SWEEPS; sweep++) {
        /* pred: every vertex as the current transforms skin it */
        for (int r = 0; r < f->n; r++) {
            double acc[3] = {0, 0, 0};
            for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++) {
                double q[3];
                apply34(M + 16 * f->vjoint[a], f->rest + 3 * (size_t)r, q);
                for (int k = 0; k < 3; k++) acc[k] += f->vweight[a] * q[k];
            }
            memcpy(pred + 3 * (size_t)r, acc, sizeof acc);
        }
        for (int j = 0; j < nj; j++) {
            if (!f->supported[j]) continue;
            /* weighted centroids, then the cross-covariance */
            double sw = 0, pc[3] = {0, 0, 0}, qc[3] = {0, 0, 0};
            for (int e = f->jstart[j]; e < f->jstart[j + 1]; e++) {
                int r = f->jrow[e], a = f->jentry[e];
                double w = f->vweight[a], q[3], mine[3];
                apply34(M + 16 * j, f->rest + 3 * (size_t)r, mine);
                const float *y = frame + 3 * (size_t)f->raw[r];
                for (int k = 0; k < 3; k++) q[k] = (y[k] - pred[3 * (size_t)r + k] + w * mine[k]) / w;
                double ww = w * w;
                sw += ww;
                for (int k = 0; k < 3; k++) pc[k] += ww * f->rest[3 * (size_t)r + k], qc[k] += ww * q[k];
                memcpy(f->q + 3 * (size_t)e, q, sizeof q);
            }
            if (!(sw > 0)) continue;
            for (int k = 0; k < 3; k++) pc[k] /= sw, qc[k] /= sw;
            double H[9] = {0};
            for (int e = f->jstart[j]; e < f->jstart[j + 1]; e++) {
                int r = f->jrow[e];
                double ww = f->vweight[f->jentry[e]] * f->vweight[f->jentry[e]];
                for (int a = 0; a < 3; a++)
                    for (int b = 0; b < 3; b++)
                        H[3 * a + b] += ww * (f->q[3 * (size_t)e + a] - qc[a]) * (f->rest[3 * (size_t)r + b] - pc[b]);
            }
            double Rp[9], R[9], tr = 0;
            int p = f->parent[j];
            if (p >= 0) rot_of(M + 16 * p, Rp);
            else for (int k = 0; k < 9; k++) Rp[k] = k % 4 == 0;
            for (int k = 0; k < 9; k += 4) tr += fabs(H[k]);
            for (int k = 0; k < 9; k++) H[k] += PRIOR * tr * Rp[k];
            mimic_polar_rotation(H, R);
            /* the placement: the rotation about the centroids */
            set_rigid(M + 16 * j, R, pc, qc);
            /* keep pred current for the next joints of this sweep: what the
             * others predict (y − w q) plus this joint's new share */
            for (int e = f->jstart[j]; e < f->jstart[j + 1]; e++) {
                int r = f->jrow[e];
                double w = f->vweight[f->jentry[e]], mine[3];
                const float *y = frame + 3 * (size_t)f->raw[r];
                apply34(M + 16 * j, f->rest + 3 * (size_t)r, mine);
                for (int k = 0; k < 3; k++) pred[3 * (size_t)r + k] = y[k] - w * f->q[3 * (size_t)e + k] + w * mine[k];
            }
        }
    }
    /* Unsupported joints, parents first. */
    for (int j = 0; j < nj; j++) {
        if (f->supported[j]) continue;
        int p = f->parent[j];
        double Rp[9], x[3];
        const double *x0 = f->joint0 + 3 * j;
        /* Placed by a supported child at the same rest position (an IK
         * link sits on its goal), else by its parent, else (a root) by any
         * supported child (the pelvis carries the root); else it stays. */
        int by = -1;
        for (int c = j + 1; c < nj && by < 0; c++) {
            double d2 = 0;
            for (int k = 0; k < 3; k++) d2 += (f->joint0[3 * c + k] - x0[k]) * (f->joint0[3 * c + k] - x0[k]);
            if (f->parent[c] == j && f->supported[c] && d2 < 1e-12 * f->h * f->h) by = c;
        }
        if (by < 0) by = p;
        for (int c = j + 1; c < nj && by < 0; c++)
            if (f->parent[c] == j && f->supported[c]) by = c;
        if (p >= 0) rot_of(M + 16 * p, Rp);
        else for (int k = 0; k < 9; k++) Rp[k] = k % 4 == 0;
        if (by >= 0) apply34(M + 16 * by, x0, x);
        else memcpy(x, x0, sizeof x);
        double H[9] = {0};
        int nc = 0;
        for (int c = j + 1; c < nj; c++) {
            if (f->parent[c] != j || !f->supported[c]) continue;
            double xc[3], d0[3], d[3], n0 = 0, n1 = 0;
            apply34(M + 16 * c, f->joint0 + 3 * c, xc);
            for (int k = 0; k < 3; k++) {
                d0[k] = f->joint0[3 * c + k] - x0[k];
                d[k] = xc[k] - x[k];
                n0 += d0[k] * d0[k], n1 += d[k] * d[k];
            }
            if (!(n0 > 1e-12 * f->h * f->h && n1 > 0)) continue;
            n0 = sqrt(n0), n1 = sqrt(n1);
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) H[3 * a + b] += (d[a] / n1) * (d0[b] / n0);
            nc++;
        }
        double R[9];
        if (nc) {
            /* the parent's rotation, swung so that the bones point at the children */
            for (int k = 0; k < 9; k++) H[k] += 1e-3 * Rp[k];
            mimic_polar_rotation(H, R);
        } else {
            memcpy(R, Rp, sizeof R);
        }
        set_rigid(M + 16 * j, R, x0, x);
    }
}

void mimic_skin_fit_frame(mimic_skin_fit *f, const float *frame, double *M)
{
    size_t dim = 4 * (size_t)f->nj;
    memset(f->rhs, 0, dim * 3 * sizeof(double));
    for (int r = 0; r < f->n; r++) {
        const float *v = frame + 3 * (size_t)f->raw[r];
        double y[3];
        for (int k = 0; k < 3; k++) y[k] = (v[k] - f->c[k]) / f->h;
        for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++)
            for (int p = 0; p < 4; p++)
                for (int k = 0; k < 3; k++) f->rhs[(4 * (size_t)f->vjoint[a] + p) * 3 + k] += f->vcoef[4 * a + p] * y[k];
    }
    /* Roots: λ‖M_j − I‖² puts λ·I's columns on the right-hand side. */
    for (int j = 0; j < f->nj; j++)
        if (f->parent[j] < 0)
            for (int k = 0; k < 3; k++) f->rhs[(4 * (size_t)j + k) * 3 + k] += f->lam;
    LAPACKE_dpotrs(LAPACK_ROW_MAJOR, 'U', (lapack_int)dim, 3, f->N, (lapack_int)dim, f->rhs, 3);
    /* Normalised M' (rows k: x'_k = Σ_p M'[p][k] p'_p) back to model space:
     * x = c + h M'ᵀ((p − c)/h, 1). */
    for (int j = 0; j < f->nj; j++) {
        double *o = M + 16 * (size_t)j;
        const double *x = f->rhs + 12 * (size_t)j;   /* 4 rows (p) × 3 cols (k) */
        for (int k = 0; k < 3; k++) {
            double t = f->c[k] + f->h * x[3 * 3 + k];
            for (int p = 0; p < 3; p++) {
                o[4 * k + p] = x[3 * p + k];
                t -= x[3 * p + k] * f->c[p];
            }
            o[4 * k + 3] = t;
        }
        o[12] = o[13] = o[14] = 0;
        o[15] = 1;
    }
    rigid_refine(f, frame, M);
}
