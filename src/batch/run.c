/* mimic_batch_run: the jobs ordered by pair, one shard picked, finished
 * outputs skipped, the rest run by worker processes; see mimic.h. */
#include <cblas.h>
#include <errno.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "batch/job.h"
#include "util/util.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

typedef struct order_item {
    const char *key;
    int job;
} order_item;

static int cmp_order(const void *a, const void *b)
{
    const order_item *x = a, *y = b;
    int c = strcmp(x->key, y->key);
    return c ? c : x->job - y->job;
}

/* What the workers share with the calling process (MAP_SHARED). Each
 * result's status is stored last, so a non-PENDING status means the rest of
 * it is written. */
typedef struct shared {
    int next;                   /* next entry of todo[] to take */
    int current[256];           /* the todo entry each worker is on (-1: none) */
    mimic_batch_result res[];   /* one per todo entry */
} shared;

static void worker(shared *sh, int slot, const int *todo, int ntodo, const mimic_batch *b,
                   const char *cache_dir, int threads)
{
    openblas_set_num_threads(threads);
    mimic_batch_worker w = {.cache_dir = cache_dir, .threads = threads};
    for (;;) {
        int t = __atomic_fetch_add(&sh->next, 1, __ATOMIC_SEQ_CST);
        if (t >= ntodo) break;
        __atomic_store_n(&sh->current[slot], t, __ATOMIC_SEQ_CST);
        mimic_batch_result r;
        mimic_batch_job_run(&w, &b->jobs[todo[t]], &r);
        mimic_batch_status st = r.status;
        r.status = MIMIC_BATCH_PENDING;
        sh->res[t] = r;
        __atomic_store_n(&sh->res[t].status, st, __ATOMIC_SEQ_CST);
    }
    __atomic_store_n(&sh->current[slot], -1, __ATOMIC_SEQ_CST);
    mimic_batch_worker_free(&w);
}

static void log_line(FILE *log, const mimic_batch *b, const mimic_batch_job *j, const mimic_batch_result *r)
{
    if (!log) return;
    time_t t = time(NULL);
    struct tm tm;
    char when[32];
    gmtime_r(&t, &tm);
    strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
    static const char *const names[] = {"pending", "done", "skipped", "failed"};
    fprintf(log, "%s %s %s:%d %s", when, names[r->status], b->manifest, j->line, j->output);
    if (r->status == MIMIC_BATCH_DONE)
        fprintf(log, " frames=%d seconds=%.3f calibrated=%d cache_hits=%d cache_misses=%d", r->frames,
                r->seconds, r->calibrated, r->cache_hits, r->cache_misses);
    if (r->status == MIMIC_BATCH_FAILED) fprintf(log, " error=%s", r->error);
    fputc('\n', log);
    fflush(log);
}

static int make_dirs(const char *dir)
{
    char d[1024];
    snprintf(d, sizeof d, "%s", dir);
    for (char *p = d + 1;; p++) {
        if (*p && *p != '/') continue;
        char c = *p;
        *p = 0;
        if (mkdir(d, 0777) != 0 && errno != EEXIST) return 0;
        if (!c) return mimic_is_dir(dir);
        *p = c;
    }
}

int mimic_batch_cache_path(const mimic_batch *b, const char *dir, char *out, size_t n)
{
    const char *slash = strrchr(b->manifest, '/');
    int w = dir ? snprintf(out, n, "%s", dir)
                : snprintf(out, n, "%.*s%s.mimic-cache", slash ? (int)(slash - b->manifest) : 0,
                           b->manifest, slash ? "/" : "");
    return w >= 0 && (size_t)w < n && make_dirs(out);
}

