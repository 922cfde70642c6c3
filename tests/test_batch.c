/* mimic batch without Slurm: manifests (CSV, JSON, errors naming the line),
 * the weights cache (files, hits), resuming after a failure, shards, the
 * sbatch script, and the CLI's lines and exit codes. Clips of snoutx10k
 * onto an unrigged OBJ + joints copy of mrfixit, cut to a few frames. */
#include <cjson/cJSON.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include "check.h"


static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    if (!f) return;
    fputs(text, f);
    fclose(f);
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

static int same_file(const char *a, const char *b)
{
    unsigned char *x = NULL, *y = NULL;
    size_t nx = 0, ny = 0;
    FILE *f = fopen(a, "rb"), *g = fopen(b, "rb");
    int same = 0;
    if (f && g) {
        fseek(f, 0, SEEK_END);
        fseek(g, 0, SEEK_END);
        nx = (size_t)ftell(f);
        ny = (size_t)ftell(g);
        rewind(f);
        rewind(g);
        x = malloc(nx + 1);
        y = malloc(ny + 1);
        same = x && y && nx == ny && fread(x, 1, nx, f) == nx && fread(y, 1, ny, g) == ny && !memcmp(x, y, nx);
    }
    if (f) fclose(f);
    if (g) fclose(g);
    free(x);
    free(y);
    return same;
}

/* A folder DIR with mrfixit.obj + mrfixit.joints.json (the unrigged copy). */
static void make_target(const char *dir)
{
    mimic_character c = {0};
    char p[1024];
    CHECK_OK(mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &c, &e_));
    snprintf(p, sizeof p, "%s/mrfixit.obj", dir);
    CHECK_OK(mimic_write_obj(p, &c.mesh, NULL, &e_));
    snprintf(p, sizeof p, "%s/mrfixit.joints.json", dir);
    CHECK_OK(mimic_write_joints(p, &c.skel, c.up, &e_));
    mimic_character_free(&c);
}

/* p made absolute (manifest paths are relative to the manifest's folder). */
static const char *absolute(const char *p)
{
    static char buf[4][1600];
    static int k;
    k = (k + 1) & 3;
    char cwd[1024];
    if (p[0] == '/' || !getcwd(cwd, sizeof cwd)) snprintf(buf[k], sizeof buf[k], "%s", p);
    else snprintf(buf[k], sizeof buf[k], "%s/%s", cwd, p);
    return buf[k];
}

static unsigned char *read_all(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    rewind(f);
    unsigned char *b = malloc((size_t)n + 1);
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    if (b) b[n] = 0;
    fclose(f);
    *len = (size_t)n;
    return b;
}

static const char *clip_names[] = {"idle", "jump", "taunt", "pain"};

/* lib.csv in dir: the four clips (the third's anim at anim3), frames 0:4. */
static void make_manifest(const char *dir, const char *anim3)
{
    char text[8192], path[1100], rel[256];
    size_t k = (size_t)snprintf(text, sizeof text, "# a test library\nsource,anim,target,target_joints,output,options\n");
    for (int i = 0; i < 4; i++) {
        snprintf(rel, sizeof rel, "snoutx10k/%s.md5anim.iqm", clip_names[i]);
        const char *src = absolute(cube2_model("snoutx10k/snoutx10k.iqm"));
        const char *anim = i == 2 ? anim3 : absolute(cube2_model(rel));
        k += (size_t)snprintf(text + k, sizeof text - k,
                              "%s,\"%s\",mrfixit.obj,mrfixit.joints.json,out/%s.pc2,frames=0:4\n", src, anim,
                              clip_names[i]);
    }
    snprintf(path, sizeof path, "%s/lib.csv", dir);
    write_text(path, text);
}

