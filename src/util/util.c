/* Allocation with overflow checks, whole-file reads, atomic output, small
 * parsing helpers. */
#include "util/util.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

mimic_result mimic_fail(mimic_error *err, mimic_result code, const char *fmt, ...)
{
    if (err) {
        err->side = -1;
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->msg, sizeof err->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

#define MIMIC_MAX_BYTES ((size_t)8 << 30)

void *mimic_calloc(size_t n, size_t size)
{
    if (n == 0 || size == 0) return calloc(1, 1);
    if (n > MIMIC_MAX_BYTES / size) return NULL;
    return calloc(n, size);
}

void *mimic_realloc(void *p, size_t n, size_t size)
{
    if (n == 0 || size == 0) n = size = 1;
    if (n > MIMIC_MAX_BYTES / size) return NULL;
    return realloc(p, n * size);
}

mimic_result mimic_read_file(const char *path, size_t max_bytes, int allow_empty,
                             unsigned char **buf, size_t *len, mimic_error *err)
{
    *buf = NULL;
    *len = 0;
    FILE *f = fopen(path, "rb");
    if (!f) return mimic_fail(err, MIMIC_ERR_INPUT, "cannot open: %s", strerror(errno));
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || !S_ISREG(st.st_mode)) {
        fclose(f);
        return mimic_fail(err, MIMIC_ERR_INPUT, "not a regular file");
    }
    if ((unsigned long long)st.st_size > max_bytes) {
        fclose(f);
        return mimic_fail(err, MIMIC_ERR_INPUT, "file too large (%lld bytes, limit %zu)",
                          (long long)st.st_size, max_bytes);
    }
    size_t n = (size_t)st.st_size;
    if (n == 0 && !allow_empty) {
        fclose(f);
        return mimic_fail(err, MIMIC_ERR_INPUT, "file is empty");
    }
    unsigned char *b = malloc(n + 1);
    if (!b) {
        fclose(f);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory reading %zu bytes", n);
    }
    size_t got = fread(b, 1, n, f);
    int bad = ferror(f);
    fclose(f);
    if (bad || got != n) {
        free(b);
        return mimic_fail(err, MIMIC_ERR_INPUT, "read error");
    }
    b[n] = 0;
    *buf = b;
    *len = n;
    return MIMIC_OK;
}

mimic_result mimic_atomic_begin(mimic_atomic *a, const char *path, mimic_error *err)
{
    memset(a, 0, sizeof *a);
    size_t n = strlen(path) + sizeof ".tmp-XXXXXX";
    a->tmp = malloc(n);
    if (!a->tmp) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    snprintf(a->tmp, n, "%s.tmp-XXXXXX", path);
    int fd = mkstemp(a->tmp);
    if (fd < 0) {
        mimic_fail(err, MIMIC_ERR_INPUT, "cannot create output: %s", strerror(errno));
        free(a->tmp);
        a->tmp = NULL;
        return MIMIC_ERR_INPUT;
    }
    /* mkstemp makes 0600 files; outputs should be as readable as any file. */
    mode_t um = umask(0);
    umask(um);
    fchmod(fd, 0666 & ~um);
    a->f = fdopen(fd, "wb");
    if (!a->f) {
        mimic_fail(err, MIMIC_ERR_INPUT, "cannot open output: %s", strerror(errno));
        close(fd);
        unlink(a->tmp);
        free(a->tmp);
        a->tmp = NULL;
        return MIMIC_ERR_INPUT;
    }
    a->path = path;
    return MIMIC_OK;
}

void mimic_atomic_cancel(mimic_atomic *a)
{
    if (a->f) fclose(a->f);
    if (a->tmp) unlink(a->tmp);
    free(a->tmp);
    memset(a, 0, sizeof *a);
}

mimic_result mimic_atomic_end(mimic_atomic *a, int failed, mimic_error *err)
{
    if (failed) {
        mimic_atomic_cancel(a);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "write error");
    }
    int bad = 0, e = 0;
    if (a->f) {   /* NULL: written by another process through a->tmp */
        bad = fflush(a->f) != 0 || ferror(a->f) || fsync(fileno(a->f)) != 0;
        e = errno;
        if (fclose(a->f) != 0) bad = 1;
        a->f = NULL;
    }
    mimic_result r = MIMIC_OK;
    if (bad) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "write failed: %s", strerror(e));
    else if (rename(a->tmp, a->path) != 0)
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "cannot rename output: %s", strerror(errno));
    else {
        free(a->tmp);
        a->tmp = NULL;   /* renamed: nothing to remove */
    }
    mimic_atomic_cancel(a);
    return r;
}

