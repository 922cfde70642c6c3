/* Software rasterizer, colour maps and PNG I/O (src/render): exact pixel
 * counts and shades on synthetic meshes, framing on a real animation,
 * determinism, refusals, and golden images of sydney.md2.
 * MIMIC_UPDATE_GOLDEN=1 rewrites the PNGs in tests/golden/ from the current code. */
#include "check.h"
#include "render/colormap.h"
#include "render/png_write.h"
#include "render/raster.h"
#include "util/util.h"

/* Two triangles making the square [x0,x1]×[y0,y1] at depth z. */
static void square(mimic_mesh *m, double *v, int *tri, double x0, double y0, double x1, double y1, double z) {
    double p[12] = {x0, y0, z, x1, y0, z, x1, y1, z, x0, y1, z};
    static const int t[6] = {0, 1, 2, 0, 2, 3};
    memcpy(v, p, sizeof p);
    memcpy(tri, t, sizeof t);
    memset(m, 0, sizeof *m);
    m->nv = 4;
    m->v = v;
    m->ntri = 2;
    m->tri = tri;
}

static void to_float(const double *v, int n, float *f) {
    for (int i = 0; i < 3 * n; i++) f[i] = (float)v[i];
}

static long count_fg(const mimic_image *im, int x0, int y0, int w, int h) {
    long n = 0;
    for (int y = y0; y < y0 + h; y++)
        for (int x = x0; x < x0 + w; x++)
            if (memcmp(im->rgb + 3 * ((size_t)y * im->w + x), mimic_render_bg, 3)) n++;
    return n;
}

/* The unit square framed in a 100×100 viewport with a 5% margin covers
 * pixel centres 5.5..94.5: exactly 90×90 pixels, each written once (the
 * shared diagonal loses the equal-depth test), shaded 190·(0.2 + 0.8·n·l)
 * with n = +Z and l = normalize(-0.25, 0.35, 0.9). */
TEST(unit_square_exact) {
    mimic_mesh m;
    double v[12];
    int tri[6];
    square(&m, v, tri, 0, 0, 1, 1, 0);
    float f[12];
    to_float(v, 4, f);
    mimic_camera cam;
    CHECK_OK(mimic_camera_fit(&cam, 0, MIMIC_UP_Y, f, 4, 100, 100, 0.05, &e_));
    CHECK_NEAR(cam.scale, 90.0, 1e-12);
    mimic_image im;
    CHECK_OK(mimic_image_alloc(&im, 100, 100, NULL, &e_));
    float z[100 * 100];
    for (int i = 0; i < 100 * 100; i++) z[i] = -INFINITY;
    long written = mimic_raster_mesh(&im, 0, 0, &cam, &m, f, NULL, 0, z);
    CHECK(written == 8100);
    CHECK(count_fg(&im, 0, 0, 100, 100) == 8100);
    CHECK(count_fg(&im, 5, 5, 90, 90) == 8100);
    double l = sqrt(0.25 * 0.25 + 0.35 * 0.35 + 0.9 * 0.9);
    int want = (int)lround(190 * (0.2 + 0.8 * 0.9 / l));
    CHECK(im.rgb[3 * (50 * 100 + 50)] == want);
    CHECK(im.rgb[3 * (5 * 100 + 5) + 1] == want);
    /* Side view of the same plane: seen edge-on, nothing but degenerate
     * triangles, so no pixel. */
    mimic_image_free(&im);
    CHECK_OK(mimic_image_alloc(&im, 100, 100, NULL, &e_));
    mimic_camera side;
    float g[12] = {0, 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1};   /* the square in the x = 0 plane */
    CHECK_OK(mimic_camera_fit(&side, 1, MIMIC_UP_Y, g, 4, 100, 100, 0.05, &e_));
    for (int i = 0; i < 100 * 100; i++) z[i] = -INFINITY;
    CHECK(mimic_raster_mesh(&im, 0, 0, &side, &m, g, NULL, 0, z) == 8100);
    for (int i = 0; i < 100 * 100; i++) z[i] = -INFINITY;
    CHECK(mimic_raster_mesh(&im, 0, 0, &cam, &m, g, NULL, 0, z) == 0);
    mimic_image_free(&im);
}

