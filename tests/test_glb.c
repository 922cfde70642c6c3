/* GLB writer: reads back what mimic_write_glb wrote (a small reader below),
 * decodes base + Σ w·targets at every frame and compares with the input
 * animation; runs the Khronos glTF validator (through gltf-transform, when
 * node_modules is installed) on every file. */
#include <cjson/cJSON.h>
#include <float.h>
#include <sys/stat.h>
#include "check.h"
#include "util/util.h"

/* ------------------------------------------------------------ GLB reader */

typedef struct glb {
    cJSON *json;
    unsigned char *bin;
    size_t binlen, filesize;
} glb;

static void glb_free(glb *g)
{
    cJSON_Delete(g->json);
    free(g->bin);
    memset(g, 0, sizeof *g);
}

/* Reads path, checking the container layout (header, chunk types,
 * 4-byte alignment, space/zero padding). 0 on any violation. */
static int glb_read(const char *path, glb *g)
{
    memset(g, 0, sizeof *g);
    unsigned char *b;
    size_t n;
    mimic_error e;
    if (mimic_read_file(path, (size_t)1 << 31, 0, &b, &n, &e) != MIMIC_OK) return 0;
    int ok = n >= 20 && mimic_le32(b) == 0x46546C67u && mimic_le32(b + 4) == 2 &&
             mimic_le32(b + 8) == n && mimic_le32(b + 16) == 0x4E4F534Au;
    size_t jlen = ok ? mimic_le32(b + 12) : 0;
    ok = ok && jlen % 4 == 0 && 20 + jlen <= n;
    if (ok) {
        size_t end = jlen;   /* strip the padding: at most 3 spaces */
        while (end > 0 && b[20 + end - 1] == ' ' && jlen - end < 4) end--;
        ok = end > 0 && b[20 + end - 1] == '}';
        g->json = ok ? cJSON_ParseWithLength((const char *)b + 20, end) : NULL;
        ok = g->json != NULL;
    }
    size_t off = 20 + jlen;
    if (ok && off < n) {
        size_t blen = off + 8 <= n ? mimic_le32(b + off) : 0;
        ok = off + 8 + blen == n && blen % 4 == 0 && mimic_le32(b + off + 4) == 0x004E4942u;
        g->bin = ok ? malloc(blen + 1) : NULL;
        if (g->bin) memcpy(g->bin, b + off + 8, blen);
        g->binlen = blen;
        ok = ok && g->bin;
    }
    g->filesize = n;
    free(b);
    if (!ok) glb_free(g);
    return ok;
}

static int jint(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? (int)v->valuedouble : -1;
}

static const cJSON *jat(const cJSON *o, const char *key, int i)
{
    return cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(o, key), i);
}

/* Accessor idx as floats (uint32 indices converted), count×comps; checks
 * the view lies in the buffer and that declared min/max equal the data. */
static float *glb_accessor(const glb *g, int idx, int *count, int *comps)
{
    const cJSON *a = jat(g->json, "accessors", idx);
    const cJSON *v = jat(g->json, "bufferViews", jint(a, "bufferView"));
    const cJSON *type = cJSON_GetObjectItemCaseSensitive(a, "type");
    if (!a || !v || !cJSON_IsString(type)) return NULL;
    *comps = strcmp(type->valuestring, "VEC3") == 0 ? 3 : strcmp(type->valuestring, "SCALAR") == 0 ? 1 : 0;
    *count = jint(a, "count");
    int ct = jint(a, "componentType");
    size_t off = (size_t)jint(v, "byteOffset"), len = (size_t)jint(v, "byteLength");
    size_t nval = (size_t)*count * (size_t)*comps;
    if (*comps == 0 || *count < 0 || (ct != 5126 && ct != 5125) || len != 4 * nval ||
        off % 4 || off + len > g->binlen || jint(v, "buffer") != 0)
        return NULL;
    float *out = malloc(4 * nval + 4);
    for (size_t i = 0; i < nval; i++)
        out[i] = ct == 5126 ? mimic_lef32(g->bin + off + 4 * i)
                            : (float)mimic_le32(g->bin + off + 4 * i);
    const cJSON *mn = cJSON_GetObjectItemCaseSensitive(a, "min");
    const cJSON *mx = cJSON_GetObjectItemCaseSensitive(a, "max");
    for (int c = 0; mn && mx && c < *comps; c++) {
        float lo = FLT_MAX, hi = -FLT_MAX;
        for (int i = 0; i < *count; i++) {
            float x = out[(size_t)i * *comps + c];
            lo = x < lo ? x : lo;
            hi = x > hi ? x : hi;
        }
        if (cJSON_GetArrayItem(mn, c)->valuedouble != lo ||
            cJSON_GetArrayItem(mx, c)->valuedouble != hi) {
            free(out);
            return NULL;
        }
    }
    return out;
}

