/* The skinned method's contact response; see correction.h. */
#include "rig/correction.h"

#include <cblas.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "context/contact_log.h"
#include "context/segment.h"
#include "harmonic/singularities.h"
#include "util/smooth_peaks.h"
#include "util/spd.h"
#include "util/util.h"

/* Weight of a contact row (MIMIC_DEFAULT_W_CONTACT_SKINNED) against the
 * field's mean square (both in the basis's normalized units), the share of the last frame's field kept, the
 * detection passes, and the two output smoothers' share of the last value.
 * Measured on taunt, the clip that brings a fist to the face (penetration
 * beyond the target's rest, points of %, and jerk ratio; s = snoutx10k,
 * m = mrfixit, + inflated 3%; skinning with transferred weights s→m 0.84 /
 * 1.13, m→m+ 3.36 / 1.01; no response 0.83 / 1.13, 2.80 / 1.01):
 *   keep 0.8, no smoothing            s→m 0.09 / 1.26   m→m+ −0.03 / 2.89
 *   + rows ramped in from 0.02 outside      0.08 / 1.32         −0.03 / 2.25
 *   + smoothing 0.3 (chosen)                0.41 / 1.18          0.52 / 1.37
 *   smoothing 0.5                           0.53 / 1.14          1.03 / 1.23
 *   smoothing 0.7                           0.69 / 1.13          1.46 / 1.06
 *   keep 0.5 / 0.9, smoothing 0.3           0.39 / 1.20, 0.37 / 1.18   0.63 / 1.40, 0.52 / 1.28
 * The response keeps the penetration bar (half of skinning's) but a limb
 * stopped at a body still jolts: no setting here keeps both the bar and a
 * jerk ratio of 1.15. Over a whole clip (mimic_correction_clip: each frame
 * on its own, then smoothed in time keeping each frame's push, as the
 * harmonic method's rows, synthesis/retarget.c) it does: s→m 0.03 / 1.14,
 * m→m+ 0.12 / 1.03 (distance to the exact answer on s→m 0.10% of the
 * height, 0.07 frame by frame, 0.00 without the response); with each row's
 * ask held to the search radius (row_ask), s→m 0.01 / 1.14 and m→m+ 0.37 /
 * 1.02, distance 0.09 (docs/evidence.md). The table above predates both. */
#define KEEP 0.8
#define PASSES 4
#define SMOOTH 0.3
/* Frames whose fields a whole clip evaluates in one product (the kernel
 * matrix read once for all of them). */
#define FIELD_BATCH 16

void mimic_correction_free(mimic_correction *c)
{
    mimic_harmonic_basis_free(&c->basis);
    mimic_contact_free(&c->contact);
    mimic_mfs_eval_free(&c->eval);
    free(c->G);
    free(c->U);
    free(c->Gr);
    free(c->V);
    free(c->S);
    free(c->H);
    free(c->rpair);
    free(c->rsw);
    free(c->W);
    free(c->Wprev);
    free(c->KW);
    free(c->KWprev);
    free(c->bp);
    free(c->bn);
    free(c->ring_start);
    free(c->ring);
    free(c->field);
    free(c->Z1);
    free(c->Z2);
    memset(c, 0, sizeof *c);
}

/* c->ring_start, c->ring: for every sample, each corner of a triangle on
 * its welded vertex (a triangle counts once per such corner, as in
 * mimic_normal_sums). Non-zero when out of memory. */
