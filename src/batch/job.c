/* One batch job in a worker; see job.h. */
#include "batch/job.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "batch/cache.h"
#include "util/util.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

int mimic_batch_pair_key(const mimic_batch_job *j, char *key, size_t n)
{
    /* frames= cuts the motion only. */
    char opts[sizeof j->options];
    size_t k = 0;
    opts[0] = 0;
    for (const char *p = j->options; *p;) {
        const char *e = strchr(p, ' ');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (strncmp(p, "frames=", 7)) k += (size_t)snprintf(opts + k, sizeof opts - k, "%s%.*s", k ? " " : "", (int)len, p);
        p += len + (e != NULL);
    }
    int w = snprintf(key, n, "%s\n%s\n%s\n%s\n%s\n%s", j->source, j->source_joints, j->target, j->target_joints,
                     j->joint_map, opts);
    return w >= 0 && (size_t)w < n;
}

static void release_pair(mimic_batch_worker *w)
{
    mimic_retarget_destroy(w->rt);
    w->rt = NULL;
    mimic_character_free(&w->src);
    mimic_character_free(&w->tgt);
    mimic_character_free(&w->src_cal);
    mimic_skin_free(&w->weights[0]);
    mimic_skin_free(&w->weights[1]);
    mimic_joint_map_free(w->map, w->map_pairs);
    w->map = NULL;
    w->map_pairs = 0;
    w->pair[0] = 0;
    w->hits = w->misses = 0;
    w->weights_s = 0;
}

void mimic_batch_worker_free(mimic_batch_worker *w) { release_pair(w); }

/* Fails res with "FILE: msg". */
static void fail(mimic_batch_result *res, const char *file, const mimic_error *e)
{
    res->status = MIMIC_BATCH_FAILED;
    snprintf(res->error, sizeof res->error, "%s: %s", file, e->msg[0] ? e->msg : "failed");
}

static mimic_result apply_joints(const char *file, mimic_character *c, mimic_error *err)
{
    mimic_skeleton s = {0};
    mimic_up up = MIMIC_UP_UNKNOWN;
    mimic_result r = mimic_read_joints(file, &s, &up, err);
    if (r) return r;
    mimic_skeleton_free(&c->skel);
    mimic_skin_free(&c->skin);   /* the rig no longer matches these joints */
    c->skel = s;
    if (up) c->up = up;
    return MIMIC_OK;
}

static int has_skin(const mimic_character *c) { return c->skin.nv == c->mesh.nv && c->skin.start; }

/* The weights of an unrigged side from the cache (computed on a miss). */
static mimic_result side_weights(mimic_batch_worker *w, const mimic_batch_job *j, int side,
                                 const mimic_character *c, int threads, mimic_error *err)
{
    if (has_skin(c)) return MIMIC_OK;
    const char *paths[2] = {side ? j->target : j->source, side ? j->target_joints : j->source_joints};
    char tag[64], key[65];
    mimic_up up = side ? j->target_up : j->up;
    snprintf(tag, sizeof tag, "mimic %s auto-weights v1 up=%d", MIMIC_VERSION, (int)up);
    mimic_result r = mimic_cache_key(tag, paths, 2, key, err);
    int hit = 0;
    if (!r) r = mimic_cache_weights(w->cache_dir, key, c, threads, &w->weights[side], &hit, err);
    if (!r) {
        w->hits += hit;
        w->misses += !hit;
    }
    return r;
}

