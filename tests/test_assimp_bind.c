/* The assimp reader against Blender 3.4 on assimp-testmodels: the bind pose
 * of a file saved posed (FBX), animated nodes above the bones, clip names and
 * starts of <library_animation_clips> (Collada), the rate of glTF clips. The
 * frame-by-frame comparison with Blender's playback is
 * tests/interop/conformance.sh. */
#include "check.h"

/* Largest distance between the rest-pose skin and the rest mesh. */
static double rest_skin_error(const mimic_character *c) {
    double *g = calloc((size_t)c->skel.njoints * 16, sizeof *g);
    float *o = calloc((size_t)c->mesh.nv * 3, sizeof *o);
    double e = INFINITY;
    if (g && o) {
        mimic_pose_globals(&c->skel, NULL, 0, g);
        mimic_skin_positions(c, g, o);
        e = 0;
        for (int i = 0; i < 3 * c->mesh.nv; i++) e = fmax(e, fabs(o[i] - c->mesh.v[i]));
    }
    free(g);
    free(o);
    return e;
}

static int find_clip(const mimic_character *c, const char *name) {
    for (int i = 0; i < c->nclips; i++)
        if (!strcmp(c->clips[i].name, name)) return i;
    return -1;
}

/* animation_with_skeleton.fbx was saved by Blender posed away from its bind
 * pose. Blender's rest mesh (armature at rest, metres, z up): x from
 * -36.42014 to 34.79133, y and z within ±0.916667. mimic keeps the file's
 * centimetres and y up; the nodes' pose put y between -200.1 and 438.5. */
TEST(fbx_posed_rest_is_blenders) {
    mimic_character c;
    CHECK_OK(mimic_read_assimp(assimp_model("FBX/animation_with_skeleton.fbx"), &c, &e_));
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < c.mesh.nv; i++)
        for (int k = 0; k < 3; k++) {
            lo[k] = fmin(lo[k], c.mesh.v[3 * i + k]);
            hi[k] = fmax(hi[k], c.mesh.v[3 * i + k]);
        }
    /* 1e-4 of the 183.3 cm height; measured within 1e-3 cm. */
    const double tol = 0.018;
    CHECK_NEAR(lo[0], -3642.014, tol);
    CHECK_NEAR(hi[0], 3479.133, tol);
    CHECK_NEAR(lo[1], -91.6667, tol);
    CHECK_NEAR(hi[1], 91.6667, tol);
    CHECK_NEAR(lo[2], -91.6667, tol);
    CHECK_NEAR(hi[2], 91.6667, tol);
    /* The rest pose of the joints is the bind pose: it skins to the rest mesh. */
    CHECK(rest_skin_error(&c) < 1e-3);
    /* Its animated armature object is a joint, the bones' root. */
    CHECK(c.skel.njoints == 15 && !strcmp(c.skel.joints[0].name, "Armature"));
    CHECK(c.skel.njoints > 1 && c.skel.joints[1].parent == 0);
    mimic_character_free(&c);
}

/* assimp 5.2 refuses the file (blanks inside <color>) and names its clips
 * combinedAnim_0/1: it loads, its clips keep their names and start at their
 * first key (bend: 0.0417 to 0.625 s, turn: 0 to 0.833 s). */
TEST(collada_animation_clips) {
    mimic_character c;
    CHECK_OK(mimic_read_assimp(assimp_model("Collada/library_animation_clips.dae"), &c, &e_));
    CHECK(c.nclips == 2);
    int b = find_clip(&c, "bend"), t = find_clip(&c, "turn");
    CHECK(b >= 0 && t >= 0);
    if (b >= 0) {
        CHECK_NEAR(c.clips[b].duration, 0.625 - 1.0 / 24, 1e-6);
        CHECK(c.clips[b].fps == 24 && c.clips[b].frames == 15);
    }
    if (t >= 0) {
        CHECK_NEAR(c.clips[t].duration, 0.8333333, 1e-6);
        CHECK(c.clips[t].fps == 24 && c.clips[t].frames == 21);
    }
    CHECK(rest_skin_error(&c) < 1e-5);
    mimic_character_free(&c);
}

/* glTF stores no rate: 30 fps by default (simple_skin's keys are 0.5 s apart,
 * 5.5 s long: 166 frames, not 12 at 2 fps), the caller's otherwise; rotations
 * blended as Blender plays them. */
TEST(gltf_rate) {
    mimic_character c;
    const char *p = assimp_model("glTF2/simple_skin/simple_skin.gltf");
    CHECK_OK(mimic_load(p, NULL, &c, &e_));
    CHECK(c.nclips == 1);
    if (c.nclips == 1) {
        CHECK(c.clips[0].fps == 30 && c.clips[0].frames == 166 && c.clips[0].nlerp == 1);
        CHECK_NEAR(c.clips[0].duration, 5.5, 1e-6);
    }
    mimic_character_free(&c);
    mimic_load_options o = {.fps = 24};
    CHECK_OK(mimic_load(p, &o, &c, &e_));
    if (c.nclips == 1) CHECK(c.clips[0].fps == 24 && c.clips[0].frames == 133);
    mimic_character_free(&c);
}

/* A file at its bind pose keeps the nodes' placement: BCN_Epileptic.X, whose
 * mesh nodes carry a rotation its skin ignores (54 bones, no animated node
 * above them). huesitos.fbx animates its armature object: it becomes the
 * root joint, driven by its channel. */
TEST(bind_pose_and_animated_root) {
    mimic_character c;
    CHECK_OK(mimic_read_assimp(assimp_model("X/BCN_Epileptic.X"), &c, &e_));
    CHECK(c.skel.njoints == 54);
    CHECK(rest_skin_error(&c) < 1e-3);
    mimic_character_free(&c);
    CHECK_OK(mimic_read_assimp(assimp_model("FBX/huesitos.fbx"), &c, &e_));
    CHECK(c.skel.njoints == 10 && !strcmp(c.skel.joints[0].name, "Armature"));
    int driven = 0;
    for (int t = 0; c.nclips && t < c.clips[0].ntracks; t++)
        driven |= c.clips[0].tracks[t].joint == 0;
    CHECK(driven);
    CHECK(rest_skin_error(&c) < 1e-3);
    mimic_character_free(&c);
}

int main(void) {
    RUN(fbx_posed_rest_is_blenders);
    RUN(collada_animation_clips);
    RUN(gltf_rate);
    RUN(bind_pose_and_animated_root);
    DONE("assimp_bind");
}
