/* Joints placed in a mesh without any (mimic_place_joints): mrfixit and
 * snoutx10k share a 75-joint rig on different surfaces, so each, posed
 * through its rig (T-pose, A-pose, arms down) and stripped to a mesh, is a
 * target whose true joints are known; the other is the source. Also turned
 * to stand along +x and -z (the up axis search), a source given as a mesh
 * with joints (automatic weights), and a mesh unlike a body. */

#include <cjson/cJSON.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "check.h"
#include "geometry/winding_number.h"

static int asan(void) { return getenv("MIMIC_ASAN") != NULL; }

/* A mesh-only copy of c posed through its rig (mimic_pose_limbs) and turned
 * by R (3×3), with its posed, turned joints in truth (njoints×3). */
static void posed_target(const mimic_character *c, double arm, double thigh, const double R[9],
                         mimic_character *out, double *truth)
{
    int m = c->skel.njoints;
    double *g = calloc((size_t)m * 16, sizeof *g), *v = calloc(3 * (size_t)c->mesh.nv, sizeof *v);
    memset(out, 0, sizeof *out);
    CHECK(mimic_pose_limbs(c, arm, thigh, g, v) == (thigh < 0 ? 2 : 4));
    CHECK_OK(mimic_mesh_copy(&out->mesh, &c->mesh, &e_));
    for (int i = 0; i < c->mesh.nv; i++)
        for (int k = 0; k < 3; k++) {
            const double *p = v + 3 * i;
            out->mesh.v[3 * i + k] = R[3 * k] * p[0] + R[3 * k + 1] * p[1] + R[3 * k + 2] * p[2];
        }
    for (int j = 0; j < m; j++)
        for (int k = 0; k < 3; k++)
            truth[3 * j + k] = R[3 * k] * g[16 * j + 3] + R[3 * k + 1] * g[16 * j + 7] + R[3 * k + 2] * g[16 * j + 11];
    free(g);
    free(v);
}

/* Mean and max distance (fractions of height h) of the placed body joints
 * to the truth: all but the fingers. */
static void joint_errors(const mimic_character *rig, const mimic_skeleton *placed, const double *truth,
                         double h, double *mean, double *max)
{
    int n = 0;
    *mean = *max = 0;
    for (int j = 0; j < rig->skel.njoints && j < placed->njoints; j++) {
        const char *name = rig->skel.joints[j].name;
        if (strstr(name, "inger") || strstr(name, "humb")) continue;
        CHECK(!strcmp(placed->joints[j].name, name));
        double d = sqrt(pow(placed->joints[j].pos[0] - truth[3 * j], 2) +
                        pow(placed->joints[j].pos[1] - truth[3 * j + 1], 2) +
                        pow(placed->joints[j].pos[2] - truth[3 * j + 2], 2)) / h;
        *mean += d;
        *max = fmax(*max, d);
        n++;
    }
    CHECK(n == 35);
    *mean /= n ? n : 1;
}

static const double ID[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
static const double Z_TO_X[9] = {0, 0, 1, 0, 1, 0, -1, 0, 0};     /* +z up → +x up */
static const double Z_TO_NZ[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};   /* +z up → -z up */

/* One case: src's joints into tgt posed (arm, thigh) and turned by R;
 * expects the up axis `axis` and errors below the bounds. */
static void one_case(const mimic_character *src, const mimic_character *tgt, double arm, double thigh,
                     const double R[9], int axis, double mean_bound, double max_bound, int articulated)
{
    mimic_character t;
    double *truth = calloc(3 * (size_t)tgt->skel.njoints, sizeof *truth);
    posed_target(tgt, arm, thigh, R, &t, truth);
    mimic_skeleton placed = {0};
    mimic_place_report rep;
    mimic_place_options po = {.supports = !articulated};
    CHECK_OK(mimic_place_joints(src, &t, &po, &placed, &rep, &e_));
    CHECK(rep.up_axis == axis);
    CHECK(rep.up == mimic_up_make(axis / 2, axis % 2 ? -1 : 1));
    CHECK(rep.joints == 75 && placed.njoints == 75);
    CHECK_NEAR(rep.arm_deg, arm, 10);
    CHECK(rep.residual > 0 && rep.residual < 0.008);
    CHECK(rep.rigid_fit > 0 && rep.rigid_fit < 0.035);
    double mean, max;
    joint_errors(tgt, &placed, truth, rep.height, &mean, &max);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  arm %.0f axis %s: arms fitted %.1f, fit %.4f, rms %.4f, joints mean %.4f max %.4f\n",
                arm, mimic_axis_name(axis), rep.arm_deg, rep.rigid_fit, rep.residual, mean, max);
    CHECK(mean < mean_bound);
    CHECK(max < max_bound);
    for (int j = 1; j < placed.njoints; j++) /* parents and translations as a joints file's */
        CHECK(placed.joints[j].parent == tgt->skel.joints[j].parent &&
              fabs(placed.joints[j].inv_bind[3] + placed.joints[j].pos[0]) < 1e-12);
    mimic_skeleton_free(&placed);
    mimic_character_free(&t);
    free(truth);
}

