/* Inter-Quake Model (IQM v2) reader, by hand: mesh, skin, skeleton, clips.
 *
 * Layout (all little-endian, offsets from the start of the file):
 *   header   "INTERQUAKEMODEL\0", version 2, then 27 uint32 counts/offsets
 *   text     NUL-separated names, referenced by byte offset
 *   vertexarrays  {type, flags, format, size, offset} ×20 bytes
 *   triangles     3 × uint32 vertex indices
 *   meshes        {name, material, first_vertex, num_vertexes,
 *                  first_triangle, num_triangles}
 *   joints        {name, parent, translate[3], rotate[4], scale[3]} ×48 bytes
 *   poses         {parent, channelmask, channeloffset[10], channelscale[10]}
 *   anims         {name, first_frame, num_frames, framerate, flags}
 *   frames        num_frames × num_framechannels uint16
 * Every count and offset is checked against the file size before use. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

enum {
    H_VERSION, H_FILESIZE, H_FLAGS, H_NUM_TEXT, H_OFS_TEXT, H_NUM_MESHES, H_OFS_MESHES,
    H_NUM_VERTEXARRAYS, H_NUM_VERTEXES, H_OFS_VERTEXARRAYS, H_NUM_TRIANGLES,
    H_OFS_TRIANGLES, H_OFS_ADJACENCY, H_NUM_JOINTS, H_OFS_JOINTS, H_NUM_POSES,
    H_OFS_POSES, H_NUM_ANIMS, H_OFS_ANIMS, H_NUM_FRAMES, H_NUM_FRAMECHANNELS,
    H_OFS_FRAMES, H_OFS_BOUNDS, H_NUM_COMMENT, H_OFS_COMMENT, H_NUM_EXTENSIONS,
    H_OFS_EXTENSIONS, H_COUNT
};
#define IQM_HEADER_BYTES (16 + 4 * H_COUNT)
#define IQM_MESH_BYTES 24
#define IQM_VARRAY_BYTES 20
#define IQM_JOINT_BYTES 48
#define IQM_POSE_BYTES 88
#define IQM_ANIM_BYTES 20
enum { IQM_POSITION = 0, IQM_BLENDINDEXES = 4, IQM_BLENDWEIGHTS = 5 };
enum { IQM_UBYTE = 1, IQM_FLOAT = 7 };
/* Keys (poses × frames) over all clips of one file: bounds the memory a
 * header with zero frame channels (frames that take no file bytes) can ask. */
#define IQM_MAX_KEYS (1 << 24)

typedef struct iqm_file {
    const unsigned char *b;
    size_t len;
    uint32_t h[H_COUNT];
} iqm_file;

/* 1 if `count` elements of `elem` bytes at `ofs` lie inside the file. */
static int iqm_span_ok(const iqm_file *f, uint32_t ofs, uint64_t count, uint64_t elem) {
    if (count > MIMIC_MAX_COUNT) return 0;
    return (uint64_t)ofs + count * elem <= f->len;
}

/* Name at byte `ofs` of the text block, or NULL if it is outside the block
 * or not NUL-terminated inside it. */
static const char *iqm_text(const iqm_file *f, uint32_t ofs) {
    uint32_t n = f->h[H_NUM_TEXT];
    if (ofs >= n) return NULL;
    const char *t = (const char *)f->b + f->h[H_OFS_TEXT];
    if (!memchr(t + ofs, 0, n - ofs)) return NULL;
    return t + ofs;
}

