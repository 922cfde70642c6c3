/* Inverse linear blend skinning; see skin_fit.h. */
#include "rig/skin_fit.h"

#include <cblas.h>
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

/* The rigid refinement: block Gauss-Seidel sweeps, each joint in turn the
 * rigid transform that best explains what the other joints leave of its
 * vertices, until no normalised matrix entry moves by more than RIGID_TOL
 * in a sweep (at most RIGID_SWEEPS). A sweep costs per pair of joints
 * sharing vertices (moments), not per vertex. On snoutx10k's rigged frames
 * (taunt, forward; 20 frames each) the largest matrix error of a supported
 * joint is 4.7e-6 with 1e-7 (16 sweeps) as with 1e-9 (24), against 1.7e-4
 * for 8 fixed sweeps; 1e-7 of the height is far below a float's frame. */
#define RIGID_TOL 1e-7
#define RIGID_SWEEPS 200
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
/* A joint holding less than this share of its heaviest child's weight is
 * not supported either (placed by its parent, turned towards its
 * children): a short neck between a chest and a head that automatic
 * weights give the head piece keeps a sliver of the weight (Red Eclipse's
 * female: 5.1 against the head's 301; its artist's 42.9), and its transform
 * read from those vertices threw the vertices the target's artist gives the
 * neck 13.7% of the height (female → male as a sequence onto the rig,
 * runcycle0: 0.513% → 0.238% mean, 1.46% max; the cube2 rigs' joints all
 * hold 7% of their children's or more). */
#define STARVED 0.05

/* The per-frame scratch, for a fit or a shared copy. */
static int alloc_scratch(mimic_skin_fit *f)
{
    f->rhs = mimic_calloc(24 * (size_t)f->nj, sizeof(double));
    f->A = mimic_calloc(12 * (size_t)f->nj, sizeof(double));
    f->Rfixed = mimic_calloc(9 * (size_t)f->nj, sizeof(double));
    f->stale = mimic_calloc((size_t)f->nj, 1);
    return f->rhs && f->A && f->Rfixed && f->stale;
}

static void free_scratch(mimic_skin_fit *f)
{
    free(f->rhs);
    free(f->A);
    free(f->Rfixed);
    free(f->stale);
}

mimic_result mimic_skin_fit_share(mimic_skin_fit *copy, const mimic_skin_fit *f, mimic_error *err)
{
    *copy = *f;
    copy->shared = 1;
    if (alloc_scratch(copy)) return MIMIC_OK;
    free_scratch(copy);
    memset(copy, 0, sizeof *copy);
    return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
}

void mimic_skin_fit_free(mimic_skin_fit *f)
{
    free_scratch(f);
    if (f->shared) {
        memset(f, 0, sizeof *f);
        return;
    }
    free(f->vstart);
    free(f->vjoint);
    free(f->vcoef);
    free(f->raw);
    free(f->jstart);
    free(f->jraw);
    free(f->jcoef);
    free(f->jsum);
    free(f->N);
    free(f->supported);
    free(f->parent);
    free(f->gstart);
    free(f->gjoint);
    free(f->G);
    free(f->sw);
    free(f->centre);
    free(f->joint0);
    memset(f, 0, sizeof *f);
}

mimic_result mimic_skin_fit_prepare(mimic_skin_fit *f, const mimic_mesh *m, const double *rest,
                                    const mimic_skin *skin, const mimic_skeleton *s,
                                    mimic_error *err)
{
    return mimic_skin_fit_prepare_trusted(f, m, rest, skin, s, NULL, err);
}

