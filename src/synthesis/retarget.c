/* The whole per-pair pipeline: calibration poses, joint matching, source
 * analysis and target synthesis (METHOD.md §1–4), one frame at a time. */
#include <cblas.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "geometry/winding_number.h"
#include "harmonic/analysis.h"
#include "harmonic/singularities.h"
#include "synthesis/correspondence.h"
#include "context/contact.h"
#include "context/contact_log.h"
#include "context/graph.h"
#include "context/segment.h"
#include "rig/skinned.h"
#include "util/smooth_peaks.h"
#include "synthesis/synthesis.h"
#include "util/util.h"

struct mimic_retarget {
    const mimic_character *src, *tgt;
    double *calib[2];           /* nv×3 calibration meshes */
    mimic_harmonic_basis basis[2];
    mimic_analysis an;
    mimic_synthesis syn;
    mimic_mfs_eval fit;         /* source map at the source calibration vertices */
    int fit_ready;
    double *W, *G, *fp;
    mimic_context_graph cg;     /* Context Graph rows (METHOD.md §5) */
    int blk[2];                 /* their synthesis blocks: spatial, volume (-1: none) */
    double *crhs[2];            /* their per-frame right-hand sides */
    mimic_contact contact;      /* penetration response (context/contact.h) */
    double w_contact;           /* its weight, 0: off */
    double w_near, near_len;    /* near edges of each frame (weight, 0: off; length) */
    int near_cap;               /* most near rows a frame */
    double *rows_K, *rows_y;    /* a frame's rows: near edges, then contacts */
    double *cprior;             /* nb×nb: KᵀK/ns over the contact samples */
    double *cbase, *cprev, *ccenter;    /* nb×3: a frame's solution before its contact rows,
                                   the last frame's correction, this frame's prior centre */
    double *wpre;               /* nb×3: a frame's solution before its per-frame rows */
    double smooth_s;            /* whole clips: the rows' correction smoothed over this (s), 0: not */
    int clip_mode;              /* 1: frames of a clip solved on their own (smoothed_clip) */
    double *batch_w;            /* batch_cap×nb×3 target weights of a batch */
    int batch_cap;
    mimic_retarget_info info;
    int analysis_only;
    mimic_skinned *sk;          /* the skinned method (NULL: harmonic) */
};

/* Depths of the surface Jacobian points: 0.9, 0.8, 0.7 of the way from the
 * bone to the surface, weighted like the bone points. Measured (mean
 * error, % of the height; snoutx10k → mrfixit punch / forward, mrfixit →
 * snoutx10k punch; self mrfixit idle):
 *   bone points only          10.2 / 11.4 / 22.5;  0.428
 *   surface (1.0), weight 3    2.10 / 2.95 / 3.58;  0.427
 *   0.85, weight 3             1.56 / 2.36 / 3.44;  0.438
 *   0.9 0.8 0.7, weight 1      1.46 / 2.31 / 3.46;  0.430  (chosen)
 *   0.8 alone 1.48 / 2.33; 0.7 alone 1.59 / 2.49 (max 20–27%) — deeper
 * points leave the surface freer; at the surface itself the harmonic map's
 * Jacobian is noisy (median Frobenius error 0.7 against the target's own
 * fitted map). */
#define NDEPTH 3
static const double SURFACE_DEPTHS[NDEPTH] = {0.9, 0.8, 0.7};

/* Per-frame Context Graph rows: near edges (weight, longest edge as a
 * fraction of the source height) and the contact response (weight, detection
 * passes). Measured on taunt, the clip that brings a fist to the face
 * (penetration beyond the target's rest in points of %, distance to the
 * exact answer in % of the height; s = snoutx10k, m = mrfixit, + inflated
 * 3%, ' legs 1.2 arms 0.85; skinning: s→m 0.84, m→s 1.20, m→m+ 3.36, s→s+
 * 3.85, s→s' 1.73, m→s' 1.93; without the Context Graph 1.38 2.81 4.87 4.69
 * 2.57 2.86):
 *                                   s→m   m→s   m→m+  s→s+  s→s'  m→s'   ref s→m  m→s  s→s'
 *   contacts 1000, absolute targets (each sample pushed to a fixed point), 4 passes
 *                                   0.34  1.42  2.90  3.33   -     -         1.80 2.24   -
 *   + near edges 100, 0.1 h over the 384 singularity nodes
 *                                   0.51  0.92  1.32  2.94  1.08  1.12      2.36 2.54 2.52
 *   the same with relative contact targets
 *                                   0.09  0.93  1.35  2.88  1.03  1.18      1.05 1.48 1.22
 *   near edges over 1536 collocation nodes instead (sparse nodes miss a fist)
 *                                   0.43  0.65  0.51  1.38  0.81  0.68      1.28 1.46 1.28
 *   near 300                        0.52  0.65  0.64  1.34  0.95  0.67      1.46 1.46 1.29
 *   near 0.05 h, contact 3000       0.17  0.65  0.83  1.51  0.79  0.78      1.09 1.52 1.33
 *   contact 3000                    0.33  0.46  0.37  1.20  0.62  0.53      1.29 1.47 1.30
 *   contact 1000, 6 passes          0.33  0.52    -     -     -     -        1.28 1.47   -
 *   near 0.05 h, contact 3000, 6 passes, samples inside at rest left alone (chosen)
 *                                   0.13  0.54  0.70  1.15  0.68  0.72      1.10 1.55 1.40
 *   near 0.03 h, contact 10000, 6 passes
 *                                   0.04  0.63  1.50  2.03  0.73  0.86      1.07 1.66 1.66
 * Near edges up to 0.1 h also keep limbs that merely pass close at the
 * source's offset, which a bulkier body cannot keep without changing the
 * pose: over the 22 cube2 clips snoutx10k → mrfixit mean distance to the
 * exact answer 2.23% (win 2.12, 1.61 without near edges); at 0.05 h win
 * 1.65, forward 1.97 (2.00 without). Samples inside at rest: the inflated
 * snoutx10k's shoulder pads overlap its head as modelled; pushing them cost
 * bar (2) on pain (+0.12 points over no Context Graph, +0.08 when left).
 * Chosen: MIMIC_DEFAULT_W_NEAR, MIMIC_DEFAULT_NEAR_EDGE,
 * MIMIC_DEFAULT_W_CONTACT (include/mimic.h) and CONTACT_PASSES, the detection
 * passes of a frame (the rows "4 passes" / "6 passes" above: at contact
 * 1000, 6 passes took m→s from 1.42 to 0.52). */
#define CONTACT_PASSES 6

/* Popping (jerk ratio over the source's, scripts/evidence.sh). Near edges
 * and contact rows switched on and off between frames, and each row moves
 * the whole map: BCN_Epileptic onto itself inflated 5.92 with nothing to
 * push (no Context Graph 0.97), taunt rows 2.5–4.3. Now a near edge fades in
 * over the last NEAR_FADE of its length and as its nodes turn to face
 * (context/graph.c), a contact row weighs in with its sample's depth from
 * 2% of the height outside (context/contact.c), and the contact rows'
 * correction is drawn towards CONTACT_KEEP of the last frame's with
 * CONTACT_PRIOR times their weight on its mean square over the samples:
 * jerk lower on 14 of the 20 rows, unchanged on the 5 that make no contact
 * row (BCN 5.92 → 3.55, taunt s→m 2.48 → 2.14, s→s' 4.31 → 3.32; punch
 * m→m+ 1.93 → 1.27; inflated s→s taunt 3.03 → 3.14), every penetration bar
 * kept.
 * Measured and not taken: the correction through two smoothers (0.3: BCN
 * 1.86, but penetration on m→s taunt 0.53 → 0.92, over bar (1)); smoothing
 * only while it shrinks (0.5: m→s taunt 0.72, over the bar); near edges
 * fading over their whole length (taunt m→m+ penetration 1.07 → 2.51). A
 * contact that stops a limb still jolts it: no setting tried keeps the
 * penetration bars and a jerk ratio of 1.15 (the skinned method's
 * correction found the same, rig/correction.c). */
