/* Shared by the libFuzzer harnesses (fuzz/fuzz_*.c, one per parser) and by
 * tests/test_fuzz_replay.c, which feeds the corpus and regression files to the
 * same entry points. Every entry point returns the reader's mimic_result when
 * it behaved (MIMIC_OK with a consistent result, or an error with a message)
 * and -1 when it broke its contract; crashes, leaks and undefined behaviour
 * are left to the sanitizers. The readers take a path: assimp's input is
 * written to /dev/shm/mimic-fuzz-PID-NAME.EXT first (tmpfs: no disk I/O per
 * execution; removed at exit), the other readers get theirs from memory
 * through that path (fuzz_input), and the joint map is parsed from memory. */
#ifndef MIMIC_FUZZ_H
#define MIMIC_FUZZ_H
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "mimic.h"

int fuzz_assimp(const uint8_t *data, size_t size);
int fuzz_iqm(const uint8_t *data, size_t size);
int fuzz_iqm_anim(const uint8_t *data, size_t size);
int fuzz_joint_map(const uint8_t *data, size_t size);
int fuzz_joints(const uint8_t *data, size_t size);
int fuzz_md2(const uint8_t *data, size_t size);
int fuzz_mdd(const uint8_t *data, size_t size);
int fuzz_obj(const uint8_t *data, size_t size);
int fuzz_off(const uint8_t *data, size_t size);
int fuzz_pc2(const uint8_t *data, size_t size);
int fuzz_ply(const uint8_t *data, size_t size);

/* This process's input file (one extension at a time), kept open: rewriting
 * it in place costs a third of creating, writing and unlinking a file each
 * time, which was most of an execution. */
static char fuzz_path_[96];
static int fuzz_fd_ = -1;

/* Removes the input file (at exit, and when the extension changes). */
static inline void fuzz_cleanup(void)
{
    if (fuzz_fd_ < 0) return;
    close(fuzz_fd_);
    unlink(fuzz_path_);
    fuzz_fd_ = -1;
}

/* Writes the input to this process's file for harness `name`, with
 * extension ext, and returns its path (a static buffer). Exits when /dev/shm
 * cannot be written: a harness that reads nothing would test nothing. */
static inline const char *fuzz_write(const uint8_t *data, size_t size, const char *name,
                                     const char *ext)
{
    char path[sizeof fuzz_path_];
    snprintf(path, sizeof path, "/dev/shm/mimic-fuzz-%ld-%s.%s", (long)getpid(), name, ext);
    if (fuzz_fd_ >= 0 && strcmp(path, fuzz_path_) != 0) fuzz_cleanup();
    if (fuzz_fd_ < 0) {
        static int registered;
        if (!registered) registered = !atexit(fuzz_cleanup);
        memcpy(fuzz_path_, path, sizeof path);
        fuzz_fd_ = open(fuzz_path_, O_RDWR | O_CREAT | O_TRUNC, 0600);
    }
    if (fuzz_fd_ < 0 || (size && pwrite(fuzz_fd_, data, size, 0) != (ssize_t)size) ||
        ftruncate(fuzz_fd_, (off_t)size) != 0) {
        perror(fuzz_path_);
        exit(3);
    }
    return fuzz_path_;
}

/* The input for a reader that reads its file through mimic_read_file (all
 * but assimp), and the path to give it. In the libFuzzer binaries it stays
 * in memory (the wrap below hands it over; the path names no file and only
 * carries the extension): writing the file was a third of an execution on
 * this VM. The replay writes the file, as fuzz_write. */
#ifndef MIMIC_FUZZ_REPLAY
/* The input being run and the path it goes by. */
static const uint8_t *fuzz_data_;
static size_t fuzz_size_;
static char fuzz_mem_path_[96];
#endif
static inline const char *fuzz_input(const uint8_t *data, size_t size, const char *name,
                                     const char *ext)
{
#ifdef MIMIC_FUZZ_REPLAY
    return fuzz_write(data, size, name, ext);
#else
    static const char *last_name, *last_ext;
    if (name != last_name || ext != last_ext) {
        snprintf(fuzz_mem_path_, sizeof fuzz_mem_path_, "/dev/shm/mimic-fuzz-%ld-%s-memory.%s",
                 (long)getpid(), name, ext);
        last_name = name;
        last_ext = ext;
    }
    fuzz_data_ = data;
    fuzz_size_ = size;
    return fuzz_mem_path_;
#endif
}

