/* Embree-backed closest point, ray and segment queries. Embree works in
 * float; the closest point itself is recomputed in double from our copy of
 * the positions, so only the culling is in single precision (the query radius
 * is padded to cover its rounding). */
#include "geometry/bvh.h"
#include <embree3/rtcore.h>
#include <float.h>
#include <math.h>
#include <string.h>
#include <stdlib.h>
#include "util/util.h"

static void sub3(const double a[3], const double b[3], double o[3]) {
    o[0] = a[0] - b[0]; o[1] = a[1] - b[1]; o[2] = a[2] - b[2];
}
static double dot3(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* Closest point on segment a→b to p: parameter in [0,1]. */
static double seg_param(const double p[3], const double a[3], const double b[3]) {
    double ab[3], ap[3];
    sub3(b, a, ab); sub3(p, a, ap);
    double l2 = dot3(ab, ab);
    if (!(l2 > 0)) return 0;
    double t = dot3(ap, ab) / l2;
    return t < 0 ? 0 : t > 1 ? 1 : t;
}

static double finish(const double p[3], const double a[3], const double b[3], const double c[3],
                     double u, double v, double w, double q[3], double bary[3]) {
    bary[0] = u; bary[1] = v; bary[2] = w;
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        q[k] = u * a[k] + v * b[k] + w * c[k];
        d2 += (p[k] - q[k]) * (p[k] - q[k]);
    }
    return d2;
}

double mimic_closest_on_triangle(const double p[3], const double a[3], const double b[3],
                                 const double c[3], double q[3], double bary[3]) {
    /* Ericson, Real-Time Collision Detection §5.1.5: Voronoi regions. */
    double ab[3], ac[3], ap[3], bp[3], cp[3];
    sub3(b, a, ab); sub3(c, a, ac); sub3(p, a, ap);
    double d1 = dot3(ab, ap), d2 = dot3(ac, ap);
    if (d1 <= 0 && d2 <= 0) return finish(p, a, b, c, 1, 0, 0, q, bary);
    sub3(p, b, bp);
    double d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    if (d3 >= 0 && d4 <= d3) return finish(p, a, b, c, 0, 1, 0, q, bary);
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0 && d1 - d3 > 0) {
        double v = d1 / (d1 - d3);
        return finish(p, a, b, c, 1 - v, v, 0, q, bary);
    }
    sub3(p, c, cp);
    double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    if (d6 >= 0 && d5 <= d6) return finish(p, a, b, c, 0, 0, 1, q, bary);
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0 && d2 - d6 > 0) {
        double w = d2 / (d2 - d6);
        return finish(p, a, b, c, 1 - w, 0, w, q, bary);
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0 && (d4 - d3) + (d5 - d6) > 0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return finish(p, a, b, c, 0, 1 - w, w, q, bary);
    }
    double den = va + vb + vc;
    if (den > 0 && isfinite(den)) {
        double v = vb / den, w = vc / den;
        return finish(p, a, b, c, 1 - v - w, v, w, q, bary);
    }
    /* Degenerate (collinear) triangle: best of the three edges. */
    double best = DBL_MAX, t, qq[3], bb[3];
    t = seg_param(p, a, b);
    double e = finish(p, a, b, c, 1 - t, t, 0, qq, bb);
    if (e < best) { best = e; memcpy(q, qq, sizeof qq); memcpy(bary, bb, sizeof bb); }
    t = seg_param(p, b, c);
    e = finish(p, a, b, c, 0, 1 - t, t, qq, bb);
    if (e < best) { best = e; memcpy(q, qq, sizeof qq); memcpy(bary, bb, sizeof bb); }
    t = seg_param(p, a, c);
    e = finish(p, a, b, c, 1 - t, 0, t, qq, bb);
    if (e < best) { best = e; memcpy(q, qq, sizeof qq); memcpy(bary, bb, sizeof bb); }
    return best;
}

static void upload(mimic_bvh *b) {
    for (int i = 0; i < b->nv; i++)
        for (int k = 0; k < 3; k++) b->fv[4 * (size_t)i + k] = (float)b->v[3 * (size_t)i + k];
}

mimic_result mimic_bvh_build(mimic_bvh *b, const double *v, int nv, const int *tri, int ntri,
                             mimic_error *err) {
    memset(b, 0, sizeof *b);
    if (nv < 0 || ntri < 0 || nv > MIMIC_MAX_COUNT || ntri > MIMIC_MAX_COUNT)
        return mimic_fail(err, MIMIC_ERR_USAGE, "bvh: bad counts (%d vertices, %d triangles)", nv, ntri);
    for (size_t i = 0; i < 3 * (size_t)ntri; i++)
        if (tri[i] < 0 || tri[i] >= nv)
            return mimic_fail(err, MIMIC_ERR_INPUT, "bvh: triangle %zu uses vertex %d of %d",
                              i / 3, tri[i], nv);
    if (!mimic_all_finite_d(v, 3 * (size_t)nv))
        return mimic_fail(err, MIMIC_ERR_INPUT, "bvh: non-finite vertex position");
    b->nv = nv; b->ntri = ntri;
    b->v = mimic_calloc(3 * (size_t)nv, sizeof *b->v);
    b->tri = mimic_calloc(3 * (size_t)ntri, sizeof *b->tri);
    if (!b->v || !b->tri) { mimic_bvh_free(b); return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory"); }
    memcpy(b->v, v, 3 * (size_t)nv * sizeof *v);
    memcpy(b->tri, tri, 3 * (size_t)ntri * sizeof *tri);
    RTCDevice dev = rtcNewDevice("threads=1");
    if (!dev) { mimic_bvh_free(b); return mimic_fail(err, MIMIC_ERR_INTERNAL, "embree: cannot create a device"); }
    b->device = dev;
    RTCScene scene = rtcNewScene(dev);
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    /* Embree reads 16 bytes per vertex: allocate it the padded buffer. */
    float *fv = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        4 * sizeof(float), (size_t)(nv > 0 ? nv : 1));
    unsigned *fi = rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                           3 * sizeof(unsigned), (size_t)(ntri > 0 ? ntri : 1));
    if (!scene || !g || !fv || !fi) {
        if (g) rtcReleaseGeometry(g);
        if (scene) rtcReleaseScene(scene);
        mimic_bvh_free(b);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "embree: cannot allocate the scene");
    }
    b->fv = fv;
    upload(b);
    if (ntri == 0) { fi[0] = fi[1] = fi[2] = 0; } /* never attached below */
    for (size_t i = 0; i < 3 * (size_t)ntri; i++) fi[i] = (unsigned)tri[i];
    rtcCommitGeometry(g);
    if (ntri > 0) rtcAttachGeometryByID(scene, g, 0);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    rtcCommitScene(scene);
    b->scene = scene;
    b->geom = g;
    return MIMIC_OK;
}

