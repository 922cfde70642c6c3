/* Surface correspondence for the synthesis's Jacobian points.
 *
 * Jacobians only on the skeleton leave the target map free where it is
 * evaluated: its weights continue the bone-line data out to the surface, an
 * ill-posed (Cauchy-like) continuation that amplifies any inconsistency
 * between the source's field and the target's body into spikes near the
 * target's singularities. So the target's own surface points get Jacobians
 * too, at a few depths just inside the surface, each taken from the source
 * map at the bone-relative corresponding point of the source. */
#ifndef MIMIC_CORRESPONDENCE_H
#define MIMIC_CORRESPONDENCE_H
#include "mimic.h"

/* One body: a calibration mesh (nv×3 model units, ntri×3 indices) and its
 * joints (m×3 model units, parent[k] the parent joint index or -1). The two
 * bodies' joint lists correspond index by index. */
typedef struct mimic_body {
    const double *v;
    int nv;
    const int *tri;
    int ntri;
    const double *joints;
    const int *parent;
} mimic_body;

/* For each target point x (n×3 model units, on the target's surface) takes
 * its nearest target bone segment (a joint and its parent), foot b at
 * parameter t, offset u = x − b, and the source bone's point b_s at the same
 * t. With R the smallest rotation taking the target bone's direction to the
 * source's, ρ_t and ρ_s where the rays from b along u and from b_s along R u
 * leave each body (in units of |u|; inner layers such as overlapping armour
 * are passed by the winding number), the pairs written are, for each depth
 * α in depth[0..nd),
 *     target  b + α u,      source  b_s + α (ρ_s / ρ_t) R u,
 * the points at the same relative depth of the two limbs. When x is hidden
 * from its bone (ρ_t < 0.95) the next nearest bones are tried (up to 4); the
 * point is dropped when none sees it, the source ray never leaves, or the
 * limbs' thickness ratio ρ_s/ρ_t is implausible (see MIN_RATIO).
 * xt_out and ys_out (each n·nd×3, caller-allocated) receive the kept pairs,
 * *kept their count. Identical bodies give identical points. Cost: two
 * Embree scenes, O(n·m) for the bones, a few rays and winding numbers
 * (O(ntri) each) per point. */
mimic_result mimic_surface_correspondence(const mimic_body *tgt, const mimic_body *src, int m,
                                          const double *x, int n, const double *depth, int nd,
                                          double *xt_out, double *ys_out, int *kept,
                                          mimic_error *err);
#endif
