/* mimic info: what a file holds. */
#include <cjson/cJSON.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "util/util.h"

static const char *help =
    "usage: mimic info FILE [--json] [--up UP] [--fps R]\n\n"
    "Describes FILE: raw vertices (the file's own list) and welded vertices\n"
    "(exactly equal positions merged), per mesh and in total; faces, connected\n"
    "components, boundary and non-manifold edges; height (extent along the up\n"
    "axis, file units) and up axis; joints with parents; clips with frame counts\n"
    "and rates. FILE may also be a .pc2 or .mdd cache (frames and vertices).\n\n"
    "  --json     print one JSON object instead of text\n"
    "  --up UP    override the up axis: x, y, z, -x, -y or -z (default: from the\n"
    "             format, else detected)\n"
    "  --fps R    sample skeletal clips at R frames per second\n";

static int info_cache(const char *path, int json)
{
    mimic_anim a;
    mimic_error err = {{0}};
    mimic_result r = mimic_load_anim(path, 0, 0, &a, &err);
    if (r) return cli_report(path, r, &err);
    if (json)
        printf("{\"vertices_raw\":%d,\"frames\":%d,\"fps\":%g}\n", a.nv, a.frames, a.fps);
    else
        printf("%s: vertex cache, %d vertices, %d frames at %g fps\n", path, a.nv, a.frames, a.fps);
    mimic_anim_free(&a);
    return 0;
}

