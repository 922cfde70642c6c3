/* Which vertices of a mesh sequence to trust when reading joint transforms
 * through estimated weights: automatic weights hand some vertices to the
 * wrong bone (bone heat gives the pelvis next to a hip socket to the thigh),
 * and a least-squares fit over them bends that bone's transform towards the
 * neighbour the vertices really follow (snoutx10k's thighs 8° off). */
#ifndef MIMIC_RIG_SKIN_TRUST_H
#define MIMIC_RIG_SKIN_TRUST_H
#include "mimic.h"

/* Per raw vertex of m, trust 1 or 0 (out, m->nv): the transforms of every
 * joint are read from up to 64 evenly spaced frames of `frames` (nframes ×
 * m->nv × 3 float) through `skin` (skin_fit.h, the steady prior of
 * estimated weights); a vertex is trusted when its dominant joint carries
 * MIMIC_SKIN_TRUST_RIGID of its weight or more and that joint's
 * transform alone follows its path within MIMIC_SKIN_TRUST_RATIO of the best
 * of its other influences' (and that joint's parent's) transforms alone,
 * leaving out joints that move no vertex and have no parent that does.
 * A joint that would keep less than MIN_SUPPORT (skin_fit.c) of its weight
 * keeps all its vertices. nframes < 2: all trusted. */
mimic_result mimic_skin_trust(const mimic_mesh *m, const mimic_skin *skin, const mimic_skeleton *s,
                              const float *frames, int nframes, double *trust, mimic_error *err);
#endif
