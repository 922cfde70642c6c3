/* Body-part segmentation: bones → seeds by visibility → geodesic region
 * growing → parts by joint names (or skeleton topology). See segment.h. */
#include "context/segment.h"
#include <ctype.h>
#include <stdio.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "geometry/bvh.h"
#include "geometry/grid.h"
#include "io/ply_write.h"
#include "util/util.h"

static const char *const part_names[MIMIC_PART_COUNT] = {
    "head", "torso", "upper_arm_l", "upper_arm_r", "forearm_l", "forearm_r", "hand_l",
    "hand_r", "thigh_l", "thigh_r", "shin_l", "shin_r", "foot_l", "foot_r"
};

const char *mimic_part_name(int part) {
    return part >= 0 && part < MIMIC_PART_COUNT ? part_names[part] : "?";
}

void mimic_parts_free(mimic_parts *p) {
    if (!p) return;
    free(p->vertex_part);
    free(p->vertex_joint);
    free(p->joint_part);
    memset(p, 0, sizeof *p);
}

/* ------------------------------------------------------------ names */

/* Kinds a name can state; the ambiguous ones are resolved by the parent. */
enum { K_NONE, K_HEAD, K_TORSO, K_CLAV, K_UPARM, K_ARM, K_FOREARM, K_HAND, K_HIP, K_THIGH,
       K_LEG, K_SHIN, K_FOOT };

/* Limb parts come in L/R pairs: part = base + side (0 left, 1 right). */
static int sided(int base, int side) { return base + side; }
static int is_sided(int part) { return part >= MIMIC_PART_UPPER_ARM_L; }
static int part_side(int part) { return (part - MIMIC_PART_UPPER_ARM_L) & 1; }
static int part_base(int part) { return part - part_side(part); }

static int has(const char *s, const char *const *words) {
    for (; *words; words++)
        if (strstr(s, *words)) return 1;
    return 0;
}

/* Splits the name into lower-case tokens at non-alphanumerics, lower→upper
 * case changes and letter↔digit changes; finds the side token and returns
 * the kind of the remaining letters joined. *side: 0 left, 1 right, -1 none. */
static int classify_name(const char *name, int *side) {
    char tok[16][MIMIC_NAME_MAX];
    int nt = 0, len = 0;
    for (const char *c = name; *c && nt < 16; c++) {
        int alnum = isalnum((unsigned char)*c);
        int split = !alnum;
        if (alnum && len > 0) {
            char prev = c[-1];
            if (islower((unsigned char)prev) && isupper((unsigned char)*c)) split = 1;
            if (!!isdigit((unsigned char)prev) != !!isdigit((unsigned char)*c)) split = 1;
        }
        if (split && len > 0) { tok[nt][len] = 0; nt++; len = 0; }
        if (alnum && nt < 16 && len < MIMIC_NAME_MAX - 1)
            tok[nt][len++] = (char)tolower((unsigned char)*c);
    }
    if (len > 0 && nt < 16) { tok[nt][len] = 0; nt++; }
    static const char *const hand[] = { "hand", "wrist", "finger", "thumb", "index", "middle",
        "ring", "pinky", "little", "palm", "carpal", NULL };
    static const char *const foot[] = { "foot", "toe", "ankle", "heel", "feet", "tarsal", NULL };
    static const char *const forearm[] = { "forearm", "lowerarm", "loarm", "elbow", "radius",
        "ulna", NULL };
    static const char *const shin[] = { "shin", "calf", "knee", "lowerleg", "loleg", "tibia", NULL };
    static const char *const thigh[] = { "thigh", "upleg", "upperleg", "femur", NULL };
    static const char *const uparm[] = { "upperarm", "uparm", "humerus", "bicep", NULL };
    static const char *const clav[] = { "shoulder", "shldr", NULL };
    static const char *const head[] = { "head", "neck", "skull", "jaw", "eye", "nose", "face",
        "brow", "lip", "tongue", "teeth", "chin", "cheek", "mouth", NULL };
    static const char *const torso[] = { "spine", "chest", "torso", "pelvis", "abdomen", "belly",
        "waist", "clavicle", "collar", "breast", "rib", "stomach", NULL };
    static const char *const limbs[] = { "hand", "foot", "arm", "leg", "shldr", "shoulder", "thigh",
        "shin", "calf", "knee", "hip", "elbow", "wrist", "ankle", "toe", "finger", "thumb",
        "humerus", "femur", "clavicle", "collar", NULL };
    *side = -1;
    char joined[MIMIC_NAME_MAX * 2] = "";
    for (int t = 0; t < nt; t++) {
        const char *w = tok[t];
        if (!strcmp(w, "l") || !strcmp(w, "left") || !strcmp(w, "lf") || !strcmp(w, "lft")) {
            *side = 0; continue;
        }
        if (!strcmp(w, "r") || !strcmp(w, "right") || !strcmp(w, "rt") || !strcmp(w, "rgt")) {
            *side = 1; continue;
        }
        /* "lhand", "rThigh" (CMU BVH style): a side letter glued to a limb word. */
        if ((w[0] == 'l' || w[0] == 'r') && w[1] && *side < 0) {
            for (const char *const *k = limbs; *k; k++)
                if (!strncmp(w + 1, *k, strlen(*k))) { *side = w[0] == 'r'; w++; break; }
        }
        if (strlen(joined) + strlen(w) < sizeof joined) strcat(joined, w);
    }
    if (has(joined, hand)) return K_HAND;
    if (has(joined, foot)) return K_FOOT;
    if (has(joined, forearm)) return K_FOREARM;
    if (has(joined, shin)) return K_SHIN;
    if (has(joined, thigh)) return K_THIGH;
    if (has(joined, uparm)) return K_UPARM;
    if (has(joined, clav)) return K_CLAV;
    if (has(joined, head)) return K_HEAD;
    if (has(joined, torso)) return K_TORSO;
    if (strstr(joined, "hip")) return K_HIP;
    if (strstr(joined, "leg")) return K_LEG;
    if (strstr(joined, "arm")) return K_ARM;
    return K_NONE;
}

