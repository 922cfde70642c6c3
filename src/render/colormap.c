#include "render/colormap.h"
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"
#include "geometry/union_find.h"

const unsigned char mimic_color_grey[3] = {190, 190, 190};

/* Tableau 10 and two more; none near white, so silhouettes on the white
 * background stay separable by colour alone. */
static const unsigned char palette[12][3] = {
    {78, 121, 167}, {242, 142, 43}, {225, 87, 89}, {118, 183, 178},
    {89, 161, 79}, {237, 201, 72}, {176, 122, 161}, {255, 157, 167},
    {156, 117, 95}, {110, 110, 110}, {31, 119, 180}, {148, 103, 189}};

void mimic_color_label(int k, unsigned char rgb[3]) {
    if (k < 0) { memcpy(rgb, mimic_color_grey, 3); return; }
    memcpy(rgb, palette[k % 12], 3);
}

static double clamp01(double x) { return x < 0 ? 0 : x > 1 ? 1 : x; }

void mimic_color_error(double value, double max, unsigned char rgb[3]) {
    /* Jet's middle 3/4: pure blue at 0, pure red at max (its dark ends are
     * hard to tell from shading). */
    double t = 0.125 + 0.75 * (isfinite(value) && max > 0 ? clamp01(value / max) : 1.0);
    double r = clamp01(1.5 - fabs(4 * t - 3));
    double g = clamp01(1.5 - fabs(4 * t - 2));
    double b = clamp01(1.5 - fabs(4 * t - 1));
    rgb[0] = (unsigned char)lround(255 * r);
    rgb[1] = (unsigned char)lround(255 * g);
    rgb[2] = (unsigned char)lround(255 * b);
}

void mimic_colorize(mimic_color_mode mode, const float *values, int nv, double max,
                    unsigned char *rgb) {
    static const unsigned char red[3] = {220, 30, 30};
    for (int i = 0; i < nv; i++) {
        unsigned char *c = rgb + 3 * (size_t)i;
        switch (mode) {
        case MIMIC_COLOR_PARTS: {
            float v = values[i];
            mimic_color_label(isfinite(v) && fabsf(v) < 1e9f ? (int)lroundf(v) : -1, c);
            break;
        }
        case MIMIC_COLOR_ERROR: mimic_color_error(values[i], max, c); break;
        case MIMIC_COLOR_PENETRATION: memcpy(c, values[i] != 0 ? red : mimic_color_grey, 3); break;
        default: memcpy(c, mimic_color_grey, 3); break;
        }
    }
}

int mimic_color_mode_parse(const char *s) {
    static const char *names[] = {"plain", "parts", "error", "penetration"};
    for (int k = 0; k < 4; k++)
        if (!strcmp(s, names[k])) return k;
    return -1;
}

int mimic_labels_components(const mimic_mesh *m, float *out) {
    int use_weld = m->weld && m->nwelded > 0;
    int n = use_weld ? m->nwelded : m->nv;
    int *parent = mimic_calloc((size_t)n, sizeof(int));
    int *label = mimic_calloc((size_t)n, sizeof(int));
    if (!parent || !label) { free(parent); free(label); return -1; }
    for (int i = 0; i < n; i++) { parent[i] = i; label[i] = -1; }
    for (int t = 0; t < m->ntri; t++) {
        int a = m->tri[3 * t], b = m->tri[3 * t + 1], c = m->tri[3 * t + 2];
        if (use_weld) { a = m->weld[a]; b = m->weld[b]; c = m->weld[c]; }
        int ra = mimic_uf_find(parent, a), rb = mimic_uf_find(parent, b), rc = mimic_uf_find(parent, c);
        /* Union towards the smaller root keeps the result order-independent. */
        int r = ra < rb ? ra : rb;
        r = r < rc ? r : rc;
        parent[ra] = parent[rb] = parent[rc] = r;
    }
    int count = 0;
    for (int i = 0; i < m->nv; i++) {
        int r = mimic_uf_find(parent, use_weld ? m->weld[i] : i);
        if (label[r] < 0) label[r] = count++;
        out[i] = (float)label[r];
    }
    free(parent);
    free(label);
    return count;
}