int mimic_natural_cmp(const char *a, const char *b)
{
    while (*a && *b) {
        if (isdigit((unsigned char)*a) && isdigit((unsigned char)*b)) {
            while (*a == '0') a++;
            while (*b == '0') b++;
            size_t na = 0, nb = 0;
            while (isdigit((unsigned char)a[na])) na++;
            while (isdigit((unsigned char)b[nb])) nb++;
            if (na != nb) return na < nb ? -1 : 1;
            int c = strncmp(a, b, na);
            if (c) return c;
            a += na;
            b += nb;
        } else {
            if (*a != *b) return (unsigned char)*a < (unsigned char)*b ? -1 : 1;
            a++;
            b++;
        }
    }
    return (unsigned char)*a - (unsigned char)*b;
}

const char *mimic_path_ext(const char *path, char *buf, size_t n)
{
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    size_t k = 0;
    if (dot && (!slash || dot > slash))
        for (dot++; *dot && k + 1 < n; dot++) buf[k++] = (char)tolower((unsigned char)*dot);
    if (n) buf[k] = 0;
    return buf;
}

int mimic_is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

void mimic_set_name(char dst[MIMIC_NAME_MAX], const char *src, size_t len)
{
    size_t k = 0;
    while (k < len && k + 1 < MIMIC_NAME_MAX && src[k]) {
        dst[k] = src[k];
        k++;
    }
    dst[k] = 0;
}

uint32_t mimic_le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
uint16_t mimic_le16(const unsigned char *p) { return (uint16_t)(p[0] | p[1] << 8); }
uint32_t mimic_be32(const unsigned char *p)
{
    return (uint32_t)p[3] | (uint32_t)p[2] << 8 | (uint32_t)p[1] << 16 | (uint32_t)p[0] << 24;
}
float mimic_lef32(const unsigned char *p)
{
    uint32_t u = mimic_le32(p);
    float f;
    memcpy(&f, &u, 4);
    return f;
}
float mimic_bef32(const unsigned char *p)
{
    uint32_t u = mimic_be32(p);
    float f;
    memcpy(&f, &u, 4);
    return f;
}

void mimic_put_le32(unsigned char *p, uint32_t x)
{
    for (int i = 0; i < 4; i++) p[i] = (unsigned char)(x >> (8 * i));
}
void mimic_put_be32(unsigned char *p, uint32_t x)
{
    for (int i = 0; i < 4; i++) p[i] = (unsigned char)(x >> (24 - 8 * i));
}
void mimic_put_lef32(unsigned char *p, float f)
{
    uint32_t x;
    memcpy(&x, &f, sizeof x);
    mimic_put_le32(p, x);
}
void mimic_put_bef32(unsigned char *p, float f)
{
    uint32_t x;
    memcpy(&x, &f, sizeof x);
    mimic_put_be32(p, x);
}

int mimic_all_finite_d(const double *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}
int mimic_all_finite_f(const float *x, size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) return 0;
    return 1;
}

double mimic_smoothstep(double u)
{
    return u <= 0 ? 0 : u >= 1 ? 1 : u * u * (3 - 2 * u);
}
