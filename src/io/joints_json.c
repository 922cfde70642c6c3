/* Joints file: {"up":"y"|"z","joints":[{"name":"hips","position":[x,y,z],
 * "parent":null|"name"}…]}. Positions are global (model space); joints have
 * identity rotations, so a joint's rest_local is the translation from its
 * parent's position. Joints are reordered so parents precede children
 * (otherwise in file order). */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

typedef struct jentry {
    const char *name;
    int index;      /* position in the file */
} jentry;

static int jentry_cmp(const void *a, const void *b) {
    return strcmp(((const jentry *)a)->name, ((const jentry *)b)->name);
}

static void translation(double m[16], const double t[3]) {
    mimic_mat4_identity(m);
    m[3] = t[0];
    m[7] = t[1];
    m[11] = t[2];
}

/* Parses the joints of the document into file-order arrays. */
static mimic_result parse_joints(const cJSON *arr, const char **names, double *pos,
                                 const char **parent_names, int *no_deform, mimic_error *err) {
    int i = 0;
    const cJSON *j;
    cJSON_ArrayForEach(j, arr) {
        if (!cJSON_IsObject(j)) return mimic_fail(err, MIMIC_ERR_INPUT, "joint %d is not an object", i);
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(j, "name");
        const cJSON *p = cJSON_GetObjectItemCaseSensitive(j, "position");
        const cJSON *par = cJSON_GetObjectItemCaseSensitive(j, "parent");
        if (!cJSON_IsString(nm) || !nm->valuestring || !nm->valuestring[0])
            return mimic_fail(err, MIMIC_ERR_INPUT, "joint %d has no name", i);
        if (strlen(nm->valuestring) >= MIMIC_NAME_MAX)
            return mimic_fail(err, MIMIC_ERR_INPUT, "joint %d name is longer than %d bytes", i,
                              MIMIC_NAME_MAX - 1);
        names[i] = nm->valuestring;
        if (!cJSON_IsArray(p) || cJSON_GetArraySize(p) != 3)
            return mimic_fail(err, MIMIC_ERR_INPUT, "joint '%s' position is not [x,y,z]", names[i]);
        for (int d = 0; d < 3; d++) {
            const cJSON *x = cJSON_GetArrayItem(p, d);
            if (!cJSON_IsNumber(x) || !isfinite(x->valuedouble))
                return mimic_fail(err, MIMIC_ERR_INPUT,
                                  "joint '%s' position has a non-finite or non-number value",
                                  names[i]);
            pos[3 * i + d] = x->valuedouble;
        }
        if (!par || cJSON_IsNull(par)) parent_names[i] = NULL;
        else if (cJSON_IsString(par) && par->valuestring) parent_names[i] = par->valuestring;
        else return mimic_fail(err, MIMIC_ERR_INPUT, "joint '%s' parent is not a name or null",
                               names[i]);
        const cJSON *def = cJSON_GetObjectItemCaseSensitive(j, "deform");
        if (def && !cJSON_IsBool(def))
            return mimic_fail(err, MIMIC_ERR_INPUT, "joint '%s' deform is not true or false", names[i]);
        no_deform[i] = def && cJSON_IsFalse(def);
        i++;
    }
    return MIMIC_OK;
}