static mimic_result iqm_open(iqm_file *f, const unsigned char *b, size_t len, mimic_error *err) {
    f->b = b;
    f->len = len;
    if (len < IQM_HEADER_BYTES || memcmp(b, "INTERQUAKEMODEL", 16) != 0)
        return mimic_fail(err, MIMIC_ERR_INPUT, "not an IQM file (bad magic)");
    for (int i = 0; i < H_COUNT; i++) f->h[i] = mimic_le32(b + 16 + 4 * i);
    const uint32_t *h = f->h;
    if (h[H_VERSION] != 2)
        return mimic_fail(err, MIMIC_ERR_INPUT, "IQM version %u is not supported (only 2)",
                          (unsigned)h[H_VERSION]);
    if (h[H_FILESIZE] > len)
        return mimic_fail(err, MIMIC_ERR_INPUT, "IQM header says %u bytes, file has %zu",
                          (unsigned)h[H_FILESIZE], len);
    struct { int n, o; uint64_t elem; const char *what; } spans[] = {
        {H_NUM_TEXT, H_OFS_TEXT, 1, "text"},
        {H_NUM_MESHES, H_OFS_MESHES, IQM_MESH_BYTES, "meshes"},
        {H_NUM_VERTEXARRAYS, H_OFS_VERTEXARRAYS, IQM_VARRAY_BYTES, "vertex arrays"},
        {H_NUM_TRIANGLES, H_OFS_TRIANGLES, 12, "triangles"},
        {H_NUM_JOINTS, H_OFS_JOINTS, IQM_JOINT_BYTES, "joints"},
        {H_NUM_POSES, H_OFS_POSES, IQM_POSE_BYTES, "poses"},
        {H_NUM_ANIMS, H_OFS_ANIMS, IQM_ANIM_BYTES, "anims"},
    };
    for (size_t i = 0; i < sizeof spans / sizeof spans[0]; i++)
        if (!iqm_span_ok(f, h[spans[i].o], h[spans[i].n], spans[i].elem))
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM %s (%u at offset %u) exceed the file",
                              spans[i].what, (unsigned)h[spans[i].n], (unsigned)h[spans[i].o]);
    if (h[H_NUM_FRAMES] > MIMIC_MAX_COUNT || h[H_NUM_FRAMECHANNELS] > MIMIC_MAX_COUNT ||
        !iqm_span_ok(f, h[H_OFS_FRAMES], (uint64_t)h[H_NUM_FRAMES] * h[H_NUM_FRAMECHANNELS], 2))
        return mimic_fail(err, MIMIC_ERR_INPUT, "IQM frames (%u × %u channels) exceed the file",
                          (unsigned)h[H_NUM_FRAMES], (unsigned)h[H_NUM_FRAMECHANNELS]);
    if (h[H_NUM_TEXT] > 0 && b[h[H_OFS_TEXT] + h[H_NUM_TEXT] - 1] != 0)
        return mimic_fail(err, MIMIC_ERR_INPUT, "IQM text block is not NUL-terminated");
    return MIMIC_OK;
}

/* Reads n floats at p into out; 0 if any is not finite. */
static int iqm_floats(const unsigned char *p, int n, double *out) {
    for (int i = 0; i < n; i++) {
        out[i] = mimic_lef32(p + 4 * i);
        if (!isfinite(out[i])) return 0;
    }
    return 1;
}

/* 1 if every v[i] is a finite number a float can hold: the tracks store
 * floats, and a larger double would become infinite (a cast out of range is
 * undefined in C). */
static int fit_floats(const double *v, int n) {
    for (int i = 0; i < n; i++)
        if (!(fabs(v[i]) <= FLT_MAX)) return 0;
    return 1;
}

/* Normalizes q in place; 0 if its norm is zero or not finite. IQM stores
 * unit quaternions quantized, so they are only approximately unit. */
static int quat_normalize(double q[4]) {
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(n > 1e-12) || !isfinite(n)) return 0;
    for (int i = 0; i < 4; i++) q[i] /= n;
    return 1;
}

/* Parent array of the poses (num_poses entries), validated: parent < index. */
static mimic_result iqm_pose_parents(const iqm_file *f, int *parent, mimic_error *err) {
    for (uint32_t p = 0; p < f->h[H_NUM_POSES]; p++) {
        int32_t par = (int32_t)mimic_le32(f->b + f->h[H_OFS_POSES] + (size_t)p * IQM_POSE_BYTES);
        if (par < -1 || par >= (int32_t)p)
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM pose %u has parent %d (must precede it)",
                              (unsigned)p, (int)par);
        parent[p] = par;
    }
    return MIMIC_OK;
}