/* The nearer of two overlapping squares wins whatever the drawing order;
 * per-vertex colours come through shaded by the same factor. */
TEST(depth_test_and_colors) {
    double v[24];
    int tri[12];
    mimic_mesh a, b;
    square(&a, v, tri, 0, 0, 1, 1, 0);
    square(&b, v + 12, tri + 6, 0.25, 0.25, 0.75, 0.75, 0.5);
    float fa[12], fb[12], box[24];
    to_float(v, 4, fa);
    to_float(v + 12, 4, fb);
    memcpy(box, fa, sizeof fa);
    memcpy(box + 12, fb, sizeof fb);
    mimic_camera cam;
    CHECK_OK(mimic_camera_fit(&cam, 0, MIMIC_UP_Y, box, 8, 100, 100, 0.05, &e_));
    unsigned char red[12], blue[12];
    for (int i = 0; i < 4; i++) {
        memcpy(red + 3 * i, (unsigned char[3]){200, 0, 0}, 3);
        memcpy(blue + 3 * i, (unsigned char[3]){0, 0, 200}, 3);
    }
    for (int order = 0; order < 2; order++) {
        mimic_image im;
        CHECK_OK(mimic_image_alloc(&im, 100, 100, NULL, &e_));
        float z[100 * 100];
        for (int i = 0; i < 100 * 100; i++) z[i] = -INFINITY;
        if (order) {
            mimic_raster_mesh(&im, 0, 0, &cam, &b, fb, blue, 0, z);
            mimic_raster_mesh(&im, 0, 0, &cam, &a, fa, red, 0, z);
        } else {
            mimic_raster_mesh(&im, 0, 0, &cam, &a, fa, red, 0, z);
            mimic_raster_mesh(&im, 0, 0, &cam, &b, fb, blue, 0, z);
        }
        const unsigned char *c = im.rgb + 3 * (50 * 100 + 50), *o = im.rgb + 3 * (10 * 100 + 10);
        CHECK(c[2] > 150 && c[0] == 0);    /* blue square in front */
        CHECK(o[0] > 150 && o[2] == 0);    /* red around it */
        mimic_image_free(&im);
    }
}

TEST(colormaps) {
    unsigned char c[3];
    mimic_color_error(0, 0.02, c);
    CHECK(c[0] == 0 && c[1] == 0 && c[2] == 255);
    mimic_color_error(0.02, 0.02, c);
    CHECK(c[0] == 255 && c[1] == 0 && c[2] == 0);
    mimic_color_error(1.0, 0.02, c);             /* beyond max: clamped red */
    CHECK(c[0] == 255 && c[1] == 0 && c[2] == 0);
    mimic_color_error(0.01, 0.02, c);            /* jet(0.5) */
    CHECK(c[0] == 128 && c[1] == 255 && c[2] == 128);
    mimic_color_error(NAN, 0.02, c);
    CHECK(c[0] == 255 && c[2] == 0);
    float flags[3] = {0, 1, 0};
    unsigned char rgb[9];
    mimic_colorize(MIMIC_COLOR_PENETRATION, flags, 3, 0, rgb);
    CHECK(!memcmp(rgb, mimic_color_grey, 3) && rgb[3] == 220 && rgb[4] == 30 && !memcmp(rgb + 6, mimic_color_grey, 3));
    unsigned char l0[3], l12[3], l1[3];
    mimic_color_label(0, l0);
    mimic_color_label(12, l12);
    mimic_color_label(1, l1);
    CHECK(!memcmp(l0, l12, 3) && memcmp(l0, l1, 3));
    CHECK(mimic_color_mode_parse("error") == MIMIC_COLOR_ERROR && mimic_color_mode_parse("jet") == -1);
}

