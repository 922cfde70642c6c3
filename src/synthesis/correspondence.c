#include "synthesis/correspondence.h"
#include <math.h>
#include "geometry/bvh.h"
#include "geometry/winding_number.h"

/* Limbs whose thickness ratio leaves [MIN_RATIO, 1/MIN_RATIO] are not the
 * same part (a hand against a fist, a shoulder pad against bare skin):
 * measured on snoutx10k → mrfixit punch, 0.25 and 0.15 differ by 0.03% of
 * the height, 0.01 (keep all) costs 0.2%. */
#define MIN_RATIO 0.15

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Rotation (3×3 row-major) taking unit a to unit b by the smallest angle;
 * opposite directions get the half turn about an axis normal to a. */
static void rotation_between(const double a[3], const double b[3], double R[9])
{
    double v[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    double c = dot3(a, b);
    if (c < -1 + 1e-9) {
        double e[3] = {fabs(a[0]) < 0.9 ? 1 : 0, fabs(a[0]) < 0.9 ? 0 : 1, 0};
        double d = dot3(e, a), n[3];
        for (int k = 0; k < 3; k++) n[k] = e[k] - d * a[k];
        double l = sqrt(dot3(n, n));
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) R[3 * i + j] = 2 * n[i] * n[j] / (l * l) - (i == j);
        return;
    }
    double K[9] = {0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double k2 = 0;
            for (int k = 0; k < 3; k++) k2 += K[3 * i + k] * K[3 * k + j];
            R[3 * i + j] = (i == j) + K[3 * i + j] + k2 / (1 + c);
        }
}

/* Where the ray o + t·d leaves the body: the first hit beyond which the
 * winding number drops below 1/2. Hits on inner layers (overlapping armour
 * pieces, a separate head) are passed. eps: model-unit step beyond a hit.
 * Returns 0 when the ray never leaves within tmax. */
static int exit_t(const mimic_bvh *b, const mimic_winding_tree *body, const double o[3],
                  const double d[3], double tmax, double eps, double *t_out)
{
    double t = 0, step = eps / sqrt(dot3(d, d));
    for (int hit = 0; hit < 32; hit++) {
        if (!mimic_bvh_ray(b, o, d, t + 1e-3 * step, tmax, &t, NULL)) return 0;
        double q[3];
        for (int c = 0; c < 3; c++) q[c] = o[c] + (t + step) * d[c];
        if (mimic_winding_tree_query(body, q) < 0.5) {
            *t_out = t;
            return 1;
        }
    }
    return 0;
}

