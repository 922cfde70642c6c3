/* The skinned retargeting method; see skinned.h. */
#include "rig/skinned.h"

#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "rig/auto_skin.h"
#include "rig/skin_refine.h"
#include "rig/skin_trust.h"
#include "util/util.h"

#define PIVOT 0.01   /* a helper within 1% of the mesh diagonal of its parent is a pivot */

mimic_result mimic_skin_bones(const mimic_mesh *m, const double *verts, const mimic_skeleton *s,
                              int threads, mimic_skeleton *out_skel, unsigned char *deforming,
                              mimic_error *err)
{
    int n = s->njoints;
    out_skel->njoints = n;
    out_skel->joints = mimic_calloc((size_t)n + 1, sizeof(mimic_joint));
    if (!out_skel->joints) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    memcpy(out_skel->joints, s->joints, (size_t)n * sizeof(mimic_joint));
    int marked = 0;
    for (int j = 0; j < n; j++) marked |= s->joints[j].no_deform;
    if (!marked) {
        mimic_mesh posed = *m;   /* the same mesh at `verts` */
        if (verts) posed.v = (double *)verts;
        mimic_result r = mimic_inside_joints(&posed, s, threads, deforming, err);
        if (r) mimic_skeleton_free(out_skel);
        return r;
    }
    /* The file says which joints are helpers: they take no weight, and no
     * bone runs into one that has children (an IK link from the spine to the
     * hand would hand the arm to the spine); a helper leaf still ends its
     * parent's bone (a hand joint ending the forearm). A helper pivot on its
     * parent (snoutx10k's weightless hip joints on the hips) keeps its link,
     * so the hips bridge to the thighs: cut, the waist above each hip went
     * to the thigh (weight 0.97 where the artist binds 1.00 to the hips)
     * and moved with the leg, up to 24% of the height in the strafes. */
    const double *P = verts ? verts : m->v;
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++) {
            if (P[3 * i + k] < lo[k]) lo[k] = P[3 * i + k];
            if (P[3 * i + k] > hi[k]) hi[k] = P[3 * i + k];
        }
    double diag2 = 0;
    for (int k = 0; k < 3; k++) diag2 += m->nv > 0 ? (hi[k] - lo[k]) * (hi[k] - lo[k]) : 0;
    for (int j = 0; j < n; j++) {
        int leaf = 1, q = s->joints[j].parent;
        for (int c = 0; c < n && leaf; c++) leaf = s->joints[c].parent != j;
        deforming[j] = !s->joints[j].no_deform;
        double d2 = 0;
        for (int k = 0; q >= 0 && k < 3; k++)
            d2 += (s->joints[j].pos[k] - s->joints[q].pos[k]) * (s->joints[j].pos[k] - s->joints[q].pos[k]);
        int pivot = q >= 0 && d2 <= PIVOT * PIVOT * diag2;
        if (s->joints[j].no_deform && !leaf && !pivot) out_skel->joints[j].parent = -1;
    }
    return MIMIC_OK;
}

void mimic_skinned_free(mimic_skinned *sk)
{
    mimic_skin_free(&sk->own[0]);
    mimic_skin_free(&sk->own[1]);
    for (int l = 1; l >= 0; l--) {   /* lane 1 shares lane 0's fit */
        mimic_skin_fit_free(&sk->lane[l].fit);
        mimic_pose_transfer_free(&sk->lane[l].pt);
        free(sk->lane[l].Ms);
        free(sk->lane[l].Mt);
    }
    free(sk->row);
    free(sk->copy);
    free(sk->rstart);
    free(sk->rjoint);
    free(sk->rpos);
    free(sk->rweight);
    free(sk->calib_t);
    if (sk->corr) mimic_correction_free(sk->corr);
    free(sk->corr);
    memset(sk, 0, sizeof *sk);
}

mimic_result mimic_retarget_auto_weights(const mimic_character *c, int threads, mimic_skin *out,
                                         mimic_error *err)
{
    memset(out, 0, sizeof *out);
    if (c->skin.nv == c->mesh.nv && c->skin.start)
        return mimic_fail(err, MIMIC_ERR_USAGE, "has a skin of its own");
    if (!c->skel.njoints) return mimic_fail(err, MIMIC_ERR_USAGE, "has no joints");
    mimic_skeleton bones = {0};
    unsigned char *def = mimic_calloc((size_t)c->skel.njoints, 1);
    if (!def) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (threads <= 0) threads = MIMIC_DEFAULT_THREADS;
    mimic_result r = mimic_skin_bones(&c->mesh, NULL, &c->skel, threads, &bones, def, err);
    mimic_auto_skin_options ao = {.threads = threads};
    if (!r) r = mimic_auto_skin(&c->mesh, NULL, &bones, NULL, def, &ao, out, err);
    mimic_skeleton_free(&bones);
    free(def);
    return r;
}

