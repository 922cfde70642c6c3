/* Stanford PLY reader: ascii, binary_little_endian and binary_big_endian.
 *
 * Uses the "vertex" element's x, y, z (any scalar type) and the "face"
 * element's vertex_indices / vertex_index list; every other element and
 * property is read past. The header's counts are checked against the size
 * of the data before anything is allocated. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

#define PLY_MAX_BYTES ((size_t)1 << 31)
/* Limits of the header, far above real files (a handful of each). */
#define PLY_MAX_ELEMENTS 64
#define PLY_MAX_PROPS 256

typedef enum { PLY_ASCII, PLY_LE, PLY_BE } ply_format;

typedef enum { T_NONE, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 } ply_type;

typedef struct ply_prop {
    char name[MIMIC_NAME_MAX];
    ply_type type;        /* value type */
    ply_type count_type;  /* T_NONE: a scalar; else a list with this count type */
} ply_prop;

typedef struct ply_element {
    char name[MIMIC_NAME_MAX];
    long count;
    int nprops;
    ply_prop *props;      /* nprops entries of the header's property table */
} ply_element;

typedef struct ply_reader {
    const unsigned char *buf;
    size_t len, pos;
    ply_format fmt;
} ply_reader;

static int type_size(ply_type t) {
    static const int size[] = {0, 1, 1, 2, 2, 4, 4, 4, 8};
    return size[t];
}

static ply_type parse_type(const char *s) {
    static const struct { const char *name; ply_type t; } names[] = {
        {"char", T_I8},    {"int8", T_I8},    {"uchar", T_U8},   {"uint8", T_U8},
        {"short", T_I16},  {"int16", T_I16},  {"ushort", T_U16}, {"uint16", T_U16},
        {"int", T_I32},    {"int32", T_I32},  {"uint", T_U32},   {"uint32", T_U32},
        {"float", T_F32},  {"float32", T_F32}, {"double", T_F64}, {"float64", T_F64}};
    for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
        if (strcmp(s, names[i].name) == 0) return names[i].t;
    return T_NONE;
}

static uint64_t load_u64(const unsigned char *p, int big) {
    uint64_t x = 0;
    for (int i = 0; i < 8; i++) x |= (uint64_t)p[big ? 7 - i : i] << (8 * i);
    return x;
}

/* Reads one value of type t into *x. Returns 0 when the data ends or (ascii)
 * the token is not a number. */
static int ply_read(ply_reader *r, ply_type t, double *x) {
    if (r->fmt == PLY_ASCII) {
        while (r->pos < r->len && isspace(r->buf[r->pos])) r->pos++;
        if (r->pos >= r->len) return 0;
        const char *s = (const char *)r->buf + r->pos;
        char *end;
        double v = strtod(s, &end);
        if (end == s || (*end && !isspace((unsigned char)*end))) return 0;
        r->pos += (size_t)(end - s);
        if (t != T_F32 && t != T_F64 && v != floor(v)) return 0;   /* integer types */
        *x = v;
        return 1;
    }
    size_t n = (size_t)type_size(t);
    if (r->len - r->pos < n) return 0;
    const unsigned char *p = r->buf + r->pos;
    int big = r->fmt == PLY_BE;
    r->pos += n;
    uint32_t u;
    switch (t) {
    case T_I8: *x = (int8_t)p[0]; return 1;
    case T_U8: *x = p[0]; return 1;
    case T_I16:
    case T_U16:
        u = big ? (uint32_t)p[0] << 8 | p[1] : (uint32_t)p[1] << 8 | p[0];
        *x = t == T_I16 ? (double)(int16_t)(uint16_t)u : (double)u;
        return 1;
    case T_I32: *x = (int32_t)(big ? mimic_be32(p) : mimic_le32(p)); return 1;
    case T_U32: *x = big ? mimic_be32(p) : mimic_le32(p); return 1;
    case T_F32: *x = big ? mimic_bef32(p) : mimic_lef32(p); return 1;
    case T_F64: {
        uint64_t b = load_u64(p, big);
        double d;
        memcpy(&d, &b, sizeof d);
        *x = d;
        return 1;
    }
    default: return 0;
    }
}

/* Reads a list count: a non-negative integer. */
static int ply_read_count(ply_reader *r, ply_type t, long *n) {
    double x;
    if (!ply_read(r, t, &x) || !(x >= 0) || x > MIMIC_MAX_COUNT) return 0;
    *n = (long)x;
    return 1;
}

