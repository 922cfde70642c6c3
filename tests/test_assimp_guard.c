/* Files on which assimp 5.2 itself loops or crashes end in a clean error,
 * from the library and from the command line (src/io/assimp_guard.c): a
 * truncated SMD and inputs the assimp fuzzer found (fuzz/upstream/assimp/).
 * The child's limit is set to 0.25 s of CPU time (MIMIC_IMPORT_SECONDS), so
 * each hang costs a quarter of a second; the checks are on the error, not on
 * time.
 * Runs build/mimic (or the ASan build's binary when MIMIC_ASAN is set). */
#include <sys/stat.h>
#include <sys/wait.h>

#include "check.h"

static const char *mimic(void) { return getenv("MIMIC_ASAN") ? "build-asan/mimic" : "build/mimic"; }

/* Writes n bytes of data to DIR/name; returns the path (static buffer). */
static const char *put(const char *name, const unsigned char *data, size_t n)
{
    static char path[512];
    snprintf(path, sizeof path, "%s/%s", test_tmpdir(), name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(data, 1, n, f) != n || fclose(f) != 0) { perror(path); exit(3); }
    return path;
}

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

/* The first 40 bytes of assimp-testmodels' SMD/triangle.smd (its "nodes"
 * block cut off): assimp 5.2's SMD reader never returns. */
static const char *truncated_smd(void)
{
    size_t n;
    unsigned char *b = slurp(assimp_model("SMD/triangle.smd"), &n);
    const char *path = put("cut.smd", b, n < 40 ? n : 40);
    free(b);
    return path;
}

TEST(truncated_smd_is_an_error)
{
    mimic_character c;
    mimic_error e = {{0}};
    mimic_result r = mimic_load(truncated_smd(), NULL, &c, &e);
    CHECK(r == MIMIC_ERR_INPUT);
    CHECK(strstr(e.msg, "assimp did not finish reading it in 0.25 s of CPU time") == e.msg);
    CHECK(c.mesh.nv == 0 && c.skel.njoints == 0);
}

/* `mimic info` prints the one standard line and exits 2, nothing on stdout. */
TEST(truncated_smd_in_the_cli)
{
    const char *path = truncated_smd();
    char cmd[2048], ef[600], out[4096] = "", err[4096] = "";
    snprintf(ef, sizeof ef, "%s/stderr.txt", test_tmpdir());
    snprintf(cmd, sizeof cmd, "%s info %s 2>%s", mimic(), path, ef);
    FILE *p = popen(cmd, "r");
    CHECK(p != NULL);
    if (!p) return;
    size_t n = fread(out, 1, sizeof out - 1, p);
    out[n] = 0;
    int st = pclose(p);
    FILE *f = fopen(ef, "r");
    n = f ? fread(err, 1, sizeof err - 1, f) : 0;
    err[n] = 0;
    if (f) fclose(f);
    CHECK(WIFEXITED(st) && WEXITSTATUS(st) == 2);
    CHECK(out[0] == 0);
    char want[1024];
    snprintf(want, sizeof want, "mimic: %s: assimp did not finish reading it", path);
    CHECK(strncmp(err, want, strlen(want)) == 0);
    CHECK(strchr(err, '\n') == err + strlen(err) - 1);   /* one line */
}

/* Inputs of the assimp harness (first byte: the extension) on which assimp
 * hung for more than 10 s: three SMD files and the Collada one. */
TEST(upstream_hangs_are_errors)
{
    static const struct { const char *file, *ext; } hangs[] = {
        {"timeout-5b7b22499e8d4aeed23e84a28a0d65f442b44333", "smd"},
        {"timeout-49734ae985b441d0a67e8671fd26af6ece24c4a2", "smd"},
        {"timeout-2c33e6f87ae044cf646b3b6e76de69b570385165", "smd"},
        {"timeout-f880d5f658ed235195817e78549588753ef77253", "dae"},
    };
    for (size_t i = 0; i < sizeof hangs / sizeof hangs[0]; i++) {
        char src[512], name[64];
        snprintf(src, sizeof src, "fuzz/upstream/assimp/%s", hangs[i].file);
        snprintf(name, sizeof name, "hang%zu.%s", i, hangs[i].ext);
        size_t n;
        unsigned char *b = slurp(src, &n);
        CHECK(n > 1);
        const char *path = put(name, b + 1, n - 1);
        free(b);
        mimic_character c;
        mimic_error e = {{0}};
        mimic_result r = mimic_read_assimp(path, &c, &e);
        if (r != MIMIC_ERR_INPUT || !strstr(e.msg, "did not finish"))
            fprintf(stderr, "%s: %d %s\n", src, r, e.msg);
        CHECK(r == MIMIC_ERR_INPUT && strstr(e.msg, "assimp did not finish reading it"));
    }
}

/* A file that reads passes the child and is read again, the same way. */
TEST(good_file_reads_through_the_child)
{
    mimic_character c;
    mimic_error e = {{0}};
    CHECK_OK(mimic_read_assimp(assimp_model("SMD/triangle.smd"), &c, &e_));
    CHECK(c.mesh.nv == 3 && c.mesh.ntri == 1);
    CHECK(c.skel.njoints == 1);
    mimic_character_free(&c);
    /* assimp's own error comes back from the child as it was. */
    const char *bad = put("bad.smd", (const unsigned char *)"version 1\n", 10);
    CHECK(mimic_read_assimp(bad, &c, &e) == MIMIC_ERR_INPUT);
    CHECK(strncmp(e.msg, "assimp: ", 8) == 0);
}

/* A child whose CPU time stands still is stalled: here it waits forever to
 * open a FIFO no one writes. It is stopped after 4 × 0.25 s without a tick,
 * a second child likewise (the second try is for a child deadlocked at its
 * fork), and the read fails instead of waiting out the wall clock's 62.5 s. */
TEST(stalled_child_is_an_error)
{
    char path[512];
    snprintf(path, sizeof path, "%s/fifo.dae", test_tmpdir());
    unlink(path);
    CHECK(mkfifo(path, 0600) == 0);
    mimic_character c;
    mimic_error e = {{0}};
    mimic_result r = mimic_read_assimp(path, &c, &e);
    CHECK(r == MIMIC_ERR_INPUT);
    CHECK(strstr(e.msg, "assimp made no progress reading it for 1 s, twice") == e.msg);
    CHECK(c.mesh.nv == 0);
    unlink(path);
}

int main(void)
{
    setenv("MIMIC_IMPORT_SECONDS", "0.25", 1);
    RUN(truncated_smd_is_an_error);
    RUN(truncated_smd_in_the_cli);
    RUN(upstream_hangs_are_errors);
    RUN(good_file_reads_through_the_child);
    RUN(stalled_child_is_an_error);
    DONE("test_assimp_guard");
}