/* Builds one clip per IQM anim: a track per pose with one key per frame at
 * t = k / framerate, the local TRS decoded from the pose channels:
 *   value[c] = channeloffset[c] + (mask bit c ? frame_u16 · channelscale[c] : 0)
 * with channels translate 0..2, rotate 3..6 (x y z w), scale 7..9. */
static mimic_result iqm_clips(const iqm_file *f, mimic_clip **out, int *nout, mimic_error *err) {
    const uint32_t *h = f->h;
    uint32_t np = h[H_NUM_POSES], na = h[H_NUM_ANIMS], nfc = h[H_NUM_FRAMECHANNELS];
    *out = NULL;
    *nout = 0;
    if (na == 0) return MIMIC_OK;
    double (*poff)[10] = mimic_calloc(np, sizeof *poff);
    double (*pscale)[10] = mimic_calloc(np, sizeof *pscale);
    uint32_t *mask = mimic_calloc(np, sizeof *mask);
    mimic_clip *clips = mimic_calloc(na, sizeof *clips);
    mimic_result r = MIMIC_OK;
    if (!poff || !pscale || !mask || !clips) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory reading IQM poses");
        goto done;
    }
    uint64_t channels = 0;
    for (uint32_t p = 0; p < np; p++) {
        const unsigned char *q = f->b + h[H_OFS_POSES] + (size_t)p * IQM_POSE_BYTES;
        mask[p] = mimic_le32(q + 4) & 0x3ffu;
        if (!iqm_floats(q + 8, 10, poff[p]) || !iqm_floats(q + 48, 10, pscale[p])) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "IQM pose %u has non-finite channels", (unsigned)p);
            goto done;
        }
        for (int c = 0; c < 10; c++) channels += (mask[p] >> c) & 1u;
    }
    if (channels != nfc) {
        r = mimic_fail(err, MIMIC_ERR_INPUT, "IQM poses use %llu frame channels, header says %u",
                       (unsigned long long)channels, (unsigned)nfc);
        goto done;
    }
    uint64_t keys = 0;
    for (uint32_t a = 0; a < na; a++) {
        const unsigned char *q = f->b + h[H_OFS_ANIMS] + (size_t)a * IQM_ANIM_BYTES;
        const char *name = iqm_text(f, mimic_le32(q));
        uint32_t first = mimic_le32(q + 4), nf = mimic_le32(q + 8);
        double rate = mimic_lef32(q + 12);
        if (!name) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "IQM anim %u has a bad name offset", (unsigned)a);
            goto done;
        }
        if (nf == 0 || first > h[H_NUM_FRAMES] || nf > h[H_NUM_FRAMES] - first) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "IQM anim '%s' frames %u+%u outside the %u frames",
                           name, (unsigned)first, (unsigned)nf, (unsigned)h[H_NUM_FRAMES]);
            goto done;
        }
        keys += (uint64_t)nf * np;
        if (keys > IQM_MAX_KEYS) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "IQM animations have more than %d keys",
                           IQM_MAX_KEYS);
            goto done;
        }
        /* A zero rate is "unspecified" in IQM files; take the library default. */
        if (rate == 0) rate = MIMIC_DEFAULT_FPS;
        if (!(rate > 0) || !isfinite(rate)) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "IQM anim '%s' has frame rate %g", name, rate);
            goto done;
        }
        mimic_clip *c = &clips[a];
        mimic_set_name(c->name, name, strlen(name));
        c->fps = rate;
        c->frames = (int)nf;
        c->duration = (nf - 1) / rate;
        c->tracks = mimic_calloc(np, sizeof *c->tracks);
        if (!c->tracks) {
            r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for IQM anim '%s'", name);
            goto done;
        }
        c->ntracks = (int)np;
        for (uint32_t p = 0; p < np; p++) {
            mimic_track *t = &c->tracks[p];
            t->joint = (int)p;
            t->pos_t = mimic_calloc(nf, sizeof *t->pos_t);
            t->rot_t = mimic_calloc(nf, sizeof *t->rot_t);
            t->scale_t = mimic_calloc(nf, sizeof *t->scale_t);
            t->pos = mimic_calloc((size_t)nf * 3, sizeof *t->pos);
            t->rot = mimic_calloc((size_t)nf * 4, sizeof *t->rot);
            t->scale = mimic_calloc((size_t)nf * 3, sizeof *t->scale);
            if (!t->pos_t || !t->rot_t || !t->scale_t || !t->pos || !t->rot || !t->scale) {
                r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for IQM anim '%s'", name);
                goto done;
            }
            t->npos = t->nrot = t->nscale = (int)nf;
        }
        for (uint32_t k = 0; k < nf; k++) {
            const unsigned char *fd = f->b + h[H_OFS_FRAMES] + (size_t)(first + k) * nfc * 2;
            double tk = k / rate;
            for (uint32_t p = 0; p < np; p++) {
                double v[10];
                for (int ch = 0; ch < 10; ch++) {
                    v[ch] = poff[p][ch];
                    if ((mask[p] >> ch) & 1u) {
                        v[ch] += mimic_le16(fd) * pscale[p][ch];
                        fd += 2;
                    }
                }
                if (!fit_floats(v, 10) || !quat_normalize(v + 3)) {
                    r = mimic_fail(err, MIMIC_ERR_INPUT,
                                   "IQM anim '%s' frame %u joint %u has an invalid transform",
                                   name, (unsigned)k, (unsigned)p);
                    goto done;
                }
                mimic_track *t = &c->tracks[p];
                t->pos_t[k] = t->rot_t[k] = t->scale_t[k] = tk;
                for (int i = 0; i < 3; i++) {
                    t->pos[3 * k + i] = (float)v[i];
                    t->scale[3 * k + i] = (float)v[7 + i];
                }
                for (int i = 0; i < 4; i++) t->rot[4 * k + i] = (float)v[3 + i];
            }
        }
    }
    *out = clips;
    *nout = (int)na;
    clips = NULL;