/* The up axis (0..2), and in *sign its direction (heights below are
 * sign · coordinate); UNKNOWN: the longer joint extent of y and z, upward. */
static int resolve_up(const mimic_skeleton *s, mimic_up up, double *sign) {
    *sign = mimic_up_sign(up);
    if (up) return mimic_up_axis(up);
    double lo[3] = { DBL_MAX, DBL_MAX, DBL_MAX }, hi[3] = { -DBL_MAX, -DBL_MAX, -DBL_MAX };
    for (int j = 0; j < s->njoints; j++)
        for (int k = 0; k < 3; k++) {
            if (s->joints[j].pos[k] < lo[k]) lo[k] = s->joints[j].pos[k];
            if (s->joints[j].pos[k] > hi[k]) hi[k] = s->joints[j].pos[k];
        }
    return hi[2] - lo[2] > hi[1] - lo[1] ? 2 : 1;
}

/* The lateral axis: of the two horizontal axes, the one along which the
 * joints spread most (arms and legs are side by side). */
static int lateral_axis(const mimic_skeleton *s, int upax) {
    int a = (upax + 1) % 3, b = (upax + 2) % 3;
    double ea = 0, eb = 0, r[3];
    memcpy(r, s->joints[0].pos, sizeof r);
    for (int j = 0; j < s->njoints; j++) {
        ea = fmax(ea, fabs(s->joints[j].pos[a] - r[a]));
        eb = fmax(eb, fabs(s->joints[j].pos[b] - r[b]));
    }
    return ea >= eb ? a : b;
}

/* Root of the largest tree: the reference for sides. */
static int main_root(const mimic_skeleton *s, int *size) {
    for (int j = 0; j < s->njoints; j++) size[j] = 1;
    for (int j = s->njoints - 1; j >= 0; j--)
        if (s->joints[j].parent >= 0) size[s->joints[j].parent] += size[j];
    int best = 0;
    for (int j = 0; j < s->njoints; j++)
        if (s->joints[j].parent < 0 && size[j] > size[best]) best = j;
    return best;
}

static int parent_of(const mimic_skeleton *s, int j) {
    int p = s->joints[j].parent;
    return p >= 0 && p < j ? p : -1;
}