/* snoutx10k's joints into mrfixit by the surface supports: measured mean 1.55 / 1.60 / 1.48% and
 * max 5.15 / 5.05 / 5.14% of the height for the T-pose, A-pose and arms
 * down (the largest errors are along the depth axis, SpineTwist and the
 * neck: the two rigs are one skeleton, equal to 1e-7 once scaled, but the
 * surfaces around them differ, snoutx10k's backpack, mrfixit's visor and
 * boots; the other direction's errors are the same with the sign flipped).
 * With the articulated alignment (the default; the above with
 * mimic_place_options.supports), T-pose:
 * 0.72%, max 0.77%; arms down along -z 0.68%, 0.88%; the other way, arms
 * down, 0.72%, 0.95%. */
TEST(every_pose_and_orientation)
{
    mimic_character s = {0}, m = {0};
    CHECK_OK(mimic_load(cube2_model("snoutx10k/snoutx10k.iqm"), NULL, &s, &e_));
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &m, &e_));
    if (!asan()) {
        one_case(&s, &m, 0, -1, ID, 4, 0.017, 0.055, 0);
        one_case(&s, &m, 45, 8, ID, 4, 0.017, 0.055, 0);
        one_case(&s, &m, 80, -1, ID, 4, 0.017, 0.055, 0);
        one_case(&s, &m, 0, -1, Z_TO_X, 0, 0.017, 0.055, 0);
        one_case(&s, &m, 80, -1, Z_TO_NZ, 5, 0.017, 0.055, 0);
        one_case(&s, &m, 0, -1, ID, 4, 0.008, 0.0095, 1);
        one_case(&m, &s, 80, -1, ID, 4, 0.008, 0.011, 1);
    }
    /* Under ASan too: the articulated path runs the supports' as well. */
    one_case(&s, &m, 80, -1, Z_TO_NZ, 5, 0.0078, 0.0100, 1);
    mimic_character_free(&s);
    mimic_character_free(&m);
}

/* The other way by the supports, mrfixit's joints into snoutx10k, arms down
 * (measured mean 1.96%, max 6.16%), and by default from mrfixit given as a
 * mesh with a joints file (automatic weights posing it; measured 0.78%,
 * 1.24%). */
TEST(other_way_and_unrigged_source)
{
    ASAN_SKIP("every_pose_and_orientation runs the same code under ASan");
    mimic_character s = {0}, m = {0}, mu = {0};
    CHECK_OK(mimic_load(cube2_model("snoutx10k/snoutx10k.iqm"), NULL, &s, &e_));
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &m, &e_));
    one_case(&m, &s, 80, -1, ID, 4, 0.021, 0.065, 0);
    CHECK_OK(mimic_character_unrigged_copy(&m, &mu, &e_));
    CHECK(mu.skin.nv == 0);
    one_case(&mu, &s, 45, 8, ID, 4, 0.0095, 0.0145, 1);
    mimic_character_free(&s);
    mimic_character_free(&m);
    mimic_character_free(&mu);
}

/* A spider is not a body like mrfixit's: refused, naming --target-joints. */
TEST(not_a_body)
{
    mimic_character m = {0}, t = {0};
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &m, &e_));
    CHECK_OK(mimic_load(assimp_model("OBJ/spider.obj"), NULL, &t, &e_));
    mimic_skeleton placed = {0};
    mimic_place_report rep;
    mimic_error err = {{0}};
    CHECK(mimic_place_joints(&m, &t, NULL, &placed, &rep, &err) == MIMIC_ERR_INPUT);
    CHECK(strstr(err.msg, "--target-joints") != NULL && !strchr(err.msg, '\n'));
    CHECK(placed.njoints == 0 && placed.joints == NULL);
    CHECK(rep.rigid_fit > 0.08);   /* measured 0.096 */
    /* A target without triangles and a source without joints. */
    mimic_character none = {0};
    CHECK(mimic_place_joints(&m, &none, NULL, &placed, &rep, &err) == MIMIC_ERR_INPUT);
    CHECK(mimic_place_joints(&t, &m, NULL, &placed, &rep, &err) == MIMIC_ERR_USAGE);
    mimic_character_free(&m);
    mimic_character_free(&t);
}

/* BCN_Epileptic's joints into human.zae (other proportions: the hands 7% of
 * the height from BCN's skeleton scaled rigidly): the articulated placement
 * (the default) keeps more deforming joints inside the body, each with the
 * bone to its parent, than the surface supports do: 41 of 54 against 35 (the
 * face's 15, both thumbs' tips and the ponytail's last two are outside with
 * the supports). */