void mimic_bvh_update(mimic_bvh *b, const double *v) {
    memcpy(b->v, v, 3 * (size_t)b->nv * sizeof *v);
    upload(b);
    rtcUpdateGeometryBuffer((RTCGeometry)b->geom, RTC_BUFFER_TYPE_VERTEX, 0);
    rtcCommitGeometry((RTCGeometry)b->geom);
    rtcCommitScene((RTCScene)b->scene);
}

void mimic_bvh_free(mimic_bvh *b) {
    if (!b) return;
    if (b->geom) rtcReleaseGeometry((RTCGeometry)b->geom);
    if (b->scene) rtcReleaseScene((RTCScene)b->scene);
    if (b->device) rtcReleaseDevice((RTCDevice)b->device);
    free(b->v);
    free(b->tri);
    memset(b, 0, sizeof *b);
}

typedef struct closest_ctx {
    const mimic_bvh *b;
    double p[3];
    double best_d2;
    int best_tri;
    double q[3], bary[3];
} closest_ctx;

static bool closest_cb(struct RTCPointQueryFunctionArguments *args) {
    closest_ctx *c = args->userPtr;
    int t = (int)args->primID;
    const int *f = c->b->tri + 3 * (size_t)t;
    double q[3], bary[3];
    double d2 = mimic_closest_on_triangle(c->p, c->b->v + 3 * (size_t)f[0], c->b->v + 3 * (size_t)f[1],
                                          c->b->v + 3 * (size_t)f[2], q, bary);
    if (d2 < c->best_d2) {
        c->best_d2 = d2;
        c->best_tri = t;
        memcpy(c->q, q, sizeof q);
        memcpy(c->bary, bary, sizeof bary);
        /* Pad for the float culling boxes. */
        float r = (float)(sqrt(d2) * (1 + 1e-5)) + 1e-6f * (fabsf(args->query->x) +
                  fabsf(args->query->y) + fabsf(args->query->z) + 1);
        if (r < args->query->radius) args->query->radius = r;
        return true;
    }
    return false;
}

int mimic_bvh_closest(const mimic_bvh *b, const double p[3], double max_dist, double out_p[3],
                      int *out_tri, double out_bary[3], double *out_dist) {
    if (b->ntri == 0) return 0;
    closest_ctx c = { .b = b, .p = { p[0], p[1], p[2] }, .best_tri = -1 };
    c.best_d2 = max_dist > 0 ? max_dist * max_dist : DBL_MAX;
    struct RTCPointQuery q = { (float)p[0], (float)p[1], (float)p[2], 0.0f,
                               max_dist > 0 ? (float)(max_dist * (1 + 1e-5)) + 1e-6f : INFINITY };
    struct RTCPointQueryContext qc;
    rtcInitPointQueryContext(&qc);
    rtcPointQuery((RTCScene)b->scene, &q, &qc, closest_cb, &c);
    if (c.best_tri < 0) return 0;
    if (out_p) memcpy(out_p, c.q, sizeof c.q);
    if (out_tri) *out_tri = c.best_tri;
    if (out_bary) memcpy(out_bary, c.bary, sizeof c.bary);
    if (out_dist) *out_dist = sqrt(c.best_d2);
    return 1;
}

int mimic_bvh_ray(const mimic_bvh *b, const double o[3], const double d[3], double tmin,
                  double tmax, double *t, int *tri) {
    if (b->ntri == 0 || !(tmax > tmin)) return 0;
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRayHit rh;
    memset(&rh, 0, sizeof rh);
    rh.ray.org_x = (float)o[0]; rh.ray.org_y = (float)o[1]; rh.ray.org_z = (float)o[2];
    rh.ray.dir_x = (float)d[0]; rh.ray.dir_y = (float)d[1]; rh.ray.dir_z = (float)d[2];
    rh.ray.tnear = (float)tmin;
    rh.ray.tfar = (float)tmax;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1((RTCScene)b->scene, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return 0;
    if (t) *t = rh.ray.tfar;
    if (tri) *tri = (int)rh.hit.primID;
    return 1;
}

int mimic_bvh_segment_hits(const mimic_bvh *b, const double a[3], const double c[3], double eps) {
    double d[3];
    sub3(c, a, d);
    double len = sqrt(dot3(d, d));
    if (!(len > 2 * eps)) return 0;
    for (int k = 0; k < 3; k++) d[k] /= len;
    return mimic_bvh_ray(b, a, d, eps, len - eps, NULL, NULL);
}
