/* Damaged rig files: truncations and deterministic byte flips of mrfixit.iqm,
 * of an animation-only IQM and of a joints JSON must give OK or
 * MIMIC_ERR_INPUT with a message, never a crash (this also runs under ASan);
 * assimp's own invalid test models must be refused. */
#include <dirent.h>
#include <sys/stat.h>
#include "check.h"

static unsigned char *slurp(const char *path, size_t *len) {
    FILE *f = fopen(path, "rb");
    if (!f) return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = n > 0 ? malloc((size_t)n) : NULL;
    if (b && fread(b, 1, (size_t)n, f) != (size_t)n) {
        free(b);
        b = NULL;
    }
    fclose(f);
    *len = b ? (size_t)n : 0;
    return b;
}

static void spit(const char *path, const unsigned char *b, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) return;
    fwrite(b, 1, n, f);
    fclose(f);
}

/* xorshift: the same flips on every run. */
static uint32_t rng_state = 2463534242u;
static uint32_t rng(void) {
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 17;
    rng_state ^= rng_state << 5;
    return rng_state;
}

typedef enum { K_IQM, K_IQM_CLIPS, K_JSON } kind;

/* Reads `path` as `k`; counts outcomes; a failure must be INPUT with a message. */
static void read_one(const char *path, kind k, const mimic_skeleton *skel, int *ok, int *bad) {
    mimic_error e = {{0}};
    mimic_result r;
    if (k == K_IQM) {
        mimic_character c = {0};
        r = mimic_read_iqm(path, &c, &e);
        if (r == MIMIC_OK) {
            /* What was accepted is usable: skin and bake its first clip. */
            CHECK(c.mesh.nv == 0 || c.mesh.ntri > 0 || c.mesh.npoly == 0);
            if (c.nclips > 0) {
                mimic_anim a = {0};
                mimic_result rb = mimic_bake_clip(&c, &c.clips[0], 0, &a, &e);
                CHECK(rb == MIMIC_OK || rb == MIMIC_ERR_INPUT);
                mimic_anim_free(&a);
            }
        }
        mimic_character_free(&c);
    } else if (k == K_IQM_CLIPS) {
        mimic_clip *cl = NULL;
        int n = 0;
        r = mimic_load_iqm_clips(path, skel, &cl, &n, &e);
        if (r == MIMIC_OK) CHECK(n >= 1);
        for (int i = 0; i < n; i++) mimic_clip_free(&cl[i]);
        free(cl);
    } else {
        mimic_skeleton s = {0};
        mimic_up up;
        r = mimic_read_joints(path, &s, &up, &e);
        if (r == MIMIC_OK)
            for (int j = 0; j < s.njoints; j++) CHECK(s.joints[j].parent < j);
        mimic_skeleton_free(&s);
    }
    if (r == MIMIC_OK) (*ok)++;
    else {
        (*bad)++;
        CHECK(r == MIMIC_ERR_INPUT);
        CHECK(e.msg[0] != 0);
        if (r != MIMIC_ERR_INPUT) fprintf(stderr, "%s: %d %s\n", path, r, e.msg);
    }
}

/* Every `stride`-th truncation, then `flips` files with 1–4 random bytes
 * changed (half of them inside the first 256 bytes: headers and tables). */
static void fuzz_file(const char *src, kind k, const mimic_skeleton *skel, size_t stride, int flips,
                      const char *tag) {
    size_t n = 0;
    unsigned char *orig = slurp(src, &n);
    CHECK(orig != NULL);
    if (!orig) return;
    unsigned char *b = malloc(n);
    char path[512];
    snprintf(path, sizeof path, "%s/fuzz-%s", test_tmpdir(), tag);
    int ok = 0, bad = 0;
    for (size_t len = 0; len < n; len += stride) {
        spit(path, orig, len);
        read_one(path, k, skel, &ok, &bad);
    }
    int trunc_bad = bad;
    for (int i = 0; i < flips; i++) {
        memcpy(b, orig, n);
        int nb = 1 + (int)(rng() % 4);
        for (int q = 0; q < nb; q++) {
            size_t at = (i & 1) && n > 256 ? rng() % 256 : rng() % n;
            b[at] = (unsigned char)(i % 3 == 0 ? rng() : b[at] ^ (1u << (rng() % 8)));
        }
        spit(path, b, n);
        read_one(path, k, skel, &ok, &bad);
    }
    if (getenv("VERBOSE"))
        fprintf(stderr, "  %s: %zu bytes, %d truncations refused, flips: %d read, %d refused\n",
                tag, n, trunc_bad, ok, bad - trunc_bad);
    /* Every proper truncation of an IQM fails (its header states the size). */
    if (k != K_JSON) CHECK(ok <= flips);
    remove(path);
    free(orig);
    free(b);
}

TEST(fuzz_mrfixit) {
    fuzz_file(assimp_model("IQM/mrfixit.iqm"), K_IQM, NULL, 1499, 300, "mrfixit.iqm");
}

TEST(fuzz_iqm_clip) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_iqm(cube2_model("snoutx10k/snoutx10k.iqm"), &c, &e_));
    fuzz_file(cube2_model("snoutx10k/punch.md5anim.iqm"), K_IQM_CLIPS, &c.skel, 97, 300,
              "punch.md5anim.iqm");
    mimic_character_free(&c);
}

TEST(fuzz_joints_json) {
    mimic_character c = {0};
    CHECK_OK(mimic_read_iqm(assimp_model("IQM/mrfixit.iqm"), &c, &e_));
    char path[512];
    snprintf(path, sizeof path, "%s/joints.json", test_tmpdir());
    CHECK_OK(mimic_write_joints(path, &c.skel, MIMIC_UP_Z, &e_));
    fuzz_file(path, K_JSON, NULL, 61, 400, "joints.json");
    mimic_character_free(&c);
}

/* assimp-testmodels' invalid/ folder: each file is refused with a message
 * (readme.txt included: no importer claims it), except malformed2.obj, which
 * assimp genuinely reads: its empty "f" line is skipped, leaving the cube's
 * five other quads. The OFF files never reach assimp (see is_off). */
TEST(assimp_invalid_models) {
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", assimp_model("invalid"));
    DIR *d = opendir(dir);
    CHECK(d != NULL);
    if (!d) return;
    int files = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        if (de->d_name[0] == '.') continue;
        char path[2048];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        struct stat st;
        if (stat(path, &st) != 0 || !S_ISREG(st.st_mode)) continue;
        files++;
        mimic_character c = {0};
        mimic_error e = {{0}};
        mimic_result r = mimic_read_assimp(path, &c, &e);
        if (getenv("VERBOSE")) fprintf(stderr, "  invalid/%s: %d %s\n", de->d_name, r, e.msg);
        if (!strcmp(de->d_name, "malformed2.obj")) {
            CHECK(r == MIMIC_OK);
            CHECK(c.mesh.nv == 20 && c.mesh.npoly == 5 && c.mesh.ntri == 10);
        } else {
            CHECK(r == MIMIC_ERR_INPUT);
            CHECK(e.msg[0] != 0 && !strchr(e.msg, '\n'));
        }
        mimic_character_free(&c);
    }
    closedir(d);
    CHECK(files >= 15);
}

int main(void) {
    RUN(fuzz_mrfixit);
    RUN(fuzz_iqm_clip);
    RUN(fuzz_joints_json);
    RUN(assimp_invalid_models);
    DONE("test_fuzz_rigs");
}