/* ------------------------------------------------------------ helpers */

static double extent(const float *p, int nv)   /* the writer's "height" */
{
    double h = 0;
    for (int d = 0; d < 3; d++) {
        float lo = FLT_MAX, hi = -FLT_MAX;
        for (int i = 0; i < nv; i++) {
            lo = p[3 * i + d] < lo ? p[3 * i + d] : lo;
            hi = p[3 * i + d] > hi ? p[3 * i + d] : hi;
        }
        if (hi - lo > h) h = hi - lo;
    }
    return h;
}

static const char *out_path(const char *name)
{
    static char buf[8][512];
    static int k;
    k = (k + 1) & 7;
    snprintf(buf[k], sizeof buf[k], "%s/%s", test_tmpdir(), name);
    return buf[k];
}

static long file_size(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 ? (long)st.st_size : -1;
}

/* Runs the Khronos validator through gltf-transform; returns the number of
 * errors plus warnings (0 = clean), or -1 when node_modules is absent. */
static int validate(const char *path)
{
    const char *cli = "node_modules/@gltf-transform/cli/bin/cli.js";
    if (access(cli, R_OK) != 0) return -1;
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "node %s validate --format csv '%s' 2>&1", cli, path);
    FILE *p = popen(cmd, "r");
    if (!p) return 1000;
    char line[4096];
    int issues = 0;
    while (fgets(line, sizeof line, p)) {
        /* CSV rows: code,message,severity,pointer; severity 0 error, 1 warning. */
        char *last = strrchr(line, ',');
        if (!last || last == line) continue;
        char *sev = last - 1;
        while (sev > line && *sev != ',') sev--;
        if ((sev[1] == '0' || sev[1] == '1') && sev[2] == ',') {
            issues++;
            fprintf(stderr, "validator: %s", line);
        }
    }
    int rc = pclose(p);
    return rc == 0 ? issues : issues + 1;
}

/* The file is valid glTF: no validator errors or warnings (a missing
 * validator skips the test). */
static void check_valid(const char *path)
{
    int v = validate(path);
    if (v < 0) SKIP("the glTF validator is missing from node_modules (run scripts/npm-deps.sh)");
    else CHECK(v == 0);
}

/* Decodes every frame of the GLB at path and compares with a: RMS and max
 * vertex distance; also checks the structure (counts, times, weights in
 * [0, 1] with each target's weights spanning exactly [0, 1] under PCA). */
typedef struct decoded {
    int k;
    double rms, max;
} decoded;