/* Returns the number of distinct sided parts the names gave. */
static int parts_from_names(const mimic_skeleton *s, int lat, double left_sign, const double *root,
                            int *jp) {
    int n = s->njoints;
    int *kind = mimic_calloc((size_t)n, sizeof *kind), *side = mimic_calloc((size_t)n, sizeof *side);
    if (!kind || !side) { free(kind); free(side); return 0; }
    for (int j = 0; j < n; j++) kind[j] = classify_name(s->joints[j].name, &side[j]);
    unsigned seen = 0;
    for (int j = 0; j < n; j++) {
        int p = parent_of(s, j), pp = p >= 0 ? jp[p] : MIMIC_PART_TORSO;
        int pbase = is_sided(pp) ? part_base(pp) : pp;
        int base;
        switch (kind[j]) {
        case K_HEAD: base = MIMIC_PART_HEAD; break;
        case K_TORSO: base = MIMIC_PART_TORSO; break;
        case K_UPARM: base = MIMIC_PART_UPPER_ARM_L; break;
        case K_FOREARM: base = MIMIC_PART_FOREARM_L; break;
        case K_HAND: base = MIMIC_PART_HAND_L; break;
        case K_THIGH: base = MIMIC_PART_THIGH_L; break;
        case K_SHIN: base = MIMIC_PART_SHIN_L; break;
        case K_FOOT: base = MIMIC_PART_FOOT_L; break;
        case K_CLAV: {
            /* "Shoulder" is a clavicle (mixamo) unless a forearm hangs off it (CMU lShldr). */
            base = MIMIC_PART_TORSO;
            for (int c = j + 1; c < n; c++)
                if (s->joints[c].parent == j && kind[c] == K_FOREARM) base = MIMIC_PART_UPPER_ARM_L;
            break;
        }
        case K_ARM:
            base = pbase == MIMIC_PART_UPPER_ARM_L || pbase == MIMIC_PART_FOREARM_L
                       ? MIMIC_PART_FOREARM_L : pbase == MIMIC_PART_HAND_L ? MIMIC_PART_HAND_L
                       : MIMIC_PART_UPPER_ARM_L;
            break;
        case K_LEG:
            base = pbase == MIMIC_PART_THIGH_L || pbase == MIMIC_PART_SHIN_L ? MIMIC_PART_SHIN_L
                   : pbase == MIMIC_PART_FOOT_L ? MIMIC_PART_FOOT_L : MIMIC_PART_THIGH_L;
            break;
        case K_HIP: {
            /* A sided hip above a thigh is the pelvis bone (CMU LHipJoint). */
            base = side[j] >= 0 ? MIMIC_PART_THIGH_L : MIMIC_PART_TORSO;
            for (int c = j + 1; c < n; c++)
                if (s->joints[c].parent == j && kind[c] == K_THIGH) base = MIMIC_PART_TORSO;
            break;
        }
        default: jp[j] = pp; continue;  /* unknown: inherits (tails, ears, props) */
        }
        if (base >= MIMIC_PART_UPPER_ARM_L) {
            int sd = side[j];
            if (sd < 0 && is_sided(pp)) sd = part_side(pp);
            if (sd < 0) sd = (s->joints[j].pos[lat] - root[lat]) * left_sign >= 0 ? 0 : 1;
            jp[j] = sided(base, sd);
            seen |= 1u << jp[j];
        } else {
            jp[j] = base;
        }
    }
    free(kind);
    free(side);
    int distinct = 0;
    for (int p = 0; p < MIMIC_PART_COUNT; p++) distinct += (seen >> p) & 1;
    return distinct;
}

/* ------------------------------------------------------------ geometric fallback */

/* A leg's ankle: the first joint of its chain below this fraction of the
 * hip's height above the floor (the lowest joint). A limb hangs on one side
 * when its lateral offset from the root passes SIDE_TOL of the skeleton's
 * height. Measured: BCN_Epileptic's joints whose fallback part equals the
 * named one, 52 of 54 for ANKLE_HEIGHT 0.10 to 0.30 (0.05: 50) and SIDE_TOL
 * 0.01 to 0.05 (0.08: 35); both sit inside those plateaus. (mrfixit and
 * snoutx10k: 17 of 75 for every value tried: their IK and helper joints
 * defeat the fallback, and their names make it unneeded.) */
#define ANKLE_HEIGHT 0.15
#define SIDE_TOL 0.03

static double jdist(const mimic_skeleton *s, int a, int b) {
    const double *p = s->joints[a].pos, *q = s->joints[b].pos;
    return sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                (p[2] - q[2]) * (p[2] - q[2]));
}

/* 1 if a is j or one of its descendants. */
static int descends(const mimic_skeleton *s, int a, int j) {
    while (a > j) a = parent_of(s, a);
    return a == j;
}

/* Sets jp for the subtree of j to part. */
static void paint_subtree(const mimic_skeleton *s, int j, int part, int *jp) {
    for (int c = j; c < s->njoints; c++)
        if (descends(s, c, j)) jp[c] = part;
}

/* A limb rooted at `base`: its longest chain from base to the farthest leaf
 * (by distance from base); splits it at the two "middle" joints found by
 * rule and paints the three segments (proximal, middle, distal subtree). */
