/* mimic joints: place a source's joints inside an unrigged target by
 * non-rigid registration of the two surfaces. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "context/nicp.h"
#include "util/util.h"

static const char *help =
    "usage: mimic joints SOURCE TARGET -o JOINTS.json [--calibration bind|auto]\n"
    "                    [--up UP] [--target-up UP] [--quiet]\n\n"
    "Registers SOURCE's surface onto TARGET's (non-rigid ICP: an upright frame,\n"
    "equal heights and the extremities for the initial alignment, then\n"
    "decreasing stiffness) and carries SOURCE's joints along, so TARGET can be\n"
    "retargeted with --target-joints JOINTS.json. SOURCE must be rigged.\n\n"
    "  --calibration auto   a rigged SOURCE is first re-posed into mimic's A-pose,\n"
    "                       the pose TARGET should stand in (default)\n"
    "  --calibration bind   SOURCE as loaded\n";

int cmd_joints(int argc, char **argv)
{
    const char *in[2] = {NULL, NULL}, *out = NULL, *v;
    mimic_load_options lo[2] = {{0}, {0}};
    int bind = 0;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "-o"))) out = v;
        else if ((v = cli_opt(argc, argv, &i, "--up"))) {
            if (cli_parse_up(v, &lo[0].up)) return cli_usage("joints", "--up takes x, y, z, -x, -y or -z");
        } else if ((v = cli_opt(argc, argv, &i, "--target-up"))) {
            if (cli_parse_up(v, &lo[1].up)) return cli_usage("joints", "--target-up takes x, y, z, -x, -y or -z");
        } else if ((v = cli_opt(argc, argv, &i, "--calibration"))) {
            if (!strcmp(v, "bind")) bind = 1;
            else if (strcmp(v, "auto")) return cli_usage("joints", "--calibration takes bind or auto");
        } else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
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
    mimic_nicp reg = {0};
    mimic_skeleton placed = {0};
    if (!c[0].skel.njoints || !c[0].mesh.ntri || !c[1].mesh.ntri) {
        rc = cli_report(c[0].skel.njoints ? in[1] : in[0], MIMIC_ERR_INPUT,
                        &(mimic_error){"needs a mesh (and the source, joints)"});
        goto done;
    }
    if (!bind && c[0].skin.nv == c[0].mesh.nv) {
        /* Re-pose mesh and joints into the A-pose through the rig. */
        int m = c[0].skel.njoints;
        double *g = mimic_calloc((size_t)m * 16, sizeof(double));
        double *verts = mimic_calloc(3 * (size_t)c[0].mesh.nv, sizeof(double));
        if (!g || !verts) {
            free(g);
            free(verts);
            rc = cli_report("joints", MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
            goto done;
        }
        mimic_apose(&c[0], g, verts);
        memcpy(c[0].mesh.v, verts, 3 * (size_t)c[0].mesh.nv * sizeof(double));
        for (int j = 0; j < m; j++)
            for (int k = 0; k < 3; k++) c[0].skel.joints[j].pos[k] = g[16 * j + 4 * k + 3];
        free(g);
        free(verts);
    }
    if ((r = mimic_nicp_register(&c[0].mesh, c[0].up, &c[0].skel, &c[1].mesh, c[1].up, NULL, NULL,
                                 &reg, &err)) ||
        (r = mimic_nicp_transfer_joints(&reg, &c[0].mesh, &c[0].skel, &placed, &err))) {
        rc = cli_report(in[0], r, &err);
        goto done;
    }
    if ((r = mimic_write_joints(out, &placed, c[1].up, &err))) {
        rc = cli_report(out, r, &err);
        goto done;
    }
    if (!cli_quiet)
        fprintf(stderr, "mimic: placed %d joints of %s in %s (registration RMS %.3g of height) -> %s\n",
                placed.njoints, in[0], in[1], reg.rms, out);
done:
    mimic_skeleton_free(&placed);
    mimic_nicp_free(&reg);
    mimic_character_free(&c[0]);
    mimic_character_free(&c[1]);
    return rc;
}
