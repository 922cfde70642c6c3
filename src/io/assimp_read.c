/* Reader for every format assimp knows (X, Collada, FBX, glTF…), through its
 * C API. We keep assimp's polygons and raw vertices (no triangulation, no
 * joining: mimic_mesh_finish does both our way) and build the skeleton from
 * the nodes that are bones and the animated nodes above them.
 *
 * Placement. A static mesh is moved by the global transform M of the node
 * that references it. A rigged vertex is placed where assimp's skinning puts
 * it in the bind pose, Σ w · B(j) · offset(j) · v (offset: mesh space to
 * bone space at bind; for Collada after M, see bone_offset). B(j) is the bone
 * node's global transform G(j) when the bones of each mesh agree on
 * G(j)·offset(j) (the file's nodes are its bind pose: the common value is M
 * for most exporters, the identity for X/BCN_Epileptic.X, whose mesh nodes
 * carry a -90° rotation the skin ignores), else M·offset(j)⁻¹ (a file saved
 * posed: Blender's FBX exporter writes the current pose into the nodes). With
 * inv_bind(j) = B(j)⁻¹ any pose G'(j) then gives G'·offset·v, assimp's own
 * result, and the rest mesh is Blender's (tests/interop/conformance.sh). */
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "io/assimp_read.h"
#include "io/ogre_skeleton.h"
#include "util/util.h"

/* assimp's aiMatrix4x4 is row-major with the translation in a4 b4 c4, the
 * same convention as ours. */
static void ai_mat(double out[16], const struct aiMatrix4x4 *m) {
    const ai_real e[16] = {m->a1, m->a2, m->a3, m->a4, m->b1, m->b2, m->b3, m->b4,
                           m->c1, m->c2, m->c3, m->c4, m->d1, m->d2, m->d3, m->d4};
    for (int i = 0; i < 16; i++) out[i] = e[i];
}

/* The scene's nodes flattened in depth-first preorder (parents first). */
typedef struct flat_node {
    const struct aiNode *node;
    int parent;          /* index in the flat list, -1 for the root */
    int joint;           /* joint index, -1 if not a bone */
    int near_joint;      /* nearest joint among strict ancestors, -1 if none */
    double local[16], global[16];
    double chain[16];    /* product of locals from below near_joint down to here */
} flat_node;

typedef struct bone_name {
    const char *name;
    int joint;
} bone_name;

static int bone_name_cmp(const void *a, const void *b) {
    return strcmp(((const bone_name *)a)->name, ((const bone_name *)b)->name);
}

static bone_name *bone_find(bone_name *names, size_t n, const char *name) {
    bone_name key = {name, 0};
    return bsearch(&key, names, n, sizeof *names, bone_name_cmp);
}

/* A mesh we keep: it has at least one polygon (points and lines are skipped). */
static int mesh_kept(const struct aiMesh *m) {
    for (unsigned f = 0; f < m->mNumFaces; f++)
        if (m->mFaces[f].mNumIndices >= 3) return 1;
    return 0;
}

static mimic_result flatten(const struct aiScene *sc, flat_node **out, int *nout, mimic_error *err) {
    size_t cap = 64, n = 0, sp = 0;
    flat_node *nodes = mimic_calloc(cap, sizeof *nodes);
    /* Explicit stack of (node, parent index): no recursion on hostile depths. */
    const struct aiNode **stack = mimic_calloc(cap, sizeof *stack);
    int *stack_parent = mimic_calloc(cap, sizeof *stack_parent);
    size_t stack_cap = cap;
    mimic_result r = MIMIC_OK;
    if (!nodes || !stack || !stack_parent) goto oom;
    stack[sp] = sc->mRootNode;
    stack_parent[sp++] = -1;
    while (sp > 0) {
        const struct aiNode *nd = stack[--sp];
        int par = stack_parent[sp];
        if (n >= MIMIC_MAX_COUNT) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "scene has too many nodes");
            goto done;
        }
        if (n == cap) {
            flat_node *t = mimic_realloc(nodes, cap * 2, sizeof *nodes);
            if (!t) goto oom;
            nodes = t;
            cap *= 2;
        }
        flat_node *fn = &nodes[n];
        memset(fn, 0, sizeof *fn);
        fn->node = nd;
        fn->parent = par;
        fn->joint = -1;
        fn->near_joint = -1;
        ai_mat(fn->local, &nd->mTransformation);
        if (!mimic_all_finite_d(fn->local, 16)) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "node '%s' has a non-finite transform",
                           nd->mName.data);
            goto done;
        }
        if (par < 0) memcpy(fn->global, fn->local, sizeof fn->global);
        else mimic_mat4_mul(fn->global, nodes[par].global, fn->local);
        if (sp + nd->mNumChildren > stack_cap) {
            size_t nc = (sp + nd->mNumChildren) * 2;
            const struct aiNode **t1 = mimic_realloc(stack, nc, sizeof *stack);
            if (t1) stack = t1;
            int *t2 = mimic_realloc(stack_parent, nc, sizeof *stack_parent);
            if (t2) stack_parent = t2;
            if (!t1 || !t2) goto oom;
            stack_cap = nc;
        }
        /* Pushed in reverse so that children come out in file order. */
        for (unsigned c = nd->mNumChildren; c-- > 0;) {
            stack[sp] = nd->mChildren[c];
            stack_parent[sp++] = (int)n;
        }
        n++;
    }
    *out = nodes;
    *nout = (int)n;
    nodes = NULL;
    goto done;
