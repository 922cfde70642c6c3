/* The command line as users and scripts see it: exit codes, one-line errors,
 * no partial output, the JSON contracts. Runs build/mimic (or the ASan
 * build's binary when MIMIC_ASAN is set). */
#include <cjson/cJSON.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "check.h"



static int lines(const char *s)
{
    int n = 0;
    for (; *s; s++) n += *s == '\n';
    return n;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static char out[1 << 20], err[1 << 16];

TEST(help_for_every_command)
{
    static const char *cmds[] = {"info", "bake", "convert", "retarget", "eval self", "render",
                                 "view", "joints", "segment", "skin", "eval skin"};
    CHECK(test_run_mimic("--help", out, sizeof out, err, sizeof err) == 0);
    CHECK(strstr(out, "usage: mimic") != NULL);
    for (size_t i = 0; i < sizeof cmds / sizeof *cmds; i++) {
        char a[64];
        snprintf(a, sizeof a, "%s --help", cmds[i]);
        CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
        CHECK(strstr(out, "usage: mimic") != NULL);
    }
    CHECK(test_run_mimic("frobnicate", out, sizeof out, err, sizeof err) == 1);
    CHECK(test_run_mimic("bake", out, sizeof out, err, sizeof err) == 1);
}

TEST(bad_input_is_one_line_and_exit_2)
{
    char a[1024];
    snprintf(a, sizeof a, "info %s", assimp_model("invalid/empty.obj"));
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    CHECK(lines(err) == 1);
    CHECK(strncmp(err, "mimic: ", 7) == 0);
    CHECK(test_run_mimic("info /nonexistent/file.obj", out, sizeof out, err, sizeof err) == 2);
    CHECK(lines(err) == 1 && strstr(err, "/nonexistent/file.obj") != NULL);
    /* An unknown clip: the error names what there is, and nothing is written. */
    char dst[512];
    snprintf(dst, sizeof dst, "%s/nope.pc2", test_tmpdir());
    snprintf(a, sizeof a, "bake %s --clip nope -o %s", assimp_model("IQM/mrfixit.iqm"), dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    CHECK(strstr(err, "idle") != NULL);
    CHECK(!exists(dst));
    /* A vertex cache of another mesh. */
    snprintf(a, sizeof a, "bake %s --anim %s -o %s", assimp_model("IQM/mrfixit.iqm"),
             assimp_model("MD2/sydney.md2"), dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    CHECK(strstr(err, "vertices") != NULL && lines(err) == 1);
    CHECK(!exists(dst));
    /* A target with no joints. */
    snprintf(a, sizeof a, "retarget %s %s -o %s", assimp_model("IQM/mrfixit.iqm"),
             assimp_model("MD2/sydney.md2"), dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    CHECK(strstr(err, "joints") != NULL && lines(err) == 1);
    CHECK(!exists(dst));
    /* Usage errors are exit 1. */
    snprintf(a, sizeof a, "retarget %s %s -o %s --frames 5:2", assimp_model("IQM/mrfixit.iqm"),
             assimp_model("IQM/mrfixit.iqm"), dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 1);
    /* A sub-command's usage error points to its own help. */
    snprintf(a, sizeof a, "eval self %s --near-edge 3", assimp_model("IQM/mrfixit.iqm"));
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 1);
    CHECK(strstr(err, "near-edge") != NULL && strstr(err, "'mimic eval self --help'") != NULL);
}

TEST(info_json_contract)
{
    char a[1024];
    snprintf(a, sizeof a, "info %s --json", assimp_model("X/BCN_Epileptic.X"));
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    cJSON *o = cJSON_Parse(out);
    CHECK(o != NULL);
    if (!o) return;
    CHECK(cJSON_GetObjectItem(o, "vertices_raw")->valueint == 15378);
    CHECK(cJSON_GetObjectItem(o, "vertices_welded")->valueint == 2632);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItem(o, "meshes")) == 3);
    CHECK(cJSON_GetObjectItem(o, "faces")->valueint == 5126);
    CHECK(cJSON_GetObjectItem(o, "nonmanifold_edges")->valueint == 0);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItem(o, "joints")) == 54);
    cJSON *clip = cJSON_GetArrayItem(cJSON_GetObjectItem(o, "clips"), 0);
    CHECK(clip && cJSON_GetObjectItem(clip, "frames")->valueint == 100);
    CHECK_NEAR(cJSON_GetObjectItem(o, "height")->valuedouble, 1.8144, 1e-3);
    CHECK(!strcmp(cJSON_GetObjectItem(o, "up")->valuestring, "y"));
    cJSON_Delete(o);
}