mimic_result mimic_skin_fit_prepare_trusted(mimic_skin_fit *f, const mimic_mesh *m, const double *rest,
                                            const mimic_skin *skin, const mimic_skeleton *s,
                                            const double *trust, mimic_error *err)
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
    f->supported = mimic_calloc((size_t)nj, 1);
    f->parent = mimic_calloc((size_t)nj, sizeof(int));
    unsigned char *seen = mimic_calloc((size_t)nw + 1, 1);
    if (!f->vstart || !f->vjoint || !f->vcoef || !f->raw || !f->N || !alloc_scratch(f) || !f->supported || !f->parent || !seen) {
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
        /* a row weighted by t: design row √t·(w p), moments t·(w p)·y */
        double p[4] = {0, 0, 0, 1}, rt = trust ? sqrt(fmax(trust[i], 0)) : 1;
        for (int k = 0; k < 3; k++) p[k] = rt * (rest[3 * i + k] - f->c[k]) / f->h;
        p[3] = rt;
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
    f->gstart = mimic_calloc((size_t)nj + 1, sizeof(int));
    f->sw = mimic_calloc((size_t)nj, sizeof(double));
    f->centre = mimic_calloc(3 * (size_t)nj, sizeof(double));
    f->joint0 = mimic_calloc(3 * (size_t)nj, sizeof(double));
    unsigned char *adj = mimic_calloc((size_t)nj * nj, 1);
    if (!f->gstart || !f->sw || !f->centre || !f->joint0 || !adj) {
        free(count), free(adj);
        mimic_skin_fit_free(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int j = 0; j < nj; j++) memcpy(f->joint0 + 3 * j, s->joints[j].pos, 3 * sizeof(double));
    f->jstart = mimic_calloc((size_t)nj + 1, sizeof(int));
    f->jraw = mimic_calloc(e + 1, sizeof(int));
    f->jcoef = mimic_calloc(4 * e + 1, sizeof(double));
    f->jsum = mimic_calloc(4 * (size_t)nj, sizeof(double));
    int *fill = mimic_calloc((size_t)nj, sizeof(int));
    if (!f->jstart || !f->jraw || !f->jcoef || !f->jsum || !fill) {
        free(count), free(adj), free(fill);
        mimic_skin_fit_free(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (size_t a = 0; a < e; a++) f->jstart[f->vjoint[a] + 1]++;
    for (int j = 0; j < nj; j++) f->jstart[j + 1] += f->jstart[j];
    for (int r = 0; r < n; r++)
        for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++) {
            int j = f->vjoint[a], k = f->jstart[j] + fill[j]++;
            double rt = trust ? sqrt(fmax(trust[f->raw[r]], 0)) : 1;
            f->jraw[k] = 3 * f->raw[r];
            for (int p = 0; p < 4; p++) {
                f->jcoef[4 * (size_t)k + p] = rt * f->vcoef[4 * (size_t)a + p];
                f->jsum[4 * j + p] += f->jcoef[4 * (size_t)k + p];
            }
        }
    free(fill);
    /* The pairs of joints that share a vertex, and their moments. */
    for (int r = 0; r < n; r++)
        for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++)
            for (int b = f->vstart[r]; b < f->vstart[r + 1]; b++)
                if (f->vjoint[a] != f->vjoint[b]) adj[(size_t)f->vjoint[a] * nj + f->vjoint[b]] = 1;
    int *slot = mimic_calloc((size_t)nj * nj, sizeof(int));
    size_t npair = 0;
    for (size_t k = 0; k < (size_t)nj * nj; k++) npair += adj[k];
    f->gjoint = mimic_calloc(npair + 1, sizeof(int));
    f->G = mimic_calloc(16 * npair + 1, sizeof(double));
    if (!slot || !f->gjoint || !f->G) {
        free(count), free(adj), free(slot);
        mimic_skin_fit_free(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int j = 0; j < nj; j++) {
        f->gstart[j + 1] = f->gstart[j];
        for (int a = 0; a < nj; a++)
            if (adj[(size_t)j * nj + a]) {
                slot[(size_t)j * nj + a] = f->gstart[j + 1];
                f->gjoint[f->gstart[j + 1]++] = a;
            }
    }
    free(adj);
    for (int r = 0; r < n; r++)
        for (int a = f->vstart[r]; a < f->vstart[r + 1]; a++) {
            int j = f->vjoint[a];
            const double *ca = f->vcoef + 4 * (size_t)a;   /* w_j (p', 1) */
            f->sw[j] += ca[3] * ca[3];
            for (int k = 0; k < 3; k++) f->centre[3 * j + k] += ca[3] * ca[k];
            for (int b = f->vstart[r]; b < f->vstart[r + 1]; b++) {
                if (f->vjoint[b] == j) continue;
                double *G = f->G + 16 * (size_t)slot[(size_t)j * nj + f->vjoint[b]];
                const double *cb = f->vcoef + 4 * (size_t)b;
                for (int p = 0; p < 4; p++)
                    for (int q = 0; q < 4; q++) G[4 * p + q] += ca[p] * cb[q];
            }
        }
    free(slot);
    for (int j = 0; j < nj; j++)
        for (int k = 0; k < 3; k++)
            f->centre[3 * j + k] = f->sw[j] > 0 ? f->centre[3 * j + k] / f->sw[j]
                                                : (s->joints[j].pos[k] - f->c[k]) / f->h;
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
        double heaviest = 0;
        for (int c = 0; c < nj; c++)
            if (s->joints[c].parent == j) heaviest = fmax(heaviest, count[c]);
        f->supported[j] = count[j] >= MIN_SUPPORT && !(count[j] < STARVED * heaviest);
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
    /* N is symmetric: its row-major upper triangle is the column-major
     * lower one, which the per-frame triangular solves read in place. */
    lapack_int info = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', (lapack_int)dim, f->N, (lapack_int)dim);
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

/* Sets the 3×4 M to the rotation R about its own placement: [R | x − R x0]. */
static void set_rigid34(double *M, const double R[9], const double x0[3], const double x[3])
{
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) M[4 * r + c] = R[3 * r + c];
        M[4 * r + 3] = x[r] - (R[3 * r] * x0[0] + R[3 * r + 1] * x0[1] + R[3 * r + 2] * x0[2]);
    }
}

static void set_rigid(double *M, const double R[9], const double x0[3], const double x[3])
{
    set_rigid34(M, R, x0, x);
    M[12] = M[13] = M[14] = 0, M[15] = 1;
}

static double det3(const double a[9])
{
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
}

static void rot_of(const double *M, double R[9])
{
    double L[9] = {M[0], M[1], M[2], M[4], M[5], M[6], M[8], M[9], M[10]};
    mimic_polar_rotation(L, R);
}

/* Joint j's rest point x0 (normalised) and where joint a's transform puts it. */
static void joint_point(const mimic_skin_fit *f, int j, int a, double x[3], double y[3])
{
    for (int k = 0; k < 3; k++) x[k] = (f->joint0[3 * j + k] - f->c[k]) / f->h;
    apply34(f->A + 12 * (size_t)a, x, y);
}

/* Bone rigidity for joint j's Procrustes: where a supported joint's parent is
 * supported too, both transforms should carry the joint to one place. Adds
 * to j's sums the point pairs (x0_j → its parent's image of it) and, per
 * such child c, (x0_c → c's image of it), each with the bone's weight;
 * returns the weight added. */
static double bone_points(const mimic_skin_fit *f, int j, double Sqp[9], double Sq[3], double Sp[3])
{
    double added = 0;
    for (int c = j; c < f->nj; c++) {   /* parents precede children */
        int a = f->parent[c];
        if (!(c == j || a == j) || a < 0 || !f->supported[a] || !f->supported[c] || !(f->sw[a] > 0 && f->sw[c] > 0)) continue;
        double mu = f->bone * fmin(f->sw[a], f->sw[c]), x[3], y[3];
        joint_point(f, c, c == j ? a : c, x, y);
        for (int k = 0; k < 3; k++) {
            Sq[k] += mu * y[k];
            Sp[k] += mu * x[k];
            for (int b = 0; b < 3; b++) Sqp[3 * k + b] += mu * y[k] * x[b];
        }
        added += mu;
    }
    return added;
}

/* The affine fit made rigid: block Procrustes over the supported joints,
 * each against the frame minus the other joints' share, with a weak pull
 * towards the parent's rotation for joints whose vertices leave a twist
 * undetermined; then every unsupported joint placed by its parent and
 * turned so that its bones point at its supported children.
 * In normalised coordinates with A_a (3×4) the transforms, joint j's
 * weighted residual moments are B = Y_j − Σ_{a≠j} A_a G_ja (Y_j: the
 * frame's moments f->rhs): B's last column is Σ w² q = sw·q̄ and
 * H = B[:, 0:3] − B[:, 3] p̄ᵀ the cross-covariance about the centroids. */
static void rigid_refine(mimic_skin_fit *f, const double *Y, double *M)
{
    int nj = f->nj;
    double *A = f->A;
    for (int j = 0; j < nj; j++) {
        /* unsupported joints keep their affine fit through the sweeps */
        if (!f->supported[j]) {
            rot_of(A + 12 * j, f->Rfixed + 9 * j);
            continue;
        }
        double *Aj = A + 12 * j, R[9], x[3];
        rot_of(Aj, R);
        apply34(Aj, f->centre + 3 * j, x);
        set_rigid34(Aj, R, f->centre + 3 * j, x);
    }
    /* A joint is solved again only while a joint it depends on (one that
     * shares its vertices, or its parent) moved by more than the tolerance. */
    unsigned char *stale = f->stale;
    for (int j = 0; j < nj; j++) stale[j] = f->supported[j] && f->sw[j] > 0;
    f->sweeps = 0;
    for (int sweep = 0; sweep < RIGID_SWEEPS; sweep++) {
        int moved = 0;
        f->sweeps++;
        for (int j = 0; j < nj; j++) {
            if (!stale[j]) continue;
            stale[j] = 0;
            double B[12];
            for (int k = 0; k < 3; k++)
                for (int p = 0; p < 4; p++) B[4 * k + p] = Y[(4 * (size_t)j + p) * 3 + k];
            for (int g = f->gstart[j]; g < f->gstart[j + 1]; g++) {
                const double *Aa = A + 12 * (size_t)f->gjoint[g], *G = f->G + 16 * (size_t)g;
                for (int k = 0; k < 3; k++)
                    for (int p = 0; p < 4; p++)
                        B[4 * k + p] -= Aa[4 * k] * G[p] + Aa[4 * k + 1] * G[4 + p] + Aa[4 * k + 2] * G[8 + p] +
                                        Aa[4 * k + 3] * G[12 + p];
            }
            /* Uncentred sums: S_qp = Σ w² q pᵀ, S_q = Σ w² q, S_p, W = Σ w²;
             * then the bones' joint points (bone_points) join them. */
            double Sqp[9], Sq[3], Sp[3], W = f->sw[j];
            for (int k = 0; k < 3; k++) {
                Sq[k] = B[4 * k + 3];
                Sp[k] = f->sw[j] * f->centre[3 * j + k];
                for (int b = 0; b < 3; b++) Sqp[3 * k + b] = B[4 * k + b];
            }
            if (f->bone > 0) W += bone_points(f, j, Sqp, Sq, Sp);
            double H[9], qc[3], pc[3], tr = 0;
            for (int k = 0; k < 3; k++) qc[k] = Sq[k] / W, pc[k] = Sp[k] / W;
            for (int k = 0; k < 3; k++)
                for (int b = 0; b < 3; b++) H[3 * k + b] = Sqp[3 * k + b] - W * qc[k] * pc[b];
            double Rp[9], R[9];
            int p = f->parent[j];
            if (p >= 0 && f->supported[p]) {   /* already rigid */
                for (int k = 0; k < 9; k++) Rp[k] = A[12 * p + 4 * (k / 3) + k % 3];
            } else if (p >= 0) {
                memcpy(Rp, f->Rfixed + 9 * p, sizeof Rp);
            } else {
                for (int k = 0; k < 9; k++) Rp[k] = k % 4 == 0;
            }
            for (int k = 0; k < 9; k += 4) tr += fabs(H[k]);
            for (int k = 0; k < 9; k++) H[k] += (PRIOR * tr + f->steady) * Rp[k];
            /* Scaled to unit determinant (the rotation is the same), the
             * polar iteration starts near its fixed point: H's scale is
             * that of the normalised moments, ~1e-4 for a hand. */
            double d = cbrt(fabs(det3(H)));
            if (d > 0)
                for (int k = 0; k < 9; k++) H[k] /= d;
            mimic_polar_rotation(H, R);
            /* the placement: the rotation about the centroids */
            double old[12], change = 0;
            memcpy(old, A + 12 * j, sizeof old);
            set_rigid34(A + 12 * j, R, pc, qc);
            for (int k = 0; k < 12; k++) change = fmax(change, fabs(A[12 * j + k] - old[k]));
            if (!(change >= RIGID_TOL)) continue;
            moved = 1;
            for (int g = f->gstart[j]; g < f->gstart[j + 1]; g++) stale[f->gjoint[g]] = f->supported[f->gjoint[g]] && f->sw[f->gjoint[g]] > 0;
            for (int c = j + 1; c < nj; c++)
                if (f->parent[c] == j) stale[c] = f->supported[c] && f->sw[c] > 0;
            if (f->bone > 0 && p >= 0) stale[p] = f->supported[p] && f->sw[p] > 0;
        }
        if (!moved) break;
    }
    /* Back to model space: x = c + h A ((p − c)/h, 1) = L p + (c − L c + h t). */
    for (int j = 0; j < nj; j++) {
        double *o = M + 16 * (size_t)j;
        const double *Aj = A + 12 * (size_t)j;
        for (int k = 0; k < 3; k++) {
            double t = f->c[k] + f->h * Aj[4 * k + 3];
            for (int q = 0; q < 3; q++) {
                o[4 * k + q] = Aj[4 * k + q];
                t -= Aj[4 * k + q] * f->c[q];
            }
            o[4 * k + 3] = t;
        }
        o[12] = o[13] = o[14] = 0;
        o[15] = 1;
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
    double *Y = f->rhs, *X = f->rhs + dim * 3;
    /* Y_j[p][k] = Σ c_p (y_k − c_k)/h over joint j's entries, accumulated
     * on the raw floats and centred after. */
    for (int j = 0; j < f->nj; j++) {
        /* twelve named sums, so that they stay in registers */
        double a0 = 0, a1 = 0, a2 = 0, a3 = 0, a4 = 0, a5 = 0, a6 = 0, a7 = 0, a8 = 0, a9 = 0, a10 = 0, a11 = 0;
        for (int e = f->jstart[j]; e < f->jstart[j + 1]; e++) {
            const float *v = frame + f->jraw[e];
            const double *cf = f->jcoef + 4 * (size_t)e, y0 = v[0], y1 = v[1], y2 = v[2];
            a0 += cf[0] * y0, a1 += cf[0] * y1, a2 += cf[0] * y2;
            a3 += cf[1] * y0, a4 += cf[1] * y1, a5 += cf[1] * y2;
            a6 += cf[2] * y0, a7 += cf[2] * y1, a8 += cf[2] * y2;
            a9 += cf[3] * y0, a10 += cf[3] * y1, a11 += cf[3] * y2;
        }
        const double acc[12] = {a0, a1, a2, a3, a4, a5, a6, a7, a8, a9, a10, a11};
        for (int p = 0; p < 4; p++)
            for (int k = 0; k < 3; k++)
                Y[12 * (size_t)j + 3 * p + k] = (acc[3 * p + k] - f->jsum[4 * j + p] * f->c[k]) / f->h;
    }
    /* X (column-major, dim × 3) = Y + λ·I's columns at the roots (their
     * λ‖M_j − I‖²), then N⁻¹ X by the two triangular solves. */
    for (size_t i = 0; i < dim; i++)
        for (int k = 0; k < 3; k++) X[k * dim + i] = Y[3 * i + k];
    for (int j = 0; j < f->nj; j++)
        if (f->parent[j] < 0)
            for (int k = 0; k < 3; k++) X[k * dim + 4 * (size_t)j + k] += f->lam;
    for (int k = 0; k < 3; k++) {
        cblas_dtrsv(CblasColMajor, CblasLower, CblasNoTrans, CblasNonUnit, (int)dim, f->N, (int)dim, X + k * dim, 1);
        cblas_dtrsv(CblasColMajor, CblasLower, CblasTrans, CblasNonUnit, (int)dim, f->N, (int)dim, X + k * dim, 1);
    }
    /* Normalised A_j (rows k: x'_k = Σ_p X[4j + p][k] p'_p). */
    for (int j = 0; j < f->nj; j++)
        for (int k = 0; k < 3; k++)
            for (int p = 0; p < 4; p++) f->A[12 * j + 4 * k + p] = X[k * dim + 4 * (size_t)j + p];
    rigid_refine(f, Y, M);
}