#ifndef MIMIC_FUZZ_REPLAY
/* The libFuzzer binaries link with -Wl,--wrap=mimic_read_file: every
 * hand-written reader gets its bytes through mimic_read_file, and handing it
 * fuzz_input's bytes from memory (as it would read them from a file) saves
 * the open, fstat, read and close that were most of an execution. Other
 * paths are read from their files. */
mimic_result __real_mimic_read_file(const char *path, size_t max_bytes, int allow_empty,
                                    unsigned char **buf, size_t *len, mimic_error *err);
mimic_result __wrap_mimic_read_file(const char *path, size_t max_bytes, int allow_empty,
                                    unsigned char **buf, size_t *len, mimic_error *err);
mimic_result __wrap_mimic_read_file(const char *path, size_t max_bytes, int allow_empty,
                                    unsigned char **buf, size_t *len, mimic_error *err)
{
    if (!fuzz_data_ || strcmp(path, fuzz_mem_path_) != 0)
        return __real_mimic_read_file(path, max_bytes, allow_empty, buf, len, err);
    *buf = NULL;
    *len = 0;
    const char *why = fuzz_size_ > max_bytes ? "file too large"
                      : !fuzz_size_ && !allow_empty ? "file is empty" : NULL;
    unsigned char *b = why ? NULL : malloc(fuzz_size_ + 1);
    if (!b) {
        snprintf(err->msg, sizeof err->msg, "%s", why ? why : "out of memory");
        err->side = -1;
        return why ? MIMIC_ERR_INPUT : MIMIC_ERR_INTERNAL;
    }
    if (fuzz_size_) memcpy(b, fuzz_data_, fuzz_size_);
    b[fuzz_size_] = 0;
    *buf = b;
    *len = fuzz_size_;
    return MIMIC_OK;
}
#endif

/* An error is clean when it is one of the documented codes with a message. */
static inline int fuzz_result_ok(mimic_result r, const mimic_error *e)
{
    if (r == MIMIC_OK) return 1;
    return (r == MIMIC_ERR_INPUT || r == MIMIC_ERR_INTERNAL) && e->msg[0];
}