/* retarget --frames cuts the clip; the output plays on the target mesh. */
TEST(retarget_frames_and_json)
{
    char a[2048], dst[512];
    snprintf(dst, sizeof dst, "%s/part.mdd", test_tmpdir());
    snprintf(a, sizeof a, "retarget %s %s --frames 10:20 -o %s --json --quiet",
             assimp_model("IQM/mrfixit.iqm"), assimp_model("IQM/mrfixit.iqm"), dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    cJSON *o = cJSON_Parse(out);
    CHECK(o && cJSON_GetObjectItem(o, "frames")->valueint == 10);
    CHECK(o && cJSON_GetObjectItem(o, "target_vertices")->valueint == 1861);
    CHECK(o && cJSON_IsNumber(cJSON_GetObjectItem(o, "near_rows")) &&
          cJSON_IsNumber(cJSON_GetObjectItem(o, "contact_rows")));
    /* no contact response: nothing smoothed over the clip */
    CHECK(o && cJSON_IsNumber(cJSON_GetObjectItem(o, "context_smooth_s")) &&
          cJSON_GetObjectItem(o, "context_smooth_s")->valuedouble == 0);
    cJSON_Delete(o);
    /* with one, its correction is smoothed over the clip (0.1 s) */
    snprintf(a, sizeof a, "retarget %s %s --frames 10:20 -o %s --json --quiet --contact",
             assimp_model("IQM/mrfixit.iqm"), assimp_model("IQM/mrfixit.iqm"), dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    o = cJSON_Parse(out);
    CHECK(o && cJSON_GetObjectItem(o, "context_smooth_s")->valuedouble == MIMIC_DEFAULT_CONTEXT_SMOOTH);
    cJSON_Delete(o);
    snprintf(a, sizeof a, "retarget %s %s -o %s --context-smooth 3", assimp_model("IQM/mrfixit.iqm"),
             assimp_model("IQM/mrfixit.iqm"), dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 1);
    CHECK(strstr(err, "--context-smooth") != NULL);
    snprintf(a, sizeof a, "info %s --json", dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    o = cJSON_Parse(out);
    CHECK(o && cJSON_GetObjectItem(o, "frames")->valueint == 10);
    CHECK(o && cJSON_GetObjectItem(o, "vertices_raw")->valueint == 1861);
    cJSON_Delete(o);
}

/* An unrigged target whose calibration pose has a hand on a thigh is warned
 * about, naming the parts, by the harmonic method (its map glues them); the
 * skinned method has nothing to warn about. */
TEST(touching_parts_are_named)
{
    char a[2048], obj[512], js[512], dst[512];
    snprintf(obj, sizeof obj, "%s/bcn.obj", test_tmpdir());
    snprintf(js, sizeof js, "%s/bcn.json", test_tmpdir());
    snprintf(dst, sizeof dst, "%s/bcn.pc2", test_tmpdir());
    snprintf(a, sizeof a, "convert %s %s", assimp_model("X/BCN_Epileptic.X"), obj);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "convert %s %s", assimp_model("X/BCN_Epileptic.X"), js);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "retarget %s %s --target-joints %s --frames 0:2 -o %s",
             assimp_model("X/BCN_Epileptic.X"), obj, js, dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    CHECK(strstr(err, "warning") == NULL);
    snprintf(a, sizeof a, "retarget %s %s --target-joints %s --frames 0:2 --method harmonic -o %s",
             assimp_model("X/BCN_Epileptic.X"), obj, js, dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    CHECK(strstr(err, "warning") != NULL);
    CHECK(strstr(err, "hand_l-thigh_l") != NULL);
}

/* A joints file moved by (x, y, z) -> s·(x, -z, y) when turn, else s·p, or
 * with every name prefixed "rig:"; written to dir/name. */
static void write_joints(const char *from, const char *path, double scale, int turn, int rename)
{
    mimic_skeleton s = {0};
    mimic_up up;
    CHECK_OK(mimic_read_joints(from, &s, &up, &e_));
    for (int j = 0; j < s.njoints; j++) {
        double *p = s.joints[j].pos, y = p[1];
        if (turn) p[1] = -p[2], p[2] = y;
        for (int k = 0; k < 3; k++) p[k] *= scale;
        if (rename) {
            char n[MIMIC_NAME_MAX];
            snprintf(n, sizeof n, "rig:%.50s", s.joints[j].name);
            memcpy(s.joints[j].name, n, sizeof n);
        }
    }
    CHECK_OK(mimic_write_joints(path, &s, up, &e_));
    mimic_skeleton_free(&s);
}

/* Runs a retarget that must fail: exit 2, one line naming `culprit` first,
 * containing `what`, and no output written. */
static void check_refused(const char *args, const char *culprit, const char *what)
{
    char a[4096], dst[512], head[600];
    snprintf(dst, sizeof dst, "%s/refused.pc2", test_tmpdir());
    snprintf(a, sizeof a, "retarget %s -o %s --quiet", args, dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    snprintf(head, sizeof head, "mimic: %s: ", culprit);
    CHECK(lines(err) == 1 && !strncmp(err, head, strlen(head)) && strstr(err, what));
    if (lines(err) != 1 || strncmp(err, head, strlen(head)) || !strstr(err, what))
        fprintf(stderr, "  %s\n  -> %s", args, err);
    CHECK(!exists(dst));
}

/* Errors name the file at fault and what to try: joints in other units or
 * another frame than their mesh (either side), caches of another mesh, a
 * source of one frame, names that do not match (then --joint-map works);
 * and a mesh wound inward is no longer refused. */
TEST(errors_name_the_file_at_fault)
{
    const char *d = test_tmpdir(), *bcn = assimp_model("X/BCN_Epileptic.X");
    char a[4096], obj[512], js[512], cm[512], turned[512], renamed[512], map[512], pc2[512],
        other[512], folder[512], one[512], rev[512], dst[512];
    snprintf(obj, sizeof obj, "%s/fault.obj", d);
    snprintf(js, sizeof js, "%s/fault.json", d);
    snprintf(cm, sizeof cm, "%s/fault_cm.json", d);
    snprintf(turned, sizeof turned, "%s/fault_turned.json", d);
    snprintf(renamed, sizeof renamed, "%s/fault_renamed.json", d);
    snprintf(map, sizeof map, "%s/fault_map.json", d);
    snprintf(pc2, sizeof pc2, "%s/fault.pc2", d);
    snprintf(other, sizeof other, "%s/fault_mrfixit.pc2", d);
    snprintf(folder, sizeof folder, "%s/fault_frames/", d);
    snprintf(one, sizeof one, "%s/fault_one.pc2", d);
    snprintf(rev, sizeof rev, "%s/fault_inward.obj", d);
    snprintf(dst, sizeof dst, "%s/fault_out.pc2", d);
    snprintf(a, sizeof a, "convert %s %s", bcn, obj);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "convert %s %s", bcn, js);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "bake %s -o %s --quiet", bcn, pc2);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "bake %s -o %s --quiet", assimp_model("IQM/mrfixit.iqm"), other);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "convert %s %s --mesh %s", other, folder, assimp_model("IQM/mrfixit.iqm"));
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    write_joints(js, cm, 100, 0, 0);      /* centimetres on a mesh in metres */
    write_joints(js, turned, 1, 1, 0);    /* z-up joints on a y-up mesh */
    write_joints(js, renamed, 1, 0, 1);
    FILE *f = fopen(map, "w");
    mimic_skeleton sk = {0};
    mimic_up up;
    CHECK_OK(mimic_read_joints(js, &sk, &up, &e_));
    for (int j = 0; f && j < sk.njoints; j++)
        fprintf(f, "%s\"%s\": \"rig:%s\"", j ? ", " : "{", sk.joints[j].name, sk.joints[j].name);
    if (f) fputs("}\n", f), fclose(f);
    mimic_skeleton_free(&sk);
    mimic_character c = {0};
    CHECK_OK(mimic_load(obj, NULL, &c, &e_));
    mimic_anim a1 = {0};
    CHECK_OK(mimic_anim_alloc(&a1, 1, c.mesh.nv, &e_));
    for (size_t i = 0; a1.pos && i < 3 * (size_t)c.mesh.nv; i++) a1.pos[i] = (float)c.mesh.v[i];
    a1.fps = 30;
    CHECK_OK(mimic_write_pc2(one, &a1, &e_));
    mimic_anim_free(&a1);
    for (int p = 0; p < c.mesh.npoly; p++) { /* every face wound inward */
        int *q = c.mesh.poly_idx + c.mesh.poly_start[p] + 1;
        for (int i = 0, j = c.mesh.poly_start[p + 1] - c.mesh.poly_start[p] - 2; i < j; i++, j--) {
            int t = q[i];
            q[i] = q[j];
            q[j] = t;
        }
    }
    CHECK_OK(mimic_write_obj(rev, &c.mesh, NULL, &e_));
    mimic_character_free(&c);

    char args[4096];
    snprintf(args, sizeof args, "%s %s --target-joints %s --frames 0:2", bcn, obj, cm);
    check_refused(args, cm, "all 54 joints matched by name lie outside its mesh");
    CHECK(strstr(err, "units and frame") != NULL);
    snprintf(args, sizeof args, "%s %s --target-joints %s --frames 0:2", bcn, obj, turned);
    check_refused(args, turned, "lie outside its mesh");
    snprintf(args, sizeof args, "%s %s --source-joints %s --anim %s --target-joints %s", obj, obj, cm,
             pc2, js);
    check_refused(args, cm, "outside its mesh");
    /* A rigged target named by its own file. */
    snprintf(args, sizeof args, "%s %s --source-joints %s --anim %s", obj, bcn, turned, pc2);
    check_refused(args, turned, "outside its mesh");
    snprintf(args, sizeof args, "%s %s --source-joints %s --anim %s", obj, bcn, js, other);
    check_refused(args, other, "has 1861 vertices per frame but the mesh has 15378");
    snprintf(args, sizeof args, "%s %s --source-joints %s --anim %s", obj, bcn, js, folder);
    check_refused(args, folder, "vertices");
    snprintf(args, sizeof args, "%s %s --source-joints %s", obj, bcn, js);
    check_refused(args, obj, "1 frame; retargeting needs at least 2");
    snprintf(args, sizeof args, "%s %s --source-joints %s --anim %s", obj, bcn, js, one);
    check_refused(args, one, "1 frame");
    snprintf(args, sizeof args, "%s %s --target-joints %s --frames 0:2", bcn, obj, renamed);
    check_refused(args, renamed, "none of its 54 joint names is among the source's 54");
    CHECK(strstr(err, "--joint-map") != NULL);
    snprintf(a, sizeof a, "retarget %s %s --target-joints %s --joint-map %s --frames 0:2 -o %s --quiet",
             bcn, obj, renamed, map, dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    CHECK(exists(dst));
    /* Faces wound inward: once "only 0 joints matched inside both meshes". */
    snprintf(a, sizeof a, "retarget %s %s --target-joints %s --frames 0:2 -o %s --json --quiet",
             bcn, rev, js, dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    cJSON *o = cJSON_Parse(out);
    CHECK(o && cJSON_GetObjectItem(o, "joints_matched")->valueint == 54);
    cJSON_Delete(o);
}

/* render SOURCE TARGET: retargets in memory; on a shared rig the error
 * colours come from the target skinned by the same clip. */
TEST(render_a_retarget)
{
    char a[2048], png[512];
    snprintf(png, sizeof png, "%s/pair.png", test_tmpdir());
    snprintf(a, sizeof a, "render %s %s --anim %s --frames 0:4 --color error --sheet 2 -o %s --quiet",
             cube2_model("snoutx10k/snoutx10k.iqm"), assimp_model("IQM/mrfixit.iqm"),
             cube2_model("snoutx10k/punch.md5anim.iqm"), png);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    CHECK(exists(png));
    /* Without a shared rig and clip there is nothing to compare with. */
    snprintf(a, sizeof a, "render %s %s --frames 0:2 --color error -o %s.2.png",
             assimp_model("X/BCN_Epileptic.X"), assimp_model("X/BCN_Epileptic.X"), png);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    CHECK(strstr(err, "--reference") != NULL);
}

/* mimic joints reproduces the shipped data/human.joints.json (how it was
 * made), and every joint lies inside the body's bounding box. */
TEST(joints_placed_by_registration)
{
    ASAN_SKIP("a 14K-vertex registration: slow at -O1");
    char a[2048], js[512];
    snprintf(js, sizeof js, "%s/human.joints.json", test_tmpdir());
    snprintf(a, sizeof a, "joints %s %s -o %s --quiet", assimp_model("X/BCN_Epileptic.X"),
             assimp_model("Collada/human.zae"), js);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    mimic_skeleton mine = {0}, shipped = {0};
    mimic_up up;
    CHECK_OK(mimic_read_joints(js, &mine, &up, &e_));
    CHECK_OK(mimic_read_joints("data/human.joints.json", &shipped, &up, &e_));
    CHECK(mine.njoints == 54 && shipped.njoints == 54);
    mimic_character h;
    CHECK_OK(mimic_load(assimp_model("Collada/human.zae"), NULL, &h, &e_));
    mimic_mesh_stats st;
    CHECK_OK(mimic_mesh_stats_compute(&h.mesh, &st, &e_));
    double hh = mimic_height(h.mesh.v, h.mesh.nv, h.up), dmax = 0;
    for (int j = 0; j < mine.njoints && j < shipped.njoints; j++)
        for (int k = 0; k < 3; k++) {
            dmax = fmax(dmax, fabs(mine.joints[j].pos[k] - shipped.joints[j].pos[k]));
            CHECK(mine.joints[j].pos[k] > st.bbox_min[k] && mine.joints[j].pos[k] < st.bbox_max[k]);
        }
    CHECK(dmax < 1e-4 * hh);
    mimic_skeleton_free(&mine);
    mimic_skeleton_free(&shipped);
    mimic_character_free(&h);
}

/* eval self --json: the Table 1 keys, and a bound on BCN_Epileptic
 * (measured 0.149% / 0.164%). */
TEST(eval_self_json)
{
    ASAN_SKIP("100 frames × 15K vertices: too slow at -O1");
    char a[1024];
    snprintf(a, sizeof a, "eval self %s --json --quiet", assimp_model("X/BCN_Epileptic.X"));
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    cJSON *o = cJSON_Parse(out);
    cJSON *c = o ? cJSON_GetArrayItem(cJSON_GetObjectItem(o, "clips"), 0) : NULL;
    CHECK(c != NULL);
    if (c) {
        CHECK(cJSON_GetObjectItem(c, "frames")->valueint == 100);
        CHECK(cJSON_GetObjectItem(c, "vertices")->valueint == 2632);
        double ma = cJSON_GetObjectItem(cJSON_GetObjectItem(c, "analysis"), "mean")->valuedouble;
        double mb = cJSON_GetObjectItem(cJSON_GetObjectItem(c, "retarget"), "mean")->valuedouble;
        CHECK(ma > 0 && ma < 0.0022);
        CHECK(mb > 0 && mb < 0.0025);
        CHECK(cJSON_GetObjectItem(cJSON_GetObjectItem(c, "analysis"), "max")->valuedouble >= ma);
    }
    cJSON_Delete(o);
}

/* An unrigged mesh cannot be re-posed: --calibration apose is refused in one
 * line naming the file (the source's calibration once left the basis
 * options unset on this path). */
TEST(apose_calibration_needs_joints)
{
    char a[1024];
    const char *m = assimp_model("MD2/sydney.md2");
    snprintf(a, sizeof a, "eval self %s --calibration apose --quiet", m);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 2);
    CHECK(lines(err) == 1);
    char want[1024];
    snprintf(want, sizeof want, "mimic: %s: --calibration apose needs joints", m);
    CHECK(strncmp(err, want, strlen(want)) == 0);
    CHECK(out[0] == 0);
}

/* An unrigged target standing arms down (mrfixit posed through its rig and
 * written out): its rest is re-posed onto the source's, the IK goals that
 * hang the hands from the spine scaling by the characters' size, not by
 * their arms-down length. Against mrfixit skinned by the same clip:
 * measured 0.256% mean, calibration disagreement 0.0002° (the T-pose
 * target gives 0.197%; before: 5.8% and 168°, the chest turned round by
 * the mirrored IK goals; then 2.79%, the hands' IK goals scaled by the
 * joints' extent, which the pose shrinks, and the forearms and fingers
 * twisted by the smallest rotation onto the source's bones). */
TEST(arms_down_target)
{
    char a[2048], obj[512], js[512], dst[512], ref[512];
    const char *mrfixit = assimp_model("IQM/mrfixit.iqm"), *taunt = cube2_model("snoutx10k/taunt.md5anim.iqm");
    snprintf(obj, sizeof obj, "%s/down.obj", test_tmpdir());
    snprintf(js, sizeof js, "%s/down.json", test_tmpdir());
    snprintf(dst, sizeof dst, "%s/down.pc2", test_tmpdir());
    snprintf(ref, sizeof ref, "%s/down_ref.pc2", test_tmpdir());
    snprintf(a, sizeof a, "convert %s %s --pose 80 --quiet", mrfixit, obj);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "convert %s %s --pose 80 --quiet", mrfixit, js);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "bake %s --anim %s -o %s --quiet", mrfixit, taunt, ref);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    snprintf(a, sizeof a, "retarget %s %s --target-joints %s --anim %s -o %s --json --quiet",
             cube2_model("snoutx10k/snoutx10k.iqm"), obj, js, taunt, dst);
    CHECK(test_run_mimic(a, out, sizeof out, err, sizeof err) == 0);
    cJSON *o = cJSON_Parse(out);
    const cJSON *d = o ? cJSON_GetObjectItem(o, "calibration_pose_disagreement_deg") : NULL;
    CHECK(cJSON_IsNumber(d) && d->valuedouble < 0.01);
    cJSON_Delete(o);
    mimic_anim x = {0}, r = {0};
    CHECK_OK(mimic_read_pc2(dst, &x, &e_));
    CHECK_OK(mimic_read_pc2(ref, &r, &e_));
    CHECK(x.frames == r.frames && x.nv == r.nv && x.nv == 1861);
    if (x.frames == r.frames && x.nv == r.nv && x.frames > 0) {
        double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30}, h = 0, sum = 0;
        for (int i = 0; i < r.nv; i++)
            for (int k = 0; k < 3; k++) lo[k] = fmin(lo[k], r.pos[3 * i + k]), hi[k] = fmax(hi[k], r.pos[3 * i + k]);
        for (int k = 0; k < 3; k++) h = fmax(h, hi[k] - lo[k]);
        for (size_t i = 0; i < (size_t)x.frames * x.nv; i++)
            sum += sqrt(pow(x.pos[3 * i] - r.pos[3 * i], 2) + pow(x.pos[3 * i + 1] - r.pos[3 * i + 1], 2) +
                        pow(x.pos[3 * i + 2] - r.pos[3 * i + 2], 2));
        double mean = sum / ((double)x.frames * x.nv) / h;
        if (getenv("VERBOSE")) fprintf(stderr, "arms-down target: %.4g of the height\n", mean);
        CHECK(mean < 0.0032);
    }
    mimic_anim_free(&x);
    mimic_anim_free(&r);
}