static void paint_limb(const mimic_skeleton *s, int base, int is_leg, int side, int upax,
                       double ups, double floor_h, int *jp) {
    int n = s->njoints;
    int far = base;
    double fd = -1;
    for (int c = base; c < n; c++) {
        if (!descends(s, c, base)) continue;
        double d = jdist(s, base, c);
        if (d > fd) { fd = d; far = c; }
    }
    int chain[256], len = 0;
    for (int a = far; len < 256; a = s->joints[a].parent) {
        chain[len++] = a;
        if (a == base) break;
    }
    for (int i = 0; i < len / 2; i++) { int t = chain[i]; chain[i] = chain[len - 1 - i]; chain[len - 1 - i] = t; }
    double *arc = mimic_calloc((size_t)len, sizeof *arc);
    if (!arc) return;
    for (int i = 1; i < len; i++) arc[i] = arc[i - 1] + jdist(s, chain[i - 1], chain[i]);
    int distal = len - 1;   /* wrist / ankle index */
    if (is_leg) {
        double hb = ups * s->joints[base].pos[upax] - floor_h;
        for (int i = 1; i < len; i++)
            if (ups * s->joints[chain[i]].pos[upax] - floor_h < ANKLE_HEIGHT * hb) { distal = i; break; }
    } else {
        int found = 0;
        for (int i = 1; i < len && !found; i++) {
            int kids = 0;
            for (int c = chain[i] + 1; c < n; c++) kids += s->joints[c].parent == chain[i];
            if (kids >= 2 && arc[i] > 0.5 * arc[len - 1]) { distal = i; found = 1; }
        }
        if (!found && len >= 3 && arc[len - 1] - arc[len - 2] < 0.5 * (arc[len - 2] - arc[len - 3]))
            distal = len - 2;
    }
    /* The elbow/knee: the joint nearest 55% (arm: a clavicle may precede the
     * shoulder) or 50% (leg) of the arc to the wrist/ankle. */
    int mid = distal > 1 ? 1 : distal;
    double target = (is_leg ? 0.5 : 0.55) * arc[distal], best = DBL_MAX;
    for (int i = 1; i < distal; i++)
        if (fabs(arc[i] - target) < best) { best = fabs(arc[i] - target); mid = i; }
    int p0 = is_leg ? MIMIC_PART_THIGH_L : MIMIC_PART_UPPER_ARM_L;
    int p1 = is_leg ? MIMIC_PART_SHIN_L : MIMIC_PART_FOREARM_L;
    int p2 = is_leg ? MIMIC_PART_FOOT_L : MIMIC_PART_HAND_L;
    paint_subtree(s, base, sided(p0, side), jp);
    paint_subtree(s, chain[mid], sided(p1, side), jp);
    paint_subtree(s, chain[distal], sided(p2, side), jp);
    free(arc);
}

