/* Wavefront OBJ reader and writer (positions and polygons only).
 *
 * Reading keeps the file's vertex list in its raw order. Texture and normal
 * indices (v/t, v//n, v/t/n) are validated and dropped. 'g' and 'o' lines
 * start a new submesh. OBJ vertices are global, so a submesh's vertex range
 * is the range [min, max] of the vertices its polygons reference; when there
 * is one submesh it covers all vertices, and when the referenced ranges of
 * several submeshes overlap or are out of order (nothing contiguous to
 * describe) the mesh gets a single submesh "default" covering everything. */
#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

/* OBJ files larger than this are refused (the limit is far above any mesh
 * this library can retarget). */
#define OBJ_MAX_BYTES ((size_t)1 << 31)

/* Iterates over logical lines: physical lines (LF or CRLF) joined where one
 * ends with a backslash. The line is copied into *line (NUL-terminated);
 * *lineno receives the number of its first physical line. Returns 0 at the
 * end of the buffer, -1 when out of memory. */
typedef struct obj_lines {
    const char *buf;
    size_t len, pos;
    int next_lineno;
    char *line;
    size_t cap;
} obj_lines;

static int obj_next_line(obj_lines *L, int *lineno) {
    if (L->pos >= L->len) return 0;
    *lineno = L->next_lineno;
    size_t n = 0;
    for (;;) {
        size_t start = L->pos, end = start;
        while (end < L->len && L->buf[end] != '\n') end++;
        L->pos = end < L->len ? end + 1 : end;
        L->next_lineno++;
        size_t e = end;
        if (e > start && L->buf[e - 1] == '\r') e--;
        int cont = e > start && L->buf[e - 1] == '\\';
        if (cont) e--;
        if (n + (e - start) + 2 > L->cap) {
            size_t cap = (n + (e - start) + 2) * 2;
            char *p = realloc(L->line, cap);
            if (!p) return -1;
            L->line = p;
            L->cap = cap;
        }
        memcpy(L->line + n, L->buf + start, e - start);
        n += e - start;
        if (cont) L->line[n++] = ' ';   /* a continuation separates tokens */
        if (!cont || L->pos >= L->len) break;
    }
    L->line[n] = 0;
    return 1;
}

static const char *skip_ws(const char *s) {
    while (*s == ' ' || *s == '\t' || *s == '\v' || *s == '\f' || *s == '\r') s++;
    return s;
}

/* 1 if s starts with keyword kw followed by whitespace or the end. */
static int is_kw(const char *s, const char *kw) {
    size_t n = strlen(kw);
    return strncmp(s, kw, n) == 0 && (s[n] == 0 || isspace((unsigned char)s[n]));
}

/* Parses one OBJ index (a signed decimal integer; 0 is refused by resolve,
 * so that errors come in file order with their line) at *s. */
static int parse_index(const char **s, long *out) {
    char *end;
    errno = 0;
    long x = strtol(*s, &end, 10);
    if (end == *s || errno || x > INT_MAX || x < -INT_MAX) return 0;
    *s = end;
    *out = x;
    return 1;
}

/* Resolves a 1-based or negative (relative to the n elements defined so far)
 * index against total; returns the 0-based index or -1 when out of range. */
static long resolve(long x, long sofar, long total) {
    if (x == 0) return -1;
    long i = x > 0 ? x - 1 : sofar + x;
    return (i >= 0 && i < total) ? i : -1;
}

typedef struct obj_counts {
    long nv, nvt, nvn, nface, ncorner, ngroup;
} obj_counts;

typedef struct obj_sub {
    char name[MIMIC_NAME_MAX];
    int first_poly, poly_count;
    int vmin, vmax;
} obj_sub;

