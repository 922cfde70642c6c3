/* The motion a program works on: a character's clip or vertex animation, or
 * an animation file's, chosen by name and baked to vertex positions
 * (mimic_motion_load), and clips added from animation files. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

/* Marks the file at fault (0 the character's, 1 the animation's). */
static mimic_result at(mimic_error *err, int side, mimic_result r)
{
    if (r && err) err->side = side;
    return r;
}

static mimic_result copy_series(double **t, float **v, const double *st, const float *sv, int n,
                                int dim)
{
    if (n <= 0) return MIMIC_OK;
    *t = mimic_calloc((size_t)n, sizeof(double));
    *v = mimic_calloc((size_t)n * dim, sizeof(float));
    if (!*t || !*v) return MIMIC_ERR_INTERNAL;
    memcpy(*t, st, (size_t)n * sizeof(double));
    memcpy(*v, sv, (size_t)n * dim * sizeof(float));
    return MIMIC_OK;
}

static mimic_result clip_copy(mimic_clip *dst, const mimic_clip *src, mimic_error *err)
{
    *dst = *src;
    dst->tracks = mimic_calloc((size_t)src->ntracks, sizeof(mimic_track));
    if (!dst->tracks) {
        dst->ntracks = 0;
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    mimic_result r = MIMIC_OK;
    for (int i = 0; i < src->ntracks && !r; i++) {
        const mimic_track *s = &src->tracks[i];
        mimic_track *d = &dst->tracks[i];
        *d = (mimic_track){.joint = s->joint, .npos = s->npos, .nrot = s->nrot, .nscale = s->nscale};
        r = copy_series(&d->pos_t, &d->pos, s->pos_t, s->pos, s->npos, 3);
        if (!r) r = copy_series(&d->rot_t, &d->rot, s->rot_t, s->rot, s->nrot, 4);
        if (!r) r = copy_series(&d->scale_t, &d->scale, s->scale_t, s->scale, s->nscale, 3);
    }
    if (r) {
        mimic_clip_free(dst);
        memset(dst, 0, sizeof *dst);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    return MIMIC_OK;
}

static void list_motions(const mimic_character *c, char *buf, size_t n)
{
    buf[0] = 0;
    size_t k = 0;
    for (int i = 0; i < c->nclips + c->nanims && k + 2 < n; i++) {
        const char *name = i < c->nclips ? c->clips[i].name : c->anims[i - c->nclips].name;
        int w = snprintf(buf + k, n - k, "%s%s", i ? ", " : "", name);
        if (w < 0) break;
        k += (size_t)w;
    }
}

/* A clip of an .iqm animation file on c's rig. */
static mimic_result from_iqm(const mimic_character *c, const mimic_motion_options *opt,
                             mimic_anim *out, mimic_clip *clip, mimic_error *err)
{
    if (!c->skel.njoints)
        return at(err, 0, mimic_fail(err, MIMIC_ERR_INPUT, "has no skeleton to play an .iqm animation"));
    mimic_clip *clips = NULL;
    int n = 0, pick = 0;
    mimic_result r = mimic_load_iqm_clips(opt->anim, &c->skel, &clips, &n, err);
    if (!r && n == 0) r = mimic_fail(err, MIMIC_ERR_INPUT, "holds no animation");
    if (!r && opt->clip) {
        pick = -1;
        for (int i = 0; i < n; i++)
            if (!strcmp(clips[i].name, opt->clip)) pick = i;
        if (pick < 0) r = mimic_fail(err, MIMIC_ERR_INPUT, "no clip named '%s'", opt->clip);
    }
    if (!r) {
        mimic_clip *k = &clips[pick];
        if (opt->fps > 0) k->fps = opt->fps;
        if (!(k->fps > 0)) k->fps = MIMIC_DEFAULT_FPS;
        r = mimic_bake_clip(c, k, 0, out, err);
        if (!r && clip) {
            k->frames = out->frames;
            *clip = *k;   /* moved out: not freed below */
            memset(k, 0, sizeof *k);
        }
    }
    for (int i = 0; i < n; i++) mimic_clip_free(&clips[i]);
    free(clips);
    return at(err, 1, r);
}

mimic_result mimic_motion_load(const mimic_character *c, const mimic_motion_options *opt,
                               mimic_anim *out, mimic_clip *clip, mimic_error *err)
{
    static const mimic_motion_options none = {0};
    if (!opt) opt = &none;
    memset(out, 0, sizeof *out);
    if (clip) memset(clip, 0, sizeof *clip);
    if (!c->mesh.nv) return at(err, 0, mimic_fail(err, MIMIC_ERR_INPUT, "has no mesh"));
    if (opt->anim) {
        char ext[16];
        mimic_path_ext(opt->anim, ext, sizeof ext);
        if (!strcmp(ext, "iqm")) return from_iqm(c, opt, out, clip, err);
        return at(err, 1, mimic_load_anim(opt->anim, c->mesh.nv, opt->fps, out, err));
    }
    mimic_result r;
    if (c->nclips + c->nanims == 0) {
        /* A static mesh: one frame, the mesh itself. */
        if ((r = mimic_anim_alloc(out, 1, c->mesh.nv, err))) return at(err, 0, r);
        for (size_t i = 0; i < 3 * (size_t)c->mesh.nv; i++) out->pos[i] = (float)c->mesh.v[i];
        out->fps = opt->fps > 0 ? opt->fps : MIMIC_DEFAULT_FPS;
        strcpy(out->name, "rest");
        return MIMIC_OK;
    }
    int pick = 0;
    if (opt->clip) {
        pick = -1;
        for (int i = 0; i < c->nclips + c->nanims && pick < 0; i++)
            if (!strcmp(i < c->nclips ? c->clips[i].name : c->anims[i - c->nclips].name, opt->clip))
                pick = i;
        if (pick < 0) {
            char names[400];
            list_motions(c, names, sizeof names);
            return at(err, 0, mimic_fail(err, MIMIC_ERR_INPUT, "no clip named '%s' (it has: %s)",
                                         opt->clip, names));
        }
    }
    if (pick < c->nclips) {
        r = mimic_bake_clip(c, &c->clips[pick], 0, out, err);
        if (!r && clip && (r = clip_copy(clip, &c->clips[pick], err))) mimic_anim_free(out);
        return at(err, 0, r);
    }
    const mimic_anim *src = &c->anims[pick - c->nclips];
    if ((r = mimic_anim_alloc(out, src->frames, src->nv, err))) return at(err, 0, r);
    memcpy(out->pos, src->pos, (size_t)src->frames * 3 * src->nv * sizeof(float));
    out->fps = src->fps;
    memcpy(out->name, src->name, sizeof out->name);
    return MIMIC_OK;
}

mimic_result mimic_character_add_clips(mimic_character *c, const char *iqm_path, double fps,
                                       mimic_error *err)
{
    int before = c->nclips;
    mimic_result r = mimic_load_iqm_clips(iqm_path, &c->skel, &c->clips, &c->nclips, err);
    for (int k = before; k < c->nclips && !r; k++) r = mimic_clip_set_fps(&c->clips[k], fps, err);
    if (r) {
        for (int k = before; k < c->nclips; k++) mimic_clip_free(&c->clips[k]);
        c->nclips = before;
    }
    return r;
}
