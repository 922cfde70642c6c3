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

typedef struct stats {
    double sum, sum2, max;
    size_t n;
} stats;

static void stats_add(stats *s, double e)
{
    s->sum += e;
    s->sum2 += e * e;
    if (e > s->max) s->max = e;
    s->n++;
}

static cJSON *stats_json(const stats *s)
{
    cJSON *o = cJSON_CreateObject();
    double mean = s->n ? s->sum / s->n : 0;
    double var = s->n ? s->sum2 / s->n - mean * mean : 0;
    cJSON_AddNumberToObject(o, "mean", mean);
    cJSON_AddNumberToObject(o, "std", var > 0 ? sqrt(var) : 0);
    cJSON_AddNumberToObject(o, "max", s->max);
    return o;
}

/* Adds |a − b| / h over the welded vertices (first raw copy of each). */
static void add_errors(stats *s, const mimic_mesh *m, const char *first, const float *a,
                       const float *b, double h)
{
    for (int i = 0; i < m->nv; i++) {
        if (!first[i]) continue;
        double dx = a[3 * i] - b[3 * i], dy = a[3 * i + 1] - b[3 * i + 1], dz = a[3 * i + 2] - b[3 * i + 2];
        stats_add(s, sqrt(dx * dx + dy * dy + dz * dz) / h);
    }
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
    int with_joints = c.skel.njoints > 0;
    p.ro.analysis_only = !with_joints;
    mimic_retarget *rt = NULL;
    char *first = mimic_calloc((size_t)c.mesh.nv, 1);
    float *fit = mimic_calloc(3 * (size_t)c.mesh.nv, sizeof(float));
    float *res = mimic_calloc(3 * (size_t)c.mesh.nv, sizeof(float));
    if (!first || !fit || !res) {
        rc = cli_report(path, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
        goto done;
    }
    {
        char *seen = mimic_calloc((size_t)c.mesh.nwelded, 1);
        if (!seen) goto done;
        for (int i = 0; i < c.mesh.nv; i++)
            if (!seen[c.mesh.weld[i]]) first[i] = seen[c.mesh.weld[i]] = 1;
        free(seen);
    }
    if ((r = mimic_retarget_create(&rt, &c, &c, &p.ro, &err))) {
        rc = cli_report(path, r, &err);
        goto done;
    }
    mimic_retarget_info info;
    mimic_retarget_get_info(rt, &info);
    double h = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    cJSON *out = cJSON_CreateObject(), *clips = cJSON_AddArrayToObject(out, "clips");
    cJSON_AddStringToObject(out, "character", path);
    cJSON_AddNumberToObject(out, "height", h);
    cJSON_AddNumberToObject(out, "calib_s", info.calib_s);
    cJSON_AddNumberToObject(out, "singularities", info.source_na);
    cJSON_AddNumberToObject(out, "joints_used", info.matched);
    if (!p.json)
        printf("%-22s %6s %7s | %-26s | %-26s\n%-22s %6s %7s | %8s %8s %8s | %8s %8s %8s\n", "clip",
               "frames", "verts", "   analysis (% of height)", "   retarget (% of height)", "", "",
               "", "mean", "std", "max", "mean", "std", "max");
    for (int k = 0; k < c.nclips + c.nanims; k++) {
        const char *name = k < c.nclips ? c.clips[k].name : c.anims[k - c.nclips].name;
        if (p.motion.clip && strcmp(p.motion.clip, name)) continue;
        mimic_anim baked = {0};
        const mimic_anim *a;
        if (k < c.nclips) {
            if ((r = mimic_bake_clip(&c, &c.clips[k], 0, &baked, &err))) {
                rc = cli_report(path, r, &err);
                cJSON_Delete(out);
                goto done;
            }
            a = &baked;
        } else {
            a = &c.anims[k - c.nclips];
        }
        if (a->frames < 2) {
            mimic_anim_free(&baked);
            continue;
        }
        stats sa = {0}, sb = {0};
        for (int f = 0; f < a->frames; f++) {
            const float *frame = a->pos + (size_t)f * 3 * a->nv;
            r = mimic_retarget_frame(rt, frame, with_joints ? res : NULL, fit, &err);
            if (r) break;
            add_errors(&sa, &c.mesh, first, fit, frame, h);
            if (with_joints) add_errors(&sb, &c.mesh, first, res, frame, h);
            cli_progress(name, f + 1, a->frames);
        }
        int frames = a->frames;
        mimic_anim_free(&baked);
        if (r) {
            rc = cli_report(path, r, &err);
            cJSON_Delete(out);
            goto done;
        }
        cJSON *co = cJSON_CreateObject();
        cJSON_AddStringToObject(co, "name", name);
        cJSON_AddNumberToObject(co, "frames", frames);
        cJSON_AddNumberToObject(co, "vertices", c.mesh.nwelded);
        cJSON *ja = stats_json(&sa), *jb = with_joints ? stats_json(&sb) : cJSON_CreateNull();
        cJSON_AddItemToObject(co, "analysis", ja);
        cJSON_AddItemToObject(co, "retarget", jb);
        cJSON_AddItemToArray(clips, co);
        if (!p.json) {
            double ma = sa.sum / sa.n, mb = with_joints ? sb.sum / sb.n : 0;
            printf("%-22s %6d %7d | %8.3f %8.3f %8.3f |", name, frames, c.mesh.nwelded, 100 * ma,
                   100 * cJSON_GetObjectItem(ja, "std")->valuedouble, 100 * sa.max);
            if (with_joints)
                printf(" %8.3f %8.3f %8.3f\n", 100 * mb,
                       100 * cJSON_GetObjectItem(jb, "std")->valuedouble, 100 * sb.max);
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
done:
    mimic_retarget_destroy(rt);
    free(first);
    free(fit);
    free(res);
    mimic_character_free(&c);
    cli_pair_free(&p);
    return rc;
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
