/* Synthesis (METHOD.md §4): the target's harmonic map of each frame, from the
 * source's Jacobians, root motion and bone directions, then the target's
 * vertices.
 *
 * Unknown: Wt (nb×3, the target basis's weights). Per frame it minimises
 *   Σ_p ‖Dt(p) Wt − G_p‖²                 Jacobians at the points (joints,
 *                                          points along bones)
 * + λ_smooth Σ_c ‖H(c) Wt‖²               Hessians at the target basis's
 *                                          collocation points
 * + λ_pos ‖K(root) Wt − root(k)‖²         root anchored
 * + λ_bone Σ_(a,b) ‖(K(a) − K(b)) Wt − l_ab d_ab‖²   bone lengths
 * + Σ_blocks w ‖R Wt − rhs(k)‖²           extension rows (Context Graph)
 * + ridge ‖Wt‖²                           keeps the factorization definite
 * Every matrix is frame-independent, so AᵀA is accumulated and Cholesky
 * factored once; a frame builds Aᵀb and solves for the 3 columns at once.
 * Bone directions d_ab start as the deformed source bone's direction (the
 * analysis's image of the source points) and are re-estimated from the
 * solution (bone_iters solves in all).
 * All quantities are in the target basis's normalized coordinates (height 1). */
#ifndef MIMIC_SYNTHESIS_H
#define MIMIC_SYNTHESIS_H
#include "harmonic/analysis.h"

typedef struct mimic_synthesis_weights {
    double smooth;      /* λ_smooth; < 0: 0; 0: default */
    double pos;         /* λ_pos; 0: default */
    double bone;        /* λ_bone; < 0: 0; 0: default */
    double ridge;       /* Tikhonov weight relative to the mean diagonal of AᵀA;
                           0: default */
    int bone_iters;     /* solves per frame (>= 1); 0: default */
} mimic_synthesis_weights;

/* The defaults (see synthesis.c for the measurements behind them). */
mimic_synthesis_weights mimic_synthesis_default_weights(void);

typedef struct mimic_synthesis_setup {
    const mimic_harmonic_basis *basis;  /* target basis */
    const double *rest;     /* nv×3 target rest vertices (model units), evaluated per frame */
    int nv;
    const double *points;   /* np×3 target points (model units); point p corresponds to
                               the analysis's point p */
    int np;
    const int *bones;       /* nbones×2 point indices (a, b): a bone from a to b */
    int nbones;
    int root;               /* point index anchored by E_pos */
    int up;                 /* up axis: 0 x, 1 y, 2 z (root height above lowest vertex) */
    int up_sign;            /* its direction: -1 down the axis, else +1 */
} mimic_synthesis_setup;

typedef struct mimic_synthesis_block {
    int nr;
    double weight;
    double *R;          /* nr×nb */
} mimic_synthesis_block;

typedef struct mimic_synthesis {
    int nb, np, nbones, root, iters;
    mimic_synthesis_weights w;
    double *Dt;         /* 3np×nb gradients at the target points */
    int nbs;            /* the source basis's functions */
    double *P;          /* nb×nbs: Dtᵀ D_s, the Jacobian rows' Aᵀb per source weight */
    double *Kp;         /* np×nb values at the target points */
    double *Bm;         /* nbones×nb: K(a) − K(b) */
    int *bones;         /* nbones×2 */
    double *len;        /* nbones target rest lengths, normalized */
    double root_t[3];   /* target root rest position, normalized */
    double root_s[3];   /* source root rest position, source-normalized */
    double root_ratio;  /* target/source root height above the lowest rest vertex */
    double *M;          /* nb×nb normal matrix (upper), Cholesky factor once factored */
    double *M0;         /* nb×nb: M before factoring */
    double *M1, *M2;    /* nb×nb: M0 plus a frame's extra rows; its factor */
    int rows_in_M1;     /* extra rows already added to M1 */
    double *rhs_last;   /* nb×3: the last solve's right-hand side */
    int factored;
    int nblocks;
    mimic_synthesis_block *blocks;
    double *rhs, *rhs0, *T, *dir;   /* scratch: nb×3, nb×3, nbones×3, nbones×3 */
    double *Wt;         /* nb×3: the last frame's solution */
    mimic_mfs_eval eval;    /* K(V, U) at the target rest vertices */
} mimic_synthesis;