#define CONTACT_PRIOR 10
#define CONTACT_KEEP 0.8

/* Popping, continued: a whole clip (mimic_retarget_anim) is known in
 * advance, so its rows' correction is smoothed in time, both ways, keeping
 * what each frame needs (smoothed_clip, util/smooth_peaks.h). On the 20
 * rows of scripts/evidence.sh the jerk bar (≤ 1.15) then holds on 18 (6
 * before; BCN 3.55 → 1.00, taunt s→s' 3.32 → 0.94, m→s 2.69 → 0.88); the
 * two left, s→m and s→s+ taunt (1.21, 1.35), jerk as much without the
 * Context Graph (1.20, 1.41). Measured on taunt (penetration beyond rest,
 * points of %, s→s' / s→m / m→s; bar (1) asks ≤ 0.87 / 0.42 / 0.60; then
 * jerk; then distance to the exact answer, % of the height), first with a
 * Whittaker smoother (third differences, penalty (s·fps)⁶):
 *   frame by frame (CONTACT_KEEP)        0.65 0.07 0.49   3.32 2.14 2.69   1.38 1.06 1.53
 *   0.1 s, goal 1, the prior kept        0.79 0.22 0.62   0.91 1.19 0.87   1.51 1.17 1.57
 *     the same over every sample         0.78 0.30 0.62   (instead of the frame's rows)
 *   0.1 s, goal 1.3, the prior kept      0.91 0.21 0.32   0.91 1.20 0.87   1.69 1.27 1.63
 *   0.1 s, goal 1, frames on their own   0.69 0.24 0.58   0.91 1.19 0.87   1.44 1.17 1.56
 *   0.07 s, goal 1, frames on their own  0.64 0.15 0.65   0.94 1.21 0.89   1.40 1.12 1.54
 *   0.1 s, goal 1.15, on their own       0.60 0.22 0.44   0.91 1.20 0.87   1.51 1.22 1.59
 * then a Gaussian (no swing to the other side of a peak; BCN jerk):
 *   sigma 0.05 s                         0.56 0.06 0.47   1.28 1.38 1.06   1.41 1.11 1.54   1.17
 *   sigma 0.075 s                        0.58 0.12 0.48   1.00 1.25 0.92   1.44 1.14 1.56   1.04
 *   sigma 0.1 s (chosen)                 0.60 0.19 0.46   0.94 1.21 0.88   1.47 1.18 1.57   1.00
 *   sigma 0.15 s                         0.60 0.25 0.44   0.91 1.19 0.87   1.52 1.26 1.61   0.98
 * (0.05 s Whittaker, goal 1, prior kept: BCN jerk 1.07, m→s taunt 0.65.)
 * Not taken: re-solving, from the smoothed solution with the synthesis
 * energy centred there, whatever still penetrates, and smoothing that in
 * turn: one pass 1.28 0.06 0.27, two 1.58 0.29 2.69 with distances up to
 * 3.8 (the pushes pile up). Over all 20 rows bars (1) and (2) hold;
 * penetration rose where it was lowest (s→s' punch 0.22 → 0.61, s→m taunt
 * 0.07 → 0.19) and fell where it was highest (s→s+ taunt 1.61 → 0.92, m→m+
 * taunt 0.89 → 0.15). */
#define SMOOTH_GOAL 1.15
#define SMOOTH_RAISES 30            /* rounds of raises (taunt: within 0.2% of the goal) */
/* A carried correction below this (root mean square over the samples,
 * fraction of the height) is none. */
#define CONTACT_CARRIED_MIN 1e-4

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Calibration mesh and joint positions (m×3) of one character. A side with
 * joints but no rig is re-posed through automatic weights (rig/skinned.h),
 * so both sides reach the same A-pose whichever is rigged. */
static mimic_result calibrate(const mimic_character *c, mimic_calibration mode, int threads,
                              double *verts, double *joints, int *reposed, mimic_error *err)
{
    int m = c->skel.njoints;
    int rigged = m > 0 && c->skin.nv == c->mesh.nv;
    *reposed = 0;
    mimic_character view;
    mimic_skin own = {0};
    if (mode != MIMIC_CALIB_BIND && !rigged && m > 0) {
        mimic_skeleton bones = {0};
        unsigned char *def = mimic_calloc((size_t)m, 1);
        if (!def) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        mimic_auto_skin_options ao = {.threads = threads};
        mimic_result r = mimic_skin_bones(&c->mesh, NULL, &c->skel, threads, &bones, def, err);
        if (!r) r = mimic_auto_skin(&c->mesh, NULL, &bones, NULL, def, &ao, &own, err);
        mimic_skeleton_free(&bones);
        free(def);
        if (r) return r;
        view = *c;
        view.skin = own;
        c = &view;
        rigged = 1;
    }
    if (mode != MIMIC_CALIB_BIND && rigged) {
        double *g = mimic_calloc((size_t)m * 16, sizeof(double));
        if (!g) {
            mimic_skin_free(&own);
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        }
        *reposed = mimic_apose(c, g, verts);
        for (int j = 0; j < m; j++)
            for (int k = 0; k < 3; k++) joints[3 * j + k] = g[16 * j + 4 * k + 3];
        free(g);
        mimic_skin_free(&own);
        if (mode == MIMIC_CALIB_APOSE && !*reposed)
            return mimic_fail(err, MIMIC_ERR_INPUT, "no arm or leg joints recognised for the A-pose");
        return MIMIC_OK;
    }
    if (mode == MIMIC_CALIB_APOSE)
        return mimic_fail(err, MIMIC_ERR_INPUT, "--calibration apose needs joints");
    memcpy(verts, c->mesh.v, 3 * (size_t)c->mesh.nv * sizeof(double));
    for (int j = 0; j < m; j++) memcpy(joints + 3 * j, c->skel.joints[j].pos, 3 * sizeof(double));
    return MIMIC_OK;
}

/* The largest angle (degrees) between matched bones of the two calibration
 * poses (m used joints, ps/pt m×3, parent m), the source turned to the
 * target's up axis. */
static double pose_disagreement(const double *ps, const double *pt, const int *parent, int m,
                                mimic_up sup, mimic_up tup)
{
    double worst = 0;
    for (int k = 0; k < m; k++) {
        int p = parent[k];
        if (p < 0) continue;
        double a[3], b[3], na = 0, nb = 0, d = 0;
        for (int q = 0; q < 3; q++) a[q] = ps[3 * k + q] - ps[3 * p + q], b[q] = pt[3 * k + q] - pt[3 * p + q];
        mimic_reorient_d(a, 1, sup, tup);
        for (int q = 0; q < 3; q++) na += a[q] * a[q], nb += b[q] * b[q], d += a[q] * b[q];
        if (!(na > 1e-12 && nb > 1e-12)) continue;
        double c = d / sqrt(na * nb);
        worst = fmax(worst, acos(c > 1 ? 1 : c < -1 ? -1 : c) * 180 / M_PI);
    }
    return worst;
}

static const char *mapped_name(const mimic_retarget_options *o, const char *src_name)
{
    if (!o || !o->joint_map) return src_name;
    for (int k = 0; k < o->joint_map_pairs; k++)
        if (!strcmp(o->joint_map[2 * k], src_name)) return o->joint_map[2 * k + 1];
    return src_name;
}

static void append(char *buf, size_t n, const char *side, const char *name)
{
    size_t k = strlen(buf);
    if (k + strlen(name) + 12 < n) snprintf(buf + k, n - k, "%s%s:%s", k ? ", " : "", side, name);
}