done:
    if (clips)
        for (uint32_t a = 0; a < na; a++) mimic_clip_free(&clips[a]);
    free(clips);
    free(poff);
    free(pscale);
    free(mask);
    return r;
}

/* Checks that the file's poses match `parent` (njoints entries). */
static mimic_result iqm_check_poses(const iqm_file *f, const int *parent, int njoints,
                                    mimic_error *err) {
    uint32_t np = f->h[H_NUM_POSES];
    if (np != (uint32_t)njoints)
        return mimic_fail(err, MIMIC_ERR_INPUT, "animation has %u joints, skeleton has %d",
                          (unsigned)np, njoints);
    int *pp = mimic_calloc(np, sizeof *pp);
    if (!pp) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    mimic_result r = iqm_pose_parents(f, pp, err);
    for (uint32_t j = 0; r == MIMIC_OK && j < np; j++)
        if (pp[j] != parent[j])
            r = mimic_fail(err, MIMIC_ERR_INPUT,
                           "parent of joint %u differs: animation %d, skeleton %d",
                           (unsigned)j, pp[j], parent[j]);
    free(pp);
    return r;
}

/* Skeleton from the joints: rest_local = T·R·S of the joint (parent-relative),
 * pre = identity, bind_global composed down the hierarchy. */
static mimic_result iqm_skeleton(const iqm_file *f, mimic_skeleton *s, mimic_error *err) {
    uint32_t nj = f->h[H_NUM_JOINTS];
    if (nj == 0) return MIMIC_OK;
    s->joints = mimic_calloc(nj, sizeof *s->joints);
    if (!s->joints) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for joints");
    s->njoints = (int)nj;
    for (uint32_t j = 0; j < nj; j++) {
        const unsigned char *q = f->b + f->h[H_OFS_JOINTS] + (size_t)j * IQM_JOINT_BYTES;
        mimic_joint *jt = &s->joints[j];
        const char *name = iqm_text(f, mimic_le32(q));
        int32_t par = (int32_t)mimic_le32(q + 4);
        double trs[10];
        if (!name) return mimic_fail(err, MIMIC_ERR_INPUT, "IQM joint %u has a bad name offset",
                                     (unsigned)j);
        if (par < -1 || par >= (int32_t)j)
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM joint '%s' has parent %d (must precede it)",
                              name, (int)par);
        if (!iqm_floats(q + 8, 10, trs) || !quat_normalize(trs + 3))
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM joint '%s' has an invalid transform", name);
        mimic_set_name(jt->name, name, strlen(name));
        jt->parent = par;
        mimic_mat4_identity(jt->pre);
        mimic_mat4_from_trs(jt->rest_local, trs, trs + 3, trs + 7);
        if (par < 0) memcpy(jt->bind_global, jt->rest_local, sizeof jt->bind_global);
        else mimic_mat4_mul(jt->bind_global, s->joints[par].bind_global, jt->rest_local);
        if (!mimic_mat4_invert(jt->inv_bind, jt->bind_global))
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM joint '%s' has a singular transform", name);
        jt->pos[0] = jt->bind_global[3];
        jt->pos[1] = jt->bind_global[7];
        jt->pos[2] = jt->bind_global[11];
    }
    return MIMIC_OK;
}

