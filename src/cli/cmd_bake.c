/* mimic bake: a skeletal clip (or a character's vertex animation) to a cache. */
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"

static const char *help =
    "usage: mimic bake RIGGED [--clip NAME | --anim FILE] [--fps R] [--up UP]\n"
    "                  [--out-up UP] [--quiet] -o OUT\n\n"
    "Bakes a clip of RIGGED by linear blend skinning (keys interpolated: lerp for\n"
    "positions and scales, slerp for rotations) into a vertex animation of its\n"
    "mesh, in the mesh's raw vertex order.\n\n"
    "  --clip NAME   the clip to bake (default: the first; 'mimic info' lists them)\n"
    "  --anim FILE   an animation-only .iqm on the same rig (matched by joint\n"
    "                index and parents), or a vertex cache to re-encode\n"
    "  --fps R       sampling rate (default: the clip's own; " CLI_STR(MIMIC_DEFAULT_FPS) " for glTF, which\n"
    "                stores none)\n"
    "  --up UP       the input's up axis: x, y, z, -x, -y or -z (default: from the\n"
    "                format, else detected)\n"
    "  --out-up UP   rotate the output to this up axis (default: keep the input's)\n"
    "  -o OUT        .pc2, .mdd, .glb, or a folder (one OBJ per frame)\n";



int cmd_bake(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *v;
    cli_motion m = {0};
    mimic_up out_up = MIMIC_UP_UNKNOWN;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if (cli_motion_opt(argc, argv, &i, &m)) continue;
        else if ((v = cli_opt(argc, argv, &i, "-o"))) out = v;
        else if ((v = cli_opt(argc, argv, &i, "--out-up"))) {
            if (cli_parse_up(v, &out_up)) return cli_usage("bake", "--out-up takes x, y, z, -x, -y or -z");
        } else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("bake", "unknown option %s", argv[i]);
        else if (in) return cli_usage("bake", "one input only");
        else in = argv[i];
    }
    if (!in) return cli_usage("bake", "missing RIGGED input");
    if (!out) return cli_usage("bake", "missing -o OUT");
    mimic_character c;
    mimic_anim a;
    int rc = cli_load_motion(in, &m, &c, &a);
    if (rc) return rc;
    if (out_up) {
        mimic_reorient_f(a.pos, (size_t)a.frames * a.nv, c.up, out_up);
        mimic_reorient_d(c.mesh.v, (size_t)c.mesh.nv, c.up, out_up);
    }
    rc = cli_write_anim(out, &c.mesh, &a, out_up ? out_up : c.up);
    if (!rc && !cli_quiet)
        fprintf(stderr, "mimic: baked '%s': %d frames of %d vertices at %g fps -> %s\n", a.name,
                a.frames, a.nv, a.fps, out);
    mimic_anim_free(&a);
    mimic_character_free(&c);
    return rc;
}
