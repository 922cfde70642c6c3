/* Replays the fuzz seeds (fuzz/corpus/NAME/) and the inputs of every fuzzing
 * finding (fuzz/regressions/NAME/) through the harnesses' own entry points
 * (fuzz/fuzz_NAME.c, linked in): each must keep the reader's contract (OK
 * with a consistent result, or a clean error). The seeds are valid files, so
 * they must read OK; regressions may be refused. Runs under ASan+UBSan too. */
#include <dirent.h>
#include <sys/stat.h>
#include "check.h"
#include "fuzz.h"

typedef int (*fuzz_fn)(const uint8_t *data, size_t size);

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); exit(3); }
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc((size_t)len + 1);
    if (!b || fread(b, 1, (size_t)len, f) != (size_t)len) { perror(path); exit(3); }
    fclose(f);
    *n = (size_t)len;
    return b;
}

/* Feeds every file of dir to fn; returns how many there were (0 if the
 * folder is absent). seeds: each must read MIMIC_OK. */
static int replay_dir(const char *dir, fuzz_fn fn, int seeds)
{
    DIR *d = opendir(dir);
    if (!d) return 0;
    int n = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.') continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        size_t len;
        unsigned char *b = slurp(path, &len);
        int r = fn(b, len);
        free(b);
        if (r < 0 || (seeds && r != MIMIC_OK)) {
            fprintf(stderr, "%s: result %d\n", path, r);
            CHECK(r >= 0 && !(seeds && r != MIMIC_OK));
        }
        n++;
    }
    closedir(d);
    return n;
}

static void replay(const char *name, fuzz_fn fn)
{
    char dir[256];
    snprintf(dir, sizeof dir, "fuzz/corpus/%s", name);
    CHECK(replay_dir(dir, fn, 1) >= 2); /* every target has seeds */
    snprintf(dir, sizeof dir, "fuzz/regressions/%s", name);
    replay_dir(dir, fn, 0);
}

#define REPLAY(name) TEST(replay_##name) { replay(#name, fuzz_##name); }
REPLAY(assimp)
REPLAY(iqm)
REPLAY(iqm_anim)
REPLAY(joint_map)
REPLAY(joints)
REPLAY(md2)
REPLAY(mdd)
REPLAY(obj)
REPLAY(off)
REPLAY(pc2)
REPLAY(ply)

/* The harness's contract checks catch a broken result, not only crashes. */
TEST(harness_rejects_bad_results)
{
    mimic_mesh m = {0};
    int tri[3] = {0, 1, 5}, weld[3] = {0, 1, 2};
    double v[9] = {0};
    m.nv = 3;
    m.v = v;
    m.ntri = 1;
    m.tri = tri;
    m.nwelded = 3;
    m.weld = weld;
    CHECK(!fuzz_surface_ok(&m)); /* vertex 5 of 3 */
    tri[2] = 2;
    CHECK(fuzz_surface_ok(&m));
    mimic_error e = {{0}};
    CHECK(!fuzz_result_ok(MIMIC_ERR_INPUT, &e)); /* an error without a message */
    CHECK(!fuzz_result_ok(MIMIC_ERR_USAGE, &(mimic_error){"x"}));
}

int main(void)
{
    RUN(replay_assimp);
    RUN(replay_iqm);
    RUN(replay_iqm_anim);
    RUN(replay_joint_map);
    RUN(replay_joints);
    RUN(replay_md2);
    RUN(replay_mdd);
    RUN(replay_obj);
    RUN(replay_off);
    RUN(replay_pc2);
    RUN(replay_ply);
    RUN(harness_rejects_bad_results);
    DONE("test_fuzz_replay");
}
