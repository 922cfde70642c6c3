/* Target variants for the Context Graph's evidence (issue 4, item 7):
 * bodies that differ from a character's own in a known way, made from the
 * character itself, so `mimic eval retarget` can measure a method where the
 * source's motion has to adapt.
 *
 *  - Inflation: every vertex moves along its welded vertex's area-weighted
 *    normal (Σ over incident triangles of the unnormalized cross product
 *    e1 × e2, normalized) by frac · h, h the mesh's height along its up
 *    axis. The rig and skin are kept, so the inflated bind mesh is skinned
 *    as before. No exact reference animation exists for it.
 *  - Proportions: limbs re-proportioned through the rig, joint rotations
 *    kept ("copy the joint rotations"). Limbs are found by
 *    mimic_joint_parts (name tokens): a leg is the thigh, shin and foot
 *    parts of one side, an arm the upper arm, forearm and hand parts. In
 *    every pose (bind or animated, from its global joint transforms G) the
 *    joint positions are rebuilt from anchors:
 *        p'_j = p'_a(j) + s_j (p_j − p_a(j)),   G'_j = G_j with p'_j,
 *    a(j) the joint's anchor and s_j its scale:
 *      * a limb joint whose parent is in the same limb: a = parent, s = the
 *        limb's factor (thigh→shin, shin→foot, foot→toe; upper arm→forearm,
 *        forearm→hand, hand→fingers);
 *      * the limb's root (of the limb joints whose parent lies outside the
 *        limb, the one nearest its parent: the thigh, the upper arm): a =
 *        parent, s = 1 (hips and shoulders stay);
 *      * any other limb joint whose parent lies outside the limb (IK
 *        chains: snoutx10k's hand is skinned to HandGoal under ArmIK under
 *        the spine, not under the forearm): a = the nearest (bind pose)
 *        joint of the limb's chain below its root, s = the limb's factor, so
 *        the hand follows the shortened forearm;
 *      * every other joint: a = parent, s = 1 (a root: p' = p).
 *    The re-proportioned character's bind mesh is its bind mesh skinned by
 *    the new bind globals with the original inverse binds (the surface
 *    follows its bones; every raw copy of a welded vertex takes its first
 *    copy's position, so the welding and topology stay), its skeleton the
 *    new bind globals (inv_bind their inverses, rest_local consistent with
 *    pre and the parent), its weights unchanged. Its reference animation for
 *    a clip: the original skeleton posed by the clip, mapped by the rule
 *    above, skinning the new character. */
#ifndef MIMIC_EVAL_VARIANTS_H
#define MIMIC_EVAL_VARIANTS_H
#include "mimic.h"

/* Moves c's mesh vertices (c->mesh.v, raw order) by frac · height along
 * their welded area-weighted normals (see above); a vertex whose normal sum
 * vanishes stays. Fails on a mesh without triangles. */
mimic_result mimic_variant_inflate(mimic_character *c, double frac, mimic_error *err);

/* The re-proportioning rule of one skeleton (see above). */
typedef struct mimic_proportions {
    int njoints;
    int *anchor;        /* njoints: anchor joint, -1: none (p' = p) */
    double *scale;      /* njoints: s_j */
    int *order;         /* njoints: joints in an order where anchors come first */
    double *tmp;        /* njoints×3 scratch: new positions */
} mimic_proportions;

/* Builds the rule for skeleton s (joint positions s->joints[].pos, up axis
 * for mimic_joint_parts) with leg and arm factors (> 0). Fails when no limb
 * is recognised. */
mimic_result mimic_proportions_init(mimic_proportions *p, const mimic_skeleton *s, mimic_up up,
                                    double legs, double arms, mimic_error *err);

/* Maps global joint transforms G (njoints×16, a pose of the original
 * skeleton) to the re-proportioned ones (out, njoints×16; may not alias G). */
void mimic_proportions_globals(mimic_proportions *p, const double *G, double *out);

/* Re-proportions c in place: skeleton and bind mesh (see above). c must be
 * rigged (skin over its raw vertices) with the skeleton p was built from. */
mimic_result mimic_proportions_apply(mimic_proportions *p, mimic_character *c, mimic_error *err);

void mimic_proportions_free(mimic_proportions *p);
#endif
