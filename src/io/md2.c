/* Quake II MD2 reader ("IDP2", version 8).
 *
 * The raw mesh is the MD2 vertex list (num_xyz) at frame 0 and its
 * triangles (texture-coordinate indices are validated and dropped). MD2
 * triangles are clockwise seen from outside (Quake II culls that way); they
 * are reversed to the counter-clockwise order of every other format, so
 * normals point outwards (test_io_formats measures a positive volume).
 * Frames decode as byte · scale + translate. Consecutive frames whose
 * names agree once trailing digits are stripped (stand01…stand40 → "stand")
 * form one vertex animation at 10 fps, Quake II's animation rate. MD2 is
 * z-up. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

#define MD2_HEADER 68
#define MD2_MAX_BYTES ((size_t)1 << 30)
#define MD2_FPS 10.0

/* Frame name (16 bytes, NUL-padded) with trailing digits removed. */
static size_t group_key(const unsigned char *name16, char out[17]) {
    size_t n = 0;
    while (n < 16 && name16[n]) {
        out[n] = (char)name16[n];
        n++;
    }
    while (n > 0 && out[n - 1] >= '0' && out[n - 1] <= '9') n--;
    out[n] = 0;
    return n;
}

/* Decodes frame f into nv×3 floats. Returns 0 if scale/translate are not
 * finite. */
static int decode_frame(const unsigned char *fr, int nv, float *out) {
    float s[3], t[3];
    for (int i = 0; i < 3; i++) {
        s[i] = mimic_lef32(fr + 4 * i);
        t[i] = mimic_lef32(fr + 12 + 4 * i);
    }
    if (!mimic_all_finite_f(s, 3) || !mimic_all_finite_f(t, 3)) return 0;
    const unsigned char *v = fr + 40;
    for (int i = 0; i < nv; i++)
        for (int c = 0; c < 3; c++) out[3 * i + c] = v[4 * i + c] * s[c] + t[c];
    return mimic_all_finite_f(out, 3 * (size_t)nv);
}

