/* Longest-edge refinement for the benchmark (see refine.h). */
#include "refine.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define MAXW 16 /* influences kept per vertex */

typedef struct vert {
    double p[3];
    int n;
    int j[MAXW];
    float w[MAXW];
} vert;

typedef struct edge {
    int a, b;   /* a < b */
    double len;
    int mid;    /* new vertex, or -1 */
} edge;

static int cmp_edge_len(const void *x, const void *y)
{
    double a = ((const edge *)x)->len, b = ((const edge *)y)->len;
    return (a < b) - (a > b); /* longest first */
}

static void mix(const vert *a, const vert *b, vert *out)
{
    for (int k = 0; k < 3; k++) out->p[k] = 0.5 * (a->p[k] + b->p[k]);
    out->n = 0;
    const vert *s[2] = {a, b};
    for (int t = 0; t < 2; t++)
        for (int i = 0; i < s[t]->n; i++) {
            int f = -1;
            for (int q = 0; q < out->n; q++)
                if (out->j[q] == s[t]->j[i]) f = q;
            if (f < 0 && out->n < MAXW) {
                f = out->n++;
                out->j[f] = s[t]->j[i];
                out->w[f] = 0;
            }
            if (f >= 0) out->w[f] += 0.5f * s[t]->w[i];
        }
}

/* Edge lookup: open addressing on (a, b). */
static int edge_find(const edge *e, const int *table, size_t cap, int a, int b)
{
    size_t h = ((size_t)a * 73856093u ^ (size_t)b * 19349663u) & (cap - 1);
    while (table[h] >= 0) {
        if (e[table[h]].a == a && e[table[h]].b == b) return table[h];
        h = (h + 1) & (cap - 1);
    }
    return -1;
}

static int round_split(vert **vs, int *nv, int **tris, int *nt, int want)
{
    int n = *nt;
    int *t = *tris;
    size_t cap = 16;
    while (cap < 6 * (size_t)n) cap <<= 1;
    int *table = malloc(cap * sizeof(int));
    edge *e = malloc(3 * (size_t)n * sizeof(edge));
    if (!table || !e) return 1;
    memset(table, -1, cap * sizeof(int));
    int ne = 0;
    for (int i = 0; i < n; i++)
        for (int k = 0; k < 3; k++) {
            int a = t[3 * i + k], b = t[3 * i + (k + 1) % 3];
            if (a > b) { int s = a; a = b; b = s; }
            if (edge_find(e, table, cap, a, b) >= 0) continue;
            size_t h = ((size_t)a * 73856093u ^ (size_t)b * 19349663u) & (cap - 1);
            while (table[h] >= 0) h = (h + 1) & (cap - 1);
            double d2 = 0;
            for (int c = 0; c < 3; c++) d2 += ((*vs)[a].p[c] - (*vs)[b].p[c]) * ((*vs)[a].p[c] - (*vs)[b].p[c]);
            e[ne] = (edge){a, b, sqrt(d2), -1};
            table[h] = ne++;
        }
    /* Split the longest third, or the `want` longest edges if fewer. */
    edge *sorted = malloc((size_t)ne * sizeof(edge));
    memcpy(sorted, e, (size_t)ne * sizeof(edge));
    qsort(sorted, (size_t)ne, sizeof(edge), cmp_edge_len);
    int k = want < ne / 3 ? want : ne / 3;
    double thr = sorted[k > 0 ? k : 0].len;
    free(sorted);
    int add = 0;
    for (int i = 0; i < ne; i++) add += e[i].len > thr;
    vert *nvs = realloc(*vs, ((size_t)*nv + add) * sizeof(vert));
    int *nts = malloc(12 * (size_t)n * sizeof(int));
    if (!nvs || !nts) return 1;
    *vs = nvs;
    for (int i = 0; i < ne; i++)
        if (e[i].len > thr) {
            mix(&nvs[e[i].a], &nvs[e[i].b], &nvs[*nv]);
            e[i].mid = (*nv)++;
        }
    int m = 0;
    for (int i = 0; i < n; i++) {
        int v[3] = {t[3 * i], t[3 * i + 1], t[3 * i + 2]}, mid[3], cnt = 0;
        for (int k = 0; k < 3; k++) {
            int a = v[k], b = v[(k + 1) % 3];
            if (a > b) { int s = a; a = b; b = s; }
            mid[k] = e[edge_find(e, table, cap, a, b)].mid;
            cnt += mid[k] >= 0;
        }
#define TRI(x, y, z) (nts[3 * m] = (x), nts[3 * m + 1] = (y), nts[3 * m + 2] = (z), m++)
        if (cnt == 0) TRI(v[0], v[1], v[2]);
        else if (cnt == 3) {
            TRI(v[0], mid[0], mid[2]);
            TRI(v[1], mid[1], mid[0]);
            TRI(v[2], mid[2], mid[1]);
            TRI(mid[0], mid[1], mid[2]);
        } else {
            /* Rotate so that edge 0 (v0 v1) is split; fan from its midpoint. */
            int r = mid[0] >= 0 ? 0 : mid[1] >= 0 ? 1 : 2;
            int a = v[r], b = v[(r + 1) % 3], c = v[(r + 2) % 3];
            int mab = mid[r], mbc = mid[(r + 1) % 3], mca = mid[(r + 2) % 3];
            if (cnt == 1) {
                TRI(a, mab, c);
                TRI(mab, b, c);
            } else if (mbc >= 0) {
                TRI(a, mab, c);
                TRI(mab, b, mbc);
                TRI(mab, mbc, c);
            } else {
                TRI(a, mab, mca);
                TRI(mab, b, c);
                TRI(mab, c, mca);
            }
        }
#undef TRI
    }
    free(t);
    free(e);
    free(table);
    *tris = nts;
    *nt = m;
    return 0;
}

