/* Kernels, winding numbers, singularity placement and the MFS analysis. */
#include "check.h"
#include "geometry/farthest_point.h"
#include "geometry/winding_number.h"
#include "harmonic/analysis.h"
#include "harmonic/singularities.h"

/* Icosphere: the icosahedron subdivided `levels` times, radius r, centre c.
 * Vertices are not shared across subdivided edges (a soup of welded-looking
 * triangles would also do), so midpoints are deduplicated by a linear scan. */
typedef struct shape { int nv, ntri; double *v; int *tri; } shape;

static int mid_vertex(shape *s, int a, int b, double r, const double *c)
{
    double m[3];
    for (int k = 0; k < 3; k++) m[k] = 0.5 * (s->v[3 * a + k] + s->v[3 * b + k]) - c[k];
    double l = sqrt(m[0] * m[0] + m[1] * m[1] + m[2] * m[2]);
    for (int k = 0; k < 3; k++) m[k] = c[k] + m[k] * r / l;
    for (int i = 0; i < s->nv; i++)
        if (fabs(s->v[3 * i] - m[0]) + fabs(s->v[3 * i + 1] - m[1]) +
            fabs(s->v[3 * i + 2] - m[2]) < 1e-12) return i;
    memcpy(s->v + 3 * s->nv, m, sizeof m);
    return s->nv++;
}

static shape icosphere(int levels, double r, const double c[3])
{
    static const int f0[20][3] = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11},
        {1, 5, 9}, {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2},
        {3, 2, 6}, {3, 6, 8}, {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    double t = (1.0 + sqrt(5.0)) / 2.0;
    double v0[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
        {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    int ntri = 20;
    for (int l = 0; l < levels; l++) ntri *= 4;
    shape s = {0, 20, calloc((size_t)ntri * 3, sizeof(double)), calloc((size_t)ntri * 3, sizeof(int))};
    for (int i = 0; i < 12; i++) {
        double l = sqrt(v0[i][0] * v0[i][0] + v0[i][1] * v0[i][1] + v0[i][2] * v0[i][2]);
        for (int k = 0; k < 3; k++) s.v[3 * i + k] = c[k] + v0[i][k] * r / l;
    }
    s.nv = 12;
    memcpy(s.tri, f0, sizeof f0);
    for (int l = 0; l < levels; l++) {
        int *nt = calloc((size_t)s.ntri * 12, sizeof(int));
        for (int f = 0; f < s.ntri; f++) {
            int a = s.tri[3 * f], b = s.tri[3 * f + 1], cc = s.tri[3 * f + 2];
            int ab = mid_vertex(&s, a, b, r, c), bc = mid_vertex(&s, b, cc, r, c),
                ca = mid_vertex(&s, cc, a, r, c);
            int q[12] = {a, ab, ca, b, bc, ab, cc, ca, bc, ab, bc, ca};
            memcpy(nt + 12 * f, q, sizeof q);
        }
        free(s.tri);
        s.tri = nt;
        s.ntri *= 4;
    }
    return s;
}

static void shape_free(shape *s) { free(s->v); free(s->tri); }


static const double Q3[4][3] = {{0.7, -0.2, 0.1}, {-0.5, 0.6, 0.3}, {0.2, 0.1, -0.8}, {0.9, 0.9, 0.9}};

/* Central differences have error h²/6·|f'''|; for 1/(4πr) the n-th derivative
 * is bounded by n!/(4π r^(n+1)), so the tolerance follows from the smallest
 * distance to a pole. */
TEST(kernel_derivatives_match_finite_differences)
{
    const int na = 4, nb = na + 4;
    const double x[3] = {0.05, -0.1, 0.2}, h = 1e-4;
    double rmin = 1e9;
    for (int j = 0; j < na; j++) {
        double r = sqrt(pow(x[0] - Q3[j][0], 2) + pow(x[1] - Q3[j][1], 2) + pow(x[2] - Q3[j][2], 2));
        if (r < rmin) rmin = r;
    }
    rmin -= h;
    double tol_g = h * h / 6.0 * 6.0 / (4 * M_PI * pow(rmin, 4)) * 2 + 1e-10;
    double tol_h = h * h / 6.0 * 24.0 / (4 * M_PI * pow(rmin, 5)) * 2 + 1e-9;
    double g[3 * 8], hs[6 * 8], vp[8], vm[8], gp[3 * 8], gm[3 * 8];
    mimic_mfs_gradients(&Q3[0][0], na, x, g);
    mimic_mfs_hessians(&Q3[0][0], na, x, hs);
    static const int ia[6] = {0, 1, 2, 0, 0, 1}, ib[6] = {0, 1, 2, 1, 2, 2};
    double worst_g = 0, worst_h = 0;
    for (int c = 0; c < 3; c++) {
        double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]};
        xp[c] += h;
        xm[c] -= h;
        mimic_mfs_values(&Q3[0][0], na, xp, vp);
        mimic_mfs_values(&Q3[0][0], na, xm, vm);
        mimic_mfs_gradients(&Q3[0][0], na, xp, gp);
        mimic_mfs_gradients(&Q3[0][0], na, xm, gm);
        for (int j = 0; j < nb; j++) {
            double fd = (vp[j] - vm[j]) / (2 * h);
            CHECK_NEAR(g[c * nb + j], fd, tol_g);
            worst_g = fmax(worst_g, fabs(g[c * nb + j] - fd));
        }
        /* Hessian entry (a, b) = ∂/∂x_b of gradient row a. */
        for (int e = 0; e < 6; e++) {
            if (ib[e] != c) continue;
            double w = e < 3 ? 1.0 : sqrt(2.0);
            for (int j = 0; j < nb; j++) {
                double fd = (gp[ia[e] * nb + j] - gm[ia[e] * nb + j]) / (2 * h) * w;
                CHECK_NEAR(hs[e * nb + j], fd, tol_h * w);
                worst_h = fmax(worst_h, fabs(hs[e * nb + j] - fd));
            }
        }
    }
    /* The kernel is harmonic: the Hessian's trace vanishes. */
    for (int j = 0; j < na; j++) CHECK_NEAR(hs[j] + hs[nb + j] + hs[2 * nb + j], 0.0, 1e-12);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  kernel FD: gradient err %.2e (tol %.2e), Hessian err %.2e (tol %.2e)\n",
                worst_g, tol_g, worst_h, tol_h);
}