static int sample_rings(mimic_correction *c)
{
    const mimic_mesh *m = c->mesh;
    int nw = m->nwelded > 0 ? m->nwelded : m->nv, ns = c->ns;
#define WELD(v) (m->nwelded > 0 ? m->weld[v] : (v))
    int *start = mimic_calloc((size_t)nw + 1, sizeof(int)), *fill = mimic_calloc((size_t)nw, sizeof(int));
    c->ring_start = mimic_calloc((size_t)ns + 1, sizeof(int));
    if (!start || !fill || !c->ring_start) {
        free(start);
        free(fill);
        return -1;
    }
    for (size_t t = 0; t < 3 * (size_t)m->ntri; t++) start[WELD(m->tri[t]) + 1]++;
    for (int w = 0; w < nw; w++) start[w + 1] += start[w];
    for (int i = 0; i < ns; i++) {
        int w = WELD(c->basis.coll[i]);
        c->ring_start[i + 1] = c->ring_start[i] + start[w + 1] - start[w];
    }
    /* The welded vertices' triangles, then each sample's copy of its own. */
    int *all = mimic_calloc((size_t)start[nw] + 1, sizeof(int));
    c->ring = mimic_calloc((size_t)c->ring_start[ns] + 1, sizeof(int));
    if (all && c->ring) {
        for (size_t t = 0; t < 3 * (size_t)m->ntri; t++) {
            int w = WELD(m->tri[t]);
            all[start[w] + fill[w]++] = (int)(t / 3);
        }
        for (int i = 0; i < ns; i++) {
            int w = WELD(c->basis.coll[i]);
            memcpy(c->ring + c->ring_start[i], all + start[w], (size_t)(start[w + 1] - start[w]) * sizeof(int));
        }
    }
#undef WELD
    int bad = !all || !c->ring;
    free(all);
    free(start);
    free(fill);
    return bad;
}

mimic_result mimic_correction_prepare(mimic_correction *c, const mimic_character *tgt,
                                      double w_contact, double keep, int threads,
                                      mimic_error *err)
{
    memset(c, 0, sizeof *c);
    const mimic_mesh *m = &tgt->mesh;
    c->mesh = m;
    c->keep = keep > 0 && keep < 1 ? keep : KEEP;
    c->passes = PASSES;
    mimic_basis_options bo = {.height = mimic_height(m->v, m->nv, tgt->up), .threads = threads};
    mimic_result r = mimic_harmonic_basis_build(&c->basis, m->v, m->nv, m->tri, m->ntri, &bo, err);
    if (r) return r;
    unsigned char *def = mimic_calloc((size_t)tgt->skel.njoints + 1, 1);
    mimic_parts parts = {0};
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    if (!def) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r) {
        mimic_deforming_joints(tgt, def);
        r = mimic_segment(m, &tgt->skel, def, tgt->up, &parts, err);
    }
    if (!r) r = mimic_parts_adjacency(&parts, m, &tgt->skel, MIMIC_PARTS_TOUCH, adj, err);
    if (!r) r = mimic_contact_build(&c->contact, &c->basis, m, m->v, parts.vertex_part, adj, NULL, err);
    free(def);
    mimic_parts_free(&parts);
    int nw = m->nwelded > 0 ? m->nwelded : m->nv;
    double *at = NULL;
    if (!r && m->nwelded > 0) {
        if (!(at = mimic_calloc(3 * (size_t)nw, sizeof *at))) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        for (int i = 0; !r && i < m->nv; i++) memcpy(at + 3 * (size_t)m->weld[i], m->v + 3 * (size_t)i, 3 * sizeof *at);
    }
    if (!r) r = mimic_mfs_eval_prepare(&c->eval, &c->basis, at ? at : m->v, nw, err);
    free(at);
    if (r) {
        mimic_correction_free(c);
        return r;
    }
    int nb = c->nb = c->basis.nb, ns = c->ns = c->contact.ns;
    c->w_row = (w_contact > 0 ? w_contact : MIMIC_DEFAULT_W_CONTACT_SKINNED) / ns;
    c->W = mimic_calloc((size_t)nb * 3, sizeof(double));
    c->Wprev = mimic_calloc((size_t)nb * 3, sizeof(double));
    c->KW = mimic_calloc((size_t)ns * 3, sizeof(double));
    c->KWprev = mimic_calloc((size_t)ns * 3, sizeof(double));
    c->rpair = mimic_calloc(2 * (size_t)ns, sizeof(int));
    c->rsw = mimic_calloc((size_t)ns, sizeof(double));
    c->bp = mimic_calloc(3 * (size_t)ns, sizeof(double));
    c->bn = mimic_calloc(3 * (size_t)ns, sizeof(double));
    c->field = mimic_calloc(FIELD_BATCH * 3 * (size_t)nw, sizeof(float));
    c->Z1 = mimic_calloc((size_t)nb * 3, sizeof(double));
    c->Z2 = mimic_calloc((size_t)nb * 3, sizeof(double));
    c->smooth = SMOOTH;
    if (!c->Z1 || !c->Z2 || !c->W || !c->Wprev || !c->KW || !c->KWprev || !c->rpair || !c->rsw || !c->bp || !c->bn || !c->field ||
        sample_rings(c)) {
        mimic_correction_free(c);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    /* NK = KᵀK/ns over the samples (the field's mean square), with a ridge
       relative to its mean diagonal (K is ill-conditioned: MFS), factored;
       then G = K NK⁻¹ (row i: NK⁻¹ k_iᵀ for sample i), through which each
       pass's rows are solved (solve). */
    double *F = mimic_calloc((size_t)nb * nb, sizeof(double));
    c->G = mimic_calloc((size_t)ns * nb, sizeof(double));
    c->U = mimic_calloc((size_t)ns * nb, sizeof(double));
    c->Gr = mimic_calloc((size_t)ns * nb, sizeof(double));
    c->V = mimic_calloc((size_t)ns * 3, sizeof(double));
    int info = F && c->G && c->U && c->Gr && c->V ? 0 : -1;
    if (!info) {
        cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, nb, ns, 1.0 / ns, c->contact.K, nb, 0.0, F, nb);
        double tr = 0;
        for (int i = 0; i < nb; i++) tr += F[(size_t)i * nb + i];
        for (int i = 0; i < nb; i++) F[(size_t)i * nb + i] += 1e-8 * tr / nb;
        info = mimic_spd_factor(nb, F);
    }
    if (!info) {
        memcpy(c->G, c->contact.K, (size_t)ns * nb * sizeof(double));
        mimic_spd_solve_right(nb, F, ns, c->G);
        if (!(c->H = mimic_calloc((size_t)ns * ns, sizeof(double)))) info = -1;
    }
    if (!info)
        cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, ns, ns, nb, 1.0, c->contact.K, nb, c->G, nb, 0.0,
                    c->H, ns);
    free(F);
    if (info) {
        mimic_correction_free(c);
        return info < 0 ? mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory")
                        : mimic_fail(err, MIMIC_ERR_INTERNAL, "contact response: factorisation failed (%d)", info);
    }
    return MIMIC_OK;
}

