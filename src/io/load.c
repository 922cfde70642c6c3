/* Choosing a reader or writer by path; resolving the up axis. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

mimic_result mimic_clip_set_fps(mimic_clip *c, double fps, mimic_error *err)
{
    double rate = fps > 0 ? fps : c->fps > 0 ? c->fps : MIMIC_DEFAULT_FPS;
    /* A duration read at another rate can be any size (an IQM clip at
     * 1e-30 fps lasts 1e30 s): count the frames before making an int. */
    double frames = floor(c->duration * rate + 0.5) + 1;
    if (!(frames >= 1 && frames <= MIMIC_MAX_COUNT))
        return mimic_fail(err, MIMIC_ERR_INPUT, "clip '%s' has %.3g frames at %g fps", c->name,
                          frames, rate);
    c->fps = rate;
    c->frames = (int)frames;
    return MIMIC_OK;
}

mimic_result mimic_load(const char *path, const mimic_load_options *opt, mimic_character *out,
                        mimic_error *err)
{
    memset(out, 0, sizeof *out);
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    mimic_result r;
    if (mimic_is_dir(path)) r = mimic_read_obj_dir(path, out, err);
    else if (!strcmp(ext, "obj")) r = mimic_read_obj(path, &out->mesh, err);
    else if (!strcmp(ext, "ply")) r = mimic_read_ply(path, &out->mesh, err);
    else if (!strcmp(ext, "off")) r = mimic_read_off(path, &out->mesh, err);
    else if (!strcmp(ext, "iqm")) r = mimic_read_iqm(path, out, err);
    else if (!strcmp(ext, "md2")) r = mimic_read_md2(path, out, err);
    else if (!strcmp(ext, "json")) {
        mimic_up up = MIMIC_UP_UNKNOWN;
        r = mimic_read_joints(path, &out->skel, &up, err);
        if (!r && up) {
            out->up = up;
            out->up_from_format = 1;
        }
    } else if (!strcmp(ext, "pc2") || !strcmp(ext, "mdd"))
        r = mimic_fail(err, MIMIC_ERR_INPUT, "a %s file is a vertex cache without a mesh; "
                       "pass it with --anim next to its mesh", ext);
    else r = mimic_read_assimp(path, out, err);
    if (r) {
        mimic_character_free(out);
        return r;
    }
    if (opt && opt->up) out->up = opt->up;
    else if (!out->up_from_format || !out->up) out->up = mimic_detect_up(out);
    double fps = opt ? opt->fps : 0;
    for (int i = 0; i < out->nclips; i++)
        if ((r = mimic_clip_set_fps(&out->clips[i], fps, err))) {
            mimic_character_free(out);
            return r;
        }
    if (fps > 0)
        for (int i = 0; i < out->nanims; i++) out->anims[i].fps = fps;
    return MIMIC_OK;
}

mimic_result mimic_load_anim(const char *path, int nv, double fps, mimic_anim *out,
                             mimic_error *err)
{
    memset(out, 0, sizeof *out);
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    mimic_result r;
    if (!strcmp(ext, "pc2")) r = mimic_read_pc2(path, out, err);
    else if (!strcmp(ext, "mdd")) r = mimic_read_mdd(path, out, err);
    else if (!strcmp(ext, "md2") || mimic_is_dir(path)) {
        /* All frames of all groups, in file order. */
        mimic_character c;
        memset(&c, 0, sizeof c);
        r = mimic_is_dir(path) ? mimic_read_obj_dir(path, &c, err) : mimic_read_md2(path, &c, err);
        if (!r) {
            int frames = 0;
            for (int i = 0; i < c.nanims; i++) frames += c.anims[i].frames;
            r = mimic_anim_alloc(out, frames, c.mesh.nv, err);
            if (!r) {
                size_t off = 0;
                for (int i = 0; i < c.nanims; i++) {
                    size_t n = (size_t)c.anims[i].frames * 3 * c.mesh.nv;
                    memcpy(out->pos + off, c.anims[i].pos, n * sizeof(float));
                    off += n;
                }
                out->fps = c.nanims ? c.anims[0].fps : 0;
                const char *base = strrchr(path, '/');
                mimic_set_name(out->name, base && base[1] ? base + 1 : path, MIMIC_NAME_MAX);
            }
        }
        mimic_character_free(&c);
    } else
        r = mimic_fail(err, MIMIC_ERR_INPUT,
                       "not a vertex animation (expected .pc2, .mdd, .md2 or a folder of .obj)");
    if (r) return r;
    if (nv > 0 && out->nv != nv) {
        int got = out->nv;
        mimic_anim_free(out);
        return mimic_fail(err, MIMIC_ERR_INPUT,
                          "has %d vertices per frame but the mesh has %d — is it a cache of "
                          "another mesh?", got, nv);
    }
    if (fps > 0) out->fps = fps;
    if (!(out->fps > 0)) out->fps = MIMIC_DEFAULT_FPS;
    return MIMIC_OK;
}

mimic_result mimic_write_anim_auto(const char *path, const mimic_mesh *m, const mimic_anim *a,
                                   mimic_up up, mimic_error *err)
{
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    size_t n = strlen(path);
    if (m && a->nv != m->nv)
        return mimic_fail(err, MIMIC_ERR_USAGE, "animation has %d vertices, mesh %d", a->nv, m->nv);
    if (!strcmp(ext, "pc2")) return mimic_write_pc2(path, a, err);
    if (!strcmp(ext, "mdd")) return mimic_write_mdd(path, a, err);
    if (!strcmp(ext, "glb")) {
        mimic_glb_options o = {.up = up};
        return mimic_write_glb(path, m, a, &o, NULL, err);
    }
    if ((n && path[n - 1] == '/') || !ext[0] || mimic_is_dir(path))
        return mimic_write_obj_dir(path, m, a, err);
    return mimic_fail(err, MIMIC_ERR_USAGE,
                      "unknown output type '.%s' (use .pc2, .mdd, .glb or a folder)", ext);
}