TEST(winding_number_inside_outside_surface_soup)
{
    const double c0[3] = {0, 0, 0}, c1[3] = {0.4, 0, 0};
    shape a = icosphere(2, 0.5, c0);
    const double in[3] = {0.1, 0.05, -0.2}, out[3] = {0.0, 0.7, 0.0};
    CHECK_NEAR(mimic_winding_number(a.v, a.tri, a.ntri, in), 1.0, 1e-12);
    CHECK_NEAR(mimic_winding_number(a.v, a.tri, a.ntri, out), 0.0, 1e-12);
    /* On the surface: inside faces (at a vertex it would be the solid angle
       the rest of the polyhedron subtends, not 1/2). */
    for (int f = 0; f < a.ntri; f += 37) {
        double fc[3];
        for (int k = 0; k < 3; k++)
            fc[k] = (a.v[3 * a.tri[3 * f] + k] + 2 * a.v[3 * a.tri[3 * f + 1] + k] +
                     a.v[3 * a.tri[3 * f + 2] + k]) / 4.0;
        CHECK_NEAR(mimic_winding_number(a.v, a.tri, a.ntri, fc), 0.5, 1e-9);
    }
    /* Soup of two overlapping spheres (one triangle list, no welding between them). */
    shape b = icosphere(2, 0.5, c1);
    int nv = a.nv + b.nv, nt = a.ntri + b.ntri;
    double *v = calloc((size_t)nv * 3, sizeof *v);
    int *t = calloc((size_t)nt * 3, sizeof *t);
    memcpy(v, a.v, (size_t)a.nv * 3 * sizeof *v);
    memcpy(v + 3 * a.nv, b.v, (size_t)b.nv * 3 * sizeof *v);
    memcpy(t, a.tri, (size_t)a.ntri * 3 * sizeof *t);
    for (int i = 0; i < 3 * b.ntri; i++) t[3 * a.ntri + i] = b.tri[i] + a.nv;
    const double q[4][3] = {{0.2, 0, 0}, {-0.3, 0, 0}, {0.75, 0, 0}, {0.2, 0.6, 0}};
    const double want[4] = {2, 1, 1, 0};
    double w[4];
    CHECK_OK(mimic_winding_numbers(v, t, nt, &q[0][0], 4, 2, w, &e_));
    for (int i = 0; i < 4; i++) CHECK_NEAR(w[i], want[i], 1e-12);
    free(v);
    free(t);
    shape_free(&a);
    shape_free(&b);
}

