#include "synthesis/synthesis.h"
#include <cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/spd.h"
#include "util/util.h"

/* Measured on the self-retarget of mrfixit's idle clip (101 frames, 1861
 * vertices, 75 joints, na 384, d 0.04, 5 points per bone; mean / max vertex
 * error in % of the height; analysis alone: 0.43 / 5.1):
 *   smooth  1e-10: 5.1/34   1e-9: 3.2/20   1e-8: 1.8/8.0   3e-8: 0.66/5.4
 *           5e-8: 0.68/5.4  1e-7: 0.70/5.5  3e-7: 0.77/5.8  1e-5: 3.0/8.3
 *   bone    0.01: 0.660     0.1: 0.660      1: 0.676        10: 2.6 (1 point/bone)
 *   pos     1 … 1000: no change (the root is also held by its Jacobian rows)
 *   ridge   1e-12 … 1e-6: no change; 1e-4: 0.98
 *   points per bone  0: 3.8   1: 1.2   3: 0.75   5: 0.68   8: 0.65
 * The bone term cannot help when target = source; it keeps lengths when the
 * proportions differ, so it stays on at a weight that costs nothing here. */
mimic_synthesis_weights mimic_synthesis_default_weights(void)
{
    return (mimic_synthesis_weights){.smooth = MIMIC_DEFAULT_W_SMOOTH, .pos = MIMIC_DEFAULT_W_POS,
                                     .bone = MIMIC_DEFAULT_W_BONE, .ridge = 1e-12,
                                     .bone_iters = 3};
}

void mimic_synthesis_free(mimic_synthesis *s)
{
    if (!s) return;
    free(s->Dt);
    free(s->P);
    free(s->Kp);
    free(s->Bm);
    free(s->bones);
    free(s->len);
    free(s->M);
    free(s->M0);
    free(s->M1);
    free(s->M2);
    free(s->rhs_last);
    for (int i = 0; i < s->nblocks; i++) free(s->blocks[i].R);
    free(s->blocks);
    free(s->rhs);
    free(s->rhs0);
    free(s->T);
    free(s->dir);
    free(s->Wt);
    mimic_mfs_eval_free(&s->eval);
    memset(s, 0, sizeof *s);
}

