/* Joints for a mesh that has none, from a source character with joints:
 * the source is re-posed through its rig (or automatic weights) into the
 * target's pose, aligned, registered non-rigidly (context/nicp.h) and its
 * joints carried along.
 *
 * A target mesh states neither its up axis nor its pose, and the extent
 * rule of mimic_detect_up fails on a T-pose (the arm span is longer than the
 * body). Both are therefore searched against the source: for each of the six
 * signed axes as the target's up and each facing (8 steps of 45° about up),
 * the source is scaled to the target's height, stood on its floor and scored
 * by the symmetric mean closest-point distance of the two surfaces; a
 * standing body fits itself only upright. The source's pose is searched the
 * same way: upper arms from horizontal to hanging (mimic_pose_limbs), legs
 * as bound or 8° apart. The non-rigid registration then starts from the
 * best of these, so T-pose, A-pose and arms-down targets all start close.
 *
 * With `supports` each joint is carried by the surface around it alone (the
 * registration's transforms of its support, context/nicp.h). By default the
 * source's skeleton is also aligned as a skeleton, since
 * two characters on one rig (mrfixit, snoutx10k: one skeleton, equal to
 * 1e-7 of the height once scaled) differ in backpacks, visors and boots, and a
 * joint tied to its surrounding vertices moves with them (1.5-2.0% mean,
 * 5-6% max with the supports; still 1.2-1.6% from Gaussian-smoothed
 * displacement fields up to 0.4 of the height). The rigid fit is first
 * rescaled about the floor and moved across it by trimmed ICP (the 50%
 * closest pairs both ways: a backpack shifts the area centroid by 2.3% of
 * the height, a visor or soles the height ratio by 1.1%; the skeleton so
 * placed is within 0.7-0.9% mean on those two, but 7% off at
 * BCN_Epileptic's hands onto human.zae, whose proportions differ), then
 * moved by the trimmed mean offset of the registration's pairs (along up
 * too). Then each joint, placed by its parent's transform, turns and
 * scales its transform onto the surface the registration found for its
 * vertices (trimmed the same way): (a) its whole subtree's vertices, robust
 * to surface details (1.27% mean, 3.1% max) but an arm turned as one about
 * the shoulder puts the elbow on the chord, outside human.zae's arm; (b)
 * its own vertices only, which bend at the elbow but swing far children
 * (IK goals under the spine, the ears) with a small region's rotation
 * (2.0%, 5.7%). The supports, (a) and (b) fail in different places, so
 * each coordinate keeps the middle of the three (1.16-1.35% mean, 2.5-2.9%
 * max). That middle still follows the surface's details: the rigid copy alone is 0.72-0.86% mean, 1.2% max off,
 * but 10.6% at BCN's hands in human.zae. So the middle's departure d from
 * the rigid copy is kept in proportion d⁴/(d⁴ + τ⁴), τ = 6% of the height:
 * a difference of proportions (BCN's arms, 7%: 65% kept) stays, a boot's
 * or an ear's (2-3%: 1-6%) goes. (d²/(d² + τ²) with τ = 5% kept the ears
 * and the feet of snoutx10k onto mrfixit 0.3-0.7% of the height off the
 * rigid copy, +0.06 to +0.13 points on the retarget.) Last, a joint that
 * deforms must lie inside the target with its bone to its parent (winding
 * number): else the middle, else the
 * supports', whichever is. On the 18 cases of scripts/placement-eval.sh
 * 0.67-0.82% mean, 0.77-1.16% max; on human.zae 41 of 54 deforming joints
 * inside with their bones (35 with the supports). */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h>

#include "geometry/bvh.h"
#include "geometry/winding_number.h"
#include "context/nicp.h"
#include "util/util.h"

#define DEFAULT_MAX_RESIDUAL MIMIC_DEFAULT_PLACE_RESIDUAL
#define DEFAULT_MAX_FIT MIMIC_DEFAULT_PLACE_FIT
#define SCORE_SAMPLES 1500
#define KEEP 0.7                    /* trimmed fits keep the closest 70% of pairs (0.6, 0.8: */
                                    /* within 0.1% of the height on mrfixit/snoutx10k) */
#define FIT_ITERS 40                /* trimmed ICP steps of the scale and floor shift */
#define FIT_KEEP 0.5                /* the pairs they keep (0.7: +0.03 to +0.10 points on the */
                                    /* retarget from snoutx10k onto mrfixit) */
#define SHIFT_SAMPLES 3000          /* points per side and step */
#define MIN_SUBTREE 16              /* vertices' worth of weight a subtree's fit needs */
#define SHORT_BONE 0.005            /* fraction of the height: a bone too short to place */
#define SHRINK 0.06                 /* fraction of the height: the articulated correction's */
                                    /* scale (see the top of the file) */
#define POSE_PASSES 5               /* arm angle search: 7.5° steps, then halved 4 times (0.47°) */
#define INSIDE 0.5                  /* winding number above which a point is inside the target */

const char *mimic_axis_name(int axis)
{
    static const char *n[6] = {"+x", "-x", "+y", "-y", "+z", "-z"};
    return axis >= 0 && axis < 6 ? n[axis] : "?";
}

/* The mimic_up of a signed axis (UNKNOWN where mimic_up has none) and back. */
static mimic_up up_of_axis(int axis)
{
    return axis >= 0 && axis < 6 ? mimic_up_make(axis / 2, axis % 2 ? -1 : 1) : MIMIC_UP_UNKNOWN;
}

