/*
 * GLB (glTF 2.0 binary) writer: a mesh, and a vertex animation as morph
 * targets driven by a "weights" animation.
 *
 * Encoding. A vertex animation of F frames is written as
 *     frame(k) ≈ base + Σ_c w_c(k) · target_c,   w_c(k) ∈ [0, 1],
 * with LINEAR interpolation of the weights between frames k/fps.
 *  - PCA (default): mean shape μ, principal directions u_c of the centred
 *    frames, coefficients a_c(k) = (frame(k) − μ)·u_c. Each component is
 *    stored scaled to its range [lo_c, hi_c] so the weights stay in [0, 1]:
 *    target_c = (hi_c − lo_c)·u_c, w_c(k) = (a_c(k) − lo_c)/(hi_c − lo_c),
 *    base = μ + Σ lo_c·u_c. Weights outside [0, 1] are not safe: Blender
 *    3.4's importer widens a shape key's slider range from the first key only
 *    (min(coords[1:2])), so its [0, 1] slider clamps later values.
 *  - one_per_frame: base = frame 0, target k−1 = frame(k) − frame(0), one-hot
 *    weights; kept to compare against.
 *
 * Measured (tests/test_glb.c prints these; h = largest bounding-box extent
 * of frame 0, max = largest vertex distance over all frames):
 *   mrfixit.iqm "idle" baked, 1861 vertices, 101 frames at 24 fps, h 7.84:
 *     PCA, max_error 1e-3   K = 11   335 788 bytes  RMS 9.9e-4·h  max 0.012·h
 *     PCA, max_error 1e-4   K = 26   681 604 bytes  RMS 9.0e-5·h
 *     one target per frame  K = 100 2 385 916 bytes RMS 7.9e-10·h max 7.7e-9·h
 *   sydney.md2 "stand", 342 vertices, 40 frames at 10 fps, h 55.0:
 *     PCA, max_error 1e-3   K = 11    68 108 bytes  RMS 9.2e-4·h  max 0.0067·h
 *     one target per frame  K = 39   195 384 bytes
 * PCA is chosen: 7× smaller on the baked clip at an RMS error of a
 * thousandth of the height (under 2 mm on a 1.8 m character), and its size
 * grows with the motion's complexity, not with frames × vertices as one
 * target per frame does (F·nv·12 bytes plus F² weights). Viewers hold all
 * targets in memory (three.js: one morph texture of K·nv texels, looped over
 * per vertex), so K ≪ F also loads and plays lighter. One target per frame
 * wins only on exactness (float rounding), hence the option.
 *
 * The PCA uses the smaller of the two Gram matrices: X·Xᵀ (F×F) when there
 * are fewer frames than coordinates, else Xᵀ·X (3nv×3nv), where X holds the
 * centred frames; its eigenvalues λ_c give the squared residual of keeping K
 * components exactly, Σ_{c≥K} λ_c, so K is chosen without reconstructing.
 */
#include <cblas.h>
#include <cjson/cJSON.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "geometry/normals.h"
#include "io/glb.h"
#include "util/util.h"

/* Largest K chosen automatically: a few dozen components already reach
 * 1e-3·height on real clips; more would mostly encode noise. */
#define GLB_AUTO_MAX_COMPONENTS 64

#define GL_FLOAT 5126
#define GL_UNSIGNED_INT 5125
#define GL_ARRAY_BUFFER 34962
#define GL_ELEMENT_ARRAY_BUFFER 34963

/* The encoded animation: base + Σ weight·target, float as written. */
typedef struct glb_enc {
    int k;              /* number of targets */
    float *base;        /* nv×3 */
    float *targets;     /* k×nv×3 */
    float *weights;     /* frames×k */
} glb_enc;

static void enc_free(glb_enc *e)
{
    free(e->base);
    free(e->targets);
    free(e->weights);
    memset(e, 0, sizeof *e);
}

