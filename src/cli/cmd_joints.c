/* mimic joints: place a source's joints inside an unrigged target
 * (mimic_place_joints). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "util/util.h"

static const char *help =
    "usage: mimic joints SOURCE TARGET -o JOINTS.json [--source-joints J]\n"
    "                    [--up UP] [--target-up UP] [--max-residual R] [--supports]\n"
    "                    [--quiet]\n\n"
    "Places SOURCE's joints inside TARGET, a mesh: SOURCE is re-posed through its\n"
    "rig (or automatic weights from its joints) into the pose TARGET stands in\n"
    "(T-pose, A-pose, arms down: the best fit), TARGET's up axis found the same\n"
    "way, SOURCE's surface registered onto TARGET's by non-rigid ICP and its\n"
    "skeleton aligned bone by bone to the registered surface, each joint kept\n"
    "inside TARGET. Retarget with --target-joints\n"
    "JOINTS.json (mimic retarget does this itself for a target without joints).\n\n"
    "  --source-joints J   joints file of an unrigged SOURCE mesh\n"
    "  --target-up UP     TARGET's up axis (default: searched among ±x, ±y, ±z)\n"
    "  --max-residual R    fail when the registered surface is farther than R\n"
    "                      (RMS, fraction of TARGET's height) from TARGET's (" CLI_STR(MIMIC_DEFAULT_PLACE_RESIDUAL) ")\n"
    "  --supports          each joint carried by the registered surface around it\n"
    "                      alone, not SOURCE's skeleton aligned bone by bone\n";

int cmd_joints(int argc, char **argv)
{
    const char *in[2] = {NULL, NULL}, *out = NULL, *sj = NULL, *v;
    mimic_load_options lo[2] = {{0}, {0}};
    mimic_place_options po = {0};
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "-o"))) out = v;
        else if ((v = cli_opt(argc, argv, &i, "--source-joints"))) sj = v;
        else if ((v = cli_opt(argc, argv, &i, "--up"))) {
            if (cli_parse_up(v, &lo[0].up)) return cli_usage("joints", "--up takes x, y, z, -x, -y or -z");
        } else if ((v = cli_opt(argc, argv, &i, "--target-up"))) {
            if (cli_parse_up(v, &lo[1].up)) return cli_usage("joints", "--target-up takes x, y, z, -x, -y or -z");
        } else if ((v = cli_opt(argc, argv, &i, "--max-residual"))) {
            po.max_residual = cli_num("--max-residual", v);
            if (!(po.max_residual > 0 && po.max_residual < 1))
                return cli_usage("joints", "--max-residual must be in (0, 1)");
        } else if (!strcmp(argv[i], "--supports")) po.supports = 1;
        else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("joints", "unknown option %s", argv[i]);
        else if (!in[0]) in[0] = argv[i];
        else if (!in[1]) in[1] = argv[i];
        else return cli_usage("joints", "too many arguments");
    }
    if (!in[1]) return cli_usage("joints", "need SOURCE and TARGET");
    if (!out) return cli_usage("joints", "missing -o JOINTS.json");
    mimic_character c[2];
    mimic_error err = {{0}};
    mimic_result r;
    for (int s = 0; s < 2; s++)
        if ((r = mimic_load(in[s], &lo[s], &c[s], &err))) {
            if (s) mimic_character_free(&c[0]);
            return cli_report(in[s], r, &err);
        }
    int rc = 0;
    mimic_skeleton placed = {0};
    mimic_place_report rep = {0};
    if (sj) {
        mimic_skeleton s = {0};
        mimic_up up = MIMIC_UP_UNKNOWN;
        if ((r = mimic_read_joints(sj, &s, &up, &err))) {
            rc = cli_report(sj, r, &err);
            goto done;
        }
        mimic_skeleton_free(&c[0].skel);
        mimic_skin_free(&c[0].skin);   /* the rig no longer matches these joints */
        c[0].skel = s;
        if (up && !lo[0].up) c[0].up = up;
    }
    if (!c[0].skel.njoints || !c[0].mesh.ntri) {
        rc = cli_report(in[0], MIMIC_ERR_INPUT,
                        &(mimic_error){"needs a mesh and joints (a rig, or --source-joints)"});
        goto done;
    }
    po.up = lo[1].up ? lo[1].up : c[1].up_from_format ? c[1].up : MIMIC_UP_UNKNOWN;
    if ((r = mimic_place_joints(&c[0], &c[1], &po, &placed, &rep, &err))) {
        rc = cli_report(r == MIMIC_ERR_INPUT ? in[1] : in[0], r, &err);
        goto done;
    }
    if ((r = mimic_write_joints(out, &placed, rep.up, &err))) {
        rc = cli_report(out, r, &err);
        goto done;
    }
    if (!cli_quiet)
        fprintf(stderr, "mimic: placed %d joints of %s in %s (up %s, arms %.0f° below horizontal, "
                "rigid fit %.2g%%, registration RMS %.2g%% of height) -> %s\n", placed.njoints, in[0],
                in[1], mimic_axis_name(rep.up_axis), rep.arm_deg, 100 * rep.rigid_fit, 100 * rep.residual, out);
done:
    mimic_skeleton_free(&placed);
    mimic_character_free(&c[0]);
    mimic_character_free(&c[1]);
    return rc;
}