static mimic_result skin_copy(mimic_skin *dst, const mimic_skin *src, mimic_error *err)
{
    size_t ne = (size_t)src->start[src->nv];
    dst->nv = src->nv;
    dst->start = mimic_calloc((size_t)src->nv + 1, sizeof(int));
    dst->joint = mimic_calloc(ne, sizeof(int));
    dst->weight = mimic_calloc(ne, sizeof(float));
    if (!dst->start || !dst->joint || !dst->weight) {
        mimic_skin_free(dst);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    memcpy(dst->start, src->start, ((size_t)src->nv + 1) * sizeof(int));
    memcpy(dst->joint, src->joint, ne * sizeof(int));
    memcpy(dst->weight, src->weight, ne * sizeof(float));
    return MIMIC_OK;
}

/* The side's rig weights, or automatic ones: given (`given`, a copy, as the
 * source's may be refitted) or computed from its joints. */
static mimic_result side_skin(mimic_skinned *sk, int s, const mimic_character *c,
                              const mimic_skin *given, int threads, int *automatic,
                              mimic_error *err)
{
    *automatic = 0;
    if (c->skin.nv == c->mesh.nv && c->skin.start) {
        sk->skin[s] = &c->skin;
        return MIMIC_OK;
    }
    mimic_result r;
    if (given) {
        int ok = given->nv == c->mesh.nv && given->start;
        for (int i = 0; ok && i < given->start[given->nv]; i++)
            ok = given->joint[i] >= 0 && given->joint[i] < c->skel.njoints;
        if (!ok)
            return mimic_fail(err, MIMIC_ERR_USAGE, "the given %s weights do not fit its mesh and joints",
                              s ? "target" : "source");
        r = skin_copy(&sk->own[s], given, err);
    } else {
        r = mimic_retarget_auto_weights(c, threads, &sk->own[s], err);
    }
    if (r) return r;
    sk->skin[s] = &sk->own[s];
    *automatic = 1;
    return MIMIC_OK;
}

/* The target's rows: one per welded vertex, unless its raw copies carry
 * different weights (each distinct list gets a row of its own). */
static mimic_result target_rows(mimic_skinned *sk, mimic_error *err)
{
    const mimic_mesh *m = &sk->tgt->mesh;
    const mimic_skin *w = sk->skin[1];
    int *first = mimic_calloc((size_t)m->nwelded + 1, sizeof(int));
    sk->row = mimic_calloc((size_t)m->nv + 1, sizeof(int));
    sk->copy = mimic_calloc(2 * (size_t)m->nv + 1, sizeof(int));
    if (!first || !sk->row || !sk->copy) {
        free(first);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int i = 0; i < m->nwelded; i++) first[i] = -1;
    for (int i = 0; i < m->nv; i++) {
        int f = first[m->weld[i]], same = f >= 0;
        if (same) {
            int a = w->start[f], b = w->start[i], n = w->start[f + 1] - a;
            same = n == w->start[i + 1] - b;
            for (int e = 0; same && e < n; e++)
                same = w->joint[a + e] == w->joint[b + e] && w->weight[a + e] == w->weight[b + e];
        }
        if (same) {
            sk->copy[2 * sk->ncopy] = i;
            sk->copy[2 * sk->ncopy++ + 1] = f;
        } else {
            if (f < 0) first[m->weld[i]] = i;
            sk->row[sk->nrow++] = i;
        }
    }
    free(first);
    /* The rows packed in their order, read straight through per frame. */
    size_t ne = 0;
    for (int r = 0; r < sk->nrow; r++) ne += (size_t)(w->start[sk->row[r] + 1] - w->start[sk->row[r]]);
    sk->rstart = mimic_calloc((size_t)sk->nrow + 1, sizeof(int));
    sk->rjoint = mimic_calloc(ne + 1, sizeof(int));
    sk->rpos = mimic_calloc(3 * (size_t)sk->nrow + 1, sizeof(double));
    sk->rweight = mimic_calloc(ne + 1, sizeof(double));
    if (!sk->rstart || !sk->rjoint || !sk->rpos || !sk->rweight)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int r = 0, e = 0; r < sk->nrow; r++) {
        int i = sk->row[r];
        memcpy(sk->rpos + 3 * (size_t)r, m->v + 3 * (size_t)i, 3 * sizeof(double));
        for (int q = w->start[i]; q < w->start[i + 1]; q++, e++) {
            sk->rjoint[e] = w->joint[q];
            sk->rweight[e] = w->weight[q];
        }
        sk->rstart[r + 1] = e;
    }
    return MIMIC_OK;
}

