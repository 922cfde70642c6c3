/* mimic render: software-rendered PNG frames, contact sheets and mp4 videos
 * of a character's animation, optionally beside its source, coloured by
 * parts, error against a reference, or penetration flags. Also holds the
 * input loading that `mimic view` shares (render_inputs_*). */
#include <errno.h>
#include <math.h>
#include <signal.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli/cli.h"
#include "cli/render_inputs.h"
#include "render/png_write.h"
#include "render/raster.h"
#include "util/util.h"

extern char **environ;

static const char *help =
    "usage: mimic render --mesh MESH [--anim ANIM] [--source-mesh M [--source-anim A]]\n"
    "                    [--frame K | --sheet N] [--color parts|error|penetration|plain]\n"
    "                    [--reference REF] [--max E] [--parts FILE] [--penetration FILE]\n"
    "                    [--up UP] [--view front|side|both] [--size WxH] [--smooth]\n"
    "                    [--mp4 OUT.mp4] [--quiet] -o OUT.png\n       mimic render SOURCE TARGET [retarget options] [render options] -o OUT.png\n         (retargets in memory as mimic retarget would; --color error then\n         compares with TARGET skinned by the same .iqm clip when both share\n         one rig; see mimic retarget --help for the options)\n\n"
    "Renders MESH animated by ANIM (a .pc2/.mdd/.md2 cache, an OBJ folder, .iqm\n"
    "clips on the same rig; omitted: the file's first clip, or the mesh itself)\n"
    "without a GPU: orthographic front and/or side views framed on the bounding\n"
    "box of all frames, Lambert shading, white background. With a source, the\n"
    "source is drawn on the left and the target (MESH) on the right.\n\n"
    "  --frame K        one frame (default 0): panels only, no label\n"
    "  --sheet N        N frames evenly spaced, first and last included, in a grid\n"
    "  --color MODE     plain (default); parts: per-vertex labels from --parts\n"
    "                   (a PLY with vertex colours, or a text file of one integer\n"
    "                   a vertex), else connected components; error: distance to\n"
    "                   --reference (an animation of MESH) over MESH's height,\n"
    "                   jet from blue (0) to red (--max), with a scale bar;\n"
    "                   penetration: vertices flagged in --penetration (text, one\n"
    "                   0/1 a vertex, or a vertex a frame) in red, the rest grey\n"
    "  --max E          top of the error scale: a fraction of height (0.02) or a\n"
    "                   percentage (2%); default 2%\n"
    "  --view V         front, side or both (default both)\n"
    "  --size WxH       one panel (one character, one view); default 320x400,\n"
    "                   160x200 in a sheet\n"
    "  --smooth         per-vertex normals (default: flat)\n"
    "  --mp4 OUT.mp4    also (or, without -o, only) write every frame as an H.264\n"
    "                   video through ffmpeg\n"
    "  --clip/--fps/--source-clip  pick and sample a skeletal clip\n";


int render_inputs_opt(int argc, char **argv, int *i, render_inputs *in) {
    const char *v;
    if ((v = cli_opt(argc, argv, i, "--mesh"))) in->mesh = v;
    else if ((v = cli_opt(argc, argv, i, "--source-mesh"))) in->src_mesh = v;
    else if ((v = cli_opt(argc, argv, i, "--source-anim"))) in->src_m.anim = v;
    else if ((v = cli_opt(argc, argv, i, "--source-clip"))) in->src_m.clip = v;
    else if ((v = cli_opt(argc, argv, i, "--reference"))) in->reference = v;
    else if ((v = cli_opt(argc, argv, i, "--parts"))) in->parts = v;
    else if ((v = cli_opt(argc, argv, i, "--penetration"))) in->penetration = v;
    else if ((v = cli_opt(argc, argv, i, "--color"))) {
        in->mode = mimic_color_mode_parse(v);
        if (in->mode < 0) {
            fprintf(stderr, "mimic: --color takes plain, parts, error or penetration, not '%s'\n", v);
            exit(EXIT_USAGE);
        }
    } else if ((v = cli_opt(argc, argv, i, "--max"))) {
        size_t n = strlen(v);
        int pct = n > 1 && v[n - 1] == '%';
        char num[64];
        snprintf(num, sizeof num, "%.*s", (int)(pct ? n - 1 : n), v);
        in->max = cli_num("--max", num) / (pct ? 100 : 1);
        if (!(in->max > 0 && in->max < 1e6)) {
            fprintf(stderr, "mimic: --max must be > 0\n");
            exit(EXIT_USAGE);
        }
    } else if (cli_motion_opt(argc, argv, i, &in->tgt_m)) {
        in->src_m.fps = in->tgt_m.fps;
    } else if (cli_pair_opt(argc, argv, i, &in->pair)) {
    } else if (argv[*i][0] != '-' && !in->pair_src) in->pair_src = argv[*i];
    else if (argv[*i][0] != '-' && !in->pair_tgt) in->pair_tgt = argv[*i];
    else return 0;
    return 1;
}