/* The frame's sample positions (normalized) and outward unit normals
 * (area-weighted over the welded vertex: the sum mimic_normal_sums makes,
 * from the sample's own triangles, not the whole mesh's). */
static void frame_samples(mimic_correction *c, const float *frame)
{
    const mimic_mesh *m = c->mesh;
    const mimic_harmonic_basis *b = &c->basis;
    for (int i = 0; i < c->ns; i++) {
        int v = b->coll[i];
        double x[3] = {frame[3 * (size_t)v], frame[3 * (size_t)v + 1], frame[3 * (size_t)v + 2]};
        mimic_harmonic_normalize(b, x, c->bp + 3 * i);
        double n[3] = {0, 0, 0};
        for (int k = c->ring_start[i]; k < c->ring_start[i + 1]; k++) {
            const int *f = m->tri + 3 * (size_t)c->ring[k];
            double e1[3], e2[3];
            for (int d = 0; d < 3; d++) {
                double a = frame[3 * (size_t)f[0] + d];
                e1[d] = frame[3 * (size_t)f[1] + d] - a;
                e2[d] = frame[3 * (size_t)f[2] + d] - a;
            }
            n[0] += e1[1] * e2[2] - e1[2] * e2[1];
            n[1] += e1[2] * e2[0] - e1[0] * e2[2];
            n[2] += e1[0] * e2[1] - e1[1] * e2[0];
        }
        double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int e = 0; e < 3; e++) c->bn[3 * i + e] = l > 0 ? n[e] / l : 0;
    }
}

