/* The exact answer where one exists: a target on the source's rig posed by
 * the source's clip (mimic_reference_anim). */
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

int mimic_same_rig(const mimic_character *a, const mimic_character *b)
{
    if (a->skel.njoints != b->skel.njoints || b->skin.nv != b->mesh.nv || !b->skin.nv) return 0;
    for (int j = 0; j < a->skel.njoints; j++)
        if (strcmp(a->skel.joints[j].name, b->skel.joints[j].name) ||
            a->skel.joints[j].parent != b->skel.joints[j].parent)
            return 0;
    return 1;
}

mimic_result mimic_reference_anim(const mimic_character *src, const mimic_character *tgt,
                                  const mimic_clip *clip, double fps, int first, int frames,
                                  mimic_anim *out, mimic_error *err)
{
    memset(out, 0, sizeof *out);
    if (!mimic_same_rig(src, tgt))
        return mimic_fail(err, MIMIC_ERR_INPUT, "is not on the source's rig (joint names and "
                          "parents, a skin)");
    if (!(fps > 0) || first < 0 || frames < 1)
        return mimic_fail(err, MIMIC_ERR_USAGE, "mimic_reference_anim: bad fps or frames");
    mimic_result r = mimic_anim_alloc(out, frames, tgt->mesh.nv, err);
    if (r) return r;
    double *g = mimic_calloc((size_t)tgt->skel.njoints * 16 + 1, sizeof(double));
    if (!g) {
        mimic_anim_free(out);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    size_t fs = 3 * (size_t)tgt->mesh.nv;
    for (int f = 0; f < frames; f++) {
        mimic_pose_globals(&tgt->skel, clip, (first + f) / fps, g);
        mimic_skin_positions(tgt, g, out->pos + f * fs);
    }
    free(g);
    snprintf(out->name, sizeof out->name, "%s", clip->name);
    out->fps = fps;
    if (!mimic_all_finite_f(out->pos, (size_t)frames * fs)) {
        mimic_anim_free(out);
        return mimic_fail(err, MIMIC_ERR_INPUT, "clip '%s' poses it at non-finite positions", clip->name);
    }
    return MIMIC_OK;
}
