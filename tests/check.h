/* Minimal test harness: each tests/test_*.c is one program made of TEST()
 * functions listed in RUN(); it prints one line per failed check, one
 * "SKIP test: why" line per test that could not run, and closes with
 * "NAME: N passed, N failed, N skipped" (exit 1 on a failure, 77 when every
 * test skipped). scripts/run-tests.sh sums the programs and fails on a skip
 * unless the test runs in full in the plain build (ASAN_SKIP). */
#ifndef MIMIC_CHECK_H
#define MIMIC_CHECK_H
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <sys/wait.h>
#include "mimic.h"

static int check_failed_;   /* failures inside the current test */
static int check_skipped_;  /* the current test called SKIP or ASAN_SKIP */
static const char *check_name_;
static int check_pass_, check_fail_, check_skip_;

#define CHECK(cond) do { if (!(cond)) { check_failed_++; \
    fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); } } while (0)
#define CHECK_NEAR(a, b, tol) do { double a_ = (a), b_ = (b); \
    if (!(fabs(a_ - b_) <= (tol))) { check_failed_++; \
    fprintf(stderr, "%s:%d: %s = %.9g, expected %s = %.9g within %g\n", __FILE__, __LINE__, \
            #a, a_, #b, b_, (double)(tol)); } } while (0)
#define CHECK_OK(call) do { mimic_error e_ = {{0}}; mimic_result r_ = (call); \
    if (r_ != MIMIC_OK) { check_failed_++; \
    fprintf(stderr, "%s:%d: %s failed (%d): %s\n", __FILE__, __LINE__, #call, r_, e_.msg); } \
    } while (0)

/* A test that cannot run (a tool or data missing) says why and returns: it
 * counts as skipped, not passed. Only ASAN_SKIP's reason is one the runner
 * accepts: the test is too slow at -O1 with sanitizers, and the plain build
 * runs it in full. */
#define SKIP(why) do { check_skipped_ = 1; printf("SKIP %s: %s\n", check_name_, why); } while (0)
#define ASAN_SKIP(why) do { if (getenv("MIMIC_ASAN")) { check_skipped_ = 1; \
    printf("SKIP %s: under ASan: %s (build/tests runs it)\n", check_name_, why); return; } } while (0)

#define TEST(name) static void name(void)
#define RUN(name) do { check_failed_ = 0; check_skipped_ = 0; check_name_ = #name; name(); \
    if (check_failed_) { check_fail_++; fprintf(stderr, "FAIL %s\n", #name); } \
    else if (check_skipped_) check_skip_++; \
    else { check_pass_++; if (getenv("VERBOSE")) fprintf(stderr, "ok   %s\n", #name); } } while (0)
#define DONE(prog) do { printf("%s: %d passed, %d failed, %d skipped\n", prog, check_pass_, \
    check_fail_, check_skip_); \
    return check_fail_ ? 1 : check_skip_ && !check_pass_ ? 77 : 0; } while (0)

/* Paths of package data: assimp-testmodels and cube2-data (fetched by
 * scripts/fetch-data.sh into .cache/). */
static inline const char *assimp_model(const char *rel) {
    static char buf[4][1024]; static int k; k = (k + 1) & 3;
    const char *root = getenv("MIMIC_ASSIMP_MODELS");
    snprintf(buf[k], sizeof buf[k], "%s/%s", root ? root : "/usr/share/assimp/models", rel);
    return buf[k];
}
static inline const char *cube2_model(const char *rel) {
    static char buf[4][1024]; static int k; k = (k + 1) & 3;
    const char *root = getenv("MIMIC_CUBE2_MODELS");
    snprintf(buf[k], sizeof buf[k], "%s/%s",
             root ? root : ".cache/cube2/usr/share/games/cube2/packages/models", rel);
    return buf[k];
}
/* A fresh temporary directory for a test's outputs. */
static inline const char *test_tmpdir(void) {
    static char dir[256];
    if (!dir[0]) {
        snprintf(dir, sizeof dir, "/tmp/mimic-test-XXXXXX");
        if (!mkdtemp(dir)) { perror("mkdtemp"); exit(3); }
    }
    return dir;
}
/* The mimic binary of this build (build-asan/ under MIMIC_ASAN). */
static inline const char *test_mimic(void) { return getenv("MIMIC_ASAN") ? "build-asan/mimic" : "build/mimic"; }

/* Runs "mimic ARGS": stdout into out, stderr into err (both NUL-ended);
 * returns the exit code, -1 when it did not exit. */
static inline int test_run_mimic(const char *args, char *out, size_t nout, char *err, size_t nerr) {
    char cmd[4096], ef[512];
    snprintf(ef, sizeof ef, "%s/stderr.txt", test_tmpdir());
    snprintf(cmd, sizeof cmd, "%s %s 2>%s", test_mimic(), args, ef);
    FILE *p = popen(cmd, "r");
    if (!p) return -1;
    size_t n = fread(out, 1, nout - 1, p);
    out[n] = 0;
    while (fgetc(p) != EOF) {}
    int st = pclose(p);
    FILE *e = fopen(ef, "r");
    size_t m = e ? fread(err, 1, nerr - 1, e) : 0;
    err[m] = 0;
    if (e) fclose(e);
    return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}
#endif