/* Counts and lists (info->unmatched) the target joints no source joint
 * matched (match: ms entries). */
static void note_unmatched_targets(mimic_retarget_info *info, const int *match, int ms,
                                   const mimic_skeleton *t)
{
    for (int j = 0; j < t->njoints; j++) {
        int found = 0;
        for (int i = 0; i < ms && !found; i++) found = match[i] == j;
        if (!found) {
            info->target_unmatched++;
            append(info->unmatched, sizeof info->unmatched, "target", t->joints[j].name);
        }
    }
}

static void basis_options(const mimic_character *c, const double *calib,
                          const mimic_retarget_options *o, mimic_basis_options *bo)
{
    *bo = (mimic_basis_options){.na = o->singularities, .offset = o->offset,
                                .height = mimic_height(calib, c->mesh.nv, c->up),
                                .threads = o->threads > 0 ? o->threads : MIMIC_DEFAULT_THREADS};
}

/* The source side alone: calibration, basis, analysis without points. */
static mimic_result analysis_only(mimic_retarget **out, const mimic_character *src,
                                  const mimic_retarget_options *o, mimic_error *err)
{
    double t0 = now_s();
    if (!src->mesh.nv || !src->mesh.ntri)
        return mimic_fail(err, MIMIC_ERR_INPUT, "the source has no mesh");
    mimic_retarget *rt = calloc(1, sizeof *rt);
    if (!rt) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    rt->src = src;
    rt->analysis_only = 1;
    int m = src->skel.njoints;
    double *js = mimic_calloc(3 * (size_t)(m ? m : 1), sizeof(double));
    rt->calib[0] = mimic_calloc(3 * (size_t)src->mesh.nv, sizeof(double));
    mimic_result r = !js || !rt->calib[0] ? mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory")
                                          : calibrate(src, o->calibration, o->threads > 0 ? o->threads : MIMIC_DEFAULT_THREADS,
                                                      rt->calib[0], js, &rt->info.source_limbs_reposed, err);
    free(js);
    mimic_basis_options bo;
    if (!r) {
        basis_options(src, rt->calib[0], o, &bo);
        r = mimic_harmonic_basis_build(&rt->basis[0], rt->calib[0], src->mesh.nv, src->mesh.tri,
                                       src->mesh.ntri, &bo, err);
        mimic_harmonic_set_threads(bo.threads);
    }
    if (!r) r = mimic_analysis_prepare(&rt->an, &rt->basis[0], NULL, 0, o->svd_cutoff, err);
    if (!r && !(rt->W = mimic_calloc((size_t)rt->basis[0].nb * 3, sizeof(double))))
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (r) {
        mimic_retarget_destroy(rt);
        return r;
    }
    rt->info.source_na = rt->basis[0].na;
    rt->info.source_nc = rt->basis[0].nc;
    rt->info.analysis_rank = rt->an.rank;
    rt->info.source_height = rt->basis[0].height;
    rt->info.calib_s = now_s() - t0;
    *out = rt;
    return MIMIC_OK;
}

/* The Context Graph's spatial and volume rows, added to the synthesis before
 * it is factored; their right-hand sides change per frame. js/jt: the
 * calibration joints of each side; points: the target's bone points (the
 * volume term rotates by their Jacobians). */
static mimic_result add_context(mimic_retarget *rt, const mimic_retarget_options *o,
                                const double *js, const double *jt, const double *points,
                                int np, const mimic_nicp *reg, mimic_error *err)
{
    const mimic_character *src = rt->src, *tgt = rt->tgt;
    unsigned char *ds = mimic_calloc((size_t)src->skel.njoints, 1);
    unsigned char *dt = mimic_calloc((size_t)tgt->skel.njoints, 1);
    mimic_result r = MIMIC_OK;
    if (!ds || !dt) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r) {
        mimic_deforming_joints(src, ds);
        mimic_deforming_joints(tgt, dt);
        mimic_context_input ci = {
            .src_mesh = &src->mesh, .tgt_mesh = &tgt->mesh, .src_calib = rt->calib[0],
            .tgt_calib = rt->calib[1], .src_skel = &src->skel, .tgt_skel = &tgt->skel,
            .src_joints = js, .tgt_joints = jt, .src_deforming = ds, .tgt_deforming = dt,
            .src_up = src->up, .tgt_up = tgt->up, .src_basis = &rt->basis[0],
            .tgt_basis = &rt->basis[1], .points = points, .np = np, .reg = reg};
        mimic_context_options co = {.max_edge = o->graph_max_edge};
        r = mimic_context_graph_build(&rt->cg, &ci, &co, err);
    }
    free(ds);
    free(dt);
    if (r) return r;
    /* Defaults by measurement (scripts/evidence.sh clips, mimic's
     * penetration beyond the target's rest in points of %, reference error
     * in % of height; snoutx10k = s, mrfixit = m):
     *                        s→s+3% punch  taunt  m→m+3% taunt  ref: s→m taunt punch  m→s taunt punch  s→s' taunt  m→s' punch
     *   w 10,   edge 0.5        8.02       5.67      3.53            1.40  1.45        2.23  2.82        1.81         2.60
     *   w 100,  edge 0.5        3.39       4.46      3.06            1.39  1.61        1.42  1.81        1.78         2.54
     *   w 200,  edge 0.5        1.69       3.68      2.87            1.52  1.69        1.46  1.79        1.87         2.70
     *   w 30,   edge 1          6.52       5.18      3.31            1.23  1.42        1.71  2.21        1.82         2.54
     *   w 50,   edge 1          5.04       4.95      3.22            1.21  1.43        1.52  1.97        1.84         2.54
     *   w 100,  edge 1          2.81       4.19      3.08            1.24  1.44        1.40  1.79        1.88         2.60
     *   w 200,  edge 1          1.45       3.51      2.93            1.33  1.48        1.43  1.77        1.93         2.74
     *   w 400,  edge 1          0.73       3.09      2.78            1.45  1.56        1.47  1.78        2.01         2.93
     *   w 1000, edge 1          0.45       2.80      2.62            1.62  1.71        1.48  1.78        2.20         3.19
     * (+3%: inflated along the normals; s': legs 1.2, arms 0.85; without the
     * graph 8.44 5.99 3.74 and 1.57 1.48 2.68 3.32 2.00 2.72). Penetration
     * falls monotonically with the weight, and so does reference error
     * between characters of other shapes (m→s), but on re-proportioned
     * targets the graph imposes the source's layout: BCN_Epileptic onto
     * itself re-proportioned, reference error 1.72 (w 10, edge 0.5), 1.87
     * (w 30, edge 1), 2.21 (w 100, edge 1); s→s' punch 1.91, 1.92, 2.09.
     * Chosen: w 30 with unpruned lengths, which keeps every same-rig
     * reference error measured within 0.15 of the old default (most lower)
     * while w 100 costs up to +0.49 on re-proportioned targets; the edge
     * length hardly matters there (BCN: 1.86 at edge 0.5) and long edges
     * help elsewhere. At w 200, edge 0.5: w_volume 10 instead of 1 changed
     * every number by < 0.05; edge weights (d/h)^-1 or ^-2
     * instead of uniform raised penetration (up to +0.4) and moved reference
     * error by < 0.1.
     * Self-retarget (mimic eval self, retarget mean % of height): BCN
     * 0.192 → 0.185, mrfixit 0.405 → 0.362 (w 100: 0.185, 0.335). */
    double w[2] = {o->w_spatial ? o->w_spatial : MIMIC_DEFAULT_W_SPATIAL,
                   o->w_volume ? o->w_volume : MIMIC_DEFAULT_W_VOLUME};
    int nr[2] = {rt->cg.nr_spatial, rt->cg.nr_volume};
    const double *R[2] = {rt->cg.R_spatial, rt->cg.R_volume};
    for (int b = 0; b < 2 && !r; b++) {
        if (!(w[b] > 0) || nr[b] == 0) continue;
        if (!(rt->crhs[b] = mimic_calloc(3 * (size_t)nr[b], sizeof(double))))
            r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        else r = mimic_synthesis_add_rows(&rt->syn, R[b], nr[b], w[b], &rt->blk[b], err);
    }
    double wc = o->w_contact ? o->w_contact : MIMIC_DEFAULT_W_CONTACT;
    if (!r && wc > 0) {
        r = mimic_contact_build(&rt->contact, &rt->basis[1], &tgt->mesh, rt->calib[1],
                                rt->cg.tgt_part, rt->cg.tgt_adj, NULL, err);
        if (!r) rt->w_contact = wc;
    }
    double wn = o->w_near ? o->w_near : MIMIC_DEFAULT_W_NEAR;
    if (!r && wn > 0 && rt->cg.nnear > 1) {
        rt->w_near = wn;
        rt->near_len = o->near_edge > 0 ? o->near_edge : MIMIC_DEFAULT_NEAR_EDGE;
        rt->near_cap = 4 * rt->cg.nnear;
    }
    if (!r && (rt->w_near > 0 || rt->w_contact > 0)) {
        size_t cap = (size_t)rt->near_cap + (size_t)rt->contact.ns;
        rt->rows_K = mimic_calloc(cap * (size_t)rt->syn.nb, sizeof(double));
        rt->rows_y = mimic_calloc(cap * 3, sizeof(double));
        rt->wpre = mimic_calloc(3 * (size_t)rt->syn.nb, sizeof(double));
        double sm = o->context_smooth ? o->context_smooth : MIMIC_DEFAULT_CONTEXT_SMOOTH;
        rt->smooth_s = sm > 0 ? sm : 0;
        if (!rt->rows_K || !rt->rows_y || !rt->wpre) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    if (!r && rt->w_contact > 0) {
        size_t nw = 3 * (size_t)rt->syn.nb;
        rt->cbase = mimic_calloc(nw, sizeof(double));
        rt->cprev = mimic_calloc(nw, sizeof(double));
        rt->ccenter = mimic_calloc(nw, sizeof(double));
        rt->cprior = mimic_calloc((size_t)rt->syn.nb * rt->syn.nb, sizeof(double));
        if (!rt->cbase || !rt->cprev || !rt->ccenter || !rt->cprior)
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        cblas_dsyrk(CblasRowMajor, CblasUpper, CblasTrans, rt->syn.nb, rt->contact.ns, 1.0 / rt->contact.ns,
                    rt->contact.K, rt->syn.nb, 0.0, rt->cprior, rt->syn.nb);
    }
    return r;
}

