/* lugrefit — the diagnosis: what depends on the between-sample assumption.
 *
 * The replay assumes something about the stroke between samples (smooth
 * or a straight line, lugrefit/history.h).  Two findings can come from
 * that assumption rather than from the physics:
 *
 *   - a delay between the channels of at most half a sample interval: the
 *     two between-sample models differ by about that much in when the
 *     velocity of an interval applies, so such a delay is counted only
 *     when it is significant and material under the other model too (the
 *     null and the candidate refitted there from their fits here);
 *   - a residual above the floor that the other between-sample model
 *     removes: the model is then exact up to its between-sample
 *     assumption, and the verdict is "adequate" with the advice to refit
 *     under the other model.  Checked only when the verdict would not be
 *     adequate (one refit of the null). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_cdf.h>

#include "diagnose/priv.h"

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median_interval(const lf_history *h)
{
    size_t i, n = h->n - 1;
    double *w = malloc(n * sizeof *w), m;
    if (!w)
        return (h->t[h->n - 1] - h->t[0]) / (double)n;
    for (i = 0; i < n; i++)
        w[i] = h->t[i + 1] - h->t[i];
    qsort(w, n, sizeof *w, cmp_double);
    m = w[n / 2];
    free(w);
    return m;
}

/* Refits model m from theta (in/out) on h; *ssr.  0 ok. */
static int refit(const lf_model *m, const lf_history *h, double *theta, const unsigned char *fixed,
                 int iters, double *ssr, lf_error *err)
{
    dg_fit f;
    int rc;
    memset(&f, 0, sizeof f);
    if ((rc = dg_fit_init(&f, m, h, theta, fixed, err)) == LF_OK)
        rc = dg_fit_run(&f, theta, iters, ssr, err);
    dg_fit_clear(&f);
    return rc;
}

/* The floor the verdict judges against: the transducer's after --smooth,
 * else the force noise. */
static double floor_of(const lf_diagnosis *d)
{
    return isfinite(d->transducer_floor) ? d->transducer_floor : d->noise_estimate;
}

int dg_between_checks(lf_diagnosis *d, const lf_history *h, const lf_model *m0,
                      const double *theta0, double ssr0, const unsigned char *fixed,
                      lf_error *err)
{
    lf_history halt = *h; /* the same samples, the other between-sample model */
    const lf_between alt = h->between == LF_BETWEEN_LINEAR ? LF_BETWEEN_SMOOTH : LF_BETWEEN_LINEAR;
    const double noise = d->noise_estimate, n = (double)d->n, dt = median_interval(h);
    const double thr = d->opt.alpha / (double)(d->ntested ? d->ntested : 1);
    const double mat = d->opt.material_fraction * noise;
    double th0a[DG_MAXP], ssr0a = NAN, fl;
    unsigned char fx[DG_MAXP];
    size_t c, j;
    int rc, top = 0, at_floor;

    halt.between = alt;
    snprintf(d->between, sizeof d->between, "%s", lf_between_name(h->between));
    snprintf(d->between_alt, sizeof d->between_alt, "%s", lf_between_name(alt));
    d->between_alt_rms = NAN;
    d->between_explains = 0;
    if (!(isfinite(noise) && noise > 0.0))
        return LF_OK;
    memcpy(th0a, theta0, m0->np * sizeof *th0a);

    /* delays of at most half a sample interval */
    for (c = 0; c < d->ncand; c++) {
        lf_diag_candidate *cd = &d->cand[c];
        double (*lag)(const double *) = lf_effect_lag_of(cd->type);
        double delay, th1a[DG_MAXP], ssr1a, lr, p;
        lf_model *m1;
        int sig, matl;
        if (!cd->significant || !cd->material || !lag)
            continue;
        delay = lag(cd->value);
        if (!(fabs(delay) <= 0.5 * dt))
            continue;
        if (isnan(ssr0a) && (rc = refit(m0, &halt, th0a, fixed, d->opt.max_iterations, &ssr0a,
                                        err)) != LF_OK)
            return rc;
        if (!(m1 = lf_model_extend(m0, cd->type, err)))
            return err ? err->status : LF_EINTERNAL;
        memcpy(th1a, cd->theta, m1->np * sizeof *th1a);
        memset(fx, 0, sizeof fx);
        for (j = 0; j < m0->np; j++)
            fx[j] = fixed ? fixed[j] : 0;
        rc = refit(m1, &halt, th1a, fx, d->opt.max_iterations, &ssr1a, err);
        lf_model_free(m1);
        if (rc != LF_OK)
            return rc;
        if (ssr1a > ssr0a)
            ssr1a = ssr0a;
        lr = ssr1a < ssr0a ? n * log(ssr0a / ssr1a) : 0.0;
        p = lr > 0.0 ? gsl_cdf_chisq_Q(lr, (double)cd->k) : 1.0;
        sig = p < thr;
        matl = sqrt(ssr1a / n) <= sqrt(ssr0a / n) - mat;
        if (sig && matl)
            continue;
        cd->material = 0;
        cd->ambiguous = 1;
        snprintf(cd->note, sizeof cd->note,
                 "a delay of %.3g ms is at most half the sample interval (%.3g ms): with a %s "
                 "stroke between samples instead of %s it is %s (p = %.2g, rms %.4g N against "
                 "%.4g N), so these data cannot tell it from what the stroke does between "
                 "samples; not a finding. Sampled at %.0f Hz or faster it would be more than "
                 "half a sample.",
                 1e3 * delay, 1e3 * dt, lf_between_name(alt), lf_between_name(h->between),
                 !sig ? "not significant" : "not material", p, sqrt(ssr1a / n),
                 sqrt(ssr0a / n), 1.0 / (2.0 * fabs(delay)));
    }

    /* would the verdict be "adequate"?  (as verdict() decides it) */
    fl = floor_of(d);
    for (c = 0; c < d->ncand; c++)
        if (d->cand[c].significant && d->cand[c].material)
            top = 1;
    at_floor = d->rms / fl < d->opt.adequate_ratio;
    if (!top && at_floor)
        return LF_OK;
    if (isnan(ssr0a) &&
        (rc = refit(m0, &halt, th0a, fixed, d->opt.max_iterations, &ssr0a, err)) != LF_OK)
        return rc;
    d->between_alt_rms = sqrt(ssr0a / n);
    if (d->between_alt_rms / fl < d->opt.adequate_ratio &&
        d->between_alt_rms <= sqrt(ssr0 / n) - mat) {
        /* no candidate may do materially better than the other model */
        int beaten = 0;
        for (c = 0; c < d->ncand; c++)
            if (d->cand[c].significant && d->cand[c].material &&
                d->cand[c].predicted_rms <= d->between_alt_rms - mat)
                beaten = 1;
        d->between_explains = !beaten;
    }
    return LF_OK;
}
