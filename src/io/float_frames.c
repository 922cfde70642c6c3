/* The frames of a vertex cache, written atomically (see float_frames.h). */
#include "io/float_frames.h"

#include <stdlib.h>

#include "util/util.h"

mimic_result mimic_write_float_frames(const char *path, const mimic_anim *a,
                                      const unsigned char *head, size_t nhead, int big_endian,
                                      const char *what, mimic_error *err)
{
    if (!a || a->frames <= 0 || a->nv <= 0 || !a->pos)
        return mimic_fail(err, MIMIC_ERR_USAGE, "%s: empty animation", what);
    size_t row = (size_t)a->nv * 3;
    if (!mimic_all_finite_f(a->pos, row * (size_t)a->frames))
        return mimic_fail(err, MIMIC_ERR_USAGE, "%s: positions are not finite", what);
    unsigned char *b = mimic_calloc(row, 4);
    if (!b) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    mimic_atomic w;
    mimic_result r = mimic_atomic_begin(&w, path, err);
    if (r) {
        free(b);
        return r;
    }
    int bad = fwrite(head, 1, nhead, w.f) != nhead;
    for (int k = 0; k < a->frames && !bad; k++) {
        const float *p = a->pos + row * (size_t)k;
        for (size_t i = 0; i < row; i++)
            (big_endian ? mimic_put_bef32 : mimic_put_lef32)(b + 4 * i, p[i]);
        bad = fwrite(b, 4, row, w.f) != row;
    }
    free(b);
    return mimic_atomic_end(&w, bad, err);
}
