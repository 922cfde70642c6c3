/* Skeletal poses from keyframe tracks (lerp / slerp), linear blend skinning,
 * baking clips to vertex animations, height. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

/* Decomposes an affine matrix without shear into translation, rotation
 * quaternion (x y z w) and scale. */
static void decompose(const double m[16], double t[3], double q[4], double s[3])
{
    double r[9];
    for (int i = 0; i < 3; i++) t[i] = m[4 * i + 3];
    for (int j = 0; j < 3; j++) {
        s[j] = sqrt(m[j] * m[j] + m[4 + j] * m[4 + j] + m[8 + j] * m[8 + j]);
        for (int i = 0; i < 3; i++) r[3 * i + j] = s[j] > 0 ? m[4 * i + j] / s[j] : (i == j);
    }
    double det = r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) +
                 r[2] * (r[3] * r[7] - r[4] * r[6]);
    if (det < 0) { /* a mirror: put it in the scale */
        s[0] = -s[0];
        for (int i = 0; i < 3; i++) r[3 * i] = -r[3 * i];
    }
    double tr = r[0] + r[4] + r[8];
    if (tr > 0) {
        double k = 0.5 / sqrt(tr + 1.0);
        q[3] = 0.25 / k;
        q[0] = (r[7] - r[5]) * k;
        q[1] = (r[2] - r[6]) * k;
        q[2] = (r[3] - r[1]) * k;
    } else if (r[0] > r[4] && r[0] > r[8]) {
        double k = 2.0 * sqrt(1.0 + r[0] - r[4] - r[8]);
        q[3] = (r[7] - r[5]) / k;
        q[0] = 0.25 * k;
        q[1] = (r[1] + r[3]) / k;
        q[2] = (r[2] + r[6]) / k;
    } else if (r[4] > r[8]) {
        double k = 2.0 * sqrt(1.0 + r[4] - r[0] - r[8]);
        q[3] = (r[2] - r[6]) / k;
        q[0] = (r[1] + r[3]) / k;
        q[1] = 0.25 * k;
        q[2] = (r[5] + r[7]) / k;
    } else {
        double k = 2.0 * sqrt(1.0 + r[8] - r[0] - r[4]);
        q[3] = (r[3] - r[1]) / k;
        q[0] = (r[2] + r[6]) / k;
        q[1] = (r[5] + r[7]) / k;
        q[2] = 0.25 * k;
    }
}

/* Index of the key interval containing t: keys[i] <= t < keys[i+1], with
 * the fraction in *u; clamped at both ends. */
static int key_at(const double *times, int n, double t, double *u)
{
    if (n == 1 || t <= times[0]) {
        *u = 0;
        return 0;
    }
    if (t >= times[n - 1]) {
        *u = 0;
        return n - 1;
    }
    int lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (times[mid] <= t) lo = mid;
        else hi = mid;
    }
    double dt = times[hi] - times[lo];
    *u = dt > 0 ? (t - times[lo]) / dt : 0;
    return lo;
}

static void sample_vec3(const double *times, const float *v, int n, double t, double out[3])
{
    double u;
    int i = key_at(times, n, t, &u);
    for (int k = 0; k < 3; k++) {
        double a = v[3 * i + k];
        out[k] = u > 0 ? a + u * (v[3 * (i + 1) + k] - a) : a;
    }
}

static void sample_quat(const double *times, const float *v, int n, double t, int nlerp,
                        double out[4])
{
    double u;
    int i = key_at(times, n, t, &u);
    double a[4], b[4];
    for (int k = 0; k < 4; k++) a[k] = v[4 * i + k];
    if (u == 0) {
        memcpy(out, a, sizeof a);
        return;
    }
    for (int k = 0; k < 4; k++) b[k] = v[4 * (i + 1) + k];
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
    if (d < 0) { /* shortest arc */
        d = -d;
        for (int k = 0; k < 4; k++) b[k] = -b[k];
    }
    double wa, wb;
    if (nlerp || d > 0.9995) { /* lerp, then normalise in from_trs */
        wa = 1 - u;
        wb = u;
    } else {
        double th = acos(d), sn = sin(th);
        wa = sin((1 - u) * th) / sn;
        wb = sin(u * th) / sn;
    }
    for (int k = 0; k < 4; k++) out[k] = wa * a[k] + wb * b[k];
}