static double extent_max(const float *p, int nv)
{
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (int i = 0; i < nv; i++)
        for (int d = 0; d < 3; d++) {
            if (p[3 * i + d] < lo[d]) lo[d] = p[3 * i + d];
            if (p[3 * i + d] > hi[d]) hi[d] = p[3 * i + d];
        }
    double e = 0;
    for (int d = 0; d < 3; d++)
        if (hi[d] - lo[d] > e) e = hi[d] - lo[d];
    return e;
}

static mimic_result encode_per_frame(const mimic_anim *a, glb_enc *e, mimic_error *err)
{
    size_t n = (size_t)a->nv * 3;
    int k = a->frames - 1;
    e->k = k;
    e->base = mimic_calloc(n, sizeof *e->base);
    e->targets = mimic_calloc((size_t)k * n, sizeof *e->targets);
    e->weights = mimic_calloc((size_t)a->frames * (size_t)k, sizeof *e->weights);
    if (!e->base || !e->targets || !e->weights)
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory encoding %d frames", a->frames);
    memcpy(e->base, a->pos, n * sizeof *e->base);
    for (int c = 0; c < k; c++) {
        const float *f = a->pos + (size_t)(c + 1) * n;
        for (size_t i = 0; i < n; i++)
            e->targets[(size_t)c * n + i] = (float)((double)f[i] - (double)a->pos[i]);
        e->weights[(size_t)(c + 1) * (size_t)k + (size_t)c] = 1.0f;
    }
    return MIMIC_OK;
}

/* Principal directions of the centred frames X (F×n, row-major), largest
 * first, into u (s×n, unit rows) and their eigenvalues into lam (s), where
 * s = min(F, n). X is left unchanged. */
static mimic_result pca_directions(const double *x, int F, int n, double *u, double *lam,
                                   mimic_error *err)
{
    int s = F < n ? F : n;
    double *g = mimic_calloc((size_t)s * (size_t)s, sizeof *g);
    double *w = mimic_calloc((size_t)s, sizeof *w);
    if (!g || !w) {
        free(g);
        free(w);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for a %d×%d Gram matrix", s, s);
    }
    cblas_dsyrk(CblasRowMajor, CblasUpper, F <= n ? CblasNoTrans : CblasTrans, s, F <= n ? n : F,
                1.0, x, n, 0.0, g, s);
    lapack_int info = LAPACKE_dsyevd(LAPACK_ROW_MAJOR, 'V', 'U', s, g, s, w);
    if (info != 0) {
        free(g);
        free(w);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "PCA eigen-decomposition failed (%d)",
                          (int)info);
    }
    /* dsyevd sorts ascending; eigenvector j is column j of g. */
    for (int c = 0; c < s; c++) {
        int j = s - 1 - c;
        double *uc = u + (size_t)c * (size_t)n;
        lam[c] = w[j] > 0 ? w[j] : 0;
        if (F <= n)   /* u = Xᵀ v, normalised */
            cblas_dgemv(CblasRowMajor, CblasTrans, F, n, 1.0, x, n, g + j, s, 0.0, uc, 1);
        else
            for (int i = 0; i < n; i++) uc[i] = g[(size_t)i * (size_t)s + (size_t)j];
        double norm = cblas_dnrm2(n, uc, 1);
        if (norm > 0) cblas_dscal(n, 1.0 / norm, uc, 1);
    }
    free(g);
    free(w);
    return MIMIC_OK;
}

