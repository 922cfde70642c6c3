/* Rigged GLB (glTF 2.0 binary) writer: the mesh in its bind pose, a skin
 * (JOINTS_0 / WEIGHTS_0, inverseBindMatrices) and the joint node hierarchy,
 * which Blender imports as an armature with one vertex group per joint and
 * three.js as a SkinnedMesh.
 *
 * Joint nodes carry their bind pose as local matrices, local(j) =
 * bind_global(parent)⁻¹ · bind_global(j), and the inverse bind matrices are
 * the skeleton's inv_bind, so a pose G skins as mimic does:
 * v' = Σ w · G(j) · inv_bind(j) · v. A z-up character is turned upright
 * (R: (x, y, z) → (x, z, −y)): positions R·v, root joints R·bind_global,
 * inverse binds inv_bind · Rᵀ, which leaves every skinning product the same
 * up to R. glTF holds 4 influences per set: vertices with more keep their 4
 * largest, renormalised. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/glb.h"
#include "util/util.h"

#define GL_UNSIGNED_SHORT 5123
#define GL_UNSIGNED_INT 5125
#define GL_FLOAT 5126

typedef struct doc {
    cJSON *views, *accessors;
    unsigned char *bin;
    size_t len, cap;
    int n;
} doc;

/* Appends count elements of comps components (4 bytes each, or 2 for
 * GL_UNSIGNED_SHORT) as a buffer view and accessor; returns its index or -1
 * when out of memory. */
static int add(doc *d, const void *data, size_t count, int comps, int ctype, const char *type,
               int target, int minmax) {
    size_t esz = ctype == GL_UNSIGNED_SHORT ? 2 : 4, bytes = count * (size_t)comps * esz;
    size_t need = d->len + bytes + 3;
    if (need > d->cap) {
        size_t cap = need * 2;
        unsigned char *nb = realloc(d->bin, cap);
        if (!nb) return -1;
        d->bin = nb;
        d->cap = cap;
    }
    size_t off = d->len;
    memcpy(d->bin + off, data, bytes);   /* little-endian host (x86-64, arm64) */
    d->len += bytes;
    while (d->len % 4) d->bin[d->len++] = 0;
    cJSON *v = cJSON_CreateObject(), *a = cJSON_CreateObject();
    if (!v || !a || !cJSON_AddItemToArray(d->views, v) || !cJSON_AddItemToArray(d->accessors, a)) return -1;
    cJSON_AddNumberToObject(v, "buffer", 0);
    cJSON_AddNumberToObject(v, "byteOffset", (double)off);
    cJSON_AddNumberToObject(v, "byteLength", (double)bytes);
    if (target) cJSON_AddNumberToObject(v, "target", target);
    cJSON_AddNumberToObject(a, "bufferView", d->n);
    cJSON_AddNumberToObject(a, "componentType", ctype);
    cJSON_AddNumberToObject(a, "count", (double)count);
    cJSON_AddStringToObject(a, "type", type);
    if (minmax) {
        const float *f = data;
        cJSON *mn = cJSON_AddArrayToObject(a, "min"), *mx = cJSON_AddArrayToObject(a, "max");
        for (int c = 0; c < comps; c++) {
            float lo = INFINITY, hi = -INFINITY;
            for (size_t i = 0; i < count; i++) {
                float x = f[i * (size_t)comps + (size_t)c];
                if (x < lo) lo = x;
                if (x > hi) hi = x;
            }
            char s[32];
            snprintf(s, sizeof s, "%.9g", (double)lo);
            cJSON_AddItemToArray(mn, cJSON_CreateRaw(s));
            snprintf(s, sizeof s, "%.9g", (double)hi);
            cJSON_AddItemToArray(mx, cJSON_CreateRaw(s));
        }
    }
    return d->n++;
}

/* Row-major 4×4 (column vectors) to glTF's column-major floats. */
static void to_gltf(const double m[16], float out[16]) {
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) out[4 * c + r] = (float)m[4 * r + c];
}

