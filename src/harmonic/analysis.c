#include "harmonic/analysis.h"
#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

mimic_result mimic_pinv(double *a, int m, int n, double cutoff, double *out, int *rank,
                        double *smax, double *smin_kept, mimic_error *err)
{
    int k = m < n ? m : n;
    double *s = mimic_calloc((size_t)k, sizeof *s);
    double *u = mimic_calloc((size_t)m * k, sizeof *u);
    double *vt = mimic_calloc((size_t)k * n, sizeof *vt);
    mimic_result rc = MIMIC_OK;
    if (!s || !u || !vt) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (SVD of %d×%d)", m, n);
        goto done;
    }
    lapack_int info = LAPACKE_dgesdd(LAPACK_ROW_MAJOR, 'S', m, n, a, n, s, u, k, vt, n);
    if (info != 0) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "SVD of the %d×%d kernel matrix failed (%d)",
                        m, n, (int)info);
        goto done;
    }
    int r = 0;
    for (int i = 0; i < k; i++) {
        double inv = (s[0] > 0.0 && s[i] >= cutoff * s[0]) ? 1.0 / s[i] : 0.0;
        if (inv > 0.0) r = i + 1;
        for (int j = 0; j < n; j++) vt[(size_t)i * n + j] *= inv;
    }
    if (rank) *rank = r;
    if (smax) *smax = k ? s[0] : 0.0;
    if (smin_kept) *smin_kept = r ? s[r - 1] : 0.0;
    if (r == 0) memset(out, 0, (size_t)n * m * sizeof *out);
    else   /* out = (S⁺Vt)ᵀ Uᵀ over the kept r singular triplets */
        cblas_dgemm(CblasRowMajor, CblasTrans, CblasTrans, n, m, r, 1.0, vt, n, u, k, 0.0, out,
                    m);
done:
    free(s);
    free(u);
    free(vt);
    return rc;
}

void mimic_analysis_free(mimic_analysis *an)
{
    if (!an) return;
    free(an->coll);
    free(an->pinv);
    free(an->D);
    free(an->Kp);
    free(an->rest_p);
    free(an->B);
    memset(an, 0, sizeof *an);
}

mimic_result mimic_analysis_prepare(mimic_analysis *an, const mimic_harmonic_basis *b,
                                    const double *points, int np, double svd_cutoff,
                                    mimic_error *err)
{
    memset(an, 0, sizeof *an);
    if (svd_cutoff <= 0.0) svd_cutoff = MIMIC_DEFAULT_SVD_CUTOFF;
    if (b->nc < 1 || b->na < 1 || b->nb != b->na + 4 || np < 0 || np > MIMIC_MAX_COUNT)
        return mimic_fail(err, MIMIC_ERR_USAGE, "analysis: empty basis or bad point count");
    if (!mimic_all_finite_d(points, (size_t)np * 3))
        return mimic_fail(err, MIMIC_ERR_INPUT, "analysis: non-finite joint or point position");
    int nc = b->nc, na = b->na, nb = b->nb;
    an->nb = nb;
    an->nc = nc;
    an->np = np;
    an->np_frame = np;
    an->nv = b->nv;
    an->scale = b->scale;
    memcpy(an->center, b->center, sizeof an->center);
    memcpy(an->up_min, b->bmin, sizeof an->up_min);
    memcpy(an->up_max, b->bmax, sizeof an->up_max);
    an->coll = mimic_calloc((size_t)nc, sizeof *an->coll);
    an->pinv = mimic_calloc((size_t)nb * nc, sizeof *an->pinv);
    an->D = mimic_calloc((size_t)3 * np * nb, sizeof *an->D);
    an->Kp = mimic_calloc((size_t)np * nb, sizeof *an->Kp);
    an->rest_p = mimic_calloc((size_t)np * 3, sizeof *an->rest_p);
    an->B = mimic_calloc((size_t)nc * 3, sizeof *an->B);
    double *K = mimic_calloc((size_t)nc * na, sizeof *K);
    double *L = mimic_calloc((size_t)nc * 4, sizeof *L);
    double *Lp = mimic_calloc((size_t)4 * nc, sizeof *Lp);
    double *LpK = mimic_calloc((size_t)4 * na, sizeof *LpK);
    double *row = mimic_calloc((size_t)nb, sizeof *row);
    mimic_result rc = MIMIC_OK;
    if (!an->coll || !an->pinv || !an->D || !an->Kp || !an->rest_p || !an->B || !K || !L ||
        !Lp || !LpK || !row) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (analysis, %d×%d)", nc, nb);
        goto done;
    }
    memcpy(an->coll, b->coll, (size_t)nc * sizeof *an->coll);
    for (int i = 0; i < nc; i++) {
        mimic_mfs_values(b->q, na, b->c + 3 * i, row);
        memcpy(K + (size_t)i * na, row, (size_t)na * sizeof *K);
        memcpy(L + (size_t)i * 4, row + na, 4 * sizeof *L);
    }
    /* L⁺ (4×nc); the linear block is well conditioned in normalized coordinates,
       a flat mesh just loses one direction. */
    double *Lc = an->pinv;   /* scratch: the SVD destroys its input */
    memcpy(Lc, L, (size_t)nc * 4 * sizeof *Lc);
    rc = mimic_pinv(Lc, nc, 4, 1e-10, Lp, NULL, NULL, NULL, err);
    if (rc != MIMIC_OK) goto done;
    /* K' = K − L (L⁺ K) */
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, 4, na, nc, 1.0, Lp, nc, K, na, 0.0,
                LpK, na);
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, nc, na, 4, -1.0, L, 4, LpK, na, 1.0,
                K, na);
    /* Rows 0..na-1 of pinv: K'⁺ (na×nc). */
    rc = mimic_pinv(K, nc, na, svd_cutoff, an->pinv, &an->rank, &an->sigma_max,
                    &an->sigma_min_kept, err);
    if (rc != MIMIC_OK) goto done;
    /* Rows na..na+3: L⁺ − (L⁺K) K'⁺. */
    memcpy(an->pinv + (size_t)na * nc, Lp, (size_t)4 * nc * sizeof *Lp);
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, 4, nc, na, -1.0, LpK, na, an->pinv,
                nc, 1.0, an->pinv + (size_t)na * nc, nc);
    for (int p = 0; p < np; p++) {
        double x[3];
        mimic_harmonic_normalize(b, points + 3 * p, x);
        memcpy(an->rest_p + 3 * p, x, sizeof x);
        mimic_mfs_values(b->q, na, x, an->Kp + (size_t)p * nb);
        mimic_mfs_gradients(b->q, na, x, an->D + (size_t)3 * p * nb);
    }
done:
    free(K);
    free(L);
    free(Lp);
    free(LpK);
    free(row);
    if (rc != MIMIC_OK) mimic_analysis_free(an);
    return rc;
}

void mimic_analysis_frame(mimic_analysis *an, const float *frame, double *W, double *G,
                          double *fp)
{
    for (int i = 0; i < an->nc; i++)
        for (int k = 0; k < 3; k++)
            an->B[3 * i + k] = ((double)frame[3 * an->coll[i] + k] - an->center[k]) * an->scale;
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, an->nb, 3, an->nc, 1.0, an->pinv,
                an->nc, an->B, 3, 0.0, W, 3);
    int n = an->np_frame < an->np ? an->np_frame : an->np;
    if (n <= 0) return;
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, 3 * n, 3, an->nb, 1.0, an->D,
                an->nb, W, 3, 0.0, G, 3);
    if (fp)
        cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, n, 3, an->nb, 1.0, an->Kp,
                    an->nb, W, 3, 0.0, fp, 3);
}