static mimic_result encode_pca(const mimic_anim *a, const mimic_glb_options *opt, glb_enc *e,
                               mimic_error *err)
{
    int F = a->frames, n = a->nv * 3;
    size_t nn = (size_t)n;
    int s = F < n ? F : n;
    double *mean = mimic_calloc(nn, sizeof *mean);
    double *x = mimic_calloc((size_t)F * nn, sizeof *x);
    double *u = mimic_calloc((size_t)s * nn, sizeof *u);
    double *lam = mimic_calloc((size_t)s, sizeof *lam);
    double *coef = mimic_calloc((size_t)F, sizeof *coef);
    mimic_result rc = MIMIC_OK;
    if (!mean || !x || !u || !lam || !coef) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for the PCA of %d frames of %d "
                        "vertices", F, a->nv);
        goto done;
    }
    for (int k = 0; k < F; k++)
        for (size_t i = 0; i < nn; i++) mean[i] += a->pos[(size_t)k * nn + i];
    for (size_t i = 0; i < nn; i++) mean[i] /= F;
    for (int k = 0; k < F; k++)
        for (size_t i = 0; i < nn; i++)
            x[(size_t)k * nn + i] = a->pos[(size_t)k * nn + i] - mean[i];
    rc = pca_directions(x, F, n, u, lam, err);
    if (rc != MIMIC_OK) goto done;

    /* Components whose eigenvalue is at the Gram matrix's rounding level
     * (1e-16 relative, squared singular values) carry no motion. */
    int rank = 0;
    while (rank < s && rank < F - 1 && lam[rank] > 1e-12 * lam[0]) rank++;
    int k;
    if (opt && opt->components > 0) {
        k = opt->components < rank ? opt->components : rank;
    } else {
        double rel = opt && opt->max_error > 0 ? opt->max_error : MIMIC_DEFAULT_GLB_MAX_ERROR;
        double tol = rel * extent_max(a->pos, a->nv);
        double tail = 0;   /* Σ λ_c for c ≥ k, summed from the smallest */
        for (int c = s - 1; c >= 0; c--) tail += lam[c];
        int cap = rank < GLB_AUTO_MAX_COMPONENTS ? rank : GLB_AUTO_MAX_COMPONENTS;
        k = 0;
        /* At least one component when anything moves: a viewer expects the
         * animation to exist even when it is within the tolerance. */
        while (k < cap && (k == 0 || sqrt(tail / ((double)F * a->nv)) > tol)) tail -= lam[k++];
    }
    e->k = k;
    e->base = mimic_calloc(nn, sizeof *e->base);
    e->targets = mimic_calloc((size_t)k * nn, sizeof *e->targets);
    e->weights = mimic_calloc((size_t)F * (size_t)k, sizeof *e->weights);
    if (!e->base || !e->targets || !e->weights) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory encoding %d frames", F);
        goto done;
    }
    for (int c = 0; c < k; c++) {
        double *uc = u + (size_t)c * nn;
        cblas_dgemv(CblasRowMajor, CblasNoTrans, F, n, 1.0, x, n, uc, 1, 0.0, coef, 1);
        double lo = coef[0], hi = coef[0];
        for (int f = 1; f < F; f++) {
            if (coef[f] < lo) lo = coef[f];
            if (coef[f] > hi) hi = coef[f];
        }
        double range = hi - lo;   /* > 0: λ_c > 0 means some frame has a_c ≠ 0 */
        for (size_t i = 0; i < nn; i++) {
            e->targets[(size_t)c * nn + i] = (float)(range * uc[i]);
            mean[i] += lo * uc[i];
        }
        for (int f = 0; f < F; f++) {
            double wt = range > 0 ? (coef[f] - lo) / range : 0;
            e->weights[(size_t)f * (size_t)k + (size_t)c] = (float)(wt < 0 ? 0 : wt > 1 ? 1 : wt);
        }
    }
    for (size_t i = 0; i < nn; i++) e->base[i] = (float)mean[i];
done:
    free(mean);
    free(x);
    free(u);
    free(lam);
    free(coef);
    return rc;
}

/* RMS over vertices and frames of |decoded − input|, decoding the float
 * data as a viewer does. */
