/* Vertices to trust in a mesh sequence's transform fit; see skin_trust.h. */
#include "rig/skin_trust.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "rig/skin_fit.h"
#include "util/util.h"

#define MAX_FRAMES 64
/* How much worse than its best single influence a vertex's dominant joint
 * may follow it and still count. snoutx10k → mrfixit, a sequence onto the
 * rig, 22 clips, the trust in the final fit alone, the automatic weights
 * before their helper pivots kept a link: none 0.322% of the height from
 * the exact answer, 1 (strict) 0.275%, 1.2: 0.238%, 1.5: 0.228%, 2: 0.236%
 * (thighs 8° → 1.6°); strict leaves the Hips, whose few vertices the
 * thighs and spine also follow, too few (16° off). With today's weights,
 * the refit too and MIMIC_SKIN_FIT_BONE, before roots were left out of
 * the comparison: 1.3: 0.154% / 0.291% (mrfixit → snoutx10k), 1.5: 0.159%
 * / 0.290%, 2: 0.165% / 0.286%; without it 0.243% / 0.280%. A
 * floor on the error, partial trust for the rest, or keeping a joint's
 * vertices when it would lose 20–50% of them did no better on both. With
 * blends left out (MIMIC_SKIN_TRUST_RIGID), one refit: 1.3: 0.274% / 0.135%
 * (snoutx10k → mrfixit), 1.5: 0.272 / 0.133, 2: 0.266 / 0.133, 3: 0.262 /
 * 0.137, no path test: 0.270 / 0.176. */
#define MIMIC_SKIN_TRUST_RATIO 2.0
/* The least weight of its dominant joint for a vertex to count: a blend
 * moves with a mix of transforms, which a rigid fit of one reads as its own.
 * A sequence onto the rig, 22 clips, mrfixit → snoutx10k /
 * snoutx10k → mrfixit: none 0.284% / 0.155%, 0.8: 0.275 / 0.140, 0.9:
 * 0.273 / 0.137, 0.95: 0.298 / 0.138 (two refits each); snoutx10k's taunt,
 * automatic weights, its limbs 0.10° → 0.07° from the rig's. */
#define MIMIC_SKIN_TRUST_RIGID 0.9
/* as skin_fit.c's MIN_SUPPORT */
#define KEEP_SUPPORT 3.0

static double path_error(const double *M, int nj, int nf, int j, const double p[3], const float *frames,
                         const int *pick, size_t fs, int i)
{
    double sum = 0;
    for (int k = 0; k < nf; k++) {
        const double *T = M + ((size_t)k * nj + j) * 16;
        const float *y = frames + (size_t)pick[k] * fs + 3 * (size_t)i;
        double d2 = 0;
        for (int r = 0; r < 3; r++) {
            double o = T[4 * r] * p[0] + T[4 * r + 1] * p[1] + T[4 * r + 2] * p[2] + T[4 * r + 3] - y[r];
            d2 += o * o;
        }
        sum += sqrt(d2);
    }
    return sum;
}

mimic_result mimic_skin_trust(const mimic_mesh *m, const mimic_skin *skin, const mimic_skeleton *s,
                              const float *frames, int nframes, double *trust, mimic_error *err)
{
    int nv = m->nv, nj = s->njoints;
    for (int i = 0; i < nv; i++) trust[i] = 1;
    if (nframes < 2) return MIMIC_OK;
    int nf = nframes < MAX_FRAMES ? nframes : MAX_FRAMES;
    size_t fs = 3 * (size_t)nv;
    double *M = mimic_calloc((size_t)nf * 16 * nj, sizeof(double));
    double *kept = mimic_calloc((size_t)nj, sizeof(double)), *mass = mimic_calloc((size_t)nj, sizeof(double));
    int *pick = mimic_calloc((size_t)nf, sizeof(int)), *dom = mimic_calloc((size_t)nv + 1, sizeof(int));
    int *rep = mimic_calloc((size_t)m->nwelded + 1, sizeof(int));
    unsigned char *sup = mimic_calloc((size_t)nj, 1);   /* the fit's supported joints */
    if (!M || !kept || !mass || !pick || !dom || !rep || !sup) {
        free(M), free(kept), free(mass), free(pick), free(dom), free(rep), free(sup);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    mimic_skin_fit fit;
    mimic_result r = mimic_skin_fit_prepare(&fit, m, NULL, skin, s, err);
    if (!r) {
        fit.steady = MIMIC_SKIN_FIT_STEADY;
        for (int k = 0; k < nf; k++) {
            pick[k] = (int)((long)k * (nframes - 1) / (nf > 1 ? nf - 1 : 1));
            mimic_skin_fit_frame(&fit, frames + (size_t)pick[k] * fs, M + (size_t)k * 16 * nj);
        }
        memcpy(sup, fit.supported, (size_t)nj);
        mimic_skin_fit_free(&fit);
        for (int w = 0; w < m->nwelded; w++) rep[w] = -1;
        for (int i = 0; i < nv; i++)
            if (rep[m->weld[i]] < 0) rep[m->weld[i]] = i;
        for (int i = 0; i < nv; i++) {
            dom[i] = -1;
            if (rep[m->weld[i]] != i) continue;
            float best_w = 0;
            for (int q = skin->start[i]; q < skin->start[i + 1]; q++)
                if (skin->joint[q] >= 0 && skin->joint[q] < nj && skin->weight[q] > best_w)
                    best_w = skin->weight[q], dom[i] = skin->joint[q];
            if (dom[i] < 0) continue;
            const double *p = m->v + 3 * (size_t)i;
            double own = path_error(M, nj, nf, dom[i], p, frames, pick, fs, i), best = own;
            for (int q = skin->start[i]; q <= skin->start[i + 1]; q++) {
                int j = q < skin->start[i + 1] ? skin->joint[q] : s->joints[dom[i]].parent;
                if (j < 0 || j >= nj || j == dom[i]) continue;
                /* A joint that moves no vertex is placed by its parent and
                 * turned towards its children (skin_fit.c); one with no
                 * fitted parent (a rig's root) is a guess, no evidence:
                 * mrfixit's Root "followed" a third of its Hips' vertices
                 * better, and the Hips read from the rest came out 5.2° →
                 * 6.9° off (mrfixit → snoutx10k, a sequence onto the rig, 22
                 * clips: 0.290% → 0.284%, left and right 0.55 → 0.50). The
                 * Neck, empty in snoutx10k's weights, still competes: it
                 * takes the neck from the Head (1.2° → 0.3°). */
                if (!sup[j] && (s->joints[j].parent < 0 || !sup[s->joints[j].parent])) continue;
                best = fmin(best, path_error(M, nj, nf, j, p, frames, pick, fs, i));
            }
            trust[i] = own <= MIMIC_SKIN_TRUST_RATIO * best && best_w >= MIMIC_SKIN_TRUST_RIGID;
            mass[dom[i]] += best_w;
            if (trust[i] > 0) kept[dom[i]] += best_w;
        }
        /* A joint left with too little weight keeps all its vertices. */
        for (int i = 0; i < nv; i++)
            if (dom[i] >= 0 && kept[dom[i]] < KEEP_SUPPORT && mass[dom[i]] >= KEEP_SUPPORT) trust[i] = 1;
        for (int i = 0; i < nv; i++) trust[i] = trust[rep[m->weld[i]]];
    }
    free(M), free(kept), free(mass), free(pick), free(dom), free(rep), free(sup);
    return r;
}
