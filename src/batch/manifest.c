/* Batch manifests (CSV or JSON) into mimic_batch jobs; see mimic.h. */
#include <cjson/cJSON.h>
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util/util.h"

enum { COL_SOURCE, COL_CLIP, COL_ANIM, COL_TARGET, COL_OUTPUT, COL_SJOINTS, COL_TJOINTS, COL_MAP,
       COL_OPTIONS, NCOL };
static const char *const col_names[NCOL] = {"source", "clip", "anim", "target", "output",
                                            "source_joints", "target_joints", "joint_map", "options"};

static int col_find(const char *name)
{
    for (int c = 0; c < NCOL; c++)
        if (!strcmp(name, col_names[c])) return c;
    return -1;
}

static int parse_num(const char *v, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double x = strtod(v, &end);
    if (errno || end == v || *end || !(x >= lo && x <= hi)) return 0;
    *out = x;
    return 1;
}

static int parse_int(const char *v, int lo, int hi, int *out)
{
    double x;
    if (!parse_num(v, lo, hi, &x) || x != (int)x) return 0;
    *out = (int)x;
    return 1;
}

/* One "key=value" option into the job; 0 with err filled when wrong. */
static int apply_option(mimic_batch_job *j, const char *key, const char *v, mimic_error *err)
{
    mimic_retarget_options *o = &j->ro;
    int n;
    if (!strcmp(key, "method")) {
        if (!strcmp(v, "skinned")) o->method = MIMIC_METHOD_SKINNED;
        else if (!strcmp(v, "harmonic")) o->method = MIMIC_METHOD_HARMONIC;
        else goto bad;
    } else if (!strcmp(key, "refine")) {
        if (!parse_int(v, 0, 20, &n)) goto bad;
        o->refine_iterations = n ? n : -1;
    } else if (!strcmp(key, "fps")) {
        if (!parse_num(v, 1e-3, 1000, &j->fps)) goto bad;
    } else if (!strcmp(key, "frames")) {
        char *end;
        long a = strtol(v, &end, 10), b = -1;
        if (end == v || *end != ':' || a < 0 || a > 1 << 30) goto bad;
        const char *q = end + 1;
        if (*q) {
            b = strtol(q, &end, 10);
            if (*end || b <= a || b > 1 << 30) goto bad;
        }
        j->frame_a = (int)a;
        j->frame_b = (int)b;
    } else if (!strcmp(key, "up") || !strcmp(key, "target_up")) {
        mimic_up u = mimic_up_parse(v);
        if (!u) goto bad;
        *(key[0] == 'u' ? &j->up : &j->target_up) = u;
    } else if (!strcmp(key, "no_context")) {
        if (!parse_int(v, 0, 1, &o->no_context)) goto bad;
    } else if (!strcmp(key, "contact")) {
        if (!parse_int(v, 0, 1, &o->contact)) goto bad;
    } else if (!strcmp(key, "context_smooth")) {
        if (!parse_num(v, 0, 2, &o->context_smooth)) goto bad;
        if (o->context_smooth == 0) o->context_smooth = -1;   /* explicit none */
    } else if (!strcmp(key, "singularities")) {
        if (!parse_int(v, 8, 4000, &o->singularities)) goto bad;
    } else if (!strcmp(key, "offset")) {
        if (!parse_num(v, 1e-9, 0.999999, &o->offset)) goto bad;
    } else if (!strcmp(key, "svd_cutoff")) {
        if (!parse_num(v, 1e-300, 0.999999, &o->svd_cutoff)) goto bad;
    } else if (!strcmp(key, "bone_points")) {
        if (!parse_int(v, 0, 16, &n)) goto bad;
        o->bone_points = n ? n : -1;
    } else if (!strcmp(key, "calibration")) {
        if (!strcmp(v, "auto")) o->calibration = MIMIC_CALIB_AUTO;
        else if (!strcmp(v, "bind")) o->calibration = MIMIC_CALIB_BIND;
        else if (!strcmp(v, "apose")) o->calibration = MIMIC_CALIB_APOSE;
        else goto bad;
    } else if (!strcmp(key, "threads")) {
        if (!parse_int(v, 1, 256, &o->threads)) goto bad;
    } else {
        mimic_fail(err, MIMIC_ERR_INPUT, "unknown option '%s' (see mimic batch --help)", key);
        return 0;
    }
    return 1;
bad:
    mimic_fail(err, MIMIC_ERR_INPUT, "option %s: bad value '%s'", key, v);
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Parses "key=value key=value" into the job and its normalised string. */
static int parse_options(mimic_batch_job *j, const char *text, mimic_error *err)
{
    char buf[512];
    if (strlen(text) >= sizeof buf) {
        mimic_fail(err, MIMIC_ERR_INPUT, "options longer than %zu characters", sizeof buf - 1);
        return 0;
    }
    strcpy(buf, text);
    char *words[64];
    int n = 0;
    for (char *w = strtok(buf, " \t"); w; w = strtok(NULL, " \t")) {
        if (n == 64) {
            mimic_fail(err, MIMIC_ERR_INPUT, "more than 64 options");
            return 0;
        }
        words[n++] = w;
    }
    qsort(words, (size_t)n, sizeof *words, cmp_str);
    size_t k = 0;
    j->options[0] = 0;
    for (int i = 0; i < n; i++) {
        char *eq = strchr(words[i], '=');
        if (!eq || eq == words[i] || !eq[1]) {
            mimic_fail(err, MIMIC_ERR_INPUT, "option '%s' is not key=value", words[i]);
            return 0;
        }
        if (i && !strncmp(words[i], words[i - 1], (size_t)(eq - words[i]) + 1)) {
            *eq = 0;
            mimic_fail(err, MIMIC_ERR_INPUT, "option %s given twice", words[i]);
            return 0;
        }
        k += (size_t)snprintf(j->options + k, sizeof j->options - k, "%s%s", i ? " " : "", words[i]);
        *eq = 0;
        if (!apply_option(j, words[i], eq + 1, err)) return 0;
    }
    return 1;
}

/* dir + rel unless rel is absolute; 0 when too long. */
static int resolve(char *dst, size_t n, const char *dir, const char *rel)
{
    int w = rel[0] == '/' || !dir[0] ? snprintf(dst, n, "%s", rel) : snprintf(dst, n, "%s/%s", dir, rel);
    return w >= 0 && (size_t)w < n;
}

/* Fills job j from its fields (NULL or "": absent). */
static int fill_job(mimic_batch_job *j, const char *dir, const char *const f[NCOL], mimic_error *err)
{
    j->frame_b = -1;
    static const int required[] = {COL_SOURCE, COL_TARGET, COL_OUTPUT};
    for (int k = 0; k < 3; k++)
        if (!f[required[k]] || !f[required[k]][0]) {
            mimic_fail(err, MIMIC_ERR_INPUT, "no %s", col_names[required[k]]);
            return 0;
        }
    struct { int col; char *dst; size_t n; } paths[] = {
        {COL_SOURCE, j->source, sizeof j->source}, {COL_ANIM, j->anim, sizeof j->anim},
        {COL_TARGET, j->target, sizeof j->target}, {COL_OUTPUT, j->output, sizeof j->output},
        {COL_SJOINTS, j->source_joints, sizeof j->source_joints},
        {COL_TJOINTS, j->target_joints, sizeof j->target_joints},
        {COL_MAP, j->joint_map, sizeof j->joint_map}};
    for (size_t k = 0; k < sizeof paths / sizeof paths[0]; k++) {
        const char *v = f[paths[k].col];
        if (v && v[0] && !resolve(paths[k].dst, paths[k].n, dir, v)) {
            mimic_fail(err, MIMIC_ERR_INPUT, "%s path too long", col_names[paths[k].col]);
            return 0;
        }
    }
    if (f[COL_CLIP] && strlen(f[COL_CLIP]) >= sizeof j->clip) {
        mimic_fail(err, MIMIC_ERR_INPUT, "clip name longer than %d characters", MIMIC_NAME_MAX - 1);
        return 0;
    }
    if (f[COL_CLIP]) snprintf(j->clip, sizeof j->clip, "%s", f[COL_CLIP]);
    return parse_options(j, f[COL_OPTIONS] ? f[COL_OPTIONS] : "", err);
}

/* Splits one CSV line in place into fields; returns the count, -1 on a
 * broken quote. */
static int csv_split(char *s, char **fields, int max)
{
    int n = 0;
    for (;;) {
        if (n == max) return max + 1;
        char *out = s, *start = s;
        while (*s == ' ' || *s == '\t') s++;
        if (*s == '"') {
            s++;
            start = out = s;
            for (;;) {
                if (!*s) return -1;
                if (*s == '"' && s[1] == '"') *out++ = '"', s += 2;
                else if (*s == '"') break;
                else *out++ = *s++;
            }
            s++;
            while (*s == ' ' || *s == '\t') s++;
            if (*s && *s != ',') return -1;
        } else {
            start = out = s;
            while (*s && *s != ',') s++;
            out = s;
            while (out > start && (out[-1] == ' ' || out[-1] == '\t')) out--;
        }
        int last = !*s;
        *out = 0;
        fields[n++] = start;
        if (last) return n;
        s++;
    }
}

static mimic_result read_csv(char *text, const char *dir, mimic_batch *b, mimic_error *err)
{
    int cols[16], ncols = 0, line = 0, cap = 0;
    char *fields[17];
    for (char *s = text, *next; s && *s; s = next) {
        line++;
        next = strchr(s, '\n');
        if (next) *next++ = 0;
        size_t len = strlen(s);
        if (len && s[len - 1] == '\r') s[--len] = 0;
        char *t = s;
        while (isspace((unsigned char)*t)) t++;
        if (!*t || *t == '#') continue;
        int n = csv_split(s, fields, 16);
        if (n < 0) return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: unterminated quote", line);
        if (n > 16) return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: more than 16 fields", line);
        if (!ncols) {
            int seen[NCOL] = {0};
            for (int c = 0; c < n; c++) {
                cols[c] = col_find(fields[c]);
                if (cols[c] < 0)
                    return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: unknown column '%s' (the header "
                                      "names columns of source, clip, anim, target, output, "
                                      "source_joints, target_joints, joint_map, options)", line, fields[c]);
                if (seen[cols[c]]++)
                    return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: column %s twice", line, fields[c]);
            }
            if (!seen[COL_SOURCE] || !seen[COL_TARGET] || !seen[COL_OUTPUT])
                return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: the header needs columns source, "
                                  "target and output", line);
            ncols = n;
            continue;
        }
        if (n != ncols)
            return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: %d fields, the header has %d", line, n, ncols);
        const char *f[NCOL] = {0};
        for (int c = 0; c < n; c++) f[cols[c]] = fields[c];
        if (b->njobs == cap) {
            cap = cap ? 2 * cap : 64;
            mimic_batch_job *g = mimic_realloc(b->jobs, (size_t)cap, sizeof *g);
            if (!g) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
            b->jobs = g;
        }
        mimic_batch_job *j = &b->jobs[b->njobs];
        memset(j, 0, sizeof *j);
        j->line = line;
        mimic_error e = {{0}};
        if (!fill_job(j, dir, f, &e)) return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: %s", line, e.msg);
        b->njobs++;
    }
    if (!ncols) return mimic_fail(err, MIMIC_ERR_INPUT, "no header line");
    return MIMIC_OK;
}