/* Row r's weight (0: inactive) and what it asks of the field, its target
 * less the pair's skinned offset, held to the contact search radius: a row
 * the field keeps falling short of (a shin through the torso's armour in
 * snoutx10k's own walk) grew its ask pass after pass, and the field threw a
 * knee 16% of the height (mrfixit → snoutx10k, forward, rigged: max 16.0% →
 * 9.2% from the exact answer). Evidence rows: inflated snoutx10k taunt 1.19
 * → 1.53 points of penetration, still under half of skinning's 3.85. */
static double row_ask(mimic_correction *c, int r, double ask[3])
{
    mimic_contact *ct = &c->contact;
    int i = ct->row_pair[2 * r], j = ct->row_pair[2 * r + 1];
    double w = c->w_row * ct->row_w[r], *y = ct->y + 3 * r, len = 0;
    if (!(w > 0)) return 0;
    for (int k = 0; k < 3; k++) ask[k] = y[k] - (c->bp[3 * i + k] - c->bp[3 * j + k]), len += ask[k] * ask[k];
    len = sqrt(len);
    if (len > ct->radius)
        for (int k = 0; k < 3; k++) ask[k] *= ct->radius / len, y[k] = c->bp[3 * i + k] - c->bp[3 * j + k] + ask[k];
    return w;
}

/* This pass's field: the least-squares W of
 *     ‖W − keep·W_prev‖²_NK + Σ_r w_r ‖k_r W − ask_r‖²
 * (k_r: row r of Kx, the pair's basis difference; ‖·‖_NK the field's mean
 * square over the samples), i.e. N W = keep·NK·W_prev + Σ_r w_r k_rᵀ ask_r
 * with N = NK + Σ_r w_r k_rᵀ k_r. Through NK⁻¹ (c->G), with u_r = √w_r k_r,
 * g_r = NK⁻¹ u_r = √w_r (G_i − G_j) for the row's pair (i, j) and
 * S = I + [u_r · g_q] (rows × rows),
 *     W = keep·W_prev + Σ_r g_r z_r,   S z = [√w_r ask_r − keep·u_r W_prev]
 * (N⁻¹ Uᵀ = NK⁻¹ Uᵀ S⁻¹): a rows×rows factorisation a pass instead of an
 * nb×nb one (a frame's rows are tens, nb hundreds: BCN_Epileptic's clip onto
 * the MakeHuman body, 321 passes of 30 rows on average, solves 0.5 s →
 * 0.03 s, the whole clip 9.9 → 6.7 ms a frame). */