static double encoding_rms(const mimic_anim *a, const glb_enc *e)
{
    size_t n = (size_t)a->nv * 3;
    double sum = 0;
    for (int f = 0; f < a->frames; f++) {
        const float *p = a->pos + (size_t)f * n;
        const float *w = e->weights + (size_t)f * (size_t)e->k;
        for (size_t i = 0; i < n; i++) {
            double r = e->base[i];
            for (int c = 0; c < e->k; c++) r += (double)w[c] * e->targets[(size_t)c * n + i];
            sum += (r - p[i]) * (r - p[i]);
        }
    }
    return sqrt(sum / ((double)a->frames * a->nv));
}

/* Smooth vertex normals of positions p (nv×3): area-weighted face normals
 * summed on welded vertices, so UV seams do not show. Unused or degenerate
 * vertices get +z, to stay unit length as glTF requires. */
static mimic_result smooth_normals(const mimic_mesh *m, const float *p, float *out,
                                   mimic_error *err)
{
    int welded = m->weld && m->nwelded > 0;
    int ng = welded ? m->nwelded : m->nv;
    double *acc = mimic_calloc((size_t)ng * 3, sizeof *acc);
    if (!acc) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory for normals");
    mimic_normal_sums(NULL, p, m->tri, m->ntri, welded ? m->weld : NULL, ng, acc);
    for (int i = 0; i < m->nv; i++) {
        const double *s = acc + 3 * (size_t)(welded ? m->weld[i] : i);
        double len = sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
        for (int d = 0; d < 3; d++)
            out[3 * (size_t)i + d] = len > 0 ? (float)(s[d] / len) : (d == 2 ? 1.0f : 0.0f);
    }
    free(acc);
    return MIMIC_OK;
}

/* ------------------------------------------------------------ JSON + BIN */

typedef struct glb_doc {
    cJSON *root, *views, *accessors;
    unsigned char *bin;
    size_t len;         /* bytes of bin filled */
    int nviews;
    int oom;
} glb_doc;

static cJSON *jobj(glb_doc *d, cJSON *parent, const char *key)
{
    cJSON *o = cJSON_CreateObject();
    int ok = o && parent &&
             (key ? cJSON_AddItemToObject(parent, key, o) : cJSON_AddItemToArray(parent, o));
    if (!ok) {
        cJSON_Delete(o);
        d->oom = 1;
        return NULL;
    }
    return o;
}

static cJSON *jarr(glb_doc *d, cJSON *parent, const char *key)
{
    cJSON *o = parent ? cJSON_AddArrayToObject(parent, key) : NULL;
    if (!o) d->oom = 1;
    return o;
}

/* Adds item under key (or to the array when key is NULL); on failure frees
 * it and marks the document out of memory. */
static void jadd(glb_doc *d, cJSON *parent, const char *key, cJSON *item)
{
    if (!item || !parent ||
        !(key ? cJSON_AddItemToObject(parent, key, item) : cJSON_AddItemToArray(parent, item))) {
        cJSON_Delete(item);
        d->oom = 1;
    }
}

static void jnum(glb_doc *d, cJSON *obj, const char *key, double v)
{
    jadd(d, obj, key, cJSON_CreateNumber(v));
}

/* A float printed with 17 digits, which read back as exactly the same
 * double: cJSON's own printing settles for 15 digits that are only close,
 * and accessor bounds and weights must equal the stored floats. */
static void jflt(glb_doc *d, cJSON *obj, const char *key, float v)
{
    char s[32];
    snprintf(s, sizeof s, "%.17g", (double)v);
    jadd(d, obj, key, cJSON_CreateRaw(s));
}

static void jstr(glb_doc *d, cJSON *obj, const char *key, const char *v)
{
    jadd(d, obj, key, cJSON_CreateString(v));
}

/* Appends `count` elements of `comps` floats (or uint32 when u32 is not
 * NULL) as a buffer view + accessor and returns the accessor index. With
 * minmax, the per-component min and max are recorded (glTF requires them
 * for POSITION and animation inputs). */
