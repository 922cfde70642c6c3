/* The paper's Table 1 experiment (`mimic eval self`): a character
 * retargeted onto itself, the per-vertex error of the analysis map and of
 * the whole retarget pooled over frames and welded vertices. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

typedef struct stats {
    double sum, sum2, max;
    size_t n;
} stats;

static void stats_add(stats *s, double e)
{
    s->sum += e;
    s->sum2 += e * e;
    if (e > s->max) s->max = e;
    s->n++;
}

static mimic_error_stats stats_get(const stats *s)
{
    double mean = s->n ? s->sum / s->n : 0;
    double var = s->n ? s->sum2 / s->n - mean * mean : 0;
    return (mimic_error_stats){.mean = mean, .std = var > 0 ? sqrt(var) : 0, .max = s->max};
}

/* Adds |a − b| / h over the welded vertices (first raw copy of each). */
static void add_errors(stats *s, const mimic_mesh *m, const char *first, const float *a,
                       const float *b, double h)
{
    for (int i = 0; i < m->nv; i++) {
        if (!first[i]) continue;
        double dx = a[3 * i] - b[3 * i], dy = a[3 * i + 1] - b[3 * i + 1], dz = a[3 * i + 2] - b[3 * i + 2];
        stats_add(s, sqrt(dx * dx + dy * dy + dz * dz) / h);
    }
}

void mimic_self_eval_free(mimic_self_eval *e)
{
    if (!e) return;
    free(e->clips);
    memset(e, 0, sizeof *e);
}

mimic_result mimic_eval_self(const mimic_character *c, const char *clip,
                             const mimic_retarget_options *opt, mimic_progress_fn progress,
                             void *user, mimic_self_eval *out, mimic_error *err)
{
    memset(out, 0, sizeof *out);
    int with_joints = c->skel.njoints > 0;
    mimic_retarget_options ro = {0};
    if (opt) ro = *opt;
    ro.analysis_only = !with_joints;
    mimic_retarget *rt = NULL;
    mimic_result r = MIMIC_OK;
    char *first = mimic_calloc((size_t)c->mesh.nv, 1);
    char *seen = mimic_calloc((size_t)c->mesh.nwelded, 1);
    float *fit = mimic_calloc(3 * (size_t)c->mesh.nv, sizeof(float));
    float *res = mimic_calloc(3 * (size_t)c->mesh.nv, sizeof(float));
    out->clips = mimic_calloc((size_t)(c->nclips + c->nanims), sizeof *out->clips);
    if (!first || !seen || !fit || !res || !out->clips) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int i = 0; i < c->mesh.nv; i++)
        if (!seen[c->mesh.weld[i]]) first[i] = seen[c->mesh.weld[i]] = 1;
    if ((r = mimic_retarget_create(&rt, c, c, &ro, err))) goto done;
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    double h = mimic_height(c->mesh.v, c->mesh.nv, c->up);
    out->height = h;
    out->calib_s = info.calib_s;
    out->singularities = info.source_na;
    out->joints_used = info.matched;
    for (int k = 0; k < c->nclips + c->nanims && !r; k++) {
        const char *name = k < c->nclips ? c->clips[k].name : c->anims[k - c->nclips].name;
        if (clip && strcmp(clip, name)) continue;
        mimic_anim baked = {0};
        const mimic_anim *a = k < c->nclips ? &baked : &c->anims[k - c->nclips];
        if (k < c->nclips && (r = mimic_bake_clip(c, &c->clips[k], 0, &baked, err))) break;
        if (a->frames >= 2) {
            stats sa = {0}, sb = {0};
            for (int f = 0; f < a->frames && !r; f++) {
                const float *frame = a->pos + (size_t)f * 3 * a->nv;
                if ((r = mimic_retarget_frame(rt, frame, with_joints ? res : NULL, fit, err))) break;
                add_errors(&sa, &c->mesh, first, fit, frame, h);
                if (with_joints) add_errors(&sb, &c->mesh, first, res, frame, h);
                if (progress) progress(name, f + 1, a->frames, user);
            }
            mimic_self_eval_clip *o = &out->clips[out->nclips++];
            snprintf(o->name, sizeof o->name, "%s", name);
            o->frames = a->frames;
            o->vertices = c->mesh.nwelded;
            o->analysis = stats_get(&sa);
            o->has_retarget = with_joints;
            if (with_joints) o->retarget = stats_get(&sb);
        }
        mimic_anim_free(&baked);
    }
done:
    mimic_retarget_destroy(rt);
    free(first);
    free(seen);
    free(fit);
    free(res);
    if (r) mimic_self_eval_free(out);
    return r;
}