/* SOURCE TARGET mode: the pair loaded and retargeted in memory, as
 * `mimic retarget` would write it. */
static int load_pair(render_inputs *in, const char *cmd)
{
    if (!in->pair_tgt) return cli_usage(cmd, "SOURCE needs a TARGET");
    if (in->mesh || in->src_mesh) return cli_usage(cmd, "give SOURCE TARGET or --mesh, not both");
    in->pair.frame_b = in->pair.frame_b ? in->pair.frame_b : -1;
    in->pair.motion = in->tgt_m;
    int rc = cli_pair_load(&in->pair, in->pair_src, in->pair_tgt, &in->src, &in->src_a, &in->tgt);
    if (rc) return rc;
    mimic_retarget *rt = NULL;
    mimic_error err = {{0}};
    mimic_result r = mimic_retarget_create(&rt, &in->src, &in->tgt, &in->pair.ro, &err);
    if (!r) r = mimic_retarget_anim(rt, &in->src_a, 0, cli_progress_fn, NULL, &in->tgt_a, &err);
    mimic_retarget_destroy(rt);
    if (r) return cli_report(cli_pair_culprit(&in->pair, in->pair_src, in->pair_tgt, &err), r, &err);
    return 0;
}

void render_max_label(const render_inputs *in, char *buf, size_t n) {
    double pct = in->max * 100;
    if (pct >= 0.1 && pct < 1000) snprintf(buf, n, "%.1f%% of height", pct);
    else snprintf(buf, n, "%.3g%% of height", pct);
}

/* The exact answer where one exists: a target on the source's rig skinned
 * by the same .iqm clip (an animation file's clips are what both rigs
 * play; a character's own clip is its own). */
static mimic_result same_rig_reference(render_inputs *in, mimic_anim *ref, mimic_error *err)
{
    const char *anim = in->pair.motion.anim;
    char ext[16];
    if (!anim || strcmp(mimic_path_ext(anim, ext, sizeof ext), "iqm") || !in->pair.clip.frames ||
        !mimic_same_rig(&in->src, &in->tgt))
        return mimic_fail(err, MIMIC_ERR_INPUT, "--color error needs --reference REF (no target on "
                          "the source's rig and .iqm clip to compare with)");
    return mimic_reference_anim(&in->src, &in->tgt, &in->pair.clip, in->src_a.fps, in->pair.frame_a,
                                in->tgt_a.frames, ref, err);
}