/* Loads sydney.md2 (342 raw vertices) and its first animation. */
static int load_sydney(mimic_character *c) {
    mimic_error err = {{0}};
    if (mimic_load(assimp_model("MD2/sydney.md2"), NULL, c, &err)) {
        fprintf(stderr, "sydney.md2: %s\n", err.msg);
        return 0;
    }
    return c->nanims > 0;
}

static mimic_result sydney_frame(const mimic_character *c, mimic_image *im, mimic_error *err) {
    mimic_actor a = {.mesh = &c->mesh, .frames = c->anims[0].pos, .nframes = c->anims[0].frames};
    mimic_render_options o = {.panel_w = 80, .panel_h = 120, .up = c->up,
                              .views = MIMIC_VIEW_FRONT | MIMIC_VIEW_SIDE};
    mimic_scene sc;
    mimic_result r = mimic_scene_init(&sc, &a, 1, &o, err);
    if (!r) r = mimic_render_frame(&sc, 0, 0, im, err);
    mimic_scene_free(&sc);
    return r;
}

/* Compares with tests/golden/NAME: at most 1% of pixels may differ by more
 * than 8/255 in a channel (room for libm differences across machines, none
 * for a changed camera, shading or layout). */
static void golden(const char *name, const mimic_image *im) {
    char path[256];
    snprintf(path, sizeof path, "tests/golden/%s", name);
    mimic_error err = {{0}};
    if (getenv("MIMIC_UPDATE_GOLDEN")) {
        CHECK(mimic_png_write(path, im->w, im->h, im->rgb, &err) == MIMIC_OK);
        fprintf(stderr, "updated %s\n", path);
        return;
    }
    int w, h;
    unsigned char *ref;
    if (mimic_png_read(path, &w, &h, &ref, &err)) {
        fprintf(stderr, "%s: %s (MIMIC_UPDATE_GOLDEN=1 writes it)\n", path, err.msg);
        CHECK(0);
        return;
    }
    CHECK(w == im->w && h == im->h);
    if (w == im->w && h == im->h) {
        long bad = 0;
        for (size_t i = 0; i < (size_t)w * h; i++)
            for (int k = 0; k < 3; k++)
                if (abs(ref[3 * i + k] - im->rgb[3 * i + k]) > 8) { bad++; break; }
        if (bad > (long)w * h / 100) fprintf(stderr, "%s: %ld of %d pixels differ\n", name, bad, w * h);
        CHECK(bad <= (long)w * h / 100);
    }
    free(ref);
}

TEST(sydney_golden_and_deterministic) {
    mimic_character c = {0};
    CHECK(load_sydney(&c));
    if (!c.nanims) { mimic_character_free(&c); return; }
    mimic_image a = {0}, b = {0};
    CHECK_OK(sydney_frame(&c, &a, &e_));
    CHECK_OK(sydney_frame(&c, &b, &e_));
    CHECK(a.w == 160 && a.h == 120);
    CHECK(a.rgb && b.rgb && !memcmp(a.rgb, b.rgb, (size_t)a.w * a.h * 3));
    /* A character, not a speck: over 5% of each panel is covered. */
    CHECK(count_fg(&a, 0, 0, 80, 120) > 80 * 120 / 20);
    CHECK(count_fg(&a, 80, 0, 80, 120) > 80 * 120 / 20);
    golden("sydney_front_side.png", &a);
    /* PNG bytes are deterministic too, and read back to the same pixels. */
    char p1[300], p2[300];
    snprintf(p1, sizeof p1, "%s/a.png", test_tmpdir());
    snprintf(p2, sizeof p2, "%s/b.png", test_tmpdir());
    CHECK_OK(mimic_png_write(p1, a.w, a.h, a.rgb, &e_));
    CHECK_OK(mimic_png_write(p2, b.w, b.h, b.rgb, &e_));
    unsigned char *f1 = NULL, *f2 = NULL;
    size_t n1 = 0, n2 = 0;
    CHECK_OK(mimic_read_file(p1, 1 << 24, 0, &f1, &n1, &e_));
    CHECK_OK(mimic_read_file(p2, 1 << 24, 0, &f2, &n2, &e_));
    CHECK(n1 == n2 && f1 && f2 && !memcmp(f1, f2, n1));
    int w, h;
    unsigned char *back = NULL;
    CHECK_OK(mimic_png_read(p1, &w, &h, &back, &e_));
    CHECK(back && w == a.w && h == a.h && !memcmp(back, a.rgb, (size_t)w * h * 3));
    free(f1); free(f2); free(back);
    mimic_image_free(&a);
    mimic_image_free(&b);
    mimic_character_free(&c);
}