TEST(manifest_csv_and_json)
{
    const char *d = test_tmpdir();
    char path[1024];
    snprintf(path, sizeof path, "%s/m.csv", d);
    write_text(path, "target , source,output,options,clip\n"
                     "t.obj,s.iqm,o1.pc2,method=harmonic  no_context=1,walk\n"
                     "\n# comment\n"
                     "/abs/t.obj,\"s, with comma.iqm\",o2.glb,,\n");
    mimic_batch b;
    CHECK_OK(mimic_batch_read(path, &b, &e_));
    CHECK(b.njobs == 2);
    if (b.njobs == 2) {
        char want[1100];
        snprintf(want, sizeof want, "%s/s.iqm", d);
        CHECK(!strcmp(b.jobs[0].source, want));
        CHECK(!strcmp(b.jobs[0].clip, "walk"));
        CHECK(b.jobs[0].line == 2);
        CHECK(b.jobs[0].ro.method == MIMIC_METHOD_HARMONIC && b.jobs[0].ro.no_context == 1);
        CHECK(!strcmp(b.jobs[0].options, "method=harmonic no_context=1"));
        CHECK(b.jobs[1].line == 5);
        CHECK(!strcmp(b.jobs[1].target, "/abs/t.obj"));
        snprintf(want, sizeof want, "%s/s, with comma.iqm", d);
        CHECK(!strcmp(b.jobs[1].source, want));
        CHECK(b.jobs[1].ro.method == MIMIC_METHOD_SKINNED && b.jobs[1].frame_b == -1);
    }
    mimic_batch_free(&b);

    snprintf(path, sizeof path, "%s/m.json", d);
    write_text(path, "{\"defaults\": {\"target\": \"t.obj\", \"options\": {\"refine\": 0, \"frames\": \"2:9\"}},\n"
                     " \"jobs\": [{\"source\": \"a.iqm\", \"output\": \"a.pc2\"},\n"
                     "          {\"source\": \"b.iqm\", \"output\": \"b.pc2\", \"target\": \"u.obj\"}]}");
    CHECK_OK(mimic_batch_read(path, &b, &e_));
    CHECK(b.njobs == 2);
    if (b.njobs == 2) {
        CHECK(b.jobs[0].ro.refine_iterations == -1 && b.jobs[0].frame_a == 2 && b.jobs[0].frame_b == 9);
        CHECK(strstr(b.jobs[0].target, "/t.obj") != NULL && strstr(b.jobs[1].target, "/u.obj") != NULL);
    }
    mimic_batch_free(&b);
}