mimic_result mimic_synthesis_prepare(mimic_synthesis *s, const mimic_synthesis_setup *st,
                                     const mimic_analysis *an, const mimic_synthesis_weights *w,
                                     mimic_error *err)
{
    memset(s, 0, sizeof *s);
    const mimic_harmonic_basis *b = st->basis;
    mimic_synthesis_weights d = mimic_synthesis_default_weights();
    s->w = w ? *w : d;
    if (s->w.smooth == 0.0) s->w.smooth = d.smooth;
    if (s->w.smooth < 0.0) s->w.smooth = 0.0;
    if (s->w.pos <= 0.0) s->w.pos = d.pos;
    if (s->w.bone == 0.0) s->w.bone = d.bone;
    if (s->w.bone < 0.0) s->w.bone = 0.0;
    if (s->w.ridge <= 0.0) s->w.ridge = d.ridge;
    if (s->w.bone_iters <= 0) s->w.bone_iters = d.bone_iters;
    if (!b || b->na < 1 || b->nb != b->na + 4 || st->np < 1 || st->np != an->np ||
        !mimic_all_finite_d(st->points, (size_t)st->np * 3) ||
        st->nbones < 0 || st->nbones > MIMIC_MAX_COUNT || st->nv < 0 || st->root < 0 ||
        st->root >= st->np || st->up < 0 || st->up > 2)
        return mimic_fail(err, MIMIC_ERR_USAGE, "synthesis: inconsistent setup (%d target "
                          "points, %d source points, root %d)", st->np, an->np, st->root);
    for (int i = 0; i < 2 * st->nbones; i++)
        if (st->bones[i] < 0 || st->bones[i] >= st->np)
            return mimic_fail(err, MIMIC_ERR_USAGE, "synthesis: bone %d uses point %d of %d",
                              i / 2, st->bones[i], st->np);
    int nb = b->nb, np = st->np, nbo = st->nbones;
    s->nb = nb;
    s->np = np;
    s->nbones = nbo;
    s->root = st->root;
    size_t nt = (size_t)(nbo > 1 ? nbo : 1);
    s->Dt = mimic_calloc((size_t)3 * np * nb, sizeof *s->Dt);
    s->Kp = mimic_calloc((size_t)np * nb, sizeof *s->Kp);
    s->Bm = mimic_calloc(nt * nb, sizeof *s->Bm);
    s->bones = mimic_calloc(nt * 2, sizeof *s->bones);
    s->len = mimic_calloc(nt, sizeof *s->len);
    s->M = mimic_calloc((size_t)nb * nb, sizeof *s->M);
    s->rhs = mimic_calloc((size_t)nb * 3, sizeof *s->rhs);
    s->rhs0 = mimic_calloc((size_t)nb * 3, sizeof *s->rhs0);
    s->T = mimic_calloc(nt * 3, sizeof *s->T);
    s->dir = mimic_calloc(nt * 3, sizeof *s->dir);
    s->Wt = mimic_calloc((size_t)nb * 3, sizeof *s->Wt);
    enum { CHUNK = 128 };
    double *H = mimic_calloc((size_t)6 * CHUNK * nb, sizeof *H);
    double *tp = mimic_calloc((size_t)np * 3, sizeof *tp);
    mimic_result rc = MIMIC_OK;
    if (!s->Dt || !s->Kp || !s->Bm || !s->bones || !s->len || !s->M || !s->rhs || !s->rhs0 ||
        !s->T || !s->dir || !s->Wt || !H || !tp) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (synthesis, %d unknowns)", nb);
        goto done;
    }
    for (int p = 0; p < np; p++) {
        mimic_harmonic_normalize(b, st->points + 3 * p, tp + 3 * p);
        mimic_mfs_values(b->q, b->na, tp + 3 * p, s->Kp + (size_t)p * nb);
        mimic_mfs_gradients(b->q, b->na, tp + 3 * p, s->Dt + (size_t)3 * p * nb);
    }
    memcpy(s->bones, st->bones, (size_t)nbo * 2 * sizeof *s->bones);
    for (int i = 0; i < nbo; i++) {
        int a = st->bones[2 * i], c = st->bones[2 * i + 1];
        double l2 = 0.0;
        for (int k = 0; k < 3; k++) {
            double e = tp[3 * a + k] - tp[3 * c + k];
            l2 += e * e;
        }
        s->len[i] = sqrt(l2);
        for (int j = 0; j < nb; j++)
            s->Bm[(size_t)i * nb + j] = s->Kp[(size_t)a * nb + j] - s->Kp[(size_t)c * nb + j];
    }
    memcpy(s->root_t, tp + 3 * st->root, sizeof s->root_t);
    memcpy(s->root_s, an->rest_p + 3 * st->root, sizeof s->root_s);
    /* Heights above the feet: from the lowest vertex along the up direction. */
    double hs = s->root_s[st->up] - an->up_min[st->up];
    double ht = s->root_t[st->up] - b->bmin[st->up];
    if (st->up_sign < 0) {
        hs = an->up_max[st->up] - s->root_s[st->up];
        ht = b->bmax[st->up] - s->root_t[st->up];
    }
    s->root_ratio = (hs > 1e-9 && ht > 0.0) ? ht / hs : 1.0;

    /* AᵀA of the constant rows (upper triangle). */
    cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, nb, 3 * np, 1.0, s->Dt, nb, 0.0, s->M,
                nb);
    /* The Jacobian part of Aᵀb is Dtᵀ G = Dtᵀ (D_s W) for the source weights
     * W: P = Dtᵀ D_s once, and a frame costs nb×nb_s×3 instead of reading
     * both 3np×nb gradient matrices (np is thousands with surface points). */
    s->nbs = an->nb;
    s->P = mimic_calloc((size_t)nb * an->nb, sizeof *s->P);
    if (!s->P) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (synthesis)");
        goto done;
    }
    cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, nb, an->nb, 3 * np, 1.0, s->Dt, nb,
                an->D, an->nb, 0.0, s->P, an->nb);
    const double *kr = s->Kp + (size_t)st->root * nb;
    cblas_dsyr(CblasRowMajor, CblasUpper, nb, s->w.pos, kr, 1, s->M, nb);
    if (nbo > 0 && s->w.bone > 0.0)
        cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, nb, nbo, s->w.bone, s->Bm, nb, 1.0,
                    s->M, nb);
    if (s->w.smooth > 0.0)
        for (int c0 = 0; c0 < b->nc; c0 += CHUNK) {
            int n = b->nc - c0 < CHUNK ? b->nc - c0 : CHUNK;
            for (int i = 0; i < n; i++)
                mimic_mfs_hessians(b->q, b->na, b->c + 3 * (c0 + i), H + (size_t)6 * i * nb);
            cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, nb, 6 * n, s->w.smooth, H, nb,
                        1.0, s->M, nb);
        }
    rc = mimic_mfs_eval_prepare(&s->eval, b, st->rest, st->nv, err);
done:
    free(H);
    free(tp);
    if (rc != MIMIC_OK) mimic_synthesis_free(s);
    return rc;
}

