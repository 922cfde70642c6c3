/* Loading a character together with the motion a command should use. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "util/util.h"

int cli_motion_opt(int argc, char **argv, int *i, cli_motion *m)
{
    const char *v;
    if ((v = cli_opt(argc, argv, i, "--clip"))) m->clip = v;
    else if ((v = cli_opt(argc, argv, i, "--anim"))) m->anim = v;
    else if ((v = cli_opt(argc, argv, i, "--fps"))) {
        m->fps = cli_num("--fps", v);
        if (!(m->fps > 0 && m->fps <= 1000)) {
            fprintf(stderr, "mimic: --fps must be in (0, 1000]\n");
            exit(EXIT_USAGE);
        }
    } else if ((v = cli_opt(argc, argv, i, "--up"))) {
        if (cli_parse_up(v, &m->up)) {
            fprintf(stderr, "mimic: --up takes %s, not '%s'\n", "x, y, z, -x, -y or -z", v);
            exit(EXIT_USAGE);
        }
    } else return 0;
    return 1;
}

int cli_load_motion(const char *path, const cli_motion *m, mimic_character *c, mimic_anim *a)
{
    return cli_load_motion_clip(path, m, c, a, NULL);
}

int cli_load_motion_clip(const char *path, const cli_motion *m, mimic_character *c, mimic_anim *a,
                         mimic_clip *clip)
{
    mimic_load_options opt = {.up = m->up, .fps = m->fps};
    mimic_error err = {{0}};
    memset(a, 0, sizeof *a);
    mimic_result r = mimic_load(path, &opt, c, &err);
    if (r) return cli_report(path, r, &err);
    mimic_motion_options mo = {.clip = m->clip, .anim = m->anim, .fps = m->fps};
    if ((r = mimic_motion_load(c, &mo, a, clip, &err))) {
        mimic_character_free(c);
        return cli_report(err.side == 1 ? m->anim : path, r, &err);
    }
    return 0;
}

int cli_write_anim(const char *out, const mimic_mesh *mesh, const mimic_anim *a, mimic_up up)
{
    mimic_error err = {{0}};
    mimic_result r = mimic_write_anim_auto(out, mesh, a, up, &err);
    return r ? cli_report(out, r, &err) : 0;
}