void mimic_values_error(const float *pos, int nframes, const float *ref, int nref, int nv,
                        double height, float *out) {
    for (int k = 0; k < nframes; k++) {
        const float *p = pos + (size_t)k * nv * 3;
        const float *q = ref + (size_t)(k < nref ? k : nref - 1) * nv * 3;
        for (int i = 0; i < nv; i++) {
            double dx = p[3 * i] - q[3 * i], dy = p[3 * i + 1] - q[3 * i + 1], dz = p[3 * i + 2] - q[3 * i + 2];
            out[(size_t)k * nv + i] = (float)(sqrt(dx * dx + dy * dy + dz * dz) / height);
        }
    }
}

/* Byte size of a PLY scalar type, 0 if unknown. */
static int ply_type_size(const char *t) {
    static const struct { const char *name; int size; } types[] = {
        {"char", 1}, {"uchar", 1}, {"int8", 1}, {"uint8", 1}, {"short", 2}, {"ushort", 2},
        {"int16", 2}, {"uint16", 2}, {"int", 4}, {"uint", 4}, {"int32", 4}, {"uint32", 4},
        {"float", 4}, {"float32", 4}, {"double", 8}, {"float64", 8}};
    for (size_t i = 0; i < sizeof types / sizeof types[0]; i++)
        if (!strcmp(t, types[i].name)) return types[i].size;
    return 0;
}

static double ply_scalar(const unsigned char *p, const char *t) {
    int sz = ply_type_size(t);
    int is_signed = t[0] != 'u';
    if (!strcmp(t, "float") || !strcmp(t, "float32")) return mimic_lef32(p);
    if (sz == 8) { double d; memcpy(&d, p, 8); return d; }
    if (sz == 1) return is_signed ? (double)(signed char)p[0] : p[0];
    if (sz == 2) return is_signed ? (double)(int16_t)mimic_le16(p) : mimic_le16(p);
    return is_signed ? (double)(int32_t)mimic_le32(p) : mimic_le32(p);
}

enum { PLY_MAX_PROPS = 32, PLY_MAX_COLORS = 4096 };

