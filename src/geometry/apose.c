/* The separated calibration pose (A-pose) made through the rig. A harmonic
 * map is smooth across any gap without a singularity in it, so a bind pose
 * with hands resting on the thighs cannot be fitted (measured: 48–76% max
 * error on BCN_Epileptic); both characters are therefore calibrated in one
 * pose whose limbs stand clear of the body. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

static void lower(const char *s, char *out)
{
    size_t k = 0;
    for (; s[k] && k + 1 < MIMIC_NAME_MAX; k++) out[k] = (char)tolower((unsigned char)s[k]);
    out[k] = 0;
}

static int has_side(const char *n)
{
    size_t len = strlen(n);
    if (strstr(n, "left") || strstr(n, "right")) return 1;
    return len >= 2 && (n[len - 2] == '.' || n[len - 2] == '_') &&
           (n[len - 1] == 'l' || n[len - 1] == 'r');
}

/* Limb roots by name: 2 an upper arm, 1 … 3 a thigh by preference
 * (thigh/upleg over a sided "hip"), 0 anything else. */
static int limb_kind(const char *name, int *priority)
{
    char n[MIMIC_NAME_MAX];
    lower(name, n);
    *priority = 0;
    static const char *not_arm[] = {"fore", "lower", "ik", "twist", "roll", "hand", "goal", "null", "finger"};
    if (strstr(n, "arm")) {
        for (size_t k = 0; k < sizeof not_arm / sizeof *not_arm; k++)
            if (strstr(n, not_arm[k])) return 0;
        return 1;
    }
    if (strstr(n, "thigh") || strstr(n, "upleg") || strstr(n, "up_leg")) {
        *priority = 2;
        return 2;
    }
    if (strstr(n, "hip") && !strstr(n, "hips") && has_side(n)) {
        *priority = 1;
        return 2;
    }
    return 0;
}

/* The child continuing a limb: the one with the most descendants. */
static int main_child(const mimic_skeleton *s, int j)
{
    int best = -1, best_n = -1;
    for (int k = j + 1; k < s->njoints; k++) {
        if (s->joints[k].parent != j) continue;
        int n = 0;
        for (int d = k + 1; d < s->njoints; d++) {
            int a = s->joints[d].parent;
            while (a > k) a = s->joints[a].parent;
            if (a == k) n++;
        }
        double *p = s->joints[k].pos, *q = s->joints[j].pos;
        double len = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
        if (len > 0 && n > best_n) {
            best = k;
            best_n = n;
        }
    }
    return best;
}

static int is_descendant(const mimic_skeleton *s, int k, int j)
{
    for (int a = k; a >= 0; a = s->joints[a].parent)
        if (a == j) return 1;
    return 0;
}

/* Rotation matrix (3×3 row-major) taking unit a to unit b, minimal angle. */
static void rotation_between(const double a[3], const double b[3], double R[9])
{
    double v[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
    double c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    double K[9] = {0, -v[2], v[1], v[2], 0, -v[0], -v[1], v[0], 0}, K2[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double x = 0;
            for (int k = 0; k < 3; k++) x += K[3 * i + k] * K[3 * k + j];
            K2[3 * i + j] = x;
        }
    double f = c > -1 + 1e-12 ? 1 / (1 + c) : 0;
    for (int i = 0; i < 9; i++) R[i] = (i % 4 == 0) + K[i] + K2[i] * f;
}

static double dist2(const double a[3], const double b[3])
{
    return (a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]);
}

static void normalize(double v[3])
{
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (n > 0)
        for (int k = 0; k < 3; k++) v[k] /= n;
}

int mimic_apose(const mimic_character *c, double *globals_out, double *verts)
{
    return mimic_pose_limbs(c, 45, 8, globals_out, verts);
}

