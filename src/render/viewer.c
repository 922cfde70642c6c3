/* The data and script of `mimic view`'s page: data.js (the scene's meshes,
 * frames, cameras and colours as base64 arrays in a classic script, since
 * browsers refuse fetch and ES modules on file://) and three.js's two ES
 * modules joined into one classic script. */
#include "render/viewer.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render/colormap.h"
#include "util/util.h"

typedef struct outbuf {
    char *p;
    size_t n, cap;
    int failed;
} outbuf;

static void ob_put(outbuf *o, const char *s, size_t n) {
    if (o->failed) return;
    if (o->n + n + 1 > o->cap) {
        size_t cap = o->cap ? o->cap : 1 << 16;
        while (cap < o->n + n + 1) cap *= 2;
        char *q = realloc(o->p, cap);
        if (!q) { o->failed = 1; return; }
        o->p = q;
        o->cap = cap;
    }
    memcpy(o->p + o->n, s, n);
    o->n += n;
}

static void ob_str(outbuf *o, const char *s) { ob_put(o, s, strlen(s)); }

static void ob_printf(outbuf *o, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void ob_printf(outbuf *o, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (n < 0 || (size_t)n >= sizeof buf) { o->failed = 1; return; }
    ob_put(o, buf, (size_t)n);
}

/* Appends "…base64…" (quoted) of n bytes. */
static void ob_base64(outbuf *o, const unsigned char *b, size_t n) {
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    ob_put(o, "\"", 1);
    char chunk[4096];
    size_t k = 0;
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)b[i] << 16 | (i + 1 < n ? (unsigned)b[i + 1] << 8 : 0) | (i + 2 < n ? b[i + 2] : 0);
        chunk[k++] = tab[v >> 18 & 63];
        chunk[k++] = tab[v >> 12 & 63];
        chunk[k++] = i + 1 < n ? tab[v >> 6 & 63] : '=';
        chunk[k++] = i + 2 < n ? tab[v & 63] : '=';
        if (k + 4 > sizeof chunk) { ob_put(o, chunk, k); k = 0; }
    }
    ob_put(o, chunk, k);
    ob_put(o, "\"", 1);
}

/* Little-endian 32-bit words, whatever the host order. */
static unsigned char *le_words(const void *src, size_t n) {
    unsigned char *b = mimic_calloc(n, 4);
    if (!b) return NULL;
    const unsigned char *s = src;
    for (size_t i = 0; i < n; i++) {
        uint32_t w;
        memcpy(&w, s + 4 * i, 4);
        for (int k = 0; k < 4; k++) b[4 * i + k] = (unsigned char)(w >> (8 * k));
    }
    return b;
}

static void ob_words(outbuf *o, const void *src, size_t n) {
    unsigned char *b = le_words(src, n);
    if (!b) { o->failed = 1; return; }
    ob_base64(o, b, 4 * n);
    free(b);
}

static void ob_vec(outbuf *o, const char *key, const double v[3]) {
    ob_printf(o, "\"%s\":[%.17g,%.17g,%.17g]", key, v[0], v[1], v[2]);
}

static void json_string(outbuf *o, const char *s) {
    ob_put(o, "\"", 1);
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') ob_printf(o, "\\%c", c);
        else if (c < 0x20 || c == '<') ob_printf(o, "\\u%04x", c);   /* '<': no "</script>" */
        else ob_put(o, (const char *)&c, 1);
    }
    ob_put(o, "\"", 1);
}

/* Colours of one mode for an actor: nv×3 bytes, or frames×nv×3 when the
 * values are per frame. */
static void ob_colors(outbuf *o, const mimic_actor *a, mimic_color_mode mode, const float *values,
                      int per_frame) {
    int nv = a->mesh->nv, nf = per_frame ? a->nframes : 1;
    unsigned char *rgb = mimic_calloc((size_t)nf * nv, 3);
    if (!rgb) { o->failed = 1; return; }
    for (int k = 0; k < nf; k++)
        mimic_colorize(mode, values + (size_t)k * nv, nv, a->max, rgb + (size_t)k * nv * 3);
    ob_printf(o, "{\"perFrame\":%s,\"rgb\":", per_frame ? "true" : "false");
    ob_base64(o, rgb, (size_t)nf * nv * 3);
    ob_put(o, "}", 1);
    free(rgb);
}

/* ---------------------------------------------------------------- three.js */

