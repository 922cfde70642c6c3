/* mimic_read_assimp: assimp's import, bounded in time. assimp 5.2 loops
 * forever on some malformed SMD and Collada files and crashes on others
 * (fuzz/upstream/), and a reader must neither hang nor crash its caller on a
 * bad file, so the whole read (assimp, then mimic's conversion) runs first
 * in a child process with a CPU-time limit and passes back only its result
 * and message. When the child read the file the parent reads it again
 * itself: assimp is deterministic, so that read ends too, and nothing of the
 * scene or the character has to cross between the processes (a second import
 * is the price). */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <poll.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/time.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>
#include "io/assimp_read.h"
#include "util/util.h"

/* What the child passes back. */
typedef struct verdict {
    int rc;
    char msg[sizeof ((mimic_error *)0)->msg];
} verdict;

/* The child's CPU seconds: MIMIC_IMPORT_SECONDS when it is a positive
 * number, else 30 and 1 more per MB of the file (the largest test files
 * import in well under a second). */
static double import_limit(const char *path)
{
    const char *s = getenv("MIMIC_IMPORT_SECONDS");
    if (s && *s) {
        char *end;
        double x = strtod(s, &end);
        if (!*end && x >= 0.01 && x < 1e6) return x;
    }
    struct stat st;
    double mb = stat(path, &st) == 0 ? (double)st.st_size / 1e6 : 0;
    return 30 + mb;
}

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* In the child: a crash or the CPU limit ends it by its signal (the caller's
 * or a sanitizer's handlers would report it as their own), then the read. */
static _Noreturn void child(int fd, const char *path, double limit)
{
    static const int fatal[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGPROF};
    for (size_t i = 0; i < sizeof fatal / sizeof fatal[0]; i++) signal(fatal[i], SIG_DFL);
    /* ITIMER_PROF counts the process's CPU time (fork starts it at zero). */
    double whole = floor(limit);
    struct itimerval it = {{0, 0}, {(time_t)whole, (suseconds_t)((limit - whole) * 1e6)}};
    setitimer(ITIMER_PROF, &it, NULL);
    mimic_character c;
    mimic_error e = {{0}};
    verdict v = {0};
    v.rc = (int)mimic_read_assimp_direct(path, &c, &e);
    if (v.rc) memcpy(v.msg, e.msg, sizeof v.msg);
    else mimic_character_free(&c);
    /* _exit: the parent's atexit handlers and stdio buffers are its own. */
    _exit(write(fd, &v, sizeof v) == (ssize_t)sizeof v ? 0 : 1);
}

/* The child's CPU time in clock ticks from /proc/PID/stat (utime + stime,
 * fields 14 and 15, after the command's closing parenthesis), or -1
 * where it cannot be read. */
static long child_ticks(pid_t pid)
{
    char path[64], buf[1024];
    snprintf(path, sizeof path, "/proc/%ld/stat", (long)pid);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) return -1;
    ssize_t n = read(fd, buf, sizeof buf - 1);
    close(fd);
    if (n <= 0) return -1;
    buf[n] = 0;
    const char *s = strrchr(buf, ')');
    char state;
    unsigned long user, sys;
    if (!s || sscanf(s + 1, " %c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %lu %lu", &state, &user,
                     &sys) != 3)
        return -1;
    return (long)(user + sys);
}

typedef enum { CHILD_VERDICT, CHILD_LATE, CHILD_STALLED, CHILD_ENDED } child_end;

/* Runs one child reading PATH and waits for its verdict in *v; *status: how
 * it ended when it ended without one. A child whose CPU time has not moved
 * for STALL seconds is stalled: waiting on something that never comes (a
 * pipe for a file name) or deadlocked at birth, which happens when another
 * thread held a lock of the allocator at the fork (ASan's, while a worker
 * of Embree's pool frees) — then a second child is started. */
