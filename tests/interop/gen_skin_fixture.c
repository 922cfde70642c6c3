/* Fixture for tests/interop/skin_check.py: a rigged character re-skinned by
 * mimic_auto_skin and written as a rigged GLB (skinned.glb), with mimic's
 * own linear blend skinning of a few poses to compare Blender against.
 *   gen_skin_fixture DIR MODEL [JOINTS.json]
 * (with a joints file: MODEL's mesh on those joints, every joint deforming)
 * writes DIR/skinned.glb, DIR/skin_ref.bin (poses × nv × 3 float32, model
 * frame, raw vertex order) and DIR/skin_info.json {"nv","height","up",
 * "poses":[{"joint","center","axis","angle"}]}: each pose turns one joint's
 * subtree by `angle` degrees about the world axis through its bind position. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "mimic.h"

static int is_below(const mimic_skeleton *s, int d, int j) {
    for (; d >= 0; d = s->joints[d].parent)
        if (d == j) return 1;
    return 0;
}

int main(int argc, char **argv) {
    if (argc != 3 && argc != 4) {
        fprintf(stderr, "usage: gen_skin_fixture DIR MODEL [JOINTS.json]\n");
        return 1;
    }
    mimic_character c;
    mimic_error err = {{0}};
    if (mimic_load(argv[2], NULL, &c, &err)) {
        fprintf(stderr, "%s: %s\n", argv[2], err.msg);
        return 1;
    }
    if (argc == 4) {
        mimic_skeleton s = {0};
        mimic_up up;
        if (mimic_read_joints(argv[3], &s, &up, &err)) {
            fprintf(stderr, "%s: %s\n", argv[3], err.msg);
            return 1;
        }
        mimic_skeleton_free(&c.skel);
        mimic_skin_free(&c.skin);
        c.skel = s;
    }
    int n = c.skel.njoints, nv = c.mesh.nv;
    unsigned char *def = calloc((size_t)n, 1);
    if (argc == 4) memset(def, 1, (size_t)n);
    for (int i = 0; i < c.skin.nv; i++)
        for (int k = c.skin.start[i]; k < c.skin.start[i + 1]; k++)
            if (c.skin.weight[k] > 0) def[c.skin.joint[k]] = 1;
    mimic_skin w = {0};
    char path[1024];
    snprintf(path, sizeof path, "%s/skinned.glb", argv[1]);
    if (mimic_auto_skin(&c.mesh, NULL, &c.skel, NULL, def, NULL, &w, &err) ||
        mimic_write_glb_skinned(path, &c.mesh, NULL, &c.skel, &w, c.up, &err)) {
        fprintf(stderr, "%s\n", err.msg);
        return 1;
    }
    mimic_skin_free(&c.skin);
    c.skin = w;
    /* An upper arm, a thigh and the head or neck, by the cube2 or the
       MakeHuman joints' names. */
    static const struct { const char *joint[2]; double axis[3], angle; } poses[] = {
        {{"UpperArm.L", "B_UpperArm_Left"}, {1, 0, 0}, 50},
        {{"Thigh.R", "B_Hip_Right"}, {0, 1, 0}, -35},
        {{"Head", "B_Neck"}, {0, 0, 1}, 30}};
    int np = 3;
    double *g = calloc(16 * (size_t)n, sizeof *g);
    float *out = calloc(3 * (size_t)nv, sizeof *out);
    snprintf(path, sizeof path, "%s/skin_ref.bin", argv[1]);
    FILE *ref = fopen(path, "wb");
    snprintf(path, sizeof path, "%s/skin_info.json", argv[1]);
    FILE *info = fopen(path, "w");
    if (!g || !out || !ref || !info) return 1;
    fprintf(info, "{\"nv\": %d, \"height\": %.17g, \"up\": \"%s\", \"poses\": [", nv,
            mimic_height(c.mesh.v, nv, c.up), c.up == MIMIC_UP_Z ? "z" : "y");
    for (int p = 0; p < np; p++) {
        int j = mimic_skeleton_find(&c.skel, poses[p].joint[0]);
        if (j < 0) j = mimic_skeleton_find(&c.skel, poses[p].joint[1]);
        if (j < 0) return 1;
        for (int k = 0; k < n; k++) memcpy(g + 16 * k, c.skel.joints[k].bind_global, 16 * sizeof(double));
        double q[4], t[3] = {0, 0, 0}, one[3] = {1, 1, 1}, R[16], T[16], Ti[16], W[16], tmp[16];
        double a = poses[p].angle * 3.14159265358979323846 / 360;   /* half the angle */
        for (int k = 0; k < 3; k++) q[k] = poses[p].axis[k] * sin(a);
        q[3] = cos(a);
        mimic_mat4_from_trs(R, t, q, one);
        mimic_mat4_from_trs(T, c.skel.joints[j].pos, (double[4]){0, 0, 0, 1}, one);
        mimic_mat4_invert(Ti, T);
        mimic_mat4_mul(tmp, R, Ti);
        mimic_mat4_mul(W, T, tmp);
        for (int k = 0; k < n; k++)
            if (is_below(&c.skel, k, j)) {
                mimic_mat4_mul(tmp, W, g + 16 * k);
                memcpy(g + 16 * k, tmp, sizeof tmp);
            }
        mimic_skin_positions(&c, g, out);
        if (fwrite(out, sizeof(float), 3 * (size_t)nv, ref) != 3 * (size_t)nv) return 1;
        const double *cp = c.skel.joints[j].pos;
        fprintf(info, "%s{\"joint\": \"%s\", \"center\": [%.17g, %.17g, %.17g], \"axis\": [%g, %g, %g], "
                "\"angle\": %g}", p ? ", " : "", c.skel.joints[j].name, cp[0], cp[1], cp[2], poses[p].axis[0],
                poses[p].axis[1], poses[p].axis[2], poses[p].angle);
    }
    fprintf(info, "]}\n");
    if (fclose(ref) || fclose(info)) return 1;
    free(g); free(out); free(def);
    mimic_character_free(&c);
    return 0;
}