mimic_result mimic_synthesis_add_rows(mimic_synthesis *s, const double *R, int nr, double w,
                                      int *id, mimic_error *err)
{
    if (s->factored)
        return mimic_fail(err, MIMIC_ERR_USAGE, "synthesis: rows added after factoring");
    if (nr < 1 || nr > MIMIC_MAX_COUNT || !(w >= 0.0))
        return mimic_fail(err, MIMIC_ERR_USAGE, "synthesis: bad row block (%d rows)", nr);
    mimic_synthesis_block *nbk = mimic_realloc(s->blocks, (size_t)s->nblocks + 1, sizeof *nbk);
    if (!nbk) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (synthesis rows)");
    s->blocks = nbk;
    double *copy = mimic_calloc((size_t)nr * s->nb, sizeof *copy);
    if (!copy) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (synthesis rows)");
    memcpy(copy, R, (size_t)nr * s->nb * sizeof *copy);
    s->blocks[s->nblocks] = (mimic_synthesis_block){nr, w, copy};
    if (id) *id = s->nblocks;
    s->nblocks++;
    cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, s->nb, nr, w, copy, s->nb, 1.0, s->M,
                s->nb);
    return MIMIC_OK;
}

mimic_result mimic_synthesis_factor(mimic_synthesis *s, mimic_error *err)
{
    if (s->factored) return MIMIC_OK;
    double tr = 0.0;
    for (int j = 0; j < s->nb; j++) tr += s->M[(size_t)j * s->nb + j];
    double r = s->w.ridge * tr / s->nb;
    for (int j = 0; j < s->nb; j++) s->M[(size_t)j * s->nb + j] += r;
    size_t n2 = (size_t)s->nb * s->nb;
    if (!s->M0) s->M0 = mimic_calloc(n2, sizeof *s->M0);
    if (!s->M1) s->M1 = mimic_calloc(n2, sizeof *s->M1);
    if (!s->M2) s->M2 = mimic_calloc(n2, sizeof *s->M2);
    if (!s->rhs_last) s->rhs_last = mimic_calloc((size_t)s->nb * 3, sizeof *s->rhs_last);
    if (!s->M0 || !s->M1 || !s->M2 || !s->rhs_last)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (synthesis, %d unknowns)", s->nb);
    memcpy(s->M0, s->M, n2 * sizeof *s->M0);
    int info = mimic_spd_factor(s->nb, s->M);
    if (info != 0)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "synthesis: normal matrix not positive "
                          "definite (pivot %d of %d); raise the ridge weight", info, s->nb);
    s->factored = 1;
    return MIMIC_OK;
}

mimic_result mimic_synthesis_frame(mimic_synthesis *s, const double *W, const double *fp,
                                   const double *const *block_rhs, float *out,
                                   mimic_error *err)
{
    mimic_result rc = mimic_synthesis_factor(s, err);
    if (rc != MIMIC_OK) return rc;
    int nb = s->nb;
    /* Constant part of Aᵀb: Jacobians, root, blocks. */
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, nb, 3, s->nbs, 1.0, s->P, s->nbs, W, 3,
                0.0, s->rhs0, 3);
    double rt[3];
    for (int k = 0; k < 3; k++)
        rt[k] = s->root_t[k] + (fp[3 * s->root + k] - s->root_s[k]) * s->root_ratio;
    cblas_dger(CblasRowMajor, nb, 3, s->w.pos, s->Kp + (size_t)s->root * nb, 1, rt, 1, s->rhs0,
               3);
    for (int i = 0; i < s->nblocks; i++)
        if (block_rhs && block_rhs[i])
            cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, nb, 3, s->blocks[i].nr,
                        s->blocks[i].weight, s->blocks[i].R, nb, block_rhs[i], 3, 1.0, s->rhs0,
                        3);
    /* Bone directions: first the deformed source bones, then the estimate's. */
    for (int i = 0; i < s->nbones; i++)
        for (int k = 0; k < 3; k++)
            s->dir[3 * i + k] = fp[3 * s->bones[2 * i] + k] - fp[3 * s->bones[2 * i + 1] + k];
    int iters = (s->nbones > 0 && s->w.bone > 0.0) ? s->w.bone_iters : 1;
    for (int it = 0; it < iters; it++) {
        memcpy(s->Wt, s->rhs0, (size_t)nb * 3 * sizeof *s->Wt);
        if (s->nbones > 0 && s->w.bone > 0.0) {
            if (it > 0)
                cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, s->nbones, 3, nb, 1.0,
                            s->Bm, nb, s->rhs, 3, 0.0, s->dir, 3);
            for (int i = 0; i < s->nbones; i++) {
                double *d = s->dir + 3 * i;
                double l = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                double f = l > 0.0 ? s->len[i] / l : 0.0;
                for (int k = 0; k < 3; k++) s->T[3 * i + k] = d[k] * f;
            }
            cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, nb, 3, s->nbones, s->w.bone,
                        s->Bm, nb, s->T, 3, 1.0, s->Wt, 3);
        }
        memcpy(s->rhs_last, s->Wt, (size_t)nb * 3 * sizeof *s->rhs_last);
        mimic_spd_solve(nb, s->M, 3, s->Wt);
        memcpy(s->rhs, s->Wt, (size_t)nb * 3 * sizeof *s->rhs);
    }
    if (out) mimic_mfs_eval_apply(&s->eval, s->Wt, out);
    return MIMIC_OK;
}