static int is_ident(int c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '$';
}

static const char *skip_blank(const char *s, const char *end) {
    while (s < end && (*s == ' ' || *s == '\t')) s++;
    return s;
}

/* Appends ES module `src` (n bytes) as plain script over the object THREE.
 * three.js's builds are flat, and their only module syntax is whole lines
 *   import { a, b } from './three.core.js';   ->  const { a, b } = THREE;
 *   export { a, b } from './three.core.js';   ->  (dropped: core put them on THREE)
 *   export { a, b };                          ->  Object.assign(THREE, { a, b });
 * with plain names (no `as`). Any other line starting with import/export is
 * refused, so a three.js of another layout fails here, not in the browser.
 * Returns 0, or -1 with the offending line number in *line. */
static int join_module(outbuf *o, const char *src, size_t n, int *line) {
    const char *s = src, *end = src + n;
    for (*line = 1; s < end; ++*line) {
        const char *eol = memchr(s, '\n', (size_t)(end - s));
        if (!eol) eol = end;
        int imp = eol - s >= 6 && !memcmp(s, "import", 6) && (eol - s == 6 || !is_ident(s[6]));
        int exp = eol - s >= 6 && !memcmp(s, "export", 6) && (eol - s == 6 || !is_ident(s[6]));
        if (!imp && !exp) {
            ob_put(o, s, (size_t)(eol - s));
        } else {
            const char *p = skip_blank(s + 6, eol);
            if (p == eol || *p != '{') return -1;
            const char *open = p + 1, *close = open;
            while (close < eol && (is_ident(*close) || *close == ',' || *close == ' ' || *close == '\t')) close++;
            if (close == eol || *close != '}') return -1;
            /* Only names: " as " renames would need more than a copy. */
            for (const char *q = open; q + 4 <= close; q++)
                if (!memcmp(q, " as ", 4)) return -1;
            p = skip_blank(close + 1, eol);
            int from = eol - p >= 4 && !memcmp(p, "from", 4);
            if (from) {
                static const char spec[] = "'./three.core.js'";
                p = skip_blank(p + 4, eol);
                if (eol - p < (long)sizeof spec - 1 || memcmp(p, spec, sizeof spec - 1)) return -1;
                p = skip_blank(p + sizeof spec - 1, eol);
            }
            if (p == eol || *p != ';' || skip_blank(p + 1, eol) != eol) return -1;
            if (imp && !from) return -1;
            if (imp) ob_str(o, "const {");
            else if (!from) ob_str(o, "Object.assign(THREE, {");
            if (imp || !from) ob_put(o, open, (size_t)(close - open));
            if (imp) ob_str(o, "} = THREE;");
            else if (!from) ob_str(o, "});");
        }
        ob_put(o, "\n", 1);
        s = eol + (eol < end);
    }
    return 0;
}

/* Writes dir/three.js: three.js's two ES modules (tdir/three.module.js
 * imports tdir/three.core.js) joined into one classic script that sets
 * window.THREE, since browsers refuse module scripts from file://. */

mimic_result mimic_viewer_join_three(const char *const src[2], const size_t len[2], char **out,
                                    size_t *n, int *which, int *line, mimic_error *err)
{
    outbuf o = {0};
    *out = NULL;
    *n = 0;
    ob_str(&o, "/* three.js (MIT, https://threejs.org): build/three.core.js and build/three.module.js\n"
               " * joined into one classic script by `mimic view`, so the page loads from file://. */\n"
               "(function () {\n'use strict';\nconst THREE = {};\n");
    for (int i = 0; i < 2; i++) {
        ob_str(&o, "(function () {\n");
        if (join_module(&o, src[i], len[i], line)) {
            free(o.p);
            *which = i;
            return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: module syntax this three.js joiner does not handle",
                              *line);
        }
        ob_str(&o, "})();\n");
    }
    ob_str(&o, "window.THREE = THREE;\n})();\n");
    if (o.failed) {
        free(o.p);
        *which = -1;
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    *out = o.p;
    *n = o.n;
    return MIMIC_OK;
}