/* Linear blend skinning of the target's rows [lo, hi), as mimic_lbs
 * (vertices with weights summing below 1 keep the rest of their position). */
static void skin_rows(const mimic_skinned *sk, const double *M, float *out, int lo, int hi)
{
    for (int r = lo; r < hi; r++) {
        const double *p = sk->rpos + 3 * (size_t)r;
        double x = 0, y = 0, z = 0, ws = 0;   /* per influence: 12 products, in registers */
        for (int e = sk->rstart[r]; e < sk->rstart[r + 1]; e++) {
            const double *T = M + 16 * (size_t)sk->rjoint[e];
            double w = sk->rweight[e];
            ws += w;
            x += w * (T[0] * p[0] + T[1] * p[1] + T[2] * p[2] + T[3]);
            y += w * (T[4] * p[0] + T[5] * p[1] + T[6] * p[2] + T[7]);
            z += w * (T[8] * p[0] + T[9] * p[1] + T[10] * p[2] + T[11]);
        }
        float *o = out + 3 * (size_t)sk->row[r];
        double rest = ws > 0 ? 1 - ws : 1;
        o[0] = (float)(x + rest * p[0]);
        o[1] = (float)(y + rest * p[1]);
        o[2] = (float)(z + rest * p[2]);
    }
}

typedef struct rows_job {
    const mimic_skinned *sk;
    const double *M;
    float *out;
    int lo, hi;
} rows_job;

static void *rows_run(void *arg)
{
    rows_job *j = arg;
    skin_rows(j->sk, j->M, j->out, j->lo, j->hi);
    return NULL;
}

/* Below this many rows a second thread costs more than it saves. */
#define SPLIT_ROWS 32768

/* The target skinned by M (target joints ×16) into out (raw nv×3); split:
 * over two threads when it has rows enough. */
static void skin_target(const mimic_skinned *sk, const double *M, float *out, int split)
{
    if (split && sk->nrow >= SPLIT_ROWS) {
        int h = sk->nrow / 2;
        rows_job job = {sk, M, out, h, sk->nrow};
        pthread_t tid;
        int started = pthread_create(&tid, NULL, rows_run, &job) == 0;
        skin_rows(sk, M, out, 0, h);
        if (started) pthread_join(tid, NULL);
        else skin_rows(sk, M, out, h, sk->nrow);
    } else {
        skin_rows(sk, M, out, 0, sk->nrow);
    }
    for (int c = 0; c < sk->ncopy; c++)
        memcpy(out + 3 * (size_t)sk->copy[2 * c], out + 3 * (size_t)sk->copy[2 * c + 1], 3 * sizeof(float));
}

/* Height of p along the character's up direction (its sign included). */
static double up_coord(const double *p, mimic_up up) { return mimic_up_sign(up) * p[mimic_up_axis(up)]; }

