/* Shared command-line plumbing: errors, option parsing, progress. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli/cli.h"

int cli_quiet;

int cli_report(const char *what, mimic_result r, const mimic_error *err)
{
    fprintf(stderr, "mimic: %s: %s\n", what, err && err->msg[0] ? err->msg : "failed");
    switch (r) {
    case MIMIC_OK: return 0;
    case MIMIC_ERR_USAGE: return EXIT_USAGE;
    case MIMIC_ERR_INPUT: return EXIT_INPUT;
    default: return EXIT_INTERNAL;
    }
}

int cli_usage(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fputs("mimic: ", stderr);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\n(see 'mimic %s --help')\n", cmd ? cmd : "");
    return EXIT_USAGE;
}

const char *cli_opt(int argc, char **argv, int *i, const char *name)
{
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (strncmp(a, name, n) != 0) return NULL;
    if (a[n] == '=') return a + n + 1;
    if (a[n] != 0) return NULL;
    if (*i + 1 >= argc) {
        fprintf(stderr, "mimic: option %s needs a value\n", name);
        exit(EXIT_USAGE);
    }
    return argv[++*i];
}

double cli_num(const char *opt, const char *s)
{
    char *end;
    errno = 0;
    double x = strtod(s, &end);
    if (errno || end == s || *end || x != x) {
        fprintf(stderr, "mimic: %s: '%s' is not a number\n", opt, s);
        exit(EXIT_USAGE);
    }
    return x;
}

int cli_int(const char *opt, const char *s)
{
    char *end;
    errno = 0;
    long x = strtol(s, &end, 10);
    if (errno || end == s || *end || x < -2147483647L || x > 2147483647L) {
        fprintf(stderr, "mimic: %s: '%s' is not an integer\n", opt, s);
        exit(EXIT_USAGE);
    }
    return (int)x;
}

int cli_is_help(const char *a) { return !strcmp(a, "-h") || !strcmp(a, "--help"); }

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

void cli_progress(const char *label, int done, int total)
{
    static double start, last;
    static const char *cur;
    if (cli_quiet || !isatty(2)) return;
    double t = now_s();
    if (cur != label || done == 0) {
        cur = label;
        start = t;
        last = 0;
    }
    if (done < total && t - last < 0.1) return;
    last = t;
    double el = t - start, rate = el > 0 ? done / el : 0;
    double left = rate > 0 ? (total - done) / rate : 0;
    fprintf(stderr, "\r%s: %d/%d frames, %.1f frames/s, %.0f s left   ", label, done, total, rate,
            left);
    if (done >= total) fputc('\n', stderr);
}

void cli_progress_fn(const char *label, int done, int total, void *user)
{
    (void)user;
    cli_progress(label, done, total);
}