/* The tree used for many queries on a large mesh (a real, open soup:
 * BCN_Epileptic, 5126 triangles) against the exact sum, at points from the
 * surface outwards: measured max difference 0.014 (order-1 dipoles opened
 * within 4 node radii), so no point farther than 0.02 from 1/2 changes side. */
TEST(winding_number_tree_matches_exact)
{
    mimic_character c;
    CHECK_OK(mimic_load(assimp_model("X/BCN_Epileptic.X"), NULL, &c, &e_));
    const mimic_mesh *m = &c.mesh;
    int nq = getenv("MIMIC_ASAN") ? 200 : 1000;
    double *q = malloc(sizeof(double) * 3 * nq), *w = malloc(sizeof(double) * nq);
    double h = mimic_height(m->v, m->nv, c.up);
    unsigned s = 12345;
    for (int i = 0; i < nq; i++) {
        /* vertices pushed by -5%..+5% of the height along a pseudo-random direction */
        const double *p = m->v + 3 * ((i * 7919) % m->nv);
        for (int k = 0; k < 3; k++) {
            s = s * 1103515245u + 12345u;
            q[3 * i + k] = p[k] + h * 0.05 * ((double)(s >> 8) / (1 << 24) - 0.5) * 2;
        }
    }
    CHECK_OK(mimic_winding_numbers(m->v, m->tri, m->ntri, q, nq, 2, w, &e_));
    double dmax = 0;
    int flips = 0;
    for (int i = 0; i < nq; i++) {
        double ex = mimic_winding_number(m->v, m->tri, m->ntri, q + 3 * i);
        dmax = fmax(dmax, fabs(ex - w[i]));
        if ((ex >= 0.5) != (w[i] >= 0.5) && fabs(ex - 0.5) > 0.02) flips++;
    }
    fprintf(stderr, "winding tree: max |tree - exact| = %.3g over %d points\n", dmax, nq);
    CHECK(dmax < 0.02);
    CHECK(flips == 0);
    free(q);
    free(w);
    mimic_character_free(&c);
}

TEST(farthest_point_sampling_is_uniform_and_skips_duplicates)
{
    /* A 10×10 grid with every point doubled: 100 distinct positions. */
    double p[200 * 3];
    for (int i = 0; i < 200; i++) {
        int g = i % 100;
        p[3 * i] = g % 10;
        p[3 * i + 1] = g / 10;
        p[3 * i + 2] = 0;
    }
    int idx[200], n;
    CHECK_OK(mimic_farthest_point_sample(p, 200, 200, idx, &n, &e_));
    CHECK(n == 100);
    /* The first four samples are the grid's corners. */
    int corners = 0;
    for (int i = 0; i < 4; i++) {
        int g = idx[i] % 100;
        corners += (g == 0 || g == 9 || g == 90 || g == 99);
    }
    CHECK(corners == 4);
}

/* The plain O(n·k) scan the grid of cells must reproduce, tie for tie. */
static int plain_fps(const double *p, int n, int k, int *out)
{
    double *d = calloc((size_t)n, sizeof *d), c[3] = {0, 0, 0};
    for (int i = 0; i < n; i++)
        for (int j = 0; j < 3; j++) c[j] += p[3 * i + j] / n;
    int best = 0, m = 0;
    for (int i = 0; i < n; i++) {
        d[i] = 0;
        for (int j = 0; j < 3; j++) d[i] += (p[3 * i + j] - c[j]) * (p[3 * i + j] - c[j]);
        if (d[i] > d[best]) best = i;
    }
    while (m < k) {
        out[m++] = best;
        int next = -1;
        double far = 0;
        for (int i = 0; i < n; i++) {
            double e = 0;
            for (int j = 0; j < 3; j++) e += (p[3 * i + j] - p[3 * best + j]) * (p[3 * i + j] - p[3 * best + j]);
            if (m == 1 || e < d[i]) d[i] = e;
            if (d[i] > far) far = d[i], next = i;
        }
        if (next < 0) break;
        best = next;
    }
    free(d);
    return m;
}