/* Records which side (0 source, 1 target) an error of mimic_retarget_create
 * is about, for the caller to name the right file. */
static mimic_result at_fault(mimic_error *err, int side, mimic_result r)
{
    if (err) err->side = side;
    return r;
}

/* Which side is at fault when the joints cannot be used: names that do not
 * match are the target's to map; joints outside their mesh (most of them:
 * another unit or frame than the mesh's) are that side's. named: joints
 * matched by name; out_side: how many of those lie outside each side's mesh;
 * inside: matched and inside both; need: the fewest `inside` the method
 * works with. */
static mimic_result joint_fault(int named, const int out_side[2], int inside, int ms, int mt,
                                int need, mimic_error *err)
{
    int bad = out_side[1] >= out_side[0];
    if (named < 4) {
        char what[64];
        if (named) snprintf(what, sizeof what, "only %d of its %d joint names are", named, mt);
        else snprintf(what, sizeof what, "none of its %d joint names is", mt);
        return at_fault(err, 1, mimic_fail(err, MIMIC_ERR_INPUT, "%s among the source's %d — map "
                                           "them with --joint-map {\"source name\": \"target "
                                           "name\"}", what, ms));
    }
    if (inside < need || 2 * out_side[bad] > named) {
        char what[64];
        if (out_side[bad] == named) snprintf(what, sizeof what, "all %d", named);
        else snprintf(what, sizeof what, "%d of the %d", out_side[bad], named);
        return at_fault(err, bad, mimic_fail(err, MIMIC_ERR_INPUT, "%s joints matched by name lie "
                                             "outside its mesh (%d inside both meshes) — are they "
                                             "in the mesh's units and frame?", what, inside));
    }
    return MIMIC_OK;
}

/* The skinned method (rig/skinned.h): joints matched by name (or map), no
 * harmonic basis. */
