#include "context/contact.h"
#include <cblas.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include "geometry/normals.h"
#include "util/util.h"

/* Defaults of mimic_contact_options and the base's ramp (fractions of the
 * target height: the basis's normalized units): the values the tables in
 * synthesis/retarget.c and rig/correction.c were measured with, not
 * chosen by them. A sweep afterwards (harmonic method, snoutx10k's taunt on
 * mrfixit onto mrfixit inflated by 3%, frames 8–24 step 2; penetration
 * beyond the target's rest / distance to the target skinned by the clip,
 * % of the height):
 *   as below (0.05, 0.005, 0.002)   1.20 / 2.24
 *   radius 0.03 / 0.08              1.54 / 2.19    1.30 / 2.35
 *   margin 0.0025 / 0.01            1.36 / 2.22    1.01 / 2.25
 *   tolerance 0.001 / 0.004         1.09 / 2.23    1.27 / 2.24
 * The radius is the best of the three; a wider margin or a smaller
 * tolerance would lower penetration further at about the same distance,
 * which a sweep over more clips and pairs should confirm before a change.
 * The ramp was not swept. */
#define CONTACT_RADIUS 0.05
#define CONTACT_MARGIN 0.005
#define CONTACT_TOLERANCE 0.002
#define CONTACT_RAMP 0.02

void mimic_contact_free(mimic_contact *c)
{
    if (!c) return;
    free(c->part);
    free(c->K);
    free(c->D);
    free(c->t1);
    free(c->t2);
    free(c->P);
    free(c->N);
    free(c->have_n);
    for (int p = 0; p < MIMIC_PART_COUNT; p++) mimic_grid_free(&c->grid[p]);
    free(c->by_part);
    free(c->row_of);
    free(c->at_rest);
    free(c->Kx);
    free(c->y);
    free(c->row_pair);
    free(c->row_w);
    memset(c, 0, sizeof *c);
}

