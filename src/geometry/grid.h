/* A uniform grid over points for fixed-radius neighbour queries (contact
 * pairs of the evaluation, part adjacency, the contact response): keys of
 * the points' cells sorted with the point of each entry, so the 27 cells
 * around a point are found by binary search. */
#ifndef MIMIC_GEOMETRY_GRID_H
#define MIMIC_GEOMETRY_GRID_H
#include <stdint.h>
#include "mimic.h"

typedef struct mimic_grid {
    int n, cap;
    uint64_t *key;          /* n sorted cell keys */
    int *item;              /* n point numbers 0..n-1, in key order (ties by number) */
    uint64_t *tmp;          /* 2·cap scratch */
    double inv, lo[3];      /* 1 / cell size; the points' lower corner */
} mimic_grid;

/* Builds the grid of cell size `cell` (> 0) over n points: point i at
 * p + 3·(idx ? idx[i] : i) (double), or pf (float) when p is NULL. Storage
 * is kept for the next build of as many points or fewer. Free with
 * mimic_grid_free. */
mimic_result mimic_grid_build(mimic_grid *g, const double *p, const float *pf, const int *idx, int n,
                              double cell, mimic_error *err);
/* Rebuilds g over the same points (the p, pf, idx and n of its last build)
 * after they moved: the keys are recomputed and the last order re-sorted by
 * insertion, so the cost is the points that changed cells, not a sort. The
 * result equals a fresh mimic_grid_build's. */
void mimic_grid_move(mimic_grid *g, const double *p, const float *pf, const int *idx);
/* The cell of position x (clamped to the grid's range, non-finite: 0). */
void mimic_grid_cell(const mimic_grid *g, const double x[3], int64_t c[3]);
/* The entries of cell c: g->item[*first .. *end) (c may lie one cell
 * outside the range mimic_grid_cell gives). */
void mimic_grid_find(const mimic_grid *g, const int64_t c[3], int *first, int *end);
/* The entries of the three cells c − e_z, c, c + e_z at once, in that order
 * (they are adjacent in the grid's order): a 3×3×3 neighbourhood is nine
 * of these instead of 27 mimic_grid_find. */
void mimic_grid_find_column(const mimic_grid *g, const int64_t c[3], int *first, int *end);
void mimic_grid_free(mimic_grid *g);
#endif