static mimic_result skinned_create(mimic_retarget **out, const mimic_character *src,
                                   const mimic_character *tgt, const mimic_retarget_options *o,
                                   mimic_error *err)
{
    double t0 = now_s();
    int ms = src->skel.njoints, mt = tgt->skel.njoints;
    mimic_retarget *rt = calloc(1, sizeof *rt);
    int *match = mimic_calloc((size_t)ms, sizeof(int));
    if (rt) rt->sk = calloc(1, sizeof *rt->sk);
    if (!rt || !match || !rt->sk) {
        free(match);
        mimic_retarget_destroy(rt);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    rt->src = src;
    rt->tgt = tgt;
    rt->info.method = MIMIC_METHOD_SKINNED;
    int m = 0;
    for (int j = 0; j < ms; j++) {
        match[j] = mimic_skeleton_find(&tgt->skel, mapped_name(o, src->skel.joints[j].name));
        if (match[j] < 0) {
            rt->info.source_unmatched++;
            append(rt->info.unmatched, sizeof rt->info.unmatched, "source", src->skel.joints[j].name);
        } else m++;
    }
    note_unmatched_targets(&rt->info, match, ms, &tgt->skel);
    rt->info.matched = m;
    /* Joints outside their mesh are fine here (IK goals skin nothing), but
     * most of them outside means another unit or frame. */
    int threads = o->threads > 0 ? o->threads : MIMIC_DEFAULT_THREADS, out_side[2] = {0, 0};
    double *wn[2] = {mimic_calloc((size_t)ms, sizeof(double)), mimic_calloc((size_t)mt, sizeof(double))};
    double *pos[2] = {mimic_calloc(3 * (size_t)ms, sizeof(double)), mimic_calloc(3 * (size_t)mt, sizeof(double))};
    mimic_result r = !wn[0] || !wn[1] || !pos[0] || !pos[1] ? mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory")
                                                          : MIMIC_OK;
    for (int s = 0; s < 2 && !r; s++) {
        const mimic_character *c = s ? tgt : src;
        for (int j = 0; j < c->skel.njoints; j++) memcpy(pos[s] + 3 * j, c->skel.joints[j].pos, 3 * sizeof(double));
        r = mimic_winding_numbers(c->mesh.v, c->mesh.tri, c->mesh.ntri, pos[s], c->skel.njoints, threads,
                                  wn[s], err);
    }
    int inside = 0;
    for (int j = 0; j < ms && !r; j++) {
        if (match[j] < 0) continue;
        int os = fabs(wn[0][j]) < 0.5, ot = fabs(wn[1][match[j]]) < 0.5;
        out_side[0] += os, out_side[1] += ot, inside += !os && !ot;
    }
    for (int s = 0; s < 2; s++) free(wn[s]), free(pos[s]);
    if (!r) r = joint_fault(m, out_side, inside, ms, mt, 1, err);
    if (!r) r = mimic_skinned_create(rt->sk, src, tgt, match, o, &rt->info, err);
    free(match);
    if (r) {
        free(rt->sk);
        rt->sk = NULL;
        mimic_retarget_destroy(rt);
        return r;
    }
    double sm = o->context_smooth ? o->context_smooth : MIMIC_DEFAULT_CONTEXT_SMOOTH;
    rt->smooth_s = rt->sk->corr && sm > 0 ? sm : 0;
    rt->info.source_height = mimic_height(src->mesh.v, src->mesh.nv, src->up);
    rt->info.target_height = mimic_height(tgt->mesh.v, tgt->mesh.nv, tgt->up);
    rt->info.calib_s = now_s() - t0;
    *out = rt;
    return MIMIC_OK;
}

/* The Context Graph's registration, run in a thread of its own (with 2
 * threads or more) while the bases, analysis and synthesis are prepared: it
 * needs only the calibration poses, and it is the largest single-threaded
 * step. */
typedef struct reg_job {
    mimic_context_input in;
    mimic_nicp reg;
    mimic_error err;
    mimic_result r;
} reg_job;

static void *reg_run(void *arg)
{
    reg_job *j = arg;
    j->r = mimic_context_register(&j->in, &j->reg, &j->err);
    return NULL;
}

mimic_result mimic_retarget_create(mimic_retarget **out, const mimic_character *src,
                                   const mimic_character *tgt, const mimic_retarget_options *o,
                                   mimic_error *err)
{
    double t0 = now_s();
    mimic_retarget_options def = {0};
    if (!o) o = &def;
    *out = NULL;
    if (o->analysis_only) return analysis_only(out, src, o, err);
    const mimic_character *side[2] = {src, tgt};
    for (int s = 0; s < 2; s++) {
        if (!side[s]->mesh.nv || !side[s]->mesh.ntri)
            return at_fault(err, s, mimic_fail(err, MIMIC_ERR_INPUT, "the %s has no mesh",
                                               s ? "target" : "source"));
        if (side[s]->skel.njoints == 0)
            return at_fault(err, s, mimic_fail(err, MIMIC_ERR_INPUT, "the %s has no joints (give "
                                               "a rigged character or a joints file)",
                                               s ? "target" : "source"));
    }
    if (o->method == MIMIC_METHOD_SKINNED) return skinned_create(out, src, tgt, o, err);
    mimic_retarget *rt = calloc(1, sizeof *rt);
    if (!rt) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    rt->src = src;
    rt->tgt = tgt;
    rt->blk[0] = rt->blk[1] = -1;
    rt->info.method = MIMIC_METHOD_HARMONIC;
    mimic_result r = MIMIC_OK;
    int ms = src->skel.njoints, mt = tgt->skel.njoints;
    double *js = mimic_calloc(3 * (size_t)ms, sizeof(double));
    double *jt = mimic_calloc(3 * (size_t)mt, sizeof(double));
    int *match = mimic_calloc((size_t)ms, sizeof(int));     /* source joint -> target joint */
    int *used = mimic_calloc((size_t)ms, sizeof(int));      /* source joint -> matched index */
    double *ps = NULL, *pt = NULL, *wn = NULL, *points_s = NULL, *points_t = NULL;
    int *parent = NULL, *bones = NULL, *bones_t = NULL;
    reg_job job = {0};
    pthread_t job_thread;
    int job_started = 0;
    rt->calib[0] = mimic_calloc(3 * (size_t)src->mesh.nv, sizeof(double));
    rt->calib[1] = mimic_calloc(3 * (size_t)tgt->mesh.nv, sizeof(double));
    if (!js || !jt || !match || !used || !rt->calib[0] || !rt->calib[1]) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    int nthreads = o->threads > 0 ? o->threads : MIMIC_DEFAULT_THREADS;
    if ((r = calibrate(src, o->calibration, nthreads, rt->calib[0], js, &rt->info.source_limbs_reposed, err)) ||
        (r = calibrate(tgt, o->calibration, nthreads, rt->calib[1], jt, &rt->info.target_limbs_reposed, err)))
        goto done;
    if (!o->no_context && nthreads > 1) {
        job.in = (mimic_context_input){
            .src_mesh = &src->mesh, .tgt_mesh = &tgt->mesh, .src_calib = rt->calib[0],
            .tgt_calib = rt->calib[1], .src_skel = &src->skel, .tgt_skel = &tgt->skel,
            .src_joints = js, .tgt_joints = jt, .src_up = src->up, .tgt_up = tgt->up};
        job_started = pthread_create(&job_thread, NULL, reg_run, &job) == 0;
    }

    /* Joints by name; a joint is used only when it lies inside both bodies
     * (winding number ≥ 1/2): IK goals and weapon sockets outside the mesh
     * would pin the map next to its singularities. */
    wn = mimic_calloc((size_t)(ms > mt ? ms : mt), sizeof(double));
    if (!wn) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int j = 0; j < ms; j++) match[j] = mimic_skeleton_find(&tgt->skel, mapped_name(o, src->skel.joints[j].name));
    double *wt = mimic_calloc((size_t)mt, sizeof(double));
    if (!wt) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    int threads = o->threads > 0 ? o->threads : MIMIC_DEFAULT_THREADS;
    r = mimic_winding_numbers(rt->calib[0], src->mesh.tri, src->mesh.ntri, js, ms, threads, wn, err);
    if (!r) r = mimic_winding_numbers(rt->calib[1], tgt->mesh.tri, tgt->mesh.ntri, jt, mt, threads, wt, err);
    if (r) {
        free(wt);
        goto done;
    }
    int m = 0, outside = 0, out_side[2] = {0, 0};
    for (int j = 0; j < ms; j++) {
        used[j] = -1;
        if (match[j] < 0) {
            rt->info.source_unmatched++;
            append(rt->info.unmatched, sizeof rt->info.unmatched, "source", src->skel.joints[j].name);
        } else if (wn[j] < 0.5 || wt[match[j]] < 0.5) {
            outside++;
            out_side[0] += wn[j] < 0.5;
            out_side[1] += wt[match[j]] < 0.5;
        } else {
            used[j] = m++;
        }
    }
    note_unmatched_targets(&rt->info, match, ms, &tgt->skel);
    free(wt);
    rt->info.matched = m;
    if ((r = joint_fault(m + outside, out_side, m, ms, mt, 4, err))) goto done;
    ps = mimic_calloc(3 * (size_t)m, sizeof(double));
    pt = mimic_calloc(3 * (size_t)m, sizeof(double));
    parent = mimic_calloc((size_t)m, sizeof(int));
    if (!ps || !pt || !parent) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int j = 0; j < ms; j++) {
        int k = used[j];
        if (k < 0) continue;
        memcpy(ps + 3 * k, js + 3 * j, 3 * sizeof(double));
        memcpy(pt + 3 * k, jt + 3 * match[j], 3 * sizeof(double));
        int a = src->skel.joints[j].parent;
        while (a >= 0 && used[a] < 0) a = src->skel.joints[a].parent;
        parent[k] = a >= 0 ? used[a] : -1;
    }
    rt->info.pose_disagreement_deg = rt->info.pose_aligned_deg =
        pose_disagreement(ps, pt, parent, m, src->up, tgt->up);

    /* Bases: each character normalised by its own height. */
    for (int s = 0; s < 2; s++) {
        const mimic_character *c = side[s];
        mimic_basis_options bo;
        basis_options(c, rt->calib[s], o, &bo);
        r = mimic_harmonic_basis_build(&rt->basis[s], rt->calib[s], c->mesh.nv, c->mesh.tri,
                                       c->mesh.ntri, &bo, err);
        if (r) goto done;
    }
    mimic_harmonic_set_threads(threads);
    int per_bone = o->bone_points < 0 ? 0 : o->bone_points > 0 ? o->bone_points : MIMIC_DEFAULT_BONE_POINTS;
    int np, nbones, np2, nb2;
    if ((r = mimic_bone_points(ps, parent, m, per_bone, &points_s, &np, &bones, &nbones, err)) ||
        (r = mimic_bone_points(pt, parent, m, per_bone, &points_t, &np2, &bones_t, &nb2, err)))
        goto done;
    int np_bone = np; /* joints and bone points come first */
    /* Jacobian points inside the target's surface (below its collocation
       vertices) with their bone-relative correspondents in the source (see
       correspondence.h for why the bone points alone fail across
       characters). */
    {
        const mimic_harmonic_basis *bt = &rt->basis[1];
        size_t cap = (size_t)bt->nc * NDEPTH;
        double *xs = mimic_calloc(3 * (size_t)bt->nc, sizeof(double));
        double *xt = mimic_calloc(3 * cap, sizeof(double));
        double *ys = mimic_calloc(3 * cap, sizeof(double));
        double *gs = mimic_realloc(points_s, (size_t)np + cap, 3 * sizeof(double));
        if (gs) points_s = gs;
        double *gt = mimic_realloc(points_t, (size_t)np + cap, 3 * sizeof(double));
        if (gt) points_t = gt;
        int ns = 0;
        if (!xs || !xt || !ys || !gs || !gt) {
            r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        } else {
            for (int i = 0; i < bt->nc; i++)
                memcpy(xs + 3 * i, rt->calib[1] + 3 * (size_t)bt->coll[i], 3 * sizeof(double));
            mimic_body bs = {rt->calib[0], src->mesh.nv, src->mesh.tri, src->mesh.ntri, ps, parent};
            mimic_body bd = {rt->calib[1], tgt->mesh.nv, tgt->mesh.tri, tgt->mesh.ntri, pt, parent};
            r = mimic_surface_correspondence(&bd, &bs, m, xs, bt->nc, SURFACE_DEPTHS, NDEPTH, xt,
                                             ys, &ns, err);
        }
        if (!r) {
            memcpy(points_s + 3 * (size_t)np, ys, 3 * (size_t)ns * sizeof(double));
            memcpy(points_t + 3 * (size_t)np, xt, 3 * (size_t)ns * sizeof(double));
            np += ns;
        }
        free(xs);
        free(xt);
        free(ys);
        if (r) goto done;
    }
    if ((r = mimic_analysis_prepare(&rt->an, &rt->basis[0], points_s, np, o->svd_cutoff, err)))
        goto done;
    /* Per frame the synthesis reads the source weights, the root's and the
       bones' images and (Context Graph) the bone points' Jacobians only. */
    rt->an.np_frame = np_bone;
    mimic_synthesis_weights w = {.smooth = o->w_smooth, .pos = o->w_pos, .bone = o->w_bone};
    mimic_synthesis_setup st = {.basis = &rt->basis[1], .rest = rt->calib[1], .nv = tgt->mesh.nv,
                                .points = points_t, .np = np, .bones = bones, .nbones = nbones,
                                .root = 0, .up = mimic_up_axis(tgt->up),
                                .up_sign = mimic_up_sign(tgt->up)};
    if ((r = mimic_synthesis_prepare(&rt->syn, &st, &rt->an, &w, err))) goto done;
    if (job_started) {
        pthread_join(job_thread, NULL);
        job_started = 0;
        if (job.r) {
            *err = job.err;
            r = job.r;
            goto done;
        }
    }
    if (!o->no_context &&
        (r = add_context(rt, o, js, jt, points_t, np_bone, job.reg.pos ? &job.reg : NULL, err)))
        goto done;
    if ((r = mimic_synthesis_factor(&rt->syn, err))) goto done;
    rt->W = mimic_calloc((size_t)rt->basis[0].nb * 3, sizeof(double));
    rt->G = mimic_calloc((size_t)np * 9, sizeof(double));
    rt->fp = mimic_calloc((size_t)np * 3, sizeof(double));
    if (!rt->W || !rt->G || !rt->fp) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    rt->info.source_na = rt->basis[0].na;
    rt->info.target_na = rt->basis[1].na;
    rt->info.source_nc = rt->basis[0].nc;
    rt->info.target_nc = rt->basis[1].nc;
    rt->info.analysis_rank = rt->an.rank;
    rt->info.source_height = rt->basis[0].height;
    rt->info.target_height = rt->basis[1].height;
    rt->info.calib_s = now_s() - t0;
