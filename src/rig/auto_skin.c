/* Automatic skin weights by bone heat (Baran & Popović, "Automatic rigging
 * and animation of 3D characters", SIGGRAPH 2007): for every deforming
 * joint j, the weights w_j over the welded vertices solve
 *     (−L + H) w_j = H p_j
 * with L the cotangent Laplacian (area-normalised), H_ii = c / d_i² where
 * d_i is the distance from vertex i to its nearest visible bone, and
 * p_j(i) = 1 when that bone is driven by j. Multiplied through by the
 * vertex areas A the system is symmetric positive definite,
 *     (W + A H) w_j = A H p_j,
 * so one CHOLMOD factorisation serves every joint; the weights of a vertex
 * sum to 1 by linearity (Σ_j p_j = 1 wherever H > 0).
 *
 * Robustness: everything is computed on welded vertices (duplicates share
 * one unknown); cotangents come from |cross| and dot products and every
 * triangle's corners are put in index order, so nothing depends on the
 * winding, not even rounding; cotangents are clamped to [COT_MIN, COT_MAX] so
 * obtuse and degenerate triangles keep their vertices connected without
 * negative couplings; visibility rays ignore winding too (Embree without
 * back-face culling); a connected component that sees no bone (a soup
 * piece outside the skeleton, joints just outside the mesh) falls back to
 * the nearest bone for all its vertices, so every component has H > 0 and
 * the matrix is definite.
 *
 * Beyond the paper, measured on the cube2 rigs (mrfixit, snoutx10k: game
 * characters whose artist weights are rigid on 75–80% of the vertices;
 * `mimic eval skin`, scripts/autoskin-eval.sh):
 *  - the heat solution is sharpened, w ← w⁴ renormalised over the kept
 *    influences (mean error on punch+forward: mrfixit 0.34% → 0.24%,
 *    snoutx10k 1.1% → 0.6%);
 *  - a vertex whose nearest points on two bones coincide at the joint where
 *    one ends and the next turns away goes to the one ending there, or,
 *    when that one bridges weightless helpers (snoutx10k's hips to each
 *    thigh), to the side of the plane bisecting the turn that it lies on
 *    (the artist's thigh starts above the hip joint there; mrfixit, whose
 *    hip pivots deform, binds its flanks to the hips: all clips snoutx10k
 *    0.377% → 0.327%, mrfixit unchanged at 0.295%);
 *  - a leaf's bone also stops where it leaves the inside (generalized
 *    winding number), not only at a surface it hits: BCN_Epileptic's
 *    fingertip bones ran out through holes in its fingers to a thigh
 *    they then saw, whose vertex followed the hand 51% of the height
 *    away (its clip: mean 0.156% → 0.141%, max 51.3% → 9.9%; the cube2
 *    rigs and huesitos.fbx unchanged);
 *  - a bone in front of a body vertex's surface (the direction to it more
 *    than FRONT_COS out of the tangent plane; the body: a component of
 *    more than RIGID_PIECE of the vertices, wound outward by
 *    mimic_mesh_finish) is not that vertex's: BCN_Epileptic's arms hang
 *    against its chest, and the upper arms took the chest's sides (its clip
 *    0.141% → 0.127%, max 9.9% → 5.3%; FRONT_COS 0.5: 0.128% / 7.4%, 0:
 *    0.130% / 5.3%; the cube2 rigs 0.295% / 0.295% → 0.296% / 0.295%,
 *    huesitos.fbx 0.497% and Red Eclipse's player characters 0.412% /
 *    0.438% (16 of their clips) unchanged);
 *  - a weightless leaf on its joint's own position (a tag: Red Eclipse's
 *    tag_head on the head) makes no bone, so the joint's bone continues its
 *    parent's instead: as a point, the head's bone tied with the neck's end
 *    and lost the head above it to the neck (Red Eclipse's male and female
 *    over 59 clips 0.468% → 0.299% and 0.497% → 0.334%; the cube2 rigs,
 *    BCN_Epileptic and huesitos.fbx unchanged);
 *  - bones bridge weightless helper joints when they stay inside the body,
 *    leaf bones continue their parent's direction, pivots hand their bones
 *    to their parent and twins are points (mimic_auto_skin_bones; all 34
 *    clips: mrfixit 0.333% → 0.295%);
 *  - separate pieces that one joint dominates move rigidly with it
 *    (rigid_pieces; snoutx10k's 33 clips 0.584% → 0.377%), but where a
 *    piece holds the joint its dominant bone starts from (the head with
 *    the neck) only the vertices that joint's heat holds most (snoutx10k
 *    0.327% → 0.295%). */
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <cholmod.h>

#include "geometry/bvh.h"
#include "geometry/normals.h"
#include "geometry/winding_number.h"
#include "geometry/union_find.h"
#include "rig/auto_skin.h"
#include "util/util.h"