/* Sets the name of a 'g'/'o' submesh from the rest of its line. */
static void group_name(char dst[MIMIC_NAME_MAX], const char *rest) {
    rest = skip_ws(rest);
    size_t n = strlen(rest);
    while (n > 0 && isspace((unsigned char)rest[n - 1])) n--;
    if (n == 0) mimic_set_name(dst, "default", 7);
    else mimic_set_name(dst, rest, n);
}

/* One pass over the file. With m == NULL it only counts (pass 1, into c);
 * otherwise it fills m and subs using the counts of pass 1 (total, in c). */
static mimic_result obj_pass(const char *buf, size_t len, obj_counts *c, mimic_mesh *m,
                             obj_sub *subs, int *nsubs, mimic_error *err) {
    obj_lines L = {buf, len, 0, 1, NULL, 0};
    obj_counts k = {0, 0, 0, 0, 0, 0};
    mimic_result rc = MIMIC_OK;
    int lineno, r;
    if (subs) {
        *nsubs = 1;
        memset(&subs[0], 0, sizeof subs[0]);
        mimic_set_name(subs[0].name, "default", 7);
        subs[0].vmin = INT_MAX;
        subs[0].vmax = -1;
    }
    while ((r = obj_next_line(&L, &lineno)) > 0) {
        const char *s = skip_ws(L.line);
        if (*s == 0 || *s == '#') continue;
        if (is_kw(s, "v")) {
            s += 1;
            double x[3];
            for (int i = 0; i < 3; i++) {
                char *end;
                s = skip_ws(s);
                x[i] = strtod(s, &end);
                if (end == s || (*end && !isspace((unsigned char)*end))) {
                    rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: bad vertex coordinate", lineno);
                    goto done;
                }
                if (!isfinite(x[i])) {
                    rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: vertex coordinate is not finite",
                                    lineno);
                    goto done;
                }
                s = end;
            }
            if (m) memcpy(m->v + 3 * k.nv, x, sizeof x);
            k.nv++;
        } else if (is_kw(s, "vt")) {
            k.nvt++;
        } else if (is_kw(s, "vn")) {
            k.nvn++;
        } else if (is_kw(s, "f")) {
            s += 1;
            long corners = 0;
            for (;;) {
                s = skip_ws(s);
                if (*s == 0) break;
                long vi, ti, ni;
                if (!parse_index(&s, &vi)) goto bad_face;
                if (*s == '/') {
                    s++;
                    if (*s != '/') {
                        if (!parse_index(&s, &ti)) goto bad_face;
                        if (m && resolve(ti, k.nvt, c->nvt) < 0) {
                            rc = mimic_fail(err, MIMIC_ERR_INPUT,
                                            "line %d: texture index %ld out of range (%ld vt)",
                                            lineno, ti, c->nvt);
                            goto done;
                        }
                    }
                    if (*s == '/') {
                        s++;
                        if (!parse_index(&s, &ni)) goto bad_face;
                        if (m && resolve(ni, k.nvn, c->nvn) < 0) {
                            rc = mimic_fail(err, MIMIC_ERR_INPUT,
                                            "line %d: normal index %ld out of range (%ld vn)",
                                            lineno, ni, c->nvn);
                            goto done;
                        }
                    }
                }
                if (*s && !isspace((unsigned char)*s)) goto bad_face;
                if (m) {
                    long i = resolve(vi, k.nv, c->nv);
                    if (i < 0) {
                        rc = mimic_fail(err, MIMIC_ERR_INPUT,
                                        "line %d: vertex index %ld out of range (%ld vertices)",
                                        lineno, vi, c->nv);
                        goto done;
                    }
                    m->poly_idx[k.ncorner + corners] = (int)i;
                    obj_sub *g = &subs[*nsubs - 1];
                    if (i < g->vmin) g->vmin = (int)i;
                    if (i > g->vmax) g->vmax = (int)i;
                }
                corners++;
            }
            if (corners < 3) {
                rc = mimic_fail(err, MIMIC_ERR_INPUT,
                                "line %d: face with %ld vertices (at least 3 needed)", lineno, corners);
                goto done;
            }
            k.ncorner += corners;
            k.nface++;
            if (m) {
                m->poly_start[k.nface] = (int)k.ncorner;
                subs[*nsubs - 1].poly_count++;
            }
            if (k.nface > MIMIC_MAX_COUNT || k.ncorner > MIMIC_MAX_COUNT) {
                rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: too many faces", lineno);
                goto done;
            }
        } else if (is_kw(s, "g") || is_kw(s, "o")) {
            if (subs) {
                obj_sub *g = &subs[*nsubs - 1];
                if (g->poly_count > 0) {   /* empty groups are renamed, not kept */
                    g = &subs[(*nsubs)++];
                    memset(g, 0, sizeof *g);
                    g->first_poly = (int)k.nface;
                    g->vmin = INT_MAX;
                    g->vmax = -1;
                }
                group_name(g->name, s + 1);
            }
            k.ngroup++;
        }
        /* Other statements (vp, l, p, s, usemtl, mtllib, curves…) do not
         * affect the polygon mesh. */
        if (k.nv > MIMIC_MAX_COUNT) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: too many vertices", lineno);
            goto done;
        }
        continue;
    bad_face:
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "line %d: bad face index", lineno);
        goto done;
    }
    if (r < 0) rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    else if (!m) *c = k;