done:
    if (job_started) pthread_join(job_thread, NULL);   /* it reads js, jt */
    free(js);
    free(jt);
    free(match);
    free(used);
    free(wn);
    free(ps);
    free(pt);
    free(parent);
    free(points_s);
    free(points_t);
    free(bones);
    free(bones_t);
    mimic_nicp_free(&job.reg);
    if (r) {
        mimic_retarget_destroy(rt);
        return r;
    }
    *out = rt;
    return MIMIC_OK;
}

void mimic_retarget_get_info(const mimic_retarget *rt, mimic_retarget_info *info) { *info = rt->info; }

const double *mimic_retarget_calibration(const mimic_retarget *rt, int side)
{
    if (rt->sk) return side ? rt->sk->calib_t : rt->src->mesh.v;
    return rt->calib[side ? 1 : 0];
}

/* The skinned method's share of the info after n frames begun at t0. */
static void skinned_account(mimic_retarget *rt, int n, double t0)
{
    rt->info.frames += n;
    rt->info.synthesis_s += now_s() - t0;
    if (rt->sk->corr) rt->info.contact_rows = rt->sk->corr->rows;
}

/* 1 when the skinned method can take the source's rig transforms as they
 * are: the source is skinned by its own weights. */
static int drives_by_rig(const mimic_retarget *rt)
{
    return rt->sk && !rt->info.source_auto_skin && rt->src->skin.nv == rt->src->mesh.nv;
}

/* The contact response's detection passes from rt->syn.Wt: rows after the
 * frame's nnear near rows, drawn towards rt->ccenter. carried_in: solve
 * even when nothing is pushed in the first pass. */
static mimic_result contact_passes(mimic_retarget *rt, int nnear, int carried_in, mimic_error *err)
{
    const mimic_contact *c = &rt->contact;
    double sw = sqrt(rt->w_contact);
    int nb = rt->syn.nb;
    mimic_result r = MIMIC_OK;
    for (int pass = 0; pass < CONTACT_PASSES && !r; pass++) {
        int found = mimic_contact_detect(&rt->contact, rt->syn.Wt);
        if (!c->nrows || (pass == 0 && !c->npush && !carried_in) || (pass > 0 && !found)) break;
        for (int q = 0; q < c->nrows; q++) {
            double s = sw * sqrt(c->row_w[q]);
            double *row = rt->rows_K + (size_t)(nnear + q) * nb;
            const double *kx = c->Kx + (size_t)q * nb;
            for (int b = 0; b < nb; b++) row[b] = s * kx[b];
            for (int k = 0; k < 3; k++) rt->rows_y[3 * (nnear + q) + k] = s * c->y[3 * q + k];
        }
        mimic_synthesis_rows_reset(&rt->syn);   /* the rows' weights moved */
        r = mimic_synthesis_rows_solve_prior(&rt->syn, rt->rows_K, rt->rows_y, nnear + c->nrows, rt->cprior,
                                             CONTACT_PRIOR * rt->w_contact, rt->ccenter, err);
    }
    return r;
}

/* Analysis of one source frame, then its synthesis solve: the target's
 * weights are left in rt->syn.Wt; the target vertices go to tgt_out unless
 * it is NULL (the batch path evaluates them later, all frames at once). */