oom:
    r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory reading the scene graph");
done:
    free(nodes);
    free(stack);
    free(stack_parent);
    return r;
}

/* The global transform of the first node that references mesh i (a mesh
 * instanced by several nodes: the first placement); identity if none. */
static void mesh_placement(const flat_node *nodes, int nn, unsigned i, double M[16]) {
    mimic_mat4_identity(M);
    for (int n = 0; n < nn; n++) {
        const struct aiNode *nd = nodes[n].node;
        for (unsigned k = 0; k < nd->mNumMeshes; k++)
            if (nd->mMeshes[k] == i) {
                memcpy(M, nodes[n].global, sizeof(double) * 16);
                return;
            }
    }
}

static int name_cmp(const void *a, const void *b) {
    return strcmp(*(const char *const *)a, *(const char *const *)b);
}

/* 1 if a and b agree to 1e-4 of their largest element (at least 1). */
static int mat_agree(const double a[16], const double b[16]) {
    double big = 1, d = 0;
    for (int i = 0; i < 16; i++) {
        big = fmax(big, fabs(a[i]));
        d = fmax(d, fabs(a[i] - b[i]));
    }
    return d <= 1e-4 * big;
}

/* The matrix that takes a bone's mesh's vertices to the bone's space at bind
 * time: assimp's offset matrix, after the mesh node's placement for Collada.
 * Collada says a skin ignores the node that instances it; Blender's importer
 * (and exporter) place the mesh by that node first, which only differs when
 * the node is not the identity (an armature rotated or scaled 0.01 above its
 * mesh). The placement is taken in the file's frame: without the root node,
 * into which assimp folds <up_axis>. */
static void bone_offset(const struct aiBone *bo, const flat_node *nodes, const double M[16],
                        int collada, double off[16]) {
    ai_mat(off, &bo->mOffsetMatrix);
    double inv[16], P[16], t[16];
    if (!collada || !mimic_mat4_invert(inv, nodes[0].local)) return;
    mimic_mat4_mul(P, inv, M);
    mimic_mat4_mul(t, off, P);
    memcpy(off, t, sizeof t);
}

/* Bind pose of the bones of kept meshes. For each mesh, C = G(j)·offset(j)
 * (G: the bone node's global transform) is the matrix that takes the mesh's
 * vertices to the rest pose. When the bones of every mesh agree on it, the
 * nodes are the bind pose and bind_global(j) = G(j). When they do not, the
 * file was saved posed away from its bind pose (Blender's FBX exporter writes
 * the current pose into the nodes; the bind pose lives only in the offsets):
 * the mesh's rest is then where its node puts it, C = M, the bind pose of a
 * bone is M·offset(j)⁻¹ (from the first mesh that uses it), and a joint that
 * skins nothing keeps its node transform relative to its parent. Expects
 * bind_global to hold the nodes' global transforms, pre and rest_local the
 * nodes'. Sets *posed. */
static mimic_result bind_pose(const struct aiScene *sc, const flat_node *nodes, int nn,
                              bone_name *names, size_t nnames, int collada,
                              mimic_skeleton *skel, int *posed, mimic_error *err) {
    *posed = 0;
    for (unsigned i = 0; i < sc->mNumMeshes && !*posed; i++) {
        const struct aiMesh *m = sc->mMeshes[i];
        double C0[16], C[16], off[16], M[16];
        int have = 0;
        if (!mesh_kept(m)) continue;
        mesh_placement(nodes, nn, i, M);
        for (unsigned b = 0; b < m->mNumBones && !*posed; b++) {
            const struct aiBone *bo = m->mBones[b];
            if (bo->mNumWeights == 0) continue;
            bone_offset(bo, nodes, M, collada, off);
            mimic_mat4_mul(C, skel->joints[bone_find(names, nnames, bo->mName.data)->joint].bind_global, off);
            if (!mimic_all_finite_d(C, 16)) continue;   /* build_mesh reports it */
            if (!have) memcpy(C0, C, sizeof C0), have = 1;
            else if (!mat_agree(C0, C)) *posed = 1;
        }
    }
    if (!*posed) return MIMIC_OK;
    char *done = mimic_calloc((size_t)skel->njoints, 1);
    if (!done) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for joints");
    for (unsigned i = 0; i < sc->mNumMeshes; i++) {
        const struct aiMesh *m = sc->mMeshes[i];
        if (!mesh_kept(m)) continue;
        double M[16];
        mesh_placement(nodes, nn, i, M);
        for (unsigned b = 0; b < m->mNumBones; b++) {
            const struct aiBone *bo = m->mBones[b];
            int j = bone_find(names, nnames, bo->mName.data)->joint;
            double off[16], inv[16];
            bone_offset(bo, nodes, M, collada, off);
            if (done[j] || bo->mNumWeights == 0 || !mimic_mat4_invert(inv, off)) continue;
            mimic_mat4_mul(skel->joints[j].bind_global, M, inv);
            done[j] = 1;
        }
    }
    /* Joints that skin nothing follow their parent's bind pose. */
    for (int j = 0; j < skel->njoints; j++) {
        mimic_joint *jt = &skel->joints[j];
        double t[16];
        if (done[j]) continue;
        if (jt->parent >= 0) {
            mimic_mat4_mul(t, skel->joints[jt->parent].bind_global, jt->pre);
            mimic_mat4_mul(jt->bind_global, t, jt->rest_local);
        } else {
            mimic_mat4_mul(jt->bind_global, jt->pre, jt->rest_local);
        }
    }
    free(done);
    return MIMIC_OK;
}

