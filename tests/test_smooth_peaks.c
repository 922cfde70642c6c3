/* Smoothing per-frame corrections in time while keeping what each frame
 * needs (synthesis/smooth_peaks.h). */
#include <math.h>
#include "check.h"
#include "util/smooth_peaks.h"

static double dot(void *user, int t, const double *a, const double *b)
{
    const int *d = user;
    (void)t;
    double s = 0;
    for (int i = 0; i < *d; i++) s += a[i] * b[i];
    return s;
}

/* The plain dot product as a metric: mx = x. */
static void plain(void *user, int t, const double *x, double *mx)
{
    (void)t;
    memcpy(mx, x, (size_t)*(const int *)user * sizeof(double));
}

/* The mean third difference (the jerk) of a sequence of d-vectors. */
static double jerk(const double *x, int nf, int d)
{
    double s = 0;
    for (int t = 3; t < nf; t++)
        for (int i = 0; i < d; i++)
            s += fabs(x[t * d + i] - 3 * x[(t - 1) * d + i] + 3 * x[(t - 2) * d + i] - x[(t - 3) * d + i]);
    return s / (nf - 3);
}

/* A correction needed in frames 20-23 only, switching on and off at once:
 * smoothed it reaches 1.15 times itself along itself in each of those frames,
 * grows in before and fades out after (nothing 12 frames away), and jerks a
 * fraction of what it did. */
TEST(pulse_kept_and_smoothed)
{
    enum { NF = 48, D = 6 };
    double x[NF * D] = {0}, y[NF * D];
    for (int t = 20; t < 24; t++)
        for (int i = 0; i < D; i++) x[t * D + i] = (i + 1) * (t == 21 ? 1.5 : 1.0);
    memcpy(y, x, sizeof x);
    int d = D;
    CHECK_OK(mimic_smooth_keep_peaks(NF, D, y, 3, 1.15, plain, &d, 30, &e_));   /* 0.1 s at 30 fps */
    for (int t = 20; t < 24; t++) {
        double a = dot(&d, t, y + t * D, x + t * D) / dot(&d, t, x + t * D, x + t * D);
        CHECK(a > 1.15 - 3e-3);
        CHECK(a < 1.8);   /* not pushed far past it either (measured 1.69 at most) */
    }
    CHECK(fabs(y[19 * D]) > 0.05);   /* grows in before... */
    CHECK(fabs(y[25 * D]) > 0.05);   /* ...and fades out after */
    for (int i = 0; i < D; i++) CHECK(fabs(y[8 * D + i]) < 1e-2 && fabs(y[36 * D + i]) < 1e-2);
    double j0 = jerk(x, NF, D), j1 = jerk(y, NF, D);
    fprintf(stderr, "pulse: jerk %.3f -> %.3f\n", j0, j1);
    CHECK(j1 < 0.3 * j0);
}

/* A constant stays, and so does a linear ramp away from the ends (the
 * kernel is symmetric): 4 sigma from the start, where smoothing lifts the
 * ramp, and 8 from the end, where the last frames fall short and are
 * raised (a raise spreads 4 sigma). One frame, or sigma 0: left as given. */
TEST(constant_ramp_and_short_left_alone)
{
    enum { NF = 60, D = 3 };
    double x[NF * D], y[NF * D];
    for (int t = 0; t < NF; t++)
        for (int i = 0; i < D; i++) x[t * D + i] = 2 + i;
    memcpy(y, x, sizeof x);
    int d = D;
    CHECK_OK(mimic_smooth_keep_peaks(NF, D, y, 3, 1, plain, &d, 30, &e_));
    for (int k = 0; k < NF * D; k++) CHECK_NEAR(y[k], x[k], 1e-12);
    for (int t = 0; t < NF; t++)
        for (int i = 0; i < D; i++) x[t * D + i] = 1 + 0.25 * t + i;
    memcpy(y, x, sizeof x);
    CHECK_OK(mimic_smooth_keep_peaks(NF, D, y, 3, 1, plain, &d, 30, &e_));
    for (int k = 12 * D; k < (NF - 24) * D; k++) CHECK_NEAR(y[k], x[k], 1e-12);
    const double *xl = x + (NF - 1) * D, *yl = y + (NF - 1) * D;   /* the last frame raised to its own */
    CHECK(dot(&d, NF - 1, yl, xl) > (1 - 2e-3) * dot(&d, NF - 1, xl, xl));
    double z[D] = {1, 2, 3}, w[D];
    memcpy(w, z, sizeof z);
    CHECK_OK(mimic_smooth_keep_peaks(1, D, w, 3, 1.15, plain, &d, 30, &e_));
    CHECK(!memcmp(w, z, sizeof z));
    memcpy(y, x, sizeof x);
    y[40] += 5;
    double keep = y[40];
    CHECK_OK(mimic_smooth_keep_peaks(NF, D, y, 0, 1.15, plain, &d, 30, &e_));
    CHECK(y[40] == keep);
}

/* A metric that sees the first value of each frame only. */
static void first_only(void *user, int t, const double *x, double *mx)
{
    (void)t;
    memset(mx, 0, (size_t)*(const int *)user * sizeof(double));
    mx[0] = x[0];
}

/* A frame whose own correction barely reaches what the metric sees (the
 * rest of it elsewhere), while its neighbours push the other way, cannot be
 * reached at any sensible raise: the raises stop at twice what a frame
 * alone would need (17 times its own here), not at the 10⁴ the goal would
 * take, and with them the rest of its correction. */
TEST(raises_are_bounded)
{
    enum { NF = 30, D = 3 };
    double x[NF * D] = {0}, y[NF * D];
    for (int t = 12; t < 18; t++) x[t * D] = -1;
    x[15 * D] = 1e-4, x[15 * D + 1] = 1;
    memcpy(y, x, sizeof x);
    int d = D;
    CHECK_OK(mimic_smooth_keep_peaks(NF, D, y, 3, 1.15, first_only, &d, 30, &e_));
    double most = 0;
    for (int t = 0; t < NF; t++) most = fmax(most, fabs(y[t * D + 1]));
    fprintf(stderr, "bounded: largest smoothed second value %.3f\n", most);
    /* measured 2.43: raised to 1 + 2 × 1.15 × 7.5 times itself, then smoothed
       (centre weight 0.133); without the bound about 1300 */
    CHECK(most > 2 && most < 3);
}

int main(void)
{
    RUN(pulse_kept_and_smoothed);
    RUN(constant_ramp_and_short_left_alone);
    RUN(raises_are_bounded);
    DONE("test_smooth_peaks");
}