TEST(farthest_point_sampling_matches_the_plain_scan)
{
    /* A real surface (BCN_Epileptic's raw vertices: seams repeat positions)
     * and a coarse lattice of repeated points (ties everywhere). */
    mimic_character c;
    CHECK_OK(mimic_load(assimp_model("X/BCN_Epileptic.X"), NULL, &c, &e_));
    int n = 3000, k = 1500;
    double *lat = calloc(3 * (size_t)n, sizeof *lat);
    for (int i = 0; i < n; i++) {
        lat[3 * i] = (i * 7) % 11 * 0.25;
        lat[3 * i + 1] = (i * 3) % 13 * 0.5;
        lat[3 * i + 2] = i % 5;
    }
    const double *pts[2] = {c.mesh.v, lat};
    int np[2] = {c.mesh.nv, n};
    for (int s = 0; s < 2; s++) {
        int *a = calloc((size_t)k, sizeof *a), *b = calloc((size_t)k, sizeof *b), nb = 0;
        int na = plain_fps(pts[s], np[s], k, a);
        CHECK_OK(mimic_farthest_point_sample(pts[s], np[s], k, b, &nb, &e_));
        CHECK(na == nb && na > 0);
        CHECK(na == nb && !memcmp(a, b, (size_t)na * sizeof *a));
        free(a);
        free(b);
    }
    free(lat);
    mimic_character_free(&c);
}

TEST(singularities_outside_at_offset)
{
    const double c0[3] = {0.3, -1.0, 2.0};
    shape s = icosphere(3, 2.0, c0);   /* height 4: normalization must scale */
    mimic_harmonic_basis b;
    mimic_basis_options o = {.na = 200, .offset = 0.04};
    CHECK_OK(mimic_harmonic_basis_build(&b, s.v, s.nv, s.tri, s.ntri, &o, &e_));
    CHECK(b.na == 200);
    CHECK(b.nc == 642 || b.nc == 1000);
    CHECK_NEAR(b.scale, 0.25, 1e-12);
    double *vn = calloc((size_t)s.nv * 3, sizeof *vn);
    for (int i = 0; i < s.nv; i++) mimic_harmonic_normalize(&b, s.v + 3 * i, vn + 3 * i);
    double dmin = 1e9, dmax = 0, wmax = -1;
    for (int j = 0; j < b.na; j++) {
        double d2 = 1e9;
        for (int t = 0; t < s.ntri; t++)
            d2 = fmin(d2, mimic_point_triangle_dist2(b.q + 3 * j, vn + 3 * s.tri[3 * t],
                                                     vn + 3 * s.tri[3 * t + 1], vn + 3 * s.tri[3 * t + 2]));
        dmin = fmin(dmin, sqrt(d2));
        dmax = fmax(dmax, sqrt(d2));
        wmax = fmax(wmax, mimic_winding_number(vn, s.tri, s.ntri, b.q + 3 * j));
    }
    CHECK(wmax < 0.5);
    CHECK(dmin >= 0.8 * 0.04 - 1e-12);
    CHECK(dmax <= 0.04 + 1e-12);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  singularities: distance %.4f..%.4f, max winding %.2e\n", dmin, dmax, wmax);
    free(vn);
    mimic_harmonic_basis_free(&b);
    shape_free(&s);
}

/* A lumpy closed body (sphere with a bump field), its basis, and joints inside. */
static shape lumpy(void)
{
    const double c0[3] = {0, 0, 0};
    shape s = icosphere(4, 1.0, c0);
    for (int i = 0; i < s.nv; i++) {
        double *p = s.v + 3 * i;
        double f = 1.0 + 0.25 * sin(3 * p[0]) * cos(2 * p[1]) + 0.3 * p[2] * p[2];
        for (int k = 0; k < 3; k++) p[k] *= f * (k == 1 ? 2.0 : 0.6);
    }
    return s;
}

static const double JOINTS[4][3] = {{0, 0, 0}, {0.1, 0.8, 0}, {-0.1, -0.9, 0.05}, {0.2, 0.3, -0.1}};

