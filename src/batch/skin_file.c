/* Skin weights as a small binary file (the calibration cache's entries);
 * see mimic_skin_write in mimic.h. */
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

static const char magic[8] = {'M', 'I', 'M', 'I', 'C', 'S', 'K', '1'};

mimic_result mimic_skin_write(const char *path, const mimic_skin *s, int njoints, mimic_error *err)
{
    if (!s->start || s->nv <= 0) return mimic_fail(err, MIMIC_ERR_USAGE, "empty skin");
    uint32_t ne = (uint32_t)s->start[s->nv];
    size_t n = 20 + 4 * ((size_t)s->nv + 1) + 8 * (size_t)ne;
    unsigned char *b = mimic_calloc(n, 1);
    if (!b) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    memcpy(b, magic, 8);
    mimic_put_le32(b + 8, (uint32_t)s->nv);
    mimic_put_le32(b + 12, (uint32_t)njoints);
    mimic_put_le32(b + 16, ne);
    unsigned char *p = b + 20;
    for (int i = 0; i <= s->nv; i++, p += 4) mimic_put_le32(p, (uint32_t)s->start[i]);
    for (uint32_t i = 0; i < ne; i++, p += 4) mimic_put_le32(p, (uint32_t)s->joint[i]);
    for (uint32_t i = 0; i < ne; i++, p += 4) mimic_put_lef32(p, s->weight[i]);
    mimic_atomic out;
    mimic_result r = mimic_atomic_begin(&out, path, err);
    if (!r) r = mimic_atomic_end(&out, fwrite(b, 1, n, out.f) != n, err);
    free(b);
    return r;
}

mimic_result mimic_skin_read(const char *path, int nv, int njoints, mimic_skin *out, mimic_error *err)
{
    memset(out, 0, sizeof *out);
    unsigned char *b;
    size_t len;
    mimic_result r = mimic_read_file(path, (size_t)1 << 31, 0, &b, &len, err);
    if (r) return r;
    if (len < 20 || memcmp(b, magic, 8)) {
        free(b);
        return mimic_fail(err, MIMIC_ERR_INPUT, "not a mimic skin file");
    }
    uint32_t fnv = mimic_le32(b + 8), fj = mimic_le32(b + 12), ne = mimic_le32(b + 16);
    if ((int64_t)fnv != nv || (int64_t)fj != njoints || ne > MIMIC_MAX_COUNT ||
        len != 20 + 4 * ((size_t)nv + 1) + 8 * (size_t)ne) {
        free(b);
        return mimic_fail(err, MIMIC_ERR_INPUT, "skin of %u vertices and %u joints (%u entries), "
                          "expected %d and %d", fnv, fj, ne, nv, njoints);
    }
    out->nv = nv;
    out->start = mimic_calloc((size_t)nv + 1, sizeof(int));
    out->joint = mimic_calloc(ne, sizeof(int));
    out->weight = mimic_calloc(ne, sizeof(float));
    if (!out->start || !out->joint || !out->weight) {
        free(b);
        mimic_skin_free(out);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    const unsigned char *p = b + 20;
    int ok = 1;
    for (int i = 0; i <= nv; i++, p += 4) {
        uint32_t x = mimic_le32(p);
        ok &= x <= ne && (i ? x >= (uint32_t)out->start[i - 1] : x == 0);
        out->start[i] = (int)x;
    }
    ok &= (uint32_t)out->start[nv] == ne;
    for (uint32_t i = 0; i < ne; i++, p += 4) {
        uint32_t x = mimic_le32(p);
        ok &= x < (uint32_t)njoints;
        out->joint[i] = (int)x;
    }
    for (uint32_t i = 0; i < ne; i++, p += 4) {
        out->weight[i] = mimic_lef32(p);
        ok &= out->weight[i] >= 0 && out->weight[i] <= 1;
    }
    free(b);
    if (!ok) {
        mimic_skin_free(out);
        return mimic_fail(err, MIMIC_ERR_INPUT, "corrupt skin file (an offset, joint or weight out of range)");
    }
    return MIMIC_OK;
}