int cmd_info(int argc, char **argv)
{
    const char *path = NULL, *v;
    int json = 0;
    mimic_load_options opt = {0};
    for (int i = 1; i < argc; i++) {
        if (cli_is_help(argv[i])) {
            fputs(help, stdout);
            return 0;
        } else if (!strcmp(argv[i], "--json")) json = 1;
        else if ((v = cli_opt(argc, argv, &i, "--up"))) {
            if (cli_parse_up(v, &opt.up))
                return cli_usage("info", "--up takes x, y, z, -x, -y or -z, not '%s'", v);
        } else if ((v = cli_opt(argc, argv, &i, "--fps"))) opt.fps = cli_num("--fps", v);
        else if (argv[i][0] == '-' && argv[i][1]) return cli_usage("info", "unknown option %s", argv[i]);
        else if (path) return cli_usage("info", "one FILE only");
        else path = argv[i];
    }
    if (!path) return cli_usage("info", "missing FILE");
    char ext[16];
    mimic_path_ext(path, ext, sizeof ext);
    if (!strcmp(ext, "pc2") || !strcmp(ext, "mdd")) return info_cache(path, json);

    mimic_character c;
    mimic_error err = {{0}};
    mimic_result r = mimic_load(path, &opt, &c, &err);
    if (r) return cli_report(path, r, &err);
    mimic_mesh_stats st = {0};
    if (c.mesh.nv && (r = mimic_mesh_stats_compute(&c.mesh, &st, &err))) {
        mimic_character_free(&c);
        return cli_report(path, r, &err);
    }
    double height = mimic_height(c.mesh.v, c.mesh.nv, c.up);
    if (!c.mesh.nv && c.skel.njoints) { /* joints file: the skeleton's extent */
        double *p = mimic_calloc((size_t)c.skel.njoints * 3, sizeof(double));
        if (p) {
            for (int j = 0; j < c.skel.njoints; j++) memcpy(p + 3 * j, c.skel.joints[j].pos, 3 * sizeof(double));
            height = mimic_height(p, c.skel.njoints, c.up);
            free(p);
        }
    }
    const char *up = mimic_up_name(c.up);
    if (json) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddNumberToObject(o, "vertices_raw", c.mesh.nv);
        cJSON_AddNumberToObject(o, "vertices_welded", c.mesh.nwelded);
        cJSON *ms = cJSON_AddArrayToObject(o, "meshes");
        for (int s = 0; s < c.mesh.nsub; s++) {
            cJSON *m = cJSON_CreateObject();
            cJSON_AddStringToObject(m, "name", c.mesh.sub[s].name);
            cJSON_AddNumberToObject(m, "vertices_raw", c.mesh.sub[s].vertex_count);
            cJSON_AddNumberToObject(m, "vertices_welded", c.mesh.sub[s].welded_count);
            cJSON_AddNumberToObject(m, "faces", c.mesh.sub[s].poly_count);
            cJSON_AddItemToArray(ms, m);
        }
        cJSON_AddNumberToObject(o, "faces", c.mesh.npoly);
        cJSON_AddNumberToObject(o, "triangles", c.mesh.ntri);
        cJSON_AddNumberToObject(o, "components", st.components);
        cJSON_AddNumberToObject(o, "boundary_edges", st.boundary_edges);
        cJSON_AddNumberToObject(o, "nonmanifold_edges", st.nonmanifold_edges);
        cJSON_AddNumberToObject(o, "height", height);
        cJSON_AddStringToObject(o, "up", up);
        cJSON_AddBoolToObject(o, "up_from_format", c.up_from_format && !opt.up);
        cJSON *js = cJSON_AddArrayToObject(o, "joints");
        for (int j = 0; j < c.skel.njoints; j++) {
            cJSON *jo = cJSON_CreateObject();
            cJSON_AddStringToObject(jo, "name", c.skel.joints[j].name);
            int p = c.skel.joints[j].parent;
            if (p >= 0) cJSON_AddStringToObject(jo, "parent", c.skel.joints[p].name);
            else cJSON_AddNullToObject(jo, "parent");
            cJSON_AddItemToArray(js, jo);
        }
        cJSON *cs = cJSON_AddArrayToObject(o, "clips");
        for (int k = 0; k < c.nclips + c.nanims; k++) {
            cJSON *co = cJSON_CreateObject();
            int sk = k < c.nclips;
            cJSON_AddStringToObject(co, "name", sk ? c.clips[k].name : c.anims[k - c.nclips].name);
            cJSON_AddNumberToObject(co, "frames", sk ? c.clips[k].frames : c.anims[k - c.nclips].frames);
            cJSON_AddNumberToObject(co, "fps", sk ? c.clips[k].fps : c.anims[k - c.nclips].fps);
            cJSON_AddStringToObject(co, "kind", sk ? "skeletal" : "vertex");
            cJSON_AddItemToArray(cs, co);
        }
        char *s = cJSON_PrintUnformatted(o);
        puts(s ? s : "{}");
        free(s);
        cJSON_Delete(o);
    } else {
        printf("%s\n", path);
        printf("  vertices   %d raw, %d welded\n", c.mesh.nv, c.mesh.nwelded);
        for (int s = 0; s < c.mesh.nsub && c.mesh.nsub > 1; s++)
            printf("    mesh %-20s %d raw, %d welded, %d faces\n", c.mesh.sub[s].name,
                   c.mesh.sub[s].vertex_count, c.mesh.sub[s].welded_count, c.mesh.sub[s].poly_count);
        printf("  faces      %d (%d triangles)\n", c.mesh.npoly, c.mesh.ntri);
        printf("  topology   %d components, %d boundary edges, %d non-manifold edges\n",
               st.components, st.boundary_edges, st.nonmanifold_edges);
        printf("  height     %g along %s (%s)\n", height, up,
               opt.up ? "as given" : c.up_from_format ? "from the format" : "detected");
        printf("  joints     %d\n", c.skel.njoints);
        for (int j = 0; j < c.skel.njoints && j < 200; j++) {
            int p = c.skel.joints[j].parent;
            printf("    %-24s parent %s\n", c.skel.joints[j].name, p >= 0 ? c.skel.joints[p].name : "-");
        }
        printf("  clips      %d\n", c.nclips + c.nanims);
        for (int k = 0; k < c.nclips; k++)
            printf("    %-24s %d frames at %g fps (skeletal)\n", c.clips[k].name, c.clips[k].frames, c.clips[k].fps);
        for (int k = 0; k < c.nanims; k++)
            printf("    %-24s %d frames at %g fps (vertex)\n", c.anims[k].name, c.anims[k].frames, c.anims[k].fps);
    }
    mimic_character_free(&c);
    return 0;
}