done:
    free(L.line);
    return rc;
}

/* Converts the groups of pass 2 into submeshes (see the file comment). */
static mimic_result obj_submeshes(mimic_mesh *m, const obj_sub *subs, int nsubs,
                                  mimic_error *err) {
    int n = 0, contiguous = 1, prev_max = -1;
    for (int i = 0; i < nsubs; i++) {
        if (subs[i].poly_count == 0) continue;
        if (subs[i].vmin <= prev_max) contiguous = 0;
        prev_max = subs[i].vmax;
        n++;
    }
    if (n <= 1 || !contiguous) n = 1;
    m->sub = mimic_calloc((size_t)n, sizeof *m->sub);
    if (!m->sub) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    m->nsub = n;
    if (n == 1) {
        const char *name = "default";
        for (int i = 0; i < nsubs && contiguous; i++)
            if (subs[i].poly_count > 0) name = subs[i].name;
        mimic_set_name(m->sub[0].name, name, strlen(name));
        m->sub[0].vertex_count = m->nv;
        m->sub[0].poly_count = m->npoly;
        return MIMIC_OK;
    }
    int j = 0;
    for (int i = 0; i < nsubs; i++) {
        if (subs[i].poly_count == 0) continue;
        mimic_submesh *s = &m->sub[j++];
        memcpy(s->name, subs[i].name, sizeof s->name);
        s->first_vertex = subs[i].vmin;
        s->vertex_count = subs[i].vmax - subs[i].vmin + 1;
        s->first_poly = subs[i].first_poly;
        s->poly_count = subs[i].poly_count;
    }
    return MIMIC_OK;
}

mimic_result mimic_read_obj(const char *path, mimic_mesh *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result rc = mimic_read_file(path, OBJ_MAX_BYTES, 0, &buf, &len, err);
    if (rc) return rc;
    mimic_mesh m;
    memset(&m, 0, sizeof m);
    obj_sub *subs = NULL;
    int nsubs = 0;
    obj_counts c;
    if (memchr(buf, 0, len)) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "not a text file (contains NUL bytes)");
        goto done;
    }
    rc = obj_pass((const char *)buf, len, &c, NULL, NULL, NULL, err);
    if (rc) goto done;
    if (c.nv == 0 || c.nface == 0) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "no %s", c.nv == 0 ? "vertices (v lines)"
                                                              : "faces (f lines)");
        goto done;
    }
    m.nv = (int)c.nv;
    m.npoly = (int)c.nface;
    m.v = mimic_calloc((size_t)c.nv * 3, sizeof *m.v);
    m.poly_start = mimic_calloc((size_t)c.nface + 1, sizeof *m.poly_start);
    m.poly_idx = mimic_calloc((size_t)c.ncorner, sizeof *m.poly_idx);
    subs = mimic_calloc((size_t)c.ngroup + 1, sizeof *subs);
    if (!m.v || !m.poly_start || !m.poly_idx || !subs) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    rc = obj_pass((const char *)buf, len, &c, &m, subs, &nsubs, err);
    if (!rc) rc = obj_submeshes(&m, subs, nsubs, err);
    if (!rc) rc = mimic_mesh_finish(&m, err);
