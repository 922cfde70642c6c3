/* mimic eval: measurements of the method. `self` is the paper's Table 1
 * experiment: the target is the source itself. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "util/util.h"

static const char *self_help =
    "usage: mimic eval self CHARACTER [--clip NAME] [--anim FILE.iqm …] [--json]\n"
    "                       [retarget options]\n\n"
    "Retargets each clip of CHARACTER (of 2 frames or more) onto CHARACTER itself and\n"
    "reports, per clip, the per-vertex error pooled over all (frame, welded vertex)\n"
    "pairs as fractions of the height (mean, std, max), for\n"
    "  analysis  the source's harmonic map alone (the paper's Eq. 19 mapping)\n"
    "  retarget  the full synthesis (null without joints)\n"
    "--anim may be repeated: each .iqm file's clips are added (same rig).\n\noptions:\n";

static cJSON *stats_json(const mimic_error_stats *s)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "mean", s->mean);
    cJSON_AddNumberToObject(o, "std", s->std);
    cJSON_AddNumberToObject(o, "max", s->max);
    return o;
}

static int eval_self(int argc, char **argv)
{
    const char *path = NULL, *v;
    const char *anims[64];
    int nanims = 0;
    cli_pair p = {0};
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            printf("%s%s", self_help, cli_pair_help);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "--anim"))) {
            if (nanims == 64) return cli_usage("eval", "at most 64 --anim files");
            anims[nanims++] = v;
        } else if (cli_pair_opt(argc, argv, &i, &p)) continue;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("eval", "unknown option %s", argv[i]);
        else if (path) return cli_usage("eval", "one CHARACTER only");
        else path = argv[i];
    }
    if (!path) return cli_usage("eval", "missing CHARACTER");
    mimic_character c;
    mimic_error err = {{0}};
    mimic_load_options lo = {.up = p.motion.up, .fps = p.motion.fps};
    mimic_result r = mimic_load(path, &lo, &c, &err);
    if (r) return cli_report(path, r, &err);
    int rc = 0;
    for (int k = 0; k < nanims; k++)
        if ((r = mimic_character_add_clips(&c, anims[k], p.motion.fps, &err))) {
            rc = cli_report(anims[k], r, &err);
            mimic_character_free(&c);
            return rc;
        }
    if (p.source_joints) {
        mimic_skeleton s = {0};
        mimic_up up;
        if ((r = mimic_read_joints(p.source_joints, &s, &up, &err))) {
            mimic_character_free(&c);
            return cli_report(p.source_joints, r, &err);
        }
        mimic_skeleton_free(&c.skel);
        c.skel = s;
    }
    mimic_self_eval e;
    if ((r = mimic_eval_self(&c, p.motion.clip, &p.ro, cli_progress_fn, NULL, &e, &err))) {
        rc = cli_report(path, r, &err);
        mimic_character_free(&c);
        cli_pair_free(&p);
        return rc;
    }
    cJSON *out = cJSON_CreateObject(), *clips = cJSON_AddArrayToObject(out, "clips");
    cJSON_AddStringToObject(out, "character", path);
    cJSON_AddNumberToObject(out, "height", e.height);
    cJSON_AddNumberToObject(out, "calib_s", e.calib_s);
    cJSON_AddNumberToObject(out, "singularities", e.singularities);
    cJSON_AddNumberToObject(out, "joints_used", e.joints_used);
    if (!p.json)
        printf("%-22s %6s %7s | %-26s | %-26s\n%-22s %6s %7s | %8s %8s %8s | %8s %8s %8s\n", "clip",
               "frames", "verts", "   analysis (% of height)", "   retarget (% of height)", "", "",
               "", "mean", "std", "max", "mean", "std", "max");
    for (int k = 0; k < e.nclips; k++) {
        const mimic_self_eval_clip *ec = &e.clips[k];
        cJSON *co = cJSON_CreateObject();
        cJSON_AddStringToObject(co, "name", ec->name);
        cJSON_AddNumberToObject(co, "frames", ec->frames);
        cJSON_AddNumberToObject(co, "vertices", ec->vertices);
        cJSON_AddItemToObject(co, "analysis", stats_json(&ec->analysis));
        cJSON_AddItemToObject(co, "retarget", ec->has_retarget ? stats_json(&ec->retarget) : cJSON_CreateNull());
        cJSON_AddItemToArray(clips, co);
        if (!p.json) {
            printf("%-22s %6d %7d | %8.3f %8.3f %8.3f |", ec->name, ec->frames, ec->vertices,
                   100 * ec->analysis.mean, 100 * ec->analysis.std, 100 * ec->analysis.max);
            if (ec->has_retarget)
                printf(" %8.3f %8.3f %8.3f\n", 100 * ec->retarget.mean, 100 * ec->retarget.std,
                       100 * ec->retarget.max);
            else
                printf(" %8s %8s %8s\n", "-", "-", "-");
        }
    }
    if (p.json) {
        char *s = cJSON_PrintUnformatted(out);
        puts(s ? s : "{}");
        free(s);
    }
    cJSON_Delete(out);
    mimic_self_eval_free(&e);
    mimic_character_free(&c);
    cli_pair_free(&p);
    return 0;
}

int cmd_eval(int argc, char **argv)
{
    if (argc < 2 || cli_is_help(argv[1])) {
        FILE *f = argc < 2 ? stderr : stdout;
        fprintf(f, "usage: mimic eval self CHARACTER [options]   (the paper's Table 1: target = source)\n"
                   "       mimic eval retarget SOURCE TARGET [options]   (penetration, contacts, …\n"
                   "                                  against skinning and without the Context Graph)\n"
                   "       mimic eval skin CHARACTER [options]   (automatic skin weights against the rig's)\n"
                   "'mimic eval self --help', 'mimic eval retarget --help', 'mimic eval skin --help'\n"
                   "for details.\n");
        return argc < 2 ? EXIT_USAGE : 0;
    }
    /* The sub-command's argv[0] names it in usage errors ("see 'mimic eval
       self --help'"). */
    static char self_name[] = "eval self", retarget_name[] = "eval retarget", skin_name[] = "eval skin";
    if (!strcmp(argv[1], "self")) {
        argv[1] = self_name;
        return eval_self(argc - 1, argv + 1);
    }
    if (!strcmp(argv[1], "retarget")) {
        argv[1] = retarget_name;
        return eval_retarget(argc - 1, argv + 1);
    }
    if (!strcmp(argv[1], "skin")) {
        argv[1] = skin_name;
        return eval_skin(argc - 1, argv + 1);
    }
    return cli_usage("eval", "unknown evaluation '%s' (self, retarget or skin)", argv[1]);
}