static int add_accessor(glb_doc *d, const float *f32, const uint32_t *u32, size_t count,
                        int comps, int target, int minmax)
{
    static const char *const type_name[] = {"", "SCALAR", "", "VEC3"};
    size_t nval = count * (size_t)comps;
    size_t off = d->len;
    double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    for (size_t i = 0; i < nval; i++) {
        if (u32) {
            mimic_put_le32(d->bin + off + 4 * i, u32[i]);
        } else {
            mimic_put_lef32(d->bin + off + 4 * i, f32[i]);
            int c = (int)(i % (size_t)comps);
            if (f32[i] < lo[c]) lo[c] = f32[i];
            if (f32[i] > hi[c]) hi[c] = f32[i];
        }
    }
    d->len += 4 * nval;

    cJSON *v = jobj(d, d->views, NULL);
    jnum(d, v, "buffer", 0);
    jnum(d, v, "byteOffset", (double)off);
    jnum(d, v, "byteLength", (double)(4 * nval));
    if (target) jnum(d, v, "target", target);

    cJSON *a = jobj(d, d->accessors, NULL);
    jnum(d, a, "bufferView", d->nviews);
    jnum(d, a, "componentType", u32 ? GL_UNSIGNED_INT : GL_FLOAT);
    jnum(d, a, "count", (double)count);
    jstr(d, a, "type", type_name[comps]);
    if (minmax && count > 0) {
        cJSON *mn = jarr(d, a, "min"), *mx = jarr(d, a, "max");
        for (int c = 0; c < comps; c++) {
            jflt(d, mn, NULL, (float)lo[c]);
            jflt(d, mx, NULL, (float)hi[c]);
        }
    }
    return d->nviews++;
}

mimic_result mimic_glb_write_chunks(const char *path, const char *json, const unsigned char *bin,
                                   size_t binlen, mimic_error *err)
{
    size_t jlen = strlen(json), jpad = (4 - jlen % 4) % 4;
    size_t total = 12 + 8 + jlen + jpad + (binlen ? 8 + binlen : 0);
    if (total > UINT32_MAX)
        return mimic_fail(err, MIMIC_ERR_USAGE, "GLB would be %zu bytes, over the 4 GiB limit",
                          total);
    mimic_atomic out;
    mimic_result r = mimic_atomic_begin(&out, path, err);
    if (r) return r;
    FILE *f = out.f;
    unsigned char h[20];
    mimic_put_le32(h, 0x46546C67u);   /* "glTF" */
    mimic_put_le32(h + 4, 2);
    mimic_put_le32(h + 8, (uint32_t)total);
    mimic_put_le32(h + 12, (uint32_t)(jlen + jpad));
    mimic_put_le32(h + 16, 0x4E4F534Au);   /* "JSON" */
    int bad = fwrite(h, 1, 20, f) != 20 || fwrite(json, 1, jlen, f) != jlen ||
              fwrite("   ", 1, jpad, f) != jpad;   /* JSON chunk padded with spaces */
    if (binlen && !bad) {
        mimic_put_le32(h, (uint32_t)binlen);
        mimic_put_le32(h + 4, 0x004E4942u);   /* "BIN\0"; binlen is a multiple of 4 */
        bad = fwrite(h, 1, 8, f) != 8 || fwrite(bin, 1, binlen, f) != binlen;
    }
    return mimic_atomic_end(&out, bad, err);
}