/* Joints: the nodes named by a bone of a kept mesh and the animated nodes
 * above them (an animated armature object, a moving root: without them their
 * motion would be lost), in preorder. */
static mimic_result build_skeleton(const struct aiScene *sc, flat_node *nodes, int nn,
                                   int collada, bone_name **names_out, size_t *nnames_out,
                                   mimic_skeleton *skel, mimic_error *err) {
    size_t nb = 0, nch = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; i++)
        if (mesh_kept(sc->mMeshes[i])) nb += sc->mMeshes[i]->mNumBones;
    *names_out = NULL;
    *nnames_out = 0;
    if (nb == 0) return MIMIC_OK;
    if (nb > MIMIC_MAX_COUNT) return mimic_fail(err, MIMIC_ERR_INPUT, "scene has too many bones");
    for (unsigned a = 0; a < sc->mNumAnimations; a++) nch += sc->mAnimations[a]->mNumChannels;
    if (nch > MIMIC_MAX_COUNT) return mimic_fail(err, MIMIC_ERR_INPUT, "scene has too many channels");
    bone_name *names = mimic_calloc(nb + (size_t)nn, sizeof *names);
    const char **animated = mimic_calloc(nch + 1, sizeof *animated);
    char *below = mimic_calloc((size_t)nn, 1);   /* 1: a bone node is at or below */
    mimic_result r = MIMIC_OK;
    if (!names || !animated || !below) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for bones");
        goto done;
    }
    size_t k = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; i++) {
        const struct aiMesh *m = sc->mMeshes[i];
        if (!mesh_kept(m)) continue;
        for (unsigned b = 0; b < m->mNumBones; b++) {
            names[k].name = m->mBones[b]->mName.data;
            names[k++].joint = -1;
        }
    }
    qsort(names, nb, sizeof *names, bone_name_cmp);
    size_t u = 0;
    for (size_t i = 0; i < nb; i++)
        if (u == 0 || strcmp(names[u - 1].name, names[i].name) != 0) names[u++] = names[i];
    size_t nbones = u;
    for (int i = 0; i < nn; i++) {
        bone_name *bn = bone_find(names, nbones, nodes[i].node->mName.data);
        /* A name used by several nodes: the first in preorder, as assimp's FindNode. */
        if (bn && bn->joint < 0) {
            bn->joint = 0;
            nodes[i].joint = 0;
            below[i] = 1;
        }
    }
    for (size_t i = 0; i < nbones; i++)
        if (names[i].joint < 0) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "bone '%s' has no node in the scene",
                           names[i].name);
            goto done;
        }
    k = 0;
    for (unsigned a = 0; a < sc->mNumAnimations; a++)
        for (unsigned ch = 0; ch < sc->mAnimations[a]->mNumChannels; ch++)
            animated[k++] = sc->mAnimations[a]->mChannels[ch]->mNodeName.data;
    qsort(animated, nch, sizeof *animated, name_cmp);
    for (int i = nn; i-- > 1;)   /* parents precede children */
        if (below[i] && nodes[i].parent >= 0) below[nodes[i].parent] = 1;
    for (int i = 0; i < nn; i++) {
        const char *nm = nodes[i].node->mName.data;
        if (nodes[i].joint < 0 && below[i] && nch &&
            bsearch(&nm, animated, nch, sizeof *animated, name_cmp) &&
            !bone_find(names, nbones, nm)) {
            nodes[i].joint = 0;
            names[u].name = nm;
            names[u++].joint = 0;
        }
    }
    qsort(names, u, sizeof *names, bone_name_cmp);
    size_t w = 0;   /* promoted nodes sharing a name: the first keeps it */
    for (size_t i = 0; i < u; i++)
        if (w == 0 || strcmp(names[w - 1].name, names[i].name) != 0) names[w++] = names[i];
    u = w;
    *names_out = names;
    *nnames_out = u;
    names = NULL;

    int nj = 0;
    for (int i = 0; i < nn; i++)
        if (nodes[i].joint >= 0) nodes[i].joint = nj++;
    for (size_t i = 0; i < u; i++) (*names_out)[i].joint = -1;
    /* A name's channels drive its first node in preorder. */
    for (int i = 0; i < nn; i++) {
        if (nodes[i].joint < 0) continue;
        bone_name *bn = bone_find(*names_out, u, nodes[i].node->mName.data);
        if (bn && bn->joint < 0) bn->joint = nodes[i].joint;
    }
    skel->joints = mimic_calloc((size_t)nj, sizeof *skel->joints);
    if (!skel->joints) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for joints");
        goto done;
    }
    skel->njoints = nj;
    for (int i = 0; i < nn; i++) {
        flat_node *fn = &nodes[i];
        int p = fn->parent;
        if (p >= 0) fn->near_joint = nodes[p].joint >= 0 ? nodes[p].joint : nodes[p].near_joint;
        if (p < 0 || nodes[p].joint >= 0) memcpy(fn->chain, fn->local, sizeof fn->chain);
        else mimic_mat4_mul(fn->chain, nodes[p].chain, fn->local);
        if (fn->joint < 0) continue;
        mimic_joint *j = &skel->joints[fn->joint];
        mimic_set_name(j->name, fn->node->mName.data, fn->node->mName.length);
        j->parent = fn->near_joint;
        /* pre: the non-joint nodes between the parent joint (or the scene
         * root, inclusive) and this joint. */
        if (p < 0 || nodes[p].joint >= 0) mimic_mat4_identity(j->pre);
        else memcpy(j->pre, nodes[p].chain, sizeof j->pre);
        memcpy(j->rest_local, fn->local, sizeof j->rest_local);
        memcpy(j->bind_global, fn->global, sizeof j->bind_global);
    }
    int posed;
    r = bind_pose(sc, nodes, nn, *names_out, u, collada, skel, &posed, err);
    for (int i = 0; r == MIMIC_OK && i < nj; i++) {
        mimic_joint *j = &skel->joints[i];
        if (!mimic_mat4_invert(j->inv_bind, j->bind_global)) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "bone '%s' has a singular transform", j->name);
            break;
        }
        j->pos[0] = j->bind_global[3];
        j->pos[1] = j->bind_global[7];
        j->pos[2] = j->bind_global[11];
        /* Posed files: rest_local is the bind pose's, so that the rest pose
         * is the bind pose (global = global(parent) · pre · local). */
        double base[16], inv[16];
        if (!posed) continue;
        if (j->parent >= 0) mimic_mat4_mul(base, skel->joints[j->parent].bind_global, j->pre);
        else memcpy(base, j->pre, sizeof base);
        if (mimic_mat4_invert(inv, base)) mimic_mat4_mul(j->rest_local, inv, j->bind_global);
    }
