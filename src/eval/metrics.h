/* Measurements of a retargeted animation (issue 4, `mimic eval retarget`).
 *
 * Definitions (every count is over welded vertices, every distance a
 * fraction of the character's height h; parts are mimic_segment's 14 body
 * parts, fingers merged into their hand; two parts are adjacent when
 * mimic_parts_adjacency says so: parent and child, or closer than 2% of h in
 * the rest pose):
 *  - penetration of a frame: the share of vertices whose generalized winding
 *    number over the triangles of the parts not adjacent to the vertex's own
 *    part is >= 1/2 (a triangle's part: the part two or three of its corners
 *    share, else its first corner's). Reported as the mean over frames and
 *    the worst frame.
 *  - contact pairs of a frame: unordered pairs of vertices on non-adjacent
 *    parts closer than `radius` (default 2% of h). A source pair (a, b) is
 *    recalled when its image (s2t[a], s2t[b]) is a target contact pair (same
 *    test on the target: distance, non-adjacent target parts); a target pair
 *    (a, b) is precise when its preimage (t2s[a], t2s[b]) is a source contact
 *    pair. Counts are pooled over frames: recall = recalled / source pairs,
 *    precision = precise / target pairs, F1 = 2PR/(P+R); an empty
 *    denominator gives 1 (nothing to find, or nothing spurious).
 *    contact_error = mean over source pairs of |d_t/h_t − d_s/h_s| between a
 *    source pair's distance and its image's.
 *  - bone_length_dev: mean over bones and frames of |l − l_rest| / l_rest,
 *    joints carried by the deformation (mimic_joint_carrier below), over the
 *    bones between deforming joints at least 2% of h long (mimic_eval_bones).
 *  - volume_change: per frame Σ_c |V_c − V_c,rest| / Σ_c |V_c,rest| over the
 *    closed components c (every welded edge used by exactly two of the
 *    component's triangles) by their signed volume; mean over frames (0 when
 *    the mesh has no closed component).
 *  - jerk: mean over frames k >= 3 and vertices of
 *    |x(k) − 3x(k−1) + 3x(k−2) − x(k−3)| / h; jerk_ratio = target's / source's;
 *    jerk_ratio_reference = target's / the exact answer's (the reference's own
 *    ratio to the source is not 1: another body moves its vertices otherwise).
 *  - reference error: mean over frames and vertices of |x − x_ref| / h. */
#ifndef MIMIC_EVAL_METRICS_H
#define MIMIC_EVAL_METRICS_H
#include "context/segment.h"

/* One character prepared for the measurements above. */
typedef struct mimic_eval_body {
    const mimic_mesh *mesh;     /* borrowed; must outlive the body */
    int nw;                     /* welded vertices */
    int *rep;                   /* nw: the first raw vertex of each welded vertex */
    int *part;                  /* nw: body part */
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    double height;
    int *far_tri[MIMIC_PART_COUNT];     /* per part: nfar×3 raw indices of the triangles
                                           on parts not adjacent to it */
    int nfar[MIMIC_PART_COUNT];
    int *part_verts[MIMIC_PART_COUNT];  /* per part: its welded vertices */
    int npv[MIMIC_PART_COUNT];
    int ncomp;                  /* closed components */
    int *tri_comp;              /* ntri: closed component of a triangle, or -1 */
    double *rest_volume;        /* ncomp: signed volumes of the rest mesh */
    double *scratch;            /* nv×3 double positions; one measurement at a time */
} mimic_eval_body;

/* Prepares mesh m (rest positions m->v) with parts p (mimic_segment of m),
 * adjacency adj (MIMIC_PART_COUNT² from mimic_parts_adjacency) and height h
 * (model units, > 0). Free with mimic_eval_body_free. */
mimic_result mimic_eval_body_init(mimic_eval_body *b, const mimic_mesh *m, const mimic_parts *p,
                                  const unsigned char *adj, double h, mimic_error *err);
void mimic_eval_body_free(mimic_eval_body *b);

/* Penetration share of one frame pos (nv×3 float, raw order; NULL: the rest
 * mesh) into *share, computed with `threads` threads. O(nw·ntri). */
mimic_result mimic_eval_penetration(mimic_eval_body *b, const float *pos, int threads,
                                    double *share, mimic_error *err);

/* Pooled contact counts (see above); zero-initialise, then add frames. */
typedef struct mimic_contact_stats {
    double source_pairs, target_pairs, recalled, precise, error_sum;
} mimic_contact_stats;