mimic_result mimic_skinned_create(mimic_skinned *sk, const mimic_character *src,
                                  const mimic_character *tgt, const int *match,
                                  const mimic_retarget_options *o, mimic_retarget_info *info,
                                  mimic_error *err)
{
    int threads = o->threads > 0 ? o->threads : MIMIC_DEFAULT_THREADS;
    memset(sk, 0, sizeof *sk);
    sk->src = src;
    sk->tgt = tgt;
    int ms = src->skel.njoints, mt = tgt->skel.njoints;
    double *sj = mimic_calloc(3 * (size_t)ms, sizeof(double)), *tj = mimic_calloc(3 * (size_t)mt, sizeof(double));
    sk->nlanes = threads >= 2 ? 2 : 1;
    int lanes_ok = 1;
    for (int l = 0; l < sk->nlanes; l++) {
        sk->lane[l].Ms = mimic_calloc(16 * (size_t)ms, sizeof(double));
        sk->lane[l].Mt = mimic_calloc(16 * (size_t)mt, sizeof(double));
        lanes_ok = lanes_ok && sk->lane[l].Ms && sk->lane[l].Mt;
    }
    sk->calib_t = mimic_calloc(3 * (size_t)tgt->mesh.nv, sizeof(double));
    mimic_result r = MIMIC_OK;
    if (!sj || !tj || !lanes_ok || !sk->calib_t) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r) r = side_skin(sk, 0, src, o->source_weights, threads, &info->source_auto_skin, err);
    if (!r) r = side_skin(sk, 1, tgt, o->target_weights, threads, &info->target_auto_skin, err);
    const mimic_anim *mo = o->source_motion;
    if (!r && info->source_auto_skin && mo && mo->nv == src->mesh.nv && mo->frames >= 2 &&
        o->refine_iterations >= 0) {
        r = mimic_skin_refine(&sk->own[0], &src->mesh, &src->skel, mo->pos, mo->frames,
                              o->refine_iterations ? o->refine_iterations : MIMIC_DEFAULT_REFINE_ITERATIONS, err);
        info->source_refined = !r;
    }
    double *trust = NULL;
    if (!r && info->source_auto_skin && mo && mo->nv == src->mesh.nv && mo->frames >= 2) {
        if (!(trust = mimic_calloc((size_t)src->mesh.nv, sizeof(double))))
            r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        else
            r = mimic_skin_trust(&src->mesh, sk->skin[0], &src->skel, mo->pos, mo->frames, trust, err);
    }
    if (!r) r = mimic_skin_fit_prepare_trusted(&sk->lane[0].fit, &src->mesh, NULL, sk->skin[0], &src->skel, trust, err);
    free(trust);
    if (!r && info->source_auto_skin) {   /* the weights are estimates */
        sk->lane[0].fit.steady = MIMIC_SKIN_FIT_STEADY;
        sk->lane[0].fit.bone = MIMIC_SKIN_FIT_BONE;
    }
    if (!r && sk->nlanes > 1) r = mimic_skin_fit_share(&sk->lane[1].fit, &sk->lane[0].fit, err);
    if (!r) r = target_rows(sk, err);
    if (r) goto done;
    for (int j = 0; j < ms; j++) memcpy(sj + 3 * j, src->skel.joints[j].pos, 3 * sizeof(double));
    for (int j = 0; j < mt; j++) memcpy(tj + 3 * j, tgt->skel.joints[j].pos, 3 * sizeof(double));
    /* The source's frame turned to the target's up axis. */
    double C[9];
    for (int k = 0; k < 3; k++) {
        double e[3] = {k == 0, k == 1, k == 2};
        mimic_reorient_d(e, 1, src->up, tgt->up);
        for (int q = 0; q < 3; q++) C[3 * q + k] = e[q];
    }
    /* The root's displacement scales with the legs: the root joints' heights
     * above the lowest matched joint (the feet) of each skeleton. Joints,
     * not vertices: one rig on two bodies moves its root alike (a floor
     * from the vertices made snoutx10k → mrfixit 0.053% from the exact
     * answer instead of 0.014%). */
    int sr = -1, tr = -1;
    double sfl = INFINITY, tfl = INFINITY;
    for (int j = 0; j < ms; j++) {
        if (match[j] < 0) continue;
        if (sr < 0) sr = j, tr = match[j];
        sfl = fmin(sfl, up_coord(sj + 3 * j, src->up));
        tfl = fmin(tfl, up_coord(tj + 3 * match[j], tgt->up));
    }
    double hs = sr >= 0 ? up_coord(sj + 3 * sr, src->up) - sfl : 0;
    double ht = tr >= 0 ? up_coord(tj + 3 * tr, tgt->up) - tfl : 0;
    double scale = hs > 0 && ht > 0 ? ht / hs : 1;
    /* One transfer per lane: it keeps a frame's scratch. */
    for (int l = 0; l < sk->nlanes; l++) {
        if ((r = mimic_pose_transfer_prepare(&sk->lane[l].pt, &src->skel, sj, &tgt->skel, tj, match, C, scale, err)))
            goto done;
        sk->lane[l].pt.swing = info->source_auto_skin;
    }
    mimic_skinned_lane *L = &sk->lane[0];
    info->pose_disagreement_deg = L->pt.max_disagreement_deg;
    info->pose_aligned_deg = L->pt.aligned_disagreement_deg;
    /* The target's calibration pose: its rest re-posed onto the source's
     * (the transfer of the source's rest). */
    for (int j = 0; j < ms; j++)
        for (int q = 0; q < 16; q++) L->Ms[16 * j + q] = q % 5 == 0;
    mimic_pose_transfer_apply(&L->pt, L->Ms, L->Mt);
    float *tmp = mimic_calloc(3 * (size_t)tgt->mesh.nv, sizeof(float));
    if (!tmp) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    skin_target(sk, L->Mt, tmp, 1);
    for (size_t i = 0; i < 3 * (size_t)tgt->mesh.nv; i++) sk->calib_t[i] = tmp[i];
    free(tmp);
    if (o->contact && !o->no_context && !(o->w_contact < 0)) {
        if (!(sk->corr = calloc(1, sizeof *sk->corr))) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        else if ((r = mimic_correction_prepare(sk->corr, tgt, o->w_contact, 0, threads, err))) {
            free(sk->corr);
            sk->corr = NULL;
        }
    }
