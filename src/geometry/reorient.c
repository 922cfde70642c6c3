/* Up directions: their axis and sign, names, and the rotations between them
 * (no mirror), each through the canonical rotation R_u taking +y to u. */
#include <string.h>

#include "mimic.h"

int mimic_up_axis(mimic_up up)
{
    switch (up) {
    case MIMIC_UP_X: case MIMIC_UP_NEG_X: return 0;
    case MIMIC_UP_Z: case MIMIC_UP_NEG_Z: return 2;
    default: return 1;
    }
}

int mimic_up_sign(mimic_up up)
{
    return up == MIMIC_UP_NEG_X || up == MIMIC_UP_NEG_Y || up == MIMIC_UP_NEG_Z ? -1 : 1;
}

mimic_up mimic_up_make(int axis, int sign)
{
    static const mimic_up pos[3] = {MIMIC_UP_X, MIMIC_UP_Y, MIMIC_UP_Z};
    static const mimic_up neg[3] = {MIMIC_UP_NEG_X, MIMIC_UP_NEG_Y, MIMIC_UP_NEG_Z};
    if (axis < 0 || axis > 2) return MIMIC_UP_UNKNOWN;
    return sign < 0 ? neg[axis] : pos[axis];
}

const char *mimic_up_name(mimic_up up)
{
    static const char *const names[2][3] = {{"x", "y", "z"}, {"-x", "-y", "-z"}};
    return names[mimic_up_sign(up) < 0][mimic_up_axis(up)];
}

mimic_up mimic_up_parse(const char *s)
{
    if (!s) return MIMIC_UP_UNKNOWN;
    int sign = 1;
    if (*s == '-' || *s == '+') sign = *s++ == '-' ? -1 : 1;
    if (s[0] < 'x' || s[0] > 'z' || s[1]) return MIMIC_UP_UNKNOWN;
    return mimic_up_make(s[0] - 'x', sign);
}

/* R_u as a signed permutation: row r of R_u has sign[r] at column col[r]. */
static void frame(mimic_up up, int col[3], int sign[3])
{
    static const int cols[7][3] = {{0, 1, 2}, {0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                   {1, 0, 2}, {0, 1, 2}, {0, 2, 1}};
    static const int signs[7][3] = {{1, 1, 1}, {1, 1, 1}, {1, -1, 1}, {1, -1, 1},
                                    {-1, 1, 1}, {1, -1, -1}, {1, 1, -1}};
    int k = up >= MIMIC_UP_UNKNOWN && up <= MIMIC_UP_NEG_Z ? (int)up : 0;
    memcpy(col, cols[k], sizeof cols[k]);
    memcpy(sign, signs[k], sizeof signs[k]);
}

/* p ← R_to · R_from⁻¹ · p, with R⁻¹ = Rᵀ: (Rᵀq)[col[r]] = sign[r]·q[r]. */
#define REORIENT(T)                                                        \
    if (!from || !to || from == to) return;                                \
    int cf[3], sf[3], ct[3], st[3];                                        \
    frame(from, cf, sf);                                                   \
    frame(to, ct, st);                                                     \
    for (size_t i = 0; i < n; i++) {                                       \
        T *q = p + 3 * i, c[3], d[3];                                      \
        for (int r = 0; r < 3; r++) c[cf[r]] = (T)sf[r] * q[r];            \
        for (int r = 0; r < 3; r++) d[r] = (T)st[r] * c[ct[r]];            \
        memcpy(q, d, sizeof d);                                            \
    }

void mimic_reorient_d(double *p, size_t n, mimic_up from, mimic_up to) { REORIENT(double) }
void mimic_reorient_f(float *p, size_t n, mimic_up from, mimic_up to) { REORIENT(float) }