#define COT_MIN 1e-3    /* keeps obtuse and sliver triangles' edges coupled */
#define COT_MAX 1e3
#define MAX_TESTS 16    /* nearest bones tried for visibility per vertex */
#define COLLINEAR_COS 0.9   /* ties between bones within 26° share the heat */
#define FRONT_COS 0.3       /* a bone more than 17° in front of the body's surface is not its own */
#define RIGID_SHARE 0.4     /* a piece whose heat one joint holds 40% of… */
#define RIGID_RATIO 1.5     /* …and 1.5 times the next joint's moves with it… */
#define RIGID_PIECE 0.25    /* …when it holds at most a quarter of the vertices */

typedef struct bone { double a[3], b[3]; int owner, bridge; } bone;

/* Squared distance from p to segment a→b (a point when a == b); q: the
 * closest point. */
static double seg_dist2(const double p[3], const bone *bn, double q[3]) {
    double ab[3], ap[3], l2 = 0, t = 0;
    for (int k = 0; k < 3; k++) {
        ab[k] = bn->b[k] - bn->a[k];
        ap[k] = p[k] - bn->a[k];
        l2 += ab[k] * ab[k];
        t += ap[k] * ab[k];
    }
    t = l2 > 0 ? t / l2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        q[k] = bn->a[k] + t * ab[k];
        d2 += (p[k] - q[k]) * (p[k] - q[k]);
    }
    return d2;
}

static int is_leaf(const mimic_skeleton *s, int j) {
    for (int g = j + 1; g < s->njoints; g++)
        if (s->joints[g].parent == j) return 0;
    return 1;
}

static void put_bone(double *seg, int *owner, unsigned char *bridge, int *nb, const double *a,
                     const double *b, int o, int is_bridge) {
    memcpy(seg + 6 * *nb, a, 3 * sizeof(double));
    memcpy(seg + 6 * *nb + 3, b, 3 * sizeof(double));
    if (bridge) bridge[*nb] = (unsigned char)is_bridge;
    owner[(*nb)++] = o;
}

/* How far from o along the unit direction d, up to len, the points stay
 * inside (winding number ≥ 1/2), in sixteenths of len: where a surface
 * with a hole lets the ray out without a hit (BCN_Epileptic's fingertips). */
static double inside_length(const mimic_winding_tree *wt, const double o[3], const double d[3], double len) {
    if (mimic_winding_tree_query(wt, o) < 0.5) return len;   /* a joint outside: the surface decides */
    for (int k = 1; k <= 16; k++) {
        double x[3] = {o[0] + len * k / 16 * d[0], o[1] + len * k / 16 * d[1], o[2] + len * k / 16 * d[2]};
        if (mimic_winding_tree_query(wt, x) < 0.5) return len * (k - 1) / 16;
    }
    return len;
}

