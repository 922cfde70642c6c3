/* Contact response: keeps the target's limbs out of its body, frame by frame.
 *
 * The Context Graph's spatial term keeps the source's layout of body parts,
 * but on a target whose body is bulkier than the source's (or whose source
 * itself penetrates) a limb still sinks into the body. This term finds, on
 * each frame's solution, the target surface samples that lie inside a part
 * they may not touch, and solves again with rows that move each of them out
 * relative to the part it is in:
 *     w ‖(K(x_i) − K(x_j)) Wt − y_i‖²,   y_i = (p_i − p_j) + (δ_i + margin) n_j
 * where p_i is the sample's current position, j the nearest sample of a
 * non-adjacent part within `radius`, n_j its deformed outward normal and
 * δ_i = −(p_i − p_j)·n_j > 0 the depth (the nearest-normal inside test).
 * Relative rows leave it to the other terms which of the two moves (absolute
 * targets, measured, raised the distance to the exact answer by up to 0.7%
 * of the height). A pass detects again on the new solution: a sample still
 * inside asks again from its last target (y_i += (δ_i + margin) n_j: the
 * solve falls short of each target, and this sums the shortfalls); rows of
 * samples now outside stay, or they would fall back in. The solution stays a
 * harmonic map, so the neighbourhood moves with the samples.
 *
 * Samples found inside in the target's calibration pose itself (the model's
 * own overlaps) are left alone: the bars measure beyond the rest pose, and
 * pushing them fights the mesh as modelled.
 *
 * Samples: the target basis's collocation vertices (a farthest-point sample
 * of the surface), with their rest area-weighted normals. Normals of a frame:
 * the rest tangents mapped by the map's Jacobian, crossed. Parts and
 * adjacency are the Context Graph's (mimic_segment, mimic_parts_adjacency at
 * 2% of the height: parts that touch at rest may keep touching).
 * All positions are in the target basis's normalized coordinates. */
#ifndef MIMIC_CONTEXT_CONTACT_H
#define MIMIC_CONTEXT_CONTACT_H
#include "context/segment.h"
#include "geometry/grid.h"
#include "harmonic/mfs.h"

typedef struct mimic_contact_options {
    double radius;      /* search radius, fraction of the target height (0: 0.05) */
    double margin;      /* clearance a pushed sample gets (0: 0.005) */
    double tolerance;   /* depth below which a sample counts as outside (0: 0.002) */
} mimic_contact_options;

typedef struct mimic_contact {
    int ns, nb;
    int *part;              /* ns sample parts */
    double *K;              /* ns×nb basis values at the samples */
    double *D;              /* 3ns×nb gradients (row 3i+c: ∂/∂x_c) */
    double *t1, *t2;        /* ns×3 rest tangents, t1 × t2 = the rest normal */
    unsigned char adj[MIMIC_PART_COUNT * MIMIC_PART_COUNT];
    double radius, margin, tolerance;
    /* per frame */
    double *P;              /* ns×3 sample positions */
    double *N;              /* ns×3 deformed unit normals (computed on demand) */
    unsigned char *have_n;  /* ns */
    int *by_part;           /* ns: the samples, part by part (ascending within one) */
    int part_start[MIMIC_PART_COUNT + 1];   /* part p: by_part[part_start[p] .. part_start[p+1]) */
    mimic_grid grid[MIMIC_PART_COUNT];      /* per part over its samples in P, cell size radius */
    double box[MIMIC_PART_COUNT][6];        /* per part: its samples' lower and upper corners */
    unsigned char *at_rest; /* ns: 1 when the sample is inside already in the
                               calibration pose (the model's own overlaps, e.g.
                               armour plates): never pushed */
    int *row_of;            /* ns: the sample's row, -1 none */
    int nrows;
    int npush;              /* rows whose target moves their sample (last pass) */
    double *Kx;             /* nrows×nb (capacity ns) */
    double *y;              /* nrows×3 */
    int *row_pair;          /* nrows×2: the sample of each row and its nearest */
    double *row_w;          /* nrows: each row's weight factor in [0, 1] */
    double ramp;            /* samples up to this far outside (normalized) get rows
                               too, weighted up from 0 as they near */
    /* A base the map is added to (mimic_contact_set_base), or NULL */
    const double *base_p, *base_n;
} mimic_contact;

/* Builds the samples from the target basis tb (built on tcalib), its mesh
 * tm (topology; tcalib nv×3 model units holds its calibration positions),
 * vertex_part (tm->nv parts) and adj (MIMIC_PART_COUNT² adjacency, 1 =
 * may touch). opt may be NULL. Free with mimic_contact_free. */
mimic_result mimic_contact_build(mimic_contact *c, const mimic_harmonic_basis *tb,
                                 const mimic_mesh *tm, const double *tcalib,
                                 const int *vertex_part, const unsigned char *adj,
                                 const mimic_contact_options *opt, mimic_error *err);

/* Makes the samples' positions base_p + K·Wt and their normals base_n (both
 * ns×3, normalized; the arrays must outlive the frame's detections): the map
 * is then a correction added to another deformation (the skinned method's
 * contact response). A row's target y stays the pair's whole offset: the
 * correction's share is y − (base_p[i] − base_p[j]), row_pair gives i, j.
 * NULL, NULL: the map alone. */
void mimic_contact_set_base(mimic_contact *c, const double *base_p, const double *base_n);

/* Starts a frame: forgets the rows of the previous one. */
void mimic_contact_reset(mimic_contact *c);

/* One detection pass on the weights Wt (nb×3, target normalized): for every
 * sample found inside, appends its row (c->Kx, c->y) or moves its target on
 * (see above). Detection is continuous in the depth: a sample from `ramp`
 * outside to the tolerance inside gets a row of weight row_w rising
 * smoothly from 0 to 1 (a barrier that stiffens as two parts near, so no
 * row switches on at once between frames), its target at least as far out
 * as it is. Returns how many samples were found inside (0: none). */
int mimic_contact_detect(mimic_contact *c, const double *Wt);

/* The same pass with the samples' positions given (P, ns×3 normalized:
 * base_p + K·Wt computed by the caller; it may be c->P itself); needs a
 * base (its normals). */
int mimic_contact_detect_at(mimic_contact *c, const double *P);

void mimic_contact_free(mimic_contact *c);
#endif