/* Framing over all frames: the union of the silhouettes of every frame of
 * the clip spans the panel less the 5% margins along the limiting axis
 * (here the height: 0.9 × 120 = 108 pixel rows, ±1 for sampling). */
TEST(sydney_framed_on_all_frames) {
    mimic_character c = {0};
    CHECK(load_sydney(&c));
    if (!c.nanims) { mimic_character_free(&c); return; }
    const mimic_anim *an = &c.anims[0];
    mimic_actor a = {.mesh = &c.mesh, .frames = an->pos, .nframes = an->frames};
    mimic_render_options o = {.panel_w = 120, .panel_h = 120, .up = c.up, .views = MIMIC_VIEW_FRONT};
    mimic_scene sc;
    CHECK_OK(mimic_scene_init(&sc, &a, 1, &o, &e_));
    int top = 120, bottom = -1;
    for (int k = 0; k < an->frames; k++) {
        mimic_image im;
        if (mimic_render_frame(&sc, k, 0, &im, NULL)) { CHECK(0); break; }
        for (int y = 0; y < 120; y++)
            if (count_fg(&im, 0, y, 120, 1)) {
                if (y < top) top = y;
                if (y > bottom) bottom = y;
            }
        mimic_image_free(&im);
    }
    CHECK_NEAR(bottom - top + 1, 108, 1);
    CHECK_NEAR(top, 6, 1);
    mimic_scene_free(&sc);
    mimic_character_free(&c);
}

/* A 4-frame contact sheet in error colours (value: the vertex's height
 * fraction, a real per-vertex scalar) with labels and the scale bar. */
TEST(sydney_sheet_golden) {
    mimic_character c = {0};
    CHECK(load_sydney(&c));
    if (!c.nanims) { mimic_character_free(&c); return; }
    const mimic_anim *an = &c.anims[0];
    int nv = c.mesh.nv, up = c.up == MIMIC_UP_Z ? 2 : 1;
    float *val = calloc((size_t)nv * an->frames, sizeof(float));
    double lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < nv; i++) {
        lo = fmin(lo, c.mesh.v[3 * i + up]);
        hi = fmax(hi, c.mesh.v[3 * i + up]);
    }
    for (int k = 0; k < an->frames; k++)
        for (int i = 0; i < nv; i++)
            val[(size_t)k * nv + i] = (float)((an->pos[((size_t)k * nv + i) * 3 + up] - lo) / (hi - lo) * 0.02);
    mimic_actor a = {.mesh = &c.mesh, .frames = an->pos, .nframes = an->frames, .mode = MIMIC_COLOR_ERROR,
                     .values = val, .values_per_frame = 1, .max = 0.02};
    mimic_render_options o = {.panel_w = 60, .panel_h = 80, .up = c.up, .views = MIMIC_VIEW_FRONT,
                              .smooth = 1, .scale_max_label = "2.0% of height"};
    mimic_scene sc;
    CHECK_OK(mimic_scene_init(&sc, &a, 1, &o, &e_));
    mimic_image im = {0};
    CHECK_OK(mimic_render_sheet(&sc, 4, &im, NULL, &e_));
    CHECK(im.w == 120 && im.h == 2 * (80 + 12) + 30);
    if (im.rgb) {
        /* Scale bar: blue at its left end, red at its right end. */
        const unsigned char *l = im.rgb + 3 * ((size_t)(184 + 8) * im.w + 8);
        const unsigned char *r = im.rgb + 3 * ((size_t)(184 + 8) * im.w + im.w - 9);
        CHECK(l[2] > 200 && l[0] < 20 && r[0] > 200 && r[2] < 20);
        golden("sydney_sheet_error.png", &im);
    }
    mimic_image_free(&im);
    mimic_scene_free(&sc);
    free(val);
    mimic_character_free(&c);
}