int render_inputs_load(render_inputs *in, const char *cmd) {
    mimic_error err = {{0}};
    mimic_result r;
    int pair = in->pair_src != NULL, rc;
    if (!in->mesh && !pair) return cli_usage(cmd, "missing --mesh MESH (or SOURCE TARGET)");
    if (in->mode == MIMIC_COLOR_ERROR && !in->reference && !pair)
        return cli_usage(cmd, "--color error needs --reference REF");
    if (in->mode == MIMIC_COLOR_PENETRATION && !in->penetration)
        return cli_usage(cmd, "--color penetration needs --penetration FILE");
    if (!(in->max > 0)) in->max = 0.02;
    if (pair) {
        if ((rc = load_pair(in, cmd))) return rc;
        in->mesh = in->pair_tgt;
        in->src_mesh = in->pair_src;
    } else if ((rc = cli_load_motion(in->mesh, &in->tgt_m, &in->tgt, &in->tgt_a))) {
        return rc;
    }
    if (in->tgt_m.up) in->tgt.up = in->tgt_m.up;
    const mimic_mesh *m = &in->tgt.mesh;
    int nv = m->nv, nf = in->tgt_a.frames;
    in->height = mimic_height(m->v, nv, in->tgt.up);
    if (in->mode == MIMIC_COLOR_ERROR) {
        mimic_anim ref;
        if (in->reference) r = mimic_load_anim(in->reference, nv, 0, &ref, &err);
        else r = same_rig_reference(in, &ref, &err);
        if (r) return cli_report(in->reference ? in->reference : in->pair_tgt, r, &err);
        if (!(in->height > 0)) {
            mimic_anim_free(&ref);
            return cli_report(in->mesh, MIMIC_ERR_INPUT, &(mimic_error){"has zero height"});
        }
        in->values = mimic_calloc((size_t)nf * nv, sizeof(float));
        if (!in->values) { mimic_anim_free(&ref); return cli_report(in->mesh, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"}); }
        mimic_values_error(in->tgt_a.pos, nf, ref.pos, ref.frames, nv, in->height, in->values);
        in->per_frame = nf > 1;
        mimic_anim_free(&ref);
    } else if (in->mode == MIMIC_COLOR_PENETRATION || (in->mode == MIMIC_COLOR_PARTS && in->parts)) {
        const char *path = in->mode == MIMIC_COLOR_PARTS ? in->parts : in->penetration;
        r = mimic_values_read(path, nv, nf, &in->values, &in->per_frame, &err);
        if (r) return cli_report(path, r, &err);
    } else if (in->mode == MIMIC_COLOR_PARTS) {
        in->values = mimic_calloc((size_t)nv, sizeof(float));
        if (!in->values || mimic_labels_components(m, in->values) < 0)
            return cli_report(in->mesh, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
    }
    in->nactors = 0;
    if (pair) {
        in->actors[in->nactors++] = (mimic_actor){.mesh = &in->src.mesh, .frames = in->src_a.pos,
                                                  .nframes = in->src_a.frames, .up = in->src.up};
    } else if (in->src_mesh) {
        if (in->src_m.up == MIMIC_UP_UNKNOWN) in->src_m.up = in->tgt_m.up;
        rc = cli_load_motion(in->src_mesh, &in->src_m, &in->src, &in->src_a);
        if (rc) return rc;
        if (in->src_m.up) in->src.up = in->src_m.up;
        mimic_actor *s = &in->actors[in->nactors++];
        *s = (mimic_actor){.mesh = &in->src.mesh, .frames = in->src_a.pos, .nframes = in->src_a.frames,
                           .up = in->src.up};
        if (in->mode == MIMIC_COLOR_PARTS) {
            /* Parts files describe the target; the source shows its components. */
            in->src_values = mimic_calloc((size_t)in->src.mesh.nv, sizeof(float));
            if (!in->src_values || mimic_labels_components(&in->src.mesh, in->src_values) < 0)
                return cli_report(in->src_mesh, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
            s->mode = MIMIC_COLOR_PARTS;
            s->values = in->src_values;
        }
    } else if (in->src_m.anim) {
        return cli_usage(cmd, "--source-anim needs --source-mesh");
    }
    in->actors[in->nactors++] = (mimic_actor){
        .mesh = m, .frames = in->tgt_a.pos, .nframes = nf, .mode = (mimic_color_mode)in->mode,
        .values = in->values, .values_per_frame = in->per_frame, .max = in->max, .up = in->tgt.up};
    return 0;
}

void render_inputs_free(render_inputs *in) {
    cli_pair_free(&in->pair);
    mimic_character_free(&in->tgt);
    mimic_character_free(&in->src);
    mimic_anim_free(&in->tgt_a);
    mimic_anim_free(&in->src_a);
    free(in->values);
    free(in->src_values);
}

static void sheet_progress(int done, int total) { cli_progress("render", done, total); }

/* The first executable named `name` on PATH, into buf; 0 if none. */
static int find_on_path(const char *name, char *buf, size_t n) {
    const char *path = getenv("PATH");
    if (!path) path = "/usr/bin:/bin";
    while (*path) {
        size_t len = strcspn(path, ":");
        if (len && (size_t)snprintf(buf, n, "%.*s/%s", (int)len, path, name) < n && access(buf, X_OK) == 0)
            return 1;
        path += len + (path[len] == ':');
    }
    return 0;
}

/* Pipes every frame (raw RGB, padded to even sizes as H.264 needs) to
 * ffmpeg writing a temporary file beside out, renamed over out on success. */
static int write_mp4(mimic_scene *sc, const char *out, double fps) {
    char ffmpeg[4096];
    if (!find_on_path("ffmpeg", ffmpeg, sizeof ffmpeg))
        return cli_report(out, MIMIC_ERR_USAGE,
                          &(mimic_error){"--mp4 needs ffmpeg on PATH (Debian: apt-get install ffmpeg)"});
    int w, h;
    mimic_scene_frame_size(sc, &w, &h);
    int W = w + (w & 1), H = h + (h & 1);
    mimic_atomic video;
    mimic_error err = {{0}};
    mimic_result r = mimic_atomic_begin(&video, out, &err);
    if (r) return cli_report(out, r, &err);
    fclose(video.f);   /* ffmpeg writes it by name */
    video.f = NULL;
    char *tmp = video.tmp;
    char size[32], rate[32];
    snprintf(size, sizeof size, "%dx%d", W, H);
    snprintf(rate, sizeof rate, "%g", fps > 0 && fps <= 1000 ? fps : (double)MIMIC_DEFAULT_FPS);
    char *args[] = {ffmpeg, "-nostdin", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
                    "-s", size, "-r", rate, "-i", "pipe:0", "-c:v", "libx264", "-pix_fmt", "yuv420p",
                    "-f", "mp4", tmp, NULL};
    int pfd[2];
    if (pipe(pfd)) { mimic_atomic_cancel(&video); return cli_report(out, MIMIC_ERR_INTERNAL, &(mimic_error){"pipe failed"}); }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, pfd[0], 0);
    posix_spawn_file_actions_addclose(&fa, pfd[1]);
    pid_t pid;
    int sr = posix_spawn(&pid, ffmpeg, &fa, NULL, args, environ);
    posix_spawn_file_actions_destroy(&fa);
    close(pfd[0]);
    if (sr) {
        close(pfd[1]);
        mimic_atomic_cancel(&video);
        return cli_report(out, MIMIC_ERR_INTERNAL, &(mimic_error){"cannot start ffmpeg"});
    }
    /* A dying ffmpeg must surface as a write error, not kill us. */
    void (*old)(int) = signal(SIGPIPE, SIG_IGN);
    FILE *f = fdopen(pfd[1], "wb");
    int ok = f != NULL;
    unsigned char *row = calloc((size_t)W, 3);
    if (!row) r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int k = 0; ok && !r && k < sc->nframes; k++) {
        mimic_image im;
        r = mimic_render_frame(sc, k, 1, &im, &err);
        if (r) break;
        for (int y = 0; y < H && ok; y++) {
            const unsigned char *src = im.rgb + (size_t)(y < h ? y : h - 1) * w * 3;
            memcpy(row, src, (size_t)w * 3);
            if (W > w) memcpy(row + (size_t)w * 3, mimic_render_bg, 3);
            ok = fwrite(row, 3, (size_t)W, f) == (size_t)W;
        }
        mimic_image_free(&im);
        cli_progress("mp4", k + 1, sc->nframes);
    }
    free(row);
    if (f) { if (fclose(f)) ok = 0; } else close(pfd[1]);
    int status = 0;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
    signal(SIGPIPE, old);
    if (!r && (!ok || !WIFEXITED(status) || WEXITSTATUS(status)))
        r = mimic_fail(&err, MIMIC_ERR_INTERNAL, "ffmpeg failed (exit %d)", WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    if (r) mimic_atomic_cancel(&video);
    else r = mimic_atomic_end(&video, 0, &err);
    return r ? cli_report(out, r, &err) : 0;
}

static int parse_size(const char *v, int *w, int *h) {
    char x;
    return sscanf(v, "%d%c%d", w, &x, h) == 3 && (x == 'x' || x == 'X') && *w >= 8 && *h >= 8 &&
           *w <= 8192 && *h <= 8192;
}

int cmd_render(int argc, char **argv) {
    render_inputs in;
    memset(&in, 0, sizeof in);
    const char *out = NULL, *mp4 = NULL, *v;
    int frame = -1, sheet = 0, w = 0, h = 0, smooth = 0, views = MIMIC_VIEW_FRONT | MIMIC_VIEW_SIDE;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) { fputs(help, stdout); return 0; }
        else if (render_inputs_opt(argc, argv, &i, &in)) {}
        else if ((v = cli_opt(argc, argv, &i, "-o"))) out = v;
        else if ((v = cli_opt(argc, argv, &i, "--mp4"))) mp4 = v;
        else if ((v = cli_opt(argc, argv, &i, "--frame"))) frame = cli_int("--frame", v);
        else if ((v = cli_opt(argc, argv, &i, "--sheet"))) sheet = cli_int("--sheet", v);
        else if ((v = cli_opt(argc, argv, &i, "--size"))) {
            if (!parse_size(v, &w, &h)) return cli_usage("render", "--size takes WxH (8..8192 each), not '%s'", v);
        } else if ((v = cli_opt(argc, argv, &i, "--view"))) {
            if (!strcmp(v, "front")) views = MIMIC_VIEW_FRONT;
            else if (!strcmp(v, "side")) views = MIMIC_VIEW_SIDE;
            else if (!strcmp(v, "both")) views = MIMIC_VIEW_FRONT | MIMIC_VIEW_SIDE;
            else return cli_usage("render", "--view takes front, side or both, not '%s'", v);
        } else if (!strcmp(argv[i], "--smooth")) smooth = 1;
        else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else return cli_usage("render", "unknown argument %s", argv[i]);
    }
    if (!out && !mp4) return cli_usage("render", "missing -o OUT.png (or --mp4 OUT.mp4)");
    if (frame >= 0 && sheet) return cli_usage("render", "--frame and --sheet exclude each other");
    if (sheet < 0 || frame < -1) return cli_usage("render", "--frame and --sheet take numbers >= 0");
    int rc = render_inputs_load(&in, "render");
    if (rc) { render_inputs_free(&in); return rc; }
    char maxlabel[64];
    render_max_label(&in, maxlabel, sizeof maxlabel);
    mimic_render_options ro = {.panel_w = w ? w : sheet ? 160 : 320, .panel_h = h ? h : sheet ? 200 : 400,
                               .up = in.tgt.up, .views = views, .smooth = smooth,
                               .scale_max_label = maxlabel};
    mimic_scene sc;
    mimic_error err = {{0}};
    mimic_result r = mimic_scene_init(&sc, in.actors, in.nactors, &ro, &err);
    if (r) { render_inputs_free(&in); return cli_report(in.mesh, r, &err); }
    rc = 0;
    if (out) {
        mimic_image im = {0};
        if (sheet) r = mimic_render_sheet(&sc, sheet, &im, sheet_progress, &err);
        else r = mimic_render_frame(&sc, frame < 0 ? 0 : frame, 0, &im, &err);
        if (!r) r = mimic_png_write(out, im.w, im.h, im.rgb, &err);
        mimic_image_free(&im);
        if (r) rc = cli_report(r == MIMIC_ERR_USAGE ? in.mesh : out, r, &err);
    }
    if (!rc && mp4) rc = write_mp4(&sc, mp4, in.tgt_a.fps);
    mimic_scene_free(&sc);
    render_inputs_free(&in);
    return rc;
}