static child_end run_child(const char *path, double limit, double stall, verdict *v, int *status,
                           mimic_error *err, mimic_result *fail)
{
    int p[2];
    if (pipe(p) != 0) {
        *fail = mimic_fail(err, MIMIC_ERR_INTERNAL, "cannot make a pipe for assimp: %s", strerror(errno));
        return CHILD_ENDED;
    }
    fcntl(p[0], F_SETFD, FD_CLOEXEC);
    fcntl(p[1], F_SETFD, FD_CLOEXEC);
    pid_t pid = fork();
    if (pid < 0) {
        int e = errno;
        close(p[0]);
        close(p[1]);
        *fail = mimic_fail(err, MIMIC_ERR_INTERNAL, "cannot start assimp's process: %s", strerror(e));
        return CHILD_ENDED;
    }
    if (pid == 0) {
        close(p[0]);
        child(p[1], path, limit);
    }
    close(p[1]);
    /* A child that waits rather than computes never meets its CPU limit: the
     * wall clock bounds it too, generously (the machine may be busy), and so
     * does its CPU time standing still. The child's exit is looked for every
     * 0.1 s besides the pipe's end: a process another thread forks meanwhile
     * holds the pipe open too. */
    size_t got = 0;
    child_end how = CHILD_ENDED;
    pid_t ended = 0;
    double deadline = now() + 10 * limit + 60, moved = now();
    long ticks = 0;
    while (got < sizeof *v) {
        double t = now(), left = deadline - t;
        if (left <= 0) {
            how = CHILD_LATE;
            break;
        }
        struct pollfd pf = {.fd = p[0], .events = POLLIN};
        int k = poll(&pf, 1, left < 0.1 ? (int)(left * 1000) + 1 : 100);
        if (k < 0 && errno != EINTR) break;
        if (k <= 0) {
            /* Its verdict, if any, was in the pipe before it ended (-1: a
             * caller that ignores SIGCHLD; the pipe tells). */
            if (ended == pid) break;
            ended = waitpid(pid, status, WNOHANG);
            if (ended == pid) continue;
            long now_ticks = child_ticks(pid);
            if (now_ticks != ticks) {
                ticks = now_ticks;
                moved = now();
            } else if (now_ticks >= 0 && now() - moved > stall) {
                how = CHILD_STALLED;
                break;
            }
            continue;
        }
        ssize_t n = read(p[0], (char *)v + got, sizeof *v - got);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) break;   /* the child ended without a verdict */
        got += (size_t)n;
    }
    close(p[0]);
    if (ended != pid) {
        if (got < sizeof *v) kill(pid, SIGKILL);
        while (waitpid(pid, status, 0) < 0 && errno == EINTR) {}
    }
    if (got == sizeof *v) return CHILD_VERDICT;
    if (how == CHILD_ENDED && WIFSIGNALED(*status) && WTERMSIG(*status) == SIGPROF) how = CHILD_LATE;
    return how;
}

mimic_result mimic_read_assimp(const char *path, mimic_character *out, mimic_error *err)
{
    memset(out, 0, sizeof *out);
    double limit = import_limit(path);
    /* Four times the CPU budget without a tick of CPU, at most 5 s. */
    double stall = fmin(5.0, 4 * limit);
    verdict v;
    int status = 0;
    mimic_result fail = MIMIC_OK;
    child_end how = CHILD_STALLED;
    for (int tries = 0; tries < 2 && how == CHILD_STALLED; tries++)
        how = run_child(path, limit, stall, &v, &status, err, &fail);
    if (fail) return fail;
    if (how == CHILD_LATE) {
        int wall = !(WIFSIGNALED(status) && WTERMSIG(status) == SIGPROF);
        return mimic_fail(err, MIMIC_ERR_INPUT,
                          "assimp did not finish reading it in %.3g s%s (a malformed file? "
                          "MIMIC_IMPORT_SECONDS sets the limit)",
                          wall ? 10 * limit + 60 : limit, wall ? "" : " of CPU time");
    }
    if (how == CHILD_STALLED)
        return mimic_fail(err, MIMIC_ERR_INPUT,
                          "assimp made no progress reading it for %.3g s, twice (not a regular "
                          "file, or a stalled file system?)", stall);
    if (how == CHILD_ENDED) {
        if (WIFSIGNALED(status))
            return mimic_fail(err, MIMIC_ERR_INPUT, "assimp crashed reading it (%s)",
                              strsignal(WTERMSIG(status)));
        return mimic_fail(err, MIMIC_ERR_INPUT, "assimp stopped reading it (exit status %d)",
                          WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    }
    if (v.rc) {
        v.msg[sizeof v.msg - 1] = 0;
        return mimic_fail(err, (mimic_result)v.rc, "%s", v.msg);
    }
    return mimic_read_assimp_direct(path, out, err);
}
