/* Skin weights refitted to a mesh sequence (in the manner of SSDR, Le & Deng
 * 2012, with the joints fixed): an unrigged source's automatic weights are
 * a guess from its rest shape alone; its own frames say how each vertex
 * actually follows the joints. */
#ifndef MIMIC_RIG_SKIN_REFINE_H
#define MIMIC_RIG_SKIN_REFINE_H
#include "mimic.h"

/* Refits `skin` (CSR over m->nv raw vertices, modified in place: the same
 * or fewer influences per vertex, at most 4) to `nframes` frames (nframes ×
 * m->nv × 3 float). Alternates `iterations` times: the joints' transforms of
 * every frame under the current weights (skin_fit.h, through the vertices
 * skin_trust.h trusts), then per welded vertex
 * the non-negative weights summing to 1, over its influences and their
 * parents, that best reproduce its path, pulled gently towards the weights
 * it had. Uses at most 64 frames, evenly spaced. */
mimic_result mimic_skin_refine(mimic_skin *skin, const mimic_mesh *m, const mimic_skeleton *s,
                               const float *frames, int nframes, int iterations,
                               mimic_error *err);
#endif