static void parts_from_topology(const mimic_skeleton *s, int upax, double ups, int lat,
                                double left_sign, int root, int *jp) {
    int n = s->njoints;
    for (int j = 0; j < n; j++) jp[j] = MIMIC_PART_TORSO;
    double floor_h = DBL_MAX;
    for (int j = 0; j < n; j++) floor_h = fmin(floor_h, ups * s->joints[j].pos[upax]);
    /* Spine: path from the root to its highest descendant leaf. */
    int top = root;
    for (int j = root; j < n; j++) {
        if (descends(s, j, root) && ups * s->joints[j].pos[upax] > ups * s->joints[top].pos[upax]) top = j;
    }
    unsigned char *on_spine = mimic_calloc((size_t)n, 1);
    if (!on_spine) return;
    for (int a = top; a >= 0; a = s->joints[a].parent) {
        on_spine[a] = 1;
        if (a == root) break;
    }
    /* Limbs: subtrees hanging off the spine. A subtree reaching both sides
     * (a lower pelvis carrying both legs) is torso: its children are the
     * candidates instead. Score by reach: lowest point (legs) and lateral
     * extent (arms). */
    double hmax = -DBL_MAX;
    for (int j = 0; j < n; j++) hmax = fmax(hmax, ups * s->joints[j].pos[upax]);
    double side_tol = SIDE_TOL * (hmax - floor_h);
    int limb[64], nl = 0, stack[64], ns = 0;
    double low[64], reach[64], offs[64];
    for (int c = 0; c < n && ns < 64; c++) {
        int p = parent_of(s, c);
        if (p >= 0 && on_spine[p] && !on_spine[c]) stack[ns++] = c;
    }
    while (ns > 0 && nl < 64) {
        int c = stack[--ns];
        double lo = DBL_MAX, rc = 0, off = 0, neg = 0, pos = 0;
        int cnt = 0;
        for (int d = c; d < n; d++) {
            if (!descends(s, d, c)) continue;
            lo = fmin(lo, ups * s->joints[d].pos[upax]);
            double o = s->joints[d].pos[lat] - s->joints[root].pos[lat];
            rc = fmax(rc, fabs(o));
            neg = fmin(neg, o);
            pos = fmax(pos, o);
            off += o;
            cnt++;
        }
        if (neg < -side_tol && pos > side_tol) {
            for (int d = c + 1; d < n && ns < 64; d++)
                if (parent_of(s, d) == c) stack[ns++] = d;
            continue;
        }
        limb[nl] = c; low[nl] = lo; reach[nl] = rc; offs[nl] = off / cnt; nl++;
    }
    int used[64] = { 0 };
    for (int leg = 0; leg < 2; leg++) {
        int b = -1;
        for (int i = 0; i < nl; i++)
            if (!used[i] && (b < 0 || low[i] < low[b])) b = i;
        if (b < 0) break;
        used[b] = 1;
        paint_limb(s, limb[b], 1, offs[b] * left_sign >= 0 ? 0 : 1, upax, ups, floor_h, jp);
    }
    for (int arm = 0; arm < 2; arm++) {
        int b = -1;
        for (int i = 0; i < nl; i++)
            if (!used[i] && (b < 0 || reach[i] > reach[b])) b = i;
        if (b < 0) break;
        used[b] = 1;
        paint_limb(s, limb[b], 0, offs[b] * left_sign >= 0 ? 0 : 1, upax, ups, floor_h, jp);
    }
    /* Head: spine joints above the highest arm attachment, with what hangs
     * off them (jaw, eyes). */
    double shoulder = -DBL_MAX;
    for (int i = 0; i < nl; i++)
        if (used[i] && is_sided(jp[limb[i]]) &&
            part_base(jp[limb[i]]) == MIMIC_PART_UPPER_ARM_L)
            shoulder = fmax(shoulder, ups * s->joints[parent_of(s, limb[i])].pos[upax]);
    for (int j = 0; j < n; j++) {
        if (on_spine[j] && shoulder > -DBL_MAX && ups * s->joints[j].pos[upax] > shoulder)
            jp[j] = MIMIC_PART_HEAD;
        else if (!on_spine[j] && parent_of(s, j) >= 0 && jp[j] == MIMIC_PART_TORSO &&
                 jp[parent_of(s, j)] == MIMIC_PART_HEAD)
            jp[j] = MIMIC_PART_HEAD;
    }
    free(on_spine);
}

int mimic_joint_parts(const mimic_skeleton *s, mimic_up up, int force_geometric, int *jp) {
    int n = s->njoints;
    if (n <= 0) return 0;
    double ups;
    int upax = resolve_up(s, up, &ups), lat = lateral_axis(s, upax);
    int *size = mimic_calloc((size_t)n, sizeof *size);
    if (!size) { for (int j = 0; j < n; j++) jp[j] = MIMIC_PART_TORSO; return 0; }
    int root = main_root(s, size);
    free(size);
    const double *rp = s->joints[root].pos;
    /* Which lateral sign is the character's left: from sided names when
     * there are any, else +lateral (y-up facing +z and z-up facing -y both
     * have their left at +x). */
    double left_sign = 0;
    for (int j = 0; j < n; j++) {
        int sd, k = classify_name(s->joints[j].name, &sd);
        if (k != K_NONE && sd >= 0) left_sign += (sd == 0 ? 1 : -1) * (s->joints[j].pos[lat] - rp[lat]);
    }
    left_sign = left_sign < 0 ? -1 : 1;
    if (!force_geometric && parts_from_names(s, lat, left_sign, rp, jp) >= 4) return 1;
    parts_from_topology(s, upax, ups, lat, left_sign, root, jp);
    return 0;
}

void mimic_deforming_joints(const mimic_character *c, unsigned char *def) {
    int n = c->skel.njoints;
    int skinned = c->skin.nv > 0 && c->skin.start;
    for (int j = 0; j < n; j++) def[j] = !skinned;
    if (!skinned) return;
    for (int i = 0; i < c->skin.nv; i++)
        for (int k = c->skin.start[i]; k < c->skin.start[i + 1]; k++)
            if (c->skin.joint[k] >= 0 && c->skin.joint[k] < n && c->skin.weight[k] > 0)
                def[c->skin.joint[k]] = 1;
}

/* ------------------------------------------------------------ vertices */

typedef struct bone { double a[3], b[3]; int owner; } bone;

