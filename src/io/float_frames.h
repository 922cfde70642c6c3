/* The frames of a vertex cache (PC2, MDD): a header, then every frame's
 * floats. */
#ifndef MIMIC_IO_FLOAT_FRAMES_H
#define MIMIC_IO_FLOAT_FRAMES_H
#include "mimic.h"

/* A vertex cache file, atomically: `head` (nhead bytes, encoded by the
 * caller), then every frame's nv×3 floats, little- or big-endian. `what`
 * names the format in errors. Refuses empty or non-finite animations. */
mimic_result mimic_write_float_frames(const char *path, const mimic_anim *a,
                                      const unsigned char *head, size_t nhead, int big_endian,
                                      const char *what, mimic_error *err);
#endif
