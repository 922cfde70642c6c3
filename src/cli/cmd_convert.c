/* mimic convert: between mesh, cache and joints formats. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "util/util.h"

static const char *help =
    "usage: mimic convert IN OUT [--mesh MESH] [--clip NAME] [--fps R] [--up UP]\n"
    "                     [--out-up UP] [--pose ARM[,THIGH]]\n\n"
    "Converts by the extensions of IN and OUT:\n"
    "  OUT .obj    the mesh (bind pose), polygons and raw vertex order kept\n"
    "  OUT .json   the skeleton as a joints file (IN must have joints)\n"
    "  OUT .pc2 .mdd .glb or a folder: IN's animation (a clip, a vertex\n"
    "              animation, or IN itself as a .pc2/.mdd cache with --mesh)\n\n"
    "  --mesh MESH   the mesh a cache IN belongs to\n"
    "  --clip NAME   which clip of IN (default: the first)\n"
    "  --out-up UP   rotate the output to this up axis (default: keep)\n"
    "  --pose ARM[,THIGH]  .obj/.json: re-posed through IN's rig first, upper arms\n"
    "                ARM degrees below horizontal (0 T-pose, 45 A-pose, 80 arms\n"
    "                down), thighs THIGH degrees apart (default: as bound)\n";

int cli_parse_up(const char *v, mimic_up *up)
{
    mimic_up u = mimic_up_parse(v);
    if (!u) return 1;
    *up = u;
    return 0;
}

/* Re-poses c's mesh and joints through its rig (mimic_pose_limbs). */
static int pose(const char *in, mimic_character *c, double arm, double thigh)
{
    int m = c->skel.njoints;
    if (!m || c->skin.nv != c->mesh.nv)
        return cli_report(in, MIMIC_ERR_INPUT, &(mimic_error){"--pose needs a rigged character"});
    double *g = mimic_calloc((size_t)m * 16, sizeof *g), *v = mimic_calloc(3 * (size_t)c->mesh.nv, sizeof *v);
    if (!g || !v) {
        free(g);
        free(v);
        return cli_report(in, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
    }
    int limbs = mimic_pose_limbs(c, arm, thigh, g, v);
    memcpy(c->mesh.v, v, 3 * (size_t)c->mesh.nv * sizeof *v);
    for (int j = 0; j < m; j++)
        for (int k = 0; k < 3; k++) c->skel.joints[j].pos[k] = g[16 * j + 4 * k + 3];
    free(g);
    free(v);
    return limbs ? 0 : cli_report(in, MIMIC_ERR_INPUT, &(mimic_error){"--pose: no limbs recognised"});
}

int cmd_convert(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *mesh = NULL, *v;
    cli_motion m = {0};
    mimic_up out_up = MIMIC_UP_UNKNOWN;
    double arm = NAN, thigh = -1;
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "--mesh"))) mesh = v;
        else if ((v = cli_opt(argc, argv, &i, "--out-up"))) {
            if (cli_parse_up(v, &out_up)) return cli_usage("convert", "--out-up takes x, y, z, -x, -y or -z");
        } else if ((v = cli_opt(argc, argv, &i, "--pose"))) {
            char *end;
            arm = strtod(v, &end);
            if (*end == ',') thigh = strtod(end + 1, &end);
            if (*end || !(arm >= -90 && arm <= 180) || !(thigh <= 90))
                return cli_usage("convert", "--pose takes ARM[,THIGH] in degrees, not '%s'", v);
        } else if (cli_motion_opt(argc, argv, &i, &m)) continue;
        else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("convert", "unknown option %s", argv[i]);
        else if (!in) in = argv[i];
        else if (!out) out = argv[i];
        else return cli_usage("convert", "too many arguments");
    }
    if (!in || !out) return cli_usage("convert", "need IN and OUT");
    char ext[16], iext[16];
    mimic_path_ext(out, ext, sizeof ext);
    mimic_path_ext(in, iext, sizeof iext);
    mimic_error err = {{0}};
    mimic_result r;
    mimic_character c;
    mimic_anim a;
    int rc;
    if (!strcmp(iext, "pc2") || !strcmp(iext, "mdd")) {
        if (!mesh) return cli_usage("convert", "a %s input needs --mesh MESH", iext);
        m.anim = in;
        in = mesh;
    }
    if (!strcmp(ext, "obj") || !strcmp(ext, "json")) {
        mimic_load_options opt = {.up = m.up, .fps = m.fps};
        if ((r = mimic_load(in, &opt, &c, &err))) return cli_report(in, r, &err);
        if (!isnan(arm) && (rc = pose(in, &c, arm, thigh))) {
            mimic_character_free(&c);
            return rc;
        }
        if (!strcmp(ext, "json")) {
            if (!c.skel.njoints) r = mimic_fail(&err, MIMIC_ERR_INPUT, "has no joints");
            else {
                mimic_mark_helper_joints(&c);   /* "deform": false on helpers */
                for (int j = 0; j < c.skel.njoints && out_up; j++)
                    mimic_reorient_d(c.skel.joints[j].pos, 1, c.up, out_up);
                r = mimic_write_joints(out, &c.skel, out_up ? out_up : c.up, &err);
            }
            rc = r ? cli_report(r == MIMIC_ERR_INPUT ? in : out, r, &err) : 0;
        } else if (!c.mesh.nv) {
            rc = cli_report(in, MIMIC_ERR_INPUT, &(mimic_error){"has no mesh"});
        } else {
            mimic_reorient_d(c.mesh.v, (size_t)c.mesh.nv, c.up, out_up);
            r = mimic_write_obj(out, &c.mesh, NULL, &err);
            rc = r ? cli_report(out, r, &err) : 0;
        }
        mimic_character_free(&c);
        return rc;
    }
    if ((rc = cli_load_motion(in, &m, &c, &a))) return rc;
    if (out_up) {
        mimic_reorient_f(a.pos, (size_t)a.frames * a.nv, c.up, out_up);
        mimic_reorient_d(c.mesh.v, (size_t)c.mesh.nv, c.up, out_up);
    }
    rc = cli_write_anim(out, &c.mesh, &a, out_up ? out_up : c.up);
    mimic_anim_free(&a);
    mimic_character_free(&c);
    return rc;
}