static int axis_of_up(mimic_up up)
{
    return up == MIMIC_UP_UNKNOWN ? -1 : 2 * mimic_up_axis(up) + (mimic_up_sign(up) < 0);
}

/* Proper rotation (3×3 row-major) taking the signed axis `from` onto +e_to
 * (to: 1 y, 2 z): a quarter or half turn about an axis perpendicular to both. */
static void axis_rotation(int from, int to, double R[9])
{
    double a[3] = {0, 0, 0}, b[3] = {0, 0, 0};
    a[from / 2] = from % 2 ? -1 : 1;
    b[to] = 1;
    double c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double k[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    if (c < -0.5) { /* opposite: half turn about an axis other than `to` */
        memset(k, 0, sizeof k);
        k[(to + 1) % 3] = 1;
    }
    double s = sqrt(k[0] * k[0] + k[1] * k[1] + k[2] * k[2]);
    if (c > 0.5) {
        for (int i = 0; i < 9; i++) R[i] = i % 4 == 0;
        return;
    }
    if (s > 0)
        for (int i = 0; i < 3; i++) k[i] /= s;
    double th = c < -0.5 ? M_PI : M_PI / 2, ct = cos(th), st = sin(th);
    /* Rodrigues. */
    double K[9] = {0, -k[2], k[1], k[2], 0, -k[0], -k[1], k[0], 0};
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            R[3 * i + j] = (i == j) * ct + st * K[3 * i + j] + (1 - ct) * k[i] * k[j];
    for (int i = 0; i < 9; i++) R[i] = round(R[i]);
}

static void rot_apply(const double R[9], const double p[3], double o[3])
{
    for (int i = 0; i < 3; i++) o[i] = R[3 * i] * p[0] + R[3 * i + 1] * p[1] + R[3 * i + 2] * p[2];
}

/* Floor centre (horizontal area centroid, lowest point along up axis u) and
 * height of positions v with triangles tri. */
static double floor_centre(const double *v, int nv, const int *tri, int ntri, int u, double f[3])
{
    double area = 0, lo = DBL_MAX, hi = -DBL_MAX;
    f[0] = f[1] = f[2] = 0;
    for (int t = 0; t < ntri; t++) {
        const double *a = v + 3 * (size_t)tri[3 * t], *b = v + 3 * (size_t)tri[3 * t + 1],
                     *d = v + 3 * (size_t)tri[3 * t + 2];
        double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {d[0] - a[0], d[1] - a[1], d[2] - a[2]};
        double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2], z = e1[0] * e2[1] - e1[1] * e2[0];
        double ar = 0.5 * sqrt(x * x + y * y + z * z);
        for (int k = 0; k < 3; k++) f[k] += ar * (a[k] + b[k] + d[k]) / 3;
        area += ar;
    }
    for (int k = 0; k < 3; k++) f[k] = area > 0 ? f[k] / area : 0;
    for (int i = 0; i < nv; i++) {
        lo = fmin(lo, v[3 * (size_t)i + u]);
        hi = fmax(hi, v[3 * (size_t)i + u]);
    }
    f[u] = lo;
    return hi - lo;
}

/* Mean distance of up to SCORE_SAMPLES of the n points p, under M, to b. */
static double mean_dist(const double *p, int n, const double M[16], const mimic_bvh *b)
{
    int stride = n > SCORE_SAMPLES ? n / SCORE_SAMPLES : 1, cnt = 0;
    double s = 0;
    for (int i = 0; i < n; i += stride) {
        double q[3], d;
        mimic_mat4_apply(M, p + 3 * (size_t)i, q);
        if (mimic_bvh_closest(b, q, 0, NULL, NULL, NULL, &d)) {
            s += d;
            cnt++;
        }
    }
    return cnt ? s / cnt : DBL_MAX;
}

/* The target, turned so that each candidate axis is the source's up. */
typedef struct target_frame {
    double R[9];        /* target → canonical (source's up) */
    double *v;          /* nv×3 turned positions */
    double floor[3];
    double height;
    mimic_bvh bvh;
} target_frame;

/* One posed source. */
typedef struct posed {
    double arm, thigh;
    double *v;          /* nv×3 */
    double *g;          /* njoints×16 */
    double floor[3];
    double height;
    mimic_bvh bvh;
} posed;

static void posed_free(posed *p)
{
    free(p->v);
    free(p->g);
    mimic_bvh_free(&p->bvh);
    memset(p, 0, sizeof *p);
}

