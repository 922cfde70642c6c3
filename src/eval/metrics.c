/* Measurements of retargeted animations; definitions in metrics.h. */
#include "eval/metrics.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "geometry/bvh.h"
#include "geometry/grid.h"
#include "geometry/polar.h"
#include "geometry/union_find.h"
#include "geometry/winding_number.h"
#include "util/util.h"

void mimic_eval_body_free(mimic_eval_body *b)
{
    free(b->rep);
    free(b->part);
    for (int p = 0; p < MIMIC_PART_COUNT; p++) {
        free(b->far_tri[p]);
        free(b->part_verts[p]);
    }
    free(b->tri_comp);
    free(b->rest_volume);
    free(b->scratch);
    memset(b, 0, sizeof *b);
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* Closed components: union-find over welded vertices through triangles, then
 * a component is closed when each of its undirected welded edges appears
 * exactly twice. */
static mimic_result closed_components(mimic_eval_body *b, mimic_error *err)
{
    const mimic_mesh *m = b->mesh;
    int nt = m->ntri;
    int *up = mimic_calloc((size_t)b->nw, sizeof(int));
    uint64_t *edges = mimic_calloc(3 * (size_t)nt + 1, sizeof(uint64_t));
    int *comp_id = mimic_calloc((size_t)b->nw, sizeof(int));
    unsigned char *open = mimic_calloc((size_t)b->nw, 1);
    b->tri_comp = mimic_calloc((size_t)nt + 1, sizeof(int));
    if (!up || !edges || !comp_id || !open || !b->tri_comp) {
        free(up), free(edges), free(comp_id), free(open);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    mimic_uf_init(up, b->nw);
    for (int t = 0; t < nt; t++)
        for (int k = 0; k < 3; k++) {
            int a = m->weld[m->tri[3 * t + k]], c = m->weld[m->tri[3 * t + (k + 1) % 3]];
            int ra = mimic_uf_find(up, a), rc = mimic_uf_find(up, c);
            if (ra != rc) up[ra] = rc;
            uint64_t lo = (uint64_t)(a < c ? a : c), hi = (uint64_t)(a < c ? c : a);
            edges[3 * t + k] = lo << 32 | hi;
        }
    qsort(edges, 3 * (size_t)nt, sizeof *edges, cmp_u64);
    for (size_t i = 0; i < 3 * (size_t)nt;) {
        size_t j = i;
        while (j < 3 * (size_t)nt && edges[j] == edges[i]) j++;
        if (j - i != 2) open[mimic_uf_find(up, (int)(edges[i] >> 32))] = 1;
        i = j;
    }
    for (int i = 0; i < b->nw; i++) comp_id[i] = -1;
    b->ncomp = 0;
    for (int t = 0; t < nt; t++) {
        int r = mimic_uf_find(up, m->weld[m->tri[3 * t]]);
        if (open[r]) {
            b->tri_comp[t] = -1;
            continue;
        }
        if (comp_id[r] < 0) comp_id[r] = b->ncomp++;
        b->tri_comp[t] = comp_id[r];
    }
    free(up), free(edges), free(comp_id), free(open);
    b->rest_volume = mimic_calloc((size_t)b->ncomp + 1, sizeof(double));
    if (!b->rest_volume) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    return MIMIC_OK;
}

/* Signed volumes of the closed components of positions v (nv×3 double). */
static void volumes(const mimic_eval_body *b, const double *v, double *vol)
{
    const mimic_mesh *m = b->mesh;
    memset(vol, 0, (size_t)b->ncomp * sizeof(double));
    for (int t = 0; t < m->ntri; t++) {
        int c = b->tri_comp[t];
        if (c < 0) continue;
        const double *p = v + 3 * m->tri[3 * t], *q = v + 3 * m->tri[3 * t + 1],
                     *r = v + 3 * m->tri[3 * t + 2];
        vol[c] += (p[0] * (q[1] * r[2] - q[2] * r[1]) - p[1] * (q[0] * r[2] - q[2] * r[0]) +
                   p[2] * (q[0] * r[1] - q[1] * r[0])) / 6;
    }
}

mimic_result mimic_eval_body_init(mimic_eval_body *b, const mimic_mesh *m, const mimic_parts *p,
                                  const unsigned char *adj, double h, mimic_error *err)
{
    memset(b, 0, sizeof *b);
    if (!(h > 0)) return mimic_fail(err, MIMIC_ERR_USAGE, "the height must be positive");
    if (p->nv != m->nv) return mimic_fail(err, MIMIC_ERR_USAGE, "parts of another mesh");
    b->mesh = m;
    b->nw = m->nwelded;
    b->height = h;
    memcpy(b->adj, adj, sizeof b->adj);
    b->rep = mimic_calloc((size_t)b->nw + 1, sizeof(int));
    b->part = mimic_calloc((size_t)b->nw + 1, sizeof(int));
    b->scratch = mimic_calloc(3 * (size_t)m->nv + 1, sizeof(double));
    int *tri_part = mimic_calloc((size_t)m->ntri + 1, sizeof(int));
    if (!b->rep || !b->part || !b->scratch || !tri_part) goto oom;
    for (int i = 0; i < b->nw; i++) b->rep[i] = -1;
    for (int i = m->nv - 1; i >= 0; i--) {
        b->rep[m->weld[i]] = i;
        b->part[m->weld[i]] = p->vertex_part[i];
    }
    for (int i = 0; i < b->nw; i++) {
        int q = b->part[i];
        if (q < 0 || q >= MIMIC_PART_COUNT) q = b->part[i] = MIMIC_PART_TORSO;
        b->npv[q]++;
    }
    for (int t = 0; t < m->ntri; t++) {
        int a = b->part[m->weld[m->tri[3 * t]]], c = b->part[m->weld[m->tri[3 * t + 1]]],
            d = b->part[m->weld[m->tri[3 * t + 2]]];
        tri_part[t] = (c == d && a != c) ? c : a;
    }
    for (int q = 0; q < MIMIC_PART_COUNT; q++) {
        b->part_verts[q] = mimic_calloc((size_t)b->npv[q] + 1, sizeof(int));
        b->far_tri[q] = mimic_calloc(3 * (size_t)m->ntri + 1, sizeof(int));
        if (!b->part_verts[q] || !b->far_tri[q]) goto oom;
        b->npv[q] = 0;
        for (int t = 0; t < m->ntri; t++)
            if (!adj[q * MIMIC_PART_COUNT + tri_part[t]]) {
                memcpy(b->far_tri[q] + 3 * b->nfar[q], m->tri + 3 * t, 3 * sizeof(int));
                b->nfar[q]++;
            }
    }
    for (int i = 0; i < b->nw; i++) b->part_verts[b->part[i]][b->npv[b->part[i]]++] = i;
    free(tri_part);
    mimic_result r = closed_components(b, err);
    if (r) {
        mimic_eval_body_free(b);
        return r;
    }
    volumes(b, m->v, b->rest_volume);
    return MIMIC_OK;
oom:
    free(tri_part);
    mimic_eval_body_free(b);
    return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
}

static const double *as_double(mimic_eval_body *b, const float *pos)
{
    if (!pos) return b->mesh->v;
    for (size_t i = 0; i < 3 * (size_t)b->mesh->nv; i++) b->scratch[i] = pos[i];
    return b->scratch;
}

mimic_result mimic_eval_penetration(mimic_eval_body *b, const float *pos, int threads,
                                    double *share, mimic_error *err)
{
    const double *v = as_double(b, pos);
    int maxn = 1;
    for (int q = 0; q < MIMIC_PART_COUNT; q++)
        if (b->npv[q] > maxn) maxn = b->npv[q];
    double *qp = mimic_calloc(3 * (size_t)maxn, sizeof(double));
    double *w = mimic_calloc((size_t)maxn, sizeof(double));
    if (!qp || !w) {
        free(qp), free(w);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    long inside = 0;
    mimic_result r = MIMIC_OK;
    for (int q = 0; q < MIMIC_PART_COUNT && !r; q++) {
        if (!b->npv[q] || !b->nfar[q]) continue;
        for (int k = 0; k < b->npv[q]; k++)
            memcpy(qp + 3 * k, v + 3 * (size_t)b->rep[b->part_verts[q][k]], 3 * sizeof(double));
        r = mimic_winding_numbers(v, b->far_tri[q], b->nfar[q], qp, b->npv[q], threads, w, err);
        for (int k = 0; k < b->npv[q] && !r; k++) inside += w[k] >= 0.5;
    }
    free(qp), free(w);
    *share = b->nw ? (double)inside / b->nw : 0;
    return r;
}

static double dist_w(const mimic_eval_body *b, const float *pos, int a, int c)
{
    const float *p = pos + 3 * (size_t)b->rep[a], *q = pos + 3 * (size_t)b->rep[c];
    double dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    return sqrt(dx * dx + dy * dy + dz * dz);
}

static int is_pair(const mimic_eval_body *b, const float *pos, int a, int c, double r)
{
    return a != c && !b->adj[b->part[a] * MIMIC_PART_COUNT + b->part[c]] && dist_w(b, pos, a, c) < r;
}

mimic_result mimic_eval_contact_pairs(const mimic_eval_body *b, const float *pos, double radius,
                                      int **pairs, int *n, mimic_error *err)
{
    double r = (radius > 0 ? radius : 0.02) * b->height;
    mimic_grid g = {0};   /* the welded vertices of this frame */
    *pairs = NULL;
    *n = 0;
    mimic_result res = mimic_grid_build(&g, NULL, pos, b->rep, b->nw, r, err);
    if (res) return res;
    size_t cap = 1024, cnt = 0;
    int *out = malloc(cap * 2 * sizeof(int));
    if (!out) res = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int a = 0; a < b->nw && !res; a++) {
        const float *pa = pos + 3 * (size_t)b->rep[a];
        double x[3] = {pa[0], pa[1], pa[2]};
        int64_t c0[3];
        mimic_grid_cell(&g, x, c0);
        for (int d = 0; d < 27 && !res; d++) {
            int64_t c[3] = {c0[0] + d % 3 - 1, c0[1] + d / 3 % 3 - 1, c0[2] + d / 9 - 1};
            int first, end;
            mimic_grid_find(&g, c, &first, &end);
            for (int k = first; k < end; k++) {
                int e = g.item[k];
                if (e <= a || !is_pair(b, pos, a, e, r)) continue;
                if (cnt == cap) {
                    int *grown = cap < (size_t)MIMIC_MAX_COUNT ? realloc(out, cap * 4 * sizeof(int)) : NULL;
                    if (!grown) {
                        res = mimic_fail(err, MIMIC_ERR_INTERNAL, "too many contact pairs");
                        break;
                    }
                    out = grown;
                    cap *= 2;
                }
                out[2 * cnt] = a;
                out[2 * cnt + 1] = e;
                cnt++;
            }
        }
    }
    mimic_grid_free(&g);
    if (res) {
        free(out);
        return res;
    }
    *pairs = out;
    *n = (int)cnt;
    return MIMIC_OK;
}

mimic_result mimic_eval_contacts(const mimic_eval_body *s, const float *ps,
                                 const mimic_eval_body *t, const float *pt, const int *s2t,
                                 const int *t2s, double radius, mimic_contact_stats *acc,
                                 mimic_error *err)
{
    double rad = radius > 0 ? radius : 0.02;
    int *sp, *tp, ns, nt;
    mimic_result r = mimic_eval_contact_pairs(s, ps, rad, &sp, &ns, err);
    if (r) return r;
    if ((r = mimic_eval_contact_pairs(t, pt, rad, &tp, &nt, err))) {
        free(sp);
        return r;
    }
    for (int k = 0; k < ns; k++) {
        int a = s2t[sp[2 * k]], c = s2t[sp[2 * k + 1]];
        acc->recalled += is_pair(t, pt, a, c, rad * t->height);
        acc->error_sum += fabs(dist_w(t, pt, a, c) / t->height -
                               dist_w(s, ps, sp[2 * k], sp[2 * k + 1]) / s->height);
    }
    for (int k = 0; k < nt; k++)
        acc->precise += is_pair(s, ps, t2s[tp[2 * k]], t2s[tp[2 * k + 1]], rad * s->height);
    acc->source_pairs += ns;
    acc->target_pairs += nt;
    free(sp), free(tp);
    return MIMIC_OK;
}

void mimic_contact_summary(const mimic_contact_stats *acc, double *precision, double *recall,
                           double *f1, double *error)
{
    double p = acc->target_pairs > 0 ? acc->precise / acc->target_pairs : 1;
    double r = acc->source_pairs > 0 ? acc->recalled / acc->source_pairs : 1;
    if (precision) *precision = p;
    if (recall) *recall = r;
    if (f1) *f1 = p + r > 0 ? 2 * p * r / (p + r) : 0;
    if (error) *error = acc->source_pairs > 0 ? acc->error_sum / acc->source_pairs : 0;
}

double mimic_eval_volume_change(mimic_eval_body *b, const float *pos)
{
    if (!b->ncomp) return 0;
    double *vol = mimic_calloc((size_t)b->ncomp, sizeof(double));
    if (!vol) return NAN;
    volumes(b, as_double(b, pos), vol);
    double num = 0, den = 0;
    for (int c = 0; c < b->ncomp; c++) {
        num += fabs(vol[c] - b->rest_volume[c]);
        den += fabs(b->rest_volume[c]);
    }
    free(vol);
    return den > 0 ? num / den : 0;
}

double mimic_eval_jerk(const mimic_eval_body *b, const float *anim, int frames)
{
    if (frames < 4 || !b->nw) return -1;
    size_t fs = 3 * (size_t)b->mesh->nv;
    double sum = 0;
    for (int k = 3; k < frames; k++)
        for (int i = 0; i < b->nw; i++) {
            size_t o = 3 * (size_t)b->rep[i];
            double s2 = 0;
            for (int c = 0; c < 3; c++) {
                double j = (double)anim[k * fs + o + c] - 3.0 * anim[(k - 1) * fs + o + c] +
                           3.0 * anim[(k - 2) * fs + o + c] - anim[(k - 3) * fs + o + c];
                s2 += j * j;
            }
            sum += sqrt(s2);
        }
    return sum / ((double)(frames - 3) * b->nw) / b->height;
}

double mimic_eval_reference_error(const mimic_eval_body *b, const float *a, const float *ref,
                                  int frames, double *max)
{
    if (max) *max = 0;
    if (frames < 1 || !b->nw) return 0;
    size_t fs = 3 * (size_t)b->mesh->nv;
    double sum = 0, mx = 0;
    for (int k = 0; k < frames; k++)
        for (int i = 0; i < b->nw; i++) {
            size_t o = k * fs + 3 * (size_t)b->rep[i];
            double dx = a[o] - ref[o], dy = a[o + 1] - ref[o + 1], dz = a[o + 2] - ref[o + 2];
            double d = sqrt(dx * dx + dy * dy + dz * dz);
            sum += d;
            if (d > mx) mx = d;
        }
    if (max) *max = mx / b->height;
    return sum / ((double)frames * b->nw) / b->height;
}

double mimic_eval_bone_length_dev(const double *joints, int frames, int m, const double *rest,
                                  const int *bones, int nbones)
{
    double sum = 0;
    long n = 0;
    for (int e = 0; e < nbones; e++) {
        int a = bones[2 * e], c = bones[2 * e + 1];
        if (a < 0 || c < 0 || a >= m || c >= m) continue;
        double l0 = sqrt(pow(rest[3 * a] - rest[3 * c], 2) + pow(rest[3 * a + 1] - rest[3 * c + 1], 2) +
                         pow(rest[3 * a + 2] - rest[3 * c + 2], 2));
        if (!(l0 > 0)) continue;
        for (int k = 0; k < frames; k++) {
            const double *p = joints + 3 * ((size_t)k * m + a), *q = joints + 3 * ((size_t)k * m + c);
            double l = sqrt(pow(p[0] - q[0], 2) + pow(p[1] - q[1], 2) + pow(p[2] - q[2], 2));
            sum += fabs(l - l0) / l0;
            n++;
        }
    }
    return n ? sum / n : 0;
}

int mimic_eval_bones(const mimic_skeleton *s, const unsigned char *deforming, double min_len,
                     int *bones)
{
    int n = 0;
    for (int j = 0; j < s->njoints; j++) {
        int a = s->joints[j].parent;
        if (a < 0 || (deforming && (!deforming[a] || !deforming[j]))) continue;
        const double *p = s->joints[a].pos, *q = s->joints[j].pos;
        if (sqrt(pow(p[0] - q[0], 2) + pow(p[1] - q[1], 2) + pow(p[2] - q[2], 2)) < min_len) continue;
        bones[2 * n] = a;
        bones[2 * n + 1] = j;
        n++;
    }
    return n;
}

void mimic_joint_carrier_free(mimic_joint_carrier *c)
{
    free(c->start);
    free(c->vertex);
    free(c->weight);
    free(c->rest);
    free(c->joint);
    memset(c, 0, sizeof *c);
}

mimic_result mimic_joint_carrier_build(mimic_joint_carrier *c, const mimic_mesh *mesh,
                                       const mimic_skin *skin, const double *J, int m,
                                       mimic_error *err)
{
    memset(c, 0, sizeof *c);
    if (skin->nv != mesh->nv) return mimic_fail(err, MIMIC_ERR_USAGE, "skin of another mesh");
    size_t nk = (size_t)skin->start[skin->nv];
    c->m = m;
    c->start = mimic_calloc((size_t)m + 2, sizeof(int));
    c->vertex = mimic_calloc(nk + 1, sizeof(int));
    c->weight = mimic_calloc(nk + 1, sizeof(double));
    c->joint = mimic_calloc(3 * (size_t)m + 1, sizeof(double));
    c->rest = mimic_calloc(3 * (size_t)mesh->nv + 1, sizeof(double));
    int *strong = mimic_calloc((size_t)m + 1, sizeof(int));
    if (!c->start || !c->vertex || !c->weight || !c->joint || !c->rest || !strong) {
        free(strong);
        mimic_joint_carrier_free(c);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    memcpy(c->rest, mesh->v, 3 * (size_t)mesh->nv * sizeof(double));
    memcpy(c->joint, J, 3 * (size_t)m * sizeof(double));
    for (size_t k = 0; k < nk; k++)
        if (skin->joint[k] >= 0 && skin->joint[k] < m && skin->weight[k] >= 0.5f) strong[skin->joint[k]]++;
    /* two passes: count, then fill */
    for (int pass = 0; pass < 2; pass++) {
        int n = 0;
        for (int j = 0; j < m; j++) {
            if (pass) c->start[j] = n;
            for (int i = 0; i < skin->nv; i++)
                for (int k = skin->start[i]; k < skin->start[i + 1]; k++) {
                    if (skin->joint[k] != j) continue;
                    double w = skin->weight[k];
                    if (!(w > 0) || (strong[j] >= 4 && w < 0.5)) continue;
                    if (pass) {
                        c->vertex[n] = i;
                        c->weight[n] = w * w * w * w;
                    }
                    n++;
                }
        }
        if (pass) c->start[m] = n;
    }
    free(strong);
    return MIMIC_OK;
}

int mimic_joint_carrier_filter(const mimic_joint_carrier *c, int *bones, int nbones,
                               int min_vertices)
{
    int n = 0;
    for (int e = 0; e < nbones; e++) {
        int a = bones[2 * e], b = bones[2 * e + 1];
        if (a < 0 || b < 0 || a >= c->m || b >= c->m || c->start[a + 1] - c->start[a] < min_vertices ||
            c->start[b + 1] - c->start[b] < min_vertices)
            continue;
        bones[2 * n] = a;
        bones[2 * n + 1] = b;
        n++;
    }
    return n;
}

void mimic_joint_carrier_apply(const mimic_joint_carrier *c, const float *pos, double *out)
{
    for (int j = 0; j < c->m; j++) {
        double xm[3] = {0, 0, 0}, ym[3] = {0, 0, 0}, ws = 0;
        for (int k = c->start[j]; k < c->start[j + 1]; k++) {
            for (int d = 0; d < 3; d++) {
                xm[d] += c->weight[k] * c->rest[3 * (size_t)c->vertex[k] + d];
                ym[d] += c->weight[k] * pos[3 * (size_t)c->vertex[k] + d];
            }
            ws += c->weight[k];
        }
        if (!(ws > 0)) {
            memcpy(out + 3 * j, c->joint + 3 * j, 3 * sizeof(double));
            continue;
        }
        for (int d = 0; d < 3; d++) xm[d] /= ws, ym[d] /= ws;
        double H[9] = {0}, R[9];
        for (int k = c->start[j]; k < c->start[j + 1]; k++) {
            double x[3], y[3];
            for (int d = 0; d < 3; d++) {
                x[d] = c->rest[3 * (size_t)c->vertex[k] + d] - xm[d];
                y[d] = pos[3 * (size_t)c->vertex[k] + d] - ym[d];
            }
            for (int a = 0; a < 3; a++)
                for (int b = 0; b < 3; b++) H[3 * a + b] += c->weight[k] * y[a] * x[b];
        }
        mimic_polar_rotation(H, R);   /* argmax tr(Rᵀ H): the Kabsch rotation */
        double e[3] = {c->joint[3 * j] - xm[0], c->joint[3 * j + 1] - xm[1], c->joint[3 * j + 2] - xm[2]};
        for (int a = 0; a < 3; a++) out[3 * j + a] = ym[a] + R[3 * a] * e[0] + R[3 * a + 1] * e[1] + R[3 * a + 2] * e[2];
    }
}
