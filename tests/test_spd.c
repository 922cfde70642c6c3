/* Symmetric positive definite solves in place (util/spd.h). */
#include <math.h>
#include "check.h"
#include "util/spd.h"

/* A = Bᵀ·B + I (n = 40, only its upper triangle given, the lower one
 * garbage) against a known X: the solves of A·X and of Xᵀ·A give X back to
 * rounding; a matrix with a negative pivot is refused with its order. */
TEST(solves_and_refuses)
{
    enum { N = 40, M = 3 };
    static double B[N * N], A[N * N], X[N * M], R[N * M];
    unsigned s = 7;
    for (int i = 0; i < N * N; i++) {
        s = s * 1103515245u + 12345u;
        B[i] = (double)(s >> 8) / (1u << 24) - 0.5;
    }
    for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) {
            double v = i == j;
            for (int k = 0; k < N; k++) v += B[k * N + i] * B[k * N + j];
            A[i * N + j] = j >= i ? v : 1e30;   /* the lower triangle is not read */
        }
    for (int i = 0; i < N * M; i++) X[i] = sin(i + 1.0);
    for (int i = 0; i < N; i++)
        for (int m = 0; m < M; m++) {
            double v = 0;
            for (int k = 0; k < N; k++) v += (k >= i ? A[i * N + k] : A[k * N + i]) * X[k * M + m];
            R[i * M + m] = v;
        }
    static double F[N * N];
    memcpy(F, A, sizeof F);
    CHECK(mimic_spd_factor(N, F) == 0);
    mimic_spd_solve(N, F, M, R);
    double worst = 0;
    for (int i = 0; i < N * M; i++) worst = fmax(worst, fabs(R[i] - X[i]));
    CHECK(worst < 1e-10);
    /* From the right: T = Xᵀ·A (M×N), and T·A⁻¹ gives Xᵀ back. */
    static double T[M * N];
    for (int i = 0; i < N; i++)
        for (int m = 0; m < M; m++) {
            double v = 0;
            for (int k = 0; k < N; k++) v += X[k * M + m] * (k <= i ? A[k * N + i] : A[i * N + k]);
            T[m * N + i] = v;
        }
    mimic_spd_solve_right(N, F, M, T);
    worst = 0;
    for (int i = 0; i < N; i++)
        for (int m = 0; m < M; m++) worst = fmax(worst, fabs(T[m * N + i] - X[i * M + m]));
    CHECK(worst < 1e-10);
    memcpy(F, A, sizeof F);
    F[5 * N + 5] = -1;   /* the sixth leading minor is not positive */
    CHECK(mimic_spd_factor(N, F) == 6);
}

int main(void)
{
    RUN(solves_and_refuses);
    DONE("test_spd");
}
