/* Synthesis: the target's harmonic map from the source's Jacobians, and the
 * self-retarget (target = source) on a real rigged clip. */
#include "check.h"
#include "harmonic/singularities.h"
#include "synthesis/synthesis.h"

TEST(bone_points_along_segments)
{
    const double j[3][3] = {{0, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    const int parent[3] = {-1, 0, 1};
    double *p;
    int *bo, np, nbo;
    CHECK_OK(mimic_bone_points(&j[0][0], parent, 3, 2, &p, &np, &bo, &nbo, &e_));
    CHECK(np == 7 && nbo == 2);
    CHECK(bo[0] == 0 && bo[1] == 1 && bo[2] == 1 && bo[3] == 2);
    CHECK_NEAR(p[3 * 3 + 1], 1.0 / 3.0, 1e-15);   /* first interior point of bone 0→1 */
    CHECK_NEAR(p[3 * 6 + 0], 2.0 / 3.0, 1e-15);   /* last interior point of bone 1→2 */
    free(p);
    free(bo);
    const int bad[3] = {-1, 5, 1};
    mimic_error e = {{0}};
    CHECK(mimic_bone_points(&j[0][0], bad, 3, 1, &p, &np, &bo, &nbo, &e) == MIMIC_ERR_USAGE);
}

/* mrfixit's idle clip, loaded and baked once for all cases. */
static mimic_character fix;
static mimic_anim fix_anim;
static int fix_loaded;

static int load_fixit(void)
{
    if (fix_loaded) return fix_loaded > 0;
    fix_loaded = -1;
    mimic_error e = {{0}};
    if (mimic_load(assimp_model("IQM/mrfixit.iqm"), NULL, &fix, &e) != MIMIC_OK ||
        fix.nclips < 1 || fix.skel.njoints < 2 ||
        mimic_bake_clip(&fix, &fix.clips[0], 0, &fix_anim, &e) != MIMIC_OK) {
        fprintf(stderr, "mrfixit: %s\n", e.msg);
        return 0;
    }
    fix_loaded = 1;
    return 1;
}

typedef struct rt_case {
    const double *v;            /* source mesh (NULL: mrfixit's) and its frames */
    int nv, ntri;
    const int *tri;
    const float *frames;
    int nframes;
    double scale, shift[3];     /* target = scale · source + shift */
    int block;                  /* add the collocation rows as an extension block */
    int stride, max_frames;
} rt_case;

typedef struct rt_result {
    double mean, max;           /* synthesis error, fraction of the target height */
    double amean, amax;         /* analysis alone, fraction of the source height */
    double rest;                /* max error on the rest pose */
    int frames;
} rt_result;

/* Retargets the clip from mrfixit to a similar copy of itself (same basis
 * layout, joints, bones). */
static rt_result retarget_case(const rt_case *rc)
{
    rt_result res = {0};
    const mimic_character *c = &fix;
    const double *V = rc->v ? rc->v : c->mesh.v;
    const int *TRI = rc->v ? rc->tri : c->mesh.tri;
    const float *FR = rc->v ? rc->frames : fix_anim.pos;
    int nframes = rc->v ? rc->nframes : fix_anim.frames, ntri = rc->v ? rc->ntri : c->mesh.ntri;
    int nv = rc->v ? rc->nv : c->mesh.nv, m = c->skel.njoints, up = mimic_up_axis(c->up), root = -1;
    double *jp = calloc((size_t)m * 3, sizeof *jp), *tj = calloc((size_t)m * 3, sizeof *tj);
    double *tv = calloc((size_t)nv * 3, sizeof *tv);
    int *parent = calloc((size_t)m, sizeof *parent);
    for (int j = 0; j < m; j++) {
        for (int k = 0; k < 3; k++) {
            jp[3 * j + k] = c->skel.joints[j].pos[k];
            tj[3 * j + k] = rc->scale * jp[3 * j + k] + rc->shift[k];
        }
        parent[j] = c->skel.joints[j].parent;
        if (parent[j] < 0 && root < 0) root = j;
    }
    for (int i = 0; i < 3 * nv; i++) tv[i] = rc->scale * V[i] + rc->shift[i % 3];
    double h = mimic_height(V, nv, c->up);
    mimic_harmonic_basis sb = {0}, tb = {0};
    mimic_basis_options o = {.height = h};
    CHECK_OK(mimic_harmonic_basis_build(&sb, V, nv, TRI, ntri, &o, &e_));
    o.height = rc->scale * h;
    CHECK_OK(mimic_harmonic_basis_build(&tb, tv, nv, TRI, ntri, &o, &e_));
    double *pts, *tpts;
    int *bones, *tbones, np, nbones;
    CHECK_OK(mimic_bone_points(jp, parent, m, MIMIC_BONE_SAMPLES, &pts, &np, &bones, &nbones, &e_));
    CHECK_OK(mimic_bone_points(tj, parent, m, MIMIC_BONE_SAMPLES, &tpts, &np, &tbones, &nbones, &e_));
    mimic_analysis an = {0};
    CHECK_OK(mimic_analysis_prepare(&an, &sb, pts, np, 0, &e_));
    mimic_mfs_eval ev = {0};
    CHECK_OK(mimic_mfs_eval_prepare(&ev, &sb, V, nv, &e_));
    mimic_synthesis_setup st = {&tb, tv, nv, tpts, np, tbones, nbones, root, up, mimic_up_sign(c->up)};
    mimic_synthesis sy = {0};
    CHECK_OK(mimic_synthesis_prepare(&sy, &st, &an, NULL, &e_));
    double *R = NULL, *brhs = NULL;
    if (rc->block) {
        R = calloc((size_t)tb.nc * tb.nb, sizeof *R);
        brhs = calloc((size_t)tb.nc * 3, sizeof *brhs);
        for (int i = 0; i < tb.nc; i++) mimic_mfs_values(tb.q, tb.na, tb.c + 3 * i, R + (size_t)i * tb.nb);
        int id = -1;
        CHECK_OK(mimic_synthesis_add_rows(&sy, R, tb.nc, 10.0, &id, &e_));
        CHECK(id == 0);
    }
    CHECK_OK(mimic_synthesis_factor(&sy, &e_));
    mimic_error e = {{0}};
    CHECK(mimic_synthesis_add_rows(&sy, R ? R : tv, 1, 1.0, NULL, &e) == MIMIC_ERR_USAGE);

    int nb = sb.nb;
    float *out = calloc((size_t)nv * 3, sizeof *out), *fit = calloc((size_t)nv * 3, sizeof *fit);
    double *W = calloc((size_t)nb * 3, sizeof *W), *G = calloc((size_t)np * 9, sizeof *G),
           *fp = calloc((size_t)np * 3, sizeof *fp);
    const double *const rhs_list[1] = {brhs};
    float *fr = calloc((size_t)nv * 3, sizeof *fr);
    /* Rest pose first: the identity map meets every term exactly. */
    for (int i = 0; i < 3 * nv; i++) fr[i] = (float)V[i];
    for (int k = -1; k < nframes && res.frames < rc->max_frames; k += (k < 0 ? 1 : rc->stride)) {
        const float *P = k < 0 ? fr : FR + (size_t)k * nv * 3;
        if (brhs)
            for (int i = 0; i < tb.nc; i++)
                for (int d = 0; d < 3; d++)
                    brhs[3 * i + d] = (rc->scale * P[3 * tb.coll[i] + d] + rc->shift[d] -
                                       tb.center[d]) * tb.scale;
        mimic_analysis_frame(&an, P, W, G, fp);
        CHECK_OK(mimic_synthesis_frame(&sy, W, fp, rc->block ? rhs_list : NULL, NULL, &e_));
        mimic_mfs_eval_apply(&sy.eval, sy.Wt, out);
        mimic_mfs_eval_apply(&ev, W, fit);
        double sum = 0, emax = 0, asum = 0, amax = 0;
        for (int i = 0; i < nv; i++) {
            double e2 = 0, a2 = 0;
            for (int d = 0; d < 3; d++) {
                e2 += pow((double)out[3 * i + d] - (rc->scale * P[3 * i + d] + rc->shift[d]), 2);
                a2 += pow((double)fit[3 * i + d] - P[3 * i + d], 2);
            }
            sum += sqrt(e2);
            asum += sqrt(a2);
            emax = fmax(emax, sqrt(e2));
            amax = fmax(amax, sqrt(a2));
        }
        if (k < 0) {
            res.rest = emax / tb.height;
            continue;
        }
        res.frames++;
        res.mean += sum / nv / tb.height;
        res.amean += asum / nv / h;
        res.max = fmax(res.max, emax / tb.height);
        res.amax = fmax(res.amax, amax / h);
    }
    if (res.frames) {
        res.mean /= res.frames;
        res.amean /= res.frames;
    }
    fprintf(stderr, "  mrfixit → %s%s: %d frames, %d vertices, %d joints, %d points, na %d, "
            "nc %d, rank %d\n    analysis alone: mean %.3f%% max %.3f%% of height; retarget: "
            "mean %.3f%% max %.3f%%; rest pose %.1e\n", rc->scale == 1 ? "itself" : "scaled copy",
            rc->block ? " + collocation block" : "", res.frames, nv, m, np, sb.na, sb.nc, an.rank,
            100 * res.amean, 100 * res.amax, 100 * res.mean, 100 * res.max, res.rest);
    free(fr); free(out); free(fit); free(W); free(G); free(fp); free(R); free(brhs);
    free(pts); free(tpts); free(bones); free(tbones); free(jp); free(tj); free(tv); free(parent);
    mimic_synthesis_free(&sy);
    mimic_mfs_eval_free(&ev);
    mimic_analysis_free(&an);
    mimic_harmonic_basis_free(&sb);
    mimic_harmonic_basis_free(&tb);
    return res;
}

/* mrfixit with every triangle split into 9 (a soup: each triangle gets its own
 * 7 new vertices, positions and frames interpolated barycentrically), about
 * 22.8K vertices, the size the speed target names (its timing: make bench). */
TEST(retarget_at_20k_vertices)
{
    if (!load_fixit()) { CHECK(!"mrfixit.iqm loads and bakes"); return; }
    ASAN_SKIP("22.8K vertices: slow at -O1");
    const mimic_mesh *ms = &fix.mesh;
    const int nf = 20, n0 = ms->nv;
    int nv = n0 + 7 * ms->ntri, ntri = 9 * ms->ntri;
    double *v = calloc((size_t)nv * 3, sizeof *v);
    int *tri = calloc((size_t)ntri * 3, sizeof *tri);
    float *fr = calloc((size_t)nf * nv * 3, sizeof *fr);
    memcpy(v, ms->v, (size_t)n0 * 3 * sizeof *v);
    for (int k = 0; k < nf; k++)
        memcpy(fr + (size_t)k * nv * 3, fix_anim.pos + (size_t)k * n0 * 3, (size_t)n0 * 3 * sizeof *fr);
    int nn = n0, nt = 0;
    for (int t = 0; t < ms->ntri; t++) {
        const int *f = ms->tri + 3 * t;
        int id[4][4];   /* id[i][j]: grid point (i, j, 3-i-j)/3 */
        for (int i = 0; i <= 3; i++)
            for (int j = 0; i + j <= 3; j++) {
                int kk = 3 - i - j;
                if (i == 3) { id[i][j] = f[0]; continue; }
                if (j == 3) { id[i][j] = f[1]; continue; }
                if (kk == 3) { id[i][j] = f[2]; continue; }
                for (int d = 0; d < 3; d++) {
                    v[3 * nn + d] = (i * ms->v[3 * f[0] + d] + j * ms->v[3 * f[1] + d] +
                                     kk * ms->v[3 * f[2] + d]) / 3.0;
                    for (int k = 0; k < nf; k++) {
                        const float *P = fix_anim.pos + (size_t)k * n0 * 3;
                        fr[(size_t)k * nv * 3 + 3 * nn + d] =
                            (float)((i * P[3 * f[0] + d] + j * P[3 * f[1] + d] + kk * P[3 * f[2] + d]) / 3.0);
                    }
                }
                id[i][j] = nn++;
            }
        for (int i = 0; i < 3; i++)
            for (int j = 0; i + j < 3; j++) {
                int a[3] = {id[i + 1][j], id[i][j + 1], id[i][j]};
                memcpy(tri + 3 * nt++, a, sizeof a);
                if (i + j < 2) {
                    int b2[3] = {id[i + 1][j], id[i + 1][j + 1], id[i][j + 1]};
                    memcpy(tri + 3 * nt++, b2, sizeof b2);
                }
            }
    }
    CHECK(nn == nv && nt == ntri);
    rt_case rc = {.v = v, .nv = nv, .tri = tri, .ntri = ntri, .frames = fr, .nframes = nf,
                  .scale = 1, .stride = 1, .max_frames = nf};
    rt_result r = retarget_case(&rc);
    fprintf(stderr, "    (%d vertices, %d triangles, %d frames)\n", nv, ntri, nf);
    CHECK(r.rest <= 1e-6);
    CHECK(r.mean <= 0.008);
    free(v);
    free(tri);
    free(fr);
}

static int asan(void) { return getenv("MIMIC_ASAN") != NULL; }

/* Measured (101 frames): analysis alone mean 0.43%, max 5.1% (one isolated
 * foot vertex); self-retarget mean 0.68%, max 5.4%. */
TEST(self_retarget_mrfixit)
{
    if (!load_fixit()) { CHECK(!"mrfixit.iqm loads and bakes"); return; }
    rt_case rc = {.scale = 1, .stride = 1, .max_frames = asan() ? 8 : 1000};
    rt_result r = retarget_case(&rc);
    CHECK(r.frames == (asan() ? 8 : fix_anim.frames));
    CHECK(r.rest <= 1e-6);
    CHECK(r.amean <= 0.006);
    CHECK(r.mean <= 0.008);
    CHECK(r.max <= 0.065);
}

/* A scaled, moved copy as the target: everything is normalized, so the
 * output must be the scaled source frames with the self-retarget's error. */
TEST(retarget_to_scaled_copy)
{
    if (!load_fixit()) { CHECK(!"mrfixit.iqm loads and bakes"); return; }
    rt_case rc = {.scale = 1.7, .shift = {3.0, -12.0, 0.5}, .stride = 5,
                  .max_frames = asan() ? 3 : 1000};
    rt_result r = retarget_case(&rc);
    CHECK(r.rest <= 1e-6);
    CHECK(r.mean <= 0.008);
    CHECK(r.max <= 0.065);
}

/* The extension hook: the collocation rows with the frame's own positions as
 * right-hand side pull the synthesis to the analysis's fit. */
TEST(extension_block_rows)
{
    if (!load_fixit()) { CHECK(!"mrfixit.iqm loads and bakes"); return; }
    rt_case rc = {.scale = 1, .block = 1, .stride = 5, .max_frames = asan() ? 3 : 1000};
    rt_result r = retarget_case(&rc);
    CHECK(r.rest <= 1e-6);
    CHECK(r.mean <= 1.1 * r.amean);
}

int main(void)
{
    mimic_harmonic_set_threads(getenv("THREADS") ? atoi(getenv("THREADS")) : 2);
    RUN(bone_points_along_segments);
    RUN(self_retarget_mrfixit);
    RUN(retarget_to_scaled_copy);
    RUN(extension_block_rows);
    RUN(retarget_at_20k_vertices);
    mimic_anim_free(&fix_anim);
    mimic_character_free(&fix);
    DONE("test_synthesis");
}