TEST(blank_input_refused) {
    double v[12];
    int tri[6];
    mimic_mesh m;
    square(&m, v, tri, 0, 0, 1, 1, 0);
    float f[12];
    to_float(v, 4, f);
    mimic_render_options o = {.panel_w = 64, .panel_h = 64};
    mimic_scene sc;
    mimic_error err = {{0}};
    mimic_mesh none = m;
    none.ntri = 0;
    mimic_actor a = {.mesh = &none, .frames = f, .nframes = 1};
    CHECK(mimic_scene_init(&sc, &a, 1, &o, &err) == MIMIC_ERR_INPUT && strstr(err.msg, "nothing to render"));
    float point[12] = {1, 2, 3, 1, 2, 3, 1, 2, 3, 1, 2, 3};
    a = (mimic_actor){.mesh = &m, .frames = point, .nframes = 1};
    CHECK(mimic_scene_init(&sc, &a, 1, &o, &err) == MIMIC_ERR_INPUT && strstr(err.msg, "one point"));
    float bad[12];
    memcpy(bad, f, sizeof bad);
    bad[4] = NAN;
    a.frames = bad;
    CHECK(mimic_scene_init(&sc, &a, 1, &o, &err) == MIMIC_ERR_INPUT);
    a = (mimic_actor){.mesh = &m, .frames = f, .nframes = 0};
    CHECK(mimic_scene_init(&sc, &a, 1, &o, &err) == MIMIC_ERR_INPUT);
    a = (mimic_actor){.mesh = &m, .frames = f, .nframes = 1, .mode = MIMIC_COLOR_ERROR};
    CHECK(mimic_scene_init(&sc, &a, 1, &o, &err) == MIMIC_ERR_USAGE);   /* no values */
    mimic_image im;
    CHECK(mimic_image_alloc(&im, 0, 10, NULL, &err) == MIMIC_ERR_USAGE);
    CHECK(mimic_png_write("/nonexistent-dir/x.png", 1, 1, (unsigned char[3]){0, 0, 0}, &err) != MIMIC_OK);
    a = (mimic_actor){.mesh = &m, .frames = f, .nframes = 1};
    CHECK_OK(mimic_scene_init(&sc, &a, 1, &o, &e_));
    CHECK(mimic_render_frame(&sc, 1, 0, &im, &err) == MIMIC_ERR_USAGE);   /* frame out of range */
    mimic_scene_free(&sc);
}

static void write_text(const char *path, const char *s) {
    FILE *f = fopen(path, "w");
    if (f) { fputs(s, f); fclose(f); }
}