static decoded check_decode(const char *path, const mimic_mesh *m, const mimic_anim *a,
                            int pca)
{
    decoded r = {-1, INFINITY, INFINITY};
    glb g;
    CHECK(glb_read(path, &g));
    if (!g.json) return r;
    const cJSON *mesh = jat(g.json, "meshes", 0);
    const cJSON *prim = jat(mesh, "primitives", 0);
    const cJSON *attr = cJSON_GetObjectItemCaseSensitive(prim, "attributes");
    const cJSON *targets = cJSON_GetObjectItemCaseSensitive(prim, "targets");
    int k = cJSON_GetArraySize(targets), cnt, comps;
    r.k = k;
    float *base = glb_accessor(&g, jint(attr, "POSITION"), &cnt, &comps);
    CHECK(base && cnt == m->nv && comps == 3);
    float *nrm = glb_accessor(&g, jint(attr, "NORMAL"), &cnt, &comps);
    CHECK(nrm && cnt == m->nv && comps == 3);
    for (int i = 0; nrm && i < m->nv; i++)   /* float rounding: measured half an ulp */
        CHECK_NEAR(sqrt(nrm[3 * i] * nrm[3 * i] + nrm[3 * i + 1] * nrm[3 * i + 1] +
                        nrm[3 * i + 2] * nrm[3 * i + 2]), 1.0, FLT_EPSILON);
    float *idx = glb_accessor(&g, jint(prim, "indices"), &cnt, &comps);
    CHECK(idx && cnt == 3 * m->ntri && jint(prim, "mode") == 4);
    int same = 1;   /* raw vertex order: the GLB triangles are mesh->tri */
    for (int i = 0; idx && i < 3 * m->ntri; i++) same &= (int)idx[i] == m->tri[i];
    CHECK(same);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(
              cJSON_GetObjectItemCaseSensitive(mesh, "extras"), "targetNames")) == k);
    CHECK(cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(mesh, "weights")) == k);

    const cJSON *anim = jat(g.json, "animations", 0);
    const cJSON *samp = jat(anim, "samplers", 0), *chan = jat(anim, "channels", 0);
    const cJSON *tgt = cJSON_GetObjectItemCaseSensitive(chan, "target");
    CHECK(anim && jint(chan, "sampler") == 0 && jint(tgt, "node") == 0);
    CHECK(cJSON_IsString(cJSON_GetObjectItemCaseSensitive(tgt, "path")) &&
          strcmp(cJSON_GetObjectItemCaseSensitive(tgt, "path")->valuestring, "weights") == 0);
    CHECK(cJSON_IsString(cJSON_GetObjectItemCaseSensitive(samp, "interpolation")) &&
          strcmp(cJSON_GetObjectItemCaseSensitive(samp, "interpolation")->valuestring,
                 "LINEAR") == 0);
    int nt, nw;
    float *times = glb_accessor(&g, jint(samp, "input"), &nt, &comps);
    float *w = glb_accessor(&g, jint(samp, "output"), &nw, &comps);
    CHECK(times && nt == a->frames && w && nw == a->frames * k);
    double fps = a->fps > 0 ? a->fps : 30;
    for (int f = 0; times && f < nt; f++) CHECK(times[f] == (float)(f / fps));
    float **t = calloc((size_t)k + 1, sizeof *t);
    int ok = base && times && w && nt == a->frames && nw == a->frames * k;
    for (int c = 0; c < k; c++) {
        t[c] = glb_accessor(&g, jint(jat(prim, "targets", c), "POSITION"), &cnt, &comps);
        ok &= t[c] && cnt == m->nv && comps == 3;
        CHECK_NEAR(cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(mesh, "weights"), c)
                       ->valuedouble, w ? w[c] : -1, 0);   /* defaults: frame 0 */
    }
    CHECK(ok);
    if (ok) {
        for (int c = 0; c < k; c++) {
            float lo = 2, hi = -1;
            for (int f = 0; f < a->frames; f++) {
                lo = w[f * k + c] < lo ? w[f * k + c] : lo;
                hi = w[f * k + c] > hi ? w[f * k + c] : hi;
            }
            CHECK(lo >= 0 && hi <= 1);
            if (pca) CHECK(lo == 0 && hi == 1);
        }
        double sum = 0, mx = 0;
        size_t n = (size_t)m->nv * 3;
        for (int f = 0; f < a->frames; f++)
            for (int i = 0; i < m->nv; i++) {
                double d2 = 0;
                for (int d = 0; d < 3; d++) {
                    double p = base[3 * i + d];
                    for (int c = 0; c < k; c++) p += (double)w[f * k + c] * t[c][3 * i + d];
                    double e = p - a->pos[(size_t)f * n + 3 * (size_t)i + d];
                    d2 += e * e;
                }
                sum += d2;
                if (sqrt(d2) > mx) mx = sqrt(d2);
            }
        r.rms = sqrt(sum / ((double)a->frames * m->nv));
        r.max = mx;
    }
    for (int c = 0; c < k; c++) free(t[c]);
    free(t);
    free(base);
    free(nrm);
    free(idx);
    free(times);
    free(w);
    glb_free(&g);
    return r;
}

/* ------------------------------------------------------------ tests */

static mimic_character fixit;    /* mrfixit.iqm, its clip baked */
static mimic_anim fixit_idle;
static mimic_character sydney;   /* sydney.md2 */

