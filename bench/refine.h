/* Benchmark inputs of 15K–25K vertices from the packaged characters: a
 * character welded (one vertex per distinct position, the first raw copy's
 * skin weights) and refined by splitting its longest edges at their
 * midpoints, skin weights averaged, until it has at least `target` vertices.
 * Each round splits the longest third of the edges, or as many as are still
 * wanted (every triangle touching
 * a split edge is re-triangulated conformingly: 1, 2 or 3 split edges give
 * 2, 3 or 4 triangles), so the mesh stays closed where it was. */
#ifndef MIMIC_BENCH_REFINE_H
#define MIMIC_BENCH_REFINE_H
#include "mimic.h"

/* Replaces c->mesh (and c->skin, when present) by the refined welded mesh;
 * skeleton and clips are kept. Returns 0 on success. */
int bench_refine(mimic_character *c, int target);
#endif
