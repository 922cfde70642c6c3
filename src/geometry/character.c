/* Lifecycle of skeletons, skins, clips, animations and characters. */
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

void mimic_skeleton_free(mimic_skeleton *s)
{
    if (!s) return;
    free(s->joints);
    memset(s, 0, sizeof *s);
}

int mimic_skeleton_find(const mimic_skeleton *s, const char *name)
{
    for (int j = 0; j < s->njoints; j++)
        if (strcmp(s->joints[j].name, name) == 0) return j;
    return -1;
}

void mimic_skin_free(mimic_skin *s)
{
    if (!s) return;
    free(s->start);
    free(s->joint);
    free(s->weight);
    memset(s, 0, sizeof *s);
}

void mimic_clip_free(mimic_clip *c)
{
    if (!c) return;
    for (int i = 0; i < c->ntracks; i++) {
        mimic_track *t = &c->tracks[i];
        free(t->pos_t);
        free(t->pos);
        free(t->rot_t);
        free(t->rot);
        free(t->scale_t);
        free(t->scale);
    }
    free(c->tracks);
    memset(c, 0, sizeof *c);
}

void mimic_anim_free(mimic_anim *a)
{
    if (!a) return;
    free(a->pos);
    free(a->globals);
    memset(a, 0, sizeof *a);
}

void mimic_anim_slice(mimic_anim *a, int first, int end)
{
    if (first < 0 || end > a->frames || first >= end || (first == 0 && end == a->frames)) return;
    size_t fs = 3 * (size_t)a->nv, gs = 16 * (size_t)a->njoints;
    memmove(a->pos, a->pos + (size_t)first * fs, (size_t)(end - first) * fs * sizeof(float));
    if (a->globals)
        memmove(a->globals, a->globals + (size_t)first * gs, (size_t)(end - first) * gs * sizeof(double));
    a->frames = end - first;
}

mimic_result mimic_anim_alloc(mimic_anim *a, int frames, int nv, mimic_error *err)
{
    memset(a, 0, sizeof *a);
    if (frames <= 0 || nv <= 0 || frames > MIMIC_MAX_COUNT || nv > MIMIC_MAX_COUNT)
        return mimic_fail(err, MIMIC_ERR_INPUT, "bad animation size (%d frames, %d vertices)",
                          frames, nv);
    a->pos = mimic_calloc((size_t)frames * (size_t)nv * 3, sizeof(float));
    if (!a->pos)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for %d frames of %d vertices",
                          frames, nv);
    a->frames = frames;
    a->nv = nv;
    return MIMIC_OK;
}

void mimic_character_free(mimic_character *c)
{
    if (!c) return;
    mimic_mesh_free(&c->mesh);
    mimic_skeleton_free(&c->skel);
    mimic_skin_free(&c->skin);
    for (int i = 0; i < c->nclips; i++) mimic_clip_free(&c->clips[i]);
    free(c->clips);
    for (int i = 0; i < c->nanims; i++) mimic_anim_free(&c->anims[i]);
    free(c->anims);
    memset(c, 0, sizeof *c);
}

void mimic_mark_helper_joints(mimic_character *c)
{
    if (c->skin.nv != c->mesh.nv || !c->skin.start) return;
    for (int j = 0; j < c->skel.njoints; j++) c->skel.joints[j].no_deform = 1;
    for (int i = 0; i < c->skin.nv; i++)
        for (int k = c->skin.start[i]; k < c->skin.start[i + 1]; k++)
            if (c->skin.joint[k] >= 0 && c->skin.joint[k] < c->skel.njoints && c->skin.weight[k] > 0)
                c->skel.joints[c->skin.joint[k]].no_deform = 0;
}

void mimic_character_strip_rig(mimic_character *c)
{
    mimic_mark_helper_joints(c);
    mimic_skin_free(&c->skin);
    for (int i = 0; i < c->nclips; i++) mimic_clip_free(&c->clips[i]);
    free(c->clips);
    c->clips = NULL;
    c->nclips = 0;
    /* As mimic_read_joints gives them: bind positions, identity rotations. */
    for (int j = 0; j < c->skel.njoints; j++) {
        mimic_joint *J = &c->skel.joints[j];
        const double *pp = J->parent >= 0 ? c->skel.joints[J->parent].pos : NULL;
        mimic_mat4_identity(J->pre);
        mimic_mat4_identity(J->rest_local);
        mimic_mat4_identity(J->bind_global);
        mimic_mat4_identity(J->inv_bind);
        for (int k = 0; k < 3; k++) {
            J->rest_local[4 * k + 3] = J->pos[k] - (pp ? pp[k] : 0);
            J->bind_global[4 * k + 3] = J->pos[k];
            J->inv_bind[4 * k + 3] = -J->pos[k];
        }
    }
}

mimic_result mimic_character_unrigged_copy(const mimic_character *c, mimic_character *out,
                                           mimic_error *err)
{
    memset(out, 0, sizeof *out);
    mimic_result r = mimic_mesh_copy(&out->mesh, &c->mesh, err);
    if (r) return r;
    out->skel.joints = mimic_calloc((size_t)c->skel.njoints + 1, sizeof(mimic_joint));
    if (!out->skel.joints) {
        mimic_character_free(out);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    out->skel.njoints = c->skel.njoints;
    memcpy(out->skel.joints, c->skel.joints, (size_t)c->skel.njoints * sizeof(mimic_joint));
    out->up = c->up;
    out->up_from_format = c->up_from_format;
    out->skin = c->skin;            /* borrowed to mark the helpers, then dropped */
    mimic_mark_helper_joints(out);
    memset(&out->skin, 0, sizeof out->skin);
    mimic_character_strip_rig(out);
    return MIMIC_OK;
}
