/* A uniform grid over points (see grid.h). */
#include "geometry/grid.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

/* 21 bits an axis; cells are clamped to [0, CMAX] so that a neighbour
 * (−1 .. CMAX+1) still has a key of its own. */
#define CMAX ((1 << 21) - 3)

static uint64_t cell_key(const int64_t c[3])
{
    return (uint64_t)(c[0] + 1) << 42 | (uint64_t)(c[1] + 1) << 21 | (uint64_t)(c[2] + 1);
}

static int cmp_pair(const void *a, const void *b)
{
    const uint64_t *x = a, *y = b;
    return x[0] < y[0] ? -1 : x[0] > y[0] ? 1 : (x[1] > y[1]) - (x[1] < y[1]);
}

void mimic_grid_cell(const mimic_grid *g, const double x[3], int64_t c[3])
{
    for (int k = 0; k < 3; k++) {
        double q = floor((x[k] - g->lo[k]) * g->inv);
        c[k] = !(q >= 0) ? 0 : q > CMAX ? CMAX : (int64_t)q;
    }
}

static void point(const double *p, const float *pf, const int *idx, int i, double x[3])
{
    size_t o = 3 * (size_t)(idx ? idx[i] : i);
    for (int k = 0; k < 3; k++) x[k] = p ? p[o + k] : pf[o + k];
}

/* g->lo over the n points. */
static void lower_corner(mimic_grid *g, const double *p, const float *pf, const int *idx, int n)
{
    for (int k = 0; k < 3; k++) g->lo[k] = INFINITY;
    for (int i = 0; i < n; i++) {
        double x[3];
        point(p, pf, idx, i, x);
        for (int k = 0; k < 3; k++)
            if (x[k] < g->lo[k]) g->lo[k] = x[k];
    }
    for (int k = 0; k < 3; k++)
        if (!isfinite(g->lo[k])) g->lo[k] = 0;
}

static uint64_t key_of(const mimic_grid *g, const double *p, const float *pf, const int *idx, int i)
{
    double x[3];
    int64_t c[3];
    point(p, pf, idx, i, x);
    mimic_grid_cell(g, x, c);
    return cell_key(c);
}

mimic_result mimic_grid_build(mimic_grid *g, const double *p, const float *pf, const int *idx, int n,
                              double cell, mimic_error *err)
{
    if (n > g->cap) {
        mimic_grid_free(g);
        g->key = mimic_calloc((size_t)n, sizeof(uint64_t));
        g->item = mimic_calloc((size_t)n, sizeof(int));
        g->tmp = mimic_calloc(2 * (size_t)n, sizeof(uint64_t));
        if (!g->key || !g->item || !g->tmp) {
            mimic_grid_free(g);
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (grid of %d points)", n);
        }
        g->cap = n;
    }
    g->n = n;
    g->inv = 1 / cell;
    lower_corner(g, p, pf, idx, n);
    for (int i = 0; i < n; i++) {
        g->tmp[2 * i] = key_of(g, p, pf, idx, i);
        g->tmp[2 * i + 1] = (uint64_t)i;
    }
    if (n > 0) qsort(g->tmp, (size_t)n, 2 * sizeof(uint64_t), cmp_pair);
    for (int i = 0; i < n; i++) {
        g->key[i] = g->tmp[2 * i];
        g->item[i] = (int)g->tmp[2 * i + 1];
    }
    return MIMIC_OK;
}

void mimic_grid_move(mimic_grid *g, const double *p, const float *pf, const int *idx)
{
    int n = g->n;
    lower_corner(g, p, pf, idx, n);
    for (int a = 0; a < n; a++) {
        int i = g->item[a];
        uint64_t k = key_of(g, p, pf, idx, i);
        int b = a;
        for (; b > 0 && (g->key[b - 1] > k || (g->key[b - 1] == k && g->item[b - 1] > i)); b--) {
            g->key[b] = g->key[b - 1];
            g->item[b] = g->item[b - 1];
        }
        g->key[b] = k;
        g->item[b] = i;
    }
}

/* The entries whose keys lie in [a, b]. */
static void find_keys(const mimic_grid *g, uint64_t a, uint64_t b, int *first, int *end)
{
    int lo = 0, hi = g->n;
    while (lo < hi) {
        int mid = lo + (hi - lo) / 2;
        if (g->key[mid] < a) lo = mid + 1;
        else hi = mid;
    }
    *first = lo;
    while (hi < g->n && g->key[hi] <= b) hi++;
    *end = hi;
}

void mimic_grid_find(const mimic_grid *g, const int64_t c[3], int *first, int *end)
{
    uint64_t key = cell_key(c);
    find_keys(g, key, key, first, end);
}

void mimic_grid_find_column(const mimic_grid *g, const int64_t c[3], int *first, int *end)
{
    int64_t lo[3] = {c[0], c[1], c[2] - 1}, hi[3] = {c[0], c[1], c[2] + 1};
    find_keys(g, cell_key(lo), cell_key(hi), first, end);
}

void mimic_grid_free(mimic_grid *g)
{
    free(g->key);
    free(g->item);
    free(g->tmp);
    memset(g, 0, sizeof *g);
}
