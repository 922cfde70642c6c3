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

typedef struct mimic_skin_eval_clip {
    char name[MIMIC_NAME_MAX];
    int frames;
    double mean, max;       /* over the clip's frames × welded vertices */
} mimic_skin_eval_clip;

typedef struct mimic_skin_eval {
    int vertices;           /* welded */
    int deforming;          /* joints that may take weight */
    double height;          /* model units */
    double skin_s;          /* seconds of mimic_auto_skin */
    double mean, max;       /* pooled over every clip's frames and vertices */
    int nclips;
    mimic_skin_eval_clip *clips;
} mimic_skin_eval;

void mimic_skin_eval_free(mimic_skin_eval *e);

/* Sum and maximum over frames × welded vertices of |LBS(w) − LBS(c->skin)| / h
 * for clip (clip->frames frames at clip->fps); *n receives the count. */
mimic_result mimic_skin_distance(const mimic_character *c, const mimic_skin *w, const mimic_clip *clip,
                                 double h, double *sum, double *max, size_t *n, mimic_error *err);

/* Computes automatic weights for c (rigged, skinned; opt may be NULL) and
 * measures them on each of c's clips (of 1 frame or more). Fills *out (free
 * with mimic_skin_eval_free); fails on a character without skin or clips. */
mimic_result mimic_eval_skin(const mimic_character *c, const mimic_auto_skin_options *opt,
                             mimic_skin_eval *out, mimic_error *err);
#endif
