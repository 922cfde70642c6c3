/* Polar rotation; see polar.h. */
#include "geometry/polar.h"

#include <lapacke.h>
#include <math.h>
#include <string.h>

static double det3(const double a[9])
{
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
}

void mimic_polar_rotation(const double F[9], double R[9])
{
    static const double ID[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double d = det3(F), n2 = 0;
    for (int k = 0; k < 9; k++) n2 += F[k] * F[k];
    if (!(fabs(d) > 1e-12 * n2 * sqrt(n2))) {
        memcpy(R, ID, sizeof ID);
        return;
    }
    /* Higham's iteration X ← (X + X⁻ᵀ)/2 converges quadratically to the
     * orthogonal factor. */
    double X[9];
    memcpy(X, F, sizeof X);
    for (int it = 0; it < 30; it++) {
        double dx = det3(X);
        if (!(fabs(dx) > 1e-300)) break;
        /* X⁻ᵀ = cofactor(X) / det */
        double C[9] = {X[4] * X[8] - X[5] * X[7], X[5] * X[6] - X[3] * X[8], X[3] * X[7] - X[4] * X[6],
                       X[2] * X[7] - X[1] * X[8], X[0] * X[8] - X[2] * X[6], X[1] * X[6] - X[0] * X[7],
                       X[1] * X[5] - X[2] * X[4], X[2] * X[3] - X[0] * X[5], X[0] * X[4] - X[1] * X[3]};
        double change = 0;
        for (int k = 0; k < 9; k++) {
            double n = 0.5 * (X[k] + C[k] / dx);
            change += fabs(n - X[k]);
            X[k] = n;
        }
        if (change < 1e-14) break;
    }
    /* A reflection (det F < 0: points nearly in a plane, a flattened
     * element) becomes the nearest rotation, U diag(1, 1, −1) Vᵀ = X (I −
     * 2 v vᵀ) with v the direction F stretches least (S = Xᵀ F's smallest
     * eigenvector). Negating F instead turned the rotation half round:
     * snoutx10k's neck, fitted to its collar ring alone, flipped 180°
     * between frames (a 20% pop on mrfixit's shoulders). */
    if (d < 0) {
        double S[9], w[3];
        for (int r = 0; r < 3; r++)
            for (int c = 0; c < 3; c++)
                S[3 * r + c] = X[r] * F[c] + X[3 + r] * F[3 + c] + X[6 + r] * F[6 + c];
        for (int r = 0; r < 3; r++)
            for (int c = r + 1; c < 3; c++) S[3 * r + c] = S[3 * c + r] = 0.5 * (S[3 * r + c] + S[3 * c + r]);
        if (LAPACKE_dsyev(LAPACK_ROW_MAJOR, 'V', 'U', 3, S, 3, w) != 0) {
            memcpy(R, ID, sizeof ID);
            return;
        }
        const double v[3] = {S[0], S[3], S[6]};   /* column 0: the smallest eigenvalue */
        for (int r = 0; r < 3; r++) {
            double xv = X[3 * r] * v[0] + X[3 * r + 1] * v[1] + X[3 * r + 2] * v[2];
            for (int c = 0; c < 3; c++) R[3 * r + c] = X[3 * r + c] - 2 * xv * v[c];
        }
        return;
    }
    memcpy(R, X, sizeof X);
}