static mimic_result solve(mimic_correction *c, mimic_error *err)
{
    int nb = c->nb, n = 0;
    const mimic_contact *ct = &c->contact;
    for (int r = 0; r < ct->nrows; r++) {
        double ask[3], w = row_ask(c, r, ask), sw = sqrt(w), pw[3];
        if (!(w > 0)) continue;
        const double *row = ct->Kx + (size_t)r * nb;
        const double *gi = c->G + (size_t)ct->row_pair[2 * r] * nb, *gj = c->G + (size_t)ct->row_pair[2 * r + 1] * nb;
        double *u = c->U + (size_t)n * nb, *g = c->Gr + (size_t)n * nb;
        for (int a = 0; a < nb; a++) u[a] = sw * row[a], g[a] = sw * (gi[a] - gj[a]);
        cblas_dgemv(CblasRowMajor, CblasTrans, nb, 3, 1.0, c->Wprev, 3, u, 1, 0.0, pw, 1);
        for (int k = 0; k < 3; k++) c->V[3 * n + k] = sw * ask[k] - c->keep * pw[k];
        c->rpair[2 * n] = ct->row_pair[2 * r];
        c->rpair[2 * n + 1] = ct->row_pair[2 * r + 1];
        c->rsw[n] = sw;
        n++;
    }
    for (int i = 0; i < 3 * nb; i++) c->W[i] = c->keep * c->Wprev[i];
    for (int i = 0; i < 3 * c->ns; i++) c->KW[i] = c->keep * c->KWprev[i];
    if (!n) return MIMIC_OK;
    if ((size_t)n * n > c->S_cap) {
        free(c->S);
        if (!(c->S = mimic_calloc((size_t)n * n, sizeof(double)))) {
            c->S_cap = 0;
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (contact response, %d rows)", n);
        }
        c->S_cap = (size_t)n * n;
    }
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasTrans, n, n, nb, 1.0, c->U, nb, c->Gr, nb, 0.0, c->S, n);
    for (int r = 0; r < n; r++) c->S[(size_t)r * n + r] += 1;
    int info = mimic_spd_factor(n, c->S);
    if (info != 0) return mimic_fail(err, MIMIC_ERR_INTERNAL, "contact response: factorisation failed (%d)", info);
    mimic_spd_solve(n, c->S, 3, c->V);
    cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, nb, 3, n, 1.0, c->Gr, nb, c->V, 3, 1.0, c->W, 3);
    /* The field at the samples, K W, through H = K Gᵀ: K g_r = √w_r (H_i − H_j)
       (H symmetric, so rows), 2·rows rows of H read instead of all of K. */
    for (int q = 0; q < n; q++) {
        const double *hi = c->H + (size_t)c->rpair[2 * q] * c->ns, *hj = c->H + (size_t)c->rpair[2 * q + 1] * c->ns;
        double z[3] = {c->rsw[q] * c->V[3 * q], c->rsw[q] * c->V[3 * q + 1], c->rsw[q] * c->V[3 * q + 2]};
        for (int a = 0; a < c->ns; a++) {
            double h = hi[a] - hj[a];
            c->KW[3 * a] += h * z[0];
            c->KW[3 * a + 1] += h * z[1];
            c->KW[3 * a + 2] += h * z[2];
        }
    }
    return MIMIC_OK;
}

void mimic_correction_reset(mimic_correction *c)
{
    size_t n = 3 * (size_t)c->nb * sizeof(double);
    memset(c->W, 0, n);
    memset(c->Wprev, 0, n);
    memset(c->KW, 0, 3 * (size_t)c->ns * sizeof(double));
    memset(c->KWprev, 0, 3 * (size_t)c->ns * sizeof(double));
    memset(c->Z1, 0, n);
    memset(c->Z2, 0, n);
}

/* This frame's field W from its skinned positions, on its own: detection
 * passes from W_prev·keep (W_prev zeroed beforehand: none carried). */
static mimic_result frame_field(mimic_correction *c, const float *frame, mimic_error *err)
{
    int nb = c->nb;
    frame_samples(c, frame);
    mimic_contact_set_base(&c->contact, c->bp, c->bn);
    mimic_contact_reset(&c->contact);
    for (int i = 0; i < 3 * nb; i++) c->W[i] = c->keep * c->Wprev[i];
    for (int i = 0; i < 3 * c->ns; i++) c->KW[i] = c->keep * c->KWprev[i];
    mimic_result r = MIMIC_OK;
    for (int pass = 0; pass < c->passes && !r; pass++) {
        double *P = c->contact.P;
        for (int i = 0; i < 3 * c->ns; i++) P[i] = c->bp[i] + c->KW[i];
        int found = mimic_contact_detect_at(&c->contact, P);
        if (!c->contact.nrows || (pass > 0 && !found)) break;
        r = solve(c, err);
    }
    c->rows += c->contact.nrows;
    mimic_contact_set_base(&c->contact, NULL, NULL);
    return r;
}

/* Adds a field evaluated at the welded vertices (f, nwelded×3, model
 * units) to frame: the evaluator denormalizes a map, so its centre comes
 * off a displacement. */