/* The help prints the header's defaults (one table: MIMIC_DEFAULT_*). */
TEST(help_states_the_header_defaults)
{
    CHECK(test_run_mimic("retarget --help", out, sizeof out, err, sizeof err) == 0);
    char want[6][128];
    snprintf(want[0], sizeof want[0], "per character (default %d)", MIMIC_DEFAULT_SINGULARITIES);
    snprintf(want[1], sizeof want[1], "fraction of height (%g)", MIMIC_DEFAULT_OFFSET);
    snprintf(want[2], sizeof want[2], "Context Graph weights (%d, %d)", MIMIC_DEFAULT_W_SPATIAL,
             MIMIC_DEFAULT_W_VOLUME);
    snprintf(want[3], sizeof want[3], "pushed out (%d)", MIMIC_DEFAULT_W_CONTACT);
    snprintf(want[4], sizeof want[4], "besides its joints (%d)", MIMIC_DEFAULT_BONE_POINTS);
    snprintf(want[5], sizeof want[5], "(default %d)", MIMIC_DEFAULT_THREADS);
    for (int i = 0; i < 6; i++) {
        if (strstr(out, want[i])) continue;
        CHECK(strstr(out, want[i]) != NULL);
        fprintf(stderr, "  missing from retarget --help: %s\n", want[i]);
    }
}

int main(void)
{
    RUN(help_for_every_command);
    RUN(bad_input_is_one_line_and_exit_2);
    RUN(info_json_contract);
    RUN(retarget_frames_and_json);
    RUN(touching_parts_are_named);
    RUN(errors_name_the_file_at_fault);
    RUN(render_a_retarget);
    RUN(joints_placed_by_registration);
    RUN(eval_self_json);
    RUN(apose_calibration_needs_joints);
    RUN(help_states_the_header_defaults);
    RUN(arms_down_target);
    DONE("cli");
}