int mimic_auto_skin_bones(const mimic_skeleton *s, const double *jp, const unsigned char *def,
                          const mimic_bvh *bvh, const mimic_winding_tree *wtree, double eps,
                          double *seg, int *owner, unsigned char *bridge) {
    int n = s->njoints, nb = 0;
    double pivot = 100 * eps;
#define DEF(j) (!def || def[j])
    for (int p = 0; p < n; p++) {
        if (!DEF(p)) continue;
        int any_def = 0, made = 0;
        for (int c = p + 1; c < n; c++)
            if (s->joints[c].parent == p && DEF(c)) any_def = 1;
        /* A pivot, a joint on its deforming parent's position (mrfixit's
           hip joints on the hips), hands its bones to the parent: they lie
           in the parent's body, and the pivot's swing would carry the
           pelvis with the leg. */
        int o = p, q = s->joints[p].parent;
        if (q >= 0 && DEF(q)) {
            double d2 = 0;
            for (int k = 0; k < 3; k++) d2 += (jp[3 * p + k] - jp[3 * q + k]) * (jp[3 * p + k] - jp[3 * q + k]);
            if (d2 <= pivot * pivot) o = q;
        }
        /* A twin, a joint on a deforming sibling that carries a deforming
           chain (mrfixit's Finger.R.003 control joint on the thumb's
           Finger1.R.003), is a point: its bone to a weightless leaf would
           run along the sibling's chain and take it over. */
        int twin = 0;
        for (int b = 0; b < n && !any_def && !twin; b++) {
            if (b == p || s->joints[b].parent != s->joints[p].parent || !DEF(b)) continue;
            double d2 = 0;
            for (int k = 0; k < 3; k++) d2 += (jp[3 * p + k] - jp[3 * b + k]) * (jp[3 * p + k] - jp[3 * b + k]);
            for (int c = b + 1; c < n && d2 <= pivot * pivot && !twin; c++) twin = s->joints[c].parent == b && DEF(c);
        }
        /* Bones to the deforming children; to the non-deforming leaves (a
           hand joint whose skin sits on an IK goal) only when there are no
           deforming children, so a weapon socket does not claim the hand. */
        for (int c = p + 1; c < n && !twin; c++) {
            if (s->joints[c].parent != p) continue;
            if (!DEF(c) && (any_def || !is_leaf(s, c))) continue;
            /* A weightless leaf on the joint itself (Red Eclipse's tag_head
               on the head) is a tag, not a bone: as a point it tied with the
               neck's end and lost the whole head to it. */
            if (!DEF(c)) {
                double d2 = 0;
                for (int k = 0; k < 3; k++) d2 += (jp[3 * c + k] - jp[3 * p + k]) * (jp[3 * c + k] - jp[3 * p + k]);
                if (d2 <= pivot * pivot) continue;
            }
            put_bone(seg, owner, bridge, &nb, jp + 3 * p, jp + 3 * c, o, 0);
            made = 1;
        }
        /* A deforming joint under non-deforming helpers (snoutx10k's thigh
           under a weightless hip pivot): a bone from the nearest deforming
           ancestor, when it runs inside the body (an IK chain's goal under
           the spine would cut through the arm, and its segment leaves the
           surface). */
        int a = s->joints[p].parent;
        if (bvh && a >= 0 && !DEF(a)) {
            while (a >= 0 && !DEF(a)) a = s->joints[a].parent;
            if (a >= 0 && !mimic_bvh_segment_hits(bvh, jp + 3 * a, jp + 3 * p, eps))
                put_bone(seg, owner, bridge, &nb, jp + 3 * a, jp + 3 * p, a, 1);
        }
        if (made) continue;
        /* A leaf (or a joint with no usable child): its bone continues the
           parent's direction for the parent bone's length, stopping at the
           surface (a fingertip, a toe); a point without a parent bone. */
        double end[3];
        memcpy(end, jp + 3 * p, sizeof end);
        if (q >= 0 && !twin) {
            double d[3], len = 0;
            for (int k = 0; k < 3; k++) { d[k] = jp[3 * p + k] - jp[3 * q + k]; len += d[k] * d[k]; }
            len = sqrt(len);
            if (len > eps) {
                double t;
                for (int k = 0; k < 3; k++) d[k] /= len;
                if (bvh && mimic_bvh_ray(bvh, jp + 3 * p, d, 0, len, &t, NULL)) len = t;
                if (wtree) len = inside_length(wtree, jp + 3 * p, d, len);
                for (int k = 0; k < 3; k++) end[k] += len * d[k];
            }
        }
        put_bone(seg, owner, bridge, &nb, jp + 3 * p, end, p, 0);
    }
#undef DEF
    return nb;
}

/* For bones x and y meeting end to start at a joint at an angle: +1 when x
 * is the one ending there, −1 when y is; 0 when they do not meet so or run
 * on nearly straight (within COLLINEAR_COS: a knee, not a hip). */
static int ends_at_joint(const bone *x, const bone *y) {
    int r = 0;
    if (!memcmp(x->b, y->a, sizeof x->b)) r = 1;
    else if (!memcmp(y->b, x->a, sizeof y->b)) r = -1;
    double uu = 0, vv = 0, uv = 0;
    for (int k = 0; k < 3; k++) {
        double u = x->b[k] - x->a[k], v = y->b[k] - y->a[k];
        uu += u * u; vv += v * v; uv += u * v;
    }
    if (r && uu > 0 && vv > 0 && uv > COLLINEAR_COS * sqrt(uu * vv)) return 0;
    return r;
}

/* For bone e ending where bone s starts, at an angle: whether p lies on
 * s's side of the plane that bisects the turn (through the joint, normal
 * the sum of their unit directions). */
static int past_bisector(const bone *e, const bone *s, const double p[3]) {
    double u[3], v[3], lu = 0, lv = 0, a = 0, b = 0;
    for (int k = 0; k < 3; k++) {
        u[k] = e->b[k] - e->a[k];
        v[k] = s->b[k] - s->a[k];
        lu += u[k] * u[k];
        lv += v[k] * v[k];
    }
    lu = sqrt(lu);
    lv = sqrt(lv);
    if (!(lu > 0) || !(lv > 0)) return 0;
    for (int k = 0; k < 3; k++) {
        a += (p[k] - e->b[k]) * u[k] / lu;
        b -= (p[k] - s->a[k]) * v[k] / lv;
    }
    return a > b;
}

/* Per welded vertex: the nearest bone, and the nearest one it sees. */
typedef struct vis_job {
    const mimic_bvh *bvh;
    const double *wv, *wn;  /* welded positions; outward unit normals on the body (0 elsewhere) */
    const bone *bones;
    int nb, lo, hi;
    double eps;
    int *near_b, *vis_b, *tie_b;
    double *near_d2, *vis_d2;
} vis_job;

