/* A small deterministic software rasterizer for looking at results without a
 * GPU: z-buffered triangles, Lambert shading (flat or per-vertex normals) with
 * a little ambient, per-vertex colours, orthographic cameras framed on the
 * bounding box of every frame, contact sheets with frame labels and an error
 * scale bar. Internal to mimic (src/render); `mimic render` and `mimic view`
 * use it. Everything is double precision, single-threaded and in a fixed
 * order, so the same input gives the same bytes on every run. */
#ifndef MIMIC_RASTER_H
#define MIMIC_RASTER_H
#include "mimic.h"
#include "render/colormap.h"

/* An RGB image: w×h pixels, row-major, top row first, 3 bytes a pixel. */
typedef struct mimic_image {
    int w, h;
    unsigned char *rgb;
} mimic_image;

/* Background of every render (white: no palette colour is near it). */
extern const unsigned char mimic_render_bg[3];

/* Allocates w×h (1..16384 each) filled with `fill` (NULL: the background). */
mimic_result mimic_image_alloc(mimic_image *im, int w, int h, const unsigned char fill[3],
                               mimic_error *err);
void mimic_image_free(mimic_image *im);

/* Draws `text` (ASCII; letters drawn upper-case, unknown characters as '?')
 * with the built-in 5×7 font at integer scale `scale` (>= 1); (x, y) is the
 * top-left corner; glyphs advance 6·scale pixels. Clipped to the image. */
void mimic_draw_text(mimic_image *im, int x, int y, const char *text, int scale,
                     const unsigned char rgb[3]);
/* Width in pixels of `text` drawn at `scale`. */
int mimic_text_width(const char *text, int scale);

/* An orthographic camera looking along -back, with screen axes right/up
 * (orthonormal, right = up × back). A world point p lands at pixel
 *   sx = w/2 + scale·(p−center)·right,  sy = h/2 − scale·(p−center)·up
 * (pixel (i, j) covers [i, i+1)×[j, j+1), sampled at its centre); depth
 * (p−center)·back grows towards the viewer. */
typedef struct mimic_camera {
    double right[3], up[3], back[3];
    double center[3];
    double scale;      /* pixels per model unit */
    int w, h;          /* viewport in pixels */
} mimic_camera;

/* Camera axes for a view of a character whose up direction is `up` (UNKNOWN:
 * +y): for +y, front (side 0) looks from +Z with right = +X, side (side 1)
 * from +X with right = −Z; for any other up, those axes turned by
 * mimic_reorient_d from +y to up (+z: front from −Y, right = +X; side from
 * +X, right = +Y), so a character turned the same way renders the same. */
void mimic_camera_axes(int side, mimic_up up, double right[3], double upv[3], double back[3]);

/* Frames the axis-aligned bounding box of `npoints` points (npoints×3 floats,
 * e.g. every frame of an animation, frames·nv points) in a w×h viewport:
 * center = box centre, scale such that the box's projection fills the
 * viewport less `margin` (fraction of the viewport on each side, e.g. 0.05).
 * Refuses an empty or all-one-point set and non-finite coordinates. */
mimic_result mimic_camera_fit(mimic_camera *cam, int side, mimic_up up, const float *pts,
                              size_t npoints, int w, int h, double margin, mimic_error *err);

/* Rasterizes the triangles m->tri (m->ntri×3 raw indices) with positions
 * pos (m->nv×3) and per-vertex colours rgb (m->nv×3 bytes, NULL: grey) into
 * the cam->w×cam->h viewport of `im` whose top-left pixel is (x0, y0),
 * depth-testing against zbuf (cam->w·cam->h floats; the caller clears it to
 * -INFINITY before the first mesh of a viewport). smooth: normals are
 * per-vertex (area-weighted over the welded vertex, so UV seams do not show)
 * and interpolated; else one normal a triangle. Both sides of a triangle are
 * lit alike (meshes in the wild have mixed windings). Returns the number of
 * pixels written, or -1 when the viewport does not fit in `im` or memory
 * runs out. */
