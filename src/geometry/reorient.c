/* Changing the up axis between y and z by a rotation about x (no mirror). */
#include "mimic.h"

#define REORIENT(T)                                              \
    if (!from || !to || from == to) return;                      \
    for (size_t i = 0; i < n; i++) {                             \
        T y = p[3 * i + 1], z = p[3 * i + 2];                    \
        if (to == MIMIC_UP_Y) { p[3 * i + 1] = z; p[3 * i + 2] = -y; } \
        else { p[3 * i + 1] = -z; p[3 * i + 2] = y; }            \
    }

void mimic_reorient_d(double *p, size_t n, mimic_up from, mimic_up to) { REORIENT(double) }
void mimic_reorient_f(float *p, size_t n, mimic_up from, mimic_up to) { REORIENT(float) }
