#include "render/raster.h"
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "geometry/normals.h"
#include "util/util.h"

const unsigned char mimic_render_bg[3] = {255, 255, 255};
static const unsigned char ink[3] = {40, 40, 40};

mimic_result mimic_image_alloc(mimic_image *im, int w, int h, const unsigned char fill[3],
                               mimic_error *err) {
    im->w = im->h = 0;
    im->rgb = NULL;
    if (w < 1 || h < 1 || w > 16384 || h > 16384)
        return mimic_fail(err, MIMIC_ERR_USAGE, "image of %d×%d pixels refused (1..16384 each)", w, h);
    im->rgb = mimic_calloc((size_t)w * h, 3);
    if (!im->rgb) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for a %d×%d image", w, h);
    im->w = w;
    im->h = h;
    if (!fill) fill = mimic_render_bg;
    for (size_t i = 0; i < (size_t)w * h; i++) memcpy(im->rgb + 3 * i, fill, 3);
    return MIMIC_OK;
}

void mimic_image_free(mimic_image *im) {
    free(im->rgb);
    im->rgb = NULL;
    im->w = im->h = 0;
}

/* ------------------------------------------------------------------ font */

/* 5×7 glyphs, one byte a row, bit 4 = leftmost column. */
static const struct { char c; unsigned char row[7]; } font[] = {
    {'0', {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}}, {'1', {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E}},
    {'2', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}}, {'3', {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E}},
    {'4', {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}}, {'5', {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E}},
    {'6', {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}}, {'7', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}}, {'9', {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}},
    {'%', {0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03}}, {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0C, 0x0C}},
    {'-', {0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00}}, {':', {0x00, 0x0C, 0x0C, 0x00, 0x0C, 0x0C, 0x00}},
    {'/', {0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00}}, {'(', {0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02}},
    {')', {0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08}}, {'=', {0x00, 0x00, 0x1F, 0x00, 0x1F, 0x00, 0x00}},
    {'+', {0x00, 0x04, 0x04, 0x1F, 0x04, 0x04, 0x00}}, {'?', {0x0E, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04}},
    {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'Q', {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}}, {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}},
    {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}}, {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04}},
    {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}}, {'X', {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11}},
    {'Y', {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}}, {'Z', {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}},
};

static const unsigned char *glyph(char c) {
    if (c == ' ') return NULL;
    char u = (char)toupper((unsigned char)c);
    size_t n = sizeof font / sizeof font[0];
    for (size_t i = 0; i < n; i++)
        if (font[i].c == u) return font[i].row;
    for (size_t i = 0; i < n; i++)
        if (font[i].c == '?') return font[i].row;
    return NULL;
}

static void put(mimic_image *im, int x, int y, const unsigned char rgb[3]) {
    if (x >= 0 && y >= 0 && x < im->w && y < im->h) memcpy(im->rgb + 3 * ((size_t)y * im->w + x), rgb, 3);
}

int mimic_text_width(const char *text, int scale) {
    int n = (int)strlen(text);
    return n ? (6 * n - 1) * scale : 0;
}

void mimic_draw_text(mimic_image *im, int x, int y, const char *text, int scale,
                     const unsigned char rgb[3]) {
    if (scale < 1) scale = 1;
    for (int k = 0; text[k]; k++, x += 6 * scale) {
        const unsigned char *g = glyph(text[k]);
        if (!g) continue;
        for (int r = 0; r < 7; r++)
            for (int c = 0; c < 5; c++)
                if (g[r] >> (4 - c) & 1)
                    for (int dy = 0; dy < scale; dy++)
                        for (int dx = 0; dx < scale; dx++)
                            put(im, x + c * scale + dx, y + r * scale + dy, rgb);
    }
}

/* ------------------------------------------------------------------ camera */

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

void mimic_camera_axes(int side, mimic_up up, double right[3], double upv[3], double back[3]) {
    /* The y-up camera, turned with the character (mimic_reorient_d). */
    double axes[9] = {side ? 0 : 1, 0, side ? -1 : 0, 0, 1, 0, side ? 1 : 0, 0, side ? 0 : 1};
    mimic_reorient_d(axes, 3, MIMIC_UP_Y, up ? up : MIMIC_UP_Y);
    memcpy(right, axes, 3 * sizeof *right);
    memcpy(upv, axes + 3, 3 * sizeof *upv);
    memcpy(back, axes + 6, 3 * sizeof *back);
}