/* Splits the header (NUL-terminated copy, lines) into elements; el and
 * props have room for one entry per line of the header. */
static mimic_result ply_header(char *hdr, ply_format *fmt, ply_element *el, int *nel,
                               ply_prop *props, mimic_error *err) {
    int have_format = 0, nprops = 0;
    *nel = 0;
    char *save = NULL;
    int first = 1;
    for (char *line = strtok_r(hdr, "\n", &save); line; line = strtok_r(NULL, "\n", &save)) {
        size_t n = strlen(line);
        if (n && line[n - 1] == '\r') line[--n] = 0;
        char *tok[6] = {0};
        int nt = 0;
        char *s2 = NULL;
        for (char *t = strtok_r(line, " \t", &s2); t && nt < 6; t = strtok_r(NULL, " \t", &s2))
            tok[nt++] = t;
        if (first) {
            first = 0;
            if (nt != 1 || strcmp(tok[0], "ply") != 0)
                return mimic_fail(err, MIMIC_ERR_INPUT, "not a PLY file (no 'ply' line)");
            continue;
        }
        if (nt == 0 || strcmp(tok[0], "comment") == 0 || strcmp(tok[0], "obj_info") == 0)
            continue;
        if (strcmp(tok[0], "format") == 0) {
            if (nt < 3 || strcmp(tok[2], "1.0") != 0)
                return mimic_fail(err, MIMIC_ERR_INPUT, "unsupported PLY format line");
            if (strcmp(tok[1], "ascii") == 0) *fmt = PLY_ASCII;
            else if (strcmp(tok[1], "binary_little_endian") == 0) *fmt = PLY_LE;
            else if (strcmp(tok[1], "binary_big_endian") == 0) *fmt = PLY_BE;
            else return mimic_fail(err, MIMIC_ERR_INPUT, "unknown PLY format '%s'", tok[1]);
            have_format = 1;
        } else if (strcmp(tok[0], "element") == 0) {
            char *end;
            long count = nt == 3 ? strtol(tok[2], &end, 10) : -1;
            if (nt != 3 || *end || count < 0 || count > MIMIC_MAX_COUNT)
                return mimic_fail(err, MIMIC_ERR_INPUT, "bad PLY element line");
            if (*nel == PLY_MAX_ELEMENTS)
                return mimic_fail(err, MIMIC_ERR_INPUT, "more than %d PLY elements",
                                  PLY_MAX_ELEMENTS);
            ply_element *e = &el[(*nel)++];
            mimic_set_name(e->name, tok[1], strlen(tok[1]));
            e->count = count;
            e->nprops = 0;
            e->props = props + nprops;
        } else if (strcmp(tok[0], "property") == 0) {
            if (*nel == 0) return mimic_fail(err, MIMIC_ERR_INPUT, "PLY property before any element");
            ply_element *e = &el[*nel - 1];
            if (e->nprops == PLY_MAX_PROPS)
                return mimic_fail(err, MIMIC_ERR_INPUT, "more than %d properties in PLY element",
                                  PLY_MAX_PROPS);
            ply_prop *p = &e->props[e->nprops];
            if (nt == 5 && strcmp(tok[1], "list") == 0) {
                p->count_type = parse_type(tok[2]);
                p->type = parse_type(tok[3]);
                if (p->count_type == T_F32 || p->count_type == T_F64)
                    return mimic_fail(err, MIMIC_ERR_INPUT, "PLY list count of a float type");
                mimic_set_name(p->name, tok[4], strlen(tok[4]));
            } else if (nt == 3) {
                p->count_type = T_NONE;
                p->type = parse_type(tok[1]);
                mimic_set_name(p->name, tok[2], strlen(tok[2]));
            } else {
                return mimic_fail(err, MIMIC_ERR_INPUT, "bad PLY property line");
            }
            if (p->type == T_NONE || (nt == 5 && p->count_type == T_NONE))
                return mimic_fail(err, MIMIC_ERR_INPUT, "unknown PLY property type");
            e->nprops++;
            nprops++;
        }
        /* Other lines are ignored: old Blender exporters wrote a comment
         * without the "comment" keyword. */
    }
    if (!have_format) return mimic_fail(err, MIMIC_ERR_INPUT, "PLY header without a format line");
    return MIMIC_OK;
}