done:
    free(sj);
    free(tj);
    if (r) mimic_skinned_free(sk);
    return r;
}

/* One source frame on one lane (fit, transfer, skinning; no contact). */
static void lane_frame(mimic_skinned *sk, mimic_skinned_lane *L, const float *src_frame, float *tgt_out,
                       float *fit_out, int split)
{
    mimic_skin_fit_frame(&L->fit, src_frame, L->Ms);
    if (fit_out) mimic_lbs(sk->src->mesh.v, sk->src->mesh.nv, sk->skin[0], L->Ms, fit_out);
    if (!tgt_out) return;
    mimic_pose_transfer_apply(&L->pt, L->Ms, L->Mt);
    skin_target(sk, L->Mt, tgt_out, split);
}

mimic_result mimic_skinned_frame(mimic_skinned *sk, const float *src_frame, float *tgt_out,
                                 float *fit_out, mimic_error *err)
{
    lane_frame(sk, &sk->lane[0], src_frame, tgt_out, fit_out, sk->nlanes > 1);
    return tgt_out && sk->corr ? mimic_correction_frame(sk->corr, tgt_out, err) : MIMIC_OK;
}

mimic_result mimic_skinned_frames_rig(mimic_skinned *sk, int n, const double *globals, float *tgt_out,
                                      mimic_error *err)
{
    const mimic_skeleton *s = &sk->src->skel;
    size_t nt = 3 * (size_t)sk->tgt->mesh.nv;
    mimic_skinned_lane *L = &sk->lane[0];
    for (int f = 0; f < n; f++) {
        const double *g = globals + (size_t)f * 16 * (size_t)s->njoints;
        for (int j = 0; j < s->njoints; j++) mimic_mat4_mul(L->Ms + 16 * j, g + 16 * j, s->joints[j].inv_bind);
        mimic_pose_transfer_apply(&L->pt, L->Ms, L->Mt);
        skin_target(sk, L->Mt, tgt_out + (size_t)f * nt, sk->nlanes > 1);
        if (sk->corr) {
            mimic_result r = mimic_correction_frame(sk->corr, tgt_out + (size_t)f * nt, err);
            if (r) return r;
        }
    }
    return MIMIC_OK;
}

typedef struct frames_job {
    mimic_skinned *sk;
    mimic_skinned_lane *lane;
    int n;
    const float *src;
    float *out;
} frames_job;

static void *frames_run(void *arg)
{
    frames_job *j = arg;
    size_t ns = 3 * (size_t)j->sk->src->mesh.nv, nt = 3 * (size_t)j->sk->tgt->mesh.nv;
    for (int f = 0; f < j->n; f++) lane_frame(j->sk, j->lane, j->src + (size_t)f * ns, j->out + (size_t)f * nt, NULL, 0);
    return NULL;
}

mimic_result mimic_skinned_frames(mimic_skinned *sk, int n, const float *src_frames, float *tgt_out,
                                  mimic_error *err)
{
    size_t ns = 3 * (size_t)sk->src->mesh.nv, nt = 3 * (size_t)sk->tgt->mesh.nv;
    /* The contact response carries state from frame to frame: in order. */
    if (sk->corr || sk->nlanes < 2 || n < 2) {
        for (int f = 0; f < n; f++) {
            mimic_result r = mimic_skinned_frame(sk, src_frames + (size_t)f * ns, tgt_out + (size_t)f * nt, NULL, err);
            if (r) return r;
        }
        return MIMIC_OK;
    }
    /* Frames are independent: the second half on a second thread. */
    int h = n / 2;
    frames_job jobs[2] = {{sk, &sk->lane[0], h, src_frames, tgt_out},
                          {sk, &sk->lane[1], n - h, src_frames + (size_t)h * ns, tgt_out + (size_t)h * nt}};
    pthread_t tid;
    int started = pthread_create(&tid, NULL, frames_run, &jobs[1]) == 0;
    frames_run(&jobs[0]);
    if (started) pthread_join(tid, NULL);
    else frames_run(&jobs[1]);
    return MIMIC_OK;
}
