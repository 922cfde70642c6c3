/* mimic view: writes a self-contained folder (index.html, viewer.js,
 * three.js, data.js) that plays the animation in a browser with three.js
 * (from npm, copied in), offline and
 * from file:// (the data is a classic script of base64 arrays, not fetched:
 * browsers refuse fetch and ES modules on file://). --serve serves the
 * folder on 127.0.0.1 with a tiny GET-only HTTP server. */
#include <arpa/inet.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include "cli/cli.h"
#include "cli/render_inputs.h"
#include "render/colormap.h"
#include "render/raster.h"
#include "util/util.h"

/* Defined in cmd_render.c: the options and inputs render and view share. */

static const char *help =
    "usage: mimic view --mesh MESH [--anim ANIM] [--source-mesh M [--source-anim A]]\n"
    "                  [--color parts|error|penetration|plain] [--reference REF]\n"
    "                  [--max E] [--parts FILE] [--penetration FILE] [--up UP]\n"
    "                  [--size WxH] -o DIR [--serve [--port P]]\n       mimic view SOURCE TARGET [retarget options] [view options] -o DIR\n         (retargets in memory as mimic retarget would; --color error then\n         compares with TARGET skinned by the same .iqm clip when both share\n         one rig; see mimic retarget --help for the options)\n\n"
    "Writes DIR/index.html, viewer.js, three.js and data.js: open index.html in a browser\n"
    "(file:// works, no network needed) to play MESH animated by ANIM beside\n"
    "the source: play/pause, scrub, speed, frame counter, wireframe, smooth\n"
    "shading, front/side views and the colour modes available (parts always;\n"
    "error with --reference; penetration with --penetration). Cameras are the\n"
    "ones `mimic render` uses for the same --size, so the two agree.\n"
    "Inputs and colour options are as in `mimic render`.\n\n"
    "  --size WxH   one panel in pixels (default 320x400)\n"
    "  --serve      then serve DIR on http://127.0.0.1:P/ until interrupted\n"
    "  --port P     port for --serve (default 8000; 0: any free port)\n";

/* ------------------------------------------------------------------ output */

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

static int write_file(const char *dir, const char *name, const char *data, size_t n) {
    char path[PATH_MAX];
    if ((size_t)snprintf(path, sizeof path, "%s/%s", dir, name) >= sizeof path)
        return cli_report(dir, MIMIC_ERR_USAGE, &(mimic_error){"path too long"});
    mimic_error err = {{0}};
    mimic_atomic f;
    mimic_result r = mimic_atomic_begin(&f, path, &err);
    if (r) return cli_report(path, r, &err);
    if (fwrite(data, 1, n, f.f) != n) {
        mimic_atomic_cancel(&f);
        return cli_report(path, MIMIC_ERR_INTERNAL, &(mimic_error){"write failed"});
    }
    r = mimic_atomic_end(&f, 0, &err);
    return r ? cli_report(path, r, &err) : 0;
}

/* The first existing folder holding `probe`: $env if set, else each of
 * cands in order, where "@" at the start stands for the executable's folder
 * (build/mimic -> build). Writes it into dir (n bytes); 0 if none. */
static int find_dir(const char *env, const char *const *cands, int nc, const char *probe, char *dir,
                    size_t n) {
    const char *e = getenv(env);
    if (e && *e) {
        int dn = snprintf(dir, n, "%s", e);
        return dn > 0 && (size_t)dn < n;
    }
    char exe[PATH_MAX];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    exe[len > 0 ? len : 0] = 0;
    char *slash = strrchr(exe, '/');
    if (slash) *slash = 0;
    for (int i = 0; i < nc; i++) {
        int rel = cands[i][0] == '@';
        if (rel && !slash) continue;
        char path[PATH_MAX + 64];
        int dn = snprintf(dir, n, "%s%s", rel ? exe : "", cands[i] + rel);
        int pn = snprintf(path, sizeof path, "%s/%s", dir, probe);
        if (dn > 0 && (size_t)dn < n && pn > 0 && (size_t)pn < sizeof path && access(path, R_OK) == 0) return 1;
    }
    return 0;
}

/* Reads from_dir/name (at most 64 MiB) into a malloc'd buffer. */
static int read_template(const char *from_dir, const char *name, unsigned char **buf, size_t *len) {
    char path[PATH_MAX + 64];
    snprintf(path, sizeof path, "%s/%s", from_dir, name);
    mimic_error err = {{0}};
    mimic_result r = mimic_read_file(path, 1 << 26, 0, buf, len, &err);
    return r ? cli_report(path, r, &err) : 0;
}

