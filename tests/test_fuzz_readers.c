/* Robustness of the hand-written readers: every truncation length on a
 * stride and a few hundred deterministic byte flips of real files must give
 * MIMIC_OK or MIMIC_ERR_INPUT with a message, never a crash (this program
 * also runs under ASan+UBSan). Also assimp's invalid/ regression files. */
#include <dirent.h>
#include <sys/stat.h>
#include "check.h"

typedef enum { K_OBJ, K_PLY, K_OFF, K_PC2, K_MDD, K_MD2 } kind;

/* Reads path as kind; returns the result, frees what was read. */
static mimic_result read_as(kind k, const char *path, mimic_error *e) {
    mimic_mesh m = {0};
    mimic_anim a = {0};
    mimic_character c = {0};
    mimic_result r;
    switch (k) {
    case K_OBJ: r = mimic_read_obj(path, &m, e); break;
    case K_PLY: r = mimic_read_ply(path, &m, e); break;
    case K_OFF: r = mimic_read_off(path, &m, e); break;
    case K_PC2: r = mimic_read_pc2(path, &a, e); break;
    case K_MDD: r = mimic_read_mdd(path, &a, e); break;
    default: r = mimic_read_md2(path, &c, e); break;
    }
    /* A successful read is a consistent mesh. */
    if (r == MIMIC_OK && (k == K_OBJ || k == K_PLY || k == K_OFF || k == K_MD2)) {
        const mimic_mesh *mm = k == K_MD2 ? &c.mesh : &m;
        CHECK(mm->nv > 0 && mm->ntri > 0 && mm->tri && mm->weld);
    }
    mimic_mesh_free(&m);
    mimic_anim_free(&a);
    mimic_character_free(&c);
    return r;
}

static unsigned char *slurp(const char *path, size_t *n) {
    FILE *f = fopen(path, "rb");
    if (!f) { perror(path); exit(3); }
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    unsigned char *b = malloc((size_t)len + 1);
    if (fread(b, 1, (size_t)len, f) != (size_t)len) { perror(path); exit(3); }
    fclose(f);
    *n = (size_t)len;
    return b;
}

static void spit(const char *path, const unsigned char *b, size_t n) {
    FILE *f = fopen(path, "wb");
    if (!f) { perror(path); exit(3); }
    fwrite(b, 1, n, f);
    fclose(f);
}

