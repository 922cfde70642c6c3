/* The rotation factor of a 3×3 matrix (polar decomposition). */
#ifndef MIMIC_GEOMETRY_POLAR_H
#define MIMIC_GEOMETRY_POLAR_H

/* The rotation of the polar decomposition F = R S of a 3×3 row-major matrix
 * (R with det +1: for a reflection, det F < 0, the nearest rotation
 * U diag(1, 1, −1) Vᵀ of F = U Σ Vᵀ; the identity when F is singular,
 * |det F| <= 1e-12 ‖F‖³). */
void mimic_polar_rotation(const double F[9], double R[9]);
#endif
