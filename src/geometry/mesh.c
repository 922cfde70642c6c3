/* Mesh lifecycle, fan triangulation (wound outward, geometry/orient.c),
 * welding by exact position, topology statistics. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geometry/orient.h"
#include "geometry/union_find.h"
#include "util/util.h"

void mimic_mesh_free(mimic_mesh *m)
{
    if (!m) return;
    free(m->v);
    free(m->poly_start);
    free(m->poly_idx);
    free(m->tri);
    free(m->sub);
    free(m->weld);
    memset(m, 0, sizeof *m);
}

/* Hash of a position's exact bit pattern (-0.0 and 0.0 weld: both hash as 0). */
static uint64_t pos_hash(const double *p)
{
    uint64_t h = 1469598103934665603ull;
    for (int k = 0; k < 3; k++) {
        double x = p[k] == 0.0 ? 0.0 : p[k];
        uint64_t u;
        memcpy(&u, &x, 8);
        h = (h ^ u) * 1099511628211ull;
        h ^= h >> 29;
    }
    return h;
}

static int pos_equal(const double *a, const double *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2];
}

/* Welds raw vertices [first, first+count) among themselves (table must have
 * cap ≥ 2·count slots, filled with -1). Returns the number of distinct
 * positions found; ids are assigned from *next. */
static int weld_range(const mimic_mesh *m, int first, int count, int *table, size_t cap,
                      int *map, int *next)
{
    int distinct = 0;
    for (int i = first; i < first + count; i++) {
        const double *p = m->v + 3 * (size_t)i;
        size_t s = pos_hash(p) & (cap - 1);
        for (;;) {
            int j = table[s];
            if (j < 0) {
                table[s] = i;
                map[i] = (*next)++;
                distinct++;
                break;
            }
            if (pos_equal(m->v + 3 * (size_t)j, p)) {
                map[i] = map[j];
                break;
            }
            s = (s + 1) & (cap - 1);
        }
    }
    return distinct;
}

mimic_result mimic_mesh_finish(mimic_mesh *m, mimic_error *err)
{
    if (m->nv <= 0) return mimic_fail(err, MIMIC_ERR_INPUT, "mesh has no vertices");
    if (!mimic_all_finite_d(m->v, 3 * (size_t)m->nv))
        return mimic_fail(err, MIMIC_ERR_INPUT, "vertex position is not a finite number");
    size_t ntri = 0;
    for (int p = 0; p < m->npoly; p++) {
        int n = m->poly_start[p + 1] - m->poly_start[p];
        if (n < 3) return mimic_fail(err, MIMIC_ERR_INPUT, "polygon %d has %d vertices", p, n);
        ntri += (size_t)n - 2;
    }
    if (ntri > MIMIC_MAX_COUNT) return mimic_fail(err, MIMIC_ERR_INPUT, "too many triangles");
    for (int k = 0; k < m->poly_start[m->npoly]; k++)
        if (m->poly_idx[k] < 0 || m->poly_idx[k] >= m->nv)
            return mimic_fail(err, MIMIC_ERR_INPUT, "face index %d out of range (%d vertices)",
                              m->poly_idx[k], m->nv);
    free(m->tri);
    m->tri = mimic_calloc(ntri * 3, sizeof(int));
    free(m->weld);
    m->weld = mimic_calloc((size_t)m->nv, sizeof(int));
    if (!m->tri || !m->weld) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    m->ntri = (int)ntri;
    size_t t = 0;
    for (int p = 0; p < m->npoly; p++) {
        const int *q = m->poly_idx + m->poly_start[p];
        int n = m->poly_start[p + 1] - m->poly_start[p];
        for (int k = 1; k + 1 < n; k++) {
            m->tri[3 * t] = q[0];
            m->tri[3 * t + 1] = q[k];
            m->tri[3 * t + 2] = q[k + 1];
            t++;
        }
    }
    if (m->nsub == 0) {
        m->sub = mimic_calloc(1, sizeof *m->sub);
        if (!m->sub) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        m->nsub = 1;
        strcpy(m->sub[0].name, "mesh");
        m->sub[0].vertex_count = m->nv;
        m->sub[0].poly_count = m->npoly;
    }
    size_t cap = 16;
    while (cap < 2 * (size_t)m->nv) cap <<= 1;
    int *table = mimic_calloc(cap, sizeof(int));
    if (!table) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    /* Global weld, then a per-submesh count of distinct positions. */
    memset(table, -1, cap * sizeof(int));
    int next = 0;
    m->nwelded = weld_range(m, 0, m->nv, table, cap, m->weld, &next);
    int *scratch = mimic_calloc((size_t)m->nv, sizeof(int));
    if (!scratch) {
        free(table);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int s = 0; s < m->nsub; s++) {
        mimic_submesh *sm = &m->sub[s];
        if (sm->first_vertex < 0 || sm->vertex_count < 0 ||
            sm->first_vertex > m->nv - sm->vertex_count) {
            free(table);
            free(scratch);
            return mimic_fail(err, MIMIC_ERR_INPUT, "submesh %d vertex range out of bounds", s);
        }
        size_t c2 = 16;
        while (c2 < 2 * (size_t)sm->vertex_count) c2 <<= 1;
        memset(table, -1, c2 * sizeof(int));
        int n2 = 0;
        sm->welded_count = weld_range(m, sm->first_vertex, sm->vertex_count, table, c2,
                                      scratch, &n2);
    }
    free(table);
    free(scratch);
    /* Inside/outside, normals and offsets all read tri: wind it outward per
       shell, whatever the file's winding (the polygons keep the file's). */
    return mimic_orient_triangles(m->v, m->weld, m->tri, m->ntri, NULL, err);
}

