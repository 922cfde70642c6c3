/* A mesh with a label per vertex as a binary PLY. */
#ifndef MIMIC_IO_PLY_WRITE_H
#define MIMIC_IO_PLY_WRITE_H
#include "mimic.h"

/* Writes m (raw positions m->v, its polygons; polygons of more than 255
 * corners as their fan triangles, the list count being a uchar) to path,
 * atomically, as binary little-endian PLY: per vertex x y z (float), red
 * green blue (uchar, colors[label[i]]) and the label as int property
 * `name`; `comment` (may be NULL, one line) as a comment. label: m->nv
 * values, each indexing colors. */
mimic_result mimic_write_ply_labels(const char *path, const mimic_mesh *m, const int *label,
                                    const unsigned char (*colors)[3], const char *name,
                                    const char *comment, mimic_error *err);
#endif