/* A JSON option value as text ("1" for true). */
static int json_text(const cJSON *v, char *buf, size_t n)
{
    if (cJSON_IsString(v)) snprintf(buf, n, "%s", v->valuestring);
    else if (cJSON_IsBool(v)) snprintf(buf, n, "%d", cJSON_IsTrue(v));
    else if (cJSON_IsNumber(v)) snprintf(buf, n, "%.17g", v->valuedouble);
    else return 0;
    return 1;
}

static mimic_result json_job(const cJSON *o, const cJSON *defaults, const char *dir, int index,
                             mimic_batch_job *j, mimic_error *err)
{
    memset(j, 0, sizeof *j);
    j->line = index + 1;
    if (!cJSON_IsObject(o)) return mimic_fail(err, MIMIC_ERR_INPUT, "job %d: not an object", index + 1);
    char text[NCOL][1024] = {{0}};
    const char *f[NCOL] = {0};
    const cJSON *srcs[2] = {defaults, o};
    for (int s = 0; s < 2; s++) {
        const cJSON *it;
        cJSON_ArrayForEach(it, srcs[s]) {
            int c = col_find(it->string);
            if (c < 0)
                return mimic_fail(err, MIMIC_ERR_INPUT, "job %d: unknown key '%s'", index + 1, it->string);
            if (c == COL_OPTIONS && cJSON_IsObject(it)) {
                size_t k = 0;
                const cJSON *op;
                text[c][0] = 0;
                cJSON_ArrayForEach(op, it) {
                    char v[128];
                    if (!json_text(op, v, sizeof v))
                        return mimic_fail(err, MIMIC_ERR_INPUT, "job %d: option %s: not a string, "
                                          "number or boolean", index + 1, op->string);
                    int w = snprintf(text[c] + k, sizeof text[c] - k, "%s%s=%s", k ? " " : "", op->string, v);
                    if (w < 0 || (size_t)w >= sizeof text[c] - k)
                        return mimic_fail(err, MIMIC_ERR_INPUT, "job %d: options too long", index + 1);
                    k += (size_t)w;
                }
            } else if (!cJSON_IsString(it) || strlen(it->valuestring) >= sizeof text[c]) {
                return mimic_fail(err, MIMIC_ERR_INPUT, "job %d: %s: not a string (under %zu characters)",
                                  index + 1, it->string, sizeof text[c]);
            } else {
                strcpy(text[c], it->valuestring);
            }
            f[c] = text[c];
        }
    }
    mimic_error e = {{0}};
    if (!fill_job(j, dir, f, &e)) return mimic_fail(err, MIMIC_ERR_INPUT, "job %d: %s", index + 1, e.msg);
    return MIMIC_OK;
}