/* PCA on a baked skeletal clip: K chosen for 1e-3·height, error measured
 * from the file matches the reported one, and the validator accepts it. */
TEST(pca_baked_clip)
{
    const mimic_anim *a = &fixit_idle;
    const char *p = out_path("fixit_pca.glb"), *q = out_path("fixit_frames.glb");
    double rms = -1, rms1 = -1, h = extent(a->pos, a->nv);
    CHECK_OK(mimic_write_glb(p, &fixit.mesh, a, NULL, &rms, &e_));
    decoded d = check_decode(p, &fixit.mesh, a, 1);
    /* The writer decodes the same floats in the same order (the sums
     * rounded differently: measured 1.7e-15 of the RMS). */
    CHECK_NEAR(d.rms, rms, 1e-11 * rms);
    CHECK(rms > 0 && rms <= 1e-3 * h);   /* the default tolerance: measured 0.988e-3 h */
    CHECK(d.k >= 8 && d.k <= 15);        /* measured 11 */
    CHECK(d.max <= 0.017 * h);           /* measured 0.0123 h */

    mimic_glb_options one = {.one_per_frame = 1};
    CHECK_OK(mimic_write_glb(q, &fixit.mesh, a, &one, &rms1, &e_));
    decoded d1 = check_decode(q, &fixit.mesh, a, 0);
    CHECK(d1.k == a->frames - 1);
    /* Only float rounding: target = fl(p_k − p_0), then p_0 + target;
     * measured 0.0625 FLT_EPSILON·maxabs (an ulp of a coordinate near 1). */
    double maxabs = 0;
    for (size_t i = 0; i < (size_t)a->frames * a->nv * 3; i++)
        if (fabs(a->pos[i]) > maxabs) maxabs = fabs(a->pos[i]);
    CHECK(d1.max <= 0.09 * FLT_EPSILON * maxabs);
    long sp = file_size(p), s1 = file_size(q);
    CHECK(sp > 0 && s1 > 5.5 * sp);   /* measured 7.1× */
    printf("mrfixit idle (%d vertices, %d frames, height %.4g):\n"
           "  PCA K=%d: %ld bytes, RMS %.3g·h, max %.3g·h\n"
           "  one per frame K=%d: %ld bytes, RMS %.3g·h, max %.3g·h\n",
           a->nv, a->frames, h, d.k, sp, d.rms / h, d.max / h, d1.k, s1, d1.rms / h, d1.max / h);
    int v1 = validate(p), v2 = validate(q);
    if (v1 < 0 || v2 < 0) {
        SKIP("the glTF validator is missing from node_modules (run scripts/npm-deps.sh)");
        return;
    }
    printf("  validator: %d and %d errors+warnings\n", v1, v2);
    CHECK(v1 == 0 && v2 == 0);
}

/* A tighter tolerance takes more components and meets it; an explicit count
 * is honoured and cannot beat the automatic choice's error. */
TEST(pca_component_choice)
{
    const mimic_anim *a = &fixit_idle;
    double h = extent(a->pos, a->nv), rms_auto, rms_tight, rms3;
    const char *p = out_path("fixit_k.glb");
    CHECK_OK(mimic_write_glb(p, &fixit.mesh, a, NULL, &rms_auto, &e_));
    int k_auto = check_decode(p, &fixit.mesh, a, 1).k;
    mimic_glb_options tight = {.max_error = 1e-4}, three = {.components = 3};
    CHECK_OK(mimic_write_glb(p, &fixit.mesh, a, &tight, &rms_tight, &e_));
    decoded dt = check_decode(p, &fixit.mesh, a, 1);
    CHECK(dt.k > k_auto && rms_tight <= 1e-4 * h && rms_tight < rms_auto);
    CHECK_OK(mimic_write_glb(p, &fixit.mesh, a, &three, &rms3, &e_));
    decoded d3 = check_decode(p, &fixit.mesh, a, 1);
    CHECK(d3.k == 3 && rms3 > rms_auto);
    CHECK_NEAR(d3.rms, rms3, 1e-11 * rms3);   /* measured 1.9e-14 of the RMS */
    printf("  max_error 1e-4: K=%d RMS %.3g·h; components 3: RMS %.3g·h\n", dt.k,
           rms_tight / h, rms3 / h);
}