static mimic_result check_inputs(const mimic_mesh *m, const mimic_anim *a, mimic_error *err)
{
    if (!m || m->nv <= 0 || m->nv > MIMIC_MAX_COUNT || m->ntri < 0 ||
        (m->ntri > 0 && !m->tri))
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb: empty or incomplete mesh");
    for (size_t i = 0; i < (size_t)m->ntri * 3; i++)
        if (m->tri[i] < 0 || m->tri[i] >= m->nv)
            return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb: triangle %zu has a bad index",
                              i / 3);
    if (m->weld && m->nwelded > 0)
        for (int i = 0; i < m->nv; i++)
            if (m->weld[i] < 0 || m->weld[i] >= m->nwelded)
                return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb: bad weld index at vertex %d",
                                  i);
    if (!a || a->frames <= 0) {
        if (!m->v || !mimic_all_finite_d(m->v, (size_t)m->nv * 3))
            return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb: mesh positions missing or not "
                              "finite");
        return MIMIC_OK;
    }
    if (a->nv != m->nv)
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb: animation has %d vertices, mesh "
                          "has %d", a->nv, m->nv);
    if (!a->pos || a->frames > MIMIC_MAX_COUNT ||
        !mimic_all_finite_f(a->pos, (size_t)a->frames * (size_t)a->nv * 3))
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb: animation positions missing or not "
                          "finite");
    if (!isfinite(a->fps) || a->fps < 0)
        return mimic_fail(err, MIMIC_ERR_USAGE, "write_glb: bad frame rate %g", a->fps);
    return MIMIC_OK;
}

