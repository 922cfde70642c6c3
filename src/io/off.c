/* Geomview OFF reader (ascii): "OFF" and its C/N/ST variants (COFF, NOFF,
 * CNOFF, STOFF…), '#' comments. Each vertex is read from its own line (the
 * first three numbers; colours and normals that follow are ignored), each
 * face "n i1 … in" likewise (trailing face colours ignored). */
#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

#define OFF_MAX_BYTES ((size_t)1 << 31)

typedef struct off_lines {
    char *buf;      /* modified in place: comments and line ends become NUL */
    size_t len, pos;
    int lineno;
} off_lines;

/* Next line that is not blank after removing its comment, or NULL. */
static char *off_next(off_lines *L) {
    while (L->pos < L->len) {
        char *s = L->buf + L->pos;
        char *nl = memchr(s, '\n', L->len - L->pos);
        size_t n = nl ? (size_t)(nl - s) : L->len - L->pos;
        s[n] = 0;
        L->pos += n + 1;
        L->lineno++;
        char *hash = strchr(s, '#');
        if (hash) *hash = 0;
        while (isspace((unsigned char)*s)) s++;
        if (*s) return s;
    }
    return NULL;
}

/* Parses up to n numbers from s; returns how many were read (stopping at
 * the first token that is not a number). */
static int off_numbers(const char *s, double *x, int n, const char **rest) {
    int k = 0;
    while (k < n) {
        char *end;
        while (isspace((unsigned char)*s)) s++;
        if (!*s) break;
        x[k] = strtod(s, &end);
        if (end == s || (*end && !isspace((unsigned char)*end))) break;
        s = end;
        k++;
    }
    if (rest) *rest = s;
    return k;
}

mimic_result mimic_read_off(const char *path, mimic_mesh *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result rc = mimic_read_file(path, OFF_MAX_BYTES, 0, &buf, &len, err);
    if (rc) return rc;
    mimic_mesh m;
    memset(&m, 0, sizeof m);
    off_lines L = {(char *)buf, len, 0, 0};
    if (memchr(buf, 0, len)) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "not a text OFF file (contains NUL bytes)");
        goto done;
    }
    char *s = off_next(&L);
    /* Header keyword: [ST][C][N][4][n]OFF; 4 and n (other dimensions) are
     * refused. The counts may follow on the same line. */
    const char *kw = s ? s : "";
    size_t kl = 0;
    while (kw[kl] && !isspace((unsigned char)kw[kl])) kl++;
    if (kl < 3 || strncmp(kw + kl - 3, "OFF", 3) != 0 ||
        strspn(kw, "STCN") != kl - 3) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "not an OFF file (no OFF header)");
        goto done;
    }
    const char *cnt = kw + kl;
    while (isspace((unsigned char)*cnt)) cnt++;
    if (strncmp(cnt, "BINARY", 6) == 0) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "binary OFF is not supported");
        goto done;
    }
    if (!*cnt) cnt = off_next(&L);
    double c[3];
    if (!cnt || off_numbers(cnt, c, 3, NULL) < 2) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "OFF header without vertex and face counts");
        goto done;
    }
    /* Each vertex line takes at least 6 bytes ("0 0 0\n"), each face 8. */
    if (!(c[0] >= 1 && c[1] >= 1 && c[0] == floor(c[0]) && c[1] == floor(c[1])) ||
        c[0] > (double)len / 6 || c[1] > (double)len / 8 || c[0] + c[1] > (double)len / 6) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "OFF counts %.0f vertices, %.0f faces do not fit the file",
                        c[0], c[1]);
        goto done;
    }
    m.nv = (int)c[0];
    m.npoly = (int)c[1];
    size_t cap = (size_t)m.npoly * 3, ncorner = 0;
    m.v = mimic_calloc((size_t)m.nv * 3, sizeof *m.v);
    m.poly_start = mimic_calloc((size_t)m.npoly + 1, sizeof *m.poly_start);
    m.poly_idx = mimic_calloc(cap, sizeof *m.poly_idx);
    m.sub = mimic_calloc(1, sizeof *m.sub);
    if (!m.v || !m.poly_start || !m.poly_idx || !m.sub) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    for (int i = 0; i < m.nv; i++) {
        s = off_next(&L);
        if (!s) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "OFF file ends after %d of %d vertices", i, m.nv);
            goto done;
        }
        if (off_numbers(s, m.v + 3 * i, 3, NULL) != 3) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: bad vertex", L.lineno);
            goto done;
        }
        if (!mimic_all_finite_d(m.v + 3 * i, 3)) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: vertex coordinate is not finite", L.lineno);
            goto done;
        }
    }
    for (int f = 0; f < m.npoly; f++) {
        s = off_next(&L);
        if (!s) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "OFF file ends after %d of %d faces", f, m.npoly);
            goto done;
        }
        char *end;
        errno = 0;
        long n = strtol(s, &end, 10);
        if (end == s || errno || (*end && !isspace((unsigned char)*end))) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: bad face", L.lineno);
            goto done;
        }
        if (n < 3) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: face with %ld vertices (at least 3 needed)",
                            L.lineno, n);
            goto done;
        }
        /* Each index takes at least two characters of this line. */
        if ((size_t)n > strlen(end) / 2) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: face has fewer than %ld indices",
                            L.lineno, n);
            goto done;
        }
        if ((size_t)n > cap - ncorner) {
            size_t ncap = (ncorner + (size_t)n) * 2;
            int *pi = mimic_realloc(m.poly_idx, ncap, sizeof *pi);
            if (!pi) {
                rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
                goto done;
            }
            m.poly_idx = pi;
            cap = ncap;
        }
        const char *p = end;
        for (long q = 0; q < n; q++) {
            errno = 0;
            long vi = strtol(p, &end, 10);
            if (end == p || errno || (*end && !isspace((unsigned char)*end))) {
                rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: bad face index", L.lineno);
                goto done;
            }
            if (vi < 0 || vi >= m.nv) {
                rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: vertex index %ld out of range (%d vertices)",
                                L.lineno, vi, m.nv);
                goto done;
            }
            m.poly_idx[ncorner++] = (int)vi;
            p = end;
        }
        m.poly_start[f + 1] = (int)ncorner;
    }
    mimic_set_name(m.sub[0].name, "default", 7);
    m.nsub = 1;
    m.sub[0].vertex_count = m.nv;
    m.sub[0].poly_count = m.npoly;
    rc = mimic_mesh_finish(&m, err);
done:
    free(buf);
    if (rc) mimic_mesh_free(&m);
    else *out = m;
    return rc;
}