/* Builds the frame-independent part: gradients/values at the target points,
 * the smoothness Hessians, and AᵀA (not yet factored, so blocks can still be
 * added). `an` is the source analysis (its point count must equal
 * setup->np; its rest points give the source root). w may be NULL. */
mimic_result mimic_synthesis_prepare(mimic_synthesis *s, const mimic_synthesis_setup *setup,
                                     const mimic_analysis *an, const mimic_synthesis_weights *w,
                                     mimic_error *err);

/* Adds the constant rows R (nr×nb row-major, applied to each of the three
 * output columns) with weight w to the energy: w ‖R Wt − rhs(k)‖², rhs given
 * per frame to mimic_synthesis_frame. Only before the first frame. Returns
 * the block's index through *id (may be NULL). */
mimic_result mimic_synthesis_add_rows(mimic_synthesis *s, const double *R, int nr, double w,
                                      int *id, mimic_error *err);

/* Cholesky-factors AᵀA (dpotrf). Called by the first frame if not before. */
mimic_result mimic_synthesis_factor(mimic_synthesis *s, mimic_error *err);

/* One frame: W (nbs×3, the source map's weights) and fp (the images of the
 * root and of the bones' end points, indexed like the points) from
 * mimic_analysis_frame of the source frame; block_rhs[i] (nr_i×3,
 * target-normalized) for each added block, or block_rhs NULL / block_rhs[i]
 * NULL for zero. Writes the target vertices (nv×3 float, model units) to
 * out, the weights to s->Wt. */
mimic_result mimic_synthesis_frame(mimic_synthesis *s, const double *W, const double *fp,
                                   const double *const *block_rhs, float *out,
                                   mimic_error *err);

/* Per-frame extra rows: after mimic_synthesis_frame, rows_reset starts an
 * empty set; rows_solve solves the frame again with the energy
 *     + ‖Kx Wt − y‖²   (weights folded into the rows)
 * over all nr rows given so far: Kx (nr×nb row-major, over the target basis)
 * and y (nr×3, target-normalized). Rows are only ever appended and a row
 * never changes (its target y may): each call adds the outer products of the
 * rows new since the last call to the normal matrix (O(new·nb²)) and factors
 * it anew (O(nb³/3)). The frame's own right-hand side (its last bone
 * iteration's) is kept. Leaves the weights in s->Wt; evaluates nothing. */
void mimic_synthesis_rows_reset(mimic_synthesis *s);
mimic_result mimic_synthesis_rows_solve(mimic_synthesis *s, const double *Kx, const double *y,
                                        int nr, mimic_error *err);

/* mimic_synthesis_rows_solve with a prior added to the energy,
 *     + lambda · tr((Wt − C)ᵀ P (Wt − C))
 * P nb×nb symmetric positive semi-definite (upper triangle read), C nb×3:
 * what pulls a correction towards C where no row asks otherwise. */
mimic_result mimic_synthesis_rows_solve_prior(mimic_synthesis *s, const double *Kx, const double *y,
                                              int nr, const double *P, double lambda, const double *C,
                                              mimic_error *err);

void mimic_synthesis_free(mimic_synthesis *s);

/* Interior points per bone for mimic_bone_points: measured self-retarget mean
 * error 3.8% of the height with none, 1.2% with 1, 0.68% with 5, 0.65% with 8
 * (mrfixit, see synthesis.c). */
#define MIMIC_BONE_SAMPLES 5

/* Points where Jacobians are transferred: the m joints (m×3, parents in
 * `parent`, -1 for roots), then `per_bone` evenly spaced interior points on
 * each joint-to-parent segment. *points ((m + per_bone·nb)×3) and *bones
 * (nb×2: (parent, joint) point indices, one per joint with a parent) are
 * allocated here (free them). The same call on source and target joints in
 * the same order yields corresponding lists. */
mimic_result mimic_bone_points(const double *joints, const int *parent, int m, int per_bone,
                               double **points, int *np, int **bones, int *nbones,
                               mimic_error *err);
#endif