/* Adds one frame: ps (source nv×3 float) and pt (target nv×3 float), s2t
 * (s->nw: source welded → target welded) and t2s (t->nw: target welded →
 * source welded); radius as a fraction of each height (<= 0: 0.02). Pairs
 * are found through a uniform grid of cell radius·h. */
mimic_result mimic_eval_contacts(const mimic_eval_body *s, const float *ps,
                                 const mimic_eval_body *t, const float *pt, const int *s2t,
                                 const int *t2s, double radius, mimic_contact_stats *acc,
                                 mimic_error *err);

/* Precision, recall, F1 and contact_error from pooled counts (any pointer may
 * be NULL). */
void mimic_contact_summary(const mimic_contact_stats *acc, double *precision, double *recall,
                           double *f1, double *error);

/* The contact pairs of one frame (for tests and pictures): fills *pairs
 * (n×2 welded indices, a < b, allocated here; free it) and *n. */
mimic_result mimic_eval_contact_pairs(const mimic_eval_body *b, const float *pos, double radius,
                                      int **pairs, int *n, mimic_error *err);

/* Volume change of one frame pos (nv×3 float) against the rest (see above). */
double mimic_eval_volume_change(mimic_eval_body *b, const float *pos);

/* Mean jerk of `frames` frames (frames×nv×3 float) of b's mesh, as a
 * fraction of b's height; returns -1 when frames < 4. */
double mimic_eval_jerk(const mimic_eval_body *b, const float *anim, int frames);

/* Mean distance between two animations (frames×nv×3 float each) over frames
 * and welded vertices, as a fraction of b's height; *max (may be NULL) the
 * largest. */
double mimic_eval_reference_error(const mimic_eval_body *b, const float *a, const float *ref,
                                  int frames, double *max);

/* Mean |l − l_rest| / l_rest over the nbones bones (nbones×2 joint indices
 * into m joints; bones of zero rest length are skipped) and the frames of
 * joints (frames×m×3); rest (m×3) gives l_rest. */
double mimic_eval_bone_length_dev(const double *joints, int frames, int m, const double *rest,
                                  const int *bones, int nbones);

/* The bones measured: (parent, joint) pairs (bones, room for 2·njoints) of
 * skeleton s where both deform the skin (deforming per joint, NULL: all) and
 * the rest length is at least min_len (model units): on shorter bones (hip
 * offsets, finger tips) a carried joint's small error dominates. Returns the
 * count. */
int mimic_eval_bones(const mimic_skeleton *s, const unsigned char *deforming, double min_len,
                     int *bones);

/* Joints carried by the deformation, for methods whose map is not exposed:
 * joint j of a frame is ȳ + R (J_j − x̄), the rigid motion (Kabsch: R the
 * polar factor of the weighted cross-covariance) that best carries the
 * vertices of the joint's bone from the rest pose x to the frame y, with x̄,
 * ȳ their weighted centroids. The vertices of joint j and their weights:
 * its skin weights w ≥ 0.5, weighted by w⁴ (blended vertices near the
 * neighbouring joints barely count), or every vertex with w > 0 when fewer
 * than 4 pass. Exact under LBS for a joint with 4 or more vertices of weight
 * 1; a joint without vertices stays at its rest position. */
typedef struct mimic_joint_carrier {
    int m;
    int *start;         /* m+1 offsets into vertex/weight */
    int *vertex;        /* raw vertices */
    double *weight;
    double *joint;      /* m×3 rest joints */
    double *rest;       /* nv×3 rest vertices */
} mimic_joint_carrier;

/* Builds the carrier of the m joints J (m×3, in mesh's rest pose) from skin
 * (over mesh's raw vertices, joints indexing J). */
mimic_result mimic_joint_carrier_build(mimic_joint_carrier *c, const mimic_mesh *mesh,
                                       const mimic_skin *skin, const double *J, int m,
                                       mimic_error *err);
/* Keeps the bones (nbones×2, in place) whose two joints are carried by at
 * least min_vertices vertices (the eval: 12; measured on snoutx10k's punch
 * under LBS of its own rig, the finger bones carried by 4–8 vertices are
 * off by up to 25% of their length, the others by < 1%). Returns the count. */
int mimic_joint_carrier_filter(const mimic_joint_carrier *c, int *bones, int nbones,
                               int min_vertices);
/* Carried joints (m×3) of one frame pos (nv×3 float). */
void mimic_joint_carrier_apply(const mimic_joint_carrier *c, const float *pos, double *out);
void mimic_joint_carrier_free(mimic_joint_carrier *c);
#endif