static int find_prop(const ply_element *e, const char *name) {
    for (int i = 0; i < e->nprops; i++)
        if (strcmp(e->props[i].name, name) == 0) return i;
    return -1;
}

/* Fewest bytes one item of e occupies: binary, with empty lists (face lists
 * need at least 3 entries); ascii, one character and one separator per value. */
static size_t min_item_bytes(const ply_element *e, ply_format fmt, int face_list) {
    size_t n = 0;
    for (int i = 0; i < e->nprops; i++) {
        const ply_prop *p = &e->props[i];
        int entries = i == face_list ? 3 : 0;
        if (fmt == PLY_ASCII) n += 2 * (size_t)(1 + (p->count_type != T_NONE ? entries : 0));
        else if (p->count_type == T_NONE) n += (size_t)type_size(p->type);
        else n += (size_t)type_size(p->count_type) + (size_t)entries * (size_t)type_size(p->type);
    }
    return n;
}

mimic_result mimic_read_ply(const char *path, mimic_mesh *out, mimic_error *err) {
    memset(out, 0, sizeof *out);
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result rc = mimic_read_file(path, PLY_MAX_BYTES, 0, &buf, &len, err);
    if (rc) return rc;
    mimic_mesh m;
    memset(&m, 0, sizeof m);
    char *hdr = NULL;
    ply_element *el = NULL;
    ply_prop *props = NULL;
    if (len < 4 || memcmp(buf, "ply", 3) != 0 || (buf[3] != '\n' && buf[3] != '\r')) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "not a PLY file (no 'ply' line)");
        goto done;
    }
    /* The header ends at the line "end_header"; binary data starts after its
     * line feed. */
    size_t hend = 0, data = 0;
    for (size_t i = 0; i + 10 <= len; i++) {
        if ((i == 0 || buf[i - 1] == '\n') && memcmp(buf + i, "end_header", 10) == 0) {
            size_t j = i + 10;
            if (j < len && buf[j] == '\r') j++;
            if (j < len && buf[j] == '\n') {
                hend = i;
                data = j + 1;
                break;
            }
        }
    }
    if (!data) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY header without end_header");
        goto done;
    }
    hdr = malloc(hend + 1);
    if (!hdr) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    memcpy(hdr, buf, hend);
    hdr[hend] = 0;
    if (strlen(hdr) != hend) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY header contains NUL bytes");
        goto done;
    }
    /* Sized by the header's lines, not by the limits: a fixed table of
     * PLY_MAX_ELEMENTS x PLY_MAX_PROPS (1.2 MB) zeroed per file made small
     * files 20x slower to read. */
    size_t nlines = 1;
    for (const char *c = hdr; (c = strchr(c, '\n')); c++) nlines++;
    el = malloc(nlines * sizeof *el);
    props = malloc(nlines * sizeof *props);
    if (!el || !props) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    ply_format fmt = PLY_ASCII;
    int nel = 0;
    rc = ply_header(hdr, &fmt, el, &nel, props, err);
    if (rc) goto done;
    if (fmt == PLY_ASCII && memchr(buf + data, 0, len - data)) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "ascii PLY data contains NUL bytes");
        goto done;
    }

    int ev = -1, ef = -1, px = -1, py = -1, pz = -1, pf = -1;
    for (int i = 0; i < nel; i++) {
        if (strcmp(el[i].name, "vertex") == 0 && ev < 0) ev = i;
        if (strcmp(el[i].name, "face") == 0 && ef < 0) ef = i;
    }
    if (ev < 0 || ef < 0 || el[ev].count == 0 || el[ef].count == 0) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY file without %s", ev < 0 || !el[ev].count
                                                                      ? "vertices" : "faces");
        goto done;
    }
    px = find_prop(&el[ev], "x");
    py = find_prop(&el[ev], "y");
    pz = find_prop(&el[ev], "z");
    pf = find_prop(&el[ef], "vertex_indices");
    if (pf < 0) pf = find_prop(&el[ef], "vertex_index");
    if (px < 0 || py < 0 || pz < 0 || el[ev].props[px].count_type != T_NONE ||
        el[ev].props[py].count_type != T_NONE || el[ev].props[pz].count_type != T_NONE) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY vertex element without scalar x, y, z");
        goto done;
    }
    if (pf < 0 || el[ef].props[pf].count_type == T_NONE ||
        el[ef].props[pf].type == T_F32 || el[ef].props[pf].type == T_F64) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY face element without an integer vertex_indices list");
        goto done;
    }
    /* Every element's items must fit in the data: bounds every allocation
     * below by the file size. */
    size_t need = 0;
    for (int i = 0; i < nel; i++) {
        size_t b = min_item_bytes(&el[i], fmt, i == ef ? pf : -1);
        if (b && (size_t)el[i].count > (len - data + 1) / b) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY element '%s' count %ld exceeds the file size",
                            el[i].name, el[i].count);
            goto done;
        }
        need += (size_t)el[i].count * b;
        if (need > len - data + 1) {
            rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY element counts exceed the file size");
            goto done;
        }
    }
    m.nv = (int)el[ev].count;
    m.npoly = (int)el[ef].count;
    size_t cap = (size_t)m.npoly * 3, ncorner = 0;
    m.v = mimic_calloc((size_t)m.nv * 3, sizeof *m.v);
    m.poly_start = mimic_calloc((size_t)m.npoly + 1, sizeof *m.poly_start);
    m.poly_idx = mimic_calloc(cap, sizeof *m.poly_idx);
    m.sub = mimic_calloc(1, sizeof *m.sub);
    if (!m.v || !m.poly_start || !m.poly_idx || !m.sub) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }

    ply_reader r = {buf, len, data, fmt};
    for (int i = 0; i < nel; i++) {
        const ply_element *e = &el[i];
        for (long k = 0; k < e->count; k++) {
            for (int j = 0; j < e->nprops; j++) {
                const ply_prop *p = &e->props[j];
                double x;
                if (p->count_type == T_NONE) {
                    if (!ply_read(&r, p->type, &x)) goto truncated;
                    if (i == ev && (j == px || j == py || j == pz)) {
                        if (!isfinite(x)) {
                            rc = mimic_fail(err, MIMIC_ERR_INPUT, "vertex %ld: coordinate is not finite", k);
                            goto done;
                        }
                        m.v[3 * k + (j == px ? 0 : j == py ? 1 : 2)] = x;
                    }
                    continue;
                }
                long n;
                if (!ply_read_count(&r, p->count_type, &n)) goto truncated;
                int is_face = i == ef && j == pf;
                if (is_face && n < 3) {
                    rc = mimic_fail(err, MIMIC_ERR_INPUT, "face %ld has %ld vertices (at least 3 needed)",
                                    k, n);
                    goto done;
                }
                if (is_face && (size_t)n > cap - ncorner) {
                    /* Each entry occupies data bytes, so n is bounded by the file. */
                    if ((size_t)n > len - r.pos || ncorner + (size_t)n > MIMIC_MAX_COUNT) goto truncated;
                    size_t ncap = (ncorner + (size_t)n) * 2;
                    int *pi = mimic_realloc(m.poly_idx, ncap, sizeof *pi);
                    if (!pi) {
                        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
                        goto done;
                    }
                    m.poly_idx = pi;
                    cap = ncap;
                }
                for (long q = 0; q < n; q++) {
                    if (!ply_read(&r, p->type, &x)) goto truncated;
                    if (!is_face) continue;
                    if (!(x >= 0 && x < m.nv)) {
                        rc = mimic_fail(err, MIMIC_ERR_INPUT, "face %ld: vertex index %.0f out of range (%d vertices)",
                                        k, x, m.nv);
                        goto done;
                    }
                    m.poly_idx[ncorner++] = (int)x;
                }
                if (is_face) m.poly_start[k + 1] = (int)ncorner;
            }
        }
    }
    mimic_set_name(m.sub[0].name, "default", 7);
    m.nsub = 1;
    m.sub[0].vertex_count = m.nv;
    m.sub[0].poly_count = m.npoly;
    rc = mimic_mesh_finish(&m, err);
    goto done;
truncated:
    rc = mimic_fail(err, MIMIC_ERR_INPUT, "PLY data truncated or malformed at byte %zu", r.pos);
done:
    free(buf);
    free(hdr);
    free(el);
    free(props);
    if (rc) mimic_mesh_free(&m);
    else *out = m;
    return rc;
}