/* Loads the pair of job j (source, target, joints files, cached weights). */
static int load_pair(mimic_batch_worker *w, const mimic_batch_job *j, int threads, mimic_batch_result *res)
{
    mimic_error e = {{0}};
    mimic_load_options so = {.up = j->up, .fps = j->fps}, to = {.up = j->target_up};
    if (j->joint_map[0] && mimic_read_joint_map(j->joint_map, &w->map, &w->map_pairs, &e))
        return fail(res, j->joint_map, &e), 0;
    if (mimic_load(j->source, &so, &w->src, &e)) return fail(res, j->source, &e), 0;
    if (!w->src.mesh.nv) return fail(res, j->source, &(mimic_error){"has no mesh"}), 0;
    if (j->source_joints[0]) {
        if (mimic_mesh_copy(&w->src_cal.mesh, &w->src.mesh, &e)) return fail(res, j->source, &e), 0;
        w->src_cal.up = w->src.up;
        if (apply_joints(j->source_joints, &w->src_cal, &e)) return fail(res, j->source_joints, &e), 0;
    }
    if (mimic_load(j->target, &to, &w->tgt, &e)) return fail(res, j->target, &e), 0;
    if (!w->tgt.mesh.nv) return fail(res, j->target, &(mimic_error){"has no mesh"}), 0;
    if (j->target_joints[0] && apply_joints(j->target_joints, &w->tgt, &e))
        return fail(res, j->target_joints, &e), 0;
    double t0 = now_s();
    if (j->ro.method == MIMIC_METHOD_SKINNED) {
        const mimic_character *sc = j->source_joints[0] ? &w->src_cal : &w->src;
        if (sc->skel.njoints && side_weights(w, j, 0, sc, threads, &e)) return fail(res, j->source, &e), 0;
        if (w->tgt.skel.njoints && side_weights(w, j, 1, &w->tgt, threads, &e)) return fail(res, j->target, &e), 0;
    }
    w->weights_s = now_s() - t0;
    return 1;
}

/* The job's motion of the source, cut to its frames. */
static int load_motion(mimic_batch_worker *w, const mimic_batch_job *j, mimic_anim *a, mimic_batch_result *res)
{
    mimic_character *c = &w->src;
    mimic_error e = {{0}};
    mimic_result r = MIMIC_OK;
    const char *at = j->anim[0] ? j->anim : j->source;
    if (!j->anim[0] && c->nclips + c->nanims == 0) {
        r = mimic_fail(&e, MIMIC_ERR_INPUT, "has no animation (give an anim)");
    } else {
        mimic_motion_options mo = {.clip = j->clip[0] ? j->clip : NULL, .anim = j->anim[0] ? j->anim : NULL,
                                   .fps = j->fps};
        r = mimic_motion_load(c, &mo, a, NULL, &e);
        if (r && e.side == 0) at = j->source;
    }
    int fa = j->frame_a, fb = j->frame_b < 0 || j->frame_b > a->frames ? a->frames : j->frame_b;
    if (!r && fa >= fb)
        r = mimic_fail(&e, MIMIC_ERR_INPUT, "frames=%d:%d is outside the clip's %d frames", j->frame_a,
                       j->frame_b, a->frames);
    if (r) {
        mimic_anim_free(a);
        return fail(res, at, &e), 0;
    }
    mimic_anim_slice(a, fa, fb);
    return 1;
}

/* mkdir -p of the folder holding path. */
static int make_parent(const char *path)
{
    char d[1024];
    snprintf(d, sizeof d, "%s", path);
    size_t n = strlen(d);
    while (n > 1 && d[n - 1] == '/') d[--n] = 0;
    for (char *p = d + 1; *p; p++) {
        if (*p != '/') continue;
        *p = 0;
        if (mkdir(d, 0777) != 0 && errno != EEXIST) return 0;
        *p = '/';
    }
    return 1;
}

/* A folder output is written beside it and renamed, so that an existing
 * folder always means a finished one. */
