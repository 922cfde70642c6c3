/* PNG files through libpng (internal to mimic). */
#ifndef MIMIC_PNG_WRITE_H
#define MIMIC_PNG_WRITE_H
#include "mimic.h"

/* Writes w×h 8-bit RGB pixels (rgb: row-major, top row first, w·h·3 bytes)
 * to path atomically (temporary file + rename). The bytes depend only on the
 * pixels: no time or text chunks. */
mimic_result mimic_png_write(const char *path, int w, int h, const unsigned char *rgb,
                             mimic_error *err);

/* Reads any PNG as 8-bit RGB (an alpha channel is removed by libpng's
 * simplified API). *rgb (w·h·3 bytes, malloc'd) must be freed by the caller. */
mimic_result mimic_png_read(const char *path, int *w, int *h, unsigned char **rgb,
                            mimic_error *err);
#endif