static double seg_dist2(const double p[3], const bone *bn, double q[3]) {
    double ab[3], ap[3], l2 = 0, t = 0;
    for (int k = 0; k < 3; k++) { ab[k] = bn->b[k] - bn->a[k]; ap[k] = p[k] - bn->a[k]; l2 += ab[k] * ab[k]; t += ap[k] * ab[k]; }
    t = l2 > 0 ? t / l2 : 0;
    t = t < 0 ? 0 : t > 1 ? 1 : t;
    double d2 = 0;
    for (int k = 0; k < 3; k++) { q[k] = bn->a[k] + t * ab[k]; d2 += (p[k] - q[k]) * (p[k] - q[k]); }
    return d2;
}

/* Bones as described in segment.h. Returns the count (<= 2·njoints). */
static int make_bones(const mimic_skeleton *s, const unsigned char *def, bone *out) {
    int n = s->njoints, nb = 0;
    unsigned char *has_child = mimic_calloc((size_t)n, 1), *has_used = mimic_calloc((size_t)n, 1);
    if (!has_child || !has_used) { free(has_child); free(has_used); return 0; }
    for (int j = 0; j < n; j++)
        if (parent_of(s, j) >= 0) has_child[parent_of(s, j)] = 1;
    for (int j = 0; j < n; j++) {
        int p = parent_of(s, j);
        if (p < 0 || !(def ? def[p] : 1)) continue;
        if (!(def ? def[j] : 1) && has_child[j]) continue;
        memcpy(out[nb].a, s->joints[p].pos, sizeof out[nb].a);
        memcpy(out[nb].b, s->joints[j].pos, sizeof out[nb].b);
        out[nb++].owner = p;
        has_used[p] = 1;
    }
    for (int j = 0; j < n; j++) {
        if (!(def ? def[j] : 1) || has_used[j]) continue;
        int p = parent_of(s, j);
        memcpy(out[nb].a, s->joints[j].pos, sizeof out[nb].a);
        for (int k = 0; k < 3; k++)
            out[nb].b[k] = s->joints[j].pos[k] +
                           (p >= 0 ? 0.5 * (s->joints[j].pos[k] - s->joints[p].pos[k]) : 0);
        out[nb++].owner = j;
    }
    free(has_child);
    free(has_used);
    return nb;
}

/* Welded positions (first raw vertex of each welded id) and CSR adjacency. */
static mimic_result welded_graph(const mimic_mesh *m, double **wv, int **start, int **nbr,
                                 mimic_error *err) {
    int nw = m->nwelded;
    *wv = mimic_calloc(3 * (size_t)nw, sizeof **wv);
    *start = mimic_calloc((size_t)nw + 1, sizeof **start);
    *nbr = mimic_calloc(6 * (size_t)m->ntri, sizeof **nbr);
    unsigned char *set = mimic_calloc((size_t)nw, 1);
    int *fill = mimic_calloc((size_t)nw + 1, sizeof *fill);
    if (!*wv || !*start || !*nbr || !set || !fill) {
        free(set); free(fill);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int i = 0; i < m->nv; i++) {
        int w = m->weld[i];
        if (!set[w]) { set[w] = 1; memcpy(*wv + 3 * (size_t)w, m->v + 3 * (size_t)i, 3 * sizeof(double)); }
    }
    for (int t = 0; t < m->ntri; t++)
        for (int k = 0; k < 3; k++) (*start)[m->weld[m->tri[3 * t + k]] + 1] += 2;
    for (int i = 0; i < nw; i++) (*start)[i + 1] += (*start)[i];
    memcpy(fill, *start, ((size_t)nw + 1) * sizeof *fill);
    for (int t = 0; t < m->ntri; t++)
        for (int k = 0; k < 3; k++) {
            int a = m->weld[m->tri[3 * t + k]];
            (*nbr)[fill[a]++] = m->weld[m->tri[3 * t + (k + 1) % 3]];
            (*nbr)[fill[a]++] = m->weld[m->tri[3 * t + (k + 2) % 3]];
        }
    free(set);
    free(fill);
    return MIMIC_OK;
}

/* Binary min-heap of (distance, vertex) with lazy deletion. */
typedef struct heap_item { double d; int v; } heap_item;
static void heap_push(heap_item *h, int *n, double d, int v) {
    int i = (*n)++;
    while (i > 0 && h[(i - 1) / 2].d > d) { h[i] = h[(i - 1) / 2]; i = (i - 1) / 2; }
    h[i].d = d; h[i].v = v;
}
static heap_item heap_pop(heap_item *h, int *n) {
    heap_item top = h[0], last = h[--(*n)];
    int i = 0;
    for (;;) {
        int c = 2 * i + 1;
        if (c >= *n) break;
        if (c + 1 < *n && h[c + 1].d < h[c].d) c++;
        if (h[c].d >= last.d) break;
        h[i] = h[c]; i = c;
    }
    if (*n > 0) h[i] = last;
    return top;
}

