/* The calibration cache of mimic_batch_run: content keys (SHA-256) and the
 * automatic weights of unrigged sides stored under them. */
#ifndef MIMIC_BATCH_CACHE_H
#define MIMIC_BATCH_CACHE_H
#include "mimic.h"

/* SHA-256, as 64 hex digits into hex, of `tag` and then, for each of the n
 * paths (NULL or "": absent, hashed as such), its bytes (a folder: its
 * entries' names and bytes, in name order). */
mimic_result mimic_cache_key(const char *tag, const char *const *paths, int n, char hex[65],
                             mimic_error *err);

/* The automatic weights of unrigged c (mimic_retarget_auto_weights with
 * `threads`) under key in dir: read when stored (*hit = 1), else computed
 * and stored (*hit = 0). An exclusive lock on dir/KEY.lock makes concurrent
 * processes compute one entry once. A stored entry that does not fit c is
 * recomputed. */
mimic_result mimic_cache_weights(const char *dir, const char *key, const mimic_character *c,
                                 int threads, mimic_skin *out, int *hit, mimic_error *err);
#endif