/* Mesh from positions, triangles and meshes; the skin from blend indexes and
 * weights when the file has joints. */
static mimic_result iqm_mesh(const iqm_file *f, mimic_character *c, mimic_error *err) {
    const uint32_t *h = f->h;
    uint32_t nv = h[H_NUM_VERTEXES], nt = h[H_NUM_TRIANGLES], nm = h[H_NUM_MESHES];
    const unsigned char *pos = NULL, *bi = NULL, *bw = NULL;
    if (nv > MIMIC_MAX_COUNT || nt > MIMIC_MAX_COUNT)
        return mimic_fail(err, MIMIC_ERR_INPUT, "IQM has too many vertices or triangles");
    for (uint32_t i = 0; i < h[H_NUM_VERTEXARRAYS]; i++) {
        const unsigned char *q = f->b + h[H_OFS_VERTEXARRAYS] + (size_t)i * IQM_VARRAY_BYTES;
        uint32_t type = mimic_le32(q), format = mimic_le32(q + 8), size = mimic_le32(q + 12);
        uint32_t ofs = mimic_le32(q + 16);
        const unsigned char **dst = type == IQM_POSITION ? &pos
                                  : type == IQM_BLENDINDEXES ? &bi
                                  : type == IQM_BLENDWEIGHTS ? &bw : NULL;
        if (!dst) continue;  /* texcoords, normals, tangents, colours: not needed */
        uint32_t want_fmt = type == IQM_POSITION ? IQM_FLOAT : IQM_UBYTE;
        uint32_t want_size = type == IQM_POSITION ? 3 : 4;
        if (format != want_fmt || size != want_size)
            return mimic_fail(err, MIMIC_ERR_INPUT,
                              "IQM vertex array of type %u has format %u size %u (unsupported)",
                              (unsigned)type, (unsigned)format, (unsigned)size);
        uint64_t elem = type == IQM_POSITION ? 12 : 4;
        if (!iqm_span_ok(f, ofs, nv, elem))
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM vertex array of type %u exceeds the file",
                              (unsigned)type);
        *dst = f->b + ofs;
    }
    if (nv > 0 && !pos) return mimic_fail(err, MIMIC_ERR_INPUT, "IQM has vertices but no positions");
    mimic_mesh *m = &c->mesh;
    m->v = mimic_calloc((size_t)nv * 3, sizeof *m->v);
    m->poly_start = mimic_calloc((size_t)nt + 1, sizeof *m->poly_start);
    m->poly_idx = mimic_calloc((size_t)nt * 3, sizeof *m->poly_idx);
    m->sub = mimic_calloc(nm ? nm : 1, sizeof *m->sub);
    if (!m->v || !m->poly_start || !m->poly_idx || !m->sub)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for the IQM mesh");
    m->nv = (int)nv;
    m->npoly = (int)nt;
    for (uint32_t i = 0; i < nv; i++)
        if (!iqm_floats(pos + 12 * (size_t)i, 3, m->v + 3 * (size_t)i))
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM vertex %u is not finite", (unsigned)i);
    for (uint32_t t = 0; t < nt; t++) {
        const unsigned char *q = f->b + h[H_OFS_TRIANGLES] + (size_t)t * 12;
        uint32_t a = mimic_le32(q), b = mimic_le32(q + 4), cc = mimic_le32(q + 8);
        if (a >= nv || b >= nv || cc >= nv)
            return mimic_fail(err, MIMIC_ERR_INPUT, "IQM triangle %u uses a vertex >= %u",
                              (unsigned)t, (unsigned)nv);
        /* IQM (Cube 2) triangles are clockwise; store them counter-clockwise
         * so normals point outwards (signed volume of mrfixit > 0). */
        m->poly_start[t] = (int)(3 * t);
        m->poly_idx[3 * t] = (int)a;
        m->poly_idx[3 * t + 1] = (int)cc;
        m->poly_idx[3 * t + 2] = (int)b;
    }
    m->poly_start[nt] = (int)(3 * nt);
    if (nm == 0) {
        mimic_set_name(m->sub[0].name, "mesh", 4);
        m->sub[0].vertex_count = (int)nv;
        m->sub[0].poly_count = (int)nt;
        m->nsub = 1;
    }
    uint32_t vend = 0, tend = 0;
    for (uint32_t i = 0; i < nm; i++) {
        const unsigned char *q = f->b + h[H_OFS_MESHES] + (size_t)i * IQM_MESH_BYTES;
        const char *name = iqm_text(f, mimic_le32(q));
        uint32_t fv = mimic_le32(q + 8), cv = mimic_le32(q + 12);
        uint32_t ft = mimic_le32(q + 16), ct = mimic_le32(q + 20);
        if (!name) return mimic_fail(err, MIMIC_ERR_INPUT, "IQM mesh %u has a bad name offset",
                                     (unsigned)i);
        /* Submeshes are contiguous, ordered, non-overlapping ranges. */
        if (fv < vend || fv > nv || cv > nv - fv || ft < tend || ft > nt || ct > nt - ft)
            return mimic_fail(err, MIMIC_ERR_INPUT,
                              "IQM mesh '%s' ranges (vertices %u+%u, triangles %u+%u) are invalid",
                              name, (unsigned)fv, (unsigned)cv, (unsigned)ft, (unsigned)ct);
        vend = fv + cv;
        tend = ft + ct;
        mimic_submesh *s = &m->sub[i];
        mimic_set_name(s->name, name, strlen(name));
        s->first_vertex = (int)fv;
        s->vertex_count = (int)cv;
        s->first_poly = (int)ft;
        s->poly_count = (int)ct;
    }
    if (nm) m->nsub = (int)nm;

    uint32_t nj = h[H_NUM_JOINTS];
    if (nj == 0 || !bi || !bw || nv == 0) return MIMIC_OK;
    mimic_skin *sk = &c->skin;
    sk->start = mimic_calloc((size_t)nv + 1, sizeof *sk->start);
    sk->joint = mimic_calloc((size_t)nv * 4, sizeof *sk->joint);
    sk->weight = mimic_calloc((size_t)nv * 4, sizeof *sk->weight);
    if (!sk->start || !sk->joint || !sk->weight)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for the IQM skin");
    sk->nv = (int)nv;
    int n = 0;
    for (uint32_t i = 0; i < nv; i++) {
        const unsigned char *ji = bi + 4 * (size_t)i, *wi = bw + 4 * (size_t)i;
        unsigned sum = 0;
        sk->start[i] = n;
        for (int k = 0; k < 4; k++) sum += wi[k];
        for (int k = 0; k < 4 && sum > 0; k++) {
            if (wi[k] == 0) continue;
            if (ji[k] >= nj)
                return mimic_fail(err, MIMIC_ERR_INPUT, "IQM vertex %u is bound to joint %u of %u",
                                  (unsigned)i, (unsigned)ji[k], (unsigned)nj);
            sk->joint[n] = ji[k];
            sk->weight[n] = (float)wi[k] / (float)sum;
            n++;
        }
    }
    sk->start[nv] = n;
    return MIMIC_OK;
}