int mimic_pose_limbs(const mimic_character *c, double arm_deg, double thigh_deg, double *globals_out,
                     double *verts)
{
    const mimic_skeleton *s = &c->skel;
    int m = s->njoints, done = 0;
    double *g = mimic_calloc((size_t)(m ? m : 1) * 16, sizeof(double));
    unsigned char *moved = mimic_calloc((size_t)(m ? m : 1), 1);
    if (!g || !moved) {
        free(g);
        free(moved);
        return 0;
    }
    /* "Sits on": within 1e-4 of the skeleton's extent. */
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int j = 0; j < m; j++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], s->joints[j].pos[k]);
            hi[k] = fmax(hi[k], s->joints[j].pos[k]);
        }
    double ext = m ? fmax(hi[0] - lo[0], fmax(hi[1] - lo[1], hi[2] - lo[2])) : 0;
    double tol2 = 1e-8 * ext * ext;
    mimic_pose_globals(s, NULL, 0, g);
    double up[3] = {0, 0, 0};
    up[mimic_up_axis(c->up)] = mimic_up_sign(c->up);
    const double *root = m ? s->joints[0].pos : up;
    /* Lateral axis: the horizontal spread of the upper-arm / thigh joints. */
    double lat[3] = {0, 0, 0};
    int pr;
    for (int j = 0; j < m; j++)
        if (limb_kind(s->joints[j].name, &pr)) {
            double d[3];
            for (int k = 0; k < 3; k++) d[k] = g[16 * j + 4 * k + 3] - root[k];
            double h = d[0] * up[0] + d[1] * up[1] + d[2] * up[2];
            for (int k = 0; k < 3; k++) d[k] -= h * up[k];
            /* Align signs so left and right add up. */
            double sgn = d[0] * lat[0] + d[1] * lat[1] + d[2] * lat[2] < 0 ? -1 : 1;
            for (int k = 0; k < 3; k++) lat[k] += sgn * d[k];
        }
    normalize(lat);
    for (int j = 0; j < m && (lat[0] || lat[1] || lat[2]); j++) {
        int kind = limb_kind(s->joints[j].name, &pr), skip = 0;
        /* A sided "hip" above a "thigh" is a pelvis bone, not the leg. */
        for (int k = j + 1; k < m && kind && !skip; k++) {
            int pk;
            if (is_descendant(s, k, j) && limb_kind(s->joints[k].name, &pk) == kind && pk > pr) skip = 1;
        }
        if (kind == 2 && thigh_deg < 0) skip = 1;
        int ch = kind && !skip ? main_child(s, j) : -1;
        if (ch < 0) continue;
        double p[3], d[3], side[3];
        for (int k = 0; k < 3; k++) {
            p[k] = g[16 * j + 4 * k + 3];
            d[k] = g[16 * ch + 4 * k + 3] - p[k];
        }
        normalize(d);
        double o = 0;
        for (int k = 0; k < 3; k++) o += (p[k] - root[k]) * lat[k];
        for (int k = 0; k < 3; k++) side[k] = o < 0 ? -lat[k] : lat[k];
        double fwd[3] = {up[1] * side[2] - up[2] * side[1], up[2] * side[0] - up[0] * side[2],
                         up[0] * side[1] - up[1] * side[0]};
        double t[3];
        if (kind == 1) { /* arm: arm_deg below horizontal, in the frontal plane */
            double ca = cos(arm_deg * M_PI / 180), sa = sin(arm_deg * M_PI / 180);
            for (int k = 0; k < 3; k++) t[k] = ca * side[k] - sa * up[k];
        } else { /* thigh: thigh_deg outward, forward tilt kept */
            double f = d[0] * fwd[0] + d[1] * fwd[1] + d[2] * fwd[2];
            double sl = sin(thigh_deg * M_PI / 180), rest = 1 - sl * sl - f * f;
            double dn = rest > 0 ? sqrt(rest) : 0;
            for (int k = 0; k < 3; k++) t[k] = sl * side[k] + f * fwd[k] - dn * up[k];
            normalize(t);
        }
        double R[9], M[16];
        rotation_between(d, t, R);
        /* M = T(p) R T(−p), applied to the whole subtree of j. */
        for (int i = 0; i < 3; i++) {
            double acc = p[i];
            for (int k = 0; k < 3; k++) {
                M[4 * i + k] = R[3 * i + k];
                acc -= R[3 * i + k] * p[k];
            }
            M[4 * i + 3] = acc;
        }
        M[12] = M[13] = M[14] = 0;
        M[15] = 1;
        /* The limb's subtree, and the joints outside it that sit on one of
           its joints in the bind pose with their subtrees: IK goals and
           helpers (snoutx10k's and mrfixit's hands are skinned to HandGoal,
           under ArmIK under the spine, placed on the hand joint), which must
           follow the limb or the hand stays behind, torn from the wrist. */
        for (int k = 0; k < m; k++) moved[k] = k >= j && is_descendant(s, k, j);
        for (int k = 0; k < m; k++) {
            if (moved[k]) continue;
            for (int l = j + 1; l < m && !moved[k]; l++)
                if (l != k && is_descendant(s, l, j) && !is_descendant(s, l, k) &&
                    dist2(s->joints[k].pos, s->joints[l].pos) <= tol2)
                    for (int d = k; d < m; d++)
                        if (is_descendant(s, d, k)) moved[d] = 1;
        }
        for (int k = 0; k < m; k++)
            if (moved[k]) mimic_mat4_mul(g + 16 * k, M, g + 16 * k);
        done++;
    }
    if (globals_out) memcpy(globals_out, g, (size_t)m * 16 * sizeof(double));
    if (verts) {
        float *f = mimic_calloc(3 * (size_t)c->mesh.nv, sizeof(float));
        if (f) {
            mimic_skin_positions(c, g, f);
            for (size_t i = 0; i < 3 * (size_t)c->mesh.nv; i++) verts[i] = f[i];
            free(f);
        }
    }
    free(g);
    free(moved);
    return done;
}
