/* A labelled mesh as a binary PLY (see ply_write.h). */
#include "io/ply_write.h"

#include <string.h>

#include "util/util.h"

mimic_result mimic_write_ply_labels(const char *path, const mimic_mesh *m, const int *label,
                                    const unsigned char (*colors)[3], const char *name,
                                    const char *comment, mimic_error *err)
{
    int big = 0;
    for (int f = 0; f < m->npoly; f++)
        if (m->poly_start[f + 1] - m->poly_start[f] > 255) big = 1;
    int nfaces = big ? m->ntri : m->npoly;
    mimic_atomic out;
    mimic_result r = mimic_atomic_begin(&out, path, err);
    if (r) return r;
    FILE *f = out.f;
    fprintf(f, "ply\nformat binary_little_endian 1.0\n");
    if (comment) fprintf(f, "comment %s\n", comment);
    fprintf(f, "element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
               "property uchar red\nproperty uchar green\nproperty uchar blue\nproperty int %s\n"
               "element face %d\nproperty list uchar int vertex_indices\nend_header\n",
            m->nv, name, nfaces);
    unsigned char b[19];
    for (int i = 0; i < m->nv; i++) {
        for (int k = 0; k < 3; k++) mimic_put_lef32(b + 4 * k, (float)m->v[3 * (size_t)i + k]);
        memcpy(b + 12, colors[label[i]], 3);
        mimic_put_le32(b + 15, (uint32_t)label[i]);
        fwrite(b, 1, 19, f);
    }
    for (int t = 0; t < nfaces; t++) {
        const int *idx = big ? m->tri + 3 * (size_t)t : m->poly_idx + m->poly_start[t];
        int cnt = big ? 3 : m->poly_start[t + 1] - m->poly_start[t];
        unsigned char c = (unsigned char)cnt;
        fwrite(&c, 1, 1, f);
        for (int k = 0; k < cnt; k++) {
            mimic_put_le32(b, (uint32_t)idx[k]);
            fwrite(b, 1, 4, f);
        }
    }
    return mimic_atomic_end(&out, ferror(f), err);
}
