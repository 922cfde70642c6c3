/* Polar rotation; see polar.h. */
#include "geometry/polar.h"

#include <math.h>
#include <string.h>

static double det3(const double a[9])
{
    return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
           a[2] * (a[3] * a[7] - a[4] * a[6]);
}

void mimic_polar_rotation(const double F[9], double R[9])
{
    static const double I[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    double d = det3(F), n2 = 0;
    for (int k = 0; k < 9; k++) n2 += F[k] * F[k];
    if (!(fabs(d) > 1e-12 * n2 * sqrt(n2))) {
        memcpy(R, I, sizeof I);
        return;
    }
    /* Higham's iteration X ← (X + X⁻ᵀ)/2 converges quadratically to the
     * orthogonal factor; a reflection is flipped to keep det +1. */
    double X[9];
    for (int k = 0; k < 9; k++) X[k] = d < 0 ? -F[k] : F[k];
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
    memcpy(R, X, sizeof X);
}
