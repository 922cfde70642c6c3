#include "harmonic/singularities.h"
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include "geometry/bvh.h"
#include "geometry/farthest_point.h"
#include "geometry/winding_number.h"
#include "util/util.h"

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static double seg_dist2(const double p[3], const double a[3], const double b[3])
{
    double ab[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    double ap[3] = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
    double l2 = dot3(ab, ab), t = l2 > 0.0 ? dot3(ap, ab) / l2 : 0.0;
    t = t < 0.0 ? 0.0 : t > 1.0 ? 1.0 : t;
    double d[3] = {ap[0] - t * ab[0], ap[1] - t * ab[1], ap[2] - t * ab[2]};
    return dot3(d, d);
}

/* Ericson, Real-Time Collision Detection §5.1.5, by Voronoi regions. */
double mimic_point_triangle_dist2(const double p[3], const double a[3], const double b[3],
                                  const double c[3])
{
    double ab[3], ac[3], ap[3], bp[3], cp[3];
    for (int k = 0; k < 3; k++) {
        ab[k] = b[k] - a[k];
        ac[k] = c[k] - a[k];
        ap[k] = p[k] - a[k];
        bp[k] = p[k] - b[k];
        cp[k] = p[k] - c[k];
    }
    double d1 = dot3(ab, ap), d2 = dot3(ac, ap), d3 = dot3(ab, bp), d4 = dot3(ac, bp);
    double d5 = dot3(ab, cp), d6 = dot3(ac, cp);
    double va = d3 * d6 - d5 * d4, vb = d5 * d2 - d1 * d6, vc = d1 * d4 - d3 * d2;
    double n[3] = {ab[1] * ac[2] - ab[2] * ac[1], ab[2] * ac[0] - ab[0] * ac[2],
                   ab[0] * ac[1] - ab[1] * ac[0]};
    double n2 = dot3(n, n);
    if (va > 0.0 && vb > 0.0 && vc > 0.0 && n2 > 0.0) {
        /* Projection falls inside the face: distance to the plane. */
        double h = dot3(ap, n);
        return h * h / n2;
    }
    /* Otherwise (or degenerate) the closest point is on an edge. */
    double e0 = seg_dist2(p, a, b), e1 = seg_dist2(p, b, c), e2 = seg_dist2(p, c, a);
    double m = e0 < e1 ? e0 : e1;
    return m < e2 ? m : e2;
}

/* 1 if some triangle is closer to x than sqrt(thr2). The BVH finds the
 * nearest triangle (its radius a little wider than thr: Embree culls in
 * single precision); the decision is this file's own distance. */
static int near_surface(const mimic_bvh *b, const double *v, const int *tri, const double x[3],
                        double thr, double thr2)
{
    int t;
    if (!mimic_bvh_closest(b, x, thr * (1 + 1e-5), NULL, &t, NULL, NULL)) return 0;
    return mimic_point_triangle_dist2(x, v + 3 * tri[3 * t], v + 3 * tri[3 * t + 1], v + 3 * tri[3 * t + 2]) <
           thr2;
}

/* Collocation points per singularity point. Measured (singularities.h,
 * mrfixit idle self-retarget, analysis / retarget mean % of the height):
 * 2: 0.52 / 0.74, 3: 0.43 / 0.66, 5: 0.43 / 0.68; 3 and 5 tie, and the
 * other defaults (na, d, the synthesis weights) were measured at 5. */
#define NC_FACTOR 5.0

mimic_result mimic_harmonic_basis_build(mimic_harmonic_basis *b, const double *v, int nv,
                                        const int *tri, int ntri,
                                        const mimic_basis_options *opt, mimic_error *err)
{
    memset(b, 0, sizeof *b);
    mimic_basis_options o = opt ? *opt : (mimic_basis_options){0};
    if (o.na <= 0) o.na = MIMIC_DEFAULT_SINGULARITIES;
    if (o.offset <= 0.0) o.offset = MIMIC_DEFAULT_OFFSET;
    if (o.nc_factor <= 0.0) o.nc_factor = NC_FACTOR;
    if (o.threads <= 0) o.threads = MIMIC_DEFAULT_THREADS;
    if (nv < 4 || nv > MIMIC_MAX_COUNT || ntri < 1 || ntri > MIMIC_MAX_COUNT ||
        o.na > MIMIC_MAX_COUNT / 64 || o.nc_factor > 1000.0)
        return mimic_fail(err, MIMIC_ERR_USAGE,
                          "harmonic basis: needs at least 4 vertices and 1 triangle "
                          "(got %d, %d)", nv, ntri);
    for (int i = 0; i < 3 * ntri; i++)
        if (tri[i] < 0 || tri[i] >= nv)
            return mimic_fail(err, MIMIC_ERR_USAGE, "harmonic basis: triangle %d has vertex %d "
                              "of %d", i / 3, tri[i], nv);
    if (!mimic_all_finite_d(v, (size_t)nv * 3))
        return mimic_fail(err, MIMIC_ERR_INPUT, "harmonic basis: non-finite vertex position");

    double lo[3], hi[3];
    for (int k = 0; k < 3; k++) lo[k] = hi[k] = v[k];
    for (int i = 1; i < nv; i++)
        for (int k = 0; k < 3; k++) {
            if (v[3 * i + k] < lo[k]) lo[k] = v[3 * i + k];
            if (v[3 * i + k] > hi[k]) hi[k] = v[3 * i + k];
        }
    double height = o.height;
    if (height <= 0.0)
        for (int k = 0; k < 3; k++)
            if (hi[k] - lo[k] > height) height = hi[k] - lo[k];
    if (!(height > 0.0) || !isfinite(height))
        return mimic_fail(err, MIMIC_ERR_INPUT, "harmonic basis: mesh has zero extent");
    for (int k = 0; k < 3; k++) {
        b->center[k] = 0.5 * (lo[k] + hi[k]);
        b->bmin[k] = (lo[k] - b->center[k]) / height;
        b->bmax[k] = (hi[k] - b->center[k]) / height;
    }
    b->height = height;
    b->scale = 1.0 / height;
    b->nv = nv;
    b->offset = o.offset;

    mimic_result rc = MIMIC_ERR_INTERNAL;
    mimic_bvh bvh = {0};
    int nbase = nv + ntri;
    int ncand_max = 6 * o.na;
    double *vn = mimic_calloc((size_t)nv * 3, sizeof *vn);
    double *vnorm = mimic_calloc((size_t)nv * 3, sizeof *vnorm);
    double *base = mimic_calloc((size_t)nbase * 3, sizeof *base);
    double *bnorm = mimic_calloc((size_t)nbase * 3, sizeof *bnorm);
    int *pick = mimic_calloc((size_t)(ncand_max > nbase ? ncand_max : nbase), sizeof *pick);
    double *cand = mimic_calloc((size_t)ncand_max * 2 * 3, sizeof *cand);
    double *wn = mimic_calloc((size_t)ncand_max * 2, sizeof *wn);
    if (!vn || !vnorm || !base || !bnorm || !pick || !cand || !wn) {
        mimic_fail(err, rc, "out of memory (harmonic basis of %d vertices)", nv);
        goto done;
    }
    for (int i = 0; i < nv; i++)
        mimic_harmonic_normalize(b, v + 3 * i, vn + 3 * i);

    /* Area-weighted vertex normals, face normals at centroids. */
    for (int t = 0; t < ntri; t++) {
        const int *f = tri + 3 * t;
        const double *a = vn + 3 * f[0], *p1 = vn + 3 * f[1], *p2 = vn + 3 * f[2];
        double e1[3] = {p1[0] - a[0], p1[1] - a[1], p1[2] - a[2]};
        double e2[3] = {p2[0] - a[0], p2[1] - a[1], p2[2] - a[2]};
        double n[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                       e1[0] * e2[1] - e1[1] * e2[0]};
        double *bc = base + 3 * (nv + t), *bn = bnorm + 3 * (nv + t);
        for (int k = 0; k < 3; k++) {
            for (int j = 0; j < 3; j++) vnorm[3 * f[j] + k] += n[k];
            bc[k] = (a[k] + p1[k] + p2[k]) / 3.0;
            bn[k] = n[k];
        }
    }
    memcpy(base, vn, (size_t)nv * 3 * sizeof *base);
    memcpy(bnorm, vnorm, (size_t)nv * 3 * sizeof *bnorm);

    int nsel;
    if (mimic_farthest_point_sample(base, nbase, ncand_max, pick, &nsel, err) != MIMIC_OK ||
        mimic_bvh_build(&bvh, vn, nv, tri, ntri, err) != MIMIC_OK)
        goto done;
    double d = o.offset, thr = 0.8 * d;
    int ncand = 0;
    for (int s = 0; s < nsel; s++) {
        const double *p = base + 3 * pick[s], *n = bnorm + 3 * pick[s];
        double l = sqrt(dot3(n, n));
        if (!(l > 0.0)) continue;
        for (int side = -1; side <= 1; side += 2) {
            double *x = cand + 3 * ncand;
            for (int k = 0; k < 3; k++) x[k] = p[k] + side * d * n[k] / l;
            if (!near_surface(&bvh, vn, tri, x, thr, thr * thr)) ncand++;
        }
    }
    if (mimic_winding_numbers(vn, tri, ntri, cand, ncand, o.threads, wn, err) != MIMIC_OK)
        goto done;
    int nout = 0;
    for (int i = 0; i < ncand; i++)
        if (wn[i] < 0.5) {
            memmove(cand + 3 * nout, cand + 3 * i, 3 * sizeof *cand);
            nout++;
        }
    if (nout < 4) {
        rc = mimic_fail(err, MIMIC_ERR_INPUT, "harmonic basis: only %d points found outside "
                        "the mesh at offset %g", nout, d);
        goto done;
    }
    int na;
    if (mimic_farthest_point_sample(cand, nout, o.na, pick, &na, err) != MIMIC_OK) goto done;
    b->q = mimic_calloc((size_t)na * 3, sizeof *b->q);
    int ncw = (int)fmin((double)nv, ceil(o.nc_factor * na));
    b->coll = mimic_calloc((size_t)ncw, sizeof *b->coll);
    if (!b->q || !b->coll) {
        mimic_fail(err, rc, "out of memory (harmonic basis)");
        goto done;
    }
    b->na = na;
    b->nb = na + 4;
    for (int i = 0; i < na; i++) memcpy(b->q + 3 * i, cand + 3 * pick[i], 3 * sizeof *b->q);
    if (mimic_farthest_point_sample(vn, nv, ncw, b->coll, &b->nc, err) != MIMIC_OK) goto done;
    b->c = mimic_calloc((size_t)b->nc * 3, sizeof *b->c);
    if (!b->c) {
        mimic_fail(err, rc, "out of memory (harmonic basis)");
        goto done;
    }
    for (int i = 0; i < b->nc; i++) memcpy(b->c + 3 * i, vn + 3 * b->coll[i], 3 * sizeof *b->c);
    rc = MIMIC_OK;
done:
    mimic_bvh_free(&bvh);
    free(vn);
    free(vnorm);
    free(base);
    free(bnorm);
    free(pick);
    free(cand);
    free(wn);
    if (rc != MIMIC_OK) mimic_harmonic_basis_free(b);
    return rc;
}