static void *vis_run(void *arg) {
    vis_job *J = arg;
    double *d2 = malloc((size_t)J->nb * sizeof *d2);
    if (!d2) return (void *)1;
    for (int i = J->lo; i < J->hi; i++) {
        const double *p = J->wv + 3 * (size_t)i;
        double q[3];
        for (int b = 0; b < J->nb; b++) d2[b] = seg_dist2(p, &J->bones[b], q);
        J->vis_b[i] = J->tie_b[i] = -1;
        J->vis_d2[i] = 0;
        /* Nearest first; a tested bone is marked by a negated distance. */
        for (int t = 0; t < MAX_TESTS && t < J->nb; t++) {
            int best = -1;
            for (int b = 0; b < J->nb; b++)
                if (d2[b] >= 0 && (best < 0 || d2[b] < d2[best])) best = b;
            if (best < 0) break;
            if (t == 0) { J->near_b[i] = best; J->near_d2[i] = d2[best]; }
            seg_dist2(p, &J->bones[best], q);
            /* A bone in front of the body's surface lies outside it there
               (BCN_Epileptic's upper arms, hanging against its chest, took
               the chest's sides); pieces (armour plates, whose inner faces
               look at the body) are not tested. */
            const double *nn = J->wn + 3 * (size_t)i;
            double dq = 0, lq = 0;
            for (int k = 0; k < 3; k++) dq += (q[k] - p[k]) * nn[k], lq += (q[k] - p[k]) * (q[k] - p[k]);
            if (dq > FRONT_COS * sqrt(lq)) {
                d2[best] = -1;
                continue;
            }
            if (!mimic_bvh_segment_hits(J->bvh, p, q, J->eps)) {
                J->vis_b[i] = best;
                J->vis_d2[i] = d2[best];
                /* A tie with another joint's bone: a vertex beyond a joint
                   that ends one bone and starts the next is nearest to both
                   at the joint itself. Where the bones turn (a waist vertex
                   above the hip joint) it stays with the bone ending there,
                   the pelvis, not the thigh (a bridge: by the bisecting
                   plane, see the file comment); along a straight chain (a knee
                   ring) and in other ties the two share the heat, as in
                   Baran's paper (measured on the cube2 rigs against sharing
                   or a bisecting plane everywhere). */
                for (int b = 0; b < J->nb; b++)
                    if (b != best && d2[b] >= 0 && d2[b] <= d2[best] * (1 + 1e-6) &&
                        J->bones[b].owner != J->bones[best].owner) {
                        int side = ends_at_joint(&J->bones[best], &J->bones[b]);
                        const bone *e = side > 0 ? &J->bones[best] : &J->bones[b];
                        const bone *s = side > 0 ? &J->bones[b] : &J->bones[best];
                        if (side == 0) J->tie_b[i] = b;
                        else J->vis_b[i] = e->bridge && past_bisector(e, s, p) ? (int)(s - J->bones)
                                                                                : (int)(e - J->bones);
                        break;
                    }
                break;
            }
            d2[best] = -1;
        }
    }
    free(d2);
    return NULL;
}

/* Separate pieces (armour plates, a helmet, eyes: a connected component of
 * the welded mesh with at most RIGID_PIECE of its vertices, so never the
 * body itself) that one joint dominates, holding at least RIGID_SHARE of
 * the piece's summed weights and RIGID_RATIO times the runner-up's, move
 * rigidly with it: X's rows there become that joint's indicator. A piece
 * spanning a joint (an arm, a leg of a soup) keeps its blend. snoutx10k's
 * plates are rigid in its own weights: all clips 0.584% → 0.377%. A share
 * of 0.4, not a majority: its right forearm plate's LowerArm.R holds 0.504
 * at heat 2 (twice the runner-up) and 0.497 at heat 1.8, where the plate
 * fell back to a blend (0.295% → 0.333%); with 0.4, heat 1.5–3 stays within
 * 0.293–0.300% on both characters, and heat 2 gives the same weights
 * (mrfixit, snoutx10k, BCN_Epileptic, human.zae). size: welded vertices
 * per component (at its root in comp). */