done:
    free(names);
    free(animated);
    free(below);
    return r;
}

/* Mesh, skin and placement (see the top of the file). */
static mimic_result build_mesh(const struct aiScene *sc, const flat_node *nodes, int nn,
                               bone_name *names, size_t nnames, int collada,
                               mimic_character *c, mimic_error *err) {
    size_t nv = 0, npoly = 0, nidx = 0, nsub = 0, ninf = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; i++) {
        const struct aiMesh *m = sc->mMeshes[i];
        if (!mesh_kept(m)) continue;
        nsub++;
        nv += m->mNumVertices;
        for (unsigned f = 0; f < m->mNumFaces; f++)
            if (m->mFaces[f].mNumIndices >= 3) {
                npoly++;
                nidx += m->mFaces[f].mNumIndices;
            }
        for (unsigned b = 0; b < m->mNumBones; b++) ninf += m->mBones[b]->mNumWeights;
        if (nv > MIMIC_MAX_COUNT || nidx > MIMIC_MAX_COUNT || ninf > MIMIC_MAX_COUNT)
            return mimic_fail(err, MIMIC_ERR_INPUT, "scene is too large");
    }
    if (nsub == 0) return mimic_fail(err, MIMIC_ERR_INPUT, "file has no polygon mesh");
    mimic_mesh *me = &c->mesh;
    me->v = mimic_calloc(nv * 3, sizeof *me->v);
    me->poly_start = mimic_calloc(npoly + 1, sizeof *me->poly_start);
    me->poly_idx = mimic_calloc(nidx, sizeof *me->poly_idx);
    me->sub = mimic_calloc(nsub, sizeof *me->sub);
    int rigged = c->skel.njoints > 0;
    int *cnt = rigged ? mimic_calloc(nv + 1, sizeof *cnt) : NULL;
    double *wsum = rigged ? mimic_calloc(nv, sizeof *wsum) : NULL;
    double (*K)[16] = NULL;
    if (!me->v || !me->poly_start || !me->poly_idx || !me->sub || (rigged && (!cnt || !wsum)))
        goto oom;
    me->nv = (int)nv;
    me->npoly = (int)npoly;
    me->nsub = (int)nsub;
    if (rigged) {
        c->skin.start = mimic_calloc(nv + 1, sizeof *c->skin.start);
        c->skin.joint = mimic_calloc(ninf, sizeof *c->skin.joint);
        c->skin.weight = mimic_calloc(ninf, sizeof *c->skin.weight);
        if (!c->skin.start || !c->skin.joint || !c->skin.weight) goto oom;
        c->skin.nv = (int)nv;
    }
    /* First pass: influences per vertex (positive finite weights only). */
    size_t v0 = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; i++) {
        const struct aiMesh *m = sc->mMeshes[i];
        if (!mesh_kept(m)) continue;
        for (unsigned b = 0; rigged && b < m->mNumBones; b++) {
            const struct aiBone *bo = m->mBones[b];
            for (unsigned w = 0; w < bo->mNumWeights; w++) {
                unsigned vid = bo->mWeights[w].mVertexId;
                double wt = bo->mWeights[w].mWeight;
                if (vid >= m->mNumVertices)
                    return mimic_fail(err, MIMIC_ERR_INPUT, "bone '%s' weights vertex %u of %u",
                                      bo->mName.data, vid, m->mNumVertices);
                if (!(wt > 0) || !isfinite(wt)) continue;
                cnt[v0 + vid]++;
                wsum[v0 + vid] += wt;
            }
        }
        v0 += m->mNumVertices;
    }
    if (rigged) {
        int s = 0;
        for (size_t i = 0; i < nv; i++) {
            c->skin.start[i] = s;
            s += cnt[i];
            cnt[i] = c->skin.start[i];   /* now the fill cursor */
        }
        c->skin.start[nv] = s;
    }
    /* Second pass: positions, polygons, weights. */
    size_t isub = 0, ip = 0, ii = 0;
    v0 = 0;
    for (unsigned i = 0; i < sc->mNumMeshes; i++) {
        const struct aiMesh *m = sc->mMeshes[i];
        if (!mesh_kept(m)) continue;
        double M[16];
        mesh_placement(nodes, nn, i, M);
        mimic_submesh *sub = &me->sub[isub++];
        if (m->mName.length > 0) mimic_set_name(sub->name, m->mName.data, m->mName.length);
        else snprintf(sub->name, sizeof sub->name, "mesh%u", i);
        sub->first_vertex = (int)v0;
        sub->vertex_count = (int)m->mNumVertices;
        sub->first_poly = (int)ip;
        for (unsigned f = 0; f < m->mNumFaces; f++) {
            const struct aiFace *fa = &m->mFaces[f];
            if (fa->mNumIndices < 3) continue;
            me->poly_start[ip++] = (int)ii;
            for (unsigned k = 0; k < fa->mNumIndices; k++) {
                if (fa->mIndices[k] >= m->mNumVertices)
                    return mimic_fail(err, MIMIC_ERR_INPUT, "mesh '%s' face %u uses vertex %u of %u",
                                      sub->name, f, fa->mIndices[k], m->mNumVertices);
                me->poly_idx[ii++] = (int)(v0 + fa->mIndices[k]);
            }
        }
        sub->poly_count = (int)ip - sub->first_poly;
        double *out = me->v + 3 * v0;
        for (unsigned k = 0; k < m->mNumVertices; k++) {
            double p[3] = {m->mVertices[k].x, m->mVertices[k].y, m->mVertices[k].z};
            if (!mimic_all_finite_d(p, 3))
                return mimic_fail(err, MIMIC_ERR_INPUT, "mesh '%s' vertex %u is not finite",
                                  sub->name, k);
            /* Unweighted vertices stay where the node puts them. */
            if (!rigged || wsum[v0 + k] <= 0) mimic_mat4_apply(M, p, out + 3 * k);
        }
        free(K);
        K = mimic_calloc(m->mNumBones, sizeof *K);
        if (!K) goto oom;
        for (unsigned b = 0; rigged && b < m->mNumBones; b++) {
            const struct aiBone *bo = m->mBones[b];
            int j = bone_find(names, nnames, bo->mName.data)->joint;
            double off[16];
            bone_offset(bo, nodes, M, collada, off);
            if (!mimic_all_finite_d(off, 16))
                return mimic_fail(err, MIMIC_ERR_INPUT, "bone '%s' has a non-finite offset matrix",
                                  bo->mName.data);
            mimic_mat4_mul(K[b], c->skel.joints[j].bind_global, off);
            for (unsigned w = 0; w < bo->mNumWeights; w++) {
                size_t vid = v0 + bo->mWeights[w].mVertexId;
                double wt = bo->mWeights[w].mWeight;
                if (!(wt > 0) || !isfinite(wt)) continue;
                double p[3] = {m->mVertices[vid - v0].x, m->mVertices[vid - v0].y,
                               m->mVertices[vid - v0].z}, q[3];
                mimic_mat4_apply(K[b], p, q);
                double a = wt / wsum[vid];
                for (int d = 0; d < 3; d++) me->v[3 * vid + d] += a * q[d];
                c->skin.joint[cnt[vid]] = j;
                c->skin.weight[cnt[vid]++] = (float)a;
            }
        }
        v0 += m->mNumVertices;
    }
    me->poly_start[npoly] = (int)ii;
    if (!mimic_all_finite_d(me->v, nv * 3))
        return mimic_fail(err, MIMIC_ERR_INPUT, "placed vertices are not finite");
    free(K);
    free(cnt);
    free(wsum);
    return MIMIC_OK;
