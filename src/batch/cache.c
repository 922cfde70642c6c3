/* Calibration cache: content keys and stored automatic weights; see cache.h. */
#include "batch/cache.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util/util.h"

/* Length-prefixed, so that ("ab", "c") and ("a", "bc") differ. */
static void hash_bytes(struct sha256_ctx *h, const void *p, size_t n)
{
    unsigned char len[8];
    for (int k = 0; k < 8; k++) len[k] = (unsigned char)((uint64_t)n >> (8 * k));
    sha256_update(h, 8, len);
    sha256_update(h, n, p);
}

static mimic_result hash_file(struct sha256_ctx *h, const char *path, mimic_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return mimic_fail(err, MIMIC_ERR_INPUT, "cannot open: %s", strerror(errno));
    unsigned char buf[1 << 16];
    size_t n;
    uint64_t total = 0;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) {
        sha256_update(h, n, buf);
        total += n;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) return mimic_fail(err, MIMIC_ERR_INPUT, "read error");
    hash_bytes(h, &total, sizeof total);
    return MIMIC_OK;
}

static mimic_result hash_path(struct sha256_ctx *h, const char *path, mimic_error *err)
{
    if (!mimic_is_dir(path)) return hash_file(h, path, err);
    struct dirent **names;
    int n = scandir(path, &names, NULL, alphasort);
    if (n < 0) return mimic_fail(err, MIMIC_ERR_INPUT, "cannot list: %s", strerror(errno));
    mimic_result r = MIMIC_OK;
    for (int i = 0; i < n; i++) {
        char sub[4096];
        const char *nm = names[i]->d_name;
        if (!r && nm[0] != '.' && snprintf(sub, sizeof sub, "%s/%s", path, nm) < (int)sizeof sub &&
            !mimic_is_dir(sub)) {
            hash_bytes(h, nm, strlen(nm));
            r = hash_file(h, sub, err);
        }
        free(names[i]);
    }
    free(names);
    return r;
}

mimic_result mimic_cache_key(const char *tag, const char *const *paths, int n, char hex[65],
                             mimic_error *err)
{
    struct sha256_ctx h;
    sha256_init(&h);
    hash_bytes(&h, tag, strlen(tag));
    for (int i = 0; i < n; i++) {
        if (!paths[i] || !paths[i][0]) {
            hash_bytes(&h, "", 0);
            continue;
        }
        mimic_error e = {{0}};
        mimic_result r = hash_path(&h, paths[i], &e);
        if (r) return mimic_fail(err, r, "%s: %s", paths[i], e.msg);
    }
    unsigned char d[SHA256_DIGEST_SIZE];
    sha256_digest(&h, sizeof d, d);
    for (int k = 0; k < SHA256_DIGEST_SIZE; k++) snprintf(hex + 2 * k, 3, "%02x", d[k]);
    return MIMIC_OK;
}

mimic_result mimic_cache_weights(const char *dir, const char *key, const mimic_character *c,
                                 int threads, mimic_skin *out, int *hit, mimic_error *err)
{
    char lock[4096], entry[4096];
    *hit = 0;
    if (snprintf(lock, sizeof lock, "%s/%s.lock", dir, key) >= (int)sizeof lock ||
        snprintf(entry, sizeof entry, "%s/weights-%s.skin", dir, key) >= (int)sizeof entry)
        return mimic_fail(err, MIMIC_ERR_USAGE, "cache path too long");
    int fd = open(lock, O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) return mimic_fail(err, MIMIC_ERR_INTERNAL, "cache %s: %s", lock, strerror(errno));
    while (flock(fd, LOCK_EX) != 0)
        if (errno != EINTR) {
            close(fd);
            return mimic_fail(err, MIMIC_ERR_INTERNAL, "cache %s: cannot lock: %s", lock, strerror(errno));
        }
    mimic_error e = {{0}};
    mimic_result r = MIMIC_ERR_INPUT;
    if (access(entry, F_OK) == 0) r = mimic_skin_read(entry, c->mesh.nv, c->skel.njoints, out, &e);
    if (!r) {
        *hit = 1;
    } else {
        r = mimic_retarget_auto_weights(c, threads, out, err);
        /* A cache that cannot be written costs time, not results. */
        if (!r) mimic_skin_write(entry, out, c->skel.njoints, &e);
    }
    flock(fd, LOCK_UN);
    close(fd);
    return r;
}
