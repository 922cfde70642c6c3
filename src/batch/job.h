/* One batch job inside a worker process: loading, calibration (kept for the
 * next job of the same pair, its costly part from the cache), retargeting,
 * writing. */
#ifndef MIMIC_BATCH_JOB_H
#define MIMIC_BATCH_JOB_H
#include "mimic.h"

typedef struct mimic_batch_worker {
    const char *cache_dir;
    int threads;                /* unless the job's options say */
    char pair[8192];            /* pair key of what is loaded ("" none) */
    mimic_character src, tgt;   /* as loaded (src with its rig, to bake clips) */
    mimic_character src_cal;    /* the source with its joints file (when one) */
    mimic_skin weights[2];      /* cached automatic weights of unrigged sides */
    int hits, misses;           /* the cache's answers for the pair */
    double weights_s;           /* seconds getting them (computed or read) */
    mimic_retarget *rt;         /* kept when no clip changes the calibration */
    char **map;                 /* the joint map's names, 2 per pair */
    int map_pairs;
} mimic_batch_worker;

/* The identity of a job's calibration: its inputs and options, not its
 * motion. Returns 0 when it does not fit n bytes. */
int mimic_batch_pair_key(const mimic_batch_job *j, char *key, size_t n);

/* Runs job j (its output known not to exist, or to be replaced) into *res. */
void mimic_batch_job_run(mimic_batch_worker *w, const mimic_batch_job *j, mimic_batch_result *res);

void mimic_batch_worker_free(mimic_batch_worker *w);

/* The cache folder of b into out: dir, or .mimic-cache beside the manifest
 * when dir is NULL; created (with its parents). 0 when it cannot be. */
int mimic_batch_cache_path(const mimic_batch *b, const char *dir, char *out, size_t n);
#endif