mimic_result mimic_contact_build(mimic_contact *c, const mimic_harmonic_basis *tb,
                                 const mimic_mesh *tm, const double *tcalib,
                                 const int *vertex_part, const unsigned char *adj,
                                 const mimic_contact_options *opt, mimic_error *err)
{
    memset(c, 0, sizeof *c);
    mimic_contact_options o = opt ? *opt : (mimic_contact_options){0};
    c->radius = o.radius > 0 ? o.radius : CONTACT_RADIUS;
    c->margin = o.margin > 0 ? o.margin : CONTACT_MARGIN;
    c->tolerance = o.tolerance > 0 ? o.tolerance : CONTACT_TOLERANCE;
    int ns = tb->nc, nb = tb->nb;
    if (ns < 1 || nb < 1 || tb->nv != tm->nv || !tm->ntri)
        return mimic_fail(err, MIMIC_ERR_USAGE, "contact: the basis does not match the mesh");
    c->ns = ns;
    c->nb = nb;
    memcpy(c->adj, adj, sizeof c->adj);
    int nw = tm->nwelded > 0 ? tm->nwelded : tm->nv;
    double *wn = mimic_calloc(3 * (size_t)nw, sizeof(double));
    c->part = mimic_calloc((size_t)ns, sizeof(int));
    c->by_part = mimic_calloc((size_t)ns, sizeof(int));
    c->K = mimic_calloc((size_t)ns * nb, sizeof(double));
    c->D = mimic_calloc(3 * (size_t)ns * nb, sizeof(double));
    c->t1 = mimic_calloc(3 * (size_t)ns, sizeof(double));
    c->t2 = mimic_calloc(3 * (size_t)ns, sizeof(double));
    c->P = mimic_calloc(3 * (size_t)ns, sizeof(double));
    c->N = mimic_calloc(3 * (size_t)ns, sizeof(double));
    c->have_n = mimic_calloc((size_t)ns, 1);
    c->row_of = mimic_calloc((size_t)ns, sizeof(int));
    c->at_rest = mimic_calloc((size_t)ns, 1);
    c->Kx = mimic_calloc((size_t)ns * nb, sizeof(double));
    c->y = mimic_calloc(3 * (size_t)ns, sizeof(double));
    c->row_pair = mimic_calloc(2 * (size_t)ns, sizeof(int));
    c->row_w = mimic_calloc((size_t)ns, sizeof(double));
    c->ramp = CONTACT_RAMP;
    if (!c->row_w || !c->row_pair || !wn || !c->part || !c->K || !c->D || !c->t1 || !c->t2 || !c->P || !c->N || !c->have_n ||
        !c->row_of || !c->at_rest || !c->Kx || !c->y || !c->by_part) {
        free(wn);
        mimic_contact_free(c);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (contact, %d samples)", ns);
    }
    /* Area-weighted normals of the welded vertices: split corners agree. */
    mimic_normal_sums(tcalib, NULL, tm->tri, tm->ntri, tm->nwelded > 0 ? tm->weld : NULL,
                      tm->nwelded > 0 ? tm->nwelded : tm->nv, wn);
    for (int i = 0; i < ns; i++) {
        int v = tb->coll[i], w = tm->nwelded > 0 ? tm->weld[v] : v;
        c->part[i] = vertex_part[v] >= 0 && vertex_part[v] < MIMIC_PART_COUNT ? vertex_part[v] : MIMIC_PART_TORSO;
        mimic_mfs_values(tb->q, tb->na, tb->c + 3 * i, c->K + (size_t)i * nb);
        mimic_mfs_gradients(tb->q, tb->na, tb->c + 3 * i, c->D + 3 * (size_t)i * nb);
        double *n = wn + 3 * (size_t)w, l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        double n0[3] = {0, 0, 1};
        if (l > 0)
            for (int e = 0; e < 3; e++) n0[e] = n[e] / l;
        double h[3] = {fabs(n0[0]) < 0.9 ? 1 : 0, fabs(n0[0]) < 0.9 ? 0 : 1, 0};
        double hd = h[0] * n0[0] + h[1] * n0[1] + h[2] * n0[2];
        double *t1 = c->t1 + 3 * i, *t2 = c->t2 + 3 * i;
        for (int e = 0; e < 3; e++) t1[e] = h[e] - hd * n0[e];
        double tl = sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
        for (int e = 0; e < 3; e++) t1[e] /= tl;
        t2[0] = n0[1] * t1[2] - n0[2] * t1[1];
        t2[1] = n0[2] * t1[0] - n0[0] * t1[2];
        t2[2] = n0[0] * t1[1] - n0[1] * t1[0];
    }
    free(wn);
    /* The samples part by part, and each part's grid storage, so a frame's
       rebuild cannot fail. */
    memset(c->part_start, 0, sizeof c->part_start);
    for (int i = 0; i < ns; i++) c->part_start[c->part[i] + 1]++;
    for (int p = 0; p < MIMIC_PART_COUNT; p++) c->part_start[p + 1] += c->part_start[p];
    int fill[MIMIC_PART_COUNT];
    memcpy(fill, c->part_start, sizeof fill);
    for (int i = 0; i < ns; i++) c->by_part[fill[c->part[i]]++] = i;
    for (int p = 0; p < MIMIC_PART_COUNT; p++) {
        int n = c->part_start[p + 1] - c->part_start[p];
        if (n && mimic_grid_build(&c->grid[p], c->P, NULL, c->by_part + c->part_start[p], n, c->radius, err)) {
            mimic_contact_free(c);
            return MIMIC_ERR_INTERNAL;
        }
    }
    /* The identity map (the linear terms x, y, z) is the calibration pose. */
    double *W = mimic_calloc((size_t)nb * 3, sizeof(double));
    if (!W) {
        mimic_contact_free(c);
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (contact)");
    }
    for (int k = 0; k < 3; k++) W[3 * (tb->na + 1 + k) + k] = 1;
    mimic_contact_reset(c);
    mimic_contact_detect(c, W);
    for (int i = 0; i < ns; i++) c->at_rest[i] = c->row_of[i] >= 0;
    free(W);
    mimic_contact_reset(c);
    return MIMIC_OK;
}