void mimic_pose_globals(const mimic_skeleton *s, const mimic_clip *clip, double t, double *g)
{
    const mimic_track **track = NULL;
    if (clip && clip->ntracks) {
        track = calloc((size_t)s->njoints, sizeof *track);
        if (track)
            for (int i = 0; i < clip->ntracks; i++)
                if (clip->tracks[i].joint >= 0 && clip->tracks[i].joint < s->njoints)
                    track[clip->tracks[i].joint] = &clip->tracks[i];
    }
    for (int j = 0; j < s->njoints; j++) {
        const mimic_joint *jt = &s->joints[j];
        double local[16];
        const mimic_track *tr = track ? track[j] : NULL;
        if (tr) {
            double T[3], Q[4], S[3];
            decompose(jt->rest_local, T, Q, S);
            if (tr->npos) sample_vec3(tr->pos_t, tr->pos, tr->npos, t, T);
            if (tr->nrot) sample_quat(tr->rot_t, tr->rot, tr->nrot, t, clip->nlerp, Q);
            if (tr->nscale) sample_vec3(tr->scale_t, tr->scale, tr->nscale, t, S);
            mimic_mat4_from_trs(local, T, Q, S);
        } else {
            memcpy(local, jt->rest_local, sizeof local);
        }
        double pl[16];
        mimic_mat4_mul(pl, jt->pre, local);
        if (jt->parent >= 0) mimic_mat4_mul(g + 16 * j, g + 16 * jt->parent, pl);
        else memcpy(g + 16 * j, pl, sizeof pl);
    }
    free(track);
}

void mimic_skin_positions(const mimic_character *c, const double *globals, float *out)
{
    const mimic_mesh *m = &c->mesh;
    const mimic_skeleton *s = &c->skel;
    double *sk = s->njoints ? malloc((size_t)s->njoints * 16 * sizeof(double)) : NULL;
    if (!sk || c->skin.nv != m->nv) {
        for (size_t i = 0; i < 3 * (size_t)m->nv; i++) out[i] = (float)m->v[i];
        free(sk);
        return;
    }
    for (int j = 0; j < s->njoints; j++) mimic_mat4_mul(sk + 16 * j, globals + 16 * j, s->joints[j].inv_bind);
    for (int i = 0; i < m->nv; i++) {
        const double *p = m->v + 3 * i;
        int a = c->skin.start[i], b = c->skin.start[i + 1];
        if (a == b) { /* unweighted vertices stay at bind */
            for (int k = 0; k < 3; k++) out[3 * i + k] = (float)p[k];
            continue;
        }
        double acc[3] = {0, 0, 0};
        for (int e = a; e < b; e++) {
            const double *M = sk + 16 * c->skin.joint[e];
            double w = c->skin.weight[e];
            for (int r = 0; r < 3; r++)
                acc[r] += w * (M[4 * r] * p[0] + M[4 * r + 1] * p[1] + M[4 * r + 2] * p[2] + M[4 * r + 3]);
        }
        for (int k = 0; k < 3; k++) out[3 * i + k] = (float)acc[k];
    }
    free(sk);
}

mimic_result mimic_bake_clip(const mimic_character *c, const mimic_clip *clip, double fps,
                             mimic_anim *out, mimic_error *err)
{
    if (fps <= 0) fps = clip->fps > 0 ? clip->fps : MIMIC_DEFAULT_FPS;
    if (!(clip->duration >= 0) || clip->duration * fps > MIMIC_MAX_COUNT)
        return mimic_fail(err, MIMIC_ERR_INPUT, "clip '%s' has a bad duration", clip->name);
    int frames = (int)floor(clip->duration * fps + 0.5) + 1;
    mimic_result r = mimic_anim_alloc(out, frames, c->mesh.nv, err);
    if (r) return r;
    int nj = c->skel.njoints;
    out->globals = mimic_calloc((size_t)frames * (size_t)(nj ? nj : 1) * 16, sizeof(double));
    if (!out->globals) {
        mimic_anim_free(out);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    out->njoints = nj;
    for (int k = 0; k < frames; k++) {
        double *g = out->globals + (size_t)k * 16 * (size_t)nj;
        mimic_pose_globals(&c->skel, clip, k / fps, g);
        mimic_skin_positions(c, g, out->pos + (size_t)k * 3 * c->mesh.nv);
    }
    snprintf(out->name, sizeof out->name, "%s", clip->name);
    out->fps = fps;
    if (!mimic_all_finite_f(out->pos, (size_t)frames * 3 * c->mesh.nv)) {
        mimic_anim_free(out);
        return mimic_fail(err, MIMIC_ERR_INPUT, "clip '%s' produces non-finite positions",
                          clip->name);
    }
    return MIMIC_OK;
}

double mimic_height(const double *v, int nv, mimic_up up)
{
    int a = mimic_up_axis(up);
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < nv; i++) {
        if (v[3 * i + a] < lo) lo = v[3 * i + a];
        if (v[3 * i + a] > hi) hi = v[3 * i + a];
    }
    return nv > 0 ? hi - lo : 0;
}

