/* Smoothing a clip's per-frame corrections in time without losing their
 * peaks (the contact responses' rows over a whole clip: synthesis/retarget.c,
 * rig/correction.c). */
#ifndef MIMIC_SMOOTH_PEAKS_H
#define MIMIC_SMOOTH_PEAKS_H
#include "mimic.h"

/* Replaces the nf corrections X (nf×d, row-major, frame by frame) by a
 * target T convolved in time with a Gaussian of `sigma` frames (truncated
 * at 4 sigma, renormalised at the ends so a constant stays), where T starts
 * at X and is raised frame by frame
 * until every frame's smoothed correction reaches `goal` times its own
 * along itself: ⟨X̃_t, X_t⟩ ≥ (goal − 1e-3)⟨X_t, X_t⟩ (at most `iters`
 * rounds of raises, and at most twice what a frame alone would need added
 * to a frame's target). So a correction needed in a frame is kept there, and
 * grows in and fades out over the frames around it instead of in one step.
 * The kernel is positive, so a correction never swings to the other side
 * around its peak (a Whittaker smoother, a third-difference penalty, did so
 * by 10% of the peak).
 * Inputs:  nf frames (< 2: X is left as it is), d values a frame,
 *          sigma in frames (≤ 0: X is left as it is), goal > 0,
 *          iters ≥ 0, metric(user, t, x, mx) the frame's inner product
 *          as a symmetric positive semi-definite map: mx = M_t x (d values
 *          each; ⟨a, b⟩ = a · M_t b; M_t = 0 for a frame with nothing to
 *          keep), called once a frame.
 * Outputs: X smoothed. MIMIC_ERR_INTERNAL when out of memory (X then
 *          unchanged). */
typedef void (*mimic_frame_metric_fn)(void *user, int t, const double *x, double *mx);

mimic_result mimic_smooth_keep_peaks(int nf, int d, double *X, double sigma, double goal,
                                     mimic_frame_metric_fn metric, void *user, int iters,
                                     mimic_error *err);
#endif