done:
    free(buf);
    free(subs);
    if (rc) mimic_mesh_free(&m);
    else *out = m;
    return rc;
}

/* Writes the name of a submesh with whitespace replaced, so that the 'o'
 * line reads back as the same name. */
static void write_name(FILE *f, const char *name) {
    fputs("o ", f);
    if (!name[0]) fputs("default", f);
    for (const char *p = name; *p; p++)
        fputc(isspace((unsigned char)*p) || !isprint((unsigned char)*p) ? '_' : *p, f);
    fputc('\n', f);
}

mimic_result mimic_write_obj(const char *path, const mimic_mesh *m, const float *pos,
                             mimic_error *err) {
    if (!m || m->nv <= 0 || (!pos && !m->v) || m->npoly < 0 || (m->npoly > 0 &&
        (!m->poly_start || !m->poly_idx)))
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_obj: empty or incomplete mesh");
    size_t n3 = (size_t)m->nv * 3;
    if (pos ? !mimic_all_finite_f(pos, n3) : !mimic_all_finite_d(m->v, n3))
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_obj: positions are not finite");
    for (int p = 0; p < m->npoly; p++) {
        if (m->poly_start[p + 1] - m->poly_start[p] < 3)
            return mimic_fail(err, MIMIC_ERR_USAGE, "write_obj: polygon %d has fewer than 3 vertices", p);
        for (int j = m->poly_start[p]; j < m->poly_start[p + 1]; j++)
            if (m->poly_idx[j] < 0 || m->poly_idx[j] >= m->nv)
                return mimic_fail(err, MIMIC_ERR_USAGE, "write_obj: polygon %d has a bad index", p);
    }
    mimic_atomic out;
    mimic_result r = mimic_atomic_begin(&out, path, err);
    if (r) return r;
    FILE *f = out.f;
    fprintf(f, "# mimic %s: %d vertices, %d polygons\n", MIMIC_VERSION, m->nv, m->npoly);
    /* %.9g round-trips a float and %.17g a double exactly. */
    for (int i = 0; i < m->nv; i++) {
        if (pos)
            fprintf(f, "v %.9g %.9g %.9g\n", pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
        else
            fprintf(f, "v %.17g %.17g %.17g\n", m->v[3 * i], m->v[3 * i + 1], m->v[3 * i + 2]);
    }
    /* An 'o' line before the first polygon of each submesh; polygons keep
     * their order, so the file reads back with the same polygons. */
    int *label = mimic_calloc((size_t)m->npoly + 1, sizeof *label);
    if (!label) {
        mimic_atomic_cancel(&out);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    for (int s = 0; s < m->nsub && m->sub; s++)
        if (m->sub[s].poly_count > 0 && m->sub[s].first_poly >= 0 &&
            m->sub[s].first_poly < m->npoly && !label[m->sub[s].first_poly])
            label[m->sub[s].first_poly] = s + 1;
    for (int p = 0; p < m->npoly; p++) {
        if (label[p]) write_name(f, m->sub[label[p] - 1].name);
        fputc('f', f);
        for (int j = m->poly_start[p]; j < m->poly_start[p + 1]; j++)
            fprintf(f, " %d", m->poly_idx[j] + 1);
        fputc('\n', f);
    }
    free(label);
    return mimic_atomic_end(&out, ferror(f), err);
}
