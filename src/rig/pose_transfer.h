/* Pose matching between two skeletons: per-joint transforms of a source
 * frame (relative to the source's rest pose) become skinning transforms of
 * the target, so that every matched target bone points where its source bone
 * points, keeps the target's length (scaled by the source bone's stretch),
 * and turns with the source joint's rotation. The target's rest pose need
 * not be the source's: a fixed alignment rotation per joint (computed once,
 * from the rest bone directions) re-poses it first. */
#ifndef MIMIC_RIG_POSE_TRANSFER_H
#define MIMIC_RIG_POSE_TRANSFER_H
#include "mimic.h"

typedef struct mimic_pose_transfer {
    int ms, mt;             /* source, target joints */
    int *src_of;            /* mt: the source joint matched to each target joint, or -1 */
    int *src_parent;        /* mt: the source joint matched to the nearest matched
                               target ancestor (-1: none) */
    int *tparent;           /* mt */
    int *tanc;              /* mt: nearest matched target ancestor, or -1 */
    double *tj0, *sj0;      /* rest joint positions, mt×3 and ms×3 */
    double *A;              /* mt×9 alignment: target rest frame → source rest frame */
    double *len_ratio;      /* mt: target bone length / source bone length; 0: rigid;
                               < 0: a zero-length bone whose offset is copied, at
                               minus the characters' size ratio */
    double root_scale;      /* target / source root height above the lowest rest vertex */
    double C[9];            /* source frame → target frame */
    int src_root;           /* source joint that drives unmatched target roots */
    double max_disagreement_deg;    /* rest bone directions, before alignment */
    double aligned_disagreement_deg;/* after alignment */
    int swing;              /* 1: bones with one matched child are swung to point at it
                               (set by the caller when the source transforms are estimates:
                               a mesh sequence with automatic weights) */
    double *sx, *R;         /* scratch: a frame's source joints (ms×3), rotations (ms×9) */
    double *tx, *Q;         /* scratch: its target joints (mt×3), rotations (mt×9) */
} mimic_pose_transfer;

/* Prepares the transfer.
 *   sskel, sj0   source skeleton and its rest joint positions (ms×3, the
 *                source's frame)
 *   tskel, tj0   target skeleton and its rest joint positions (mt×3)
 *   match        ms entries: target joint of each source joint or -1
 *   C            3×3 rotation from the source's frame to the target's (up axes)
 *   root_scale   the root's displacement factor (target / source leg height) */
mimic_result mimic_pose_transfer_prepare(mimic_pose_transfer *pt, const mimic_skeleton *sskel,
                                         const double *sj0, const mimic_skeleton *tskel,
                                         const double *tj0, const int *match, const double C[9],
                                         double root_scale, mimic_error *err);

/* Source transforms Ms (ms×16, model space, relative to the source rest
 * pose, as mimic_skin_fit_frame gives) → target skinning transforms Mt
 * (mt×16, relative to the target's rest pose). With pt->swing set, each
 * target bone with exactly one matched child turns by the smallest rotation
 * that points it at that child's transferred position. */
void mimic_pose_transfer_apply(mimic_pose_transfer *pt, const double *Ms, double *Mt);

void mimic_pose_transfer_free(mimic_pose_transfer *pt);

/* Linear blend skinning of rest positions (nv×3) by M (njoints×16) with CSR
 * weights: out (nv×3 float). Unweighted vertices keep their rest position. */
void mimic_lbs(const double *rest, int nv, const mimic_skin *skin, const double *M, float *out);
#endif