mimic_result mimic_read_iqm(const char *path, mimic_character *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result r = mimic_read_file(path, (size_t)1 << 30, 0, &buf, &len, err);
    if (r != MIMIC_OK) return r;
    iqm_file f;
    r = iqm_open(&f, buf, len, err);
    if (r == MIMIC_OK) r = iqm_skeleton(&f, &out->skel, err);
    if (r == MIMIC_OK) r = iqm_mesh(&f, out, err);
    if (r == MIMIC_OK && f.h[H_NUM_ANIMS] > 0 && out->skel.njoints == 0)
        r = mimic_fail(err, MIMIC_ERR_INPUT,
                       "IQM file has animations but no joints (an animation-only file: "
                       "load its clips onto a skeleton)");
    if (r == MIMIC_OK && f.h[H_NUM_ANIMS] > 0) {
        int *parent = mimic_calloc((size_t)out->skel.njoints, sizeof *parent);
        if (!parent) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        for (int j = 0; parent && j < out->skel.njoints; j++) parent[j] = out->skel.joints[j].parent;
        if (r == MIMIC_OK) r = iqm_check_poses(&f, parent, out->skel.njoints, err);
        if (r == MIMIC_OK) r = iqm_clips(&f, &out->clips, &out->nclips, err);
        free(parent);
    }
    if (r == MIMIC_OK) r = mimic_mesh_finish(&out->mesh, err);
    free(buf);
    if (r != MIMIC_OK) {
        mimic_character_free(out);
        return r;
    }
    /* Cube 2, IQM's home, is z-up. */
    out->up = MIMIC_UP_Z;
    out->up_from_format = 1;
    return MIMIC_OK;
}