mimic_result mimic_segment(const mimic_mesh *m, const mimic_skeleton *s,
                           const unsigned char *deforming, mimic_up up,
                           mimic_parts *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (!m || m->nv <= 0 || m->ntri <= 0)
        return mimic_fail(err, MIMIC_ERR_INPUT, "segment: the mesh has no triangles");
    if (!s || s->njoints <= 0)
        return mimic_fail(err, MIMIC_ERR_INPUT, "segment: no joints");
    int n = s->njoints, nw = m->nwelded;
    mimic_result r = MIMIC_OK;
    out->nv = m->nv;
    out->njoints = n;
    out->vertex_part = mimic_calloc((size_t)m->nv, sizeof(int));
    out->vertex_joint = mimic_calloc((size_t)m->nv, sizeof(int));
    out->joint_part = mimic_calloc((size_t)n, sizeof(int));
    bone *bones = mimic_calloc(2 * (size_t)n, sizeof *bones);
    double *wv = NULL, *dist = NULL;
    int *start = NULL, *nbr = NULL, *label = NULL, nh = 0;
    heap_item *heap = NULL;
    mimic_bvh bvh = { 0 };
    if (!out->vertex_part || !out->vertex_joint || !out->joint_part || !bones) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    double ups;
    int upax = resolve_up(s, up, &ups);
    if (up == MIMIC_UP_UNKNOWN) up = mimic_up_make(upax, 1);
    out->lateral_axis = lateral_axis(s, upax);
    out->height = mimic_height(m->v, m->nv, up);
    out->from_names = mimic_joint_parts(s, up, 0, out->joint_part);
    int nb = make_bones(s, deforming, bones);
    if (nb == 0) { r = mimic_fail(err, MIMIC_ERR_INPUT, "segment: no deforming bones"); goto done; }
    /* The BVH build validates the triangles' indices before they are used. */
    if ((r = mimic_bvh_build(&bvh, m->v, m->nv, m->tri, m->ntri, err)) != MIMIC_OK) goto done;
    if ((r = welded_graph(m, &wv, &start, &nbr, err)) != MIMIC_OK) goto done;
    label = mimic_calloc((size_t)nw, sizeof *label);
    dist = mimic_calloc((size_t)nw, sizeof *dist);
    heap = mimic_calloc(6 * (size_t)m->ntri + (size_t)nw + 1, sizeof *heap);
    if (!label || !dist || !heap) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    double eps = 1e-4 * (out->height > 0 ? out->height : 1);
    /* Seeds: the nearest visible of the 4 nearest bones, within twice the nearest distance. */
    for (int w = 0; w < nw; w++) {
        const double *p = wv + 3 * (size_t)w;
        int best[4] = { -1, -1, -1, -1 };
        double bd[4] = { DBL_MAX, DBL_MAX, DBL_MAX, DBL_MAX }, q[3];
        for (int b = 0; b < nb; b++) {
            double d = seg_dist2(p, &bones[b], q);
            for (int k = 0; k < 4; k++)
                if (d < bd[k]) {
                    for (int l = 3; l > k; l--) { bd[l] = bd[l - 1]; best[l] = best[l - 1]; }
                    bd[k] = d; best[k] = b;
                    break;
                }
        }
        label[w] = -1 - best[0];   /* negative: not a seed; fallback bone -label-1 */
        dist[w] = DBL_MAX;
        for (int k = 0; k < 4 && best[k] >= 0; k++) {
            if (bd[k] > 4 * bd[0]) break;
            seg_dist2(p, &bones[best[k]], q);
            if (!mimic_bvh_segment_hits(&bvh, p, q, eps)) {
                label[w] = best[k];
                dist[w] = 0;
                heap_push(heap, &nh, 0, w);
                break;
            }
        }
    }
    /* Geodesic growth from the seeds. */
    while (nh > 0) {
        heap_item it = heap_pop(heap, &nh);
        if (it.d > dist[it.v]) continue;
        const double *p = wv + 3 * (size_t)it.v;
        for (int e = start[it.v]; e < start[it.v + 1]; e++) {
            int u = nbr[e];
            const double *q = wv + 3 * (size_t)u;
            double d = it.d + sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) +
                                   (p[2] - q[2]) * (p[2] - q[2]));
            if (d < dist[u]) {
                dist[u] = d;
                label[u] = label[it.v];
                heap_push(heap, &nh, d, u);
            }
        }
    }
    for (int i = 0; i < m->nv; i++) {
        int l = label[m->weld[i]];
        int b = l >= 0 ? l : -1 - l;
        out->vertex_joint[i] = bones[b].owner;
        out->vertex_part[i] = out->joint_part[bones[b].owner];
        out->counts[out->vertex_part[i]]++;
    }