mimic_result mimic_camera_fit(mimic_camera *cam, int side, mimic_up up, const float *pts,
                              size_t npoints, int w, int h, double margin, mimic_error *err) {
    if (npoints == 0) return mimic_fail(err, MIMIC_ERR_INPUT, "nothing to render: no vertices");
    if (w < 1 || h < 1) return mimic_fail(err, MIMIC_ERR_USAGE, "viewport of %d×%d pixels", w, h);
    if (!mimic_all_finite_f(pts, npoints * 3))
        return mimic_fail(err, MIMIC_ERR_INPUT, "non-finite vertex coordinates");
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < npoints; i++)
        for (int d = 0; d < 3; d++) {
            double x = pts[3 * i + d];
            if (x < lo[d]) lo[d] = x;
            if (x > hi[d]) hi[d] = x;
        }
    mimic_camera_axes(side, up, cam->right, cam->up, cam->back);
    double ext_r = 0, ext_u = 0;
    for (int d = 0; d < 3; d++) {
        cam->center[d] = 0.5 * (lo[d] + hi[d]);
        ext_r += fabs(cam->right[d]) * (hi[d] - lo[d]);
        ext_u += fabs(cam->up[d]) * (hi[d] - lo[d]);
    }
    double size = fmax(ext_r, ext_u);
    if (!(size > 1e-12 * fmax(1.0, fabs(lo[0]) + fabs(lo[1]) + fabs(lo[2]))))
        return mimic_fail(err, MIMIC_ERR_INPUT, "nothing to render: all vertices at one point");
    if (!(margin >= 0 && margin < 0.45)) margin = 0.05;
    double fill = 1 - 2 * margin;
    double sr = ext_r > 0 ? w * fill / ext_r : INFINITY;
    double su = ext_u > 0 ? h * fill / ext_u : INFINITY;
    cam->scale = fmin(sr, su);
    cam->w = w;
    cam->h = h;
    return MIMIC_OK;
}

/* ------------------------------------------------------------------ raster */

/* A key light from the viewer, a little above and to the left: shapes read
 * better than under a pure headlight. In camera coordinates (right, up, back). */
static const double light_cam[3] = {-0.25, 0.35, 0.9};
static const double ambient = 0.2;

static void normalize3(double v[3]) {
    double n = sqrt(dot3(v, v));
    if (n > 0) { v[0] /= n; v[1] /= n; v[2] /= n; }
}