static mimic_result read_json(const char *text, size_t len, const char *dir, mimic_batch *b,
                              mimic_error *err)
{
    cJSON *root = cJSON_ParseWithLength(text, len);
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        int line = 1;
        for (const char *p = text; at && p < at && p < text + len; p++) line += *p == '\n';
        return mimic_fail(err, MIMIC_ERR_INPUT, "line %d: not valid JSON", line);
    }
    const cJSON *jobs = root, *defaults = NULL;
    if (cJSON_IsObject(root)) {
        jobs = cJSON_GetObjectItemCaseSensitive(root, "jobs");
        defaults = cJSON_GetObjectItemCaseSensitive(root, "defaults");
        const cJSON *it;
        cJSON_ArrayForEach(it, root)
            if (strcmp(it->string, "jobs") && strcmp(it->string, "defaults")) {
                mimic_result r = mimic_fail(err, MIMIC_ERR_INPUT, "unknown key '%s' (a manifest holds "
                                            "\"jobs\" and \"defaults\")", it->string);
                cJSON_Delete(root);
                return r;
            }
        if (defaults && !cJSON_IsObject(defaults)) {
            cJSON_Delete(root);
            return mimic_fail(err, MIMIC_ERR_INPUT, "\"defaults\" is not an object");
        }
    }
    mimic_result r = MIMIC_OK;
    if (!cJSON_IsArray(jobs)) {
        r = mimic_fail(err, MIMIC_ERR_INPUT, "no \"jobs\" array");
    } else {
        int n = cJSON_GetArraySize(jobs);
        b->jobs = mimic_calloc((size_t)n, sizeof *b->jobs);
        if (!b->jobs) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        const cJSON *it;
        cJSON_ArrayForEach(it, jobs) {
            if (r) break;
            r = json_job(it, defaults, dir, b->njobs, &b->jobs[b->njobs], err);
            if (!r) b->njobs++;
        }
    }
    cJSON_Delete(root);
    return r;
}

