/* Target variants for the evidence; see variants.h. */
#include "eval/variants.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "context/segment.h"
#include "geometry/normals.h"
#include "util/util.h"

mimic_result mimic_variant_inflate(mimic_character *c, double frac, mimic_error *err)
{
    mimic_mesh *m = &c->mesh;
    if (!m->ntri || !m->nwelded) return mimic_fail(err, MIMIC_ERR_INPUT, "inflate: the mesh has no triangles");
    double *n = mimic_calloc(3 * (size_t)m->nwelded, sizeof(double));
    if (!n) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    mimic_normal_sums(m->v, NULL, m->tri, m->ntri, m->weld, m->nwelded, n);
    double d = frac * mimic_height(m->v, m->nv, c->up);
    for (int i = 0; i < m->nv; i++) {
        const double *ni = n + 3 * (size_t)m->weld[i];
        double l = sqrt(ni[0] * ni[0] + ni[1] * ni[1] + ni[2] * ni[2]);
        if (!(l > 0)) continue;
        for (int k = 0; k < 3; k++) m->v[3 * (size_t)i + k] += d * ni[k] / l;
    }
    free(n);
    return MIMIC_OK;
}

void mimic_proportions_free(mimic_proportions *p)
{
    free(p->anchor);
    free(p->scale);
    free(p->order);
    free(p->tmp);
    memset(p, 0, sizeof *p);
}

static double dist3(const double *a, const double *b)
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) + (a[2] - b[2]) * (a[2] - b[2]));
}

/* Limb of a part: 0 none, 1..4 arm left/right, leg left/right. */
static int limb_of(int part)
{
    switch (part) {
    case MIMIC_PART_UPPER_ARM_L: case MIMIC_PART_FOREARM_L: case MIMIC_PART_HAND_L: return 1;
    case MIMIC_PART_UPPER_ARM_R: case MIMIC_PART_FOREARM_R: case MIMIC_PART_HAND_R: return 2;
    case MIMIC_PART_THIGH_L: case MIMIC_PART_SHIN_L: case MIMIC_PART_FOOT_L: return 3;
    case MIMIC_PART_THIGH_R: case MIMIC_PART_SHIN_R: case MIMIC_PART_FOOT_R: return 4;
    default: return 0;
    }
}

mimic_result mimic_proportions_init(mimic_proportions *p, const mimic_skeleton *s, mimic_up up,
                                    double legs, double arms, mimic_error *err)
{
    memset(p, 0, sizeof *p);
    int n = s->njoints;
    if (n <= 0) return mimic_fail(err, MIMIC_ERR_INPUT, "proportions: no skeleton");
    if (!(legs > 0) || !(arms > 0)) return mimic_fail(err, MIMIC_ERR_USAGE, "proportions: factors must be > 0");
    p->njoints = n;
    p->anchor = mimic_calloc((size_t)n, sizeof(int));
    p->scale = mimic_calloc((size_t)n, sizeof(double));
    p->order = mimic_calloc((size_t)n, sizeof(int));
    p->tmp = mimic_calloc(3 * (size_t)n, sizeof(double));
    int *part = mimic_calloc((size_t)n, sizeof(int)), *limb = mimic_calloc((size_t)n, sizeof(int));
    int *root = mimic_calloc(5, sizeof(int));
    unsigned char *chain = mimic_calloc((size_t)n, 1), *done = mimic_calloc((size_t)n, 1);
    mimic_result r = MIMIC_OK;
    if (!p->anchor || !p->scale || !p->order || !p->tmp || !part || !limb || !root || !chain || !done) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    mimic_joint_parts(s, up, 0, part);
    int nlimbs = 0;
    for (int L = 1; L <= 4; L++) {
        /* the limb's root: of its joints hanging off another part, the one nearest its parent */
        root[L] = -1;
        double best = INFINITY;
        for (int j = 0; j < n; j++) {
            int par = s->joints[j].parent;
            if (limb_of(part[j]) != L || par < 0 || limb_of(part[par]) == L) continue;
            double d = dist3(s->joints[j].pos, s->joints[par].pos);
            if (d < best) best = d, root[L] = j;
        }
        nlimbs += root[L] >= 0;
    }
    if (!nlimbs) {
        r = mimic_fail(err, MIMIC_ERR_INPUT, "proportions: no arm or leg recognised by joint names");
        goto done;
    }
    /* The limb's chain: its root and the limb joints below it through limb
     * parents (parents precede children). */
    for (int j = 0; j < n; j++) {
        limb[j] = limb_of(part[j]);
        int par = s->joints[j].parent;
        chain[j] = limb[j] && (root[limb[j]] == j || (par >= 0 && chain[par] && limb[par] == limb[j]));
    }
    for (int j = 0; j < n; j++) {
        int par = s->joints[j].parent, L = limb[j];
        double f = L == 1 || L == 2 ? arms : legs;
        p->anchor[j] = par;
        p->scale[j] = 1;
        if (!L || j == root[L]) continue;
        if (par >= 0 && limb[par] == L) {
            p->scale[j] = f;
            continue;
        }
        double best = INFINITY;
        int a = -1;
        for (int k = 0; k < n; k++)
            if (chain[k] && limb[k] == L && k != root[L]) {
                double d = dist3(s->joints[j].pos, s->joints[k].pos);
                if (d < best) best = d, a = k;
            }
        if (a >= 0) p->anchor[j] = a, p->scale[j] = f;
    }
    /* Anchors first: chain joints anchor to parents, other limb joints to
     * chain joints, so repeated passes finish within n. */
    int no = 0;
    for (int pass = 0; pass < n && no < n; pass++)
        for (int j = 0; j < n; j++)
            if (!done[j] && (p->anchor[j] < 0 || done[p->anchor[j]])) done[j] = 1, p->order[no++] = j;
    if (no < n) r = mimic_fail(err, MIMIC_ERR_INPUT, "proportions: cyclic joint anchors");
done:
    free(part);
    free(limb);
    free(root);
    free(chain);
    free(done);
    if (r) mimic_proportions_free(p);
    return r;
}