oom:
    free(K);
    free(cnt);
    free(wsum);
    return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for the mesh");
}

/* Key times of one channel in seconds: `keys` is the assimp key array (nk
 * entries of `stride` bytes, an mTime double at `tofs`). */
static mimic_result copy_times(double **t, int *n, const void *keys, unsigned nk, size_t stride,
                               size_t tofs, double ticks, const char *node, mimic_error *err) {
    if (nk == 0) return MIMIC_OK;
    *t = mimic_calloc(nk, sizeof **t);
    if (!*t) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for keys");
    *n = (int)nk;
    for (unsigned k = 0; k < nk; k++) {
        double v;
        memcpy(&v, (const unsigned char *)keys + k * stride + tofs, sizeof v);
        v /= ticks;
        if (!isfinite(v) || (k > 0 && v < (*t)[k - 1]))
            return mimic_fail(err, MIMIC_ERR_INPUT, "channel '%s' key times are not increasing",
                              node);
        (*t)[k] = v;
    }
    return MIMIC_OK;
}

static mimic_result build_clips(const struct aiScene *sc, bone_name *names, size_t nnames,
                                int gltf, mimic_character *c, mimic_error *err) {
    if (sc->mNumAnimations == 0 || c->skel.njoints == 0) return MIMIC_OK;
    c->clips = mimic_calloc(sc->mNumAnimations, sizeof *c->clips);
    if (!c->clips) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for clips");
    for (unsigned a = 0; a < sc->mNumAnimations; a++) {
        const struct aiAnimation *an = sc->mAnimations[a];
        mimic_clip *cl = &c->clips[c->nclips++];
        /* assimp: 0 ticks per second means "not specified"; its viewers use 25. */
        double ticks = an->mTicksPerSecond > 0 ? an->mTicksPerSecond : 25.0;
        if (an->mName.length > 0) mimic_set_name(cl->name, an->mName.data, an->mName.length);
        else snprintf(cl->name, sizeof cl->name, "clip%u", a);
        cl->duration = an->mDuration / ticks;
        if (!isfinite(ticks) || !(cl->duration >= 0) || !isfinite(cl->duration))
            return mimic_fail(err, MIMIC_ERR_INPUT, "animation '%s' has duration %g / %g ticks",
                              cl->name, an->mDuration, ticks);
        cl->tracks = mimic_calloc(an->mNumChannels, sizeof *cl->tracks);
        if (!cl->tracks) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for tracks");
        double dt_min = INFINITY;
        for (unsigned ch = 0; ch < an->mNumChannels; ch++) {
            const struct aiNodeAnim *na = an->mChannels[ch];
            bone_name *bn = bone_find(names, nnames, na->mNodeName.data);
            /* Channels of non-joint nodes would need those nodes as joints;
             * they are fixed at their rest transform (in `pre`). */
            if (!bn) continue;
            mimic_track *t = &cl->tracks[cl->ntracks++];
            t->joint = bn->joint;
            const char *nm = na->mNodeName.data;
            mimic_result r;
            if ((r = copy_times(&t->pos_t, &t->npos, na->mPositionKeys, na->mNumPositionKeys,
                                sizeof(struct aiVectorKey), offsetof(struct aiVectorKey, mTime),
                                ticks, nm, err)) != MIMIC_OK ||
                (r = copy_times(&t->rot_t, &t->nrot, na->mRotationKeys, na->mNumRotationKeys,
                                sizeof(struct aiQuatKey), offsetof(struct aiQuatKey, mTime),
                                ticks, nm, err)) != MIMIC_OK ||
                (r = copy_times(&t->scale_t, &t->nscale, na->mScalingKeys, na->mNumScalingKeys,
                                sizeof(struct aiVectorKey), offsetof(struct aiVectorKey, mTime),
                                ticks, nm, err)) != MIMIC_OK)
                return r;
            t->pos = mimic_calloc((size_t)t->npos * 3, sizeof *t->pos);
            t->rot = mimic_calloc((size_t)t->nrot * 4, sizeof *t->rot);
            t->scale = mimic_calloc((size_t)t->nscale * 3, sizeof *t->scale);
            if (!t->pos || !t->rot || !t->scale)
                return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for keys");
            for (int k = 0; k < t->npos; k++) {
                const struct aiVector3D *v = &na->mPositionKeys[k].mValue;
                t->pos[3 * k] = v->x, t->pos[3 * k + 1] = v->y, t->pos[3 * k + 2] = v->z;
            }
            for (int k = 0; k < t->nscale; k++) {
                const struct aiVector3D *v = &na->mScalingKeys[k].mValue;
                t->scale[3 * k] = v->x, t->scale[3 * k + 1] = v->y, t->scale[3 * k + 2] = v->z;
            }
            for (int k = 0; k < t->nrot; k++) {
                const struct aiQuaternion *q = &na->mRotationKeys[k].mValue;
                double n = sqrt((double)q->x * q->x + (double)q->y * q->y +
                                (double)q->z * q->z + (double)q->w * q->w);
                if (!(n > 1e-12) || !isfinite(n))
                    return mimic_fail(err, MIMIC_ERR_INPUT, "channel '%s' has a zero rotation", nm);
                t->rot[4 * k] = (float)(q->x / n), t->rot[4 * k + 1] = (float)(q->y / n);
                t->rot[4 * k + 2] = (float)(q->z / n), t->rot[4 * k + 3] = (float)(q->w / n);
            }
            if (!mimic_all_finite_f(t->pos, (size_t)t->npos * 3) ||
                !mimic_all_finite_f(t->scale, (size_t)t->nscale * 3))
                return mimic_fail(err, MIMIC_ERR_INPUT, "channel '%s' has non-finite keys", nm);
            const double *ts[3] = {t->pos_t, t->rot_t, t->scale_t};
            const int ns[3] = {t->npos, t->nrot, t->nscale};
            for (int s = 0; s < 3; s++)
                for (int k = 1; k < ns[s]; k++)
                    if (ts[s][k] > ts[s][k - 1] && ts[s][k] - ts[s][k - 1] < dt_min)
                        dt_min = ts[s][k] - ts[s][k - 1];
        }
        /* The clip starts at its first key, as in Blender (Blender's glTF
         * and Collada exporters put frame 1 at 1/fps). Channels of one key
         * are constant (assimp's glTF loader adds them at time 0 for the
         * paths a node does not animate) and do not count. */
        double t0 = INFINITY;
        for (int k = 0; k < cl->ntracks; k++) {
            mimic_track *t = &cl->tracks[k];
            if (t->npos > 1) t0 = fmin(t0, t->pos_t[0]);
            if (t->nrot > 1) t0 = fmin(t0, t->rot_t[0]);
            if (t->nscale > 1) t0 = fmin(t0, t->scale_t[0]);
        }
        if (isfinite(t0) && t0 > 0) {
            for (int k = 0; k < cl->ntracks; k++) {
                mimic_track *t = &cl->tracks[k];
                for (int i = 0; i < t->npos; i++) t->pos_t[i] -= t0;
                for (int i = 0; i < t->nrot; i++) t->rot_t[i] -= t0;
                for (int i = 0; i < t->nscale; i++) t->scale_t[i] -= t0;
            }
            cl->duration = fmax(0, cl->duration - t0);
        }
        /* Native rate: glTF stores none (0: the caller's, by default 30, so
         * that motion between sparse keys is kept); otherwise the densest
         * key spacing, when it is a plausible frame rate, else 30. */
        double fps = isfinite(dt_min) ? round(1.0 / dt_min) : MIMIC_DEFAULT_FPS;
        cl->fps = gltf ? 0 : fps >= 1 && fps <= 240 ? fps : MIMIC_DEFAULT_FPS;
        /* glTF asks for slerp; Blender 3.4 blends quaternion components
         * (1.1e-3 of the height apart on simple_skin, whose keys are 0.5 s
         * apart): we play it as Blender does. */
        cl->nlerp = gltf;
        double fr = round(cl->duration * (cl->fps > 0 ? cl->fps : MIMIC_DEFAULT_FPS)) + 1;
        if (fr > MIMIC_MAX_COUNT)
            return mimic_fail(err, MIMIC_ERR_INPUT, "animation '%s' is too long", cl->name);
        cl->frames = (int)fr;
    }
    return MIMIC_OK;
}