static mimic_result solve_frame(mimic_retarget *rt, const float *src_frame, float *tgt_out,
                                float *fit_out, int solve, mimic_error *err)
{
    if (!mimic_all_finite_f(src_frame, 3 * (size_t)rt->src->mesh.nv))
        return mimic_fail(err, MIMIC_ERR_INPUT, "source frame has non-finite positions");
    double t0 = now_s();
    if (rt->sk) {
        mimic_result r = mimic_skinned_frame(rt->sk, src_frame, tgt_out, fit_out, err);
        skinned_account(rt, 1, t0);
        return r;
    }
    mimic_analysis_frame(&rt->an, src_frame, rt->W, rt->G, rt->fp);
    double t1 = now_s();
    rt->info.analysis_s += t1 - t0;
    rt->info.frames++;
    if (fit_out) {
        if (!rt->fit_ready) {
            mimic_result r = mimic_mfs_eval_prepare(&rt->fit, &rt->basis[0], rt->calib[0],
                                                    rt->src->mesh.nv, err);
            if (r) return r;
            rt->fit_ready = 1;
        }
        mimic_mfs_eval_apply(&rt->fit, rt->W, fit_out);
    }
    if (!solve || rt->analysis_only) return MIMIC_OK;
    t1 = now_s();
    const double *brhs[2] = {NULL, NULL};
    if (rt->blk[0] >= 0 || rt->blk[1] >= 0) {
        mimic_context_graph_rhs(&rt->cg, src_frame, rt->G, rt->crhs[0], rt->crhs[1]);
        for (int b = 0; b < 2; b++)
            if (rt->blk[b] >= 0) brhs[rt->blk[b]] = rt->crhs[b];
    }
    mimic_result r = mimic_synthesis_frame(&rt->syn, rt->W, rt->fp, brhs, NULL, err);
    if (!r && rt->clip_mode) memcpy(rt->wpre, rt->syn.Wt, 3 * (size_t)rt->syn.nb * sizeof(double));
    /* Per-frame rows (Context Graph near edges, then contacts), weights
       folded in as square roots so one resolve takes them all. */
    int nnear = 0, nb = rt->syn.nb;
    if (!r && rt->w_near > 0) {
        nnear = mimic_context_graph_near_rows(&rt->cg, src_frame, rt->near_len, rt->rows_K,
                                              rt->rows_y, rt->near_cap);
        double sw = sqrt(rt->w_near);
        for (size_t i = 0; i < (size_t)nnear * nb; i++) rt->rows_K[i] *= sw;
        for (int i = 0; i < 3 * nnear; i++) rt->rows_y[i] *= sw;
        mimic_synthesis_rows_reset(&rt->syn);
        if (nnear) r = mimic_synthesis_rows_solve(&rt->syn, rt->rows_K, rt->rows_y, nnear, err);
        rt->info.near_rows += nnear;
    }
    if (!r && rt->w_contact > 0) {
        mimic_contact_reset(&rt->contact);
        if (!nnear) mimic_synthesis_rows_reset(&rt->syn);
        memcpy(rt->cbase, rt->syn.Wt, 3 * (size_t)nb * sizeof(double));
        /* Each row weighs in smoothly with its sample's depth (row_w: 0 from
           the ramp outside, 1 at the tolerance inside), so a sample nearing
           a part never switches its row on at once between frames; the
           weights move from pass to pass, so each pass builds the normal
           matrix anew. The prior holds the correction near the last frame's.
           Rows that only hold their samples where they are, with no
           correction carried in, leave the solution as it is: no solve. */
        double carried = 0;
        cblas_dsymm(CblasRowMajor, CblasLeft, CblasUpper, nb, 3, 1.0, rt->cprior, nb, rt->cprev, 3, 0.0,
                    rt->ccenter, 3);
        for (int i = 0; i < 3 * nb; i++) carried += rt->cprev[i] * rt->ccenter[i];
        int carried_in = carried >= CONTACT_CARRIED_MIN * CONTACT_CARRIED_MIN && !rt->clip_mode;
        if (!carried_in) memset(rt->cprev, 0, 3 * (size_t)nb * sizeof(double));
        for (int i = 0; i < 3 * nb; i++) rt->ccenter[i] = rt->cbase[i] + CONTACT_KEEP * rt->cprev[i];
        if (!r) r = contact_passes(rt, nnear, carried_in, err);
        for (int i = 0; i < 3 * nb; i++) rt->cprev[i] = rt->syn.Wt[i] - rt->cbase[i];
        rt->info.contact_rows += rt->contact.nrows;
    }
    if (!r && tgt_out) mimic_mfs_eval_apply(&rt->syn.eval, rt->syn.Wt, tgt_out);
    rt->info.synthesis_s += now_s() - t1;
    return r;
}

mimic_result mimic_retarget_frame(mimic_retarget *rt, const float *src_frame, float *tgt_out,
                                  float *fit_out, mimic_error *err)
{
    mimic_result r = solve_frame(rt, src_frame, tgt_out, fit_out, tgt_out != NULL, err);
    if (r || !tgt_out || rt->analysis_only) return r;
    if (!mimic_all_finite_f(tgt_out, 3 * (size_t)rt->tgt->mesh.nv))
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "synthesis produced non-finite positions");
    return MIMIC_OK;
}

mimic_result mimic_retarget_frames(mimic_retarget *rt, int n, const float *src_frames,
                                   float *tgt_out, mimic_error *err)
{
    if (rt->analysis_only) return mimic_fail(err, MIMIC_ERR_USAGE, "retarget: analysis only");
    if (n <= 0) return MIMIC_OK;
    if (rt->sk) {   /* the skinned method: frames over two threads */
        size_t ns = 3 * (size_t)rt->src->mesh.nv, nt = 3 * (size_t)rt->tgt->mesh.nv;
        if (!mimic_all_finite_f(src_frames, (size_t)n * ns))
            return mimic_fail(err, MIMIC_ERR_INPUT, "source frame has non-finite positions");
        double t0 = now_s();
        mimic_result r = mimic_skinned_frames(rt->sk, n, src_frames, tgt_out, err);
        skinned_account(rt, n, t0);
        if (r) return r;
        if (!mimic_all_finite_f(tgt_out, (size_t)n * nt))
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "synthesis produced non-finite positions");
        return MIMIC_OK;
    }
    size_t nw = (size_t)rt->syn.nb * 3;
    if (n > rt->batch_cap) {
        double *w = mimic_realloc(rt->batch_w, (size_t)n * nw, sizeof(double));
        if (!w) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (batch of %d frames)", n);
        rt->batch_w = w;
        rt->batch_cap = n;
    }
    size_t ns = 3 * (size_t)rt->src->mesh.nv, nt = 3 * (size_t)rt->tgt->mesh.nv;
    for (int f = 0; f < n; f++) {
        mimic_result r = solve_frame(rt, src_frames + (size_t)f * ns, NULL, NULL, 1, err);
        if (r) return r;
        memcpy(rt->batch_w + (size_t)f * nw, rt->syn.Wt, nw * sizeof(double));
    }
    double t0 = now_s();
    mimic_result r = mimic_mfs_eval_apply_batch(&rt->syn.eval, n, rt->batch_w, tgt_out, err);
    rt->info.synthesis_s += now_s() - t0;
    if (r) return r;
    if (!mimic_all_finite_f(tgt_out, (size_t)n * nt))
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "synthesis produced non-finite positions");
    return MIMIC_OK;
}

void mimic_retarget_reset(mimic_retarget *rt)
{
    if (rt->sk && rt->sk->corr) mimic_correction_reset(rt->sk->corr);
    if (rt->cprev) memset(rt->cprev, 0, 3 * (size_t)rt->syn.nb * sizeof(double));
}