int bench_refine(mimic_character *c, int target)
{
    mimic_mesh *M = &c->mesh;
    int nv = M->nwelded, nt = M->ntri;
    vert *vs = calloc((size_t)nv, sizeof(vert));
    int *tris = malloc(3 * (size_t)nt * sizeof(int));
    char *seen = calloc((size_t)nv, 1);
    if (!vs || !tris || !seen) return 1;
    int rigged = c->skin.nv == M->nv;
    for (int i = 0; i < M->nv; i++) {
        int w = M->weld[i];
        if (seen[w]) continue;
        seen[w] = 1;
        memcpy(vs[w].p, M->v + 3 * i, sizeof vs[w].p);
        for (int e = rigged ? c->skin.start[i] : 0; rigged && e < c->skin.start[i + 1] && vs[w].n < MAXW; e++) {
            vs[w].j[vs[w].n] = c->skin.joint[e];
            vs[w].w[vs[w].n++] = c->skin.weight[e];
        }
    }
    free(seen);
    int k = 0;
    for (int i = 0; i < nt; i++) {
        int a = M->weld[M->tri[3 * i]], b = M->weld[M->tri[3 * i + 1]], d = M->weld[M->tri[3 * i + 2]];
        if (a == b || b == d || a == d) continue; /* degenerate once welded */
        tris[3 * k] = a;
        tris[3 * k + 1] = b;
        tris[3 * k + 2] = d;
        k++;
    }
    nt = k;
    while (nv < target)
        if (round_split(&vs, &nv, &tris, &nt, target - nv)) return 1;
    mimic_mesh_free(M);
    M->nv = nv;
    M->v = malloc(3 * (size_t)nv * sizeof(double));
    M->npoly = nt;
    M->poly_start = malloc(((size_t)nt + 1) * sizeof(int));
    M->poly_idx = malloc(3 * (size_t)nt * sizeof(int));
    if (!M->v || !M->poly_start || !M->poly_idx) return 1;
    for (int i = 0; i < nv; i++) memcpy(M->v + 3 * i, vs[i].p, sizeof vs[i].p);
    for (int i = 0; i <= nt; i++) M->poly_start[i] = 3 * i;
    memcpy(M->poly_idx, tris, 3 * (size_t)nt * sizeof(int));
    free(tris);
    mimic_error err;
    if (mimic_mesh_finish(M, &err)) return 1;
    if (rigged) {
        mimic_skin_free(&c->skin);
        size_t tot = 0;
        for (int i = 0; i < nv; i++) tot += (size_t)vs[i].n;
        c->skin.nv = nv;
        c->skin.start = malloc(((size_t)nv + 1) * sizeof(int));
        c->skin.joint = malloc((tot ? tot : 1) * sizeof(int));
        c->skin.weight = malloc((tot ? tot : 1) * sizeof(float));
        if (!c->skin.start || !c->skin.joint || !c->skin.weight) return 1;
        size_t o = 0;
        for (int i = 0; i < nv; i++) {
            c->skin.start[i] = (int)o;
            for (int q = 0; q < vs[i].n; q++) {
                c->skin.joint[o] = vs[i].j[q];
                c->skin.weight[o++] = vs[i].w[q];
            }
        }
        c->skin.start[nv] = (int)o;
    }
    free(vs);
    return 0;
}