static int copy_template(const char *from_dir, const char *name, const char *to_dir) {
    unsigned char *buf;
    size_t len;
    int rc = read_template(from_dir, name, &buf, &len);
    if (rc) return rc;
    rc = write_file(to_dir, name, (const char *)buf, len);
    free(buf);
    return rc;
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
static int write_three(const char *tdir, const char *dir) {
    static const char *const files[] = {"three.core.js", "three.module.js"};
    outbuf o = {0};
    ob_str(&o, "/* three.js (MIT, https://threejs.org): build/three.core.js and build/three.module.js\n"
               " * joined into one classic script by `mimic view`, so the page loads from file://. */\n"
               "(function () {\n'use strict';\nconst THREE = {};\n");
    for (int i = 0; i < 2; i++) {
        unsigned char *buf;
        size_t len;
        int rc = read_template(tdir, files[i], &buf, &len);
        if (rc) { free(o.p); return rc; }
        ob_str(&o, "(function () {\n");
        int line;
        int bad = join_module(&o, (const char *)buf, len, &line);
        free(buf);
        if (bad) {
            free(o.p);
            char path[PATH_MAX + 64];
            snprintf(path, sizeof path, "%s/%s", tdir, files[i]);
            mimic_error err;
            mimic_fail(&err, MIMIC_ERR_INPUT, "line %d: module syntax this three.js joiner does not handle", line);
            return cli_report(path, MIMIC_ERR_INPUT, &err);
        }
        ob_str(&o, "})();\n");
    }
    ob_str(&o, "window.THREE = THREE;\n})();\n");
    if (o.failed) {
        free(o.p);
        return cli_report(dir, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
    }
    int rc = write_file(dir, "three.js", o.p, o.n);
    free(o.p);
    return rc;
}

static int write_data(const char *dir, const render_inputs *in, const mimic_scene *sc) {
    outbuf o = {0};
    char maxlabel[64];
    render_max_label(in, maxlabel, sizeof maxlabel);
    double fps = in->tgt_a.fps > 0 && in->tgt_a.fps <= 1000 ? in->tgt_a.fps : 30;
    ob_printf(&o, "window.MIMIC_DATA = {\"version\":1,\"fps\":%g,\"frames\":%d,\"panel\":[%d,%d],"
                  "\"color\":\"%s\",\"scaleMax\":", fps, sc->nframes, sc->opt.panel_w, sc->opt.panel_h,
              (const char *[]){"plain", "parts", "error", "penetration"}[in->mode]);
    json_string(&o, maxlabel);
    ob_put(&o, ",\"actors\":[", 11);
    for (int a = 0; a < sc->nactors; a++) {
        const mimic_actor *ac = &sc->actors[a];
        const mimic_mesh *m = ac->mesh;
        int is_src = in->nactors == 2 && a == 0;
        ob_put(&o, a ? ",{" : "{", a ? 2 : 1);
        ob_printf(&o, "\"role\":\"%s\",\"name\":", is_src ? "source" : "target");
        const char *path = is_src ? in->src_mesh : in->mesh;
        const char *base = strrchr(path, '/');
        json_string(&o, base && base[1] ? base + 1 : path);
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
            mimic_error err = {{0}};
            mimic_up up = ac->up ? ac->up : sc->opt.up;
            if (mimic_camera_fit(&cam, v, up, ac->frames, (size_t)ac->nframes * m->nv, sc->opt.panel_w,
                                 sc->opt.panel_h, sc->opt.margin, &err)) {
                free(o.p);
                return cli_report(path, MIMIC_ERR_INPUT, &err);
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
        return cli_report(dir, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
    }
    int rc = write_file(dir, "data.js", o.p, o.n);
    free(o.p);
    return rc;
}

/* ------------------------------------------------------------------ server */

static const char *content_type(const char *path) {
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "html")) return "text/html; charset=utf-8";
    if (!strcmp(ext, "js") || !strcmp(ext, "mjs")) return "text/javascript; charset=utf-8";
    if (!strcmp(ext, "json")) return "application/json";
    if (!strcmp(ext, "png")) return "image/png";
    if (!strcmp(ext, "mp4")) return "video/mp4";
    return "application/octet-stream";
}

static void send_all(int fd, const char *p, size_t n) {
    while (n) {
        ssize_t w = send(fd, p, n, MSG_NOSIGNAL);
        if (w <= 0) return;
        p += w;
        n -= (size_t)w;
    }
}

static void reply(int fd, int code, const char *what) {
    char buf[256];
    int n = snprintf(buf, sizeof buf, "HTTP/1.0 %d %s\r\nContent-Type: text/plain\r\nContent-Length: %zu\r\n"
                     "Connection: close\r\n\r\n%s\n", code, what, strlen(what) + 1, what);
    send_all(fd, buf, (size_t)n);
}

static int hexval(int c) {
    return c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : c >= 'A' && c <= 'F' ? c - 'A' + 10 : -1;
}

/* One request: GET or HEAD of a file inside root (realpath'd); anything
 * else, a '..' segment, or a path resolving outside root is refused. */
static void serve_one(int fd, const char *root) {
    char req[8192];
    size_t n = 0;
    while (n < sizeof req - 1) {
        ssize_t r = recv(fd, req + n, sizeof req - 1 - n, 0);
        if (r <= 0) break;
        n += (size_t)r;
        req[n] = 0;
        if (strstr(req, "\r\n\r\n") || strstr(req, "\n\n")) break;
    }
    req[n] = 0;
    char method[8], target[4096];
    if (sscanf(req, "%7s %4095s", method, target) != 2) { reply(fd, 400, "bad request"); return; }
    int head = !strcmp(method, "HEAD");
    if (!head && strcmp(method, "GET")) { reply(fd, 405, "only GET and HEAD"); return; }
    char path[4096];
    size_t k = 0;
    for (const char *s = target; *s && *s != '?' && *s != '#' && k < sizeof path - 1; s++) {
        if (*s == '%' && hexval(s[1]) >= 0 && hexval(s[2]) >= 0) {
            path[k++] = (char)(hexval(s[1]) * 16 + hexval(s[2]));
            s += 2;
        } else path[k++] = *s;
    }
    path[k] = 0;
    if (path[0] != '/' || strlen(path) != k || strstr(path, "/../") || strstr(path, "\\") ||
        (k >= 3 && !strcmp(path + k - 3, "/.."))) {
        reply(fd, 403, "forbidden");
        return;
    }
    char full[PATH_MAX + sizeof path + 16], real[PATH_MAX];
    int fl = snprintf(full, sizeof full, "%s%s%s", root, path, path[k - 1] == '/' ? "index.html" : "");
    size_t rl = strlen(root);
    if (fl < 0 || (size_t)fl >= sizeof full || !realpath(full, real)) { reply(fd, 404, "not found"); return; }
    if (strncmp(real, root, rl) || (real[rl] != '/' && real[rl] != 0)) { reply(fd, 403, "forbidden"); return; }
    FILE *f = fopen(real, "rb");
    struct stat st;
    if (!f || fstat(fileno(f), &st) || !S_ISREG(st.st_mode)) {
        if (f) fclose(f);
        reply(fd, 404, "not found");
        return;
    }
    char hdr[512];
    int hn = snprintf(hdr, sizeof hdr, "HTTP/1.0 200 OK\r\nContent-Type: %s\r\nContent-Length: %lld\r\n"
                      "Cache-Control: no-cache\r\nConnection: close\r\n\r\n", content_type(real),
                      (long long)st.st_size);
    send_all(fd, hdr, (size_t)hn);
    char buf[65536];
    size_t got;
    while (!head && (got = fread(buf, 1, sizeof buf, f)) > 0) send_all(fd, buf, got);
    fclose(f);
}

static int serve(const char *dir, int port) {
    char root[PATH_MAX];
    if (!realpath(dir, root)) return cli_report(dir, MIMIC_ERR_INPUT, &(mimic_error){"cannot resolve folder"});
    int s = socket(AF_INET, SOCK_STREAM, 0);
    if (s < 0) return cli_report("serve", MIMIC_ERR_INTERNAL, &(mimic_error){"socket failed"});
    int one = 1;
    setsockopt(s, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((uint16_t)port)};
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (bind(s, (struct sockaddr *)&a, sizeof a) || listen(s, 16)) {
        mimic_error e;
        mimic_fail(&e, MIMIC_ERR_USAGE, "cannot listen on 127.0.0.1:%d: %s", port, strerror(errno));
        close(s);
        return cli_report("serve", MIMIC_ERR_USAGE, &e);
    }
    socklen_t al = sizeof a;
    getsockname(s, (struct sockaddr *)&a, &al);
    printf("serving %s at http://127.0.0.1:%d/ (Ctrl-C stops)\n", dir, ntohs(a.sin_port));
    fflush(stdout);
    for (;;) {
        int c = accept(s, NULL, NULL);
        if (c < 0) {
            if (errno == EINTR || errno == ECONNABORTED) continue;
            break;
        }
        /* A silent client must not hold the single-threaded server forever. */
        struct timeval tv = {5, 0};
        setsockopt(c, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
        setsockopt(c, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
        serve_one(c, root);
        close(c);
    }
    close(s);
    return cli_report("serve", MIMIC_ERR_INTERNAL, &(mimic_error){"accept failed"});
}

/* ------------------------------------------------------------------ command */

int cmd_view(int argc, char **argv) {
    render_inputs in;
    memset(&in, 0, sizeof in);
    const char *out = NULL, *v;
    int do_serve = 0, port = 8000, w = 320, h = 400;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) { fputs(help, stdout); return 0; }
        else if (render_inputs_opt(argc, argv, &i, &in)) {}
        else if ((v = cli_opt(argc, argv, &i, "-o"))) out = v;
        else if ((v = cli_opt(argc, argv, &i, "--port"))) {
            port = cli_int("--port", v);
            if (port < 0 || port > 65535) return cli_usage("view", "--port takes 0..65535");
        } else if ((v = cli_opt(argc, argv, &i, "--size"))) {
            char x;
            if (sscanf(v, "%d%c%d", &w, &x, &h) != 3 || (x != 'x' && x != 'X') || w < 8 || h < 8 || w > 8192 || h > 8192)
                return cli_usage("view", "--size takes WxH (8..8192 each), not '%s'", v);
        } else if (!strcmp(argv[i], "--serve")) do_serve = 1;
        else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else return cli_usage("view", "unknown argument %s", argv[i]);
    }
    if (!out) return cli_usage("view", "missing -o DIR");
    static const char *const vcands[] = {"@/../viewer", "@/../share/mimic/viewer", "viewer"};
    char tdir[PATH_MAX];
    if (!find_dir("MIMIC_VIEWER_DIR", vcands, 3, "index.html", tdir, sizeof tdir))
        return cli_report("view", MIMIC_ERR_INTERNAL,
                          &(mimic_error){"viewer templates not found (set MIMIC_VIEWER_DIR to the viewer/ folder)"});
    /* three.js: $MIMIC_THREE_DIR, else node_modules/three/build beside the
     * executable's folder or in the working folder, else share/mimic/three. */
    static const char *const tcands[] = {"@/../node_modules/three/build", "node_modules/three/build",
                                         "@/../share/mimic/three"};
    char three[PATH_MAX];
    if (!find_dir("MIMIC_THREE_DIR", tcands, 3, "three.core.js", three, sizeof three))
        return cli_report("view", MIMIC_ERR_INTERNAL,
                          &(mimic_error){"three.js not found: run scripts/npm-deps.sh (or set MIMIC_THREE_DIR "
                                         "to a folder with three.core.js and three.module.js)"});
    int rc = render_inputs_load(&in, "view");
    if (rc) { render_inputs_free(&in); return rc; }
    mimic_render_options ro = {.panel_w = w, .panel_h = h, .up = in.tgt.up, .views = MIMIC_VIEW_FRONT};
    mimic_scene sc;
    mimic_error err = {{0}};
    mimic_result r = mimic_scene_init(&sc, in.actors, in.nactors, &ro, &err);
    if (r) { render_inputs_free(&in); return cli_report(in.mesh, r, &err); }
    if (mkdir(out, 0777) && errno != EEXIST) {
        mimic_fail(&err, MIMIC_ERR_INPUT, "cannot create folder: %s", strerror(errno));
        rc = cli_report(out, MIMIC_ERR_INPUT, &err);
    }
    if (!rc) rc = write_data(out, &in, &sc);
    if (!rc) rc = write_three(three, out);
    if (!rc) rc = copy_template(tdir, "viewer.js", out);
    if (!rc) rc = copy_template(tdir, "index.html", out);
    mimic_scene_free(&sc);
    render_inputs_free(&in);
    if (rc) return rc;
    if (!cli_quiet) fprintf(stderr, "mimic: wrote %s/index.html\n", out);
    return do_serve ? serve(out, port) : 0;
}