/* Rigid and affine frames. The mesh is quantized to multiples of 2^-12 and the
 * first two maps have dyadic coefficients, so their float frames are exactly
 * affine and the fit must reproduce them to double rounding; the third (an
 * oblique rotation) carries float rounding of the frame (~1e-7 of the
 * coordinates), which bounds what any fit can reach. */
TEST(affine_motions_are_exact)
{
    shape s = lumpy();
    for (int i = 0; i < 3 * s.nv; i++) s.v[i] = ldexp(round(ldexp(s.v[i], 12)), -12);
    mimic_harmonic_basis b;
    mimic_basis_options o = {.na = 300};
    CHECK_OK(mimic_harmonic_basis_build(&b, s.v, s.nv, s.tri, s.ntri, &o, &e_));
    mimic_analysis an;
    CHECK_OK(mimic_analysis_prepare(&an, &b, &JOINTS[0][0], 4, 1e-6, &e_));
    mimic_mfs_eval ev;
    CHECK_OK(mimic_mfs_eval_prepare(&ev, &b, s.v, s.nv, &e_));
    double R[3][9] = {{0, 0, 1, 1, 0, 0, 0, 1, 0},                      /* 120° about (1,1,1) */
                      {1.25, 0.375, -0.125, 0, 0.75, 0.25, 0.125, -0.25, 1.5}};  /* affine */
    double ax[3] = {0.3, 0.8, -0.52}, th = 0.9, l = sqrt(0.09 + 0.64 + 0.52 * 0.52);
    for (int k = 0; k < 3; k++) ax[k] /= l;
    double K[9] = {0, -ax[2], ax[1], ax[2], 0, -ax[0], -ax[1], ax[0], 0};
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++) {
            double kk = 0;
            for (int m = 0; m < 3; m++) kk += K[3 * r + m] * K[3 * m + c];
            R[2][3 * r + c] = (r == c) + sin(th) * K[3 * r + c] + (1 - cos(th)) * kk;
        }
    const double t[3] = {0.5, -2.0, 1.0};
    const double tol_v[3] = {1e-8, 1e-8, 1e-6}, tol_j[3] = {1e-6, 1e-6, 1e-4};
    const char *name[3] = {"rigid (exact)", "affine (exact)", "rigid (float-rounded)"};
    float *fr = calloc((size_t)s.nv * 3, sizeof *fr), *fit = calloc((size_t)s.nv * 3, sizeof *fit);
    double *W = calloc((size_t)b.nb * 3, sizeof *W), G[4 * 9], fp[4 * 3];
    for (int m = 0; m < 3; m++) {
        for (int i = 0; i < s.nv; i++)
            for (int r = 0; r < 3; r++) {
                double y = t[r];
                for (int c = 0; c < 3; c++) y += R[m][3 * r + c] * s.v[3 * i + c];
                fr[3 * i + r] = (float)y;
            }
        mimic_analysis_frame(&an, fr, W, G, fp);
        double *y = ev.y;   /* the normalized fit before float rounding */
        mimic_mfs_eval_apply(&ev, W, fit);
        double emax = 0;
        for (int i = 0; i < s.nv; i++)
            for (int k = 0; k < 3; k++)
                emax = fmax(emax, fabs(y[3 * i + k] - ((double)fr[3 * i + k] - b.center[k]) * b.scale));
        CHECK(emax <= tol_v[m]);
        double jmax = 0, pmax = 0;
        for (int p = 0; p < 4; p++)
            for (int r = 0; r < 3; r++) {
                double yp = t[r];
                for (int c = 0; c < 3; c++) {
                    jmax = fmax(jmax, fabs(G[9 * p + 3 * c + r] - R[m][3 * r + c]));
                    yp += R[m][3 * r + c] * JOINTS[p][c];
                }
                pmax = fmax(pmax, fabs(fp[3 * p + r] - (yp - b.center[r]) * b.scale));
            }
        CHECK(jmax <= tol_j[m]);
        CHECK(pmax <= tol_v[m] * 10);
        if (getenv("VERBOSE"))
            fprintf(stderr, "  %s: max vertex error %.2e·height, max Jacobian error %.2e, "
                    "joint image %.2e (rank %d of %d, nc %d)\n", name[m], emax, jmax, pmax,
                    an.rank, b.na, b.nc);
    }
    free(fr);
    free(fit);
    free(W);
    mimic_mfs_eval_free(&ev);
    mimic_analysis_free(&an);
    mimic_harmonic_basis_free(&b);
    shape_free(&s);
}