mimic_result mimic_write_glb_skinned(const char *path, const mimic_mesh *m, const double *verts,
                                     const mimic_skeleton *s, const mimic_skin *skin, mimic_up up,
                                     mimic_error *err) {
    if (!m || m->nv <= 0 || m->ntri < 0 || !s || s->njoints <= 0 || !skin || skin->nv != m->nv ||
        !skin->start)
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb_skinned: empty mesh, skeleton or skin");
    if (s->njoints > 65535)
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb_skinned: more than 65535 joints");
    const double *P = verts ? verts : m->v;
    if (!mimic_all_finite_d(P, 3 * (size_t)m->nv))
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb_skinned: non-finite positions");
    for (size_t i = 0; i < 3 * (size_t)m->ntri; i++)
        if (m->tri[i] < 0 || m->tri[i] >= m->nv)
            return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb_skinned: triangle %zu has a bad index", i / 3);
    for (int j = 0; j < s->njoints; j++)
        if (s->joints[j].parent >= j)
            return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb_skinned: joint %d comes before its parent", j);
    int nv = m->nv, nj = s->njoints;
    /* R: mimic_reorient_d from up to glTF's +y (z-up: (x, y, z) -> (x, z, -y)). */
    double R[16], img[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    mimic_mat4_identity(R);
    mimic_reorient_d(img, 3, up, MIMIC_UP_Y);
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) R[4 * r + k] = img[3 * k + r];
    double Rt[16];
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) Rt[4 * r + c] = R[4 * c + r];
    float *pos = mimic_calloc(3 * (size_t)nv, sizeof *pos), *wts = mimic_calloc(4 * (size_t)nv, sizeof *wts);
    uint16_t *jts = mimic_calloc(4 * (size_t)nv, sizeof *jts);
    uint32_t *idx = mimic_calloc(3 * (size_t)(m->ntri > 0 ? m->ntri : 1), sizeof *idx);
    float *ibm = mimic_calloc(16 * (size_t)nj, sizeof *ibm);
    doc d = {0};
    cJSON *root = cJSON_CreateObject();
    char *json = NULL;
    mimic_result r = MIMIC_OK;
    if (!pos || !wts || !jts || !idx || !ibm || !root) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int i = 0; i < nv; i++) {
        double p[3];
        mimic_mat4_apply(R, P + 3 * (size_t)i, p);
        for (int k = 0; k < 3; k++) pos[3 * (size_t)i + k] = (float)p[k];
        /* The 4 largest influences, renormalised in float so they sum to 1. */
        int top[4] = {-1, -1, -1, -1};
        for (int e = skin->start[i]; e < skin->start[i + 1]; e++) {
            if (skin->joint[e] < 0 || skin->joint[e] >= nj || !(skin->weight[e] > 0)) continue;
            int at = 4;
            while (at > 0 && (top[at - 1] < 0 || skin->weight[top[at - 1]] < skin->weight[e])) at--;
            if (at == 4) continue;
            for (int q = 3; q > at; q--) top[q] = top[q - 1];
            top[at] = e;
        }
        float sum = 0;
        for (int q = 0; q < 4 && top[q] >= 0; q++) sum += skin->weight[top[q]];
        if (!(sum > 0)) {
            r = mimic_fail(err, MIMIC_ERR_USAGE, "write_glb_skinned: vertex %d has no weight", i);
            goto done;
        }
        for (int q = 0; q < 4 && top[q] >= 0; q++) {
            jts[4 * (size_t)i + q] = (uint16_t)skin->joint[top[q]];
            wts[4 * (size_t)i + q] = skin->weight[top[q]] / sum;
        }
    }
    for (size_t i = 0; i < 3 * (size_t)m->ntri; i++) idx[i] = (uint32_t)m->tri[i];
    for (int j = 0; j < nj; j++) {
        double M[16];
        mimic_mat4_mul(M, s->joints[j].inv_bind, Rt);
        to_gltf(M, ibm + 16 * (size_t)j);
    }

    cJSON *asset = cJSON_AddObjectToObject(root, "asset");
    cJSON_AddStringToObject(asset, "version", "2.0");
    cJSON_AddStringToObject(asset, "generator", "mimic " MIMIC_VERSION);
    cJSON_AddNumberToObject(root, "scene", 0);
    cJSON *scenes = cJSON_AddArrayToObject(root, "scenes");
    d.views = cJSON_AddArrayToObject(root, "bufferViews");
    d.accessors = cJSON_AddArrayToObject(root, "accessors");
    cJSON *nodes = cJSON_AddArrayToObject(root, "nodes");
    if (!d.views || !d.accessors || !nodes) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); goto done; }
    int a_pos = add(&d, pos, (size_t)nv, 3, GL_FLOAT, "VEC3", 34962, 1);
    int a_jts = add(&d, jts, (size_t)nv, 4, GL_UNSIGNED_SHORT, "VEC4", 34962, 0);
    int a_wts = add(&d, wts, (size_t)nv, 4, GL_FLOAT, "VEC4", 34962, 0);
    int a_idx = m->ntri > 0 ? add(&d, idx, 3 * (size_t)m->ntri, 1, GL_UNSIGNED_INT, "SCALAR", 34963, 0) : 0;
    int a_ibm = add(&d, ibm, (size_t)nj, 16, GL_FLOAT, "MAT4", 0, 0);
    if (a_pos < 0 || a_jts < 0 || a_wts < 0 || a_idx < 0 || a_ibm < 0) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    cJSON *mesh = cJSON_CreateObject(), *prim = cJSON_CreateObject(), *attr = cJSON_CreateObject();
    cJSON_AddItemToArray(cJSON_AddArrayToObject(root, "meshes"), mesh);
    cJSON_AddStringToObject(mesh, "name", "mimic");
    cJSON_AddItemToArray(cJSON_AddArrayToObject(mesh, "primitives"), prim);
    cJSON_AddItemToObject(prim, "attributes", attr);
    cJSON_AddNumberToObject(attr, "POSITION", a_pos);
    cJSON_AddNumberToObject(attr, "JOINTS_0", a_jts);
    cJSON_AddNumberToObject(attr, "WEIGHTS_0", a_wts);
    if (m->ntri > 0) cJSON_AddNumberToObject(prim, "indices", a_idx);
    cJSON_AddNumberToObject(prim, "mode", m->ntri > 0 ? 4 : 0);
    /* Node 0: the skinned mesh; nodes 1 + j: the joints. */
    cJSON *mn = cJSON_CreateObject();
    cJSON_AddItemToArray(nodes, mn);
    cJSON_AddStringToObject(mn, "name", "mimic");
    cJSON_AddNumberToObject(mn, "mesh", 0);
    cJSON_AddNumberToObject(mn, "skin", 0);
    cJSON *scene = cJSON_CreateObject();
    cJSON_AddItemToArray(scenes, scene);
    cJSON *sn = cJSON_AddArrayToObject(scene, "nodes");
    cJSON_AddItemToArray(sn, cJSON_CreateNumber(0));
    cJSON *skn = cJSON_CreateObject();
    cJSON_AddItemToArray(cJSON_AddArrayToObject(root, "skins"), skn);
    cJSON_AddNumberToObject(skn, "inverseBindMatrices", a_ibm);
    cJSON *sj = cJSON_AddArrayToObject(skn, "joints");
    for (int j = 0; j < nj; j++) {
        const mimic_joint *J = &s->joints[j];
        double local[16], inv[16];
        if (J->parent < 0) mimic_mat4_mul(local, R, J->bind_global);
        else if (!mimic_mat4_invert(inv, s->joints[J->parent].bind_global)) {
            r = mimic_fail(err, MIMIC_ERR_USAGE, "write_glb_skinned: joint '%s' has a singular bind matrix",
                           s->joints[J->parent].name);
            goto done;
        } else mimic_mat4_mul(local, inv, J->bind_global);
        cJSON *jn = cJSON_CreateObject();
        cJSON_AddItemToArray(nodes, jn);
        cJSON_AddStringToObject(jn, "name", J->name);
        float f[16];
        to_gltf(local, f);
        int identity = 1;
        for (int k = 0; k < 16; k++) identity &= f[k] == (k % 5 == 0 ? 1.0f : 0.0f);
        if (!identity) { /* the validator flags a default matrix */
            cJSON *mat = cJSON_AddArrayToObject(jn, "matrix");
            for (int k = 0; k < 16; k++) {
                char num[32];
                snprintf(num, sizeof num, "%.9g", (double)f[k]);
                cJSON_AddItemToArray(mat, cJSON_CreateRaw(num));
            }
        }
        cJSON_AddItemToArray(sj, cJSON_CreateNumber(1 + j));
        if (J->parent < 0) cJSON_AddItemToArray(sn, cJSON_CreateNumber(1 + j));
    }
    for (int j = 0; j < nj; j++) {
        cJSON *ch = NULL;
        for (int c = j + 1; c < nj; c++)
            if (s->joints[c].parent == j) {
                if (!ch) ch = cJSON_AddArrayToObject(cJSON_GetArrayItem(nodes, 1 + j), "children");
                cJSON_AddItemToArray(ch, cJSON_CreateNumber(1 + c));
            }
    }
    cJSON *buf = cJSON_CreateObject();
    cJSON_AddItemToArray(cJSON_AddArrayToObject(root, "buffers"), buf);
    cJSON_AddNumberToObject(buf, "byteLength", (double)d.len);
    json = cJSON_PrintUnformatted(root);
    if (!json) { r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory building the glTF JSON"); goto done; }
    r = mimic_glb_write_chunks(path, json, d.bin, d.len, err);
done:
    free(pos); free(wts); free(jts); free(idx); free(ibm); free(d.bin); free(json);
    cJSON_Delete(root);
    return r;
}