mimic_result mimic_write_glb(const char *path, const mimic_mesh *m, const mimic_anim *a,
                             const mimic_glb_options *opt, double *rms_error, mimic_error *err)
{
    mimic_result rc = check_inputs(m, a, err);
    if (rc != MIMIC_OK) return rc;
    int animated = a && a->frames > 1;
    int F = animated ? a->frames : 1;
    size_t n = (size_t)m->nv * 3;
    glb_enc e = {0};
    float *normals = mimic_calloc(n, sizeof *normals);
    float *times = mimic_calloc((size_t)F, sizeof *times);
    uint32_t *idx = mimic_calloc((size_t)m->ntri * 3, sizeof *idx);
    glb_doc d = {0};
    char *json = NULL;
    if (!normals || !times || !idx) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    if (animated) {
        rc = opt && opt->one_per_frame ? encode_per_frame(a, &e, err) : encode_pca(a, opt, &e, err);
    } else if (!(e.base = mimic_calloc(n, sizeof *e.base))) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
    } else {
        for (size_t i = 0; i < n; i++) e.base[i] = a && a->frames == 1 ? a->pos[i] : (float)m->v[i];
    }
    if (rc != MIMIC_OK) goto done;
    if (rms_error) *rms_error = animated ? encoding_rms(a, &e) : 0;
    if (!animated) e.k = 0;
    rc = smooth_normals(m, a && a->frames > 0 ? a->pos : e.base, normals, err);
    if (rc != MIMIC_OK) goto done;
    /* glTF is y-up: a z-up character is turned upright. The encoding is
     * linear, so base, targets and normals rotate alike after it. */
    if (opt && opt->up && opt->up != MIMIC_UP_Y) {
        mimic_reorient_f(e.base, (size_t)m->nv, opt->up, MIMIC_UP_Y);
        mimic_reorient_f(e.targets, (size_t)e.k * m->nv, opt->up, MIMIC_UP_Y);
        mimic_reorient_f(normals, (size_t)m->nv, opt->up, MIMIC_UP_Y);
    }
    for (size_t i = 0; i < (size_t)m->ntri * 3; i++) idx[i] = (uint32_t)m->tri[i];
    double fps = animated && a->fps > 0 ? a->fps : MIMIC_DEFAULT_FPS;
    for (int f = 0; f < F; f++) times[f] = (float)(f / fps);

    size_t nbin = 4 * (2 * n + (size_t)m->ntri * 3 + (size_t)e.k * n +
                       (animated ? (size_t)F * (1 + (size_t)e.k) : 0));
    d.bin = mimic_calloc(nbin, 1);
    d.root = cJSON_CreateObject();
    if (!d.bin || !d.root) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory");
        goto done;
    }
    cJSON *asset = jobj(&d, d.root, "asset");
    jstr(&d, asset, "version", "2.0");
    jstr(&d, asset, "generator", "mimic " MIMIC_VERSION);
    jnum(&d, d.root, "scene", 0);
    cJSON *scene = jobj(&d, jarr(&d, d.root, "scenes"), NULL);
    jnum(&d, jarr(&d, scene, "nodes"), NULL, 0);
    cJSON *node = jobj(&d, jarr(&d, d.root, "nodes"), NULL);
    const char *name = a && a->name[0] ? a->name : "mimic";
    jstr(&d, node, "name", name);
    jnum(&d, node, "mesh", 0);
    d.views = jarr(&d, d.root, "bufferViews");
    d.accessors = jarr(&d, d.root, "accessors");

    cJSON *mesh = jobj(&d, jarr(&d, d.root, "meshes"), NULL);
    jstr(&d, mesh, "name", name);
    cJSON *prim = jobj(&d, jarr(&d, mesh, "primitives"), NULL);
    cJSON *attr = jobj(&d, prim, "attributes");
    jnum(&d, attr, "POSITION", add_accessor(&d, e.base, NULL, (size_t)m->nv, 3, GL_ARRAY_BUFFER, 1));
    jnum(&d, attr, "NORMAL", add_accessor(&d, normals, NULL, (size_t)m->nv, 3, GL_ARRAY_BUFFER, 0));
    if (m->ntri > 0) {
        jnum(&d, prim, "indices", add_accessor(&d, NULL, idx, (size_t)m->ntri * 3, 1,
                                               GL_ELEMENT_ARRAY_BUFFER, 0));
        jnum(&d, prim, "mode", 4);   /* triangles */
    } else {
        jnum(&d, prim, "mode", 0);   /* points */
    }
    if (e.k > 0) {
        cJSON *targets = jarr(&d, prim, "targets");
        cJSON *defaults = jarr(&d, mesh, "weights");
        cJSON *names = jarr(&d, jobj(&d, mesh, "extras"), "targetNames");
        for (int c = 0; c < e.k; c++) {
            cJSON *t = jobj(&d, targets, NULL);
            jnum(&d, t, "POSITION", add_accessor(&d, e.targets + (size_t)c * n, NULL,
                                                 (size_t)m->nv, 3, GL_ARRAY_BUFFER, 1));
            /* The file shows frame 0 where the animation does not play. */
            jflt(&d, defaults, NULL, e.weights[c]);
            char tn[32];
            snprintf(tn, sizeof tn, opt && opt->one_per_frame ? "frame%d" : "pc%d",
                     opt && opt->one_per_frame ? c + 1 : c);
            jstr(&d, names, NULL, tn);
        }
        cJSON *anim = jobj(&d, jarr(&d, d.root, "animations"), NULL);
        jstr(&d, anim, "name", a->name[0] ? a->name : "anim");
        cJSON *sampler = jobj(&d, jarr(&d, anim, "samplers"), NULL);
        jnum(&d, sampler, "input", add_accessor(&d, times, NULL, (size_t)F, 1, 0, 1));
        jnum(&d, sampler, "output", add_accessor(&d, e.weights, NULL, (size_t)F * (size_t)e.k,
                                                 1, 0, 0));
        jstr(&d, sampler, "interpolation", "LINEAR");
        cJSON *chan = jobj(&d, jarr(&d, anim, "channels"), NULL);
        jnum(&d, chan, "sampler", 0);
        cJSON *tgt = jobj(&d, chan, "target");
        jnum(&d, tgt, "node", 0);
        jstr(&d, tgt, "path", "weights");
    }
    jnum(&d, jobj(&d, jarr(&d, d.root, "buffers"), NULL), "byteLength", (double)d.len);
    json = d.oom ? NULL : cJSON_PrintUnformatted(d.root);
    if (!json) {
        rc = mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory building the glTF JSON");
        goto done;
    }
    rc = mimic_glb_write_chunks(path, json, d.bin, d.len, err);
done:
    enc_free(&e);
    free(normals);
    free(times);
    free(idx);
    free(d.bin);
    cJSON_Delete(d.root);
    free(json);
    return rc;
}