void mimic_contact_set_base(mimic_contact *c, const double *base_p, const double *base_n)
{
    c->base_p = base_p;
    c->base_n = base_n;
}

void mimic_contact_reset(mimic_contact *c)
{
    c->nrows = 0;
    for (int i = 0; i < c->ns; i++) c->row_of[i] = -1;
}

/* The deformed outward unit normal of sample j: (F t1) × (F t2). 0 when the
 * map collapses the tangent plane there. */
static int normal_of(mimic_contact *c, int j, const double *Wt)
{
    if (c->have_n[j]) return c->have_n[j] == 1;
    if (c->base_n) {
        memcpy(c->N + 3 * j, c->base_n + 3 * j, 3 * sizeof(double));
        double l = sqrt(c->N[3 * j] * c->N[3 * j] + c->N[3 * j + 1] * c->N[3 * j + 1] + c->N[3 * j + 2] * c->N[3 * j + 2]);
        c->have_n[j] = l > 0.5 ? 1 : 2;
        return l > 0.5;
    }
    const double *D = c->D + 3 * (size_t)j * c->nb;
    double F[9]; /* F[r][col] = ∂f_r/∂x_col */
    for (int col = 0; col < 3; col++)
        for (int r = 0; r < 3; r++) {
            double s = 0;
            for (int b = 0; b < c->nb; b++) s += D[(size_t)col * c->nb + b] * Wt[3 * b + r];
            F[3 * r + col] = s;
        }
    double a[3], b[3];
    const double *t1 = c->t1 + 3 * j, *t2 = c->t2 + 3 * j;
    for (int r = 0; r < 3; r++) {
        a[r] = F[3 * r] * t1[0] + F[3 * r + 1] * t1[1] + F[3 * r + 2] * t1[2];
        b[r] = F[3 * r] * t2[0] + F[3 * r + 1] * t2[1] + F[3 * r + 2] * t2[2];
    }
    double *n = c->N + 3 * j;
    n[0] = a[1] * b[2] - a[2] * b[1];
    n[1] = a[2] * b[0] - a[0] * b[2];
    n[2] = a[0] * b[1] - a[1] * b[0];
    double l = sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(l > 1e-12)) {
        c->have_n[j] = 2;
        return 0;
    }
    for (int k = 0; k < 3; k++) n[k] /= l;
    c->have_n[j] = 1;
    return 1;
}

static int detect(mimic_contact *c, const double *Wt);

int mimic_contact_detect(mimic_contact *c, const double *Wt)
{
    int ns = c->ns, nb = c->nb;
    c->npush = 0;
    if (c->base_p) memcpy(c->P, c->base_p, 3 * (size_t)ns * sizeof(double));
    cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, ns, 3, nb, 1.0, c->K, nb, Wt, 3,
                c->base_p ? 1.0 : 0.0, c->P, 3);
    return detect(c, Wt);
}

int mimic_contact_detect_at(mimic_contact *c, const double *P)
{
    c->npush = 0;
    if (P != c->P) memcpy(c->P, P, 3 * (size_t)c->ns * sizeof(double));
    return detect(c, NULL);
}

/* The pass itself, on c->P (Wt: the map's weights for normals without a
 * base; NULL with one). */