mimic_result mimic_surface_correspondence(const mimic_body *tgt, const mimic_body *src, int m,
                                          const double *x, int n, const double *depth, int nd,
                                          double *xt_out, double *ys_out, int *kept,
                                          mimic_error *err)
{
    *kept = 0;
    mimic_bvh bt, bs;
    mimic_result r = mimic_bvh_build(&bt, tgt->v, tgt->nv, tgt->tri, tgt->ntri, err);
    if (r) return r;
    if ((r = mimic_bvh_build(&bs, src->v, src->nv, src->tri, src->ntri, err))) {
        mimic_bvh_free(&bt);
        return r;
    }
    mimic_winding_tree *wt = NULL, *ws = NULL;
    if ((r = mimic_winding_tree_build(&wt, tgt->v, tgt->tri, tgt->ntri, err)) ||
        (r = mimic_winding_tree_build(&ws, src->v, src->tri, src->ntri, err))) {
        mimic_winding_tree_free(wt);
        mimic_bvh_free(&bt);
        mimic_bvh_free(&bs);
        return r;
    }
    /* The step beyond a hit: 1e-3 of each body's bounding-box diagonal. */
    double eps_t = 0, eps_s = 0;
    for (int s = 0; s < 2; s++) {
        const mimic_body *bo = s ? src : tgt;
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (int i = 0; i < bo->nv; i++)
            for (int c = 0; c < 3; c++) {
                lo[c] = fmin(lo[c], bo->v[3 * i + c]);
                hi[c] = fmax(hi[c], bo->v[3 * i + c]);
            }
        double dg = 0;
        for (int c = 0; c < 3; c++) dg += (hi[c] - lo[c]) * (hi[c] - lo[c]);
        *(s ? &eps_s : &eps_t) = 1e-3 * sqrt(dg);
    }
    int out = 0;
    for (int i = 0; i < n; i++) {
        const double *p = x + 3 * i;
        /* The target's bones by distance; the nearest few are tried in turn
           (a point hidden from the nearest bone, e.g. in an armpit, is
           usually seen from the next). */
        enum { TRIES = 4 };
        int cand[TRIES];
        double cd[TRIES], ct[TRIES];
        int nc = 0;
        for (int k = 0; k < m; k++) {
            int a = tgt->parent[k];
            if (a < 0) continue;
            const double *ja = tgt->joints + 3 * a, *jc = tgt->joints + 3 * k;
            double e[3], w[3];
            for (int c = 0; c < 3; c++) {
                e[c] = jc[c] - ja[c];
                w[c] = p[c] - ja[c];
            }
            double ee = dot3(e, e), t = ee > 0 ? dot3(w, e) / ee : 0;
            t = t < 0 ? 0 : t > 1 ? 1 : t;
            double d2 = 0;
            for (int c = 0; c < 3; c++) d2 += (w[c] - t * e[c]) * (w[c] - t * e[c]);
            int at = nc < TRIES ? nc++ : TRIES;
            while (at > 0 && cd[at - 1] > d2) {
                if (at < TRIES) {
                    cand[at] = cand[at - 1];
                    cd[at] = cd[at - 1];
                    ct[at] = ct[at - 1];
                }
                at--;
            }
            if (at < TRIES) {
                cand[at] = k;
                cd[at] = d2;
                ct[at] = t;
            }
        }
        for (int ci = 0; ci < nc; ci++) {
            int k = cand[ci], a = tgt->parent[k];
            double t = ct[ci];
            double foot_t[3], foot_s[3], u[3], us[3], dt[3], ds[3], R[9];
            for (int c = 0; c < 3; c++) {
                dt[c] = tgt->joints[3 * k + c] - tgt->joints[3 * a + c];
                ds[c] = src->joints[3 * k + c] - src->joints[3 * a + c];
                foot_t[c] = tgt->joints[3 * a + c] + t * dt[c];
                foot_s[c] = src->joints[3 * a + c] + t * ds[c];
                u[c] = p[c] - foot_t[c];
            }
            double lt = sqrt(dot3(dt, dt)), ls = sqrt(dot3(ds, ds)), r0 = sqrt(dot3(u, u));
            if (!(lt > 0 && ls > 0 && r0 > 0)) continue;
            for (int c = 0; c < 3; c++) {
                dt[c] /= lt;
                ds[c] /= ls;
            }
            rotation_between(dt, ds, R);
            for (int c = 0; c < 3; c++)
                us[c] = R[3 * c] * u[0] + R[3 * c + 1] * u[1] + R[3 * c + 2] * u[2];
            /* x must be where the target ray leaves the body. Bone points
               outside a body are kept: dropping them (and so leaving parts
               of the target surface without data) measured worse. Both rays
               search equally far, so identical bodies give identical pairs
               (a shorter target search once made s ≠ 1 on covered points). */
            double rt, rs;
            if (!exit_t(&bt, wt, foot_t, u, 8.0, eps_t, &rt)) rt = 1.0;
            if (rt < 0.95) continue;
            if (!exit_t(&bs, ws, foot_s, us, 8.0, eps_s, &rs)) continue;
            double s = rs / rt;
            if (s < MIN_RATIO || s > 1 / MIN_RATIO) continue;
            for (int l = 0; l < nd; l++, out++)
                for (int c = 0; c < 3; c++) {
                    xt_out[3 * out + c] = foot_t[c] + depth[l] * u[c];
                    ys_out[3 * out + c] = foot_s[c] + depth[l] * us[c] * s;
                }
            break;
        }
    }
    mimic_winding_tree_free(wt);
    mimic_winding_tree_free(ws);
    mimic_bvh_free(&bt);
    mimic_bvh_free(&bs);
    *kept = out;
    return MIMIC_OK;
}