static int joints_inside(const mimic_skeleton *s, const mimic_mesh *m)
{
    int n = 0;
    for (int j = 0; j < s->njoints; j++) {
        if (s->joints[j].no_deform) continue;
        int par = s->joints[j].parent, ok = 1;
        for (int k = 0; k < 4 && ok; k++) {
            if (k && (par < 0 || s->joints[par].no_deform)) break;
            double q[3];
            for (int i = 0; i < 3; i++)
                q[i] = s->joints[j].pos[i] + (k ? k / 4.0 * (s->joints[par].pos[i] - s->joints[j].pos[i]) : 0);
            ok = mimic_winding_number(m->v, m->tri, m->ntri, q) > 0.5;
        }
        n += ok;
    }
    return n;
}

TEST(articulated_keeps_human_inside)
{
    ASAN_SKIP("a 57K-vertex target: slow at -O1");
    mimic_character b = {0}, h = {0};
    CHECK_OK(mimic_load(assimp_model("X/BCN_Epileptic.X"), NULL, &b, &e_));
    CHECK_OK(mimic_load(assimp_model("Collada/human.zae"), NULL, &h, &e_));
    mimic_skeleton sup = {0}, art = {0};
    CHECK_OK(mimic_place_joints(&b, &h, &(mimic_place_options){.supports = 1}, &sup, NULL, &e_));
    CHECK_OK(mimic_place_joints(&b, &h, NULL, &art, NULL, &e_));
    CHECK(sup.njoints == 54 && art.njoints == 54);
    int ns = joints_inside(&sup, &h.mesh), na = joints_inside(&art, &h.mesh);
    if (getenv("VERBOSE")) fprintf(stderr, "  human.zae: inside %d (supports), %d (articulated)\n", ns, na);
    CHECK(ns == 35);
    CHECK(na >= 41);
    mimic_skeleton_free(&sup);
    mimic_skeleton_free(&art);
    mimic_character_free(&b);
    mimic_character_free(&h);
}

/* mimic retarget onto a mesh alone places its joints: reported in --json,
 * kept by --save-target-joints; a spider is refused in one line. */
TEST(retarget_places_joints)
{
    ASAN_SKIP("the library path runs under ASan above");
    static char out[1 << 16], err[1 << 14];
    char a[4096], obj[512], js[512], pc2[512];
    snprintf(obj, sizeof obj, "%s/mrfixit_down.obj", test_tmpdir());
    snprintf(js, sizeof js, "%s/mrfixit_down.json", test_tmpdir());
    snprintf(pc2, sizeof pc2, "%s/out.pc2", test_tmpdir());
    snprintf(a, sizeof a, "convert %s %s --pose 80", assimp_model("IQM/mrfixit.iqm"), obj);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "retarget %s %s --anim %s --frames 0:4 -o %s --json --quiet "
             "--save-target-joints %s", cube2_model("snoutx10k/snoutx10k.iqm"), obj,
             cube2_model("snoutx10k/taunt.md5anim.iqm"), pc2, js);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    cJSON *o = cJSON_Parse(out), *pl = cJSON_GetObjectItem(o, "target_joints_placed");
    CHECK(pl != NULL);
    if (pl) {
        CHECK(cJSON_GetObjectItem(pl, "joints")->valueint == 75);
        CHECK(!strcmp(cJSON_GetObjectItem(pl, "up")->valuestring, "+z"));
        double rms = cJSON_GetObjectItem(pl, "registration_rms")->valuedouble;
        CHECK(rms > 0 && rms < 0.008);   /* measured 0.0068 */
        CHECK_NEAR(cJSON_GetObjectItem(pl, "arm_deg")->valuedouble, 80, 5);
    }
    cJSON_Delete(o);
    mimic_skeleton s = {0};
    mimic_up up;
    CHECK_OK(mimic_read_joints(js, &s, &up, &e_));
    CHECK(s.njoints == 75 && up == MIMIC_UP_Z);
    mimic_skeleton_free(&s);
    snprintf(pc2, sizeof pc2, "%s/spider.pc2", test_tmpdir());
    snprintf(a, sizeof a, "retarget %s %s -o %s", assimp_model("IQM/mrfixit.iqm"),
             assimp_model("OBJ/spider.obj"), pc2);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    CHECK(strstr(err, "spider.obj: ") && strstr(err, "--target-joints") && strchr(err, '\n') == strrchr(err, '\n'));
    struct stat st;
    CHECK(stat(pc2, &st) != 0);
}

int main(void)
{
    RUN(every_pose_and_orientation);
    RUN(other_way_and_unrigged_source);
    RUN(not_a_body);
    RUN(articulated_keeps_human_inside);
    RUN(retarget_places_joints);
    DONE("test_joints_placement");
}