static int detect(mimic_contact *c, const double *Wt)
{
    int ns = c->ns, nb = c->nb, added = 0;
    memset(c->have_n, 0, (size_t)ns);
    /* One grid a part, and the part's bounds: a sample looks only into the
       parts it may not touch, and only those whose bounds come within the
       radius (most of a sample's neighbours are of its own or an adjacent
       part; one grid over all samples visited them all). */
    for (int p = 0; p < MIMIC_PART_COUNT; p++) {
        const int *idx = c->by_part + c->part_start[p];
        int n = c->part_start[p + 1] - c->part_start[p];
        double *bx = c->box[p];
        for (int k = 0; k < 3; k++) bx[k] = INFINITY, bx[3 + k] = -INFINITY;
        for (int a = 0; a < n; a++)
            for (int k = 0; k < 3; k++) {
                double x = c->P[3 * (size_t)idx[a] + k];
                bx[k] = fmin(bx[k], x);
                bx[3 + k] = fmax(bx[3 + k], x);
            }
        if (n) mimic_grid_move(&c->grid[p], c->P, NULL, idx);   /* the last pass's order, re-sorted */
    }
    double r2 = c->radius * c->radius;
    for (int i = 0; i < ns; i++) {
        if (c->at_rest[i]) continue;
        const double *p = c->P + 3 * i;
        const unsigned char *adj = c->adj + (size_t)c->part[i] * MIMIC_PART_COUNT;
        int best = -1;
        double bd = r2;
        for (int q = 0; q < MIMIC_PART_COUNT; q++) {
            if (adj[q] || c->part_start[q + 1] == c->part_start[q]) continue;
            double gap = 0, *bx = c->box[q];
            for (int k = 0; k < 3; k++) {
                double o = fmax(bx[k] - p[k], p[k] - bx[3 + k]);
                if (o > 0) gap += o * o;
            }
            if (!(gap < bd)) continue;
            const mimic_grid *g = &c->grid[q];
            const int *idx = c->by_part + c->part_start[q];
            int64_t cell[3];
            mimic_grid_cell(g, p, cell);
            for (int dx = -1; dx <= 1; dx++)
                for (int dy = -1; dy <= 1; dy++) {
                    int64_t at[3] = {cell[0] + dx, cell[1] + dy, cell[2]};
                    int first, end;
                    mimic_grid_find_column(g, at, &first, &end);
                    for (int k = first; k < end; k++) {
                        int j = idx[g->item[k]];
                        const double *pj = c->P + 3 * j;
                        double d2 = (p[0] - pj[0]) * (p[0] - pj[0]) + (p[1] - pj[1]) * (p[1] - pj[1]) +
                                    (p[2] - pj[2]) * (p[2] - pj[2]);
                        if (d2 < bd) {
                            bd = d2;
                            best = j;
                        }
                    }
                }
        }
        if (best < 0 || !normal_of(c, best, Wt)) continue;
        const double *pj = c->P + 3 * best, *n = c->N + 3 * best;
        double depth = -((p[0] - pj[0]) * n[0] + (p[1] - pj[1]) * n[1] + (p[2] - pj[2]) * n[2]);
        if (depth <= -c->ramp) continue;
        double f = mimic_smoothstep((depth + c->ramp) / (c->ramp + c->tolerance));
        /* The pair's offset, grown by the depth along n_j: relative, so the
           other terms decide which of the two moves. A row already there
           asks again from its last target (the solve falls short of each
           target; this sums the shortfalls, as an integral controller). */
        int r = c->row_of[i];
        double base[3] = {p[0] - pj[0], p[1] - pj[1], p[2] - pj[2]};
        if (r < 0) {
            r = c->row_of[i] = c->nrows++;
            c->row_pair[2 * r] = i;
            c->row_pair[2 * r + 1] = best;
            double *row = c->Kx + (size_t)r * nb;
            const double *kj = c->K + (size_t)best * nb;
            memcpy(row, c->K + (size_t)i * nb, (size_t)nb * sizeof(double));
            for (int b = 0; b < nb; b++) row[b] -= kj[b];
        } else {
            memcpy(base, c->y + 3 * r, sizeof base);
        }
        double push = depth + c->margin;
        if (push < 0) push = 0;   /* outside: hold, never pull in */
        if (push > 0) c->npush++;
        for (int k = 0; k < 3; k++) c->y[3 * r + k] = base[k] + push * n[k];
        c->row_w[r] = f;
        if (depth > c->tolerance) added++;
    }
    return added;
}
