/* Pose matching between skeletons; see pose_transfer.h. */
#include "rig/pose_transfer.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geometry/polar.h"
#include "util/util.h"

static void mat3_mul(const double a[9], const double b[9], double o[9])
{
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) o[3 * r + c] = a[3 * r] * b[c] + a[3 * r + 1] * b[3 + c] + a[3 * r + 2] * b[6 + c];
}

static void mat3_apply(const double a[9], const double p[3], double o[3])
{
    for (int r = 0; r < 3; r++) o[r] = a[3 * r] * p[0] + a[3 * r + 1] * p[1] + a[3 * r + 2] * p[2];
}

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static double angle_deg(const double a[3], const double b[3])
{
    double na = norm3(a), nb = norm3(b);
    if (!(na > 0 && nb > 0)) return 0;
    double c = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (na * nb);
    return acos(c > 1 ? 1 : c < -1 ? -1 : c) * 180 / M_PI;
}

/* The smallest rotation taking direction a to direction b. */
static void min_rotation(const double a[3], const double b[3], double R[9])
{
    double na = norm3(a), nb = norm3(b), u[3], v[3];
    for (int k = 0; k < 3; k++) u[k] = a[k] / na, v[k] = b[k] / nb;
    double c = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    double x[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    if (c < -1 + 1e-12) {   /* opposite: half a turn about any axis ⟂ u */
        double t[3] = {fabs(u[0]) < 0.9 ? 1 : 0, fabs(u[0]) < 0.9 ? 0 : 1, 0};
        double w[3] = {u[1] * t[2] - u[2] * t[1], u[2] * t[0] - u[0] * t[2], u[0] * t[1] - u[1] * t[0]};
        double nw = norm3(w);
        for (int k = 0; k < 3; k++) w[k] /= nw;
        for (int r = 0; r < 3; r++)
            for (int q = 0; q < 3; q++) R[3 * r + q] = 2 * w[r] * w[q] - (r == q);
        return;
    }
    /* Rodrigues with k = x/|x|, sinθ = |x|, cosθ = c: R = I + [x] + [x]²/(1+c) */
    double K[9] = {0, -x[2], x[1], x[2], 0, -x[0], -x[1], x[0], 0}, K2[9];
    mat3_mul(K, K, K2);
    for (int q = 0; q < 9; q++) R[q] = (q % 4 == 0) + K[q] + K2[q] / (1 + c);
}

void mimic_pose_transfer_free(mimic_pose_transfer *pt)
{
    free(pt->src_of);
    free(pt->src_parent);
    free(pt->tparent);
    free(pt->tanc);
    free(pt->tj0);
    free(pt->sj0);
    free(pt->A);
    free(pt->len_ratio);
    free(pt->sx);
    free(pt->Q);
    free(pt->R);
    free(pt->tx);
    memset(pt, 0, sizeof *pt);
}

mimic_result mimic_pose_transfer_prepare(mimic_pose_transfer *pt, const mimic_skeleton *sskel,
                                         const double *sj0, const mimic_skeleton *tskel,
                                         const double *tj0, const int *match, const double C[9],
                                         double root_scale, mimic_error *err)
{
    memset(pt, 0, sizeof *pt);
    int ms = sskel->njoints, mt = tskel->njoints;
    pt->ms = ms;
    pt->mt = mt;
    pt->root_scale = root_scale;
    memcpy(pt->C, C, sizeof pt->C);
    pt->src_of = mimic_calloc((size_t)mt, sizeof(int));
    pt->src_parent = mimic_calloc((size_t)mt, sizeof(int));
    pt->tparent = mimic_calloc((size_t)mt, sizeof(int));
    pt->tanc = mimic_calloc((size_t)mt, sizeof(int));
    pt->tj0 = mimic_calloc(3 * (size_t)mt, sizeof(double));
    pt->sj0 = mimic_calloc(3 * (size_t)ms, sizeof(double));
    pt->A = mimic_calloc(9 * (size_t)mt, sizeof(double));
    pt->len_ratio = mimic_calloc((size_t)mt, sizeof(double));
    pt->sx = mimic_calloc(3 * (size_t)ms, sizeof(double));
    pt->Q = mimic_calloc(9 * (size_t)mt, sizeof(double));
    pt->R = mimic_calloc(9 * (size_t)ms, sizeof(double));
    pt->tx = mimic_calloc(3 * (size_t)mt, sizeof(double));
    if (!pt->R || !pt->tx || !pt->src_of || !pt->src_parent || !pt->tparent || !pt->tanc || !pt->tj0 || !pt->sj0 ||
        !pt->A || !pt->len_ratio || !pt->sx || !pt->Q) {
        mimic_pose_transfer_free(pt);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    memcpy(pt->tj0, tj0, 3 * (size_t)mt * sizeof(double));
    for (int j = 0; j < ms; j++) mat3_apply(C, sj0 + 3 * j, pt->sj0 + 3 * j);
    for (int t = 0; t < mt; t++) pt->src_of[t] = -1;
    for (int s = ms - 1; s >= 0; s--)
        if (match[s] >= 0 && match[s] < mt) pt->src_of[match[s]] = s;
    pt->src_root = 0;
    for (int t = 0; t < mt; t++)
        if (tskel->joints[t].parent < 0 && pt->src_of[t] >= 0) {
            pt->src_root = pt->src_of[t];
            break;
        }
    double hs = 0, ht = 0;
    for (int j = 0; j < ms; j++)
        for (int k = 0; k < 3; k++) hs = fmax(hs, fabs(pt->sj0[3 * j + k] - pt->sj0[k]));
    for (int t = 0; t < mt; t++)
        for (int k = 0; k < 3; k++) ht = fmax(ht, fabs(tj0[3 * t + k] - tj0[k]));
    /* The characters' size ratio for links that are no bones: summed bone
     * lengths, which no pose changes (the joints' extent did: an A-posed
     * target's arm span, 0.83 of the T-posed source's, pulled the hands'
     * IK goals 7.6% of the height in). */
    double ls = 0, lt = 0;
    for (int t = 0; t < mt; t++) {
        int p = tskel->joints[t].parent, s = pt->src_of[t];
        if (p < 0 || p >= t || s < 0 || pt->src_of[p] < 0 || sskel->joints[s].parent != pt->src_of[p]) continue;
        if (tskel->joints[t].no_deform || tskel->joints[p].no_deform) continue;
        double ds[3], dt[3];
        for (int k = 0; k < 3; k++) {
            ds[k] = pt->sj0[3 * s + k] - pt->sj0[3 * pt->src_of[p] + k];
            dt[k] = tj0[3 * t + k] - tj0[3 * p + k];
        }
        ls += norm3(ds);
        lt += norm3(dt);
    }
    double size = ls > 0 && lt > 0 ? lt / ls : hs > 0 ? ht / hs : 1;
    for (int t = 0; t < mt; t++) {
        int p = tskel->joints[t].parent;
        pt->tparent[t] = p >= 0 && p < t ? p : -1;
        int a = pt->tparent[t];
        while (a >= 0 && pt->src_of[a] < 0) a = pt->tparent[a];
        pt->tanc[t] = a;
        pt->src_parent[t] = a >= 0 ? pt->src_of[a] : -1;
        int s = pt->src_of[t];
        if (s >= 0 && a >= 0) {
            double ds[3], dt[3];
            for (int k = 0; k < 3; k++) {
                ds[k] = pt->sj0[3 * s + k] - pt->sj0[3 * pt->src_parent[t] + k];
                dt[k] = tj0[3 * t + k] - tj0[3 * a + k];
            }
            /* A bone of (near) zero length at rest has no length to scale:
             * its offset in a frame (an IK goal leaving its link) is copied
             * at the characters' size ratio. */
            /* A link through a helper (an IK chain's goal, hung from the
             * spine) is no bone: its rest length is the pose's (an arms-down
             * mrfixit's hands 0.42 of the T-pose's distance from the spine),
             * so it scales by the characters' size ratio. */
            int helper = tskel->joints[t].no_deform || tskel->joints[a].no_deform ||
                         sskel->joints[s].no_deform || sskel->joints[pt->src_parent[t]].no_deform;
            if (helper) pt->len_ratio[t] = size;
            else if (norm3(ds) > 1e-4 * hs && norm3(dt) > 1e-4 * ht) pt->len_ratio[t] = norm3(dt) / norm3(ds);
            else if (norm3(ds) <= 1e-4 * hs && norm3(dt) <= 1e-4 * ht) pt->len_ratio[t] = -size;
        }
    }
    /* Alignment of each matched joint from the bones that start at it: the
     * rotation taking the target's rest bone directions onto the source's
     * (Kabsch over the children, with the normal of the two longest
     * non-parallel ones so that two bones fix all three axes; one bone: the
     * smallest rotation). A joint with no such bone takes its ancestor's.
     * Bones to helpers (IK goals, poles: joints either side marks as moving
     * no vertex) count only where no bone to a deforming joint starts there:
     * an arms-down mrfixit's spine IK goals, 43° from the source's and
     * mirrored, turned its chest 168° round. */
    for (int t = 0; t < mt; t++) {
        double *A = pt->A + 9 * t;
        int a = pt->tanc[t];
        if (pt->src_of[t] < 0) a = pt->tparent[t];
        if (a >= 0) memcpy(A, pt->A + 9 * a, 9 * sizeof(double));
        else for (int q = 0; q < 9; q++) A[q] = q % 4 == 0;
        if (pt->src_of[t] < 0) continue;
        double H[9] = {0}, best[2][2][3];
        double bl[2] = {0, 0};
        int nc = 0, deforming = 0;
#define HELPER(c) (tskel->joints[c].no_deform || sskel->joints[pt->src_of[c]].no_deform)
        for (int c = t + 1; c < mt; c++)
            if (pt->tanc[c] == t && pt->src_of[c] >= 0 && pt->len_ratio[c] > 0 && !HELPER(c)) deforming = 1;
        for (int c = t + 1; c < mt; c++) {
            if (pt->tanc[c] != t || pt->src_of[c] < 0 || !(pt->len_ratio[c] > 0)) continue;
            if (deforming && HELPER(c)) continue;
            double ds[3], dt[3];
            for (int k = 0; k < 3; k++) {
                ds[k] = pt->sj0[3 * pt->src_of[c] + k] - pt->sj0[3 * pt->src_of[t] + k];
                dt[k] = tj0[3 * c + k] - tj0[3 * t + k];
            }
            double l = norm3(dt), ls = norm3(ds);
            for (int r = 0; r < 3; r++)
                for (int q = 0; q < 3; q++) H[3 * r + q] += (ds[r] / ls) * (dt[q] / l) * l;
            nc++;
            /* keep the two longest mutually non-parallel bones */
            if (l > bl[0]) {
                if (bl[0] > 0 && angle_deg(dt, best[0][1]) > 10 && angle_deg(dt, best[0][1]) < 170) {
                    memcpy(best[1], best[0], sizeof best[0]);
                    bl[1] = bl[0];
                }
                memcpy(best[0][0], ds, sizeof ds);
                memcpy(best[0][1], dt, sizeof dt);
                bl[0] = l;
            } else if (l > bl[1] && angle_deg(dt, best[0][1]) > 10 && angle_deg(dt, best[0][1]) < 170) {
                memcpy(best[1][0], ds, sizeof ds);
                memcpy(best[1][1], dt, sizeof dt);
                bl[1] = l;
            }
        }
#undef HELPER
        if (nc == 0) continue;
        if (bl[1] > 0) {
            double ns[3], nt[3];
            const double *s0 = best[0][0], *s1 = best[1][0], *t0 = best[0][1], *t1 = best[1][1];
            ns[0] = s0[1] * s1[2] - s0[2] * s1[1], ns[1] = s0[2] * s1[0] - s0[0] * s1[2], ns[2] = s0[0] * s1[1] - s0[1] * s1[0];
            nt[0] = t0[1] * t1[2] - t0[2] * t1[1], nt[1] = t0[2] * t1[0] - t0[0] * t1[2], nt[2] = t0[0] * t1[1] - t0[1] * t1[0];
            double lns = norm3(ns), lnt = norm3(nt);
            if (lns > 0 && lnt > 0)
                for (int r = 0; r < 3; r++)
                    for (int q = 0; q < 3; q++) H[3 * r + q] += (ns[r] / lns) * (nt[q] / lnt) * bl[0];
            mimic_polar_rotation(H, A);
        } else {
            /* One bone: the ancestor's alignment, then the smallest swing
             * onto the source's bone, so the twist is the ancestor's (a
             * forearm of an A-posed target turned 10° about itself, its
             * fingers 20-40°, taking the smallest rotation alone). */
            double v[3], S[9], SA[9];
            mat3_apply(A, best[0][1], v);
            min_rotation(v, best[0][0], S);
            mat3_mul(S, A, SA);
            memcpy(A, SA, sizeof SA);
        }
    }
    /* The disagreement over bones that move vertices: a link to a helper
     * has no direction of its own (the IK goals above). */
    for (int t = 0; t < mt; t++) {
        if (pt->src_of[t] < 0 || !(pt->len_ratio[t] > 0)) continue;
        if (tskel->joints[t].no_deform || sskel->joints[pt->src_of[t]].no_deform) continue;
        int a = pt->tanc[t];
        double ds[3], dt[3], adt[3];
        for (int k = 0; k < 3; k++) {
            ds[k] = pt->sj0[3 * pt->src_of[t] + k] - pt->sj0[3 * pt->src_parent[t] + k];
            dt[k] = tj0[3 * t + k] - tj0[3 * a + k];
        }
        mat3_apply(pt->A + 9 * a, dt, adt);
        pt->max_disagreement_deg = fmax(pt->max_disagreement_deg, angle_deg(ds, dt));
        pt->aligned_disagreement_deg = fmax(pt->aligned_disagreement_deg, angle_deg(ds, adt));
    }
    return MIMIC_OK;
}

void mimic_pose_transfer_apply(mimic_pose_transfer *pt, const double *Ms, double *Mt)
{
    const double *C = pt->C;
    /* Source transforms in the target's frame: C M Cᵀ; joints and rotations. */
    double *R = pt->R, *X = pt->tx;
    for (int j = 0; j < pt->ms; j++) {
        const double *M = Ms + 16 * j;
        double L[9] = {M[0], M[1], M[2], M[4], M[5], M[6], M[8], M[9], M[10]}, t[3] = {M[3], M[7], M[11]};
        double CL[9], LC[9], Ct[3];
        double CT[9] = {C[0], C[3], C[6], C[1], C[4], C[7], C[2], C[5], C[8]};
        mat3_mul(C, L, CL);
        mat3_mul(CL, CT, LC);
        mat3_apply(C, t, Ct);
        double x[3];
        mat3_apply(LC, pt->sj0 + 3 * j, x);
        for (int k = 0; k < 3; k++) pt->sx[3 * j + k] = x[k] + Ct[k];
        mimic_polar_rotation(LC, R + 9 * j);
    }
    for (int t = 0; t < pt->mt; t++) {
        int s = pt->src_of[t], p = pt->tparent[t], a = pt->tanc[t];
        double *Q = pt->Q + 9 * t, x[3];
        if (s >= 0 || p < 0) {
            int sr = s >= 0 ? s : pt->src_root;
            mat3_mul(R + 9 * sr, pt->A + 9 * t, Q);
        } else {
            memcpy(Q, pt->Q + 9 * p, 9 * sizeof(double));
        }
        if (s >= 0 && pt->len_ratio[t] != 0) {
            double f = fabs(pt->len_ratio[t]);
            for (int k = 0; k < 3; k++)
                x[k] = X[3 * a + k] + f * (pt->sx[3 * s + k] - pt->sx[3 * pt->src_parent[t] + k]);
        } else if (p >= 0) {
            double d[3], Rd[3];
            for (int k = 0; k < 3; k++) d[k] = pt->tj0[3 * t + k] - pt->tj0[3 * p + k];
            mat3_apply(pt->Q + 9 * p, d, Rd);
            for (int k = 0; k < 3; k++) x[k] = X[3 * p + k] + Rd[k];
        } else {
            int sr = s >= 0 ? s : pt->src_root;
            for (int k = 0; k < 3; k++)
                x[k] = pt->tj0[3 * t + k] + pt->root_scale * (pt->sx[3 * sr + k] - pt->sj0[3 * sr + k]);
        }
        memcpy(X + 3 * t, x, sizeof x);
    }
    /* A bone with one matched child is swung to point at it: rotations
     * read from a mesh sequence are biased where few vertices follow one
     * bone rigidly (snoutx10k's thighs 7.8° on average), the joints' places
     * less so. snoutx10k → mrfixit and back, a sequence onto the rig, 22
     * clips: 0.344% → 0.325% and 0.325% → 0.301%; rigs' own frames and
     * automatic target weights unchanged. Swinging joints with several
     * children (hips, chest, hands) towards all of them cost 0.3 point.
     * A rig's own transforms are exact and an IK goal may leave its link,
     * so they are kept as they are. */
    for (int t = 0; t < pt->mt && pt->swing; t++) {
        int c = -1, n = 0;
        for (int k = t + 1; k < pt->mt; k++)
            if (pt->tanc[k] == t && pt->src_of[k] >= 0 && pt->len_ratio[k] > 0) c = k, n++;
        if (n != 1) continue;
        double d0[3], d[3], qd[3], S[9], Q2[9];
        for (int k = 0; k < 3; k++) d0[k] = pt->tj0[3 * c + k] - pt->tj0[3 * t + k], d[k] = X[3 * c + k] - X[3 * t + k];
        mat3_apply(pt->Q + 9 * t, d0, qd);
        if (!(norm3(qd) > 0 && norm3(d) > 0)) continue;
        min_rotation(qd, d, S);
        mat3_mul(S, pt->Q + 9 * t, Q2);
        memcpy(pt->Q + 9 * t, Q2, sizeof Q2);
    }
    for (int t = 0; t < pt->mt; t++) {
        double *Q = pt->Q + 9 * t, *x = X + 3 * t, *M = Mt + 16 * t;
        double Qx[3];
        mat3_apply(Q, pt->tj0 + 3 * t, Qx);
        for (int r = 0; r < 3; r++) {
            for (int q = 0; q < 3; q++) M[4 * r + q] = Q[3 * r + q];
            M[4 * r + 3] = x[r] - Qx[r];
        }
        M[12] = M[13] = M[14] = 0, M[15] = 1;
    }
}

void mimic_lbs(const double *rest, int nv, const mimic_skin *skin, const double *M, float *out)
{
    for (int i = 0; i < nv; i++) {
        const double *p = rest + 3 * (size_t)i;
        int a = skin->start[i], b = skin->start[i + 1];
        double acc[3] = {0, 0, 0}, ws = 0;
        for (int e = a; e < b; e++) {
            const double *T = M + 16 * (size_t)skin->joint[e];
            double w = skin->weight[e];
            ws += w;
            for (int r = 0; r < 3; r++) acc[r] += w * (T[4 * r] * p[0] + T[4 * r + 1] * p[1] + T[4 * r + 2] * p[2] + T[4 * r + 3]);
        }
        for (int k = 0; k < 3; k++) out[3 * (size_t)i + k] = (float)(ws > 0 ? acc[k] + (1 - ws) * p[k] : p[k]);
    }
}
