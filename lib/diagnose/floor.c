/* lugrefit — the diagnosis: the floor a smoothed, quantised stroke allows.
 *
 * After --smooth the stroke is a smoothed version of a quantised (and
 * noisy) record.  What is left of the transducer's step and noise in it
 * moves the model force by an amount no parameter and no effect can
 * recover: the residual at the true parameters is then not the force noise
 * alone but sqrt(noise² + e_F²).  e_F is estimated by a parametric
 * bootstrap, taking the smoothed stroke as the truth: it is quantised
 * again with the detected step (a random offset) after adding the white
 * noise found beside it (lf_history_stroke_quality), smoothed with the same width, and replayed at the
 * refitted null parameters; e_F² is the mean square, over the counted
 * samples and over BOOT replicates (a fixed seed, so that a diagnosis is
 * reproducible), of the part of the force change the parameters cannot
 * absorb (outside the span of the null's Jacobian: a fit takes up the
 * rest, as it does on the measured stroke).  The error of one record varies
 * much from record to record, so the floor the model is judged against,
 * sqrt(noise² + e_hi²), takes e_hi = the upper decile of the replicates'. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "diagnose/priv.h"
#include "lugrefit/replay.h"

#define BOOT 16

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int dg_transducer_floor(lf_diagnosis *d, const lf_history *h, const lf_model *m,
                        const double *theta, const unsigned char *fixed, const double *F,
                        const dg_stroke *st, lf_error *err)
{
    double quantum = st->quantum, white = st->white, sum = 0.0, noise = d->noise_estimate, *Fk = NULL;
    double ek[BOOT];
    double *Q = NULL, *r = NULL, R[DG_MAXP * DG_MAXP], g[DG_MAXP];
    unsigned char keep[DG_MAXP];
    size_t i, k, j, cnt = 0, row;
    gsl_rng *rng = NULL;
    lf_history *hk = NULL;
    dg_fit f;
    int rc = LF_OK;

    memset(&f, 0, sizeof f);
    d->stroke_force_error = d->stroke_force_error_hi = NAN;
    d->transducer_floor = d->rms_over_floor = NAN;
    if (!(h->smooth_width > 0.0) || h->v_meas || !(isfinite(noise) && noise > 0.0))
        return LF_OK;
    if (!st->ok)
        return LF_OK;
    /* beside a step, the white part is the stroke analysis' own estimate
     * (the fourth differences of a staircase are not Gaussian: their
     * median overstates it) */
    if (quantum > 0.0)
        white = st->q.noise;
    if (!(quantum > 0.0) && !(white > 0.0)) {
        d->stroke_force_error = d->stroke_force_error_hi = 0.0;
    } else {
        if ((rc = dg_fit_init(&f, m, h, theta, fixed, err)) != LF_OK)
            goto done;
        if (!(hk = lf_history_copy(h, err)) || !(Fk = malloc(h->n * sizeof *Fk)) ||
            !(rng = gsl_rng_alloc(gsl_rng_mt19937)) || !(r = malloc(f.n * sizeof *r)) ||
            !(Q = malloc((f.nfree ? f.nfree : 1) * f.n * sizeof *Q))) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        /* the directions a refit absorbs */
        if (f.nfree && dg_fit_jacobian(&f, theta, 0, Q) != 0)
            goto done; /* no estimate */
        if (f.nfree)
            dg_gs_orth(NULL, 0, Q, f.n, f.nfree, 1e-7, R, keep);
        gsl_rng_set(rng, 20240607UL);
        for (k = 0; k < BOOT; k++) {
            double off = gsl_rng_uniform(rng), ss;
            for (i = 0; i < h->n; i++) {
                double x = h->x[i] + (white > 0.0 ? gsl_ran_gaussian_ziggurat(rng, white) : 0.0);
                hk->x_raw[i] = quantum > 0.0 ? quantum * (floor(x / quantum + off + 0.5) - off)
                                             : x;
            }
            if (lf_history_smooth(hk, h->smooth_width, NULL) != LF_OK ||
                lf_replay(m, theta, hk, Fk, NULL, NULL) != LF_OK)
                goto done; /* no estimate: leave the floor unset */
            for (i = 0, row = 0, ss = 0.0; i < h->n; i++)
                if (dg_counted(h, i)) {
                    r[row] = Fk[i] - F[i];
                    ss += r[row] * r[row];
                    row++;
                }
            if (f.nfree) {
                dg_gs_project(Q, f.n, f.nfree, keep, r, g);
                for (j = 0; j < f.nfree; j++)
                    ss -= g[j] * g[j];
            }
            ss = fmax(ss, 0.0);
            sum += ss;
            cnt += row;
            ek[k] = row ? sqrt(ss / (double)row) : 0.0;
        }
        if (!cnt)
            goto done;
        d->stroke_force_error = sqrt(sum / (double)cnt);
        /* one record's error is one draw (a few reversals carry most of it,
         * and where the steps fall there is chance): the floor allows the
         * upper decile of the replicates */
        qsort(ek, BOOT, sizeof *ek, cmp_double);
        {
            double pos = 0.9 * (BOOT - 1), fr = pos - floor(pos);
            size_t lo = (size_t)pos;
            d->stroke_force_error_hi =
                lo + 1 < BOOT ? ek[lo] + fr * (ek[lo + 1] - ek[lo]) : ek[BOOT - 1];
        }
    }
    d->transducer_floor =
        sqrt(noise * noise + d->stroke_force_error_hi * d->stroke_force_error_hi);
    d->rms_over_floor = d->rms / d->transducer_floor;
    /* the "smoothed" finding says it */
    for (k = 0; k < d->ndata; k++)
        if (strcmp(d->data[k].kind, "smoothed") == 0) {
            size_t l = strlen(d->data[k].message);
            snprintf(d->data[k].message + l, sizeof d->data[k].message - l,
                     " What the step and noise leave in the smoothed stroke moves the model "
                     "force by %.4g N rms beyond what the parameters absorb, %.4g N in one "
                     "record of ten (estimated by re-quantising the smoothed stroke): the "
                     "model is judged against the floor sqrt(noise^2 + %.4g^2) = %.4g N this "
                     "transducer allows.",
                     d->stroke_force_error, d->stroke_force_error_hi, d->stroke_force_error_hi,
                     d->transducer_floor);
        }
done:
    dg_fit_clear(&f);
    free(Q);
    free(r);
    gsl_rng_free(rng);
    free(Fk);
    lf_history_free(hk);
    return rc;
}