/* An int32 entry of the scene metadata; 0 if absent. */
static int meta_int(const struct aiMetadata *md, const char *key, int32_t *out) {
    for (unsigned i = 0; md && i < md->mNumProperties; i++)
        if (!strcmp(md->mKeys[i].data, key) && md->mValues[i].mType == AI_INT32 &&
            md->mValues[i].mData) {
            memcpy(out, md->mValues[i].mData, sizeof *out);
            return 1;
        }
    return 0;
}

/* Up axis from the scene metadata ("UpAxis": 0 x, 1 y, 2 z, "UpAxisSign"
 * ±1; FBX, glTF…), else from formats whose loaders convert to y-up
 * (Collada, glTF). */
static void scene_up(const struct aiScene *sc, const char *path, mimic_character *c) {
    int32_t axis, sign = 1;
    if (meta_int(sc->mMetaData, "UpAxis", &axis)) {
        meta_int(sc->mMetaData, "UpAxisSign", &sign);
        if (axis >= 0 && axis <= 2 && (sign == 1 || sign == -1)) {
            c->up = mimic_up_make(axis, sign);
            c->up_from_format = 1;
        }
        return;
    }
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    /* assimp's Collada loader folds <up_axis> into the root node; glTF is y-up. */
    if (!strcmp(ext, "dae") || !strcmp(ext, "zae") || !strcmp(ext, "gltf") || !strcmp(ext, "glb")) {
        c->up = MIMIC_UP_Y;
        c->up_from_format = 1;
    }
}