static uint32_t lcg(uint32_t *s) {
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static int bad_results;

static void expect_sane(kind k, const char *path, const char *what, size_t arg) {
    mimic_error e = {{0}};
    mimic_result r = read_as(k, path, &e);
    int ok = r == MIMIC_OK || (r == MIMIC_ERR_INPUT && e.msg[0] && !strchr(e.msg, '\n'));
    if (!ok) {
        if (bad_results++ < 10)
            fprintf(stderr, "  %s %zu: result %d, message '%s'\n", what, arg, r, e.msg);
        CHECK(ok);
    }
}

/* Truncations (0..64, then every len/200) and 300 mutations of 1 to 4 bytes
 * from a fixed-seed LCG. The intact file must read. */
static void fuzz_file(kind k, const char *src, const char *ext, uint32_t seed) {
    size_t n;
    unsigned char *orig = slurp(src, &n);
    unsigned char *b = malloc(n + 1);
    char path[512];
    snprintf(path, sizeof path, "%s/fuzz.%s", test_tmpdir(), ext);
    mimic_error e = {{0}};
    spit(path, orig, n);
    mimic_result r0 = read_as(k, path, &e);
    if (r0 != MIMIC_OK) fprintf(stderr, "  %s: %s\n", src, e.msg);
    CHECK(r0 == MIMIC_OK);
    size_t stride = n / 200 ? n / 200 : 1;
    int truncated_ok = 0;
    for (size_t len = 0; len < n; len += len < 64 ? 1 : stride) {
        spit(path, orig, len);
        mimic_error e2 = {{0}};
        mimic_result r = read_as(k, path, &e2);
        truncated_ok += r == MIMIC_OK;
        if (!(r == MIMIC_OK || (r == MIMIC_ERR_INPUT && e2.msg[0]))) {
            fprintf(stderr, "  %s truncated to %zu: %d '%s'\n", src, len, r, e2.msg);
            CHECK(0);
        }
    }
    /* Binary caches state their size: any truncation is refused. */
    if (k == K_PC2 || k == K_MDD || k == K_MD2) CHECK(truncated_ok == 0);
    for (int t = 0; t < 300; t++) {
        memcpy(b, orig, n);
        int flips = 1 + (int)(lcg(&seed) % 4);
        for (int j = 0; j < flips; j++) {
            size_t at = lcg(&seed) % n;
            /* Half the flips hit the first 128 bytes, where headers are. */
            if (t & 1) at %= n < 128 ? n : 128;
            b[at] = (unsigned char)lcg(&seed);
        }
        spit(path, b, n);
        expect_sane(k, path, "mutation", (size_t)t);
    }
    free(orig);
    free(b);
}

static const char *tmp(const char *name) {
    static char buf[4][512];
    static int k;
    k = (k + 1) & 3;
    snprintf(buf[k], sizeof buf[k], "%s/%s", test_tmpdir(), name);
    return buf[k];
}

/* Fuzz inputs made from sydney.md2: its mesh as OBJ, ascii and binary PLY,
 * OFF; its "run" animation as PC2 and MDD. */
static mimic_character sydney;

TEST(fuzz_inputs) {
    const mimic_mesh *m = &sydney.mesh;
    CHECK_OK(mimic_write_obj(tmp("src.obj"), m, NULL, &e_));
    for (int fmt = 0; fmt < 2; fmt++) {
        FILE *f = fopen(tmp(fmt ? "src_bin.ply" : "src_ascii.ply"), "wb");
        fprintf(f, "ply\nformat %s 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                   "property float z\nelement face %d\nproperty list uchar int vertex_indices\n"
                   "end_header\n", fmt ? "binary_little_endian" : "ascii", m->nv, m->npoly);
        for (int i = 0; i < m->nv; i++) {
            float x[3] = {(float)m->v[3 * i], (float)m->v[3 * i + 1], (float)m->v[3 * i + 2]};
            if (fmt) fwrite(x, 4, 3, f);   /* the test machines are little-endian */
            else fprintf(f, "%.9g %.9g %.9g\n", x[0], x[1], x[2]);
        }
        for (int p = 0; p < m->npoly; p++) {
            unsigned char cnt = 3;
            if (fmt) {
                fwrite(&cnt, 1, 1, f);
                fwrite(m->poly_idx + m->poly_start[p], 4, 3, f);
            } else {
                const int *q = m->poly_idx + m->poly_start[p];
                fprintf(f, "3 %d %d %d\n", q[0], q[1], q[2]);
            }
        }
        fclose(f);
    }
    FILE *f = fopen(tmp("src.off"), "wb");
    fprintf(f, "OFF\n# sydney\n%d %d 0\n", m->nv, m->npoly);
    for (int i = 0; i < m->nv; i++) fprintf(f, "%.9g %.9g %.9g\n", m->v[3 * i], m->v[3 * i + 1], m->v[3 * i + 2]);
    for (int p = 0; p < m->npoly; p++) {
        const int *q = m->poly_idx + m->poly_start[p];
        fprintf(f, "3 %d %d %d\n", q[0], q[1], q[2]);
    }
    fclose(f);
    CHECK_OK(mimic_write_pc2(tmp("src.pc2"), &sydney.anims[1], &e_));
    CHECK_OK(mimic_write_mdd(tmp("src.mdd"), &sydney.anims[1], &e_));
}

TEST(fuzz_obj) { fuzz_file(K_OBJ, tmp("src.obj"), "obj", 1); }
TEST(fuzz_ply_ascii) { fuzz_file(K_PLY, tmp("src_ascii.ply"), "ply", 2); }
TEST(fuzz_ply_binary) { fuzz_file(K_PLY, tmp("src_bin.ply"), "ply", 3); }
TEST(fuzz_off) { fuzz_file(K_OFF, tmp("src.off"), "off", 4); }
TEST(fuzz_pc2) { fuzz_file(K_PC2, tmp("src.pc2"), "pc2", 5); }
TEST(fuzz_mdd) { fuzz_file(K_MDD, tmp("src.mdd"), "mdd", 6); }
TEST(fuzz_md2) { fuzz_file(K_MD2, assimp_model("MD2/sydney.md2"), "md2", 7); }
TEST(fuzz_md2_faerie) { fuzz_file(K_MD2, assimp_model("MD2/faerie.md2"), "md2", 8); }

/* Every file of assimp's invalid/ folder with one of these extensions is
 * refused with a message. */
TEST(assimp_invalid) {
    const char *dir = assimp_model("invalid");
    DIR *d = opendir(dir);
    CHECK(d != NULL);
    if (!d) return;
    static const struct { const char *ext; kind k; } exts[] = {
        {".obj", K_OBJ}, {".ply", K_PLY}, {".off", K_OFF},
        {".pc2", K_PC2}, {".mdd", K_MDD}, {".md2", K_MD2}};
    int tried = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        size_t n = strlen(e->d_name);
        for (size_t i = 0; i < sizeof exts / sizeof exts[0]; i++) {
            if (n < 4 || strcmp(e->d_name + n - 4, exts[i].ext) != 0) continue;
            char path[1024];
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            mimic_error er = {{0}};
            mimic_result r = read_as(exts[i].k, path, &er);
            if (getenv("VERBOSE")) fprintf(stderr, "  invalid/%s: %d %s\n", e->d_name, r, er.msg);
            CHECK(r == MIMIC_ERR_INPUT && er.msg[0]);
            tried++;
        }
    }
    closedir(d);
    /* empty.obj, empty.off, empty.ply, malformed.obj, malformed2.obj, OutOfMemory.off */
    CHECK(tried == 6);
}