mimic_result mimic_read_md2(const char *path, mimic_character *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result rc = mimic_read_file(path, MD2_MAX_BYTES, 0, &buf, &len, err);
    if (rc) return rc;
    mimic_character c;
    memset(&c, 0, sizeof c);
    if (len < MD2_HEADER || memcmp(buf, "IDP2", 4) != 0) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "not an MD2 file (no IDP2 header)");
        goto done;
    }
    int32_t h[17];
    for (int i = 0; i < 17; i++) h[i] = (int32_t)mimic_le32(buf + 4 * i);
    if (h[1] != 8) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "unsupported MD2 version %d", (int)h[1]);
        goto done;
    }
    int32_t framesize = h[4], num_skins = h[5], num_xyz = h[6], num_st = h[7], num_tris = h[8],
            num_glcmds = h[9], num_frames = h[10], ofs_skins = h[11], ofs_st = h[12],
            ofs_tris = h[13], ofs_frames = h[14], ofs_glcmds = h[15], ofs_end = h[16];
    if (num_xyz <= 0 || num_tris <= 0 || num_frames <= 0 || num_skins < 0 || num_st < 0 ||
        num_glcmds < 0 || num_xyz > MIMIC_MAX_COUNT || num_tris > MIMIC_MAX_COUNT) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "bad MD2 counts (%d vertices, %d triangles, %d frames)",
                        (int)num_xyz, (int)num_tris, (int)num_frames);
        goto done;
    }
    if (framesize < 40 || (framesize - 40) / 4 < num_xyz) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "MD2 frame size %d too small for %d vertices",
                        (int)framesize, (int)num_xyz);
        goto done;
    }
    /* Every table must lie inside the file, after the header. */
    const struct { const char *what; int32_t ofs, count, size; } tab[] = {
        {"skins", ofs_skins, num_skins, 64},   {"texture coordinates", ofs_st, num_st, 4},
        {"triangles", ofs_tris, num_tris, 12}, {"frames", ofs_frames, num_frames, framesize},
        {"GL commands", ofs_glcmds, num_glcmds, 4}};
    for (size_t i = 0; i < sizeof tab / sizeof tab[0]; i++) {
        if (tab[i].count == 0) continue;
        if (tab[i].ofs < MD2_HEADER ||
            (uint64_t)tab[i].ofs + (uint64_t)tab[i].count * (uint64_t)tab[i].size > len) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "MD2 %s (%d at offset %d) extend past the end of the file",
                            tab[i].what, (int)tab[i].count, (int)tab[i].ofs);
            goto done;
        }
    }
    if (ofs_end < MD2_HEADER || (uint64_t)ofs_end > len) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "MD2 end offset %d outside the file (%zu bytes)",
                        (int)ofs_end, len);
        goto done;
    }

    mimic_mesh *m = &c.mesh;
    m->nv = num_xyz;
    m->npoly = num_tris;
    m->v = mimic_calloc((size_t)num_xyz * 3, sizeof *m->v);
    m->poly_start = mimic_calloc((size_t)num_tris + 1, sizeof *m->poly_start);
    m->poly_idx = mimic_calloc((size_t)num_tris * 3, sizeof *m->poly_idx);
    m->sub = mimic_calloc(1, sizeof *m->sub);
    if (!m->v || !m->poly_start || !m->poly_idx || !m->sub) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int t = 0; t < num_tris; t++) {
        const unsigned char *p = buf + ofs_tris + 12 * (size_t)t;
        for (int k = 0; k < 3; k++) {
            int vi = mimic_le16(p + 2 * k), ti = mimic_le16(p + 6 + 2 * k);
            if (vi >= num_xyz || (num_st > 0 && ti >= num_st)) {
                rc = mimic_fail(err, MIMIC_ERR_INPUT, "MD2 triangle %d has an index out of range", t);
                goto done;
            }
            m->poly_idx[3 * t + 2 - k] = vi;
        }
        m->poly_start[t + 1] = 3 * (t + 1);
    }

    /* Groups of consecutive frames: count them, then decode. */
    int ngroups = 0;
    char key[17], prev[17] = "";
    for (int f = 0; f < num_frames; f++) {
        group_key(buf + ofs_frames + (size_t)f * framesize + 24, key);
        if (f == 0 || strcmp(key, prev) != 0) ngroups++;
        memcpy(prev, key, sizeof key);
    }
    c.anims = mimic_calloc((size_t)ngroups, sizeof *c.anims);
    if (!c.anims) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int f = 0, g = -1; f < num_frames;) {
        group_key(buf + ofs_frames + (size_t)f * framesize + 24, key);
        int n = 1;
        char k2[17];
        while (f + n < num_frames) {
            group_key(buf + ofs_frames + (size_t)(f + n) * framesize + 24, k2);
            if (strcmp(k2, key) != 0) break;
            n++;
        }
        mimic_anim *a = &c.anims[++g];
        rc = mimic_anim_alloc(a, n, num_xyz, err);
        if (rc) goto done;
        c.nanims = g + 1;
        mimic_set_name(a->name, key[0] ? key : "anim", key[0] ? strlen(key) : 4);
        a->fps = MD2_FPS;
        for (int j = 0; j < n; j++) {
            const unsigned char *fr = buf + ofs_frames + (size_t)(f + j) * framesize;
            if (!decode_frame(fr, num_xyz, a->pos + (size_t)j * 3 * num_xyz)) {
                rc = mimic_fail(err, MIMIC_ERR_INPUT, "MD2 frame %d has a non-finite scale or offset",
                                f + j);
                goto done;
            }
        }
        f += n;
    }
    for (size_t i = 0; i < (size_t)num_xyz * 3; i++) m->v[i] = c.anims[0].pos[i];
    const char *b = strrchr(path, '/');
    b = b ? b + 1 : path;
    const char *dot = strrchr(b, '.');
    mimic_set_name(m->sub[0].name, b, dot && dot != b ? (size_t)(dot - b) : strlen(b));
    m->nsub = 1;
    m->sub[0].vertex_count = m->nv;
    m->sub[0].poly_count = m->npoly;
    rc = mimic_mesh_finish(m, err);
    c.up = MIMIC_UP_Z;
    c.up_from_format = 1;
done:
    free(buf);
    if (rc) mimic_character_free(&c);
    else *out = c;
    return rc;
}
