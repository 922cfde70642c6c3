#include "util/smooth_peaks.h"
#include <cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

/* B = T convolved in time with the kernel g (taps -r..r), each frame's
 * weights renormalised over the frames that exist (a constant stays). */
static void convolve(size_t n, size_t d, const double *T, const double *g, int r, double *B)
{
    for (size_t t = 0; t < n; t++) {
        double *b = B + t * d, sum = 0;
        memset(b, 0, d * sizeof(double));
        for (int k = -r; k <= r; k++) {
            long s = (long)t + k;
            if (s < 0 || s >= (long)n) continue;
            cblas_daxpy((int)d, g[k + r], T + (size_t)s * d, 1, b, 1);
            sum += g[k + r];
        }
        cblas_dscal((int)d, 1 / sum, b, 1);
    }
}

/* The most of a frame's own correction added to its target, in what a frame
 * alone needs (the kernel's sum over its centre, sigma·√(2π)): a frame whose
 * correction barely reaches its rows (their push came from its neighbours)
 * would otherwise be raised without end, and its whole correction with it. */
#define RAISE_MOST 2

mimic_result mimic_smooth_keep_peaks(int nf, int dim, double *X, double sigma, double goal,
                                     mimic_frame_metric_fn metric, void *user, int iters,
                                     mimic_error *err)
{
    if (nf < 2 || !(sigma > 0)) return MIMIC_OK;
    size_t d = (size_t)dim, n = (size_t)nf;
    int r = (int)ceil(4 * sigma);
    double *g = mimic_calloc(2 * (size_t)r + 1, sizeof(double));
    double *T = mimic_calloc(n * d, sizeof(double));    /* the target, frame-major */
    double *B = mimic_calloc(n * d, sizeof(double));    /* it smoothed */
    double *MX = mimic_calloc(n * d, sizeof(double));  /* M_t X_t */
    double *own = mimic_calloc(n, sizeof(double));
    double *gain = mimic_calloc(n, sizeof(double));
    double *raised = mimic_calloc(n, sizeof(double));   /* X_t added to T_t so far */
    if (!g || !T || !B || !MX || !own || !gain || !raised) {
        free(raised);
        free(MX);
        free(gain);
        free(g);
        free(T);
        free(B);
        free(own);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (smoothing %d frames)", nf);
    }
    double gsum = 0;
    for (int k = -r; k <= r; k++) gsum += g[k + r] = exp(-0.5 * k * k / (sigma * sigma));
    double most_up = RAISE_MOST * goal * gsum;
    double most = 0;
    for (size_t t = 0; t < n; t++) {
        metric(user, (int)t, X + t * d, MX + t * d);
        own[t] = cblas_ddot(dim, X + t * d, 1, MX + t * d, 1);
        if (own[t] > most) most = own[t];
    }
    for (size_t t = 0; t < n; t++)   /* rounding, not a correction */
        if (!(own[t] > 1e-12 * most)) own[t] = 0;
    /* What raising every frame that needs a correction by one lifts frame t
       by, were their corrections alike: a raise's step divides by it, exact
       for a frame alone and for a run of alike ones, short otherwise. */
    for (size_t t = 0; t < n; t++) {
        double in = 0, all = 0;
        for (int k = -r; k <= r; k++) {
            long s = (long)t + k;
            if (s < 0 || s >= (long)n) continue;
            all += g[k + r];
            if (own[s]) in += g[k + r];
        }
        gain[t] = in / all;
    }
    memcpy(T, X, n * d * sizeof(double));
    for (int it = 0;; it++) {
        convolve(n, d, T, g, r, B);
        int short_of = 0;
        for (size_t t = 0; t < n; t++) {
            if (!own[t]) continue;
            double a = cblas_ddot(dim, B + t * d, 1, MX + t * d, 1) / own[t];
            double up = fmin((goal - a) / gain[t], most_up - raised[t]);
            if (a < goal - 1e-3 && up > 0) {
                short_of = 1;
                raised[t] += up;
                cblas_daxpy((int)d, up, X + t * d, 1, T + t * d, 1);
            }
        }
        if (!short_of || it >= iters) break;
    }
    memcpy(X, B, n * d * sizeof(double));
    free(g);
    free(T);
    free(B);
    free(MX);
    free(own);
    free(gain);
    free(raised);
    return MIMIC_OK;
}