long mimic_raster_mesh(mimic_image *im, int x0, int y0, const mimic_camera *cam,
                       const mimic_mesh *m, const float *pos, const unsigned char *rgb,
                       int smooth, float *zbuf);

/* One character shown in a render: a mesh, its frames and how to colour it.
 *  frames    nframes×mesh->nv×3 positions (an animation's pos, or mesh->v
 *            converted)
 *  values    per-vertex values for the colour mode: mesh->nv floats, or
 *            nframes×mesh->nv when values_per_frame; NULL for PLAIN.
 *            PARTS: integer labels; ERROR: scalars shown 0..max;
 *            PENETRATION: nonzero = flagged. */
typedef struct mimic_actor {
    const mimic_mesh *mesh;
    const float *frames;
    int nframes;
    mimic_color_mode mode;
    const float *values;
    int values_per_frame;
    double max;
    mimic_up up;            /* this character's up axis (UNKNOWN: the scene's) */
} mimic_actor;

#define MIMIC_SCENE_MAX_ACTORS 4
#define MIMIC_VIEW_FRONT 1
#define MIMIC_VIEW_SIDE 2

typedef struct mimic_render_options {
    int panel_w, panel_h;   /* one character in one view, pixels */
    mimic_up up;            /* the scene's up direction (UNKNOWN: +y) */
    int views;              /* MIMIC_VIEW_FRONT | MIMIC_VIEW_SIDE (0: front) */
    int smooth;
    double margin;          /* framing margin fraction (0: 0.05) */
    const char *scale_max_label; /* right label of the error scale bar
                                    (NULL: the max value printed) */
} mimic_render_options;

/* A prepared scene: actors side by side (first = left), each framed once on
 * all its frames so it does not jump, one camera per actor and view. */
typedef struct mimic_scene {
    int nactors;
    mimic_actor actors[MIMIC_SCENE_MAX_ACTORS];
    mimic_render_options opt;
    int nviews;
    mimic_camera cam[MIMIC_SCENE_MAX_ACTORS][2];
    int nframes;            /* max over actors; actor frame = min(k, its last) */
    int has_error;          /* an actor is in ERROR mode: a scale bar is drawn */
    double error_max;
    float *zbuf;
    unsigned char *colors;  /* scratch: largest nv×3 */
} mimic_scene;

/* Validates the actors (1..4, non-empty meshes with triangles, frames and
 * values present as the modes need) and fits the cameras. */
mimic_result mimic_scene_init(mimic_scene *sc, const mimic_actor *actors, int nactors,
                              const mimic_render_options *opt, mimic_error *err);
void mimic_scene_free(mimic_scene *sc);

/* Size of a single-frame image: panels in a row (actor-major, front then
 * side), panel_w·nactors·nviews × panel_h, plus a 30-pixel scale-bar strip
 * at the bottom when an actor is in ERROR mode. */
void mimic_scene_frame_size(const mimic_scene *sc, int *w, int *h);

/* Renders frame k into a new image of mimic_scene_frame_size. label: draw
 * "FRAME k" in the top-left corner (videos); off for silhouette-exact
 * comparisons. */
mimic_result mimic_render_frame(mimic_scene *sc, int k, int label, mimic_image *out,
                                 mimic_error *err);

/* A contact sheet of n frames (1..nframes; n > nframes is clamped) evenly
 * spaced from the first to the last, in a grid of ceil(sqrt(n)) columns;
 * each cell is a 12-pixel label strip ("FRAME k") over the frame's panels;
 * the error scale bar goes at the bottom. progress (may be NULL) is called
 * after each cell with (done, n). */
mimic_result mimic_render_sheet(mimic_scene *sc, int n, mimic_image *out,
                                void (*progress)(int done, int total), mimic_error *err);
#endif