void mimic_synthesis_rows_reset(mimic_synthesis *s)
{
    if (s->M1 && s->M0) memcpy(s->M1, s->M0, (size_t)s->nb * s->nb * sizeof *s->M1);
    s->rows_in_M1 = 0;
}

mimic_result mimic_synthesis_rows_solve(mimic_synthesis *s, const double *Kx, const double *y,
                                        int nr, mimic_error *err)
{
    return mimic_synthesis_rows_solve_prior(s, Kx, y, nr, NULL, 0, NULL, err);
}

mimic_result mimic_synthesis_rows_solve_prior(mimic_synthesis *s, const double *Kx, const double *y,
                                              int nr, const double *P, double lambda, const double *C,
                                              mimic_error *err)
{
    if (!s->factored || nr < s->rows_in_M1)
        return mimic_fail(err, MIMIC_ERR_USAGE, "synthesis: extra rows before a frame or removed");
    int nb = s->nb, add = nr - s->rows_in_M1;
    if (add > 0)
        cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, nb, add, 1.0,
                    Kx + (size_t)s->rows_in_M1 * nb, nb, 1.0, s->M1, nb);
    s->rows_in_M1 = nr;
    memcpy(s->M2, s->M1, (size_t)nb * nb * sizeof *s->M2);
    memcpy(s->Wt, s->rhs_last, (size_t)nb * 3 * sizeof *s->Wt);
    if (nr > 0)
        cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, nb, 3, nr, 1.0, Kx, nb, y, 3, 1.0,
                    s->Wt, 3);
    if (P && lambda > 0) {
        for (int i = 0; i < nb; i++)
            for (int j = i; j < nb; j++) s->M2[(size_t)i * nb + j] += lambda * P[(size_t)i * nb + j];
        cblas_dsymm(CblasRowMajor, CblasLeft, CblasUpper, nb, 3, lambda, P, nb, C, 3, 1.0, s->Wt, 3);
    }
    int info = mimic_spd_factor(nb, s->M2);
    if (info != 0)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "synthesis: solve with per-frame rows failed (%d)", info);
    mimic_spd_solve(nb, s->M2, 3, s->Wt);
    return MIMIC_OK;
}

mimic_result mimic_bone_points(const double *joints, const int *parent, int m, int per_bone,
                               double **points, int *np, int **bones, int *nbones,
                               mimic_error *err)
{
    *points = NULL;
    *bones = NULL;
    *np = *nbones = 0;
    if (m < 1 || m > MIMIC_MAX_COUNT || per_bone < 0 || per_bone > 64)
        return mimic_fail(err, MIMIC_ERR_USAGE, "bone points: bad counts (%d joints, %d per "
                          "bone)", m, per_bone);
    int nbo = 0;
    for (int j = 0; j < m; j++) {
        if (parent[j] >= m || parent[j] == j)
            return mimic_fail(err, MIMIC_ERR_USAGE, "bone points: joint %d has parent %d", j,
                              parent[j]);
        if (parent[j] >= 0) nbo++;
    }
    int n = m + per_bone * nbo;
    double *p = mimic_calloc((size_t)n * 3, sizeof *p);
    int *bo = mimic_calloc((size_t)(nbo > 0 ? nbo : 1) * 2, sizeof *bo);
    if (!p || !bo) {
        free(p);
        free(bo);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (bone points)");
    }
    memcpy(p, joints, (size_t)m * 3 * sizeof *p);
    int k = m, bi = 0;
    for (int j = 0; j < m; j++) {
        if (parent[j] < 0) continue;
        const double *a = joints + 3 * parent[j], *c = joints + 3 * j;
        for (int i = 1; i <= per_bone; i++, k++) {
            double t = (double)i / (per_bone + 1);
            for (int e = 0; e < 3; e++) p[3 * k + e] = a[e] + t * (c[e] - a[e]);
        }
        bo[2 * bi] = parent[j];
        bo[2 * bi + 1] = j;
        bi++;
    }
    *points = p;
    *np = n;
    *bones = bo;
    *nbones = nbo;
    return MIMIC_OK;
}
