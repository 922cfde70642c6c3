/* mimic skin: automatic skin weights (mimic_auto_skin) written as a rigged
 * GLB (mimic_write_glb_skinned). */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "cli/cli.h"
#include "context/segment.h"
#include "rig/auto_skin.h"
#include "util/util.h"

static const char *help =
    "usage: mimic skin MESH [--joints J.json] -o OUT.glb [--json] [--heat C]\n"
    "                  [--max-influences K] [--threads N] [--up UP]\n\n"
    "Computes skin weights for MESH from its joints by bone heat (Baran & Popovic\n"
    "2007, sharpened) and writes OUT.glb, a rigged glTF 2.0 binary: the mesh, a skin\n"
    "(JOINTS_0/WEIGHTS_0, inverse bind matrices) and the joint hierarchy, which\n"
    "Blender imports as an armature with vertex groups. Joints come from J.json, or\n"
    "from MESH's own rig (a rigged file is re-skinned: the joints that carry its\n"
    "weights deform). With a joints file, a joint deforms when it and its bone from\n"
    "its parent lie inside the mesh (IK goals hung under the spine and sockets\n"
    "outside take no weight); all of them if none does.\n\n"
    "  --joints J          joints file (see mimic info) in MESH's space\n"
    "  -o PATH             output .glb (written atomically)\n"
    "  --heat C            bone heat c in H = c/d^2 (default " CLI_STR(MIMIC_DEFAULT_HEAT) ")\n"
    "  --max-influences K  joints kept per vertex (default " CLI_STR(MIMIC_DEFAULT_MAX_INFLUENCES) "; the GLB holds 4)\n"
    "  --threads N         threads for the visibility tests (default " CLI_STR(MIMIC_DEFAULT_THREADS) ")\n"
    "  --up UP             override the up axis: x, y, z, -x, -y or -z\n"
    "  --json              print {\"output\",\"vertices_raw\",\"vertices_welded\",\"joints\",\n"
    "                      \"deforming\",\"from\",\"max_influences\",\"seconds\"}\n";

int cmd_skin(int argc, char **argv) {
    const char *path = NULL, *joints = NULL, *outp = NULL, *v;
    int json = 0;
    mimic_load_options lo = {0};
    mimic_auto_skin_options o = {0};
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if ((v = cli_opt(argc, argv, &i, "--joints"))) joints = v;
        else if ((v = cli_opt(argc, argv, &i, "-o"))) outp = v;
        else if ((v = cli_opt(argc, argv, &i, "--heat"))) o.heat = cli_num("--heat", v);
        else if ((v = cli_opt(argc, argv, &i, "--max-influences"))) o.max_influences = cli_int("--max-influences", v);
        else if ((v = cli_opt(argc, argv, &i, "--threads"))) o.threads = cli_int("--threads", v);
        else if ((v = cli_opt(argc, argv, &i, "--up"))) {
            if (cli_parse_up(v, &lo.up)) return cli_usage("skin", "--up takes x, y, z, -x, -y or -z, not '%s'", v);
        } else if (!strcmp(argv[i], "--json")) json = 1;
        else if (!strcmp(argv[i], "--quiet")) cli_quiet = 1;
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("skin", "unknown option %s", argv[i]);
        else if (path) return cli_usage("skin", "one MESH only");
        else path = argv[i];
    }
    if (!path) return cli_usage("skin", "missing MESH");
    if (!outp) return cli_usage("skin", "missing -o OUT.glb");
    if (o.heat < 0 || o.max_influences < 0 || o.threads < 0)
        return cli_usage("skin", "--heat, --max-influences and --threads must not be negative");

    mimic_character c;
    mimic_error err = {{0}};
    mimic_result r = mimic_load(path, &lo, &c, &err);
    if (r) return cli_report(path, r, &err);
    const char *what = path;   /* the file blamed for a failure */
    unsigned char *def = NULL;
    mimic_skin w = {0};
    int rc = 0;
    if (joints) {
        mimic_skeleton s = {0};
        mimic_up jup = MIMIC_UP_UNKNOWN;
        if ((r = mimic_read_joints(joints, &s, &jup, &err))) {
            rc = cli_report(joints, r, &err);
            goto done;
        }
        mimic_skeleton_free(&c.skel);
        mimic_skin_free(&c.skin);
        c.skel = s;
        what = joints;
    } else if (c.skel.njoints == 0) {
        mimic_fail(&err, MIMIC_ERR_INPUT, "no joints: pass --joints J.json");
        rc = cli_report(path, MIMIC_ERR_INPUT, &err);
        goto done;
    }
    if (c.mesh.ntri == 0) {
        mimic_fail(&err, MIMIC_ERR_INPUT, "no triangles to skin");
        rc = cli_report(path, MIMIC_ERR_INPUT, &err);
        goto done;
    }
    int n = c.skel.njoints, ndef = 0;
    def = mimic_calloc((size_t)n, 1);
    if (!def) {
        rc = cli_report(path, MIMIC_ERR_INTERNAL, &(mimic_error){"out of memory"});
        goto done;
    }
    if (joints) r = mimic_inside_joints(&c.mesh, &c.skel, o.threads, def, &err);
    else mimic_deforming_joints(&c, def);
    if (r) {
        rc = cli_report(path, r, &err);
        goto done;
    }
    ndef = 0;
    for (int j = 0; j < n; j++) ndef += def[j];
    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    r = mimic_auto_skin(&c.mesh, NULL, &c.skel, NULL, def, &o, &w, &err);
    clock_gettime(CLOCK_MONOTONIC, &t1);
    if (r) {
        rc = cli_report(what, r, &err);
        goto done;
    }
    if ((r = mimic_write_glb_skinned(outp, &c.mesh, NULL, &c.skel, &w, c.up, &err))) {
        rc = cli_report(outp, r, &err);
        goto done;
    }
    double secs = (double)(t1.tv_sec - t0.tv_sec) + 1e-9 * (double)(t1.tv_nsec - t0.tv_nsec);
    int kmax = 0;
    for (int i = 0; i < w.nv; i++)
        if (w.start[i + 1] - w.start[i] > kmax) kmax = w.start[i + 1] - w.start[i];
    if (json) {
        cJSON *out = cJSON_CreateObject();
        cJSON_AddStringToObject(out, "output", outp);
        cJSON_AddNumberToObject(out, "vertices_raw", c.mesh.nv);
        cJSON_AddNumberToObject(out, "vertices_welded", c.mesh.nwelded);
        cJSON_AddNumberToObject(out, "joints", n);
        cJSON_AddNumberToObject(out, "deforming", ndef);
        cJSON_AddStringToObject(out, "from", joints ? "joints file" : "rig");
        cJSON_AddNumberToObject(out, "max_influences", kmax);
        cJSON_AddNumberToObject(out, "seconds", secs);
        char *s = cJSON_PrintUnformatted(out);
        puts(s ? s : "{}");
        free(s);
        cJSON_Delete(out);
    } else if (!cli_quiet) {
        printf("%s: %d vertices (%d welded), %d joints (%d deforming), weights in %.3f s\n", outp,
               c.mesh.nv, c.mesh.nwelded, n, ndef, secs);
    }
done:
    mimic_skin_free(&w);
    free(def);
    mimic_character_free(&c);
    return rc;
}