static mimic_result pose_source(const mimic_character *w, int su, double arm, double thigh, posed *p,
                                mimic_error *err)
{
    memset(p, 0, sizeof *p);
    p->arm = arm;
    p->thigh = thigh;
    p->v = mimic_calloc(3 * (size_t)w->mesh.nv, sizeof *p->v);
    p->g = mimic_calloc(16 * (size_t)w->skel.njoints, sizeof *p->g);
    if (!p->v || !p->g) {
        posed_free(p);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    mimic_pose_limbs(w, arm, thigh, p->g, p->v);
    p->height = floor_centre(p->v, w->mesh.nv, w->mesh.tri, w->mesh.ntri, su, p->floor);
    mimic_result r = mimic_bvh_build(&p->bvh, p->v, w->mesh.nv, w->mesh.tri, w->mesh.ntri, err);
    if (r) posed_free(p);
    return r;
}

/* Best facing of posed source p against target frame t: the similarity
 * (canonical frame) in M and its score (fraction of the target height). */
static double fit(const posed *p, int nsv, const target_frame *t, int ntv, int su, double M[16])
{
    double s = t->height / p->height, best = DBL_MAX;
    int a1 = (su + 1) % 3, a2 = (su + 2) % 3;
    for (int k = 0; k < 8; k++) {
        double th = k * M_PI / 4, L[9] = {0}, Mk[16], Mi[16];
        L[3 * su + su] = s;
        L[3 * a1 + a1] = s * cos(th);
        L[3 * a1 + a2] = -s * sin(th);
        L[3 * a2 + a1] = s * sin(th);
        L[3 * a2 + a2] = s * cos(th);
        mimic_mat4_identity(Mk);
        for (int i = 0; i < 3; i++) {
            double acc = t->floor[i];
            for (int j = 0; j < 3; j++) {
                Mk[4 * i + j] = L[3 * i + j];
                acc -= L[3 * i + j] * p->floor[j];
            }
            Mk[4 * i + 3] = acc;
        }
        if (!mimic_mat4_invert(Mi, Mk)) continue;
        double e = (mean_dist(p->v, nsv, Mk, &t->bvh) + s * mean_dist(t->v, ntv, Mi, &p->bvh)) / t->height;
        if (e < best) {
            best = e;
            memcpy(M, Mk, sizeof Mk);
        }
    }
    return best;
}

static mimic_result frame_target(const mimic_mesh *m, int axis, int su, target_frame *t, mimic_error *err)
{
    memset(t, 0, sizeof *t);
    axis_rotation(axis, su, t->R);
    t->v = mimic_calloc(3 * (size_t)m->nv, sizeof *t->v);
    if (!t->v) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int i = 0; i < m->nv; i++) rot_apply(t->R, m->v + 3 * (size_t)i, t->v + 3 * (size_t)i);
    t->height = floor_centre(t->v, m->nv, m->tri, m->ntri, su, t->floor);
    return mimic_bvh_build(&t->bvh, t->v, m->nv, m->tri, m->ntri, err);
}

static void frame_free(target_frame *t)
{
    free(t->v);
    mimic_bvh_free(&t->bvh);
    memset(t, 0, sizeof *t);
}

/* The target's up axis: of the candidates (all six, or `forced` alone), the
 * one the source fits best in any of a T-, A- and arms-down pose. Keeps its
 * frame in *best_t. One function so that more candidate axes only change
 * the list. */
static mimic_result find_up(const mimic_character *w, int su, const mimic_mesh *tm, int forced,
                            target_frame *best_t, int *best_axis, mimic_error *err)
{
    static const double probe_arm[3] = {0, 45, 80};
    posed ps[3];
    mimic_result r = MIMIC_OK;
    int np = 0;
    for (; np < 3 && !r; np++) r = pose_source(w, su, probe_arm[np], -1, &ps[np], err);
    if (r) np--;
    double best = DBL_MAX;
    *best_axis = -1;
    for (int axis = 0; axis < 6 && !r; axis++) {
        if (forced >= 0 && axis != forced) continue;
        target_frame t;
        if ((r = frame_target(tm, axis, su, &t, err))) break;
        double e = DBL_MAX, M[16];
        if (t.height > 0)
            for (int k = 0; k < np; k++) e = fmin(e, fit(&ps[k], w->mesh.nv, &t, tm->nv, su, M));
        if (e < best) {
            best = e;
            if (*best_axis >= 0) frame_free(best_t);
            *best_t = t;
            *best_axis = axis;
        } else {
            frame_free(&t);
        }
    }
    for (int k = 0; k < np; k++) posed_free(&ps[k]);
    if (!r && *best_axis < 0) r = mimic_fail(err, MIMIC_ERR_INPUT, "the mesh has no height");
    if (r && *best_axis >= 0) frame_free(best_t);
    return r;
}

/* The source pose that fits the target best: arms every 7.5° from
 * horizontal to 90° below, then refined to 0.47° (at 1.9°, mrfixit's A-pose
 * target was met at 43.1° instead of 45°, its hands 0.5% of the height off,
 * +0.09 points on the retarget); legs as bound or 8°
 * apart. Leaves it in *out with its alignment M and score. */
