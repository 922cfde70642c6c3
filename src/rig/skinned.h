/* The skinned retargeting method (mimic_retarget_options.method
 * MIMIC_METHOD_SKINNED): per frame, the source's joint transforms are read
 * back from its vertices through its weights (its rig's, or automatic ones
 * from its joints), carried onto the target's skeleton (pose_transfer.h) and
 * applied to the target by linear blend skinning (its rig's weights, or
 * automatic ones). Both sides may be rigged or not: a mesh sequence with
 * joints drives an unrigged mesh with joints. */
#ifndef MIMIC_RIG_SKINNED_H
#define MIMIC_RIG_SKINNED_H
#include "mimic.h"
#include "rig/pose_transfer.h"
#include "rig/skin_fit.h"
#include "rig/correction.h"

/* What one thread needs to turn a source frame into a target frame. */
typedef struct mimic_skinned_lane {
    mimic_skin_fit fit;
    mimic_pose_transfer pt;
    double *Ms, *Mt;            /* a frame's source and target transforms */
} mimic_skinned_lane;

typedef struct mimic_skinned {
    const mimic_character *src, *tgt;
    mimic_skin own[2];          /* automatic weights of a side without a rig */
    const mimic_skin *skin[2];  /* the weights used: the rig's or own[] */
    mimic_skinned_lane lane[2]; /* lane[1]: the second thread's (batches) */
    int nlanes;
    /* The target is skinned once per distinct (welded position, weights):
     * row r is raw vertex row[r], at rest rpos[3r…], weights rjoint/rweight
     * [rstart[r], rstart[r+1]); raw vertex copy[2i] takes copy[2i+1]'s. */
    int nrow, ncopy, *row, *copy, *rstart, *rjoint;
    double *rpos, *rweight;
    double *calib_t;            /* target rest re-posed to the source's rest (nv×3) */
    mimic_correction *corr;     /* the contact response (NULL: off) */
} mimic_skinned;

/* Prepares both sides. match: source joint → target joint (-1: none), with
 * at least one match; o: threads, source_motion, refine_iterations, and
 * source_weights / target_weights (given automatic weights). info
 * receives the skins' origin and the pose disagreement. */
mimic_result mimic_skinned_create(mimic_skinned *sk, const mimic_character *src,
                                  const mimic_character *tgt, const int *match,
                                  const mimic_retarget_options *o, mimic_retarget_info *info,
                                  mimic_error *err);

/* One source frame (source nv×3, raw order) → target frame (target nv×3);
 * fit_out (source nv×3, may be NULL): the source re-skinned by the
 * transforms read from the frame. With the contact response, frames must
 * come in order (rig/correction.h). */
mimic_result mimic_skinned_frame(mimic_skinned *sk, const float *src_frame, float *tgt_out,
                                 float *fit_out, mimic_error *err);

/* n source frames (n × source nv×3) → n target frames (n × target nv×3),
 * as n calls of mimic_skinned_frame would give them (bit for bit), over two
 * threads when the skinned method was created with two or more. */
mimic_result mimic_skinned_frames(mimic_skinned *sk, int n, const float *src_frames, float *tgt_out,
                                  mimic_error *err);

/* n frames of the source's rig (globals: n × source njoints×16 global joint
 * transforms, as mimic_bake_clip keeps them) → n target frames (n × target
 * nv×3): the transforms are the rig's instead of fitted to its vertices.
 * For a source skinned by its own rig (not automatic weights); in order,
 * with the contact response when it is on. */
mimic_result mimic_skinned_frames_rig(mimic_skinned *sk, int n, const double *globals, float *tgt_out,
                                      mimic_error *err);

void mimic_skinned_free(mimic_skinned *sk);

/* Which joints take automatic weights, and the skeleton their bones come
 * from (out_skel: a copy of s, maybe with parents cut; deforming: njoints
 * flags). Joints marked no_deform (a joints file's "deform": false, written
 * by `mimic convert` from a rig's weights) decide it when any is marked:
 * helpers take no weight, and no bone runs into a helper that has children.
 * Else mimic_inside_joints (rig/auto_skin.h) guesses them from the mesh.
 * verts: positions instead of m->v (NULL: m->v). */
mimic_result mimic_skin_bones(const mimic_mesh *m, const double *verts, const mimic_skeleton *s,
                              int threads, mimic_skeleton *out_skel, unsigned char *deforming,
                              mimic_error *err);
#endif
