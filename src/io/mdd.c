/* MDD point cache (LightWave, Blender): big-endian int32 frames, int32
 * points, frames × float32 times (seconds), then frames × points × 3
 * float32. The writer stores times k/fps; the reader recovers fps from the
 * time step when the times are evenly spaced (else fps 0: caller default). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "io/float_frames.h"
#include "util/util.h"

static void anim_name(char dst[MIMIC_NAME_MAX], const char *path) {
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    const char *dot = strrchr(b, '.');
    mimic_set_name(dst, b, dot && dot != b ? (size_t)(dot - b) : strlen(b));
}

/* fps of evenly spaced times (within 1% of a step), rounded to an integer
 * when within 1e-3 of one (float times of k/30 give 29.9999…); else 0. */
static double times_fps(const float *t, int n) {
    if (n < 2) return 0;
    double dt = ((double)t[n - 1] - t[0]) / (n - 1);
    if (!(dt > 0)) return 0;
    for (int k = 0; k < n; k++)
        if (fabs(t[k] - (t[0] + k * dt)) > 0.01 * dt) return 0;
    double fps = 1.0 / dt;
    return fabs(fps - round(fps)) < 1e-3 ? round(fps) : fps;
}

mimic_result mimic_read_mdd(const char *path, mimic_anim *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    unsigned char *buf = NULL;
    size_t len = 0;
    float *times = NULL;
    mimic_result rc = mimic_read_file(path, (size_t)8 << 30, 0, &buf, &len, err);
    if (rc) return rc;
    if (len < 8) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "not an MDD file (shorter than its header)");
        goto done;
    }
    uint32_t frames = mimic_be32(buf), points = mimic_be32(buf + 4);
    if (frames == 0 || points == 0 || frames > MIMIC_MAX_COUNT || points > MIMIC_MAX_COUNT ||
        8 + (uint64_t)frames * 4 + (uint64_t)frames * points * 12 != len) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT,
                        "MDD header (%u frames, %u points) does not match the file size %zu",
                        (unsigned)frames, (unsigned)points, len);
        goto done;
    }
    times = mimic_calloc(frames, sizeof *times);
    if (!times) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (uint32_t k = 0; k < frames; k++) times[k] = mimic_bef32(buf + 8 + 4 * (size_t)k);
    if (!mimic_all_finite_f(times, frames)) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "MDD frame time is not a finite number");
        goto done;
    }
    rc = mimic_anim_alloc(out, (int)frames, (int)points, err);
    if (rc) goto done;
    const unsigned char *p = buf + 8 + 4 * (size_t)frames;
    size_t n = (size_t)frames * points * 3;
    for (size_t i = 0; i < n; i++) out->pos[i] = mimic_bef32(p + 4 * i);
    if (!mimic_all_finite_f(out->pos, n)) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "MDD position is not a finite number");
        goto done;
    }
    out->fps = times_fps(times, (int)frames);
    anim_name(out->name, path);
done:
    free(buf);
    free(times);
    if (rc) mimic_anim_free(out);
    return rc;
}

mimic_result mimic_write_mdd(const char *path, const mimic_anim *a, mimic_error *err) {
    if (!a || a->frames <= 0 || a->nv <= 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_mdd: empty animation");
    if (!(a->fps >= 0) || !isfinite(a->fps))
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_mdd: bad fps");
    double fps = a->fps > 0 ? a->fps : MIMIC_DEFAULT_FPS;
    /* Header: frames, points, then one time (seconds) per frame. */
    unsigned char *h = mimic_calloc(8 + 4 * (size_t)a->frames, 1);
    if (!h) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    mimic_put_be32(h, (uint32_t)a->frames);
    mimic_put_be32(h + 4, (uint32_t)a->nv);
    for (int k = 0; k < a->frames; k++) mimic_put_bef32(h + 8 + 4 * (size_t)k, (float)(k / fps));
    mimic_result r = mimic_write_float_frames(path, a, h, 8 + 4 * (size_t)a->frames, 1, "write_mdd", err);
    free(h);
    return r;
}