static mimic_result rigid_pieces(double *X, int nw, int ncol, const int *comp, const int *size, const double *wv,
                                 const int *col, const mimic_skeleton *s, const double *jp,
                                 mimic_error *err) {
    double *sum = mimic_calloc((size_t)nw * (size_t)ncol, sizeof *sum);
    int *cj = mimic_calloc((size_t)ncol, sizeof *cj);
    double *box = mimic_calloc(6 * (size_t)nw, sizeof *box);
    if (!sum || !cj || !box) {
        free(sum); free(cj); free(box);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int j = 0; j < s->njoints; j++)
        if (col[j] >= 0) cj[col[j]] = j;
    for (int i = 0; i < nw; i++)
        for (int k = 0; k < 3; k++) {
            box[6 * (size_t)i + k] = HUGE_VAL;
            box[6 * (size_t)i + 3 + k] = -HUGE_VAL;
        }
    for (int i = 0; i < nw; i++) {
        double *bx = box + 6 * (size_t)comp[i];
        for (int k = 0; k < 3; k++) {
            if (wv[3 * (size_t)i + k] < bx[k]) bx[k] = wv[3 * (size_t)i + k];
            if (wv[3 * (size_t)i + k] > bx[3 + k]) bx[3 + k] = wv[3 * (size_t)i + k];
        }
    }
    for (int i = 0; i < nw; i++)
        for (int c = 0; c < ncol; c++) {
            double x = X[(size_t)i * ncol + c];
            if (x > 0) sum[(size_t)comp[i] * ncol + c] += x;
        }
    for (int i = 0; i < nw; i++) {
        const double *t = sum + (size_t)comp[i] * ncol;
        double tot = 0, second = 0;
        int best = 0;
        for (int c = 0; c < ncol; c++) {
            tot += t[c];
            if (t[c] > t[best]) best = c;
        }
        for (int c = 0; c < ncol; c++)
            if (c != best && t[c] > second) second = t[c];
        if (!(size[comp[i]] <= RIGID_PIECE * nw && tot > 0 && t[best] >= RIGID_SHARE * tot &&
              t[best] >= RIGID_RATIO * second))
            continue;
        /* A piece that holds the joint where its bone meets the parent's
           (snoutx10k's head and neck, down to the collar) spans that joint:
           only its vertices that the dominant joint's heat holds most move
           rigidly, the rest keep their blend. */
        double *x = X + (size_t)i * ncol;
        int q = s->joints[cj[best]].parent, spans = q >= 0;
        const double *bx = box + 6 * (size_t)comp[i];
        for (int k = 0; k < 3 && spans; k++) spans = jp[3 * q + k] >= bx[k] && jp[3 * q + k] <= bx[3 + k];
        int top = 0;
        for (int c = 1; c < ncol; c++)
            if (x[c] > x[top]) top = c;
        if (spans && top != best) continue;
        for (int c = 0; c < ncol; c++) x[c] = c == best;
    }
    free(sum);
    free(cj);
    free(box);
    return MIMIC_OK;
}

