/* Quality of automatic skin weights (`mimic eval skin`): linear blend
 * skinning of a rigged character's bind mesh with the automatic weights
 * against skinning with its own (the artist's) weights, both driven by the
 * same clip's global joint transforms and inverse binds. The automatic
 * weights are computed on the bind mesh from the bind joint positions, with
 * the joints that carry artist weight as the deforming set
 * (mimic_deforming_joints): which joints deform is the rig's decision
 * (cube2 rigs skin the hands to an IK goal on the hand joint), the weights
 * are ours. Distances over welded vertices (first raw copy), fractions of
 * the height along the character's up axis. */
#ifndef MIMIC_EVAL_SKIN_EVAL_H
#define MIMIC_EVAL_SKIN_EVAL_H
#include "mimic.h"

/* Sum and maximum over frames × welded vertices of |LBS(w) − LBS(c->skin)| / h
 * for clip (clip->frames frames at clip->fps); *n receives the count. */
mimic_result mimic_skin_distance(const mimic_character *c, const mimic_skin *w, const mimic_clip *clip,
                                 double h, double *sum, double *max, size_t *n, mimic_error *err);

#endif
