/* Automatic skin weights against the artist's: see skin_eval.h. */
#include "eval/skin_eval.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "context/segment.h"
#include "util/util.h"

void mimic_skin_eval_free(mimic_skin_eval *e) {
    free(e->clips);
    memset(e, 0, sizeof *e);
}

mimic_result mimic_skin_distance(const mimic_character *c, const mimic_skin *w, const mimic_clip *clip,
                                 double h, double *sum, double *max, size_t *n, mimic_error *err) {
    *sum = *max = 0;
    *n = 0;
    int nv = c->mesh.nv, nj = c->skel.njoints;
    double *g = mimic_calloc(16 * (size_t)(nj > 0 ? nj : 1), sizeof *g);
    float *a = mimic_calloc(3 * (size_t)nv, sizeof *a), *b = mimic_calloc(3 * (size_t)nv, sizeof *b);
    unsigned char *first = mimic_calloc((size_t)nv, 1), *seen = mimic_calloc((size_t)c->mesh.nwelded, 1);
    mimic_result r = g && a && b && first && seen ? MIMIC_OK : mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r) {
        for (int i = 0; i < nv; i++)
            if (!seen[c->mesh.weld[i]]) first[i] = seen[c->mesh.weld[i]] = 1;
        mimic_character auto_c = *c;
        auto_c.skin = *w;
        double fps = clip->fps > 0 ? clip->fps : MIMIC_DEFAULT_FPS;
        for (int k = 0; k < clip->frames; k++) {
            mimic_pose_globals(&c->skel, clip, k / fps, g);
            mimic_skin_positions(c, g, a);
            mimic_skin_positions(&auto_c, g, b);
            for (int i = 0; i < nv; i++) {
                if (!first[i]) continue;
                double dx = a[3 * i] - b[3 * i], dy = a[3 * i + 1] - b[3 * i + 1], dz = a[3 * i + 2] - b[3 * i + 2];
                double e = sqrt(dx * dx + dy * dy + dz * dz) / h;
                *sum += e;
                if (e > *max) *max = e;
                (*n)++;
            }
        }
    }
    free(g); free(a); free(b); free(first); free(seen);
    return r;
}

mimic_result mimic_eval_skin(const mimic_character *c, const mimic_auto_skin_options *opt,
                             mimic_skin_eval *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (c->skel.njoints <= 0 || c->skin.nv != c->mesh.nv || !c->skin.start)
        return mimic_fail(err, MIMIC_ERR_INPUT, "eval skin: the character has no skin weights to compare with");
    if (c->nclips <= 0) return mimic_fail(err, MIMIC_ERR_INPUT, "eval skin: no clips");
    unsigned char *def = mimic_calloc((size_t)c->skel.njoints, 1);
    out->clips = mimic_calloc((size_t)c->nclips, sizeof *out->clips);
    if (!def || !out->clips) {
        free(def);
        mimic_skin_eval_free(out);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    mimic_deforming_joints(c, def);
    for (int j = 0; j < c->skel.njoints; j++) out->deforming += def[j];
    out->vertices = c->mesh.nwelded;
    out->height = mimic_height(c->mesh.v, c->mesh.nv, c->up);
    if (!(out->height > 0)) out->height = 1;
    mimic_skin w = {0};
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    mimic_result r = mimic_auto_skin(&c->mesh, NULL, &c->skel, NULL, def, opt, &w, err);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    free(def);
    if (r) {
        mimic_skin_eval_free(out);
        return r;
    }
    out->skin_s = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    double total = 0;
    size_t count = 0;
    for (int k = 0; k < c->nclips; k++) {
        const mimic_clip *clip = &c->clips[k];
        if (clip->frames < 1) continue;
        mimic_skin_eval_clip *e = &out->clips[out->nclips++];
        snprintf(e->name, sizeof e->name, "%s", clip->name);
        e->frames = clip->frames;
        double sum, max;
        size_t n;
        if ((r = mimic_skin_distance(c, &w, clip, out->height, &sum, &max, &n, err))) {
            mimic_skin_free(&w);
            mimic_skin_eval_free(out);
            return r;
        }
        e->mean = n ? sum / (double)n : 0;
        e->max = max;
        total += sum;
        count += n;
        if (max > out->max) out->max = max;
    }
    out->mean = count ? total / (double)count : 0;
    mimic_skin_free(&w);
    return MIMIC_OK;
}