static mimic_result find_pose(const mimic_character *w, int su, const target_frame *t, int ntv,
                              posed *out, double M[16], double *score, mimic_error *err)
{
    mimic_result r;
    double best = DBL_MAX, best_arm = 0, best_thigh = -1;
    int have = 0;
    double step = 7.5;
    for (int pass = 0; pass < POSE_PASSES; pass++) {
        double lo = pass ? best_arm - step : 0, hi = pass ? best_arm + step : 90;
        double thighs[2] = {-1, 8};
        for (double arm = lo; arm <= hi + 1e-9; arm += step) {
            if (arm < 0 || arm > 90) continue;
            for (int l = 0; l < 2; l++) {
                if (pass && thighs[l] != best_thigh) continue;
                posed p;
                if ((r = pose_source(w, su, arm, thighs[l], &p, err))) {
                    if (have) posed_free(out);
                    return r;
                }
                double Mk[16], e = fit(&p, w->mesh.nv, t, ntv, su, Mk);
                if (e < best) {
                    best = e;
                    best_arm = arm;
                    best_thigh = thighs[l];
                    if (have) posed_free(out);
                    *out = p;
                    have = 1;
                    memcpy(M, Mk, sizeof Mk);
                } else {
                    posed_free(&p);
                }
            }
        }
        step /= 2;
    }
    *score = best;
    return have ? MIMIC_OK : mimic_fail(err, MIMIC_ERR_INPUT, "no pose of the source fits");
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The value below which a fraction KEEP of the n values v lie (v is sorted). */
static double trim_threshold(double *v, int n)
{
    if (n <= 0) return 0;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return v[(int)(KEEP * (n - 1))];
}

/* Refines the alignment M (posed source → turned target) by trimmed ICP of
 * a uniform scale and a move across the floor, never up nor turning it:
 * pairs both ways (closest target point of source samples and the
 * reverse), the FIT_KEEP closest kept. The scale is that of the kept
 * pairs' shapes (both centred, along up too), applied about the floor so
 * that the feet stay on it: the height ratio of the rigid fit counts
 * visors, hair and soles (mrfixit onto snoutx10k: 1.1% too small, which
 * alone costs the retarget +0.47 points of the height), the shapes' scale
 * is within 0.1% in the T-pose, 0.2-0.3% with the arms lowered. A free rotation or height tilted mrfixit by 1.5°
 * onto snoutx10k's boots. */
static mimic_result fit_on_floor(const posed *p, int nsv, const target_frame *t, int ntv, int su, double M[16],
                                 mimic_error *err)
{
    int ss = nsv > SHIFT_SAMPLES ? nsv / SHIFT_SAMPLES : 1, ts = ntv > SHIFT_SAMPLES ? ntv / SHIFT_SAMPLES : 1;
    int cap = nsv / ss + ntv / ts + 2;
    double *d = mimic_calloc((size_t)cap, sizeof *d), *tmp = mimic_calloc((size_t)cap, sizeof *tmp);
    double *A = mimic_calloc(3 * (size_t)cap, sizeof *A), *B = mimic_calloc(3 * (size_t)cap, sizeof *B);
    if (!d || !tmp || !A || !B) {
        free(d);
        free(tmp);
        free(A);
        free(B);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    const double *f = t->floor;
    for (int it = 0; it < FIT_ITERS; it++) {
        double Mi[16];
        if (!mimic_mat4_invert(Mi, M)) break;
        int n = 0; /* A: the source's point, B: the target's, both in the target's frame */
        for (int i = 0; i < nsv; i += ss) {
            mimic_mat4_apply(M, p->v + 3 * (size_t)i, A + 3 * (size_t)n);
            if (mimic_bvh_closest(&t->bvh, A + 3 * (size_t)n, 0, B + 3 * (size_t)n, NULL, NULL, &d[n])) n++;
        }
        for (int i = 0; i < ntv; i += ts) {
            double q[3], c[3], e = 0;
            mimic_mat4_apply(Mi, t->v + 3 * (size_t)i, q);
            if (!mimic_bvh_closest(&p->bvh, q, 0, c, NULL, NULL, NULL)) continue;
            mimic_mat4_apply(M, c, A + 3 * (size_t)n);
            for (int k = 0; k < 3; k++) {
                B[3 * (size_t)n + k] = t->v[3 * (size_t)i + k];
                e += (A[3 * (size_t)n + k] - B[3 * (size_t)n + k]) * (A[3 * (size_t)n + k] - B[3 * (size_t)n + k]);
            }
            d[n++] = sqrt(e);
        }
        if (!n) break;
        memcpy(tmp, d, (size_t)n * sizeof *d);
        qsort(tmp, (size_t)n, sizeof *tmp, cmp_double);
        double thr = tmp[(int)(FIT_KEEP * (n - 1))], ca[3] = {0, 0, 0}, cb[3] = {0, 0, 0}, ab = 0, aa = 0;
        int kept = 0;
        for (int i = 0; i < n; i++)
            if (d[i] <= thr) {
                for (int k = 0; k < 3; k++) {
                    ca[k] += A[3 * (size_t)i + k];
                    cb[k] += B[3 * (size_t)i + k];
                }
                kept++;
            }
        for (int k = 0; k < 3; k++) {
            ca[k] /= kept;
            cb[k] /= kept;
        }
        for (int i = 0; i < n; i++)
            if (d[i] <= thr)
                for (int k = 0; k < 3; k++) {
                    ab += (A[3 * (size_t)i + k] - ca[k]) * (B[3 * (size_t)i + k] - cb[k]);
                    aa += (A[3 * (size_t)i + k] - ca[k]) * (A[3 * (size_t)i + k] - ca[k]);
                }
        double sc = aa > 0 && ab > 0 ? ab / aa : 1;
        /* After M: x -> f + sc (x - f) + (cb - sc ca) across the floor. */
        for (int r = 0; r < 3; r++) {
            for (int q = 0; q < 4; q++) M[4 * r + q] *= sc;
            M[4 * r + 3] += r == su ? (1 - sc) * f[r] : (1 - sc) * f[r] + (cb[r] - f[r]) - sc * (ca[r] - f[r]);
        }
    }
    free(d);
    free(tmp);
    free(A);
    free(B);
    return MIMIC_OK;
}

/* The similarity S (4×4) about centre c, S(x) = c + s R (x - c), that best
 * maps the points a onto b (n×3) with weights w, least squares over the
 * pairs whose flag is set (Umeyama's rotation with the centre fixed).
 * Returns 0 when they do not determine it. */
static int similarity_about(const double c[3], const double *a, const double *b, const double *w,
                            const unsigned char *use, int n, double S[16])
{
    double H[9] = {0}, aa = 0;
    for (int i = 0; i < n; i++) {
        if (!use[i]) continue;
        double x[3], y[3];
        for (int k = 0; k < 3; k++) {
            x[k] = a[3 * (size_t)i + k] - c[k];
            y[k] = b[3 * (size_t)i + k] - c[k];
        }
        for (int r = 0; r < 3; r++)
            for (int q = 0; q < 3; q++) H[3 * r + q] += w[i] * y[r] * x[q];
        aa += w[i] * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    }
    double U[9], Vt[9], D[3], sup[2], R[9];
    if (!(aa > 0) || LAPACKE_dgesvd(LAPACK_ROW_MAJOR, 'A', 'A', 3, 3, H, 3, D, U, 3, Vt, 3, sup)) return 0;
    double dU = U[0] * (U[4] * U[8] - U[5] * U[7]) - U[1] * (U[3] * U[8] - U[5] * U[6]) + U[2] * (U[3] * U[7] - U[4] * U[6]);
    double dV = Vt[0] * (Vt[4] * Vt[8] - Vt[5] * Vt[7]) - Vt[1] * (Vt[3] * Vt[8] - Vt[5] * Vt[6]) +
                Vt[2] * (Vt[3] * Vt[7] - Vt[4] * Vt[6]);
    double sg[3] = {1, 1, dU * dV < 0 ? -1 : 1};
    for (int r = 0; r < 3; r++)
        for (int q = 0; q < 3; q++) {
            R[3 * r + q] = 0;
            for (int k = 0; k < 3; k++) R[3 * r + q] += U[3 * r + k] * sg[k] * Vt[3 * k + q];
        }
    double s = (D[0] * sg[0] + D[1] * sg[1] + D[2] * sg[2]) / aa;
    if (!(s > 0) || !isfinite(s)) return 0;
    mimic_mat4_identity(S);
    for (int r = 0; r < 3; r++) {
        double acc = c[r];
        for (int q = 0; q < 3; q++) {
            S[4 * r + q] = s * R[3 * r + q];
            acc -= s * R[3 * r + q] * c[q];
        }
        S[4 * r + 3] = acc;
    }
    return 1;
}

/* The rigid copy's last step: M moved by the trimmed mean of the offsets
 * from the aligned source vertices (M·src) to their registered places dst
 * (KEEP of the pairs, 4 rounds), now also along up: the registration
 * pairs vertices (soles with soles), where fit_on_floor could only pair
 * closest points. Scale and turn stay fit_on_floor's (a free scale from
 * these pairs came out 3% off with arms down). */
static mimic_result shift_onto_registration(const double *src, const double *dst, int nv, double M[16],
                                            mimic_error *err)
{
    double *off = mimic_calloc(3 * (size_t)nv, sizeof *off), *d = mimic_calloc((size_t)nv, sizeof *d),
           *tmp = mimic_calloc((size_t)nv, sizeof *tmp), mv[3] = {0, 0, 0};
    if (!off || !d || !tmp) {
        free(off);
        free(d);
        free(tmp);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int i = 0; i < nv; i++) {
        double q[3];
        mimic_mat4_apply(M, src + 3 * (size_t)i, q);
        for (int k = 0; k < 3; k++) off[3 * (size_t)i + k] = dst[3 * (size_t)i + k] - q[k];
    }
    for (int it = 0; it < 4 && nv > 0; it++) {
        for (int i = 0; i < nv; i++) {
            double e = 0;
            for (int k = 0; k < 3; k++) e += (off[3 * (size_t)i + k] - mv[k]) * (off[3 * (size_t)i + k] - mv[k]);
            d[i] = tmp[i] = it ? sqrt(e) : 0;
        }
        double thr = trim_threshold(tmp, nv), sum[3] = {0, 0, 0};
        int kept = 0;
        for (int i = 0; i < nv; i++)
            if (d[i] <= thr) {
                for (int k = 0; k < 3; k++) sum[k] += off[3 * (size_t)i + k];
                kept++;
            }
        for (int k = 0; k < 3; k++) mv[k] = sum[k] / kept;
    }
    for (int k = 0; k < 3; k++) M[4 * k + 3] += mv[k];
    free(off);
    free(d);
    free(tmp);
    return MIMIC_OK;
}

/* Whether the point c (and, when par is given, 3 points of the segment from
 * c to par) lies inside the target mesh (positions v). */
static int inside(const double *v, const mimic_mesh *m, const double c[3], const double *par)
{
    for (int s = 0; s < 4; s++) {
        if (s && !par) break;
        double q[3];
        for (int k = 0; k < 3; k++) q[k] = c[k] + (s ? s / 4.0 * (par[k] - c[k]) : 0);
        if (mimic_winding_number(v, m->tri, m->ntri, q) < INSIDE) return 0;
    }
    return 1;
}

/* Articulated alignment (see the top of the file). sk: the posed source's
 * joints (canonical frame), src the posed source's vertices (nv×3) with
 * skin, dst the registered positions of the same vertices, M the rigid
 * alignment. Parents first; each joint is placed by its parent's transform,
 * then its own transform is its parent's followed by the trimmed similarity
 * about it that takes its subtree's vertices (own: only those skinned to
 * the joint itself) onto their registered places. Fills pos (m×3, the
 * target's turned frame). */
static mimic_result articulate(const mimic_skeleton *sk, const mimic_skin *skin, const double *src,
                               const double *dst, int nv, const double M[16], int own, double *pos,
                               mimic_error *err)
{
    int m = sk->njoints;
    double *T = mimic_calloc(16 * (size_t)m, sizeof *T), *w = mimic_calloc((size_t)nv, sizeof *w);
    double *a = mimic_calloc(3 * (size_t)nv, sizeof *a), *d = mimic_calloc((size_t)nv, sizeof *d);
    double *tmp = mimic_calloc((size_t)nv, sizeof *tmp);
    unsigned char *done = mimic_calloc((size_t)m, 1), *use = mimic_calloc((size_t)nv, 1);
    unsigned char *in = mimic_calloc((size_t)m, 1);
    mimic_result r = MIMIC_OK;
    if (!T || !w || !a || !d || !tmp || !done || !use || !in) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto out;
    }
    for (int left = m, pass = 0; left > 0 && pass <= m; pass++)
        for (int j = 0; j < m; j++) {
            int par = sk->joints[j].parent;
            if (done[j] || (par >= 0 && (par >= m || !done[par]))) continue;
            const double *Tp = par >= 0 ? T + 16 * (size_t)par : M;
            mimic_mat4_apply(Tp, sk->joints[j].pos, pos + 3 * (size_t)j);
            memcpy(T + 16 * (size_t)j, Tp, 16 * sizeof *T);
            done[j] = 1;
            left--;
            if (par < 0) continue; /* a root's subtree is the body: the rigid fit's */
            for (int q = 0; q < m; q++) {
                int k = q, steps = 0;
                while (k >= 0 && k < m && k != j && steps++ < m) k = sk->joints[k].parent;
                in[q] = k == j;
            }
            double W = 0;
            for (int i = 0; i < nv; i++) {
                w[i] = 0;
                for (int e = skin->start[i]; e < skin->start[i + 1]; e++)
                    if (own ? skin->joint[e] == j : in[skin->joint[e]]) w[i] += skin->weight[e];
                use[i] = w[i] > 0;
                W += w[i];
                if (use[i]) mimic_mat4_apply(Tp, src + 3 * (size_t)i, a + 3 * (size_t)i);
            }
            if (W < MIN_SUBTREE) continue;
            const double *c = pos + 3 * (size_t)j;
            double S[16];
            int ok = similarity_about(c, a, dst, w, use, nv, S);
            for (int it = 0; it < 2 && ok; it++) {
                int n = 0;
                for (int i = 0; i < nv; i++) {
                    if (!w[i]) continue;
                    double z[3];
                    mimic_mat4_apply(S, a + 3 * (size_t)i, z);
                    d[i] = sqrt((z[0] - dst[3 * (size_t)i]) * (z[0] - dst[3 * (size_t)i]) +
                                (z[1] - dst[3 * (size_t)i + 1]) * (z[1] - dst[3 * (size_t)i + 1]) +
                                (z[2] - dst[3 * (size_t)i + 2]) * (z[2] - dst[3 * (size_t)i + 2]));
                    tmp[n++] = d[i];
                }
                double thr = trim_threshold(tmp, n);
                for (int i = 0; i < nv; i++) use[i] = w[i] > 0 && d[i] <= thr;
                double S2[16];
                if (similarity_about(c, a, dst, w, use, nv, S2)) memcpy(S, S2, sizeof S);
            }
            if (ok) mimic_mat4_mul(T + 16 * (size_t)j, S, Tp);
        }
out:
    free(T);
    free(w);
    free(a);
    free(d);
    free(tmp);
    free(done);
    free(use);
    free(in);
    return r;
}

/* Bones shorter than SHORT_BONE of the height in the source (joints that
 * coincide: a rig's hips and thigh roots, a hand and its IK goal) keep the
 * source's offset under the rigid alignment M: placed independently, their
 * direction would be noise, and the skinned method turns each target bone
 * onto the source's (a hips bone of 0.1% of the height turned half round,
 * dragging the hips 30% of the height). pos: m×3, parents first is not
 * assumed. h: the posed source's height. */
static void keep_short_bones(const mimic_skeleton *sk, const double M[16], double h, double *pos)
{
    int m = sk->njoints;
    for (int pass = 0; pass < m; pass++) {
        int changed = 0;
        for (int j = 0; j < m; j++) {
            int par = sk->joints[j].parent;
            if (par < 0 || par >= m) continue;
            double off[3], l = 0, want[3];
            for (int k = 0; k < 3; k++) {
                off[k] = sk->joints[j].pos[k] - sk->joints[par].pos[k];
                l += off[k] * off[k];
            }
            if (sqrt(l) >= SHORT_BONE * h) continue;
            for (int k = 0; k < 3; k++)
                want[k] = pos[3 * (size_t)par + k] + M[4 * k] * off[0] + M[4 * k + 1] * off[1] + M[4 * k + 2] * off[2];
            for (int k = 0; k < 3; k++)
                if (pos[3 * (size_t)j + k] != want[k]) {
                    pos[3 * (size_t)j + k] = want[k];
                    changed = 1;
                }
        }
        if (!changed) break;
    }
}

mimic_result mimic_place_joints(const mimic_character *src, const mimic_character *tgt,
                                const mimic_place_options *opt, mimic_skeleton *out,
                                mimic_place_report *rep, mimic_error *err)
{
    memset(out, 0, sizeof *out);
    mimic_place_report rp = {0};
    mimic_place_options o = opt ? *opt : (mimic_place_options){0};
    if (o.max_residual <= 0) o.max_residual = DEFAULT_MAX_RESIDUAL;
    if (o.max_fit <= 0) o.max_fit = DEFAULT_MAX_FIT;
    if (!src || !tgt || src->skel.njoints < 2 || src->mesh.ntri <= 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "placing joints needs a source mesh with joints");
    if (tgt->mesh.ntri <= 0) return mimic_fail(err, MIMIC_ERR_INPUT, "no triangles to place joints in");
    int su = src->up == MIMIC_UP_Z ? 2 : 1;
    /* A working view of the source, skinned: its rig, or automatic weights. */
    mimic_character w = {0};
    w.mesh = src->mesh;
    w.skel = src->skel;
    w.up = src->up;
    mimic_skin own = {0};
    mimic_result r = MIMIC_OK;
    if (src->skin.nv == src->mesh.nv) {
        w.skin = src->skin;
    } else {
        int m = src->skel.njoints;
        unsigned char *def = mimic_calloc((size_t)m, 1);
        if (!def) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        for (int j = 0; j < m; j++) def[j] = !src->skel.joints[j].no_deform;
        r = mimic_auto_skin(&src->mesh, NULL, &src->skel, NULL, def, NULL, &own, err);
        free(def);
        if (r) return r;
        w.skin = own;
    }
    target_frame t = {0};
    posed p = {0};
    mimic_nicp reg = {0};
    mimic_skeleton sk = {0}, placed = {0};
    double *pos = NULL;
    int axis = -1, have_t = 0, have_p = 0;
    if ((r = find_up(&w, su, &tgt->mesh, axis_of_up(o.up), &t, &axis, err))) goto done;
    have_t = 1;
    double M[16];
    if ((r = find_pose(&w, su, &t, tgt->mesh.nv, &p, M, &rp.rigid_fit, err))) goto done;
    have_p = 1;
    if (!o.supports && (r = fit_on_floor(&p, src->mesh.nv, &t, tgt->mesh.nv, su, M, err))) goto done;
    rp.up_axis = axis;
    rp.up = up_of_axis(axis);
    rp.arm_deg = p.arm;
    rp.thigh_deg = p.thigh;
    rp.height = t.height;
    /* The registration: the posed source onto the turned target. */
    mimic_mesh sm = src->mesh, tm = tgt->mesh;
    sm.v = p.v;
    tm.v = t.v;
    int m = src->skel.njoints;
    sk.njoints = m;
    sk.joints = mimic_calloc((size_t)m, sizeof *sk.joints);
    if (!sk.joints) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    memcpy(sk.joints, src->skel.joints, (size_t)m * sizeof *sk.joints);
    for (int j = 0; j < m; j++)
        for (int k = 0; k < 3; k++) sk.joints[j].pos[k] = p.g[16 * j + 4 * k + 3];
    mimic_nicp_options no = {.init = M};
    mimic_up cu = su == 2 ? MIMIC_UP_Z : MIMIC_UP_Y;
    if ((r = mimic_nicp_register(&sm, cu, &sk, &tm, cu, NULL, &no, &reg, err))) goto done;
    rp.residual = reg.rms / reg.height;
    placed.njoints = m;
    placed.joints = mimic_calloc((size_t)m, sizeof *placed.joints);
    pos = mimic_calloc(3 * (size_t)m, sizeof *pos);
    if (!placed.joints || !pos) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    if (!o.supports) {
        /* Three estimates that fail differently; each coordinate (in the
         * turned target frame) keeps the middle one. */
        double *own = mimic_calloc(3 * (size_t)m, sizeof *own);
        mimic_skeleton carried = {0};
        if (!own) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        double G[16];
        memcpy(G, M, sizeof G);
        unsigned char *weighted = mimic_calloc((size_t)m, 1);
        if (!weighted) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        if (!r) r = shift_onto_registration(p.v, reg.pos, src->mesh.nv, G, err);
        if (!r) r = articulate(&sk, &w.skin, p.v, reg.pos, src->mesh.nv, G, 0, pos, err);
        if (!r) r = articulate(&sk, &w.skin, p.v, reg.pos, src->mesh.nv, G, 1, own, err);
        if (!r) r = mimic_nicp_transfer_joints(&reg, &sm, &sk, &carried, err);
        for (int j = 0; j < m && !r; j++) {
            double g[3], d2 = 0, tau2 = SHRINK * SHRINK * t.height * t.height;
            mimic_mat4_apply(G, sk.joints[j].pos, g);
            for (int k = 0; k < 3; k++) {
                double x = pos[3 * j + k], y = own[3 * j + k], z = carried.joints[j].pos[k];
                own[3 * j + k] = fmax(fmin(x, y), fmin(fmax(x, y), z)); /* the middle */
                d2 += (own[3 * j + k] - g[k]) * (own[3 * j + k] - g[k]);
            }
            double kept = d2 * d2 / (d2 * d2 + tau2 * tau2);
            for (int k = 0; k < 3; k++) pos[3 * j + k] = g[k] + kept * (own[3 * j + k] - g[k]);
        }
        /* A joint that deforms must lie inside the target with its bone to
         * a parent that deforms: else the middle, else the supports', when
         * inside. */
        for (int i = 0; !r && i < w.skin.nv; i++)
            for (int e = w.skin.start[i]; e < w.skin.start[i + 1]; e++)
                if (w.skin.weight[e] > 0 && w.skin.joint[e] >= 0 && w.skin.joint[e] < m) weighted[w.skin.joint[e]] = 1;
        for (int j = 0; j < m && !r; j++) {
            int par = sk.joints[j].parent;
            const double *pp = par >= 0 && par < m && weighted[par] ? pos + 3 * (size_t)par : NULL;
            if (!weighted[j] || inside(t.v, &tgt->mesh, pos + 3 * (size_t)j, pp)) continue;
            const double *c = inside(t.v, &tgt->mesh, own + 3 * (size_t)j, pp)             ? own + 3 * (size_t)j
                              : inside(t.v, &tgt->mesh, carried.joints[j].pos, pp) ? carried.joints[j].pos
                                                                                   : pos + 3 * (size_t)j;
            memmove(pos + 3 * (size_t)j, c, 3 * sizeof *pos);
        }
        free(weighted);
        free(own);
        mimic_skeleton_free(&carried);
        if (r) goto done;
    } else {
        mimic_skeleton carried = {0};
        if ((r = mimic_nicp_transfer_joints(&reg, &sm, &sk, &carried, err))) goto done;
        for (int j = 0; j < m; j++) memcpy(pos + 3 * (size_t)j, carried.joints[j].pos, 3 * sizeof *pos);
        mimic_skeleton_free(&carried);
    }
    rp.joints = m;
    keep_short_bones(&sk, M, p.height, pos);
    /* Back into the target's own frame (R is a rotation: its transpose),
     * with identity rotations as a joints file's. */
    /* A rigged source says which joints are helpers by their weights (a
     * rig's load does not mark them): the placed joints keep that, so the
     * target's skin and the pose transfer treat them as the source's. */
    unsigned char *weighted = NULL;
    if (src->skin.nv == src->mesh.nv && src->skin.start && (weighted = mimic_calloc((size_t)m + 1, 1)))
        for (int i = 0; i < src->skin.nv; i++)
            for (int k = src->skin.start[i]; k < src->skin.start[i + 1]; k++)
                if (src->skin.joint[k] >= 0 && src->skin.joint[k] < m && src->skin.weight[k] > 0)
                    weighted[src->skin.joint[k]] = 1;
    for (int j = 0; j < m; j++) {
        mimic_joint *q = &placed.joints[j];
        const double *c = pos + 3 * (size_t)j;
        memcpy(q->name, src->skel.joints[j].name, sizeof q->name);
        q->parent = src->skel.joints[j].parent;
        q->no_deform = src->skel.joints[j].no_deform || (weighted && !weighted[j]);
        for (int i = 0; i < 3; i++) q->pos[i] = t.R[i] * c[0] + t.R[3 + i] * c[1] + t.R[6 + i] * c[2];
        mimic_mat4_identity(q->pre);
        mimic_mat4_identity(q->bind_global);
        mimic_mat4_identity(q->inv_bind);
        mimic_mat4_identity(q->rest_local);
    }
    free(weighted);
    for (int j = 0; j < m; j++) {
        mimic_joint *q = &placed.joints[j];
        for (int k = 0; k < 3; k++) {
            q->bind_global[4 * k + 3] = q->pos[k];
            q->inv_bind[4 * k + 3] = -q->pos[k];
            q->rest_local[4 * k + 3] = q->pos[k] - (q->parent >= 0 ? placed.joints[q->parent].pos[k] : 0);
        }
    }
    if (rp.rigid_fit > o.max_fit) {
        r = mimic_fail(err, MIMIC_ERR_INPUT,
                       "joints cannot be placed: the source's surface, posed and scaled, lies %.2g%% "
                       "of the height from this mesh's on average (over %.2g%%: not a body like the "
                       "source's); give its joints with --target-joints",
                       100 * rp.rigid_fit, 100 * o.max_fit);
        goto done;
    }
    if (rp.residual > o.max_residual) {
        r = mimic_fail(err, MIMIC_ERR_INPUT,
                       "joints cannot be placed reliably: the source's surface fits this mesh only "
                       "to %.2g%% of its height (over %.2g%%: not a body like the source's, or a "
                       "pose far from it); give its joints with --target-joints",
                       100 * rp.residual, 100 * o.max_residual);
        goto done;
    }
    *out = placed;
    placed = (mimic_skeleton){0};
done:
    if (rep) *rep = rp;
    free(pos);
    mimic_skeleton_free(&placed);
    mimic_skeleton_free(&sk);
    mimic_nicp_free(&reg);
    if (have_p) posed_free(&p);
    if (have_t) frame_free(&t);
    mimic_skin_free(&own);
    return r;
}