mimic_result mimic_mesh_copy(mimic_mesh *d, const mimic_mesh *s, mimic_error *err)
{
    memset(d, 0, sizeof *d);
    d->nv = s->nv;
    d->npoly = s->npoly;
    d->ntri = s->ntri;
    d->nsub = s->nsub;
    d->nwelded = s->nwelded;
    size_t ni = s->poly_start ? (size_t)s->poly_start[s->npoly] : 0;
    d->v = mimic_calloc(3 * (size_t)s->nv, sizeof(double));
    d->poly_start = mimic_calloc((size_t)s->npoly + 1, sizeof(int));
    d->poly_idx = mimic_calloc(ni, sizeof(int));
    d->tri = mimic_calloc(3 * (size_t)s->ntri, sizeof(int));
    d->sub = mimic_calloc((size_t)s->nsub, sizeof(mimic_submesh));
    d->weld = mimic_calloc((size_t)s->nv, sizeof(int));
    if (!d->v || !d->poly_start || !d->poly_idx || !d->tri || !d->sub || !d->weld) {
        mimic_mesh_free(d);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    memcpy(d->v, s->v, 3 * (size_t)s->nv * sizeof(double));
    if (s->poly_start) memcpy(d->poly_start, s->poly_start, ((size_t)s->npoly + 1) * sizeof(int));
    if (ni) memcpy(d->poly_idx, s->poly_idx, ni * sizeof(int));
    if (s->ntri) memcpy(d->tri, s->tri, 3 * (size_t)s->ntri * sizeof(int));
    if (s->nsub) memcpy(d->sub, s->sub, (size_t)s->nsub * sizeof(mimic_submesh));
    if (s->weld) memcpy(d->weld, s->weld, (size_t)s->nv * sizeof(int));
    return MIMIC_OK;
}

static int cmp_edge(const void *a, const void *b)
{
    const int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

mimic_result mimic_mesh_stats_compute(const mimic_mesh *m, mimic_mesh_stats *s, mimic_error *err)
{
    memset(s, 0, sizeof *s);
    for (int k = 0; k < 3; k++) {
        s->bbox_min[k] = INFINITY;
        s->bbox_max[k] = -INFINITY;
    }
    for (int i = 0; i < m->nv; i++)
        for (int k = 0; k < 3; k++) {
            double x = m->v[3 * i + k];
            if (x < s->bbox_min[k]) s->bbox_min[k] = x;
            if (x > s->bbox_max[k]) s->bbox_max[k] = x;
        }
    int nw = m->nwelded;
    int *parent = mimic_calloc((size_t)nw, sizeof(int));
    int64_t *edges = mimic_calloc(3 * (size_t)m->ntri, sizeof(int64_t));
    if (!parent || !edges) {
        free(parent);
        free(edges);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    mimic_uf_init(parent, nw);
    size_t ne = 0;
    for (int t = 0; t < m->ntri; t++) {
        int w[3];
        for (int k = 0; k < 3; k++) w[k] = m->weld[m->tri[3 * t + k]];
        for (int k = 0; k < 3; k++) {
            int a = w[k], b = w[(k + 1) % 3];
            if (a == b) continue;   /* degenerate after welding */
            int ra = mimic_uf_find(parent, a), rb = mimic_uf_find(parent, b);
            if (ra != rb) parent[ra] = rb;
            int lo = a < b ? a : b, hi = a < b ? b : a;
            edges[ne++] = (int64_t)lo * nw + hi;
        }
    }
    for (int i = 0; i < nw; i++)
        if (mimic_uf_find(parent, i) == i) s->components++;
    qsort(edges, ne, sizeof *edges, cmp_edge);
    for (size_t i = 0; i < ne;) {
        size_t j = i;
        while (j < ne && edges[j] == edges[i]) j++;
        if (j - i == 1) s->boundary_edges++;
        else if (j - i > 2) s->nonmanifold_edges++;
        i = j;
    }
    free(parent);
    free(edges);
    return MIMIC_OK;
}