mimic_result mimic_read_joints(const char *path, mimic_skeleton *out, mimic_up *up,
                               mimic_error *err) {
    memset(out, 0, sizeof *out);
    if (up) *up = MIMIC_UP_UNKNOWN;
    unsigned char *buf = NULL;
    size_t len = 0;
    mimic_result r = mimic_read_file(path, (size_t)1 << 28, 0, &buf, &len, err);
    if (r != MIMIC_OK) return r;
    cJSON *doc = cJSON_ParseWithLength((const char *)buf, len);
    free(buf);
    if (!doc) return mimic_fail(err, MIMIC_ERR_INPUT, "not valid JSON");
    const char **names = NULL, **pnames = NULL;
    double *pos = NULL;
    int *nodef = NULL;
    int *parent = NULL, *order = NULL, *state = NULL, *newidx = NULL;
    jentry *sorted = NULL;
    const cJSON *jup = cJSON_GetObjectItemCaseSensitive(doc, "up");
    const cJSON *arr = cJSON_GetObjectItemCaseSensitive(doc, "joints");
    mimic_up u = MIMIC_UP_UNKNOWN;
    if (!cJSON_IsObject(doc)) {
        r = mimic_fail(err, MIMIC_ERR_INPUT, "joints file is not a JSON object");
        goto done;
    }
    if (jup) {
        if (cJSON_IsString(jup)) u = mimic_up_parse(jup->valuestring);
        if (!u) {
            r = mimic_fail(err, MIMIC_ERR_INPUT,
                           "\"up\" must be \"x\", \"y\", \"z\", \"-x\", \"-y\" or \"-z\"");
            goto done;
        }
    }
    if (!cJSON_IsArray(arr)) {
        r = mimic_fail(err, MIMIC_ERR_INPUT, "no \"joints\" array");
        goto done;
    }
    int n = cJSON_GetArraySize(arr);
    if (n <= 0 || n > MIMIC_MAX_COUNT) {
        r = mimic_fail(err, MIMIC_ERR_INPUT, "\"joints\" has %d entries", n);
        goto done;
    }
    names = mimic_calloc((size_t)n, sizeof *names);
    pnames = mimic_calloc((size_t)n, sizeof *pnames);
    pos = mimic_calloc((size_t)n * 3, sizeof *pos);
    parent = mimic_calloc((size_t)n, sizeof *parent);
    order = mimic_calloc((size_t)n, sizeof *order);
    state = mimic_calloc((size_t)n, sizeof *state);
    newidx = mimic_calloc((size_t)n, sizeof *newidx);
    sorted = mimic_calloc((size_t)n, sizeof *sorted);
    nodef = mimic_calloc((size_t)n, sizeof *nodef);
    if (!nodef || !names || !pnames || !pos || !parent || !order || !state || !newidx || !sorted) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for joints");
        goto done;
    }
    if ((r = parse_joints(arr, names, pos, pnames, nodef, err)) != MIMIC_OK) goto done;
    for (int i = 0; i < n; i++) sorted[i] = (jentry){names[i], i};
    qsort(sorted, (size_t)n, sizeof *sorted, jentry_cmp);
    for (int i = 1; i < n; i++)
        if (!strcmp(sorted[i - 1].name, sorted[i].name)) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "joint name '%s' is used twice", sorted[i].name);
            goto done;
        }
    for (int i = 0; i < n; i++) {
        parent[i] = -1;
        if (!pnames[i]) continue;
        jentry key = {pnames[i], 0}, *hit = bsearch(&key, sorted, (size_t)n, sizeof *sorted, jentry_cmp);
        if (!hit) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "joint '%s' has unknown parent '%s'", names[i],
                           pnames[i]);
            goto done;
        }
        parent[i] = hit->index;
    }
    /* Order: each joint after its ancestors, file order otherwise. Walk up
     * from every joint through the ancestors not yet placed (state 1 marks
     * the current walk: meeting it again is a cycle), then place them
     * top-down. */
    int placed = 0;
    for (int i = 0; i < n; i++) {
        int len_walk = 0, cur = i;
        while (cur >= 0 && state[cur] == 0) {
            state[cur] = 1;
            order[placed + len_walk++] = cur;
            cur = parent[cur];
        }
        if (cur >= 0 && state[cur] == 1) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "joint '%s' is its own ancestor (a parent cycle)",
                           names[cur]);
            goto done;
        }
        for (int a = 0, b = len_walk - 1; a < b; a++, b--) {
            int t = order[placed + a];
            order[placed + a] = order[placed + b];
            order[placed + b] = t;
        }
        for (int k = 0; k < len_walk; k++) {
            state[order[placed + k]] = 2;
            newidx[order[placed + k]] = placed + k;
        }
        placed += len_walk;
    }
    out->joints = mimic_calloc((size_t)n, sizeof *out->joints);
    if (!out->joints) {
        r = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for joints");
        goto done;
    }
    out->njoints = n;
    for (int k = 0; k < n; k++) {
        int i = order[k];
        mimic_joint *j = &out->joints[k];
        mimic_set_name(j->name, names[i], strlen(names[i]));
        j->parent = parent[i] < 0 ? -1 : newidx[parent[i]];
        memcpy(j->pos, pos + 3 * i, sizeof j->pos);
        j->no_deform = nodef[i];
        double rel[3] = {j->pos[0], j->pos[1], j->pos[2]}, neg[3] = {-j->pos[0], -j->pos[1], -j->pos[2]};
        if (j->parent >= 0)
            for (int d = 0; d < 3; d++) rel[d] -= out->joints[j->parent].pos[d];
        /* Finite positions can still be an infinite distance apart (1e308
         * and -1e308). */
        if (!mimic_all_finite_d(rel, 3)) {
            r = mimic_fail(err, MIMIC_ERR_INPUT, "joint '%s' is too far from its parent to measure",
                           names[i]);
            goto done;
        }
        mimic_mat4_identity(j->pre);
        translation(j->rest_local, rel);
        translation(j->bind_global, j->pos);
        translation(j->inv_bind, neg);
    }
    if (up) *up = u;
