/* Shared by the GLB writers (glb_write.c: morph-target animations,
 * glb_skin_write.c: rigged meshes). */
#ifndef MIMIC_IO_GLB_H
#define MIMIC_IO_GLB_H
#include "mimic.h"

/* Writes a GLB file atomically: header, the JSON chunk (padded with spaces)
 * and, when binlen > 0, the BIN chunk (binlen a multiple of 4). */
mimic_result mimic_glb_write_chunks(const char *path, const char *json, const unsigned char *bin,
                                    size_t binlen, mimic_error *err);
#endif
