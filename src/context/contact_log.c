#include "context/contact_log.h"
#include <stdlib.h>
#include <string.h>
#include "util/util.h"

mimic_result mimic_contact_log_init(mimic_contact_log *l, const mimic_contact *c, int nf,
                                    mimic_error *err)
{
    memset(l, 0, sizeof *l);
    l->c = c;
    l->nf = nf;
    if (nf < 0 || !(l->off = mimic_calloc((size_t)nf + 1, sizeof(int))))
        return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (contact rows of %d frames)", nf);
    return MIMIC_OK;
}

mimic_result mimic_contact_log_add(mimic_contact_log *l, int none, mimic_error *err)
{
    int t = l->frames, nr = none ? 0 : l->c->nrows, at = l->off[t];
    if (t >= l->nf) return mimic_fail(err, MIMIC_ERR_INTERNAL, "contact log: more than %d frames", l->nf);
    if (at + nr > l->cap) {
        int cap = 2 * (at + nr) + 64;
        int *p = mimic_realloc(l->pair, 2 * (size_t)cap, sizeof(int));
        if (!p) return mimic_fail(err, MIMIC_ERR_INTERNAL, "out of memory (contact rows of a clip)");
        l->pair = p;
        l->cap = cap;
    }
    if (nr) memcpy(l->pair + 2 * (size_t)at, l->c->row_pair, 2 * (size_t)nr * sizeof(int));
    l->off[t + 1] = at + nr;
    l->frames++;
    return MIMIC_OK;
}

void mimic_contact_log_metric(void *user, int t, const double *x, double *mx)
{
    const mimic_contact_log *l = user;
    int nb = l->c->nb;
    memset(mx, 0, 3 * (size_t)nb * sizeof(double));
    for (int q = l->off[t]; q < l->off[t + 1]; q++) {
        const double *ki = l->c->K + (size_t)l->pair[2 * q] * nb;
        const double *kj = l->c->K + (size_t)l->pair[2 * q + 1] * nb;
        double p[3] = {0, 0, 0};
        for (int i = 0; i < nb; i++)
            for (int e = 0; e < 3; e++) p[e] += (ki[i] - kj[i]) * x[3 * i + e];
        for (int i = 0; i < nb; i++)
            for (int e = 0; e < 3; e++) mx[3 * i + e] += (ki[i] - kj[i]) * p[e];
    }
}

void mimic_contact_log_free(mimic_contact_log *l)
{
    free(l->off);
    free(l->pair);
    memset(l, 0, sizeof *l);
}