/* 1 if the file is OFF by name or by its first keyword (OFF, COFF, NOFF,
 * STOFF…). assimp's OFF loader allocates whatever vertex count the header
 * claims (invalid/OutOfMemory.off: 16 GB and 100 s), so OFF stays with
 * mimic_read_off. */
static int is_off(const char *path) {
    char ext[16], head[16] = {0};
    if (!strcmp(mimic_path_ext(path, ext, sizeof ext), "off")) return 1;
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    size_t n = fread(head, 1, sizeof head - 1, f);
    fclose(f);
    size_t i = 0, k;
    while (i < n && (head[i] == ' ' || head[i] == '\t' || head[i] == '\r' || head[i] == '\n')) i++;
    for (k = i; k < n && head[k] > ' '; k++) {}
    return k - i >= 3 && k - i <= 6 && !memcmp(head + k - 3, "OFF", 3);
}

/* A copy of a Collada document without the blanks that open an element's
 * text: assimp 5.2 refuses "<color>  0.0 …" and runs out of memory on
 * "<bind_shape_matrix> 1.0 …" (library_animation_clips.dae of
 * assimp-testmodels, written by Godot's Blender exporter). NULL when out of
 * memory. */
static char *collada_trimmed(const unsigned char *x, size_t n, size_t *len) {
    char *o = malloc(n ? n : 1);
    size_t k = 0;
    if (!o) return NULL;
    for (size_t i = 0; i < n;) {
        o[k++] = (char)x[i++];
        if (x[i - 1] != '>') continue;
        size_t j = i;
        while (j < n && (x[j] == ' ' || x[j] == '\t' || x[j] == '\r' || x[j] == '\n')) j++;
        if (j < n && x[j] != '<') i = j;
    }
    *len = k;
    return o;
}

/* assimp 5.2 names the clips of <library_animation_clips> combinedAnim_K, in
 * document order: they get the file's names (the name attribute, else the
 * id). */