static int cmp_output(const void *a, const void *b)
{
    return strcmp((*(const mimic_batch_job *const *)a)->output, (*(const mimic_batch_job *const *)b)->output);
}

mimic_result mimic_batch_read(const char *manifest, mimic_batch *out, mimic_error *err)
{
    memset(out, 0, sizeof *out);
    if (strlen(manifest) >= sizeof out->manifest) return mimic_fail(err, MIMIC_ERR_USAGE, "path too long");
    strcpy(out->manifest, manifest);
    unsigned char *buf;
    size_t len;
    mimic_result r = mimic_read_file(manifest, (size_t)256 << 20, 0, &buf, &len, err);
    if (r) return r;
    char dir[1024];
    snprintf(dir, sizeof dir, "%s", manifest);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0;
    else dir[0] = 0;
    char ext[16];
    mimic_path_ext(manifest, ext, sizeof ext);
    r = !strcmp(ext, "json") ? read_json((const char *)buf, len, dir, out, err)
                             : read_csv((char *)buf, dir, out, err);
    free(buf);
    if (!r && !out->njobs) r = mimic_fail(err, MIMIC_ERR_INPUT, "no jobs");
    const mimic_batch_job **order = r ? NULL : mimic_calloc((size_t)out->njobs, sizeof *order);
    if (!r && !order) r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    if (!r) {
        /* Two jobs writing one file would race and leave one result. */
        for (int i = 0; i < out->njobs; i++) order[i] = &out->jobs[i];
        qsort(order, (size_t)out->njobs, sizeof *order, cmp_output);
        for (int i = 1; i < out->njobs && !r; i++) {
            const mimic_batch_job *a = order[i - 1], *c = order[i];
            if (!strcmp(a->output, c->output)) {
                const mimic_batch_job *late = a->line > c->line ? a : c, *early = late == a ? c : a;
                r = mimic_fail(err, MIMIC_ERR_INPUT, "%s %d: output %s is also %s %d's",
                               strcmp(ext, "json") ? "line" : "job", late->line, late->output,
                               strcmp(ext, "json") ? "line" : "job", early->line);
            }
        }
    }
    free((void *)order);
    if (r) mimic_batch_free(out);
    return r;
}

void mimic_batch_free(mimic_batch *b)
{
    free(b->jobs);
    b->jobs = NULL;
    b->njobs = 0;
}
