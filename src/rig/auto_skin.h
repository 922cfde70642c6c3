/* Internal parts of mimic_auto_skin (bone heat), shared with its tests and
 * the skinning evaluation. */
#ifndef MIMIC_RIG_AUTO_SKIN_H
#define MIMIC_RIG_AUTO_SKIN_H
#include "geometry/bvh.h"
#include "geometry/winding_number.h"

/* The bones of skeleton s with joint positions jp (njoints×3) and deforming
 * flags def (NULL: all), each owned by (its weight going to) one deforming
 * joint p:
 *  - p → each deforming child; when p has none, p → each non-deforming leaf
 *    child (a hand joint whose skin sits on an IK goal); these bones go to
 *    p's parent instead when p is a pivot on it (closer than 100·eps: a hip
 *    joint on the hips);
 *  - a → p from p's nearest deforming ancestor a when p's parent does not
 *    deform, if the segment crosses no surface of bvh (NULL: never);
 *  - for p with no child bone: from p along its parent bone's direction for
 *    that bone's length, stopped at the surface of bvh or, when p is inside
 *    wtree's surface (winding number ≥ 1/2; NULL: never), where it leaves
 *    the inside through a hole (a point without a parent);
 *  - a twin, p on (within 100·eps of) a deforming sibling that has deforming
 *    children, has no bone to weightless leaves and no extension: a point.
 * eps: the surface tolerance (model units). seg (≥ 3·njoints×6: a then b)
 * and owner (≥ 3·njoints) receive the bones, bridge (≥ 3·njoints, or NULL)
 * 1 for the bones a → p across helpers. Returns their count. */
int mimic_auto_skin_bones(const mimic_skeleton *s, const double *jp, const unsigned char *def,
                          const mimic_bvh *bvh, const mimic_winding_tree *wtree, double eps,
                          double *seg, int *owner, unsigned char *bridge);

/* Weights X (nwelded×ncol, column c for the joint j with col[j] == c, -1:
 * none) to a CSR skin over m's raw vertices: per welded vertex the kmax
 * largest positive weights, renormalised to sum 1, copied to each raw copy. */
mimic_result mimic_auto_skin_finish(const mimic_mesh *m, const double *X, int ncol, const int *col,
                                    int njoints, int kmax, mimic_skin *out, mimic_error *err);
/* Default deforming flags for a joints file (no artist weights to say
 * which joints deform): def[j] = 1 when joint j and the points at 1/4, 1/2
 * and 3/4 of the segment from its parent are inside m (generalized winding
 * number ≥ 1/2, so polygon soups work). IK goals and poles hung under the
 * spine, whose segments leave the body, and sockets outside it take no
 * weight. All 1 when no joint qualifies. Measured with the cube2 rigs' own
 * joints as a joints file (every joint, helpers included): mrfixit 0.71%,
 * snoutx10k 0.90% over the cube2 clips, against 1.34% and 2.32% for the joints
 * inside alone (the rigs' own deforming sets: 0.30% and 0.38%). */
mimic_result mimic_inside_joints(const mimic_mesh *m, const mimic_skeleton *s, int threads,
                                 unsigned char *def, mimic_error *err);
#endif