mimic_result mimic_auto_skin(const mimic_mesh *m, const double *verts, const mimic_skeleton *s,
                             const double *joints, const unsigned char *deforming,
                             const mimic_auto_skin_options *opt, mimic_skin *out,
                             mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (!m || m->nv <= 0 || !m->weld || m->nwelded <= 0)
        return mimic_fail(err, MIMIC_ERR_INPUT, "auto skin: the mesh has no vertices");
    if (!s || s->njoints <= 0) return mimic_fail(err, MIMIC_ERR_INPUT, "auto skin: no joints");
    double heat = opt && opt->heat > 0 ? opt->heat : MIMIC_DEFAULT_HEAT;
    int kmax = opt && opt->max_influences > 0 ? opt->max_influences : MIMIC_DEFAULT_MAX_INFLUENCES;
    int threads = opt && opt->threads > 0 ? opt->threads : MIMIC_DEFAULT_THREADS;
    if (threads > 64) threads = 64;
    const double *P = verts ? verts : m->v;
    int n = s->njoints, nw = m->nwelded;
    mimic_result r = MIMIC_OK;

    double *jp = mimic_calloc(3 * (size_t)n, sizeof *jp);
    if (!jp) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int j = 0; j < n; j++) memcpy(jp + 3 * j, joints ? joints + 3 * j : s->joints[j].pos, 3 * sizeof(double));
    if (!mimic_all_finite_d(jp, 3 * (size_t)n) || !mimic_all_finite_d(P, 3 * (size_t)m->nv)) {
        free(jp);
        return mimic_fail(err, MIMIC_ERR_INPUT, "auto skin: non-finite positions");
    }
    int nb = 0;
    double *segs = mimic_calloc(6 * 3 * (size_t)n, sizeof *segs);
    int *owner = mimic_calloc(3 * (size_t)n, sizeof *owner);
    unsigned char *brg = mimic_calloc(3 * (size_t)n, 1);
    bone *bones = mimic_calloc(3 * (size_t)n, sizeof *bones);
    int *col = mimic_calloc((size_t)n, sizeof *col);        /* joint -> unknown column, -1 */
    double *wv = mimic_calloc(3 * (size_t)nw, sizeof *wv), *area = mimic_calloc((size_t)nw, sizeof *area);
    double *wn = mimic_calloc(3 * (size_t)nw, sizeof *wn);
    int *wt = mimic_calloc(3 * (size_t)(m->ntri > 0 ? m->ntri : 1), sizeof *wt);
    int *near_b = mimic_calloc((size_t)nw, sizeof(int)), *vis_b = mimic_calloc((size_t)nw, sizeof(int));
    int *tie_b = mimic_calloc((size_t)nw, sizeof(int));
    double *near_d2 = mimic_calloc((size_t)nw, sizeof(double)), *vis_d2 = mimic_calloc((size_t)nw, sizeof(double));
    int *comp = mimic_calloc((size_t)nw, sizeof(int)), *csize = mimic_calloc((size_t)nw, sizeof(int));
    unsigned char *comp_sees = mimic_calloc((size_t)nw, 1), *set = mimic_calloc((size_t)nw, 1);
    double *X = NULL;
    mimic_bvh bvh = {0};
    mimic_winding_tree *wtree = NULL;
    cholmod_common cc;
    int cc_started = 0;
    cholmod_triplet *T = NULL;
    cholmod_sparse *A = NULL;
    cholmod_factor *L = NULL;
    cholmod_dense *B = NULL, *Xd = NULL;
    if (!segs || !owner || !brg || !bones || !col || !wv || !wn || !area || !wt || !near_b || !vis_b || !tie_b || !near_d2 ||
        !vis_d2 || !comp || !csize || !comp_sees || !set) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    /* Welded positions and triangles (those with a repeated welded vertex
       carry no area and no edge of their own). */
    for (int i = 0; i < m->nv; i++) {
        int w = m->weld[i];
        if (w < 0 || w >= nw) { r = mimic_fail(err, MIMIC_ERR_INPUT, "auto skin: bad welding"); goto done; }
        if (!set[w]) { set[w] = 1; memcpy(wv + 3 * (size_t)w, P + 3 * (size_t)i, 3 * sizeof(double)); }
    }
    int ntw = 0;
    for (int t = 0; t < m->ntri; t++) {
        int a = m->tri[3 * t], b = m->tri[3 * t + 1], c = m->tri[3 * t + 2];
        if (a < 0 || b < 0 || c < 0 || a >= m->nv || b >= m->nv || c >= m->nv) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "auto skin: triangle %d has a vertex out of range", t);
            goto done;
        }
        a = m->weld[a]; b = m->weld[b]; c = m->weld[c];
        if (a == b || b == c || a == c) continue;
        /* Corners in increasing order: the same arithmetic (areas,
           cotangents, their sums, the ray structure) whatever the winding. */
        if (a > b) { int x = a; a = b; b = x; }
        if (b > c) { int x = b; b = c; c = x; }
        if (a > b) { int x = a; a = b; b = x; }
        wt[3 * ntw] = a; wt[3 * ntw + 1] = b; wt[3 * ntw + 2] = c;
        ntw++;
    }
    double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
    for (int i = 0; i < nw; i++)
        for (int k = 0; k < 3; k++) {
            if (wv[3 * i + k] < lo[k]) lo[k] = wv[3 * i + k];
            if (wv[3 * i + k] > hi[k]) hi[k] = wv[3 * i + k];
        }
    double diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                       (hi[2] - lo[2]) * (hi[2] - lo[2]));
    if (!(diag > 0)) diag = 1;

    /* Components (union-find over the welded triangles). */
    mimic_uf_init(comp, nw);
    for (int t = 0; t < ntw; t++)
        for (int k = 0; k < 2; k++) {
            int x = mimic_uf_find(comp, wt[3 * t + k]), y = mimic_uf_find(comp, wt[3 * t + k + 1]);
            if (x != y) comp[x] = y;
        }
    for (int i = 0; i < nw; i++) comp[i] = mimic_uf_find(comp, i);
    mimic_normal_sums(P, NULL, m->tri, m->ntri, m->weld, nw, wn);
    for (int i = 0; i < nw; i++) csize[comp[i]]++;
    for (int i = 0; i < nw; i++) {
        double *x = wn + 3 * (size_t)i, l = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
        int body = csize[comp[i]] > RIGID_PIECE * nw;
        for (int k = 0; k < 3; k++) x[k] = l > 0 && body ? x[k] / l : 0;
    }

    if (ntw > 0 && (r = mimic_bvh_build(&bvh, wv, nw, wt, ntw, err))) goto done;
    if ((r = mimic_winding_tree_build(&wtree, P, m->tri, m->ntri, err))) goto done;
    nb = mimic_auto_skin_bones(s, jp, deforming, ntw > 0 ? &bvh : NULL, wtree, 1e-4 * diag, segs, owner, brg);
    if (nb == 0) { r = mimic_fail(err, MIMIC_ERR_INPUT, "auto skin: no deforming joints"); goto done; }
    int ncol = 0;
    for (int j = 0; j < n; j++) col[j] = -1;
    for (int b = 0; b < nb; b++) {
        memcpy(bones[b].a, segs + 6 * b, 3 * sizeof(double));
        memcpy(bones[b].b, segs + 6 * b + 3, 3 * sizeof(double));
        bones[b].owner = owner[b];
        bones[b].bridge = brg[b];
        if (col[owner[b]] < 0) col[owner[b]] = ncol++;
    }

    /* Nearest visible bones. */
    {
        vis_job jobs[64];
        pthread_t tid[64];
        int started[64] = {0};
        int failed = 0;
        for (int t = 0; t < threads; t++) {
            jobs[t] = (vis_job){.bvh = &bvh, .wv = wv, .wn = wn, .bones = bones, .nb = nb,
                                .lo = (int)((long)nw * t / threads), .hi = (int)((long)nw * (t + 1) / threads),
                                .eps = 1e-4 * diag, .near_b = near_b, .vis_b = vis_b, .tie_b = tie_b,
                                .near_d2 = near_d2, .vis_d2 = vis_d2};
        }
        if (ntw == 0) { /* no surface: nothing hides a bone */
            for (int i = 0; i < nw; i++) {
                double q[3], best = HUGE_VAL;
                for (int b = 0; b < nb; b++) {
                    double d = seg_dist2(wv + 3 * (size_t)i, &bones[b], q);
                    if (d < best) { best = d; near_b[i] = vis_b[i] = b; near_d2[i] = vis_d2[i] = d; }
                tie_b[i] = -1;
                }
            }
        } else {
            for (int t = 1; t < threads; t++) started[t] = pthread_create(&tid[t], NULL, vis_run, &jobs[t]) == 0;
            if (vis_run(&jobs[0])) failed = 1;
            for (int t = 1; t < threads; t++) {
                void *ret = NULL;
                if (started[t]) pthread_join(tid[t], &ret);
                else ret = vis_run(&jobs[t]);
                if (ret) failed = 1;
            }
        }
        if (failed) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    }
    for (int i = 0; i < nw; i++)
        if (vis_b[i] >= 0) comp_sees[comp[i]] = 1;

    /* Areas (a third of each incident triangle) and cotangent weights. */
    if (!cc_started) { cholmod_start(&cc); cc_started = 1; }
    T = cholmod_allocate_triplet((size_t)nw, (size_t)nw, 3 * (size_t)ntw + (size_t)nw, 1, CHOLMOD_REAL, &cc);
    if (!T) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    int *Ti = T->i, *Tj = T->j;
    double *Tx = T->x;
    double *diagv = mimic_calloc((size_t)nw, sizeof *diagv);
    if (!diagv) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    size_t nz = 0;
    double area_sum = 0;
    for (int t = 0; t < ntw; t++) {
        const int *v = wt + 3 * t;
        double e[3][3];   /* e[k]: edge opposite corner k, from v[k+1] to v[k+2] */
        for (int k = 0; k < 3; k++)
            for (int d = 0; d < 3; d++)
                e[k][d] = wv[3 * (size_t)v[(k + 2) % 3] + d] - wv[3 * (size_t)v[(k + 1) % 3] + d];
        double cr[3] = {e[0][1] * e[1][2] - e[0][2] * e[1][1], e[0][2] * e[1][0] - e[0][0] * e[1][2],
                        e[0][0] * e[1][1] - e[0][1] * e[1][0]};
        double twice = sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
        for (int k = 0; k < 3; k++) area[v[k]] += twice / 6;
        area_sum += twice / 2;
        for (int k = 0; k < 3; k++) {
            /* The angle at corner k is between the edges to its neighbours:
               −e[k+2] (v[k]→v[k+1]) and e[k+1] (v[k]→v[k+2]). */
            const double *u = e[(k + 2) % 3], *w = e[(k + 1) % 3];
            double dot = -(u[0] * w[0] + u[1] * w[1] + u[2] * w[2]);
            double cot = twice > 0 ? dot / twice : COT_MIN;
            cot = cot < COT_MIN ? COT_MIN : cot > COT_MAX ? COT_MAX : cot;
            int a = v[(k + 1) % 3], b = v[(k + 2) % 3];
            double wgt = 0.5 * cot;
            Ti[nz] = a < b ? a : b;
            Tj[nz] = a < b ? b : a;
            Tx[nz++] = -wgt;
            diagv[a] += wgt;
            diagv[b] += wgt;
        }
    }
    /* Isolated or zero-area vertices keep a small area so H pins them. */
    double amin = 1e-6 * (ntw > 0 && area_sum > 0 ? area_sum / nw : diag * diag);
    double dmin2 = 1e-6 * diag * diag;
    X = mimic_calloc((size_t)nw * (size_t)(ncol > 0 ? ncol : 1), sizeof *X);
    B = cholmod_zeros((size_t)nw, (size_t)ncol, CHOLMOD_REAL, &cc);
    if (!X || !B) { free(diagv); r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    double *bx = B->x;
    for (int i = 0; i < nw; i++) {
        int b = vis_b[i] >= 0 ? vis_b[i] : comp_sees[comp[i]] ? -1 : near_b[i];
        double d2 = vis_b[i] >= 0 ? vis_d2[i] : near_d2[i];
        double ai = area[i] > amin ? area[i] : amin;
        double h = b >= 0 ? ai * heat / (d2 > dmin2 ? d2 : dmin2) : 0;
        Ti[nz] = Tj[nz] = i;
        Tx[nz++] = diagv[i] + h;
        if (b >= 0 && vis_b[i] >= 0 && tie_b[i] >= 0) {
            bx[(size_t)col[bones[b].owner] * B->d + (size_t)i] = h / 2;
            bx[(size_t)col[bones[tie_b[i]].owner] * B->d + (size_t)i] += h / 2;
        } else if (b >= 0) bx[(size_t)col[bones[b].owner] * B->d + (size_t)i] = h;
    }
    free(diagv);
    T->nnz = nz;
    A = cholmod_triplet_to_sparse(T, nz, &cc);
    L = A ? cholmod_analyze(A, &cc) : NULL;
    if (!L || !cholmod_factorize(A, L, &cc) || cc.status != CHOLMOD_OK) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "auto skin: the heat system is singular (CHOLMOD status %d)",
                       cc.status);
        goto done;
    }
    Xd = cholmod_solve(CHOLMOD_A, L, B, &cc);
    if (!Xd) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "auto skin: solve failed"); goto done; }
    for (int c = 0; c < ncol; c++)
        for (int i = 0; i < nw; i++) X[(size_t)i * ncol + c] = ((double *)Xd->x)[(size_t)c * Xd->d + (size_t)i];
    if ((r = rigid_pieces(X, nw, ncol, comp, csize, wv, col, s, jp, err))) goto done;
    r = mimic_auto_skin_finish(m, X, ncol, col, n, kmax, out, err);
