/* Internal helpers shared by the library (not part of the public API). */
#ifndef MIMIC_UTIL_H
#define MIMIC_UTIL_H
#include <stdio.h>
#include <stddef.h>
#include "mimic.h"

/* Largest count any reader accepts for vertices, faces, frames, joints…
 * before allocating: a hostile header cannot make us allocate gigabytes. */
#define MIMIC_MAX_COUNT (1 << 26)

/* calloc(n, size) that returns NULL on overflow (n·size > SIZE_MAX) or when
 * n·size exceeds 8 GiB. n == 0 returns a valid 1-byte allocation. */
void *mimic_calloc(size_t n, size_t size);
/* realloc for arrays with the same overflow checks. */
void *mimic_realloc(void *p, size_t n, size_t size);

/* Reads a whole file into a NUL-terminated buffer (*len excludes the NUL).
 * Refuses files larger than max_bytes. Returns MIMIC_ERR_INPUT with a clear
 * message for unreadable, empty (when !allow_empty) or oversized files. */
mimic_result mimic_read_file(const char *path, size_t max_bytes, int allow_empty,
                             unsigned char **buf, size_t *len, mimic_error *err);

/* Atomic output: open a temporary file beside `path` (same directory),
 * write to it, then commit (fflush + fsync + rename over path) or abort
 * (remove the temporary). tmp must hold at least strlen(path)+32 bytes. */
FILE *mimic_atomic_open(const char *path, char *tmp, size_t tmpsize, mimic_error *err);
mimic_result mimic_atomic_commit(FILE *f, const char *tmp, const char *path, mimic_error *err);
void mimic_atomic_abort(FILE *f, const char *tmp);
/* Commits, or aborts with "write error" when `failed` (a short fwrite). */
mimic_result mimic_atomic_finish(FILE *f, const char *tmp, const char *path, int failed,
                                 mimic_error *err);

/* strcmp-like natural order: "f2" < "f10". */
int mimic_natural_cmp(const char *a, const char *b);

/* Lower-cased extension of path without the dot ("" if none), into buf. */
const char *mimic_path_ext(const char *path, char *buf, size_t n);
/* 1 if path is an existing directory. */
int mimic_is_dir(const char *path);

/* Copies at most MIMIC_NAME_MAX-1 bytes of src (stopping at NUL or len). */
void mimic_set_name(char dst[MIMIC_NAME_MAX], const char *src, size_t len);

/* Little/big-endian readers from a byte buffer (no alignment needed). */
uint32_t mimic_le32(const unsigned char *p);
uint16_t mimic_le16(const unsigned char *p);
float mimic_lef32(const unsigned char *p);
uint32_t mimic_be32(const unsigned char *p);
float mimic_bef32(const unsigned char *p);

/* ... and writers. */
void mimic_put_le32(unsigned char *p, uint32_t x);
void mimic_put_be32(unsigned char *p, uint32_t x);
void mimic_put_lef32(unsigned char *p, float f);
void mimic_put_bef32(unsigned char *p, float f);

/* A vertex cache file, atomically: `head` (nhead bytes, encoded by the
 * caller), then every frame's nv×3 floats, little- or big-endian. `what`
 * names the format in errors. Refuses empty or non-finite animations. */
mimic_result mimic_write_float_frames(const char *path, const mimic_anim *a,
                                      const unsigned char *head, size_t nhead, int big_endian,
                                      const char *what, mimic_error *err);

/* 1 if every one of the n values is finite. */
int mimic_all_finite_d(const double *x, size_t n);
int mimic_all_finite_f(const float *x, size_t n);
#endif
