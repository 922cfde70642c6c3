/* Symmetric positive definite solves on row-major matrices with their upper
 * triangle set, in place and without copies.
 *
 * Read column-major, such a matrix is its own transpose with its lower
 * triangle set, so LAPACK factors it directly as A = L·Lᵀ; row-major, that
 * factor is U = Lᵀ in the upper triangle (A = Uᵀ·U), and the solves are two
 * triangular ones on row-major right-hand sides. LAPACKE's row-major entry
 * points instead copy the matrix transposed, scan it for NaNs and copy it
 * back, every call: 60% of the contact response's solve. */
#ifndef MIMIC_SPD_H
#define MIMIC_SPD_H

/* Factors A (n×n, row-major, upper triangle read; the lower one is left as it
 * was) in place. Returns 0, or LAPACK's info: > 0 when the leading minor of
 * that order is not positive definite. */
int mimic_spd_factor(int n, double *A);

/* Solves A·X = B for X, A factored by mimic_spd_factor, B (n×m, row-major)
 * overwritten by X. */
void mimic_spd_solve(int n, const double *A, int m, double *B);

/* Solves X·A = B for X (A symmetric: X = B·A⁻¹, the transpose of the
 * solve above), B (m×n, row-major) overwritten by X. */
void mimic_spd_solve_right(int n, const double *A, int m, double *B);
#endif
