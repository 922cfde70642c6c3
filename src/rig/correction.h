/* The skinned method's contact response: a harmonic map (METHOD.md §2, on
 * the target's rest mesh) used as a smooth displacement field added to the
 * skinned frame, solved each frame from the Context Graph's contact rows
 * (context/contact.h: target samples inside a part they may not touch are
 * moved out relative to it) and carried from frame to frame:
 *     E(W) = keep ‖W − W_prev‖²_K + (1 − keep) ‖W‖²_K + w Σ_r ‖K_r W − t_r‖²
 * with ‖W‖²_K the mean squared field over the samples. With no contact the
 * field fades by `keep` a frame; a contact that starts pulls it in through
 * the same term; so the response neither switches on nor off between two
 * frames (no popping). Frames must come in order. */
#ifndef MIMIC_SYNTHESIS_CORRECTION_H
#define MIMIC_SYNTHESIS_CORRECTION_H
#include "context/contact.h"
#include "harmonic/mfs.h"

typedef struct mimic_correction {
    mimic_harmonic_basis basis;
    mimic_contact contact;
    mimic_mfs_eval eval;        /* the field at every welded target vertex (one
                                   position each: a quarter of MakeHuman's raw ones) */
    const mimic_mesh *mesh;
    int nb, ns;
    double *G;                  /* ns×nb: K NK⁻¹ (row i: NK⁻¹ k_iᵀ), NK = KᵀK / ns
                                   over the samples (see solve) */
    double *U, *Gr, *V;         /* ns×nb, ns×nb, ns×3 scratch: a pass's rows u_r,
                                   NK⁻¹ u_r and right-hand sides */
    double *S;                  /* rows×rows scratch, S_cap doubles */
    size_t S_cap;
    double *H;                  /* ns×ns: K NK⁻¹ Kᵀ = K Gᵀ, what a row's solution moves
                                   at every sample (see solve) */
    int *rpair;                 /* 2ns scratch: a pass's rows' sample pairs */
    double *rsw;                /* ns scratch: their √w */
    double *W, *Wprev;
    double *KW, *KWprev;        /* ns×3: K W and K W_prev, the field at the samples */
    double *bp, *bn;            /* ns×3: a frame's sample positions and normals */
    int *ring_start, *ring;     /* per sample (ns+1, CSR): the triangles at its welded
                                   vertex, once per corner there (its normal's terms) */
    float *field;               /* FIELD_BATCH×nwelded×3 scratch: fields of frames */
    double *Z1, *Z2;            /* nb×3: the smoothed solutions (two stages) */
    double w_row, keep, smooth;
    int passes;
    long rows;                  /* contact rows over the frames */
} mimic_correction;

/* Builds the field's basis on tgt's rest mesh, its body parts (from its
 * joints) and the contact samples. w_contact: weight of a contact row
 * (0: default); keep: the fraction of the previous frame's field kept
 * (0: default). */
mimic_result mimic_correction_prepare(mimic_correction *c, const mimic_character *tgt,
                                      double w_contact, double keep, int threads,
                                      mimic_error *err);

/* Adds this frame's field to frame (target nv×3 float, in place). */
mimic_result mimic_correction_frame(mimic_correction *c, float *frame, mimic_error *err);

/* Adds the response to a whole clip instead: nf frames (target nv×3 float
 * each, skinned, in place), each frame's field solved on its own, then the
 * fields smoothed in time over a Gaussian of sigma frames keeping goal
 * times each frame's push at its rows in at most `iters` rounds of raises
 * (util/smooth_peaks.h), so a contact grows in before and fades out after.
 * Leaves nothing carried. */
mimic_result mimic_correction_clip(mimic_correction *c, int nf, float *frames, double sigma,
                                   double goal, int iters, mimic_error *err);

/* Forgets the field carried from frame to frame, as before a first frame. */
void mimic_correction_reset(mimic_correction *c);

void mimic_correction_free(mimic_correction *c);
#endif
