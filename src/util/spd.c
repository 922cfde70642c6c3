/* Symmetric positive definite solves in place (see spd.h). */
#include "util/spd.h"

#include <cblas.h>
#include <lapacke.h>

int mimic_spd_factor(int n, double *A)
{
    return (int)LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', n, A, n);
}

void mimic_spd_solve(int n, const double *A, int m, double *B)
{
    cblas_dtrsm(CblasRowMajor, CblasLeft, CblasUpper, CblasTrans, CblasNonUnit, n, m, 1.0, A, n, B, m);
    cblas_dtrsm(CblasRowMajor, CblasLeft, CblasUpper, CblasNoTrans, CblasNonUnit, n, m, 1.0, A, n, B, m);
}

void mimic_spd_solve_right(int n, const double *A, int m, double *B)
{
    cblas_dtrsm(CblasRowMajor, CblasRight, CblasUpper, CblasNoTrans, CblasNonUnit, m, n, 1.0, A, n, B, n);
    cblas_dtrsm(CblasRowMajor, CblasRight, CblasUpper, CblasTrans, CblasNonUnit, m, n, 1.0, A, n, B, n);
}
