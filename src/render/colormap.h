/* Colour modes for renders: per-vertex values (labels, scalars, flags) to
 * per-vertex RGB. Internal to mimic (src/render). */
#ifndef MIMIC_COLORMAP_H
#define MIMIC_COLORMAP_H
#include "mimic.h"

typedef enum mimic_color_mode {
    MIMIC_COLOR_PLAIN = 0,        /* one neutral grey */
    MIMIC_COLOR_PARTS = 1,        /* value = integer label -> categorical palette */
    MIMIC_COLOR_ERROR = 2,        /* value = scalar in [0, max] -> jet, blue..red */
    MIMIC_COLOR_PENETRATION = 3   /* value != 0 -> red, else grey */
} mimic_color_mode;

/* The plain mesh colour and the colour of unflagged penetration vertices. */
extern const unsigned char mimic_color_grey[3];

/* Colour of label k (any int; negative labels get grey) from a 12-colour
 * categorical palette (Tableau 10 + 2), cycling. rgb: 3 bytes. */
void mimic_color_label(int k, unsigned char rgb[3]);

/* The error colour map (as the paper's Figure 3: blue = exact, red = at or
 * beyond max): t = value / max clamped to [0, 1] through the middle of jet,
 * 0: pure blue (0,0,255), 1/6: (0,128,255), 1/2: (128,255,128), 1: pure red
 * (255,0,0); i.e. jet(0.125 + 0.75 t) with jet(s) = clamp(1.5 − |4s − c|) for
 * c = 3, 2, 1 (r, g, b). Non-finite values map to max. */
void mimic_color_error(double value, double max, unsigned char rgb[3]);

/* Colours nv vertices: values nv floats (NULL only for PLAIN), max the
 * error-scale top (ERROR only, > 0). rgb out: nv×3 bytes. */
void mimic_colorize(mimic_color_mode mode, const float *values, int nv, double max,
                    unsigned char *rgb);

/* Labels (as floats, for mimic_colorize PARTS) by connected component of
 * the triangles over welded vertices (raw vertices when m->weld is NULL),
 * numbered in order of their first raw vertex. out: m->nv floats. Returns
 * the number of components, or -1 when out of memory. */
int mimic_labels_components(const mimic_mesh *m, float *out);

/* Reads per-vertex values for nv vertices and nframes frames from a text
 * file of numbers (whitespace-separated, '#' starts a comment): nv numbers
 * (*per_frame = 0) or nframes·nv, frame-major (*per_frame = 1). A .ply file
 * (ascii or binary_little_endian) with per-vertex red/green/blue gives one
 * label per distinct colour, in order of first use. *out (malloc'd) is freed
 * by the caller. */
mimic_result mimic_values_read(const char *path, int nv, int nframes, float **out,
                               int *per_frame, mimic_error *err);

/* Per-vertex error of an animation against a reference of the same mesh:
 * out[k·nv + i] = |pos(k, i) − ref(k', i)| / height, k' = min(k, nref−1);
 * pos nframes×nv×3, ref nref×nv×3, out nframes·nv floats. height > 0. */
void mimic_values_error(const float *pos, int nframes, const float *ref, int nref, int nv,
                        double height, float *out);

/* Parses "plain" "parts" "error" "penetration"; -1 if none. */
int mimic_color_mode_parse(const char *s);
#endif