/* Readers refuse non-finite numbers: none may reach a result. */
static inline int fuzz_finite(const double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

static inline int fuzz_finite_f(const float *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

/* Every index of the mesh in range (reading all of it, so ASan sees any
 * array shorter than its count). */
static inline int fuzz_mesh_ok(const mimic_mesh *m)
{
    if (m->nv < 0 || m->npoly < 0 || m->ntri < 0 || m->nsub < 0) return 0;
    if (m->nv && (!m->v || !m->weld)) return 0;
    if (m->nwelded < 0 || m->nwelded > m->nv || !fuzz_finite(m->v, 3 * (size_t)m->nv)) return 0;
    for (int i = 0; i < m->nv; i++)
        if (m->weld[i] < 0 || m->weld[i] >= m->nwelded) return 0;
    if (m->npoly) {
        if (!m->poly_start || m->poly_start[0] != 0) return 0;
        for (int p = 0; p < m->npoly; p++) {
            if (m->poly_start[p + 1] < m->poly_start[p]) return 0;
            for (int k = m->poly_start[p]; k < m->poly_start[p + 1]; k++)
                if (m->poly_idx[k] < 0 || m->poly_idx[k] >= m->nv) return 0;
        }
    }
    for (int t = 0; t < 3 * m->ntri; t++)
        if (m->tri[t] < 0 || m->tri[t] >= m->nv) return 0;
    for (int s = 0; s < m->nsub; s++) {
        const mimic_submesh *sm = &m->sub[s];
        if (sm->first_vertex < 0 || sm->vertex_count < 0 ||
            sm->first_vertex > m->nv - sm->vertex_count)
            return 0;
        if (sm->first_poly < 0 || sm->poly_count < 0 || sm->first_poly > m->npoly - sm->poly_count)
            return 0;
    }
    return 1;
}

/* A mesh reader's success: a non-empty consistent triangle mesh. */
static inline int fuzz_surface_ok(const mimic_mesh *m)
{
    return m->nv > 0 && m->ntri > 0 && fuzz_mesh_ok(m);
}

static inline int fuzz_anim_ok(const mimic_anim *a)
{
    if (a->frames < 0 || a->nv < 0) return 0;
    size_t n = (size_t)a->frames * (size_t)a->nv * 3;
    if (n && !a->pos) return 0;
    return fuzz_finite_f(a->pos, n);
}

/* Parents precede children and name real joints; every transform is finite
 * (skinning and the A-pose compose them). */
static inline int fuzz_skeleton_ok(const mimic_skeleton *s)
{
    if (s->njoints < 0 || (s->njoints && !s->joints)) return 0;
    for (int j = 0; j < s->njoints; j++) {
        const mimic_joint *jt = &s->joints[j];
        if (jt->parent < -1 || jt->parent >= j) return 0;
        if (!fuzz_finite(jt->pre, 16) || !fuzz_finite(jt->rest_local, 16) ||
            !fuzz_finite(jt->bind_global, 16) || !fuzz_finite(jt->inv_bind, 16) ||
            !fuzz_finite(jt->pos, 3))
            return 0;
    }
    return 1;
}

static inline int fuzz_clip_ok(const mimic_clip *c, int njoints)
{
    if (c->ntracks < 0 || (c->ntracks && !c->tracks)) return 0;
    if (c->frames < 1 || !(c->fps > 0) || !(c->duration >= 0)) return 0;
    for (int t = 0; t < c->ntracks; t++) {
        const mimic_track *tr = &c->tracks[t];
        if (tr->joint < 0 || tr->joint >= njoints) return 0;
        if (tr->npos < 0 || tr->nrot < 0 || tr->nscale < 0) return 0;
        size_t np = (size_t)tr->npos, nr = (size_t)tr->nrot, ns = (size_t)tr->nscale;
        if (!fuzz_finite(tr->pos_t, np) || !fuzz_finite_f(tr->pos, 3 * np) ||
            !fuzz_finite(tr->rot_t, nr) || !fuzz_finite_f(tr->rot, 4 * nr) ||
            !fuzz_finite(tr->scale_t, ns) || !fuzz_finite_f(tr->scale, 3 * ns))
            return 0;
    }
    return 1;
}

static inline int fuzz_character_ok(const mimic_character *c)
{
    if (!fuzz_mesh_ok(&c->mesh) || !fuzz_skeleton_ok(&c->skel)) return 0;
    const mimic_skin *sk = &c->skin;
    if (sk->nv) {
        if (sk->nv != c->mesh.nv || !sk->start || sk->start[0] != 0) return 0;
        for (int i = 0; i < sk->nv; i++) {
            if (sk->start[i + 1] < sk->start[i]) return 0;
            for (int k = sk->start[i]; k < sk->start[i + 1]; k++)
                if (sk->joint[k] < 0 || sk->joint[k] >= c->skel.njoints || !(sk->weight[k] >= 0))
                    return 0;
        }
    }
    if (c->nclips < 0 || c->nanims < 0) return 0;
    for (int i = 0; i < c->nclips; i++)
        if (!fuzz_clip_ok(&c->clips[i], c->skel.njoints)) return 0;
    for (int i = 0; i < c->nanims; i++)
        if (!fuzz_anim_ok(&c->anims[i])) return 0;
    return c->up >= MIMIC_UP_Y && c->up <= MIMIC_UP_NEG_Z;   /* a direction, never unknown */
}

/* libFuzzer's entry point calls the harness's fuzz_NAME and stops at a broken
 * contract; the replay program (MIMIC_FUZZ_REPLAY) links all harnesses and
 * calls them itself. */
#ifdef MIMIC_FUZZ_REPLAY
#define FUZZ_MAIN(fn)
#else
#define FUZZ_MAIN(fn)                                                       \
    int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);           \
    int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)            \
    {                                                                       \
        if (fn(data, size) < 0) {                                              \
            fprintf(stderr, "fuzz: " #fn " broke its contract\n");          \
            abort();                                                        \
        }                                                                   \
        return 0;                                                           \
    }
#endif
#endif