/* A vertex animation read from a file (MD2, 8-bit quantised frames). */
TEST(pca_md2)
{
    const mimic_anim *a = &sydney.anims[0];
    const char *p = out_path("sydney.glb");
    double rms, h = extent(a->pos, a->nv);
    CHECK_OK(mimic_write_glb(p, &sydney.mesh, a, NULL, &rms, &e_));
    decoded d = check_decode(p, &sydney.mesh, a, 1);
    CHECK_NEAR(d.rms, rms, 1e-11 * rms);   /* measured 4e-15 of the RMS */
    /* measured RMS 0.92e-3 h (the default tolerance 1e-3 h), K 11, max 0.0067 h */
    CHECK(rms <= 1e-3 * h && d.k >= 8 && d.k <= 15);
    CHECK(d.max <= 0.0095 * h);
    printf("sydney '%s' (%d vertices, %d frames): PCA K=%d, %ld bytes, RMS %.3g·h, max %.3g·h\n",
           a->name, a->nv, a->frames, d.k, file_size(p), d.rms / h, d.max / h);
    check_valid(p);
}

/* More frames than coordinates (one triangle of sydney over 40 frames): the
 * PCA takes the 9×9 covariance instead of the 40×40 Gram matrix, and at
 * most 9 components reproduce every frame up to float rounding. */
TEST(pca_more_frames_than_coordinates)
{
    const mimic_anim *src = &sydney.anims[0];
    const int *t = sydney.mesh.tri;
    int tri[3] = {0, 1, 2};
    mimic_mesh m = {0};
    m.nv = 3;
    m.ntri = 1;
    m.tri = tri;
    mimic_anim a = {0};
    CHECK_OK(mimic_anim_alloc(&a, src->frames, 3, &e_));
    a.fps = src->fps;
    for (int f = 0; f < src->frames; f++)
        for (int j = 0; j < 3; j++)
            memcpy(a.pos + 9 * f + 3 * j, src->pos + ((size_t)f * src->nv + t[j]) * 3,
                   3 * sizeof(float));
    const char *p = out_path("triangle.glb");
    mimic_glb_options tight = {.max_error = 1e-6};
    double rms, h = extent(a.pos, 3);
    CHECK_OK(mimic_write_glb(p, &m, &a, &tight, &rms, &e_));
    decoded d = check_decode(p, &m, &a, 1);
    CHECK(d.k >= 1 && d.k <= 9);
    /* The residual is exactly 0 at K = 9; what is left is float rounding of
     * coordinates of magnitude 11 h through base + Σ w·t: measured RMS
     * 2.7e-7 h, max 3.3e-7 h (the tolerance asked, 1e-6 h, is met). */
    CHECK(rms <= 3.8e-7 * h && d.max <= 4.6e-7 * h);
    printf("sydney triangle (3 vertices, %d frames): K=%d, RMS %.3g·h, max %.3g·h\n",
           a.frames, d.k, d.rms / h, d.max / h);
    check_valid(p);
    mimic_anim_free(&a);
}

/* Without an animation: the mesh alone, positions as given. */
/* A z-up character is written y-up (glTF's frame): the decoded frames are
 * the input turned by (x, y, z) -> (x, z, -y), with the error unchanged. */
TEST(z_up_is_turned_upright)
{
    const char *p = out_path("upright.glb");
    mimic_glb_options o = {.up = MIMIC_UP_Z};
    double rms_z = -1, rms = -1;
    CHECK_OK(mimic_write_glb(p, &fixit.mesh, &fixit_idle, &o, &rms_z, &e_));
    CHECK_OK(mimic_write_glb(out_path("as_is.glb"), &fixit.mesh, &fixit_idle, NULL, &rms, &e_));
    mimic_anim turned;
    CHECK_OK(mimic_anim_alloc(&turned, fixit_idle.frames, fixit_idle.nv, &e_));
    if (!turned.pos) return;
    memcpy(turned.pos, fixit_idle.pos, sizeof(float) * 3 * (size_t)turned.frames * turned.nv);
    turned.fps = fixit_idle.fps;
    mimic_reorient_f(turned.pos, (size_t)turned.frames * turned.nv, MIMIC_UP_Z, MIMIC_UP_Y);
    decoded d = check_decode(p, &fixit.mesh, &turned, 1);
    CHECK_NEAR(d.rms, rms, 1e-11 * rms);   /* measured 1.7e-15 of the RMS */
    CHECK(rms_z == rms);                  /* measured */
    /* Upright: the tallest extent is now along y. */
    float lo = INFINITY, hi = -INFINITY;
    for (int i = 0; i < turned.nv; i++) {
        lo = fminf(lo, turned.pos[3 * i + 1]);
        hi = fmaxf(hi, turned.pos[3 * i + 1]);
    }
    CHECK(hi - lo == extent(turned.pos, turned.nv));   /* measured */
    check_valid(p);
    mimic_anim_free(&turned);
}