/* Per-vertex colours of a PLY (vertex must be its first element) -> labels. */
static mimic_result ply_labels(const unsigned char *buf, size_t len, int nv, float *out,
                               mimic_error *err) {
    const char *hdr_end = strstr((const char *)buf, "end_header");
    if (strncmp((const char *)buf, "ply", 3) || !hdr_end)
        return mimic_fail(err, MIMIC_ERR_INPUT, "not a PLY file");
    const unsigned char *body = (const unsigned char *)hdr_end + 10;
    if (*body == '\r') body++;
    if (*body != '\n') return mimic_fail(err, MIMIC_ERR_INPUT, "malformed PLY header");
    body++;
    int binary = -1, in_vertex = 0, elements = 0, nprops = 0, rgb[3] = {-1, -1, -1};
    long count = -1;
    char types[PLY_MAX_PROPS][64];
    const char *line = (const char *)buf;
    while (line < hdr_end) {
        const char *eol = strchr(line, '\n');
        char l[256];
        size_t n = (size_t)(eol - line) < sizeof l - 1 ? (size_t)(eol - line) : sizeof l - 1;
        memcpy(l, line, n);
        l[n] = 0;
        line = eol + 1;
        char a[64] = "", b[64] = "", c[64] = "";
        int got = sscanf(l, "%63s %63s %63s", a, b, c);
        if (!strcmp(a, "format")) {
            if (!strcmp(b, "ascii")) binary = 0;
            else if (!strcmp(b, "binary_little_endian")) binary = 1;
            else return mimic_fail(err, MIMIC_ERR_INPUT, "PLY format '%s' not supported", b);
        } else if (!strcmp(a, "element") && got == 3) {
            in_vertex = elements++ == 0 && !strcmp(b, "vertex");
            if (in_vertex) count = strtol(c, NULL, 10);
        } else if (!strcmp(a, "property") && in_vertex) {
            if (!strcmp(b, "list") || !ply_type_size(b) || got != 3)
                return mimic_fail(err, MIMIC_ERR_INPUT, "unsupported PLY vertex property '%s'", l);
            if (nprops == PLY_MAX_PROPS) return mimic_fail(err, MIMIC_ERR_INPUT, "too many PLY vertex properties");
            snprintf(types[nprops], sizeof types[nprops], "%s", b);
            static const char *names[3][2] = {{"red", "diffuse_red"}, {"green", "diffuse_green"},
                                              {"blue", "diffuse_blue"}};
            for (int k = 0; k < 3; k++)
                if (!strcmp(c, names[k][0]) || !strcmp(c, names[k][1])) rgb[k] = nprops;
            nprops++;
        }
    }
    if (binary < 0 || count < 0) return mimic_fail(err, MIMIC_ERR_INPUT, "PLY without format or vertex element first");
    if (count != nv) return mimic_fail(err, MIMIC_ERR_INPUT, "PLY has %ld vertices but the mesh has %d", count, nv);
    if (rgb[0] < 0 || rgb[1] < 0 || rgb[2] < 0) return mimic_fail(err, MIMIC_ERR_INPUT, "PLY has no per-vertex red/green/blue");
    size_t stride = 0, off[PLY_MAX_PROPS];
    for (int p = 0; p < nprops; p++) { off[p] = stride; stride += (size_t)ply_type_size(types[p]); }
    if (binary && (size_t)(buf + len - body) / stride < (size_t)nv)
        return mimic_fail(err, MIMIC_ERR_INPUT, "PLY vertex data truncated");
    double known[PLY_MAX_COLORS][3];
    int nknown = 0;
    const char *cur = (const char *)body;
    for (int i = 0; i < nv; i++) {
        double col[3], vals[PLY_MAX_PROPS];
        for (int p = 0; p < nprops; p++) {
            if (binary) vals[p] = ply_scalar(body + (size_t)i * stride + off[p], types[p]);
            else {
                char *end;
                vals[p] = strtod(cur, &end);
                if (end == cur) return mimic_fail(err, MIMIC_ERR_INPUT, "PLY vertex %d: expected a number", i);
                cur = end;
            }
        }
        for (int k = 0; k < 3; k++) col[k] = vals[rgb[k]];
        int j = 0;
        while (j < nknown && memcmp(known[j], col, sizeof col)) j++;
        if (j == nknown) {
            if (nknown == PLY_MAX_COLORS) return mimic_fail(err, MIMIC_ERR_INPUT, "PLY has over %d colours: not a part colouring", PLY_MAX_COLORS);
            memcpy(known[nknown++], col, sizeof col);
        }
        out[i] = (float)j;
    }
    return MIMIC_OK;
}

mimic_result mimic_values_read(const char *path, int nv, int nframes, float **out,
                               int *per_frame, mimic_error *err) {
    *out = NULL;
    *per_frame = 0;
    if (nv <= 0 || nframes <= 0) return mimic_fail(err, MIMIC_ERR_USAGE, "no vertices to colour");
    unsigned char *buf;
    size_t len;
    mimic_result r = mimic_read_file(path, (size_t)1 << 31, 0, &buf, &len, err);
    if (r) return r;
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "ply")) {
        float *v = mimic_calloc((size_t)nv, sizeof(float));
        r = v ? ply_labels(buf, len, nv, v, err) : mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        free(buf);
        if (r) { free(v); return r; }
        *out = v;
        return MIMIC_OK;
    }
    size_t cap = (size_t)nv * nframes, n = 0;
    float *v = mimic_calloc(cap, sizeof(float));
    if (!v) { free(buf); return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); }
    const char *p = (const char *)buf;
    for (;;) {
        while (isspace((unsigned char)*p)) p++;
        if (*p == '#') { while (*p && *p != '\n') p++; continue; }
        if (!*p) break;
        char *end;
        double x = strtod(p, &end);
        if (end == p || !isfinite(x)) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "value %zu is not a number", n + 1);
            break;
        }
        if (n == cap) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "more than %d frames × %d vertices of values", nframes, nv);
            break;
        }
        v[n++] = (float)x;
        p = end;
    }
    free(buf);
    if (!r && n != (size_t)nv && n != cap)
        r = mimic_fail(err, MIMIC_ERR_INPUT, "%zu values: expected %d (one a vertex) or %zu (a vertex a frame)",
                       n, nv, cap);
    if (r) { free(v); return r; }
    *per_frame = n == cap && nframes > 1;
    *out = v;
    return MIMIC_OK;
}
