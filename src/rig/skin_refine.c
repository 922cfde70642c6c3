/* Skin weights refitted to a mesh sequence; see skin_refine.h. */
#include "rig/skin_refine.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rig/skin_fit.h"
#include "rig/skin_trust.h"
#include "util/util.h"

#define MAX_FRAMES 64
#define MAX_CAND 8
#define KEEP 4
/* Pull towards the previous weights, relative to the mean diagonal of the
 * vertex's normal matrix: lets a joint that the clip hardly moves keep the
 * weight the rest shape gave it. */
#define PULL 1e-3
/* Weight of the sum-to-one row, relative to the same. */
#define SUM_ONE 1e2

static void apply34(const double *M, const double p[3], double o[3])
{
    for (int r = 0; r < 3; r++) o[r] = M[4 * r] * p[0] + M[4 * r + 1] * p[1] + M[4 * r + 2] * p[2] + M[4 * r + 3];
}

mimic_result mimic_skin_refine(mimic_skin *skin, const mimic_mesh *m, const mimic_skeleton *s,
                               const float *frames, int nframes, int iterations,
                               mimic_error *err)
{
    int nv = m->nv, nj = s->njoints;
    if (nframes < 2 || iterations < 1) return MIMIC_OK;
    int nf = nframes < MAX_FRAMES ? nframes : MAX_FRAMES;
    size_t fs = 3 * (size_t)nv;
    double *M = mimic_calloc((size_t)nf * 16 * nj, sizeof(double));
    int *start = mimic_calloc((size_t)nv + 1, sizeof(int)), *joint = mimic_calloc((size_t)nv * KEEP + 1, sizeof(int));
    float *weight = mimic_calloc((size_t)nv * KEEP + 1, sizeof(float));
    int *rep = mimic_calloc((size_t)m->nwelded + 1, sizeof(int));
    double *P = mimic_calloc((size_t)nf * 3 * MAX_CAND, sizeof(double));
    double *trust = mimic_calloc((size_t)nv + 1, sizeof(double));
    if (!M || !start || !joint || !weight || !rep || !P || !trust) {
        free(M), free(start), free(joint), free(weight), free(rep), free(P), free(trust);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int w = 0; w < m->nwelded; w++) rep[w] = -1;
    for (int i = 0; i < nv; i++)
        if (rep[m->weld[i]] < 0) rep[m->weld[i]] = i;
    mimic_result r = MIMIC_OK;
    for (int it = 0; it < iterations && !r; it++) {
        /* The transforms through the vertices the current weights explain
         * (skin_trust.h): snoutx10k → mrfixit, a sequence onto the rig, 22
         * clips, 0.179% → 0.159% (mrfixit → snoutx10k 0.288% → 0.290%);
         * the bone rigidity here as well changed neither. */
        mimic_skin_fit fit;
        if ((r = mimic_skin_trust(m, skin, s, frames, nframes, trust, err))) break;
        if ((r = mimic_skin_fit_prepare_trusted(&fit, m, NULL, skin, s, trust, err))) break;
        fit.steady = MIMIC_SKIN_FIT_STEADY;   /* the weights are estimates */
        for (int k = 0; k < nf; k++) {
            int f = (int)((long)k * (nframes - 1) / (nf > 1 ? nf - 1 : 1));
            mimic_skin_fit_frame(&fit, frames + (size_t)f * fs, M + (size_t)k * 16 * nj);
        }
        mimic_skin_fit_free(&fit);
        /* New weights per welded vertex, copied to its raw vertices. */
        int e = 0;
        for (int i = 0; i < nv; i++) {
            int ri = rep[m->weld[i]];
            start[i] = e;
            if (ri != i) {   /* a duplicate: the representative came first */
                for (int q = start[ri]; q < start[ri + 1]; q++, e++) joint[e] = joint[q], weight[e] = weight[q];
                continue;
            }
            int cand[MAX_CAND], nc = 0;
            double w0[MAX_CAND];
            for (int q = skin->start[i]; q < skin->start[i + 1] && nc < MAX_CAND; q++)
                if (skin->joint[q] >= 0 && skin->joint[q] < nj) cand[nc] = skin->joint[q], w0[nc++] = skin->weight[q];
            for (int c = 0, n0 = nc; c < n0 && nc < MAX_CAND; c++) {
                int p = s->joints[cand[c]].parent, dup = p < 0;
                for (int d = 0; d < nc && !dup; d++) dup = cand[d] == p;
                if (!dup) cand[nc] = p, w0[nc++] = 0;
            }
            if (nc <= 1) {
                for (int c = 0; c < nc; c++, e++) joint[e] = cand[c], weight[e] = 1;
                continue;
            }
            const double *v = m->v + 3 * (size_t)i;
            for (int k = 0; k < nf; k++)
                for (int c = 0; c < nc; c++) apply34(M + ((size_t)k * nj + cand[c]) * 16, v, P + ((size_t)k * MAX_CAND + c) * 3);
            double G[MAX_CAND * MAX_CAND] = {0}, h[MAX_CAND] = {0};
            for (int k = 0; k < nf; k++) {
                int f = (int)((long)k * (nframes - 1) / (nf > 1 ? nf - 1 : 1));
                const float *y = frames + (size_t)f * fs + 3 * (size_t)i;
                for (int a = 0; a < nc; a++) {
                    const double *pa = P + ((size_t)k * MAX_CAND + a) * 3;
                    h[a] += pa[0] * y[0] + pa[1] * y[1] + pa[2] * y[2];
                    for (int b = 0; b < nc; b++) {
                        const double *pb = P + ((size_t)k * MAX_CAND + b) * 3;
                        G[a * MAX_CAND + b] += pa[0] * pb[0] + pa[1] * pb[1] + pa[2] * pb[2];
                    }
                }
            }
            double diag = 0;
            for (int a = 0; a < nc; a++) diag += G[a * MAX_CAND + a] / nc;
            for (int a = 0; a < nc; a++) {
                G[a * MAX_CAND + a] += PULL * diag;
                h[a] += PULL * diag * w0[a] + SUM_ONE * diag;
                for (int b = 0; b < nc; b++) G[a * MAX_CAND + b] += SUM_ONE * diag;
            }
            /* Non-negative least squares by projected coordinate descent
             * (at most 8 unknowns). */
            double w[MAX_CAND];
            memcpy(w, w0, sizeof w);
            for (int sweep = 0; sweep < 200; sweep++) {
                double change = 0;
                for (int a = 0; a < nc; a++) {
                    double g = -h[a];
                    for (int b = 0; b < nc; b++) g += G[a * MAX_CAND + b] * w[b];
                    double nw = fmax(0, w[a] - g / G[a * MAX_CAND + a]);
                    change = fmax(change, fabs(nw - w[a]));
                    w[a] = nw;
                }
                if (change < 1e-9) break;
            }
            /* keep the largest KEEP, renormalised */
            int order[MAX_CAND];
            for (int a = 0; a < nc; a++) order[a] = a;
            for (int a = 0; a < nc; a++)
                for (int b = a + 1; b < nc; b++)
                    if (w[order[b]] > w[order[a]]) {
                        int t = order[a];
                        order[a] = order[b];
                        order[b] = t;
                    }
            double sum = 0;
            int kept = 0;
            for (int a = 0; a < nc && kept < KEEP; a++)
                if (w[order[a]] > 1e-4) sum += w[order[a]], kept++;
            if (!(sum > 0)) {   /* keep what it had */
                for (int q = skin->start[i]; q < skin->start[i + 1]; q++, e++)
                    joint[e] = skin->joint[q], weight[e] = skin->weight[q];
                continue;
            }
            for (int a = 0; a < kept; a++, e++) joint[e] = cand[order[a]], weight[e] = (float)(w[order[a]] / sum);
        }
        start[nv] = e;
        /* swap in the new weights */
        int *oj = skin->joint, *os = skin->start;
        float *ow = skin->weight;
        skin->start = start, skin->joint = joint, skin->weight = weight;
        start = os, joint = oj, weight = ow;
        if (it + 1 < iterations) {
            int *ns = mimic_realloc(start, (size_t)nv + 1, sizeof(int));
            int *nj2 = mimic_realloc(joint, (size_t)nv * KEEP + 1, sizeof(int));
            float *nw = mimic_realloc(weight, (size_t)nv * KEEP + 1, sizeof(float));
            if (ns) start = ns;
            if (nj2) joint = nj2;
            if (nw) weight = nw;
            if (!ns || !nj2 || !nw) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        }
    }
    free(M), free(start), free(joint), free(weight), free(rep), free(P), free(trust);
    return r;
}
