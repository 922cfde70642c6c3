#include "geometry/winding_number.h"
#include <math.h>
#include <pthread.h>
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

typedef struct wn_job {
    const double *v, *q;
    const int *tri;
    int ntri, first, last;
    double *out;
} wn_job;

static void *wn_run(void *arg)
{
    wn_job *j = arg;
    for (int i = j->first; i < j->last; i++)
        j->out[i] = mimic_winding_number(j->v, j->tri, j->ntri, j->q + 3 * i);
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
    wn_job jobs[64];
    pthread_t tid[64];
    int started[64] = {0};
    for (int t = 0; t < threads; t++)
        jobs[t] = (wn_job){v, q, tri, ntri, (int)((long long)nq * t / threads),
                           (int)((long long)nq * (t + 1) / threads), out};
    /* A thread that fails to start has its share run here instead. */
    for (int t = 1; t < threads; t++) {
        started[t] = pthread_create(&tid[t], NULL, wn_run, &jobs[t]) == 0;
        if (!started[t]) wn_run(&jobs[t]);
    }
    wn_run(&jobs[0]);
    for (int t = 1; t < threads; t++)
        if (started[t]) pthread_join(tid[t], NULL);
    return MIMIC_OK;
}