static void scatter_field(const mimic_correction *c, const float *f, float *frame)
{
    const mimic_mesh *m = c->mesh;
    for (int i = 0; i < m->nv; i++) {
        size_t w = 3 * (size_t)(m->nwelded > 0 ? m->weld[i] : i);
        for (int k = 0; k < 3; k++) frame[3 * (size_t)i + k] += (float)(f[w + k] - c->eval.center[k]);
    }
}

/* Whether the weights Z (nb×3) move anything: a frame without is left
 * exactly as it was, not shifted by the float rounding of the centre. */
static int has_field(const mimic_correction *c, const double *Z)
{
    double mag = 0;
    for (int i = 0; i < 3 * c->nb; i++) mag = fmax(mag, fabs(Z[i]));
    return mag > 1e-12;
}

/* Adds the field of weights Z (nb×3) to frame. */
static void add_field(mimic_correction *c, const double *Z, float *frame)
{
    if (!has_field(c, Z)) return;
    mimic_mfs_eval_apply(&c->eval, Z, c->field);
    scatter_field(c, c->field, frame);
}

mimic_result mimic_correction_frame(mimic_correction *c, float *frame, mimic_error *err)
{
    int nb = c->nb;
    mimic_result r = frame_field(c, frame, err);
    if (r) return r;
    memcpy(c->Wprev, c->W, (size_t)nb * 3 * sizeof(double));
    memcpy(c->KWprev, c->KW, 3 * (size_t)c->ns * sizeof(double));
    /* What is applied: the solutions through two first-order smoothers, so
     * that a contact that starts or ends bends the motion without a jolt. */
    for (int i = 0; i < 3 * nb; i++) {
        c->Z1[i] = c->smooth * c->Z1[i] + (1 - c->smooth) * c->W[i];
        c->Z2[i] = c->smooth * c->Z2[i] + (1 - c->smooth) * c->Z1[i];
    }
    add_field(c, c->Z2, frame);
    return MIMIC_OK;
}

mimic_result mimic_correction_clip(mimic_correction *c, int nf, float *frames, double sigma,
                                   double goal, int iters, mimic_error *err)
{
    size_t d = 3 * (size_t)c->nb, nt = 3 * (size_t)c->mesh->nv;
    double *Ws = mimic_calloc((size_t)nf * d, sizeof(double));
    mimic_contact_log log = {0};
    mimic_result r = mimic_contact_log_init(&log, &c->contact, nf, err);
    if (!r && !Ws) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (contact response, %d frames)", nf);
    for (int k = 0; k < nf && !r; k++) {
        memset(c->Wprev, 0, d * sizeof(double));
        memset(c->KWprev, 0, 3 * (size_t)c->ns * sizeof(double));
        r = frame_field(c, frames + k * nt, err);
        if (!r) r = mimic_contact_log_add(&log, 0, err);
        memcpy(Ws + k * d, c->W, d * sizeof(double));
    }
    if (!r) r = mimic_smooth_keep_peaks(nf, (int)d, Ws, sigma, goal, mimic_contact_log_metric, &log, iters, err);
    /* The frames with a field, FIELD_BATCH at a time (the others are left
       exactly as skinned). */
    size_t nw3 = 3 * (size_t)c->eval.n;
    double *Wg = r ? NULL : mimic_calloc(FIELD_BATCH * d, sizeof(double));
    int at[FIELD_BATCH], n = 0;
    if (!r && !Wg) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (contact response)");
    for (int k = 0; k <= nf && !r; k++) {
        if (k < nf && has_field(c, Ws + k * d)) {
            memcpy(Wg + n * d, Ws + k * d, d * sizeof(double));
            at[n++] = k;
        }
        if (n == FIELD_BATCH || (k == nf && n > 0)) {
            r = mimic_mfs_eval_apply_batch(&c->eval, n, Wg, c->field, err);
            for (int q = 0; q < n && !r; q++) scatter_field(c, c->field + q * nw3, frames + at[q] * nt);
            n = 0;
        }
    }
    free(Wg);
    mimic_correction_reset(c);
    free(Ws);
    mimic_contact_log_free(&log);
    return r;
}