/* A folder of OBJ frames: a coordinate an OBJ holds as a double but a frame
 * (floats) cannot is refused, naming the file, rather than cast. */
TEST(obj_dir_beyond_float) {
    const char *dir = tmp("frames");
    CHECK(mkdir(dir, 0700) == 0);
    static const char *const frames[2] = {"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
                                          "v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n"};
    for (int k = 0; k < 2; k++) {
        char path[600];
        snprintf(path, sizeof path, "%s/f%d.obj", dir, k);
        FILE *f = fopen(path, "w");
        CHECK(f && fputs(frames[k], f) >= 0 && fclose(f) == 0);
    }
    mimic_character c;
    mimic_error e = {{0}};
    CHECK(mimic_read_obj_dir(dir, &c, &e) == MIMIC_ERR_INPUT);
    CHECK(strcmp(e.msg, "f1.obj: vertex 2: coordinate 1e+39 is beyond a float's range") == 0);
}

int main(void) {
    mimic_error e = {{0}};
    if (mimic_read_md2(assimp_model("MD2/sydney.md2"), &sydney, &e) != MIMIC_OK || sydney.nanims < 2) {
        fprintf(stderr, "sydney.md2: %s\n", e.msg);
        return 1;
    }
    RUN(fuzz_inputs);
    RUN(fuzz_obj);
    RUN(fuzz_ply_ascii);
    RUN(fuzz_ply_binary);
    RUN(fuzz_off);
    RUN(fuzz_pc2);
    RUN(fuzz_mdd);
    RUN(fuzz_md2);
    RUN(fuzz_md2_faerie);
    RUN(assimp_invalid);
    RUN(obj_dir_beyond_float);
    mimic_character_free(&sydney);
    DONE("test_fuzz_readers");
}