mimic_result mimic_retarget_poses(mimic_retarget *rt, int n, const double *globals,
                                  float *tgt_out, mimic_error *err)
{
    const mimic_character *s = rt->src;
    if (rt->analysis_only) return mimic_fail(err, MIMIC_ERR_USAGE, "retarget: analysis only");
    if (s->skel.njoints <= 0 || s->skin.nv != s->mesh.nv)
        return mimic_fail(err, MIMIC_ERR_USAGE, "retarget: poses need a source skinned by its own rig");
    if (n <= 0) return MIMIC_OK;
    size_t ng = 16 * (size_t)s->skel.njoints, ns = 3 * (size_t)s->mesh.nv, nt = 3 * (size_t)rt->tgt->mesh.nv;
    if (!mimic_all_finite_d(globals, (size_t)n * ng))
        return mimic_fail(err, MIMIC_ERR_INPUT, "a source pose has non-finite transforms");
    if (drives_by_rig(rt)) {
        double t0 = now_s();
        mimic_result r = mimic_skinned_frames_rig(rt->sk, n, globals, tgt_out, err);
        skinned_account(rt, n, t0);
        if (!r && !mimic_all_finite_f(tgt_out, (size_t)n * nt))
            r = mimic_fail(err, MIMIC_ERR_INPUT, "the source's rig gives non-finite positions");
        return r;
    }
    float *pos = malloc(sizeof(float) * ns * (size_t)n);
    if (!pos) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (%d poses)", n);
    for (int f = 0; f < n; f++) mimic_skin_positions(s, globals + (size_t)f * ng, pos + (size_t)f * ns);
    mimic_result r = mimic_retarget_frames(rt, n, pos, tgt_out, err);
    free(pos);
    return r;
}

/* The harmonic method over a whole clip with per-frame rows: each frame is
 * solved on its own (no correction carried in), then the rows' correction
 * (the solution less the frame's solution without them) is smoothed in time
 * keeping each frame's push (util/smooth_peaks.h: SMOOTH_GOAL of it along
 * itself at its contact rows), so a contact grows in and fades out over
 * about rt->smooth_s instead of from one frame to the next. Holds three
 * nb×3 solutions a frame (and the smoother two more), less than the clip's
 * target vertices once they are over 6 nb. */
static mimic_result smoothed_clip(mimic_retarget *rt, const mimic_anim *src, mimic_progress_fn progress,
                                  void *user, mimic_anim *out, mimic_error *err)
{
    int nf = src->frames, nb = rt->syn.nb;
    double fps = src->fps > 0 ? src->fps : MIMIC_DEFAULT_FPS;
    size_t d = 3 * (size_t)nb, ns = 3 * (size_t)src->nv, nt = 3 * (size_t)out->nv;
    double *base = mimic_calloc((size_t)nf * d, sizeof(double));
    double *corr = mimic_calloc((size_t)nf * d, sizeof(double));
    mimic_contact_log log = {0};
    mimic_result r = mimic_contact_log_init(&log, &rt->contact, nf, err);
    if (!r && (!base || !corr)) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (%d frames)", nf);
    rt->clip_mode = 1;
    for (int k = 0; k < nf && !r; k++) {
        r = solve_frame(rt, src->pos + k * ns, NULL, NULL, 1, err);
        if (r) break;
        memcpy(base + k * d, rt->wpre, d * sizeof(double));
        for (size_t i = 0; i < d; i++) corr[k * d + i] = rt->syn.Wt[i] - rt->wpre[i];
        r = mimic_contact_log_add(&log, !(rt->w_contact > 0), err);
        if (progress) progress("retarget", k + 1, nf, user);
    }
    rt->clip_mode = 0;
    double t0 = now_s();
    if (!r) r = mimic_smooth_keep_peaks(nf, (int)d, corr, rt->smooth_s * fps, SMOOTH_GOAL,
                                        mimic_contact_log_metric, &log, SMOOTH_RAISES, err);
    for (size_t i = 0; i < (size_t)nf * d && !r; i++) base[i] += corr[i];
    for (int k = 0; k < nf && !r; k += 16) {
        int n = nf - k < 16 ? nf - k : 16;
        r = mimic_mfs_eval_apply_batch(&rt->syn.eval, n, base + k * d, out->pos + k * nt, err);
    }
    rt->info.synthesis_s += now_s() - t0;
    rt->info.context_smooth_s = rt->smooth_s;
    if (!r && !mimic_all_finite_f(out->pos, (size_t)nf * nt))
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "synthesis produced non-finite positions");
    free(base);
    free(corr);
    mimic_contact_log_free(&log);
    return r;
}

mimic_result mimic_retarget_anim(mimic_retarget *rt, const mimic_anim *src, int batch,
                                 mimic_progress_fn progress, void *user, mimic_anim *out,
                                 mimic_error *err)
{
    memset(out, 0, sizeof *out);
    if (src->nv != rt->src->mesh.nv)
        return mimic_fail(err, MIMIC_ERR_USAGE, "retarget: %d vertices a frame, the source has %d",
                          src->nv, rt->src->mesh.nv);
    mimic_result r = mimic_anim_alloc(out, src->frames, rt->tgt->mesh.nv, err);
    if (r) return r;
    out->fps = src->fps;
    memcpy(out->name, src->name, sizeof out->name);
    /* 16: the target vertices of a batch are one matrix product. */
    if (batch <= 0) batch = 16;
    mimic_retarget_reset(rt);   /* a clip starts without a contact carried in */
    rt->info.context_smooth_s = 0;
    size_t ns = 3 * (size_t)src->nv, nt = 3 * (size_t)out->nv, ng = 16 * (size_t)src->njoints;
    /* A source skinned by its own rig, baked from a clip: its transforms
     * drive the skinned method (mimic_retarget_poses). */
    int rig = drives_by_rig(rt) && src->globals && src->njoints == rt->src->skel.njoints;
    if (!rt->sk && rt->wpre && rt->smooth_s > 0 && src->frames >= 4) {
        r = smoothed_clip(rt, src, progress, user, out, err);
        if (r) mimic_anim_free(out);
        return r;
    }
    /* The skinned method's contact response over the whole clip at once,
       after its skinned frames (which then run without it, threaded). */
    mimic_correction *corr = rt->sk && rt->smooth_s > 0 && src->frames >= 4 ? rt->sk->corr : NULL;
    if (corr) rt->sk->corr = NULL;
    for (int k = 0; k < src->frames && !r; k += batch) {
        int n = src->frames - k < batch ? src->frames - k : batch;
        if (rig)
            r = mimic_retarget_poses(rt, n, src->globals + k * ng, out->pos + k * nt, err);
        else
            r = batch == 1 ? mimic_retarget_frame(rt, src->pos + k * ns, out->pos + k * nt, NULL, err)
                           : mimic_retarget_frames(rt, n, src->pos + k * ns, out->pos + k * nt, err);
        if (!r && progress) progress("retarget", k + n, src->frames, user);
    }
    if (corr) {
        rt->sk->corr = corr;
        double t0 = now_s(), fps = src->fps > 0 ? src->fps : MIMIC_DEFAULT_FPS;
        if (!r) r = mimic_correction_clip(corr, out->frames, out->pos, rt->smooth_s * fps, SMOOTH_GOAL,
                                                SMOOTH_RAISES, err);
        rt->info.synthesis_s += now_s() - t0;
        rt->info.contact_rows = corr->rows;
        rt->info.context_smooth_s = rt->smooth_s;
    }
    if (r) mimic_anim_free(out);
    return r;
}

void mimic_retarget_destroy(mimic_retarget *rt)
{
    if (!rt) return;
    if (rt->sk) mimic_skinned_free(rt->sk);
    free(rt->sk);
    free(rt->calib[0]);
    free(rt->calib[1]);
    mimic_harmonic_basis_free(&rt->basis[0]);
    mimic_harmonic_basis_free(&rt->basis[1]);
    mimic_analysis_free(&rt->an);
    mimic_synthesis_free(&rt->syn);
    if (rt->fit_ready) mimic_mfs_eval_free(&rt->fit);
    mimic_context_graph_free(&rt->cg);
    mimic_contact_free(&rt->contact);
    free(rt->rows_K);
    free(rt->rows_y);
    free(rt->cbase);
    free(rt->cprev);
    free(rt->ccenter);
    free(rt->cprior);
    free(rt->crhs[0]);
    free(rt->crhs[1]);
    free(rt->batch_w);
    free(rt->wpre);
    free(rt->W);
    free(rt->G);
    free(rt->fp);
    free(rt);
}
