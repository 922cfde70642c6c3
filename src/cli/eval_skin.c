/* mimic eval skin: automatic skin weights against a rigged character's own,
 * per clip (the measurement is mimic_eval_skin, src/eval/skin_eval.c). */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "eval/skin_eval.h"

static const char *help =
    "usage: mimic eval skin CHARACTER [--anim FILE.iqm …] [--clip NAME] [--json]\n"
    "                       [--heat C] [--max-influences K] [--threads N] [--fps R]\n\n"
    "Computes automatic skin weights (bone heat) for the rigged CHARACTER on its bind\n"
    "mesh and joints, the joints that carry its own weights deforming, and compares\n"
    "linear blend skinning with them against skinning with its own weights, both\n"
    "driven by the same clip: per clip the mean and max distance over frames and\n"
    "welded vertices, as % of the height, and the same pooled over every clip.\n"
    "--anim may be repeated (clips of .iqm files on the same rig); --clip keeps one.\n"
    "--json: {\"character\",\"vertices\",\"deforming\",\"height\",\"skin_s\",\"mean\",\"max\",\n"
    "         \"clips\":[{\"name\",\"frames\",\"mean\",\"max\"}]} (fractions of the height).\n";

int eval_skin(int argc, char **argv)
{
    const char *path = NULL, *clip = NULL, *v;
    const char *anims[64];
    int nanims = 0, json = 0;
    double fps = 0;
    mimic_auto_skin_options o = {0};
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            printf("%s", help);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "--anim"))) {
            if (nanims == 64) return cli_usage("eval skin", "at most 64 --anim files");
            anims[nanims++] = v;
        } else if ((v = cli_opt(argc, argv, &i, "--clip"))) clip = v;
        else if ((v = cli_opt(argc, argv, &i, "--heat"))) o.heat = cli_num("--heat", v);
        else if ((v = cli_opt(argc, argv, &i, "--max-influences"))) o.max_influences = cli_int("--max-influences", v);
        else if ((v = cli_opt(argc, argv, &i, "--threads"))) o.threads = cli_int("--threads", v);
        else if ((v = cli_opt(argc, argv, &i, "--fps"))) fps = cli_num("--fps", v);
        else if (!strcmp(argv[i], "--json")) json = 1;
        else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("eval skin", "unknown option %s", argv[i]);
        else if (path) return cli_usage("eval skin", "one CHARACTER only");
        else path = argv[i];
    }
    if (!path) return cli_usage("eval skin", "missing CHARACTER");
    if (o.heat < 0 || o.max_influences < 0 || o.threads < 0 || fps < 0)
        return cli_usage("eval skin", "--heat, --max-influences, --threads and --fps must not be negative");
    mimic_character c;
    mimic_error err = {{0}};
    mimic_load_options lo = {.fps = fps};
    mimic_result r = mimic_load(path, &lo, &c, &err);
    if (r) return cli_report(path, r, &err);
    for (int k = 0; k < nanims; k++)
        if ((r = mimic_character_add_clips(&c, anims[k], fps, &err))) {
            mimic_character_free(&c);
            return cli_report(anims[k], r, &err);
        }
    int kept = 0;
    for (int k = 0; k < c.nclips; k++) {
        if (clip && strcmp(clip, c.clips[k].name)) mimic_clip_free(&c.clips[k]);
        else c.clips[kept++] = c.clips[k];
    }
    c.nclips = kept;
    if (clip && !kept) {
        mimic_character_free(&c);
        return cli_report(path, MIMIC_ERR_INPUT, &(mimic_error){"no clip of that name"});
    }
    mimic_skin_eval e;
    if ((r = mimic_eval_skin(&c, &o, &e, &err))) {
        mimic_character_free(&c);
        return cli_report(path, r, &err);
    }
    if (json) {
        cJSON *out = cJSON_CreateObject(), *clips = cJSON_AddArrayToObject(out, "clips");
        cJSON_AddStringToObject(out, "character", path);
        cJSON_AddNumberToObject(out, "vertices", e.vertices);
        cJSON_AddNumberToObject(out, "deforming", e.deforming);
        cJSON_AddNumberToObject(out, "height", e.height);
        cJSON_AddNumberToObject(out, "skin_s", e.skin_s);
        cJSON_AddNumberToObject(out, "mean", e.mean);
        cJSON_AddNumberToObject(out, "max", e.max);
        for (int k = 0; k < e.nclips; k++) {
            cJSON *co = cJSON_CreateObject();
            cJSON_AddStringToObject(co, "name", e.clips[k].name);
            cJSON_AddNumberToObject(co, "frames", e.clips[k].frames);
            cJSON_AddNumberToObject(co, "mean", e.clips[k].mean);
            cJSON_AddNumberToObject(co, "max", e.clips[k].max);
            cJSON_AddItemToArray(clips, co);
        }
        char *s = cJSON_PrintUnformatted(out);
        puts(s ? s : "{}");
        free(s);
        cJSON_Delete(out);
    } else {
        printf("%s: %d welded vertices, %d deforming joints, weights in %.3f s\n", path, e.vertices,
               e.deforming, e.skin_s);
        printf("%-22s %6s | %8s %8s  (%% of height)\n", "clip", "frames", "mean", "max");
        for (int k = 0; k < e.nclips; k++)
            printf("%-22s %6d | %8.3f %8.3f\n", e.clips[k].name, e.clips[k].frames, 100 * e.clips[k].mean,
                   100 * e.clips[k].max);
        printf("%-22s %6s | %8.3f %8.3f\n", "all", "", 100 * e.mean, 100 * e.max);
    }
    mimic_skin_eval_free(&e);
    mimic_character_free(&c);
    return 0;
}