TEST(static_mesh)
{
    const char *p = out_path("static.glb");
    double rms = -1;
    CHECK_OK(mimic_write_glb(p, &sydney.mesh, NULL, NULL, &rms, &e_));
    CHECK(rms == 0);
    glb g;
    CHECK(glb_read(p, &g));
    if (!g.json) return;
    CHECK(cJSON_GetObjectItemCaseSensitive(g.json, "animations") == NULL);
    const cJSON *prim = jat(jat(g.json, "meshes", 0), "primitives", 0);
    CHECK(cJSON_GetObjectItemCaseSensitive(prim, "targets") == NULL);
    int cnt, comps;
    float *v = glb_accessor(&g, jint(cJSON_GetObjectItemCaseSensitive(prim, "attributes"),
                                     "POSITION"), &cnt, &comps);
    CHECK(v && cnt == sydney.mesh.nv);
    for (int i = 0; v && i < 3 * cnt; i++) CHECK(v[i] == (float)sydney.mesh.v[i]);
    free(v);
    glb_free(&g);
    check_valid(p);
}

TEST(rejects_bad_input)
{
    mimic_error e = {{0}};
    const char *p = out_path("bad.glb");
    mimic_anim a = fixit_idle;
    a.nv = fixit.mesh.nv - 1;
    CHECK(mimic_write_glb(p, &fixit.mesh, &a, NULL, NULL, &e) == MIMIC_ERR_USAGE);
    CHECK(strstr(e.msg, "vertices") != NULL);
    mimic_anim b = {0};
    CHECK_OK(mimic_anim_alloc(&b, 3, fixit.mesh.nv, &e_));
    b.pos[7] = NAN;
    CHECK(mimic_write_glb(p, &fixit.mesh, &b, NULL, NULL, &e) == MIMIC_ERR_USAGE);
    b.pos[7] = 0;
    b.fps = -1;
    CHECK(mimic_write_glb(p, &fixit.mesh, &b, NULL, NULL, &e) == MIMIC_ERR_USAGE);
    mimic_anim_free(&b);
    mimic_mesh m;
    CHECK_OK(mimic_mesh_copy(&m, &sydney.mesh, &e_));
    m.tri[5] = m.nv;
    CHECK(mimic_write_glb(p, &m, NULL, NULL, NULL, &e) == MIMIC_ERR_USAGE);
    mimic_mesh_free(&m);
    CHECK(access(p, F_OK) != 0);   /* nothing written */
    CHECK(mimic_write_glb("/nonexistent-dir/x.glb", &sydney.mesh, NULL, NULL, NULL, &e) ==
          MIMIC_ERR_INPUT);
}

int main(void)
{
    mimic_error e = {{0}};
    if (mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &fixit, &e) != MIMIC_OK ||
        fixit.nclips < 1 || mimic_bake_clip(&fixit, &fixit.clips[0], 0, &fixit_idle, &e) ||
        mimic_load(assimp_model("MD2/sydney.md2"), NULL, &sydney, &e) != MIMIC_OK ||
        sydney.nanims < 1) {
        fprintf(stderr, "test_glb: cannot load test data: %s\n", e.msg);
        return 2;
    }
    RUN(pca_baked_clip);
    RUN(pca_component_choice);
    RUN(pca_md2);
    RUN(pca_more_frames_than_coordinates);
    RUN(z_up_is_turned_upright);
    RUN(static_mesh);
    RUN(rejects_bad_input);
    mimic_anim_free(&fixit_idle);
    mimic_character_free(&fixit);
    mimic_character_free(&sydney);
    DONE("test_glb");
}