mimic_result mimic_viewer_data(const mimic_scene *sc, const char *const *roles, const char *const *names,
                               double fps, int mode, const char *scale_label, char **out, size_t *n,
                               int *bad_actor, mimic_error *err)
{
    outbuf o = {0};
    *out = NULL;
    *n = 0;
    *bad_actor = -1;
    ob_printf(&o, "window.MIMIC_DATA = {\"version\":1,\"fps\":%g,\"frames\":%d,\"panel\":[%d,%d],"
                  "\"color\":\"%s\",\"scaleMax\":", fps, sc->nframes, sc->opt.panel_w, sc->opt.panel_h,
              (const char *[]){"plain", "parts", "error", "penetration"}[mode]);
    json_string(&o, scale_label);
    ob_put(&o, ",\"actors\":[", 11);
    for (int a = 0; a < sc->nactors; a++) {
        const mimic_actor *ac = &sc->actors[a];
        const mimic_mesh *m = ac->mesh;
        ob_put(&o, a ? ",{" : "{", a ? 2 : 1);
        ob_printf(&o, "\"role\":\"%s\",\"name\":", roles[a]);
        json_string(&o, names[a]);
        ob_printf(&o, ",\"nv\":%d,\"ntri\":%d,\"frames\":%d,\"index\":", m->nv, m->ntri, ac->nframes);
        ob_words(&o, m->tri, (size_t)m->ntri * 3);
        ob_put(&o, ",\"weld\":", 8);
        if (m->weld) ob_words(&o, m->weld, (size_t)m->nv);
        else ob_put(&o, "null", 4);
        ob_put(&o, ",\"pos\":", 7);
        ob_words(&o, ac->frames, (size_t)ac->nframes * m->nv * 3);
        ob_put(&o, ",\"cameras\":[", 12);
        for (int v = 0; v < 2; v++) {
            /* Both views always, so the page can switch; framed as render. */
            mimic_camera cam;
            mimic_up up = ac->up ? ac->up : sc->opt.up;
            if (mimic_camera_fit(&cam, v, up, ac->frames, (size_t)ac->nframes * m->nv, sc->opt.panel_w,
                                 sc->opt.panel_h, sc->opt.margin, err)) {
                free(o.p);
                *bad_actor = a;
                return MIMIC_ERR_INPUT;
            }
            /* Depth range: the box's half diagonal bounds |depth| of every point. */
            double depth = 0;
            for (size_t i = 0; i < (size_t)ac->nframes * m->nv; i++) {
                double d2 = 0;
                for (int d = 0; d < 3; d++) {
                    double x = ac->frames[3 * i + d] - cam.center[d];
                    d2 += x * x;
                }
                if (d2 > depth) depth = d2;
            }
            ob_put(&o, v ? ",{" : "{", v ? 2 : 1);
            ob_vec(&o, "right", cam.right);
            ob_put(&o, ",", 1);
            ob_vec(&o, "up", cam.up);
            ob_put(&o, ",", 1);
            ob_vec(&o, "back", cam.back);
            ob_put(&o, ",", 1);
            ob_vec(&o, "center", cam.center);
            ob_printf(&o, ",\"scale\":%.17g,\"depth\":%.17g}", cam.scale, 1.01 * sqrt(depth) + 1e-9);
        }
        ob_put(&o, "],\"colors\":{", 12);
        /* Parts are always offered: the given labels, else components. */
        int first = 1;
        if (ac->mode == MIMIC_COLOR_PARTS) {
            ob_put(&o, "\"parts\":", 8);
            ob_colors(&o, ac, MIMIC_COLOR_PARTS, ac->values, ac->values_per_frame);
            first = 0;
        } else {
            float *lab = mimic_calloc((size_t)m->nv, sizeof(float));
            if (!lab || mimic_labels_components(m, lab) < 0) o.failed = 1;
            else {
                ob_put(&o, "\"parts\":", 8);
                ob_colors(&o, ac, MIMIC_COLOR_PARTS, lab, 0);
                first = 0;
            }
            free(lab);
        }
        if (ac->mode == MIMIC_COLOR_ERROR || ac->mode == MIMIC_COLOR_PENETRATION) {
            ob_printf(&o, "%s\"%s\":", first ? "" : ",", ac->mode == MIMIC_COLOR_ERROR ? "error" : "penetration");
            ob_colors(&o, ac, ac->mode, ac->values, ac->values_per_frame);
        }
        ob_put(&o, "}}", 2);
    }
    ob_put(&o, "]};\n", 4);
    if (o.failed) {
        free(o.p);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    *out = o.p;
    *n = o.n;
    return MIMIC_OK;
}
