/* Fixtures for the Blender interop check: bakes the first clip of a real
 * skinned character (default: assimp's IQM/mrfixit.iqm) and writes into DIR
 *   mesh.obj   the mesh at frame 0, one object, raw vertex order
 *   anim.pc2, anim.mdd, anim.glb   the baked animation
 *   ref.bin    little-endian float32 positions at the frames of info.json,
 *              nframes×nv×3
 *   info.json  {"nv","frames","fps","height","glb_rms","ref_frames":[…]}
 * Usage: gen_fixtures DIR [MODEL] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mimic.h"

static float extent_max(const float *p, int nv)
{
    float e = 0;
    for (int d = 0; d < 3; d++) {
        float lo = p[d], hi = p[d];
        for (int i = 1; i < nv; i++) {
            lo = p[3 * i + d] < lo ? p[3 * i + d] : lo;
            hi = p[3 * i + d] > hi ? p[3 * i + d] : hi;
        }
        if (hi - lo > e) e = hi - lo;
    }
    return e;
}

static int path_in(char *buf, size_t n, const char *dir, const char *name)
{
    int w = snprintf(buf, n, "%s/%s", dir, name);
    return w > 0 && (size_t)w < n;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: gen_fixtures DIR [MODEL]\n");
        return 2;
    }
    const char *dir = argv[1];
    const char *model = argc > 2 ? argv[2] : "/usr/share/assimp/models/IQM/mrfixit.iqm";
    mimic_character c = {0};
    mimic_anim a = {0};
    mimic_error e = {{0}};
    char p[4096];
    int rc = 1;
    if (mimic_load(model, NULL, &c, &e) != MIMIC_OK) goto fail;
    if (c.nclips < 1) {
        fprintf(stderr, "gen_fixtures: %s has no clip\n", model);
        goto done;
    }
    /* Blender's frame rate is an integer: bake at the clip's rate rounded. */
    double fps = c.clips[0].fps > 0 ? (double)(int)(c.clips[0].fps + 0.5) : 24;
    if (mimic_bake_clip(&c, &c.clips[0], fps, &a, &e) != MIMIC_OK) goto fail;
    /* One OBJ object: without submeshes the writer emits no 'o' lines. */
    mimic_mesh one = c.mesh;
    one.nsub = 0;
    one.sub = NULL;
    double rms = 0;
    if (!path_in(p, sizeof p, dir, "mesh.obj") || mimic_write_obj(p, &one, a.pos, &e) ||
        !path_in(p, sizeof p, dir, "anim.pc2") || mimic_write_pc2(p, &a, &e) ||
        !path_in(p, sizeof p, dir, "anim.mdd") || mimic_write_mdd(p, &a, &e) ||
        !path_in(p, sizeof p, dir, "anim.glb") ||
        mimic_write_glb(p, &c.mesh, &a, NULL, &rms, &e))
        goto fail;

    int sel[4] = {0, a.frames / 3, 2 * a.frames / 3, a.frames - 1};
    size_t row = (size_t)a.nv * 3;
    FILE *f = path_in(p, sizeof p, dir, "ref.bin") ? fopen(p, "wb") : NULL;
    int bad = !f;
    for (int s = 0; s < 4 && !bad; s++)
        bad = fwrite(a.pos + row * (size_t)sel[s], sizeof(float), row, f) != row;
    if (f && fclose(f)) bad = 1;
    f = bad || !path_in(p, sizeof p, dir, "info.json") ? NULL : fopen(p, "w");
    if (!f) {
        fprintf(stderr, "gen_fixtures: cannot write into %s\n", dir);
        goto done;
    }
    fprintf(f, "{\"nv\": %d, \"frames\": %d, \"fps\": %g, \"height\": %.9g, "
            "\"glb_rms\": %.9g, \"ref_frames\": [%d, %d, %d, %d]}\n", a.nv, a.frames,
            a.fps, extent_max(a.pos, a.nv), rms, sel[0], sel[1], sel[2], sel[3]);
    rc = fclose(f) ? 1 : 0;
    if (!rc)
        printf("fixtures: %s, %d vertices, %d frames at %g fps, GLB RMS %.3g\n", model, a.nv,
               a.frames, a.fps, rms);
    goto done;
fail:
    fprintf(stderr, "gen_fixtures: %s\n", e.msg);
done:
    mimic_anim_free(&a);
    mimic_character_free(&c);
    return rc;
}