TEST(values_files_and_components) {
    mimic_character c = {0};
    CHECK(load_sydney(&c));
    if (!c.nanims) { mimic_character_free(&c); return; }
    float *lab = calloc((size_t)c.mesh.nv, sizeof(float));
    int n = mimic_labels_components(&c.mesh, lab);
    mimic_mesh_stats st;
    CHECK_OK(mimic_mesh_stats_compute(&c.mesh, &st, &e_));
    CHECK(n == st.components);
    CHECK(lab[0] == 0);
    free(lab);
    mimic_character_free(&c);

    /* Text: one value a vertex, or a vertex a frame; anything else refused. */
    char p[300];
    snprintf(p, sizeof p, "%s/vals.txt", test_tmpdir());
    write_text(p, "# flags\n0 1\n1\n");
    float *v = NULL;
    int per = -1;
    CHECK_OK(mimic_values_read(p, 3, 2, &v, &per, &e_));
    CHECK(v && per == 0 && v[0] == 0 && v[1] == 1 && v[2] == 1);
    free(v);
    write_text(p, "0 1 2 3 4 5");
    CHECK_OK(mimic_values_read(p, 3, 2, &v, &per, &e_));
    CHECK(v && per == 1 && v[5] == 5);
    free(v);
    mimic_error err = {{0}};
    write_text(p, "0 1 2 3");
    CHECK(mimic_values_read(p, 3, 2, &v, &per, &err) == MIMIC_ERR_INPUT && !v);
    write_text(p, "0 1 x");
    CHECK(mimic_values_read(p, 3, 2, &v, &per, &err) == MIMIC_ERR_INPUT && !v);
    /* PLY vertex colours: one label per distinct colour, in order. */
    snprintf(p, sizeof p, "%s/parts.ply", test_tmpdir());
    write_text(p, "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                  "property float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
                  "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
                  "0 0 0 255 0 0\n1 0 0 0 255 0\n0 1 0 255 0 0\n3 0 1 2\n");
    CHECK_OK(mimic_values_read(p, 3, 1, &v, &per, &e_));
    CHECK(v && v[0] == 0 && v[1] == 1 && v[2] == 0);
    free(v);
    CHECK(mimic_values_read(p, 4, 1, &v, &per, &err) == MIMIC_ERR_INPUT);
    /* Binary little-endian PLY with float colours. */
    FILE *f = fopen(p, "wb");
    if (f) {
        fputs("ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
              "property float red\nproperty float green\nproperty float blue\nend_header\n", f);
        float rows[8] = {0, 0.5f, 0.5f, 0.5f, 1, 0.1f, 0.2f, 0.3f};
        fwrite(rows, sizeof rows, 1, f);
        fclose(f);
    }
    CHECK_OK(mimic_values_read(p, 2, 1, &v, &per, &e_));
    CHECK(v && v[0] == 0 && v[1] == 1);
    free(v);
    /* Error against a reference: distance over height. */
    float pos[6] = {0, 0, 0, 1, 1, 1}, ref[6] = {0, 0, 0.5f, 1, 1, 1}, out[2];
    mimic_values_error(pos, 1, ref, 1, 2, 2.0, out);
    CHECK_NEAR(out[0], 0.25, 1e-7);
    CHECK_NEAR(out[1], 0, 0);
}

TEST(text) {
    mimic_image im;
    CHECK_OK(mimic_image_alloc(&im, 40, 10, NULL, &e_));
    unsigned char black[3] = {0, 0, 0};
    mimic_draw_text(&im, 1, 1, "0%", 1, black);
    CHECK(mimic_text_width("0%", 1) == 11);
    /* Lit pixels of the glyph rows: '0' 3+2+3+3+3+2+3 = 19, '%' 2+3+1+1+1+3+2 = 13. */
    CHECK(count_fg(&im, 1, 1, 5, 7) == 19);
    CHECK(count_fg(&im, 7, 1, 5, 7) == 13);
    mimic_draw_text(&im, 38, 8, "W", 3, black);   /* clipped, no crash */
    mimic_image_free(&im);
}

int main(void) {
    RUN(unit_square_exact);
    RUN(depth_test_and_colors);
    RUN(colormaps);
    RUN(sydney_golden_and_deterministic);
    RUN(sydney_framed_on_all_frames);
    RUN(sydney_sheet_golden);
    RUN(blank_input_refused);
    RUN(values_files_and_components);
    RUN(text);
    DONE("test_render");
}
