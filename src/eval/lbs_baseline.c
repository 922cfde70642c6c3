/* Linear blend skinning baseline with transferred weights; see lbs_baseline.h. */
#include "eval/lbs_baseline.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

/* Influences kept per target vertex after the transfer (the source's own
 * rigs use at most 4; interpolation over a triangle can give up to 12). */
#define LBS_MAX_INFLUENCES 8

void mimic_lbs_baseline_free(mimic_lbs_baseline *b)
{
    free(b->tjoint_src);
    mimic_skin_free(&b->skin);
    free(b->sg);
    free(b->tm);
    free(b->pt);
    memset(b, 0, sizeof *b);
}

static const char *mapped(const char *const *map, int pairs, const char *name)
{
    for (int k = 0; map && k < pairs; k++)
        if (!strcmp(map[2 * k], name)) return map[2 * k + 1];
    return name;
}

mimic_result mimic_lbs_baseline_build(mimic_lbs_baseline *b, const mimic_character *src,
                                      const mimic_character *tgt, const mimic_nicp *reg,
                                      const char *const *joint_map, int pairs,
                                      mimic_error *err)
{
    memset(b, 0, sizeof *b);
    int ms = src->skel.njoints, mt = tgt->skel.njoints, nv = tgt->mesh.nv;
    if (!ms || src->skin.nv != src->mesh.nv)
        return mimic_fail(err, MIMIC_ERR_INPUT, "the LBS baseline needs a rigged source");
    if (!mt) return mimic_fail(err, MIMIC_ERR_INPUT, "the LBS baseline needs target joints");
    if (reg->nv != src->mesh.nv) return mimic_fail(err, MIMIC_ERR_USAGE, "registration of another source");
    b->src = src;
    b->tgt = tgt;
    int *s2t = mimic_calloc((size_t)ms, sizeof(int));
    double *acc = mimic_calloc((size_t)mt, sizeof(double));
    b->tjoint_src = mimic_calloc((size_t)mt, sizeof(int));
    b->sg = mimic_calloc((size_t)ms * 16, sizeof(double));
    b->tm = mimic_calloc((size_t)mt * 16, sizeof(double));
    b->pt = mimic_calloc((size_t)mt * 3, sizeof(double));
    b->skin.nv = nv;
    b->skin.start = mimic_calloc((size_t)nv + 1, sizeof(int));
    b->skin.joint = mimic_calloc((size_t)nv * LBS_MAX_INFLUENCES + 1, sizeof(int));
    b->skin.weight = mimic_calloc((size_t)nv * LBS_MAX_INFLUENCES + 1, sizeof(float));
    mimic_bvh bvh = {0};
    mimic_result r = MIMIC_OK;
    if (!s2t || !acc || !b->tjoint_src || !b->sg || !b->tm || !b->pt || !b->skin.start ||
        !b->skin.joint || !b->skin.weight) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    int matched = 0;
    for (int j = 0; j < mt; j++) b->tjoint_src[j] = -1;
    for (int j = 0; j < ms; j++) {
        s2t[j] = mimic_skeleton_find(&tgt->skel, mapped(joint_map, pairs, src->skel.joints[j].name));
        if (s2t[j] >= 0 && b->tjoint_src[s2t[j]] < 0) {
            b->tjoint_src[s2t[j]] = j;
            matched++;
        }
    }
    if (!matched) {
        r = mimic_fail(err, MIMIC_ERR_INPUT, "no source joint matches a target joint");
        goto done;
    }
    /* Parents precede children, so one pass resolves unmatched joints to
     * their nearest matched ancestor. */
    for (int j = 0; j < ms; j++)
        if (s2t[j] < 0) s2t[j] = src->skel.joints[j].parent >= 0 ? s2t[src->skel.joints[j].parent] : -1;
    if ((r = mimic_bvh_build(&bvh, reg->pos, reg->nv, reg->tri, reg->ntri, err))) goto done;
    int n = 0;
    for (int i = 0; i < nv; i++) {
        b->skin.start[i] = n;
        int tri;
        double bary[3];
        memset(acc, 0, (size_t)mt * sizeof(double));
        if (mimic_bvh_closest(&bvh, tgt->mesh.v + 3 * (size_t)i, 0, NULL, &tri, bary, NULL)) {
            for (int c = 0; c < 3; c++) {
                int sv = reg->tri[3 * tri + c];
                for (int k = src->skin.start[sv]; k < src->skin.start[sv + 1]; k++) {
                    int tj = s2t[src->skin.joint[k]];
                    acc[tj >= 0 ? tj : 0] += bary[c] * src->skin.weight[k];
                }
            }
        }
        double total = 0;
        int first = n;
        for (int s = 0; s < LBS_MAX_INFLUENCES; s++) {
            int best = -1;
            for (int j = 0; j < mt; j++)
                if (acc[j] > 0 && (best < 0 || acc[j] > acc[best])) best = j;
            if (best < 0) break;
            b->skin.joint[n] = best;
            b->skin.weight[n] = (float)acc[best];
            total += acc[best];
            acc[best] = 0;
            n++;
        }
        if (total > 0)
            for (int k = first; k < n; k++) b->skin.weight[k] = (float)(b->skin.weight[k] / total);
        else {  /* no source weights reached it: the target root */
            b->skin.joint[n] = 0;
            b->skin.weight[n++] = 1;
        }
    }
    b->skin.start[nv] = n;
    double hs = mimic_height(src->mesh.v, src->mesh.nv, src->up);
    double ht = mimic_height(tgt->mesh.v, tgt->mesh.nv, tgt->up);
    b->height_ratio = hs > 0 ? ht / hs : 1;
done:
    mimic_bvh_free(&bvh);
    free(s2t);
    free(acc);
    if (r) mimic_lbs_baseline_free(b);
    return r;
}