/* A harmonic field (x²−y², xy + z, and a sum of three kernels with poles
 * outside) sampled on a sphere of radius 1/2, fitted, evaluated inside at
 * radius ≤ 0.45 (interior, not on the collocation points). */
static void harmonic_field(const double *p, double out[3])
{
    static const double poles[3][3] = {{0.9, 0.2, 0.1}, {-0.3, -0.8, 0.4}, {0.1, 0.5, -0.85}};
    out[0] = p[0] * p[0] - p[1] * p[1];
    out[1] = p[0] * p[1] + p[2];
    out[2] = 0;
    for (int j = 0; j < 3; j++) {
        double r = sqrt(pow(p[0] - poles[j][0], 2) + pow(p[1] - poles[j][1], 2) +
                        pow(p[2] - poles[j][2], 2));
        out[2] += 0.1 / r;
    }
}

TEST(harmonic_field_reproduced_inside)
{
    const double c0[3] = {0, 0, 0};
    shape s = icosphere(4, 0.5, c0);   /* 2562 vertices, height 1, centre 0 */
    mimic_harmonic_basis b;
    /* A sphere of radius 1/2 has 3× a character's area per singularity, so the
       offset is raised with the spacing (~0.1): measured interior max error
       2.4e-3 at d 0.04, 6.5e-4 at 0.08, 3.8e-5 at 0.15, 1.1e-6 at 0.3. */
    mimic_basis_options o = {.na = 300, .offset = 0.15};
    CHECK_OK(mimic_harmonic_basis_build(&b, s.v, s.nv, s.tri, s.ntri, &o, &e_));
    /* Interior test points: a 9×9×9 grid clipped to radius 0.45. */
    double pts[729 * 3];
    int np = 0;
    for (int i = 0; i < 729; i++) {
        double p[3] = {(i % 9 - 4) * 0.11, (i / 9 % 9 - 4) * 0.11, (i / 81 - 4) * 0.11};
        if (sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) > 0.45) continue;
        memcpy(pts + 3 * np++, p, sizeof p);
    }
    mimic_analysis an;
    CHECK_OK(mimic_analysis_prepare(&an, &b, pts, np, 1e-6, &e_));
    float *fr = calloc((size_t)s.nv * 3, sizeof *fr);
    for (int i = 0; i < s.nv; i++) {
        double f[3];
        harmonic_field(s.v + 3 * i, f);
        for (int k = 0; k < 3; k++) fr[3 * i + k] = (float)f[k];
    }
    double *W = calloc((size_t)b.nb * 3, sizeof *W), *G = calloc((size_t)np * 9, sizeof *G),
           *fp = calloc((size_t)np * 3, sizeof *fp);
    mimic_analysis_frame(&an, fr, W, G, fp);
    double emax = 0, esum = 0;
    for (int p = 0; p < np; p++) {
        double f[3];
        harmonic_field(pts + 3 * p, f);
        for (int k = 0; k < 3; k++) {
            double e = fabs(fp[3 * p + k] - f[k]);
            emax = fmax(emax, e);
            esum += e;
        }
    }
    /* Field values are O(0.3); measured mean 2.3e-6, max 3.8e-5. */
    CHECK(emax < 6e-5);
    CHECK(esum / (3 * np) < 4e-6);
    if (getenv("VERBOSE"))
        fprintf(stderr, "  harmonic field: %d interior points, mean error %.2e, max %.2e; "
                "nc %d, nb %d\n", np, esum / (3 * np), emax,
                b.nc, b.nb);
    free(fr);
    free(W);
    free(G);
    free(fp);
    mimic_analysis_free(&an);
    mimic_harmonic_basis_free(&b);
    shape_free(&s);
}

int main(void)
{
    RUN(kernel_derivatives_match_finite_differences);
    RUN(winding_number_inside_outside_surface_soup);
    RUN(winding_number_tree_matches_exact);
    RUN(farthest_point_sampling_is_uniform_and_skips_duplicates);
    RUN(farthest_point_sampling_matches_the_plain_scan);
    RUN(singularities_outside_at_offset);
    RUN(affine_motions_are_exact);
    RUN(harmonic_field_reproduced_inside);
    DONE("test_harmonic");
}
