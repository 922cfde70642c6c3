/* Baseline (a) of `mimic eval retarget` (paper Fig. 6(f); what Blender's Data
 * Transfer + copied rotations give): linear blend skinning of the target
 * with weights transferred from the source, driven by the source's bones.
 *
 *  - Weights: each target vertex takes the closest point of the source
 *    surface registered onto the target (mimic_nicp: the source calibration
 *    surface in the target's space) and interpolates the source vertices'
 *    weights there by barycentrics; source joints map to the target joint of
 *    the same name (or the joint map), an unmatched source joint to its
 *    nearest matched ancestor.
 *  - Bones ("copy rotations, translate to the target joint", for bones of
 *    differing lengths): with G_k(j) the source's global transform in frame
 *    k and B(j) its bind transform, the joint's rotation relative to the
 *    bind pose is R_k(j) = rot(G_k(j) B(j)⁻¹) (B⁻¹: the rig's inv_bind). Target joint positions follow
 *    the source bones' directions with the target's bone lengths:
 *      p_t(root) = Jt(root) + (p_s(root) − Js(root)) · ht/hs
 *      p_t(j)    = p_t(par) + (p_s(j) − p_s(par)) · |Jt(j) − Jt(par)| / |Js(j) − Js(par)|
 *    (ht/hs: ratio of the characters' heights; p_s(j) the source joint's
 *    position in frame k, J its bind position), and the skinning matrix is
 *      M_k(j) = T(p_t(j)) · R_k(j) · T(−Jt(j)).
 *    Target joints without a source joint move rigidly with their parent.
 *    On the same rig (same joints, same clip) this is the target's own
 *    skinning exactly. */
#ifndef MIMIC_EVAL_LBS_BASELINE_H
#define MIMIC_EVAL_LBS_BASELINE_H
#include "context/nicp.h"

typedef struct mimic_lbs_baseline {
    const mimic_character *src, *tgt;   /* borrowed */
    int *tjoint_src;    /* target joint → source joint (-1: none) */
    mimic_skin skin;    /* transferred weights over target raw vertices, target joints */
    double *sg, *tm;    /* scratch: source globals, target matrices (njoints×16) */
    double *pt;         /* scratch: target joint positions (njoints×3) */
    double height_ratio;/* ht / hs */
} mimic_lbs_baseline;

/* Prepares the baseline: src rigged (skeleton and skin), tgt with a
 * skeleton (its bind joints); reg the registration of src's bind mesh onto
 * tgt's bind mesh. joint_map: pairs of (source name, target name) as in
 * mimic_retarget_options, NULL for equal names. Fails when fewer than one
 * source joint matches. Both characters must outlive *b. */
mimic_result mimic_lbs_baseline_build(mimic_lbs_baseline *b, const mimic_character *src,
                                      const mimic_character *tgt, const mimic_nicp *reg,
                                      const char *const *joint_map, int pairs,
                                      mimic_error *err);

/* Target vertices (tgt nv×3 float) for the source clip at time t seconds.
 * Joint positions p_t (njoints×3 of the target) are written to joints when
 * not NULL. */
void mimic_lbs_baseline_frame(mimic_lbs_baseline *b, const mimic_clip *clip, double t,
                              float *out, double *joints);

void mimic_lbs_baseline_free(mimic_lbs_baseline *b);
#endif