mimic_result mimic_load_iqm_clips(const char *path, const mimic_skeleton *skel,
                                  mimic_clip **clips, int *nclips, mimic_error *err) {
    if (!skel || !clips || !nclips || *nclips < 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "mimic_load_iqm_clips: bad arguments");
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result r = mimic_read_file(path, (size_t)1 << 30, 0, &buf, &len, err);
    if (r != MIMIC_OK) return r;
    iqm_file f;
    int *parent = NULL;
    mimic_clip *got = NULL;
    int ngot = 0;
    r = iqm_open(&f, buf, len, err);
    if (r == MIMIC_OK && f.h[H_NUM_ANIMS] == 0)
        r = mimic_fail(err, MIMIC_ERR_INPUT, "IQM file has no animations");
    if (r == MIMIC_OK) {
        parent = mimic_calloc((size_t)skel->njoints, sizeof *parent);
        if (!parent) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        for (int j = 0; parent && j < skel->njoints; j++) parent[j] = skel->joints[j].parent;
    }
    if (r == MIMIC_OK) r = iqm_check_poses(&f, parent, skel->njoints, err);
    if (r == MIMIC_OK) r = iqm_clips(&f, &got, &ngot, err);
    if (r == MIMIC_OK) {
        mimic_clip *all = mimic_realloc(*clips, (size_t)*nclips + (size_t)ngot, sizeof *all);
        if (!all) {
            r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
            for (int i = 0; i < ngot; i++) mimic_clip_free(&got[i]);
        } else {
            memcpy(all + *nclips, got, (size_t)ngot * sizeof *got);
            *clips = all;
            *nclips += ngot;
        }
    }
    free(got);
    free(parent);
    free(buf);
    return r;
}