mimic_result mimic_batch_run(const mimic_batch *b, const mimic_batch_options *opt,
                             mimic_batch_result *results, mimic_error *err)
{
    mimic_batch_options o = opt ? *opt : (mimic_batch_options){0};
    if (o.nshards < 0 || (o.nshards > 0 && (o.shard < 0 || o.shard >= o.nshards)))
        return mimic_fail(err, MIMIC_ERR_USAGE, "shard %d of %d does not exist", o.shard, o.nshards);
    if (o.jobs <= 0) o.jobs = 1;
    if (o.jobs > 256) return mimic_fail(err, MIMIC_ERR_USAGE, "more than 256 worker processes");
    if (o.threads <= 0) {
        long cpus = sysconf(_SC_NPROCESSORS_ONLN);
        o.threads = cpus > o.jobs ? (int)(cpus / o.jobs) : 1;
    }
    char cache[1024];
    if (!mimic_batch_cache_path(b, o.cache_dir, cache, sizeof cache))
        return mimic_fail(err, MIMIC_ERR_INPUT, "cannot create cache folder %s: %s", cache, strerror(errno));
    memset(results, 0, (size_t)b->njobs * sizeof *results);

    /* Jobs of one pair run together (a worker keeps its calibration), and a
     * shard is a contiguous run of them, so that few shards share a pair. */
    order_item *ord = mimic_calloc((size_t)b->njobs, sizeof *ord);
    int *todo = mimic_calloc((size_t)b->njobs, sizeof(int));
    int nkeys = 0;
    char *key = malloc(8192);
    for (; ord && key && nkeys < b->njobs; nkeys++) {
        if (!mimic_batch_pair_key(&b->jobs[nkeys], key, 8192)) key[0] = 0;
        ord[nkeys] = (order_item){strdup(key), nkeys};
        if (!ord[nkeys].key) break;
    }
    free(key);
    if (!ord || !todo || nkeys < b->njobs) {
        for (int i = 0; i < nkeys; i++) free((void *)ord[i].key);
        free(ord);
        free(todo);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    }
    qsort(ord, (size_t)b->njobs, sizeof *ord, cmp_order);
    int lo = 0, hi = b->njobs;
    if (o.nshards > 0) {
        lo = (int)((long long)b->njobs * o.shard / o.nshards);
        hi = (int)((long long)b->njobs * (o.shard + 1) / o.nshards);
    }
    char logpath[1100];
    snprintf(logpath, sizeof logpath, "%s/batch.log", cache);
    FILE *log = fopen(logpath, "a");
    mimic_batch_progress pr = {.total = hi - lo, .eta_s = -1};
    int ntodo = 0;
    for (int k = lo; k < hi; k++) {
        int i = ord[k].job;
        struct stat st;
        if (!o.force && stat(b->jobs[i].output, &st) == 0) {
            results[i].status = MIMIC_BATCH_SKIPPED;
            pr.skipped++;
            log_line(log, b, &b->jobs[i], &results[i]);
        } else {
            todo[ntodo++] = i;
        }
    }
    for (int i = 0; i < b->njobs; i++) free((void *)ord[i].key);
    free(ord);
    double t0 = now_s();
    mimic_result rc = MIMIC_OK;
    size_t shsize = sizeof(shared) + (size_t)(ntodo ? ntodo : 1) * sizeof(mimic_batch_result);
    shared *sh = mmap(NULL, shsize, PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
    if (sh == MAP_FAILED) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "mmap: %s", strerror(errno));
        goto out;
    }
    int nw = o.jobs < ntodo ? o.jobs : ntodo;
    pid_t pids[256];
    for (int s = 0; s < 256; s++) sh->current[s] = -1;
    fflush(NULL);   /* else children would flush the caller's buffers again */
    for (int s = 0; s < nw; s++) {
        pids[s] = fork();
        if (pids[s] == 0) {
            if (log) fclose(log);
            worker(sh, s, todo, ntodo, b, cache, o.threads);
            _exit(0);
        }
        if (pids[s] < 0) {
            rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "fork: %s", strerror(errno));
            /* Workers already started finish the work. */
            nw = s;
            break;
        }
    }
    unsigned char *seen = mimic_calloc((size_t)(ntodo ? ntodo : 1), 1);
    int alive = nw, finished = 0;
    while (seen && (alive > 0 || finished < ntodo)) {
        int status;
        /* Our workers only: the caller may have children of its own. */
        for (int s = 0; s < nw; s++) {
            if (pids[s] <= 0 || waitpid(pids[s], &status, WNOHANG) != pids[s]) continue;
            pids[s] = 0;
            alive--;
            int t = __atomic_load_n(&sh->current[s], __ATOMIC_SEQ_CST);
            if (t < 0 || __atomic_load_n(&sh->res[t].status, __ATOMIC_SEQ_CST) != MIMIC_BATCH_PENDING) continue;
            /* Its job crashed it: recorded, and the others go on. */
            mimic_batch_result *r = &sh->res[t];
            memset(r, 0, sizeof *r);
            if (WIFSIGNALED(status))
                snprintf(r->error, sizeof r->error, "%s: worker killed by signal %d (%s)", b->jobs[todo[t]].output,
                         WTERMSIG(status), strsignal(WTERMSIG(status)));
            else
                snprintf(r->error, sizeof r->error, "%s: worker exited with %d", b->jobs[todo[t]].output,
                         WEXITSTATUS(status));
            r->status = MIMIC_BATCH_FAILED;
        }
        for (int t = 0; t < ntodo; t++) {
            mimic_batch_status st = __atomic_load_n(&sh->res[t].status, __ATOMIC_SEQ_CST);
            if (seen[t] || st == MIMIC_BATCH_PENDING) continue;
            seen[t] = 1;
            finished++;
            int i = todo[t];
            results[i] = sh->res[t];
            if (st == MIMIC_BATCH_DONE) pr.done++, pr.frames += results[i].frames;
            else pr.failed++;
            log_line(log, b, &b->jobs[i], &results[i]);
        }
        if (alive == 0 && finished < ntodo) {
            /* Every worker died (or none started): the rest were never taken. */
            for (int t = 0; t < ntodo; t++) {
                if (seen[t]) continue;
                int i = todo[t];
                memset(&results[i], 0, sizeof results[i]);
                snprintf(results[i].error, sizeof results[i].error, "%s: not run: no worker left",
                         b->jobs[i].output);
                results[i].status = MIMIC_BATCH_FAILED;
                pr.failed++;
                log_line(log, b, &b->jobs[i], &results[i]);
            }
            break;
        }
        pr.elapsed_s = now_s() - t0;
        int ran = pr.done + pr.failed;
        pr.eta_s = ran ? pr.elapsed_s / ran * (ntodo - ran) : -1;
        if (o.progress) o.progress(&pr, o.user);
        if (alive > 0 || finished < ntodo) {
            struct timespec ts = {0, 200000000};
            nanosleep(&ts, NULL);
        }
    }
    if (!seen && !rc) rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    for (int s = 0; s < nw; s++)
        if (pids[s] > 0) waitpid(pids[s], NULL, 0);
    free(seen);
    munmap(sh, shsize);
    pr.elapsed_s = now_s() - t0;
    pr.eta_s = 0;
    if (o.progress) o.progress(&pr, o.user);
out:
    if (log) fclose(log);
    free(todo);
    return rc;
}