done:
    if (r != MIMIC_OK) mimic_parts_free(out);
    mimic_bvh_free(&bvh);
    free(bones); free(wv); free(start); free(nbr); free(label); free(dist); free(heap);
    return r;
}

/* ------------------------------------------------------------ output */

/* Distinct colours, one per part (head, torso, then L/R pairs). */
const unsigned char mimic_part_colors[MIMIC_PART_COUNT][3] = {
    { 230, 200, 60 }, { 150, 150, 150 }, { 220, 60, 60 }, { 60, 90, 220 }, { 240, 130, 90 },
    { 90, 160, 240 }, { 250, 190, 170 }, { 170, 210, 250 }, { 60, 170, 60 }, { 160, 60, 170 },
    { 130, 220, 110 }, { 210, 120, 220 }, { 30, 100, 40 }, { 100, 30, 110 }
};

mimic_result mimic_parts_write_ply(const char *path, const mimic_mesh *m, const mimic_parts *p,
                                    mimic_error *err) {
    char comment[512] = "mimic body parts:";
    size_t n = strlen(comment);
    for (int k = 0; k < MIMIC_PART_COUNT && n < sizeof comment; k++)
        n += (size_t)snprintf(comment + n, sizeof comment - n, " %d=%s", k, mimic_part_name(k));
    return mimic_write_ply_labels(path, m, p->vertex_part, mimic_part_colors, "part", comment, err);
}

/* ------------------------------------------------------------ adjacency */

mimic_result mimic_parts_adjacency(const mimic_parts *p, const mimic_mesh *m,
                                   const mimic_skeleton *s, double frac,
                                   unsigned char *adj, mimic_error *err) {
    const int P = MIMIC_PART_COUNT;
    if (p->nv != m->nv || p->njoints != s->njoints)
        return mimic_fail(err, MIMIC_ERR_USAGE, "adjacency: parts do not match the mesh/skeleton");
    memset(adj, 0, (size_t)P * P);
    for (int a = 0; a < P; a++) adj[a * P + a] = 1;
    for (int j = 0; j < s->njoints; j++) {
        int q = parent_of(s, j);
        if (q < 0) continue;
        int a = p->joint_part[q], b = p->joint_part[j];
        adj[a * P + b] = adj[b * P + a] = 1;
    }
    double h = p->height > 0 ? p->height : 1, r = (frac > 0 ? frac : MIMIC_PARTS_TOUCH) * h;
    /* Cells of size r: neighbours closer than r lie in the 27 cells around. */
    mimic_grid g = {0};
    mimic_result res = mimic_grid_build(&g, m->v, NULL, NULL, m->nv, r, err);
    if (res) return res;
    /* Cell by cell (the grid's entries are in cell order): the 27 cells
     * around are looked up once for all the points of a cell. */
    for (int s0 = 0, s1; s0 < g.n; s0 = s1) {
        for (s1 = s0 + 1; s1 < g.n && g.key[s1] == g.key[s0];) s1++;
        int64_t c[3];
        mimic_grid_cell(&g, m->v + 3 * (size_t)g.item[s0], c);
        int range[27][2], nr = 0;
        for (int dx = -1; dx <= 1; dx++)
            for (int dy = -1; dy <= 1; dy++)
                for (int dz = -1; dz <= 1; dz++) {
                    int64_t q[3] = {c[0] + dx, c[1] + dy, c[2] + dz};
                    mimic_grid_find(&g, q, &range[nr][0], &range[nr][1]);
                    nr++;
                }
        for (int si = s0; si < s1; si++) {
            int i = g.item[si], pi = p->vertex_part[i];
            const double *x = m->v + 3 * (size_t)i;
            for (int k = 0; k < nr; k++)
                for (int t = range[k][0]; t < range[k][1]; t++) {
                    int u = g.item[t], pu = p->vertex_part[u];
                    if (pu == pi || adj[pi * P + pu]) continue;
                    const double *y = m->v + 3 * (size_t)u;
                    double d2 = (x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) +
                                (x[2] - y[2]) * (x[2] - y[2]);
                    if (d2 < r * r) adj[pi * P + pu] = adj[pu * P + pi] = 1;
                }
        }
    }
    mimic_grid_free(&g);
    return MIMIC_OK;
}
