/* mimic view: writes a self-contained folder (index.html, viewer.js,
 * three.js, data.js) that plays the animation in a browser with three.js
 * (from npm, copied in), offline and from file://. The data and the joined
 * three.js come from the library (render/viewer.c); finding the templates
 * and three.js on this machine, writing the folder and --serve (a tiny
 * GET-only HTTP server on 127.0.0.1) stay here: they are the command's
 * dealings with the machine (install paths, sockets, blocking until
 * interrupted), nothing a program embedding libmimic would call. */
#include <arpa/inet.h>
#include <errno.h>
#include <limits.h>
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/time.h>
#include <unistd.h>

#include "cli/cli.h"
#include "cli/render_inputs.h"
#include "render/raster.h"
#include "render/viewer.h"
#include "util/util.h"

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

/* dir/three.js from tdir's two modules (mimic_viewer_join_three). */
static int write_three(const char *tdir, const char *dir) {
    static const char *const files[] = {"three.core.js", "three.module.js"};
    unsigned char *buf[2] = {NULL, NULL};
    size_t len[2] = {0, 0};
    int rc = read_template(tdir, files[0], &buf[0], &len[0]);
    if (!rc) rc = read_template(tdir, files[1], &buf[1], &len[1]);
    char *out = NULL;
    size_t n = 0;
    int which = -1, line = 0;
    mimic_error err = {{0}};
    mimic_result r = rc ? MIMIC_OK
                        : mimic_viewer_join_three((const char *const[2]){(const char *)buf[0], (const char *)buf[1]},
                                                  len, &out, &n, &which, &line, &err);
    free(buf[0]);
    free(buf[1]);
    if (!rc && r) {
        char path[PATH_MAX + 64];
        snprintf(path, sizeof path, "%s/%s", tdir, which >= 0 ? files[which] : "");
        rc = cli_report(which >= 0 ? path : dir, r, &err);
    }
    if (!rc) rc = write_file(dir, "three.js", out, n);
    free(out);
    return rc;
}

/* dir/data.js: the scene as mimic_viewer_data writes it. */
static int write_data(const char *dir, const render_inputs *in, const mimic_scene *sc) {
    char maxlabel[64];
    render_max_label(in, maxlabel, sizeof maxlabel);
    double fps = in->tgt_a.fps > 0 && in->tgt_a.fps <= 1000 ? in->tgt_a.fps : MIMIC_DEFAULT_FPS;
    const char *roles[MIMIC_SCENE_MAX_ACTORS], *names[MIMIC_SCENE_MAX_ACTORS], *paths[MIMIC_SCENE_MAX_ACTORS];
    for (int a = 0; a < sc->nactors; a++) {
        int is_src = in->nactors == 2 && a == 0;
        roles[a] = is_src ? "source" : "target";
        paths[a] = is_src ? in->src_mesh : in->mesh;
        const char *base = strrchr(paths[a], '/');
        names[a] = base && base[1] ? base + 1 : paths[a];
    }
    char *out;
    size_t n;
    int bad;
    mimic_error err = {{0}};
    mimic_result r = mimic_viewer_data(sc, roles, names, fps, in->mode, maxlabel, &out, &n, &bad, &err);
    if (r) return cli_report(bad >= 0 ? paths[bad] : dir, r, &err);
    int rc = write_file(dir, "data.js", out, n);
    free(out);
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
