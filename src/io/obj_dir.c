/* A directory of OBJ files as a vertex animation (one file per frame, in
 * natural order of the names), and its writer frame_00000.obj, … */
#include <dirent.h>
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include "util/util.h"

#define PATH_CAP 4096

static int cmp_names(const void *a, const void *b) {
    return mimic_natural_cmp(*(char *const *)a, *(char *const *)b);
}

static void free_names(char **names, int n) {
    for (int i = 0; i < n; i++) free(names[i]);
    free(names);
}

/* Names of the *.obj files of dir, naturally sorted. */
static mimic_result list_obj(const char *dir, char ***names, int *count, mimic_error *err) {
    *names = NULL;
    *count = 0;
    DIR *d = opendir(dir);
    if (!d) return mimic_fail(err, MIMIC_ERR_INPUT, "cannot open directory: %s", strerror(errno));
    char **v = NULL;
    int n = 0, cap = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        char ext[8];
        if (e->d_name[0] == '.' || strcmp(mimic_path_ext(e->d_name, ext, sizeof ext), "obj") != 0)
            continue;
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            char **nv = n < MIMIC_MAX_COUNT ? mimic_realloc(v, (size_t)cap, sizeof *v) : NULL;
            if (!nv) {
                closedir(d);
                free_names(v, n);
                return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory listing directory");
            }
            v = nv;
        }
        if (!(v[n] = strdup(e->d_name))) {
            closedir(d);
            free_names(v, n);
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory listing directory");
        }
        n++;
    }
    closedir(d);
    if (n == 0) {
        free(v);
        return mimic_fail(err, MIMIC_ERR_INPUT, "directory has no .obj files");
    }
    qsort(v, (size_t)n, sizeof *v, cmp_names);
    *names = v;
    *count = n;
    return MIMIC_OK;
}

mimic_result mimic_read_obj_dir(const char *dir, mimic_character *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    char **names;
    int n;
    mimic_result rc = list_obj(dir, &names, &n, err);
    if (rc) return rc;
    mimic_character c;
    memset(&c, 0, sizeof c);
    char path[PATH_CAP];
    mimic_error e2 = {{0}};
    c.anims = mimic_calloc(1, sizeof *c.anims);
    if (!c.anims) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int k = 0; k < n; k++) {
        if (snprintf(path, sizeof path, "%s/%s", dir, names[k]) >= (int)sizeof path) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "%s: path too long", names[k]);
            goto done;
        }
        mimic_mesh fm;
        mimic_mesh *m = k == 0 ? &c.mesh : &fm;
        rc = mimic_read_obj(path, m, &e2);
        if (rc) {
            mimic_fail(err, rc, "%s: %s", names[k], e2.msg);
            goto done;
        }
        if (k == 0) {
            rc = mimic_anim_alloc(&c.anims[0], n, m->nv, err);
            if (rc) goto done;
            c.nanims = 1;
        } else if (m->nv != c.mesh.nv) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "%s: %d vertices, but %s has %d", names[k], m->nv,
                            names[0], c.mesh.nv);
            mimic_mesh_free(m);
            goto done;
        }
        /* Frames are floats: a larger coordinate would become infinite (the
         * cast is undefined behaviour beyond FLT_MAX). */
        float *dst = c.anims[0].pos + (size_t)k * 3 * c.mesh.nv;
        for (size_t i = 0; i < 3 * (size_t)m->nv && !rc; i++) {
            if (!(fabs(m->v[i]) <= FLT_MAX))
                rc = mimic_fail(err, MIMIC_ERR_INPUT, "%s: vertex %zu: coordinate %g is beyond "
                                "a float's range", names[k], i / 3 + 1, m->v[i]);
            dst[i] = rc ? 0 : (float)m->v[i];
        }
        if (k > 0) mimic_mesh_free(m);
        if (rc) goto done;
    }
    /* Named after the directory's base name (trailing slashes ignored). */
    size_t end = strlen(dir);
    while (end > 1 && dir[end - 1] == '/') end--;
    size_t start = end;
    while (start > 0 && dir[start - 1] != '/') start--;
    mimic_set_name(c.anims[0].name, dir + start, end - start);
    c.anims[0].fps = MIMIC_DEFAULT_FPS;
done:
    free_names(names, n);
    if (rc) mimic_character_free(&c);
    else *out = c;
    return rc;
}

/* mkdir -p: creates dir and its missing parents. */
static int make_dirs(const char *dir) {
    char p[PATH_CAP];
    size_t n = strlen(dir);
    if (n == 0 || n >= sizeof p) return -1;
    memcpy(p, dir, n + 1);
    for (size_t i = 1; i <= n; i++) {
        if (p[i] != '/' && p[i] != 0) continue;
        char ch = p[i];
        p[i] = 0;
        if (mkdir(p, 0777) != 0 && errno != EEXIST) return -1;
        p[i] = ch;
    }
    return mimic_is_dir(dir) ? 0 : -1;
}

mimic_result mimic_write_obj_dir(const char *dir, const mimic_mesh *m, const mimic_anim *a,
                                 mimic_error *err) {
    if (!m || !a || a->frames <= 0 || !a->pos || a->nv != m->nv)
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_obj_dir: animation does not match the mesh");
    if (strlen(dir) + 32 >= PATH_CAP)
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_obj_dir: path too long");
    int existed = mimic_is_dir(dir);
    if (!existed && make_dirs(dir) != 0)
        return mimic_fail(err, MIMIC_ERR_INPUT, "cannot create directory: %s", strerror(errno));
    char path[PATH_CAP];
    mimic_error e2 = {{0}};
    for (int k = 0; k < a->frames; k++) {
        snprintf(path, sizeof path, "%s/frame_%05d.obj", dir, k);
        mimic_result rc = mimic_write_obj(path, m, a->pos + (size_t)k * 3 * m->nv, &e2);
        if (rc) {
            /* Leave nothing of a failed write behind. */
            for (int j = 0; j < k; j++) {
                snprintf(path, sizeof path, "%s/frame_%05d.obj", dir, j);
                unlink(path);
            }
            if (!existed) rmdir(dir);
            return mimic_fail(err, rc, "frame %d: %s", k, e2.msg);
        }
    }
    /* Frames left over from an earlier, longer animation would be read back
     * as part of this one. */
    for (int k = a->frames;; k++) {
        snprintf(path, sizeof path, "%s/frame_%05d.obj", dir, k);
        if (unlink(path) != 0) break;
    }
    return MIMIC_OK;
}