done:
    if (Xd) cholmod_free_dense(&Xd, &cc);
    if (B) cholmod_free_dense(&B, &cc);
    if (L) cholmod_free_factor(&L, &cc);
    if (A) cholmod_free_sparse(&A, &cc);
    if (T) cholmod_free_triplet(&T, &cc);
    if (cc_started) cholmod_finish(&cc);
    mimic_bvh_free(&bvh);
    free(jp); free(segs); free(owner); free(brg); free(bones); free(col); free(wv); free(area); free(wt);
    mimic_winding_tree_free(wtree);
    free(wn);
    free(near_b); free(vis_b); free(tie_b); free(near_d2); free(vis_d2); free(comp); free(csize); free(comp_sees); free(set);
    free(X);
    return r;
}

mimic_result mimic_auto_skin_finish(const mimic_mesh *m, const double *X, int ncol, const int *col,
                                    int njoints, int kmax, mimic_skin *out, mimic_error *err) {
    int nw = m->nwelded;
    int *cj = mimic_calloc((size_t)(ncol > 0 ? ncol : 1), sizeof *cj);   /* column -> joint */
    int *cnt = mimic_calloc((size_t)nw, sizeof *cnt);
    int *wj = mimic_calloc((size_t)nw * (size_t)kmax, sizeof *wj);
    float *ww = mimic_calloc((size_t)nw * (size_t)kmax, sizeof *ww);
    if (!cj || !cnt || !wj || !ww) {
        free(cj); free(cnt); free(wj); free(ww);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int j = 0; j < njoints; j++)
        if (col[j] >= 0) cj[col[j]] = j;
    for (int i = 0; i < nw; i++) {
        const double *x = X + (size_t)i * ncol;
        int top[64];
        double tw[64];
        int k = 0, K = kmax < 64 ? kmax : 64;
        /* The K largest of the weights raised to the 4th power (see the
           file comment), by insertion. */
        for (int c = 0; c < ncol; c++) {
            double v = x[c];
            if (!(v > 1e-6)) continue;
            v = v * v * v * v;
            int at = k < K ? k++ : K;
            if (at == K) {
                if (v <= tw[K - 1]) continue;
                at = K - 1;
            }
            while (at > 0 && tw[at - 1] < v) { tw[at] = tw[at - 1]; top[at] = top[at - 1]; at--; }
            tw[at] = v;
            top[at] = c;
        }
        if (k == 0) { /* no positive weight (cannot happen with H > 0 nearby): the largest */
            int best = 0;
            for (int c = 1; c < ncol; c++) if (x[c] > x[best]) best = c;
            top[0] = best; tw[0] = 1; k = 1;
        }
        double sum = 0;
        for (int a = 0; a < k; a++) sum += tw[a];
        cnt[i] = k;
        for (int a = 0; a < k; a++) {
            wj[(size_t)i * kmax + a] = cj[top[a]];
            ww[(size_t)i * kmax + a] = (float)(tw[a] / sum);
        }
    }
    out->nv = m->nv;
    out->start = mimic_calloc((size_t)m->nv + 1, sizeof *out->start);
    size_t total = 0;
    for (int i = 0; i < m->nv; i++) total += (size_t)cnt[m->weld[i]];
    out->joint = mimic_calloc(total, sizeof *out->joint);
    out->weight = mimic_calloc(total, sizeof *out->weight);
    if (!out->start || !out->joint || !out->weight) {
        mimic_skin_free(out);
        free(cj); free(cnt); free(wj); free(ww);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    size_t at = 0;
    for (int i = 0; i < m->nv; i++) {
        int w = m->weld[i];
        out->start[i] = (int)at;
        for (int a = 0; a < cnt[w]; a++) {
            out->joint[at] = wj[(size_t)w * kmax + a];
            out->weight[at++] = ww[(size_t)w * kmax + a];
        }
    }
    out->start[m->nv] = (int)at;
    free(cj); free(cnt); free(wj); free(ww);
    return MIMIC_OK;
}
