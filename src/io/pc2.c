/* PC2 point cache (Blender, 3ds Max): a 32-byte little-endian header
 * "POINTCACHE2\0", int32 version (1), int32 points, float32 start frame,
 * float32 sample rate, int32 samples; then samples × points × 3 float32.
 * The sample-rate field holds the time between samples. mimic writes start
 * 0 and 1/fps (seconds per sample, as Blender's Mesh Cache modifier reads it
 * in its Seconds mode), so a 24 fps cache reads back at 24 fps. Writers that
 * count it in frames (3ds Max, Blender's PC2 exporter: 1 = one sample per
 * frame, 0.5 = two) store no rate: a field of 1/6 s or more, or none at all,
 * leaves fps 0 (the caller's default). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "io/float_frames.h"
#include "util/util.h"

#define PC2_HEADER 32

/* Base name of path without directory and extension, as an anim name. */
static void anim_name(char dst[MIMIC_NAME_MAX], const char *path) {
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    const char *dot = strrchr(b, '.');
    mimic_set_name(dst, b, dot && dot != b ? (size_t)(dot - b) : strlen(b));
}

mimic_result mimic_read_pc2(const char *path, mimic_anim *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result rc = mimic_read_file(path, (size_t)8 << 30, 0, &buf, &len, err);
    if (rc) return rc;
    if (len < PC2_HEADER || memcmp(buf, "POINTCACHE2", 12) != 0) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "not a PC2 file (no POINTCACHE2 header)");
        goto done;
    }
    uint32_t version = mimic_le32(buf + 12), points = mimic_le32(buf + 16),
             samples = mimic_le32(buf + 28);
    if (version != 1) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "unsupported PC2 version %u", (unsigned)version);
        goto done;
    }
    if (points == 0 || samples == 0 || points > MIMIC_MAX_COUNT || samples > MIMIC_MAX_COUNT ||
        (uint64_t)points * samples * 12 != len - PC2_HEADER) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT,
                        "PC2 header (%u points, %u samples) does not match the file size %zu",
                        (unsigned)points, (unsigned)samples, len);
        goto done;
    }
    rc = mimic_anim_alloc(out, (int)samples, (int)points, err);
    if (rc) goto done;
    size_t n = (size_t)points * samples * 3;
    for (size_t i = 0; i < n; i++) out->pos[i] = mimic_lef32(buf + PC2_HEADER + 4 * i);
    if (!mimic_all_finite_f(out->pos, n)) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "PC2 position is not a finite number");
        goto done;
    }
    float step = mimic_lef32(buf + 24);
    double fps = step > 0 && step <= 1.0f / 6 ? 1.0 / step : 0;
    /* 1/fps went through a float: 24 comes back as 24.0000009. */
    out->fps = fabs(fps - round(fps)) < 1e-5 * fps ? round(fps) : fps;
    anim_name(out->name, path);
done:
    free(buf);
    if (rc) mimic_anim_free(out);
    return rc;
}

mimic_result mimic_write_pc2(const char *path, const mimic_anim *a, mimic_error *err) {
    if (!a) return mimic_fail(err, MIMIC_ERR_USAGE, "write_pc2: empty animation");
    unsigned char h[PC2_HEADER];
    memcpy(h, "POINTCACHE2", 12);
    mimic_put_le32(h + 12, 1);
    mimic_put_le32(h + 16, (uint32_t)a->nv);
    mimic_put_lef32(h + 20, 0.0f);   /* start */
    mimic_put_lef32(h + 24, a->fps > 0 ? (float)(1.0 / a->fps) : 1.0f);
    mimic_put_le32(h + 28, (uint32_t)a->frames);
    return mimic_write_float_frames(path, a, h, sizeof h, 0, "write_pc2", err);
}
