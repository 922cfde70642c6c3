#include "harmonic/mfs.h"
#include <cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

void mimic_harmonic_basis_free(mimic_harmonic_basis *b)
{
    if (!b) return;
    free(b->q);
    free(b->coll);
    free(b->c);
    memset(b, 0, sizeof *b);
}

void mimic_harmonic_normalize(const mimic_harmonic_basis *b, const double x[3], double out[3])
{
    for (int k = 0; k < 3; k++) out[k] = (x[k] - b->center[k]) * b->scale;
}

void mimic_mfs_values(const double *q, int na, const double x[3], double *row)
{
    const double c = 1.0 / (4.0 * M_PI);
    for (int j = 0; j < na; j++) {
        double rx = x[0] - q[3 * j], ry = x[1] - q[3 * j + 1], rz = x[2] - q[3 * j + 2];
        row[j] = c / sqrt(rx * rx + ry * ry + rz * rz);
    }
    row[na] = 1.0;
    row[na + 1] = x[0];
    row[na + 2] = x[1];
    row[na + 3] = x[2];
}

void mimic_mfs_gradients(const double *q, int na, const double x[3], double *rows)
{
    const double c = 1.0 / (4.0 * M_PI);
    int nb = na + 4;
    for (int j = 0; j < na; j++) {
        double r[3] = {x[0] - q[3 * j], x[1] - q[3 * j + 1], x[2] - q[3 * j + 2]};
        double l = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
        double s = -c / (l * l * l);
        for (int k = 0; k < 3; k++) rows[k * nb + j] = s * r[k];
    }
    for (int k = 0; k < 3; k++)
        for (int j = na; j < nb; j++) rows[k * nb + j] = (j == na + 1 + k) ? 1.0 : 0.0;
}

void mimic_mfs_hessians(const double *q, int na, const double x[3], double *rows)
{
    const double c = 1.0 / (4.0 * M_PI);
    const double s2 = sqrt(2.0);
    static const int ia[6] = {0, 1, 2, 0, 0, 1}, ib[6] = {0, 1, 2, 1, 2, 2};
    int nb = na + 4;
    for (int j = 0; j < na; j++) {
        double r[3] = {x[0] - q[3 * j], x[1] - q[3 * j + 1], x[2] - q[3 * j + 2]};
        double l2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
        double l = sqrt(l2);
        double i3 = 1.0 / (l2 * l), i5 = i3 / l2;
        for (int e = 0; e < 6; e++) {
            double h = 3.0 * r[ia[e]] * r[ib[e]] * i5 - (ia[e] == ib[e] ? i3 : 0.0);
            rows[e * nb + j] = c * h * (e < 3 ? 1.0 : s2);
        }
    }
    for (int e = 0; e < 6; e++)
        for (int j = na; j < nb; j++) rows[e * nb + j] = 0.0;
}

void mimic_harmonic_set_threads(int threads)
{
    if (threads > 0) openblas_set_num_threads(threads);
}

mimic_result mimic_mfs_eval_prepare(mimic_mfs_eval *ev, const mimic_harmonic_basis *b,
                                    const double *pts, int n, mimic_error *err)
{
    memset(ev, 0, sizeof *ev);
    if (n < 0 || n > MIMIC_MAX_COUNT || b->na < 1 || b->nb != b->na + 4)
        return mimic_fail(err, MIMIC_ERR_USAGE, "harmonic evaluation: bad sizes");
    int na = b->na;
    ev->K = mimic_calloc((size_t)n * (size_t)na, sizeof *ev->K);
    ev->x = mimic_calloc((size_t)n * 3, sizeof *ev->x);
    ev->Wk = mimic_calloc((size_t)na * 3, sizeof *ev->Wk);
    ev->tmp = mimic_calloc((size_t)n * 3, sizeof *ev->tmp);
    ev->y = mimic_calloc((size_t)n * 3, sizeof *ev->y);
    double *row = mimic_calloc((size_t)b->nb, sizeof *row);
    if (!ev->K || !ev->x || !ev->Wk || !ev->tmp || !ev->y || !row) {
        free(row);
        mimic_mfs_eval_free(ev);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (%d×%d evaluation matrix)", n,
                          na);
    }
    ev->n = n;
    ev->na = na;
    memcpy(ev->center, b->center, sizeof ev->center);
    ev->scale = b->scale;
    for (int i = 0; i < n; i++) {
        mimic_harmonic_normalize(b, pts + 3 * i, ev->x + 3 * i);
        mimic_mfs_values(b->q, na, ev->x + 3 * i, row);
        for (int j = 0; j < na; j++) ev->K[(size_t)i * na + j] = (float)row[j];
    }
    free(row);
    return MIMIC_OK;
}

