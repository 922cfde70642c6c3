/* The library's pipeline entry points: the motion loader, the whole-clip
 * retarget, the same-rig reference and the evaluation drivers, against
 * known values, frame-by-frame results and the CLI's own output. */
#include <cjson/cJSON.h>

#include "check.h"

static const char *mimic_bin(void) { return getenv("MIMIC_ASAN") ? "build-asan/mimic" : "build/mimic"; }

static char *run_json(const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s 2>/dev/null", mimic_bin(), args);
    FILE *p = popen(cmd, "r");
    if (!p) return NULL;
    size_t cap = 1 << 16, n = 0;
    char *buf = malloc(cap);
    size_t got;
    while (buf && (got = fread(buf + n, 1, cap - n - 1, p)) > 0) {
        n += got;
        if (n + 1 == cap) buf = realloc(buf, cap *= 2);
    }
    if (pclose(p) != 0 || !buf) {
        free(buf);
        return NULL;
    }
    buf[n] = 0;
    return buf;
}

static double num(const cJSON *o, const char *path)
{
    char key[128];
    snprintf(key, sizeof key, "%s", path);
    const cJSON *v = o;
    for (char *k = strtok(key, "."); k && v; k = strtok(NULL, "."))
        v = cJSON_GetObjectItemCaseSensitive(v, k);
    return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

/* cJSON prints 15 digits where they read back within an ulp or two. */
#define CHECK_SAME(a, b) CHECK_NEAR(a, b, 4e-16 * fabs(b))

static int load(const char *path, double fps, mimic_character *c)
{
    mimic_load_options lo = {.fps = fps};
    mimic_error e = {{0}};
    mimic_result r = mimic_load(path, &lo, c, &e);
    if (r) fprintf(stderr, "%s: %s\n", path, e.msg);
    return r == MIMIC_OK;
}

/* A clip of an animation file at its own rate and at another; the faults
 * named by side; the rest frame of a static mesh. */
TEST(motion_loader)
{
    mimic_character c;
    if (!load(assimp_model("IQM/mrfixit.iqm"), 24, &c)) { CHECK(0); return; }
    mimic_motion_options mo = {.anim = cube2_model("snoutx10k/punch.md5anim.iqm"), .fps = 24};
    mimic_anim a;
    mimic_clip clip;
    mimic_error e = {{0}};
    CHECK(mimic_motion_load(&c, &mo, &a, &clip, &e) == MIMIC_OK);
    CHECK(a.frames == 26 && a.nv == c.mesh.nv && a.fps == 24 && !strcmp(a.name, "punch"));
    CHECK(clip.frames == 26 && clip.fps == 24 && clip.ntracks > 0 && !strcmp(clip.name, "punch"));
    /* the clip baked again gives the motion exactly */
    mimic_anim b;
    CHECK(mimic_bake_clip(&c, &clip, 0, &b, &e) == MIMIC_OK);
    CHECK(b.frames == a.frames && !memcmp(a.pos, b.pos, (size_t)a.frames * 3 * a.nv * sizeof(float)));
    mimic_anim_free(&b);
    mimic_anim_free(&a);
    mimic_clip_free(&clip);
    mo.fps = 0;   /* the file's own rate: 24 frames a second over 1.04 s */
    CHECK(mimic_motion_load(&c, &mo, &a, NULL, &e) == MIMIC_OK);
    CHECK(a.frames == 26 && a.fps == 24);
    mimic_anim_free(&a);
    mo.clip = "nope";
    e.side = -1;
    CHECK(mimic_motion_load(&c, &mo, &a, &clip, &e) == MIMIC_ERR_INPUT);
    CHECK(e.side == 1 && strstr(e.msg, "nope") && !a.pos && !clip.tracks);
    mimic_motion_options own = {.clip = "nope"};
    CHECK(mimic_motion_load(&c, &own, &a, NULL, &e) == MIMIC_ERR_INPUT);
    CHECK(e.side == 0 && strstr(e.msg, "it has: idle"));
    own.clip = NULL;   /* its own first clip */
    CHECK(mimic_motion_load(&c, &own, &a, &clip, &e) == MIMIC_OK);
    CHECK(!strcmp(a.name, "idle") && clip.frames == a.frames && a.frames > 2 && a.fps == 24);
    mimic_anim_free(&a);
    mimic_clip_free(&clip);
    /* clips added from a file, at the rate asked */
    int before = c.nclips;
    CHECK(mimic_character_add_clips(&c, cube2_model("snoutx10k/pain.md5anim.iqm"), 20, &e) == MIMIC_OK);
    CHECK(c.nclips == before + 1 && c.clips[before].fps == 20 && c.clips[before].frames == 17);
    CHECK(mimic_character_add_clips(&c, assimp_model("MD2/sydney.md2"), 20, &e) != MIMIC_OK);
    CHECK(c.nclips == before + 1);
    mimic_character_free(&c);

    if (!load(assimp_model("OBJ/box.obj"), 0, &c)) { CHECK(0); return; }
    CHECK(mimic_motion_load(&c, NULL, &a, &clip, &e) == MIMIC_OK);
    CHECK(a.frames == 1 && a.fps == 30 && !strcmp(a.name, "rest") && clip.frames == 0);
    CHECK(a.pos[0] == (float)c.mesh.v[0] && a.pos[3 * c.mesh.nv - 1] == (float)c.mesh.v[3 * c.mesh.nv - 1]);
    mimic_anim_free(&a);
    mimic_character_free(&c);
}

/* mimic_retarget_anim in batches of 16 against frame by frame, and both
 * against mimic_retarget_frame itself. */
TEST(whole_clip_retarget)
{
    mimic_character s, t;
    if (!load(cube2_model("snoutx10k/snoutx10k.iqm"), 0, &s)) { CHECK(0); return; }
    if (!load(assimp_model("IQM/mrfixit.iqm"), 0, &t)) { CHECK(0); mimic_character_free(&s); return; }
    mimic_motion_options mo = {.anim = cube2_model("snoutx10k/punch.md5anim.iqm")};
    mimic_anim a, batched = {0}, single = {0};
    mimic_error e = {{0}};
    CHECK(mimic_motion_load(&s, &mo, &a, NULL, &e) == MIMIC_OK);
    a.frames = 20;   /* over one batch of 16 and into the next */
    mimic_retarget_options ro = {.method = MIMIC_METHOD_HARMONIC, .no_context = 1};
    mimic_retarget *rt = NULL;
    CHECK(mimic_retarget_create(&rt, &s, &t, &ro, &e) == MIMIC_OK);
    if (!rt) goto out;
    CHECK(mimic_retarget_anim(rt, &a, 0, NULL, NULL, &batched, &e) == MIMIC_OK);
    CHECK(mimic_retarget_anim(rt, &a, 1, NULL, NULL, &single, &e) == MIMIC_OK);
    CHECK(batched.frames == 20 && batched.nv == t.mesh.nv && batched.fps == a.fps);
    CHECK(!strcmp(batched.name, "punch"));
    double h = mimic_height(t.mesh.v, t.mesh.nv, t.up), worst = 0;
    size_t n = (size_t)20 * 3 * t.mesh.nv;
    for (size_t i = 0; batched.pos && single.pos && i < n; i++) {
        double d = fabs(batched.pos[i] - single.pos[i]) / h;
        if (d > worst) worst = d;
    }
    CHECK(worst < 1e-6);
    /* frame by frame is mimic_retarget_frame's own answer, bit for bit */
    float *one = calloc(3 * (size_t)t.mesh.nv, sizeof(float));
    CHECK(mimic_retarget_frame(rt, a.pos + (size_t)7 * 3 * a.nv, one, NULL, &e) == MIMIC_OK);
    CHECK(single.pos && !memcmp(one, single.pos + (size_t)7 * 3 * t.mesh.nv, 3 * (size_t)t.mesh.nv * sizeof(float)));
    free(one);
    /* a motion of another mesh is refused */
    mimic_anim wrong = a, none;
    wrong.nv = t.mesh.nv;
    CHECK(mimic_retarget_anim(rt, &wrong, 0, NULL, NULL, &none, &e) == MIMIC_ERR_USAGE && !none.pos);
out:
    mimic_retarget_destroy(rt);
    mimic_anim_free(&batched);
    mimic_anim_free(&single);
    mimic_anim_free(&a);
    mimic_character_free(&s);
    mimic_character_free(&t);
}

/* A character on its own rig: the reference is its baked clip, from any
 * first frame; another rig has none. */
TEST(same_rig_reference)
{
    mimic_character c, o;
    if (!load(assimp_model("IQM/mrfixit.iqm"), 0, &c)) { CHECK(0); return; }
    if (!load(assimp_model("X/BCN_Epileptic.X"), 0, &o)) { CHECK(0); mimic_character_free(&c); return; }
    mimic_motion_options mo = {.anim = cube2_model("snoutx10k/punch.md5anim.iqm")};
    mimic_anim a, ref;
    mimic_clip clip;
    mimic_error e = {{0}};
    CHECK(mimic_motion_load(&c, &mo, &a, &clip, &e) == MIMIC_OK);
    CHECK(mimic_same_rig(&c, &c) && !mimic_same_rig(&c, &o));
    CHECK(mimic_reference_anim(&c, &c, &clip, a.fps, 3, 10, &ref, &e) == MIMIC_OK);
    size_t fs = 3 * (size_t)a.nv;
    CHECK(ref.frames == 10 && ref.nv == a.nv && ref.pos && !memcmp(ref.pos, a.pos + 3 * fs, 10 * fs * sizeof(float)));
    mimic_anim_free(&ref);
    CHECK(mimic_reference_anim(&c, &o, &clip, a.fps, 0, 2, &ref, &e) == MIMIC_ERR_INPUT && !ref.pos);
    mimic_anim_free(&a);
    mimic_clip_free(&clip);
    mimic_character_free(&c);
    mimic_character_free(&o);
}

/* mimic_eval_self gives what `mimic eval self --json` prints, and the
 * measured values: mrfixit's pain at 20 fps, 17 frames, harmonic method
 * without the Context Graph, analysis error 0.281% of the height. */
TEST(eval_self_driver)
{
    mimic_character c;
    if (!load(assimp_model("IQM/mrfixit.iqm"), 20, &c)) { CHECK(0); return; }
    mimic_error e = {{0}};
    CHECK(mimic_character_add_clips(&c, cube2_model("snoutx10k/pain.md5anim.iqm"), 20, &e) == MIMIC_OK);
    mimic_retarget_options ro = {.method = MIMIC_METHOD_HARMONIC, .no_context = 1};
    mimic_self_eval ev;
    CHECK(mimic_eval_self(&c, "pain", &ro, NULL, NULL, &ev, &e) == MIMIC_OK);
    CHECK(ev.nclips == 1 && ev.joints_used > 4 && ev.singularities == 384);
    if (ev.nclips == 1) {
        const mimic_self_eval_clip *k = &ev.clips[0];
        CHECK(!strcmp(k->name, "pain") && k->frames == 17 && k->vertices == c.mesh.nwelded && k->has_retarget);
        CHECK_NEAR(k->analysis.mean, 0.00281, 0.00002);
        CHECK_NEAR(k->analysis.max, 0.04457, 0.00002);
        char args[2048];
        snprintf(args, sizeof args, "eval self %s --anim %s --clip pain --fps 20 --method harmonic "
                 "--no-context --json --quiet", assimp_model("IQM/mrfixit.iqm"),
                 cube2_model("snoutx10k/pain.md5anim.iqm"));
        char *txt = run_json(args);
        cJSON *j = txt ? cJSON_Parse(txt) : NULL;
        CHECK(j != NULL);
        cJSON *c0 = j ? cJSON_GetArrayItem(cJSON_GetObjectItem(j, "clips"), 0) : NULL;
        CHECK(c0 != NULL);
        if (c0) {
            CHECK(num(c0, "frames") == k->frames);
            CHECK_SAME(num(c0, "analysis.mean"), k->analysis.mean);
            CHECK_SAME(num(c0, "analysis.std"), k->analysis.std);
            CHECK_SAME(num(c0, "retarget.mean"), k->retarget.mean);
            CHECK_SAME(num(c0, "retarget.max"), k->retarget.max);
            CHECK_SAME(num(j, "height"), ev.height);
        }
        cJSON_Delete(j);
        free(txt);
    }
    mimic_self_eval_free(&ev);
    mimic_character_free(&c);
}

/* mimic_eval_retarget on one rig (snoutx10k onto mrfixit, punch frames
 * 0..5): what `mimic eval retarget --json` prints, and the skinned method's
 * reference error: the source's rig transforms on the target's own weights
 * are the exact answer up to float rounding (7.7e-7 of the height; fitted
 * to snoutx10k's vertices they missed the toes and ears it does not
 * weight, 1.7e-4). */
TEST(eval_retarget_driver)
{
    mimic_character s, t;
    if (!load(cube2_model("snoutx10k/snoutx10k.iqm"), 0, &s)) { CHECK(0); return; }
    if (!load(assimp_model("IQM/mrfixit.iqm"), 0, &t)) { CHECK(0); mimic_character_free(&s); return; }
    mimic_motion_options mo = {.anim = cube2_model("snoutx10k/punch.md5anim.iqm")};
    mimic_anim a;
    mimic_clip clip;
    mimic_error e = {{0}};
    CHECK(mimic_motion_load(&s, &mo, &a, &clip, &e) == MIMIC_OK);
    a.frames = 6;
    mimic_eval_retarget_options eo = {.methods = 1u << MIMIC_EVAL_MIMIC | 1u << MIMIC_EVAL_LBS};
    mimic_eval_retarget_report rep;
    CHECK(mimic_eval_retarget(&s, &t, &a, &clip, &eo, &rep, &e) == MIMIC_OK);
    CHECK(rep.frames == 6 && rep.reference && rep.ran[MIMIC_EVAL_MIMIC] && rep.ran[MIMIC_EVAL_LBS]);
    CHECK(!rep.ran[MIMIC_EVAL_HARMONIC] && !rep.ran[MIMIC_EVAL_NO_CONTEXT]);
    CHECK(rep.target_vertices == t.mesh.nwelded && rep.source_vertices == s.mesh.nwelded);
    const mimic_eval_measures *m = &rep.methods[MIMIC_EVAL_MIMIC];
    CHECK(m->has_reference);
    CHECK(m->reference_error >= 0 && m->reference_error < 2e-6);
    CHECK_NEAR(rep.methods[MIMIC_EVAL_LBS].reference_error, 0.00239, 0.0003);
    char args[2048];
    snprintf(args, sizeof args, "eval retarget %s %s --anim %s --frames 0:6 --methods mimic,lbs --json --quiet",
             cube2_model("snoutx10k/snoutx10k.iqm"), assimp_model("IQM/mrfixit.iqm"),
             cube2_model("snoutx10k/punch.md5anim.iqm"));
    char *txt = run_json(args);
    cJSON *j = txt ? cJSON_Parse(txt) : NULL;
    CHECK(j != NULL);
    if (j) {
        CHECK_SAME(num(j, "source.penetration_mean"), rep.source_penetration_mean);
        CHECK_SAME(num(j, "methods.mimic.reference_error"), m->reference_error);
        CHECK_SAME(num(j, "methods.mimic.contact_f1"), m->contact_f1);
        CHECK_SAME(num(j, "methods.lbs.bone_length_dev"), rep.methods[MIMIC_EVAL_LBS].bone_length_dev);
    }
    cJSON_Delete(j);
    free(txt);
    mimic_eval_retarget_report_free(&rep);
    /* a target without joints is the target's fault */
    mimic_character bare = {0};
    CHECK(mimic_mesh_copy(&bare.mesh, &t.mesh, &e) == MIMIC_OK);
    e.side = -1;
    CHECK(mimic_eval_retarget(&s, &bare, &a, &clip, &eo, &rep, &e) == MIMIC_ERR_INPUT && e.side == 1);
    mimic_character_free(&bare);
    mimic_anim_free(&a);
    mimic_clip_free(&clip);
    mimic_character_free(&s);
    mimic_character_free(&t);
}

int main(void)
{
    RUN(motion_loader);
    RUN(whole_clip_retarget);
    RUN(same_rig_reference);
    RUN(eval_self_driver);
    RUN(eval_retarget_driver);
    DONE("test_pipeline");
}