static double dist3(const double *a, const double *c)
{
    return sqrt((a[0] - c[0]) * (a[0] - c[0]) + (a[1] - c[1]) * (a[1] - c[1]) + (a[2] - c[2]) * (a[2] - c[2]));
}

void mimic_lbs_baseline_frame(mimic_lbs_baseline *b, const mimic_clip *clip, double t,
                              float *out, double *joints)
{
    const mimic_skeleton *ss = &b->src->skel, *ts = &b->tgt->skel;
    int mt = ts->njoints;
    mimic_pose_globals(ss, clip, t, b->sg);
    for (int j = 0; j < mt; j++) {
        const double *jt = ts->joints[j].pos;
        double *M = b->tm + 16 * j, *p = b->pt + 3 * j;
        int sj = b->tjoint_src[j], par = ts->joints[j].parent;
        int anc = par;
        while (anc >= 0 && b->tjoint_src[anc] < 0) anc = ts->joints[anc].parent;
        if (sj < 0) {
            /* rigid with its parent (identity for an unmatched root) */
            if (par >= 0) memcpy(M, b->tm + 16 * par, 16 * sizeof(double));
            else mimic_mat4_identity(M);
            mimic_mat4_apply(M, jt, p);
            continue;
        }
        const double *G = b->sg + 16 * sj;
        double R[16];   /* the source's skinning matrix: the bake's G · inv_bind */
        mimic_mat4_mul(R, G, ss->joints[sj].inv_bind);
        double ps[3] = {G[3], G[7], G[11]};
        if (anc < 0) {
            for (int d = 0; d < 3; d++) p[d] = jt[d] + (ps[d] - ss->joints[sj].pos[d]) * b->height_ratio;
        } else {
            int sa = b->tjoint_src[anc];
            const double *Ga = b->sg + 16 * sa;
            double pa[3] = {Ga[3], Ga[7], Ga[11]};
            double ls = dist3(ss->joints[sj].pos, ss->joints[sa].pos);
            double lt = dist3(jt, ts->joints[anc].pos);
            const double *pta = b->pt + 3 * anc;
            if (ls > 0) {
                for (int d = 0; d < 3; d++) p[d] = pta[d] + (ps[d] - pa[d]) * (lt / ls);
            } else {    /* coincident source joints: the ancestor's rotation carries the bone */
                const double *Ma = b->tm + 16 * anc;
                for (int d = 0; d < 3; d++)
                    p[d] = pta[d] + Ma[4 * d] * (jt[0] - ts->joints[anc].pos[0]) +
                           Ma[4 * d + 1] * (jt[1] - ts->joints[anc].pos[1]) +
                           Ma[4 * d + 2] * (jt[2] - ts->joints[anc].pos[2]);
            }
        }
        /* M = T(p) · R · T(−Jt): the rotation block of R, translation p − R Jt */
        memset(M, 0, 16 * sizeof(double));
        for (int r = 0; r < 3; r++) {
            for (int c = 0; c < 3; c++) M[4 * r + c] = R[4 * r + c];
            M[4 * r + 3] = p[r] - (R[4 * r] * jt[0] + R[4 * r + 1] * jt[1] + R[4 * r + 2] * jt[2]);
        }
        M[15] = 1;
    }
    const double *v = b->tgt->mesh.v;
    for (int i = 0; i < b->skin.nv; i++) {
        double o[3] = {0, 0, 0};
        for (int k = b->skin.start[i]; k < b->skin.start[i + 1]; k++) {
            const double *M = b->tm + 16 * b->skin.joint[k];
            double w = b->skin.weight[k], q[3];
            mimic_mat4_apply(M, v + 3 * (size_t)i, q);
            for (int d = 0; d < 3; d++) o[d] += w * q[d];
        }
        for (int d = 0; d < 3; d++) out[3 * (size_t)i + d] = (float)o[d];
    }
    if (joints) memcpy(joints, b->pt, 3 * (size_t)mt * sizeof(double));
}