void mimic_proportions_globals(mimic_proportions *p, const double *G, double *out)
{
    memcpy(out, G, 16 * (size_t)p->njoints * sizeof(double));
    for (int o = 0; o < p->njoints; o++) {
        int j = p->order[o], a = p->anchor[j];
        double *q = p->tmp + 3 * j;
        for (int c = 0; c < 3; c++) {
            double pj = G[16 * j + 4 * c + 3];
            q[c] = a < 0 ? pj : p->tmp[3 * a + c] + p->scale[j] * (pj - G[16 * a + 4 * c + 3]);
            out[16 * j + 4 * c + 3] = q[c];
        }
    }
}

mimic_result mimic_proportions_apply(mimic_proportions *p, mimic_character *c, mimic_error *err)
{
    mimic_skeleton *s = &c->skel;
    mimic_mesh *m = &c->mesh;
    if (s->njoints != p->njoints || c->skin.nv != m->nv || !m->nv)
        return mimic_fail(err, MIMIC_ERR_INPUT, "proportions: the character is not rigged by this skeleton");
    int n = s->njoints;
    double *G = mimic_calloc(16 * (size_t)n, sizeof(double)), *Gn = mimic_calloc(16 * (size_t)n, sizeof(double));
    float *pos = mimic_calloc(3 * (size_t)m->nv, sizeof(float));
    int *rep = mimic_calloc((size_t)m->nwelded + 1, sizeof(int));
    if (!G || !Gn || !pos || !rep) {
        free(G), free(Gn), free(pos), free(rep);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int j = 0; j < n; j++) memcpy(G + 16 * j, s->joints[j].bind_global, 16 * sizeof(double));
    mimic_proportions_globals(p, G, Gn);
    /* the bind mesh skinned by the new bind globals with the original inverse binds */
    mimic_skin_positions(c, Gn, pos);
    for (int w = 0; w < m->nwelded; w++) rep[w] = -1;
    for (int i = 0; i < m->nv; i++)
        if (rep[m->weld[i]] < 0) rep[m->weld[i]] = i;
    for (int i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++) m->v[3 * (size_t)i + k] = pos[3 * (size_t)rep[m->weld[i]] + k];
    for (int j = 0; j < n; j++) {
        mimic_joint *J = &s->joints[j];
        memcpy(J->bind_global, Gn + 16 * j, 16 * sizeof(double));
        for (int k = 0; k < 3; k++) J->pos[k] = Gn[16 * j + 4 * k + 3];
        if (!mimic_mat4_invert(J->inv_bind, J->bind_global)) mimic_mat4_identity(J->inv_bind);
        /* rest_local such that global = global(parent) · pre · local */
        double base[16], inv[16];
        if (J->parent >= 0) mimic_mat4_mul(base, Gn + 16 * J->parent, J->pre);
        else memcpy(base, J->pre, sizeof base);
        if (mimic_mat4_invert(inv, base)) mimic_mat4_mul(J->rest_local, inv, J->bind_global);
    }
    free(G), free(Gn), free(pos), free(rep);
    return MIMIC_OK;
}
