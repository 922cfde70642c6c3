/* Ogre skeletons (through assimp) in Ogre's own keyframe convention: key
 * translations in the parent's frame after the reset to the binding pose,
 * key rotations in the bone's frame (tests/data/ogre, our own files). */
#include <fcntl.h>
#include "check.h"

#define TWOBONE "tests/data/ogre/twobone.mesh.xml"

/* Bind positions of the 8 distinct vertices and, by hand, where Ogre puts
 * them at t = 0.5 and t = 1 (twobone.skeleton.xml: root R_y(90°), child at
 * (0,1,0) R_z(90°); at t the root is translated by (0,0,t), the child by
 * (0,t,0) in the root's frame and rotated by R_x(90°·t) in its own).
 * Root vertices v: v + (0,0,t). Child vertices v = R_y((0,1,0) + R_z q) for
 * q = 0, x, y, z of its own frame: (0,0,t) + R_y((0,1+t,0) + R_z R_x(t) q). */
#define C 0.70710678118654752
static const double bind[8][3] = {{0, 0, 0}, {0.5, 0, 0}, {0, 0, 0.5}, {0, -0.5, 0},
                                  {0, 1, 0}, {0, 2, 0}, {0, 1, 1}, {1, 1, 0}};
static const double half[8][3] = {{0, 0, 0.5}, {0.5, 0, 0.5}, {0, 0, 1}, {0, -0.5, 0.5},
                                  {0, 1.5, 0.5}, {0, 2.5, 0.5}, {C, 1.5, C + 0.5},
                                  {C, 1.5, 0.5 - C}};
static const double one[8][3] = {{0, 0, 1}, {0.5, 0, 1}, {0, 0, 1.5}, {0, -0.5, 1},
                                 {0, 2, 1}, {0, 3, 1}, {1, 2, 1}, {0, 2, 0}};

static int bind_index(const double *p) {
    for (int k = 0; k < 8; k++)
        if (fabs(p[0] - bind[k][0]) + fabs(p[1] - bind[k][1]) + fabs(p[2] - bind[k][2]) < 1e-5)
            return k;
    return -1;
}

TEST(twobone_matches_ogre) {
    mimic_character c;
    CHECK_OK(mimic_load(TWOBONE, NULL, &c, &e_));
    CHECK(c.skel.njoints == 2 && c.nclips == 1);
    double h = mimic_height(c.mesh.v, c.mesh.nv, MIMIC_UP_Y);
    CHECK_NEAR(h, 2.5, 1e-6);
    mimic_anim a = {0};
    if (c.nclips == 1) CHECK_OK(mimic_bake_clip(&c, &c.clips[0], 2, &a, &e_));
    CHECK(a.frames == 3 && a.nv == c.mesh.nv);
    double worst = 0;
    int matched = 0;
    for (int i = 0; a.frames == 3 && i < c.mesh.nv; i++) {
        int k = bind_index(c.mesh.v + 3 * i);
        CHECK(k >= 0);
        if (k < 0) continue;
        matched++;
        const double (*want[3])[3] = {bind, half, one};
        for (int f = 0; f < 3; f++)
            for (int d = 0; d < 3; d++)
                worst = fmax(worst, fabs(a.pos[(size_t)3 * (f * a.nv + i) + d] - want[f][k][d]));
    }
    CHECK(matched == 24);
    fprintf(stderr, "  twobone: max error %.2g of the height against Ogre's convention\n", worst / h);
    /* Measured 1e-7 of the height (assimp's floats); assimp's own convention
     * is 0.4 of the height off. */
    CHECK_NEAR(worst / h, 0, 1e-6);
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

/* assimp's Ogre skeleton reader prints to stdout; loading must not, or
 * `mimic info --json` is no longer JSON. */
TEST(loading_keeps_stdout_clean) {
    char path[512];
    snprintf(path, sizeof path, "%s/stdout.txt", test_tmpdir());
    fflush(stdout);
    int saved = dup(STDOUT_FILENO), fd = open(path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    CHECK(saved >= 0 && fd >= 0);
    dup2(fd, STDOUT_FILENO);
    mimic_character c;
    CHECK_OK(mimic_load(TWOBONE, NULL, &c, &e_));
    fflush(stdout);
    dup2(saved, STDOUT_FILENO);
    close(saved);
    close(fd);
    mimic_character_free(&c);
    FILE *f = fopen(path, "rb");
    CHECK(f && fgetc(f) == EOF);
    if (f) fclose(f);
}

/* assimp-testmodels' only Ogre model has no skeleton: it loads as a mesh, a
 * two-lobed blob standing along its long axis, x. */
TEST(thething_loads) {
    mimic_character c;
    CHECK_OK(mimic_load(assimp_model("Ogre/TheThing/Mesh.mesh.xml"), NULL, &c, &e_));
    CHECK(c.mesh.nv == 7968 && c.mesh.nwelded == 1330 && c.skel.njoints == 0);
    CHECK(c.up == MIMIC_UP_X);
    CHECK_NEAR(mimic_height(c.mesh.v, c.mesh.nv, c.up), 0.98773, 1e-5);
    mimic_character_free(&c);
}

int main(void) {
    RUN(twobone_matches_ogre);
    RUN(loading_keeps_stdout_clean);
    RUN(thething_loads);
    DONE("test_ogre");
}
