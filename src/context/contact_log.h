/* A clip's contact rows, frame by frame, and what a correction gives them:
 * the inner product that smoothing a clip's contact corrections keeps
 * (util/smooth_peaks.h). */
#ifndef MIMIC_CONTACT_LOG_H
#define MIMIC_CONTACT_LOG_H
#include "context/contact.h"

typedef struct mimic_contact_log {
    const mimic_contact *c;     /* whose samples (c->K) the rows pair */
    int frames, nf;             /* frames logged, most frames */
    int *off;                   /* nf+1 offsets into pair */
    int *pair;                  /* 2 ints a row: its sample and the nearest it keeps off */
    int cap;                    /* rows pair holds */
} mimic_contact_log;

/* An empty log for up to nf frames of c's rows (c outlives the log). */
mimic_result mimic_contact_log_init(mimic_contact_log *l, const mimic_contact *c, int nf,
                                    mimic_error *err);

/* Logs c's present rows (c->nrows, c->row_pair) as the next frame; with
 * none = 1, a frame without rows. Fails when out of memory or past nf. */
mimic_result mimic_contact_log_add(mimic_contact_log *l, int none, mimic_error *err);

/* The inner product of frame t's rows on corrections (nb×3 weights of c's
 * basis): ⟨a, b⟩ = Σ over the rows of (K_i − K_j) a · (K_i − K_j) b, the
 * relative displacement each gives the row's two samples, which is what
 * the row asked for. Writes mx = Σ (K_i − K_j)ᵀ (K_i − K_j) x (so ⟨a, b⟩ =
 * a · mx(b)); a mimic_frame_metric_fn, user the log. */
void mimic_contact_log_metric(void *user, int t, const double *x, double *mx);

void mimic_contact_log_free(mimic_contact_log *l);
#endif
