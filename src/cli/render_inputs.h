/* The options `mimic render` and `mimic view` share, and what they load
 * (implemented in cmd_render.c). */
#ifndef MIMIC_RENDER_INPUTS_H
#define MIMIC_RENDER_INPUTS_H
#include "cli/cli.h"
#include "render/raster.h"

typedef struct render_inputs {
    const char *pair_src, *pair_tgt;    /* SOURCE TARGET: retarget, then show */
    cli_pair pair;                      /* their retarget options */
    cli_motion tgt_m, src_m;
    const char *mesh, *src_mesh, *reference, *parts, *penetration;
    int mode;
    double max;
    mimic_character tgt, src;
    mimic_anim tgt_a, src_a;
    float *values, *src_values;
    int per_frame;
    double height;
    mimic_actor actors[2];
    int nactors;
} render_inputs;

/* Consumes one shared option at argv[*i] (or a SOURCE/TARGET positional
 * argument); returns 1 if so. */
int render_inputs_opt(int argc, char **argv, int *i, render_inputs *in);
/* Loads meshes, animations and colour values; 0 or an exit code. */
int render_inputs_load(render_inputs *in, const char *cmd);
void render_inputs_free(render_inputs *in);
/* The scale bar's top label ("2.0% OF HEIGHT") into buf. */
void render_max_label(const render_inputs *in, char *buf, size_t n);
#endif