static void tri_normal(const float *a, const float *b, const float *c, double n[3]) {
    double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double e2[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
}

long mimic_raster_mesh(mimic_image *im, int x0, int y0, const mimic_camera *cam,
                       const mimic_mesh *m, const float *pos, const unsigned char *rgb,
                       int smooth, float *zbuf) {
    int nv = m->nv, w = cam->w, h = cam->h;
    if (x0 < 0 || y0 < 0 || x0 + w > im->w || y0 + h > im->h) return -1;
    double *scr = mimic_calloc((size_t)nv, 3 * sizeof(double));
    double *vn = smooth ? mimic_calloc((size_t)nv, 3 * sizeof(double)) : NULL;
    int use_weld = m->weld && m->nwelded > 0;
    double *wn = smooth && use_weld ? mimic_calloc((size_t)m->nwelded, 3 * sizeof(double)) : NULL;
    if (!scr || (smooth && !vn) || (smooth && use_weld && !wn)) {
        free(scr); free(vn); free(wn);
        return -1;
    }
    double light[3];
    for (int d = 0; d < 3; d++)
        light[d] = light_cam[0] * cam->right[d] + light_cam[1] * cam->up[d] + light_cam[2] * cam->back[d];
    normalize3(light);
    for (int i = 0; i < nv; i++) {
        double p[3] = {pos[3 * i] - cam->center[0], pos[3 * i + 1] - cam->center[1],
                       pos[3 * i + 2] - cam->center[2]};
        scr[3 * i] = 0.5 * w + cam->scale * dot3(p, cam->right);
        scr[3 * i + 1] = 0.5 * h - cam->scale * dot3(p, cam->up);
        scr[3 * i + 2] = dot3(p, cam->back);
    }
    if (smooth) {
        /* Area-weighted (unnormalised cross products) normals, summed per
         * welded vertex so duplicated seam vertices share one normal. */
        mimic_normal_sums(NULL, pos, m->tri, m->ntri, use_weld ? m->weld : NULL,
                          use_weld ? m->nwelded : nv, use_weld ? wn : vn);
        for (int i = 0; i < nv; i++) {
            const double *s = use_weld ? wn + 3 * m->weld[i] : vn + 3 * i;
            memmove(vn + 3 * i, s, 3 * sizeof(double));
            normalize3(vn + 3 * i);
        }
    }
    long written = 0;
    for (int t = 0; t < m->ntri; t++) {
        const int *f = m->tri + 3 * t;
        const double *A = scr + 3 * f[0], *B = scr + 3 * f[1], *C = scr + 3 * f[2];
        double area = (B[0] - A[0]) * (C[1] - A[1]) - (B[1] - A[1]) * (C[0] - A[0]);
        if (!(fabs(area) > 1e-12)) continue;
        double fn[3];
        tri_normal(pos + 3 * f[0], pos + 3 * f[1], pos + 3 * f[2], fn);
        normalize3(fn);
        int xa = (int)floor(fmin(A[0], fmin(B[0], C[0])) - 0.5), xb = (int)ceil(fmax(A[0], fmax(B[0], C[0])));
        int ya = (int)floor(fmin(A[1], fmin(B[1], C[1])) - 0.5), yb = (int)ceil(fmax(A[1], fmax(B[1], C[1])));
        if (xa < 0) xa = 0;
        if (ya < 0) ya = 0;
        if (xb > w - 1) xb = w - 1;
        if (yb > h - 1) yb = h - 1;
        for (int y = ya; y <= yb; y++) {
            double py = y + 0.5;
            for (int x = xa; x <= xb; x++) {
                double px = x + 0.5;
                double b0 = ((B[0] - px) * (C[1] - py) - (B[1] - py) * (C[0] - px)) / area;
                double b1 = ((C[0] - px) * (A[1] - py) - (C[1] - py) * (A[0] - px)) / area;
                double b2 = 1 - b0 - b1;
                if (b0 < 0 || b1 < 0 || b2 < 0) continue;
                double z = b0 * A[2] + b1 * B[2] + b2 * C[2];
                float *zp = zbuf + (size_t)y * w + x;
                if (!(z > *zp)) continue;
                *zp = (float)z;
                double n[3];
                if (smooth) {
                    for (int d = 0; d < 3; d++)
                        n[d] = b0 * vn[3 * f[0] + d] + b1 * vn[3 * f[1] + d] + b2 * vn[3 * f[2] + d];
                    normalize3(n);
                } else {
                    memcpy(n, fn, sizeof n);
                }
                double shade = ambient + (1 - ambient) * fabs(dot3(n, light));
                unsigned char *out = im->rgb + 3 * ((size_t)(y0 + y) * im->w + (x0 + x));
                for (int d = 0; d < 3; d++) {
                    double c = rgb ? b0 * rgb[3 * f[0] + d] + b1 * rgb[3 * f[1] + d] + b2 * rgb[3 * f[2] + d]
                                   : mimic_color_grey[d];
                    out[d] = (unsigned char)lround(fmin(255.0, c * shade));
                }
                written++;
            }
        }
    }
    free(scr); free(vn); free(wn);
    return written;
}

/* ------------------------------------------------------------------ scenes */

enum { LABEL_STRIP = 12, SCALE_STRIP = 30 };

mimic_result mimic_scene_init(mimic_scene *sc, const mimic_actor *actors, int nactors,
                              const mimic_render_options *opt, mimic_error *err) {
    memset(sc, 0, sizeof *sc);
    if (nactors < 1 || nactors > MIMIC_SCENE_MAX_ACTORS)
        return mimic_fail(err, MIMIC_ERR_USAGE, "%d characters to render (1..%d)", nactors,
                          MIMIC_SCENE_MAX_ACTORS);
    sc->opt = *opt;
    if (!sc->opt.views) sc->opt.views = MIMIC_VIEW_FRONT;
    if (!sc->opt.up) sc->opt.up = MIMIC_UP_Y;
    if (!(sc->opt.margin > 0)) sc->opt.margin = 0.05;
    int pw = sc->opt.panel_w, ph = sc->opt.panel_h;
    if (pw < 8 || ph < 8 || pw > 8192 || ph > 8192)
        return mimic_fail(err, MIMIC_ERR_USAGE, "panel size %d×%d refused (8..8192 each)", pw, ph);
    sc->nviews = (sc->opt.views & MIMIC_VIEW_FRONT ? 1 : 0) + (sc->opt.views & MIMIC_VIEW_SIDE ? 1 : 0);
    if (!sc->nviews) return mimic_fail(err, MIMIC_ERR_USAGE, "no view selected");
    sc->nactors = nactors;
    int maxnv = 0;
    for (int a = 0; a < nactors; a++) {
        const mimic_actor *ac = &actors[a];
        sc->actors[a] = *ac;
        if (!ac->mesh || ac->mesh->nv <= 0 || ac->mesh->ntri <= 0)
            return mimic_fail(err, MIMIC_ERR_INPUT, "nothing to render: a mesh without triangles");
        if (!ac->frames || ac->nframes <= 0)
            return mimic_fail(err, MIMIC_ERR_INPUT, "nothing to render: no frames");
        if (ac->mode != MIMIC_COLOR_PLAIN && !ac->values)
            return mimic_fail(err, MIMIC_ERR_USAGE, "colour mode without per-vertex values");
        if (ac->mode == MIMIC_COLOR_ERROR) {
            if (!(ac->max > 0 && isfinite(ac->max)))
                return mimic_fail(err, MIMIC_ERR_USAGE, "error scale maximum must be > 0");
            sc->has_error = 1;
            sc->error_max = ac->max;
        }
        if (ac->nframes > sc->nframes) sc->nframes = ac->nframes;
        if (ac->mesh->nv > maxnv) maxnv = ac->mesh->nv;
        int v = 0;
        for (int side = 0; side < 2; side++) {
            if (!(sc->opt.views & (side ? MIMIC_VIEW_SIDE : MIMIC_VIEW_FRONT))) continue;
            mimic_up up = ac->up ? ac->up : sc->opt.up;
            mimic_result r = mimic_camera_fit(&sc->cam[a][v++], side, up, ac->frames,
                                              (size_t)ac->nframes * ac->mesh->nv, pw, ph,
                                              sc->opt.margin, err);
            if (r) return r;
        }
    }
    sc->zbuf = mimic_calloc((size_t)pw * ph, sizeof(float));
    sc->colors = mimic_calloc((size_t)maxnv, 3);
    if (!sc->zbuf || !sc->colors) {
        mimic_scene_free(sc);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    return MIMIC_OK;
}

void mimic_scene_free(mimic_scene *sc) {
    free(sc->zbuf);
    free(sc->colors);
    sc->zbuf = NULL;
    sc->colors = NULL;
}

static int panels_w(const mimic_scene *sc) { return sc->opt.panel_w * sc->nactors * sc->nviews; }

void mimic_scene_frame_size(const mimic_scene *sc, int *w, int *h) {
    *w = panels_w(sc);
    *h = sc->opt.panel_h + (sc->has_error ? SCALE_STRIP : 0);
}

/* Draws frame k's panels with their top-left corner at (x0, y0). */
static mimic_result draw_panels(mimic_scene *sc, int k, mimic_image *im, int x0, int y0,
                                mimic_error *err) {
    int pw = sc->opt.panel_w, ph = sc->opt.panel_h;
    for (int a = 0; a < sc->nactors; a++) {
        const mimic_actor *ac = &sc->actors[a];
        int f = k < ac->nframes ? k : ac->nframes - 1;
        int nv = ac->mesh->nv;
        const float *pos = ac->frames + (size_t)f * nv * 3;
        const unsigned char *rgb = NULL;
        if (ac->mode != MIMIC_COLOR_PLAIN) {
            const float *vals = ac->values + (ac->values_per_frame ? (size_t)f * nv : 0);
            mimic_colorize(ac->mode, vals, nv, ac->max, sc->colors);
            rgb = sc->colors;
        }
        for (int v = 0; v < sc->nviews; v++) {
            for (size_t i = 0; i < (size_t)pw * ph; i++) sc->zbuf[i] = -INFINITY;
            int x = x0 + (a * sc->nviews + v) * pw;
            if (mimic_raster_mesh(im, x, y0, &sc->cam[a][v], ac->mesh, pos, rgb, sc->opt.smooth,
                                  sc->zbuf) < 0)
                return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory while rendering");
        }
    }
    return MIMIC_OK;
}

/* The error colour scale: a jet gradient 0..max with its two labels. */
static void draw_scale_bar(mimic_scene *sc, mimic_image *im, int y0) {
    int x0 = 8, x1 = im->w - 8;
    if (x1 - x0 < 16) { x0 = 0; x1 = im->w; }
    for (int x = x0; x < x1; x++) {
        unsigned char c[3];
        mimic_color_error((x - x0 + 0.5) / (x1 - x0) * sc->error_max, sc->error_max, c);
        for (int y = y0 + 4; y < y0 + 14; y++) put(im, x, y, c);
    }
    char right[64];
    if (sc->opt.scale_max_label) snprintf(right, sizeof right, "%s", sc->opt.scale_max_label);
    else snprintf(right, sizeof right, "%g", sc->error_max);
    mimic_draw_text(im, x0, y0 + 18, "0", 1, ink);
    mimic_draw_text(im, x1 - mimic_text_width(right, 1), y0 + 18, right, 1, ink);
}

mimic_result mimic_render_frame(mimic_scene *sc, int k, int label, mimic_image *out,
                                mimic_error *err) {
    if (k < 0 || k >= sc->nframes)
        return mimic_fail(err, MIMIC_ERR_USAGE, "frame %d out of range (0..%d)", k, sc->nframes - 1);
    int w, h;
    mimic_scene_frame_size(sc, &w, &h);
    mimic_result r = mimic_image_alloc(out, w, h, NULL, err);
    if (r) return r;
    r = draw_panels(sc, k, out, 0, 0, err);
    if (r) { mimic_image_free(out); return r; }
    if (label) {
        char s[32];
        snprintf(s, sizeof s, "frame %d", k);
        mimic_draw_text(out, 4, 4, s, 1, ink);
    }
    if (sc->has_error) draw_scale_bar(sc, out, sc->opt.panel_h);
    return MIMIC_OK;
}

mimic_result mimic_render_sheet(mimic_scene *sc, int n, mimic_image *out,
                                void (*progress)(int done, int total), mimic_error *err) {
    if (n < 1) return mimic_fail(err, MIMIC_ERR_USAGE, "a contact sheet needs at least 1 frame");
    if (n > sc->nframes) n = sc->nframes;
    int cols = (int)ceil(sqrt((double)n));
    int rows = (n + cols - 1) / cols;
    int cw = panels_w(sc), ch = sc->opt.panel_h + LABEL_STRIP;
    if ((long)cw * cols > 16384 || (long)ch * rows + SCALE_STRIP > 16384)
        return mimic_fail(err, MIMIC_ERR_USAGE, "contact sheet too large: use fewer frames or a smaller --size");
    mimic_result r = mimic_image_alloc(out, cw * cols, ch * rows + (sc->has_error ? SCALE_STRIP : 0),
                                       NULL, err);
    if (r) return r;
    static const unsigned char rule[3] = {210, 210, 210};
    for (int i = 0; i < n; i++) {
        /* Evenly spaced, first and last included. */
        int k = n == 1 ? 0 : (int)lround((double)i * (sc->nframes - 1) / (n - 1));
        int x = (i % cols) * cw, y = (i / cols) * ch;
        char s[32];
        snprintf(s, sizeof s, "frame %d", k);
        mimic_draw_text(out, x + 3, y + 3, s, 1, ink);
        r = draw_panels(sc, k, out, x, y + LABEL_STRIP, err);
        if (r) { mimic_image_free(out); return r; }
        /* Thin rules between cells. */
        for (int yy = y; yy < y + ch; yy++) put(out, x + cw - 1, yy, rule);
        for (int xx = x; xx < x + cw; xx++) put(out, xx, y + ch - 1, rule);
        if (progress) progress(i + 1, n);
    }
    if (sc->has_error) draw_scale_bar(sc, out, ch * rows);
    return MIMIC_OK;
}
