/* mimic segment: body parts of a calibration surface, as a coloured PLY. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "context/segment.h"
#include "util/util.h"

static const char *help =
    "usage: mimic segment MESH [--joints J.json] -o PARTS.ply [--up UP]\n\n"
    "Splits MESH into 14 body parts around its skeleton (head, torso, upper arms,\n"
    "forearms, hands, thighs, shins, feet; left and right) and writes PARTS.ply:\n"
    "MESH's polygons, per-vertex colours (uchar red green blue) and an int\n"
    "property \"part\" per vertex. Prints each part's name and vertex count.\n"
    "Joints come from J.json, or from MESH's own bind pose when it is rigged\n"
    "(joints without skin weights, such as IK targets, are then left out).\n\n"
    "  --joints J   joints file (see mimic info) in MESH's space\n"
    "  -o PATH      output PLY (written atomically)\n"
    "  --up UP      override the up axis: x, y, z, -x, -y or -z\n";

int cmd_segment(int argc, char **argv) {
    const char *path = NULL, *joints = NULL, *outp = NULL, *v;
    mimic_load_options opt = { 0 };
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "--joints"))) joints = v;
        else if ((v = cli_opt(argc, argv, &i, "-o"))) outp = v;
        else if ((v = cli_opt(argc, argv, &i, "--up"))) {
            if (cli_parse_up(v, &opt.up))
                return cli_usage("segment", "--up takes x, y, z, -x, -y or -z, not '%s'", v);
        } else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("segment", "unknown option %s", argv[i]);
        else if (path) return cli_usage("segment", "one MESH only");
        else path = argv[i];
    }
    if (!path) return cli_usage("segment", "missing MESH");
    if (!outp) return cli_usage("segment", "missing -o PARTS.ply");

    mimic_character c;
    mimic_error err = {{0}};
    mimic_result r = mimic_load(path, &opt, &c, &err);
    if (r) return cli_report(path, r, &err);
    if (c.mesh.ntri == 0) {
        mimic_character_free(&c);
        mimic_fail(&err, MIMIC_ERR_INPUT, "no triangles to segment");
        return cli_report(path, MIMIC_ERR_INPUT, &err);
    }
    unsigned char *def = NULL;
    if (joints) {
        mimic_skeleton s = { 0 };
        mimic_up jup = MIMIC_UP_UNKNOWN;
        if ((r = mimic_read_joints(joints, &s, &jup, &err))) {
            mimic_character_free(&c);
            return cli_report(joints, r, &err);
        }
        mimic_skeleton_free(&c.skel);
        mimic_skin_free(&c.skin);
        c.skel = s;
    } else if (c.skel.njoints == 0) {
        mimic_character_free(&c);
        mimic_fail(&err, MIMIC_ERR_INPUT, "no joints: pass --joints J.json");
        return cli_report(path, MIMIC_ERR_INPUT, &err);
    }
    def = mimic_calloc((size_t)c.skel.njoints, 1);
    if (!def) {
        mimic_character_free(&c);
        mimic_fail(&err, MIMIC_ERR_INTERNAL, "out of memory");
        return cli_report(path, MIMIC_ERR_INTERNAL, &err);
    }
    mimic_deforming_joints(&c, def);
    mimic_parts parts;
    r = mimic_segment(&c.mesh, &c.skel, def, c.up, &parts, &err);
    free(def);
    if (r) {
        mimic_character_free(&c);
        return cli_report(path, r, &err);
    }
    r = mimic_parts_write_ply(outp, &c.mesh, &parts, &err);
    if (r) {
        mimic_parts_free(&parts);
        mimic_character_free(&c);
        return cli_report(outp, r, &err);
    }
    printf("%s: %d vertices in %d parts (%s)\n", outp, c.mesh.nv, MIMIC_PART_COUNT,
           parts.from_names ? "from joint names" : "from skeleton topology");
    for (int k = 0; k < MIMIC_PART_COUNT; k++)
        printf("  %-12s %d\n", mimic_part_name(k), parts.counts[k]);
    mimic_parts_free(&parts);
    mimic_character_free(&c);
    return 0;
}