void mimic_mfs_eval_apply(mimic_mfs_eval *ev, const double *W, float *out)
{
    if (ev->n == 0) return;
    int na = ev->na;
    for (int i = 0; i < 3 * na; i++) ev->Wk[i] = (float)W[i];
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, ev->n, 3, na, 1.0f, ev->K, na,
                ev->Wk, 3, 0.0f, ev->tmp, 3);
    const double *L = W + 3 * na;   /* rows: 1, x, y, z */
    double inv = 1.0 / ev->scale;
    for (int i = 0; i < ev->n; i++) {
        const double *x = ev->x + 3 * i;
        for (int k = 0; k < 3; k++) {
            double y = L[k] + x[0] * L[3 + k] + x[1] * L[6 + k] + x[2] * L[9 + k] +
                       (double)ev->tmp[3 * i + k];
            ev->y[3 * i + k] = y;
            if (out) out[3 * i + k] = (float)(y * inv + ev->center[k]);
        }
    }
}

mimic_result mimic_mfs_eval_apply_batch(mimic_mfs_eval *ev, int nf, const double *W, float *out,
                                        mimic_error *err)
{
    if (ev->n == 0 || nf <= 0) return MIMIC_OK;
    int na = ev->na, nb = na + 4, c = 3 * nf;
    if (nf > ev->batch_cap) {
        free(ev->Wb);
        free(ev->tb);
        ev->Wb = mimic_calloc((size_t)na * c, sizeof *ev->Wb);
        ev->tb = mimic_calloc((size_t)ev->n * c, sizeof *ev->tb);
        ev->batch_cap = ev->Wb && ev->tb ? nf : 0;
        if (!ev->batch_cap)
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (batch of %d frames)", nf);
    }
    for (int f = 0; f < nf; f++)
        for (int j = 0; j < na; j++)
            for (int k = 0; k < 3; k++)
                ev->Wb[(size_t)j * c + 3 * f + k] = (float)W[(size_t)f * nb * 3 + 3 * j + k];
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, ev->n, c, na, 1.0f, ev->K, na, ev->Wb,
                c, 0.0f, ev->tb, c);
    double inv = 1.0 / ev->scale;
    for (int f = 0; f < nf; f++) {
        const double *L = W + (size_t)f * nb * 3 + 3 * na;   /* rows: 1, x, y, z */
        float *o = out + (size_t)f * ev->n * 3;
        for (int i = 0; i < ev->n; i++) {
            const double *x = ev->x + 3 * i;
            for (int k = 0; k < 3; k++) {
                double y = L[k] + x[0] * L[3 + k] + x[1] * L[6 + k] + x[2] * L[9 + k] +
                           (double)ev->tb[(size_t)i * c + 3 * f + k];
                o[3 * i + k] = (float)(y * inv + ev->center[k]);
            }
        }
    }
    return MIMIC_OK;
}

void mimic_mfs_eval_free(mimic_mfs_eval *ev)
{
    if (!ev) return;
    free(ev->K);
    free(ev->x);
    free(ev->Wk);
    free(ev->tmp);
    free(ev->y);
    free(ev->Wb);
    free(ev->tb);
    memset(ev, 0, sizeof *ev);
}