TEST(manifest_errors_name_the_line)
{
    const char *d = test_tmpdir();
    char path[1024];
    static const struct { const char *text, *want; } cases[] = {
        {"source,target,output\ns.iqm,t.obj,o.pc2\ns.iqm,t.obj\n", "line 3: 2 fields, the header has 3"},
        {"source,target,output,options\ns.iqm,t.obj,o.pc2,method=fast\n", "line 2: option method: bad value 'fast'"},
        {"source,target,output,options\n\ns.iqm,t.obj,o.pc2,colour=red\n", "line 3: unknown option 'colour'"},
        {"source,target,outptu\n", "line 1: unknown column 'outptu'"},
        {"source,target,output\ns.iqm,t.obj,o.pc2\nr.iqm,t.obj,o.pc2\n", "line 3: output"},
        {"source,target,output\ns.iqm,,o.pc2\n", "line 2: no target"},
        {"source,target,output\n\"s.iqm,t.obj,o.pc2\n", "line 2: unterminated quote"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof *cases; i++) {
        snprintf(path, sizeof path, "%s/bad.csv", d);
        write_text(path, cases[i].text);
        mimic_batch b;
        mimic_error err = {{0}};
        CHECK(mimic_batch_read(path, &b, &err) == MIMIC_ERR_INPUT);
        if (!strstr(err.msg, cases[i].want)) fprintf(stderr, "case %zu: '%s'\n", i, err.msg);
        CHECK(strstr(err.msg, cases[i].want) != NULL);
    }
    snprintf(path, sizeof path, "%s/bad.json", d);
    write_text(path, "{\"jobs\": [{\"source\": \"a\", \"target\": \"b\", \"output\": \"c\"},\n"
                     "  {\"source\": \"a\", \"target\": \"b\", \"output\": \"d\", \"clip\": 3}]}");
    mimic_batch b;
    mimic_error err = {{0}};
    CHECK(mimic_batch_read(path, &b, &err) == MIMIC_ERR_INPUT);
    CHECK(strstr(err.msg, "job 2: clip") != NULL);
    write_text(path, "{\"jobs\": [\n{\"source\": \"a\",,}]}");
    CHECK(mimic_batch_read(path, &b, &err) == MIMIC_ERR_INPUT);
    CHECK(strstr(err.msg, "line 2: not valid JSON") != NULL);
}

TEST(skin_file_round_trip)
{
    int start[4] = {0, 1, 3, 4}, joint[4] = {0, 1, 2, 2};
    float w[4] = {1, 0.25f, 0.75f, 1};
    mimic_skin s = {3, start, joint, w}, r = {0};
    char path[1024];
    snprintf(path, sizeof path, "%s/w.skin", test_tmpdir());
    CHECK_OK(mimic_skin_write(path, &s, 3, &e_));
    CHECK_OK(mimic_skin_read(path, 3, 3, &r, &e_));
    CHECK(r.nv == 3 && r.start && !memcmp(r.start, start, sizeof start) && !memcmp(r.joint, joint, sizeof joint) &&
          !memcmp(r.weight, w, sizeof w));
    mimic_skin_free(&r);
    mimic_error err = {{0}};
    CHECK(mimic_skin_read(path, 3, 2, &r, &err) == MIMIC_ERR_INPUT);   /* joint 2 of 2 */
    CHECK(strstr(err.msg, "expected 3 and 2") != NULL);
    joint[3] = 7;
    CHECK_OK(mimic_skin_write(path, &s, 3, &e_));
    CHECK(mimic_skin_read(path, 3, 3, &r, &err) == MIMIC_ERR_INPUT);
    CHECK(strstr(err.msg, "corrupt") != NULL);
}

/* Counts results by status. */
static void count(const mimic_batch *b, const mimic_batch_result *r, int n[4], int *hits, int *misses)
{
    memset(n, 0, 4 * sizeof *n);
    *hits = *misses = 0;
    for (int i = 0; i < b->njobs; i++) {
        n[r[i].status]++;
        *hits += r[i].cache_hits;
        *misses += r[i].cache_misses;
    }
}

TEST(resume_after_failure_with_cache_hit)
{
    char dir[1024], path[1100], missing[1100], cache[1100];
    snprintf(dir, sizeof dir, "%s/lib", test_tmpdir());
    mkdir(dir, 0777);
    make_target(dir);
    snprintf(missing, sizeof missing, "%s/later.md5anim.iqm", dir);
    make_manifest(dir, missing);
    snprintf(path, sizeof path, "%s/lib.csv", dir);
    snprintf(cache, sizeof cache, "%s/.mimic-cache", dir);
    mimic_batch b;
    CHECK_OK(mimic_batch_read(path, &b, &e_));
    CHECK(b.njobs == 4);
    if (b.njobs != 4) return;
    mimic_batch_result res[4];
    mimic_batch_options o = {.jobs = 2, .threads = 1};
    int n[4], hits, misses;
    /* First run: the third clip's file is missing; the others are done. */
    CHECK_OK(mimic_batch_run(&b, &o, res, &e_));
    count(&b, res, n, &hits, &misses);
    CHECK(n[MIMIC_BATCH_DONE] == 3 && n[MIMIC_BATCH_FAILED] == 1);
    CHECK(res[2].status == MIMIC_BATCH_FAILED && strstr(res[2].error, missing) == res[2].error);
    CHECK(res[0].frames == 4);
    CHECK(misses == 1);   /* the target's weights, computed once by two workers */
    char out[1100], p2[1200];
    snprintf(out, sizeof out, "%s/out/taunt.pc2", dir);
    CHECK(!exists(out));
    snprintf(p2, sizeof p2, "%s/batch.log", cache);
    CHECK(exists(p2));
    /* The clip arrives: the rerun skips the finished and reads the weights. */
    size_t len;
    unsigned char *buf = read_all(cube2_model("snoutx10k/taunt.md5anim.iqm"), &len);
    CHECK(buf != NULL);
    FILE *f = fopen(missing, "wb");
    if (f && buf) fwrite(buf, 1, len, f);
    if (f) fclose(f);
    free(buf);
    CHECK_OK(mimic_batch_run(&b, &o, res, &e_));
    count(&b, res, n, &hits, &misses);
    CHECK(n[MIMIC_BATCH_SKIPPED] == 3 && n[MIMIC_BATCH_DONE] == 1);
    CHECK(res[2].status == MIMIC_BATCH_DONE && res[2].cache_hits == 1 && res[2].cache_misses == 0);
    CHECK(exists(out));
    /* The same job cold (a fresh cache): the same bytes. */
    mimic_batch_options cold = {.jobs = 1, .threads = 1, .force = 1};
    char cold_dir[1100];
    snprintf(cold_dir, sizeof cold_dir, "%s/cold-cache", dir);
    cold.cache_dir = cold_dir;
    snprintf(p2, sizeof p2, "%s/taunt-hit.pc2", dir);
    rename(out, p2);
    b.njobs = 3;   /* the first three jobs, the third the one resumed */
    CHECK_OK(mimic_batch_run(&b, &cold, res, &e_));
    CHECK(res[2].status == MIMIC_BATCH_DONE && res[2].cache_misses == 0 && res[0].cache_misses == 1);
    CHECK(res[0].calibrated == 1 && res[1].calibrated == 0 && res[2].calibrated == 0);
    CHECK(same_file(out, p2));
    b.njobs = 4;
    /* Shards: every job in exactly one (all skipped now). */
    int seen[4] = {0};
    for (int s = 0; s < 3; s++) {
        mimic_batch_options so = {.shard = s, .nshards = 3};
        CHECK_OK(mimic_batch_run(&b, &so, res, &e_));
        for (int i = 0; i < 4; i++) seen[i] += res[i].status == MIMIC_BATCH_SKIPPED;
    }
    CHECK(seen[0] == 1 && seen[1] == 1 && seen[2] == 1 && seen[3] == 1);
    mimic_batch_options bad = {.shard = 3, .nshards = 3};
    mimic_error err = {{0}};
    CHECK(mimic_batch_run(&b, &bad, res, &err) == MIMIC_ERR_USAGE);
    /* The Slurm script over the shards. */
    char script[1200];
    CHECK_OK(mimic_batch_slurm_script(&b, test_mimic(), cache, 2, "--time=5 --mem=1G", script, sizeof script, &e_));
    buf = read_all(script, &len);
    CHECK(buf != NULL);
    if (buf) {
        CHECK(strstr((char *)buf, "#SBATCH --array=0-1\n") != NULL);
        CHECK(strstr((char *)buf, "#SBATCH --time=5\n#SBATCH --mem=1G\n") != NULL);
        CHECK(strstr((char *)buf, " --shard \"$SLURM_ARRAY_TASK_ID/2\"") != NULL);
        CHECK(strstr((char *)buf, "/lib.csv'") != NULL);
        free(buf);
    }
    CHECK(mimic_batch_slurm_script(&b, test_mimic(), cache, 5, NULL, script, sizeof script, &err) == MIMIC_ERR_USAGE);
    mimic_batch_free(&b);
}


static char out[1 << 16], err[1 << 16];

TEST(cli_lines_and_exit_codes)
{
    char dir[1024], path[1100], args[2400];
    snprintf(dir, sizeof dir, "%s/cli", test_tmpdir());
    mkdir(dir, 0777);
    CHECK(test_run_mimic("batch --help", out, sizeof out, err, sizeof err) == 0);
    CHECK(strstr(out, "usage: mimic batch MANIFEST") != NULL);
    CHECK(test_run_mimic("batch", out, sizeof out, err, sizeof err) == 1);
    CHECK(test_run_mimic("batch x.csv --shard 4/4", out, sizeof out, err, sizeof err) == 1);
    snprintf(path, sizeof path, "%s/bad.csv", dir);
    write_text(path, "source,target,output,options\ns.iqm,t.obj,o.pc2,refine=x\n");
    snprintf(args, sizeof args, "batch %s", path);
    CHECK(test_run_mimic(args, out, sizeof out, err, sizeof err) == 2);
    char want[2400];
    snprintf(want, sizeof want, "mimic: %s: line 2: option refine: bad value 'x'\n", path);
    CHECK(!strcmp(err, want));
    CHECK(!exists("o.pc2"));
    /* A job that fails: one line naming the manifest, line and file; exit 2. */
    make_target(dir);
    char text[8192];
    snprintf(text, sizeof text, "source,anim,target,target_joints,output,joint_map,options\n"
             "%s,%s/nope.iqm,mrfixit.obj,mrfixit.joints.json,o.pc2,,frames=0:2\n"
             "%s,%s,mrfixit.obj,mrfixit.joints.json,o2.pc2,,frames=0:2\n"
             "%s,%s,mrfixit.obj,mrfixit.joints.json,o3.pc2,map.json,frames=0:2\n",
             absolute(cube2_model("snoutx10k/snoutx10k.iqm")), dir,
             absolute(cube2_model("snoutx10k/snoutx10k.iqm")), absolute(cube2_model("snoutx10k/idle.md5anim.iqm")),
             absolute(cube2_model("snoutx10k/snoutx10k.iqm")), absolute(cube2_model("snoutx10k/idle.md5anim.iqm")));
    snprintf(path, sizeof path, "%s/map.json", dir);
    write_text(path, "[\"not\", \"a map\"]");
    snprintf(path, sizeof path, "%s/one.csv", dir);
    write_text(path, text);
    snprintf(args, sizeof args, "batch %s --json --quiet", path);
    CHECK(test_run_mimic(args, out, sizeof out, err, sizeof err) == 2);
    snprintf(want, sizeof want, "mimic: %s: line 2: %s/nope.iqm: ", path, dir);
    CHECK(strncmp(err, want, strlen(want)) == 0);
    cJSON *o = cJSON_Parse(out);
    CHECK(o != NULL);
    if (o) {
        CHECK(cJSON_GetObjectItem(o, "done")->valuedouble == 1);
        CHECK(cJSON_GetObjectItem(o, "failed")->valuedouble == 2);
        CHECK(cJSON_GetObjectItem(o, "cache_misses")->valuedouble == 1);
        cJSON_Delete(o);
    }
    snprintf(path, sizeof path, "%s/o2.pc2", dir);
    CHECK(exists(path));
    snprintf(want, sizeof want, "mimic: %s/one.csv: line 4: %s/map.json: not a JSON object", dir, dir);
    CHECK(strstr(err, want) != NULL);
}

int main(void)
{
    RUN(manifest_csv_and_json);
    RUN(manifest_errors_name_the_line);
    RUN(skin_file_round_trip);
    RUN(resume_after_failure_with_cache_hit);
    RUN(cli_lines_and_exit_codes);
    DONE("test_batch");
}