done:
    cJSON_Delete(doc);
    free(names);
    free(pnames);
    free(pos);
    free(nodef);
    free(parent);
    free(order);
    free(state);
    free(newidx);
    free(sorted);
    if (r != MIMIC_OK) mimic_skeleton_free(out);
    return r;
}

/* A JSON string literal: quotes, backslashes and control bytes escaped. */
static void put_string(FILE *f, const char *s) {
    fputc('"', f);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\') fprintf(f, "\\%c", *p);
        else if (*p < 0x20) fprintf(f, "\\u%04x", *p);
        else fputc(*p, f);
    }
    fputc('"', f);
}

mimic_result mimic_write_joints(const char *path, const mimic_skeleton *s, mimic_up up,
                                mimic_error *err) {
    if (!s || s->njoints <= 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "no joints to write");
    for (int i = 0; i < s->njoints; i++) {
        int p = s->joints[i].parent;
        if (p < -1 || p >= s->njoints || p == i || !s->joints[i].name[0] ||
            !mimic_all_finite_d(s->joints[i].pos, 3))
            return mimic_fail(err, MIMIC_ERR_USAGE, "joint %d is invalid (parent %d, name '%s')",
                              i, p, s->joints[i].name);
    }
    mimic_atomic out;
    mimic_result r = mimic_atomic_begin(&out, path, err);
    if (r) return r;
    FILE *f = out.f;
    fputs("{\n", f);
    if (up) fprintf(f, "  \"up\": \"%s\",\n", mimic_up_name(up));
    fputs("  \"joints\": [\n", f);
    for (int i = 0; i < s->njoints; i++) {
        const mimic_joint *j = &s->joints[i];
        fputs("    {\"name\": ", f);
        put_string(f, j->name);
        fprintf(f, ", \"position\": [%.9g, %.9g, %.9g], \"parent\": ", j->pos[0], j->pos[1],
                j->pos[2]);
        if (j->parent < 0) fputs("null", f);
        else put_string(f, s->joints[j->parent].name);
        if (j->no_deform) fputs(", \"deform\": false", f);
        fputs(i + 1 < s->njoints ? "},\n" : "}\n", f);
    }
    fputs("  ]\n}\n", f);
    return mimic_atomic_end(&out, 0, err);
}