static mimic_result write_output(const char *out, const mimic_mesh *m, const mimic_anim *a, mimic_up up,
                                 mimic_error *err)
{
    char ext[16];
    mimic_path_ext(out, ext, sizeof ext);
    size_t n = strlen(out);
    int folder = (n && out[n - 1] == '/') || !ext[0];
    if (!folder) return mimic_write_anim_auto(out, m, a, up, err);
    char dst[1024], tmp[1100];
    snprintf(dst, sizeof dst, "%s", out);
    while (n > 1 && dst[n - 1] == '/') dst[--n] = 0;
    snprintf(tmp, sizeof tmp, "%s.tmp-%ld/", dst, (long)getpid());
    mimic_result r = mimic_write_anim_auto(tmp, m, a, up, err);
    tmp[strlen(tmp) - 1] = 0;
    if (!r && rename(tmp, dst) != 0)
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "cannot rename %s: %s", tmp, strerror(errno));
    return r;
}

void mimic_batch_job_run(mimic_batch_worker *w, const mimic_batch_job *j, mimic_batch_result *res)
{
    double t0 = now_s();
    memset(res, 0, sizeof *res);
    int threads = j->ro.threads > 0 ? j->ro.threads : w->threads;
    char key[sizeof w->pair];
    if (!mimic_batch_pair_key(j, key, sizeof key)) {
        fail(res, j->output, &(mimic_error){"paths too long"});
        return;
    }
    if (strcmp(key, w->pair)) {
        release_pair(w);
        if (!load_pair(w, j, threads, res)) {
            release_pair(w);
            return;
        }
        snprintf(w->pair, sizeof w->pair, "%s", key);
    } else {
        w->hits = w->misses = 0;   /* the pair's weights are in memory already */
    }
    res->cache_hits = w->hits;
    res->cache_misses = w->misses;
    mimic_anim a = {0}, out = {0};
    if (!load_motion(w, j, &a, res)) return;
    const mimic_character *sc = j->source_joints[0] ? &w->src_cal : &w->src;
    mimic_error e = {{0}};
    mimic_result r = MIMIC_OK;
    if (!w->rt) {
        mimic_retarget_options o = j->ro;
        o.threads = threads;
        o.source_motion = &a;
        o.joint_map = (const char *const *)w->map;
        o.joint_map_pairs = w->map_pairs;
        o.source_weights = w->weights[0].start ? &w->weights[0] : NULL;
        o.target_weights = w->weights[1].start ? &w->weights[1] : NULL;
        r = mimic_retarget_create(&w->rt, sc, &w->tgt, &o, &e);
        if (r) {
            /* The error says which side is at fault: its joints file, else its file. */
            const char *culprit = e.side == 1 ? (j->target_joints[0] ? j->target_joints : j->target)
                                  : e.side == 0 && j->source_joints[0] ? j->source_joints : j->source;
            fail(res, r == MIMIC_ERR_INPUT ? culprit : j->output, &e);
            goto done;
        }
        mimic_retarget_info info;
        mimic_retarget_get_info(w->rt, &info);
        res->calibrated = 1;
        res->calib_s = info.calib_s + w->weights_s;
        w->weights_s = 0;   /* counted once per pair */
    }
    r = mimic_retarget_anim(w->rt, &a, 0, NULL, NULL, &out, &e);
    if (r) {
        fail(res, j->source, &e);
        goto done;
    }
    if (!make_parent(j->output)) {
        snprintf(e.msg, sizeof e.msg, "cannot create its folder: %s", strerror(errno));
        fail(res, j->output, &e);
        goto done;
    }
    if ((r = write_output(j->output, &w->tgt.mesh, &out, w->tgt.up, &e))) {
        fail(res, j->output, &e);
        goto done;
    }
    res->status = MIMIC_BATCH_DONE;
    res->frames = a.frames;
done:
    /* Keep the calibration only when the next clip would build the same. */
    if (w->rt && (r || !(j->ro.method == MIMIC_METHOD_HARMONIC || has_skin(sc) ||
                         j->ro.refine_iterations < 0))) {
        mimic_retarget_destroy(w->rt);
        w->rt = NULL;
    }
    mimic_anim_free(&a);
    mimic_anim_free(&out);
    res->seconds = now_s() - t0;
}