static void collada_clip_names(const unsigned char *x, size_t n, mimic_character *c) {
    static const char tag[] = "<animation_clip";
    const size_t tl = sizeof tag - 1;
    int k = 0;
    for (size_t i = 0; i + tl < n; i++) {
        if (memcmp(x + i, tag, tl) || !strchr(" \t\r\n", x[i + tl])) continue;
        size_t e = i;
        while (e < n && x[e] != '>') e++;
        const char *attr[2] = {" name=\"", " id=\""};
        for (int a = 0; a < 2; a++) {
            size_t al = strlen(attr[a]), v = 0, q;
            for (size_t j = i; j + al < e && !v; j++)
                if (!memcmp(x + j, attr[a], al)) v = j + al;
            for (q = v; v && q < e && x[q] != '"'; q++) {}
            if (!v || q >= e || q == v) continue;
            char want[32];
            snprintf(want, sizeof want, "combinedAnim_%d", k);
            for (int ci = 0; ci < c->nclips; ci++)
                if (!strcmp(c->clips[ci].name, want))
                    mimic_set_name(c->clips[ci].name, (const char *)x + v, q - v);
            break;
        }
        k++;
        i = e;
    }
}

/* assimp 5.2's Ogre skeleton reader prints "Skeleton is not a valid root"
 * to stdout on every file, which would corrupt `mimic info --json`; its
 * stdout goes to /dev/null for the import. */
static const struct aiScene *import_ogre_quietly(const char *path) {
    fflush(stdout);
    int saved = dup(STDOUT_FILENO);
    FILE *null = fopen("/dev/null", "w");
    if (saved >= 0 && null) dup2(fileno(null), STDOUT_FILENO);
    const struct aiScene *sc = aiImportFile(path, aiProcess_ValidateDataStructure);
    fflush(stdout);
    if (saved >= 0) {
        dup2(saved, STDOUT_FILENO);
        close(saved);
    }
    if (null) fclose(null);
    return sc;
}

mimic_result mimic_read_assimp_direct(const char *path, mimic_character *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (is_off(path))
        return mimic_fail(err, MIMIC_ERR_INPUT,
                          "OFF files are read by mimic's own OFF reader, not through assimp");
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    int gltf = !strcmp(ext, "gltf") || !strcmp(ext, "glb");
    int collada = !strcmp(ext, "dae") || !strcmp(ext, "zae");
    int ogre = mimic_ogre_path(path);
    const struct aiScene *sc = ogre ? import_ogre_quietly(path)
                                    : aiImportFile(path, aiProcess_ValidateDataStructure);
    /* Collada text: its clip names, and a second try on a trimmed copy. */
    unsigned char *xml = NULL;
    size_t xlen = 0;
    mimic_error ignored;
    if (!strcmp(ext, "dae") && mimic_read_file(path, (size_t)1 << 30, 0, &xml, &xlen, &ignored))
        xml = NULL;
    char line[256];
    size_t n = 0;
    if (!sc) {
        /* One line: assimp's message up to its first newline. */
        const char *e = aiGetErrorString();
        for (; e && e[n] && e[n] != '\n' && e[n] != '\r' && n + 1 < sizeof line; n++) line[n] = e[n];
    }
    line[n] = 0;
    if (!sc && xml) {
        /* Through a file: assimp 5.2's Collada loader crashes on some
         * documents read from memory that it refuses cleanly from a file. */
        size_t tn;
        char *trimmed = collada_trimmed(xml, xlen, &tn);
        const char *tmpdir = getenv("TMPDIR");
        char tmp[4096];
        snprintf(tmp, sizeof tmp, "%s/mimic-dae-XXXXXX.dae", tmpdir && *tmpdir ? tmpdir : "/tmp");
        int fd = trimmed && (tn != xlen || memcmp(trimmed, xml, xlen)) ? mkstemps(tmp, 4) : -1;
        if (fd >= 0) {
            FILE *f = fdopen(fd, "wb");
            int ok = f && fwrite(trimmed, 1, tn, f) == tn;
            if (f ? fclose(f) != 0 : close(fd) != 0) ok = 0;
            if (ok) sc = aiImportFile(tmp, aiProcess_ValidateDataStructure);
            unlink(tmp);
        }
        free(trimmed);
    }
    if (!sc) {
        free(xml);
        return mimic_fail(err, MIMIC_ERR_INPUT, "assimp: %s", n ? line : "cannot read the file");
    }
    flat_node *nodes = NULL;
    int nn = 0;
    bone_name *names = NULL;
    size_t nnames = 0;
    mimic_result r = MIMIC_OK;
    if (!sc->mRootNode) r = mimic_fail(err, MIMIC_ERR_INPUT, "scene has no root node");
    if (r == MIMIC_OK) r = flatten(sc, &nodes, &nn, err);
    if (r == MIMIC_OK) r = build_skeleton(sc, nodes, nn, collada, &names, &nnames, &out->skel, err);
    if (r == MIMIC_OK) r = build_mesh(sc, nodes, nn, names, nnames, collada, out, err);
    if (r == MIMIC_OK) r = build_clips(sc, names, nnames, gltf, out, err);
    if (r == MIMIC_OK && xml) collada_clip_names(xml, xlen, out);
    if (r == MIMIC_OK && ogre) mimic_ogre_fix_tracks(out);
    free(xml);
    if (r == MIMIC_OK) r = mimic_mesh_finish(&out->mesh, err);
    if (r == MIMIC_OK) scene_up(sc, path, out);
    free(nodes);
    free(names);
    aiReleaseImport(sc);
    if (r != MIMIC_OK) mimic_character_free(out);
    return r;
}
