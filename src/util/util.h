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

/* Atomic output: mimic_atomic_begin opens a temporary file beside `path`
 * (its name owned by *a; path must outlive *a) to be written through a->f;
 * mimic_atomic_end commits it (fflush, fsync, rename over path), or, when
 * `failed` (a short write the caller saw), removes it with "write error";
 * mimic_atomic_cancel removes it after an error of the caller's. end and
 * cancel release *a. A file another process writes by the name a->tmp:
 * close a->f and set it NULL; end then only renames it. begin fails with MIMIC_ERR_INPUT when the file cannot
 * be created (err says why). */
typedef struct mimic_atomic {
    FILE *f;
    char *tmp;
    const char *path;
} mimic_atomic;
mimic_result mimic_atomic_begin(mimic_atomic *a, const char *path, mimic_error *err);
mimic_result mimic_atomic_end(mimic_atomic *a, int failed, mimic_error *err);
void mimic_atomic_cancel(mimic_atomic *a);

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

/* 1 if every one of the n values is finite. */
int mimic_all_finite_d(const double *x, size_t n);
int mimic_all_finite_f(const float *x, size_t n);

/* 0 at u <= 0, 1 at u >= 1, 3u² − 2u³ between: a weight that fades in
 * without a jump in value or slope. */
double mimic_smoothstep(double u);
#endif
