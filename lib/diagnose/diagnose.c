/* lugrefit — the diagnosis driver (see diagnose.h). */
#include "lugrefit/diagnose.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "diagnose/priv.h"
#include "lugrefit/effect.h"
#include "lugrefit/fit.h"
#include "lugrefit/replay.h"

double dg_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void lf_diagnose_default_options(lf_diagnose_options *opt)
{
    if (!opt)
        return;
    memset(opt, 0, sizeof *opt);
    opt->alpha = 0.01;
    opt->material_fraction = 0.02;
    opt->adequate_ratio = 1.1;
    opt->indistinct_corr = 0.9;
    opt->indistinct_gain = 0.1;
    opt->refit_max = 4;
    opt->refit_min = 2;
    opt->max_iterations = 40;
    opt->refit_base = 1;
    opt->ljung_box_lags = 20;
    opt->stroke_bins = 5;
}

const char *lf_diag_verdict_name(lf_diag_verdict v)
{
    switch (v) {
    case LF_DIAG_ADEQUATE: return "adequate";
    case LF_DIAG_ADD_EFFECT: return "add-effect";
    case LF_DIAG_FIX_DATA: return "fix-data";
    case LF_DIAG_REFIT: return "refit";
    case LF_DIAG_UNEXPLAINED: return "unexplained";
    }
    return "unknown";
}

const char *lf_diag_severity_name(lf_diag_severity s)
{
    switch (s) {
    case LF_DIAG_INFO: return "info";
    case LF_DIAG_WARNING: return "warning";
    case LF_DIAG_ERROR: return "error";
    }
    return "unknown";
}

void lf_diagnosis_free(lf_diagnosis *d)
{
    if (!d)
        return;
    free(d->source);
    free(d->data);
    free(d->regime);
    free(d->cand);
    free(d->pair);
    free(d->residual);
    free(d->force_model);
    free(d->energy);
    free(d);
}

static int check_options(const lf_diagnose_options *o, lf_error *err)
{
    if (!(o->alpha > 0 && o->alpha < 1))
        return lf_error_set(err, LF_EUSAGE, "diagnose: alpha must lie in (0, 1), got %g",
                            o->alpha);
    if (!(o->material_fraction >= 0) || !(o->adequate_ratio > 0) ||
        !(o->indistinct_corr >= 0 && o->indistinct_corr <= 1) ||
        !(o->indistinct_gain >= 0 && o->indistinct_gain <= 1))
        return lf_error_set(err, LF_EUSAGE, "diagnose: a threshold is out of range");
    if (o->refit_min > o->refit_max)
        return lf_error_set(err, LF_EUSAGE, "diagnose: refit_min (%zu) above refit_max (%zu)",
                            o->refit_min, o->refit_max);
    return LF_OK;
}

static void verdict(lf_diagnosis *d)
{
    size_t c, k;
    const lf_diag_candidate *top = NULL;
    const lf_diag_finding *warn = NULL;
    double noise = d->noise_estimate;
    int at_floor;
    for (c = 0; c < d->ncand && !top; c++)
        if (d->cand[c].significant && d->cand[c].material)
            top = &d->cand[c];
    for (k = 0; k < d->ndata && !warn; k++)
        if (d->data[k].severity >= LF_DIAG_WARNING)
            warn = &d->data[k];
    if (isfinite(d->rms_over_floor))
        at_floor = d->rms_over_floor < d->opt.adequate_ratio;
    else if (isfinite(d->rms_over_noise))
        at_floor = d->rms_over_noise < d->opt.adequate_ratio;
    else
        at_floor = noise == 0.0 && d->rms == 0.0;
    d->adequate = (!top && at_floor) || d->between_explains;
    d->suggest = NULL;
    if (d->adequate && !(!top && at_floor)) {
        d->verdict = LF_DIAG_ADEQUATE;
        snprintf(d->verdict_text, sizeof d->verdict_text,
                 "adequate up to the between-sample assumption: refitted with a %s stroke "
                 "between samples the model is at the floor (rms %.4g N, %.3f times the floor); "
                 "nothing to add, refit with --between %s",
                 d->between_alt, d->between_alt_rms,
                 d->between_alt_rms / (isfinite(d->transducer_floor) ? d->transducer_floor : noise),
                 d->between_alt);
    } else if (d->adequate && isfinite(d->rms_over_floor)) {
        d->verdict = LF_DIAG_ADEQUATE;
        snprintf(d->verdict_text, sizeof d->verdict_text,
                 "adequate: the residual is at the floor this transducer allows (rms %.4g N "
                 "against the force noise %.4g N and the %.4g N the smoothed stroke's "
                 "quantisation leaves: rms/floor %.3f); nothing to add",
                 d->rms, noise, d->stroke_force_error_hi, d->rms_over_floor);
    } else if (d->adequate) {
        d->verdict = LF_DIAG_ADEQUATE;
        snprintf(d->verdict_text, sizeof d->verdict_text,
                 "adequate: the residual is at the noise floor (rms/noise %.3f); nothing to add",
                 d->rms_over_noise);
    } else if (warn) {
        d->verdict = LF_DIAG_FIX_DATA;
        snprintf(d->verdict_text, sizeof d->verdict_text,
                 "fix the data first (%s): %s%s%s", warn->kind, warn->action,
                 top ? "; then diagnose again (the leading candidate now is " : "",
                 top ? top->effect : "");
        if (top) {
            size_t l = strlen(d->verdict_text);
            if (l + 2 < sizeof d->verdict_text)
                snprintf(d->verdict_text + l, sizeof d->verdict_text - l, ")");
        }
    } else if (top) {
        d->verdict = LF_DIAG_ADD_EFFECT;
        d->suggest = top->effect;
        snprintf(d->verdict_text, sizeof d->verdict_text,
                 "add %s: it lowers the rms from %.4g N to %.4g N (noise %.4g N)%s", top->effect,
                 d->base_rms, top->predicted_rms, noise,
                 top->nindist ? ", but see the indistinguishable candidates" : "");
    } else if (d->base_refitted) {
        d->verdict = LF_DIAG_REFIT;
        snprintf(d->verdict_text, sizeof d->verdict_text,
                 "refit: these parameters do not fit these data as well as they could (a refit "
                 "of %s lowers the rms from %.4g N to %.4g N)",
                 d->model, d->rms, d->base_rms);
    } else {
        d->verdict = LF_DIAG_UNEXPLAINED;
        snprintf(d->verdict_text, sizeof d->verdict_text,
                 "unexplained: the residual is above the noise floor (rms/noise %.3f) but no "
                 "tested effect explains it; see where the model fails",
                 d->rms_over_noise);
    }
}

int lf_diagnose(const lf_history *h, const lf_paramset *ps, const lf_diagnose_options *opt_in,
                lf_diagnosis **out, lf_error *err)
{
    lf_diagnose_options opt;
    lf_diagnosis *d = NULL;
    lf_registry *own = NULL;
    const lf_registry *reg;
    const lf_model *m0;
    double t0 = dg_now(), ssr = 0.0, theta0[DG_MAXP], ssr0, *F0 = NULL;
    unsigned char fixed[DG_MAXP];
    size_t i, j;
    int rc;
    dg_fit f0;
    dg_stroke st;

    memset(&f0, 0, sizeof f0);
    if (out)
        *out = NULL;
    if (!h || !ps || !ps->model || !ps->value || !out)
        return lf_error_set(err, LF_EINTERNAL, "lf_diagnose: NULL argument");
    if (opt_in)
        opt = *opt_in;
    else
        lf_diagnose_default_options(&opt);
    if ((rc = check_options(&opt, err)) != LF_OK)
        return rc;
    m0 = ps->model;
    if (m0->np < LF_P_NBASE)
        return lf_error_set(err, LF_EDATA, "diagnose: '%s' is not a LuGre-family model",
                            m0->name);
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "%s: the history has no measured force to diagnose",
                            h->source ? h->source : "data");
    if (lf_history_count(h) < 20 || h->n < 20)
        return lf_error_set(err, LF_EDATA, "%s: a diagnosis needs at least 20 counted samples",
                            h->source ? h->source : "data");
    for (i = 0; i < h->n; i++)
        if (!isfinite(h->t[i]) || !isfinite(h->x[i]) || !isfinite(h->v[i]) ||
            !isfinite(h->f[i]) || !isfinite(h->x_raw[i]))
            return lf_error_set(err, LF_EDATA, "%s: sample %zu is not finite (NaN or Inf)",
                                h->source ? h->source : "data", i + 1);
    if ((rc = lf_model_check(m0, ps->value, err)) != LF_OK)
        return rc;
    if (opt.registry)
        reg = opt.registry;
    else {
        if (!(own = lf_registry_alloc(err)))
            return LF_EINTERNAL;
        reg = own;
    }

    if (!(d = calloc(1, sizeof *d))) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto fail;
    }
    d->opt = opt;
    d->opt.registry = NULL; /* not owned, may not outlive the call */
    d->worst = (size_t)-1;
    d->stroke_force_error = d->stroke_force_error_hi = NAN;
    d->transducer_floor = d->rms_over_floor = NAN;
    d->between_alt_rms = NAN;
    snprintf(d->model, sizeof d->model, "%s", m0->name);
    if (h->source) {
        size_t l = strlen(h->source) + 1;
        if (!(d->source = malloc(l))) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto fail;
        }
        memcpy(d->source, h->source, l);
    }
    d->nseries = h->n;
    d->residual = malloc(h->n * sizeof *d->residual);
    d->force_model = malloc(h->n * sizeof *d->force_model);
    d->energy = malloc(h->n * sizeof *d->energy);
    F0 = malloc(h->n * sizeof *F0);
    if (!d->residual || !d->force_model || !d->energy || !F0) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto fail;
    }

    /* the residual at the given parameters */
    if ((rc = lf_replay(m0, ps->value, h, d->force_model, NULL, err)) != LF_OK)
        goto fail;
    for (i = 0; i < h->n; i++) {
        d->residual[i] = h->f[i] - d->force_model[i];
        if (dg_counted(h, i)) {
            ssr += d->residual[i] * d->residual[i];
            d->n++;
        }
        d->energy[i] = i ? d->energy[i - 1] + fabs(d->force_model[i] * h->v[i]) *
                                                   (h->t[i] - h->t[i - 1])
                         : 0.0;
    }
    d->rms = sqrt(ssr / (double)d->n);
    d->noise_estimate = lf_force_noise_estimate(h);
    d->rms_over_noise = d->noise_estimate > 0 ? d->rms / d->noise_estimate : NAN;

    if ((rc = dg_regimes(d, h, d->residual, err)) != LF_OK)
        goto fail;
    dg_whiteness(d, h, d->residual);
    dg_correlations(d, h, d->residual);
    dg_stroke_analyse(h, &st);
    if ((rc = dg_data_findings(d, h, m0, ps->value, &st, err)) != LF_OK)
        goto fail;

    /* the null model, refitted */
    memcpy(theta0, ps->value, m0->np * sizeof *theta0);
    for (j = 0; j < DG_MAXP; j++)
        fixed[j] = j < m0->np && ps->fixed ? ps->fixed[j] : 0;
    ssr0 = ssr;
    if ((rc = dg_fit_init(&f0, m0, h, theta0, fixed, err)) != LF_OK)
        goto fail;
    d->base_k = f0.nfree;
    if (opt.refit_base && (rc = dg_fit_run(&f0, theta0, opt.max_iterations, &ssr0, err)) != LF_OK)
        goto fail;
    if (dg_force(m0, h, theta0, F0, &ssr0) != 0) {
        rc = lf_error_set(err, LF_EINTERNAL, "the refitted null model cannot be replayed");
        goto fail;
    }
    d->base_ssr = ssr0;
    d->base_rms = sqrt(ssr0 / (double)d->n);
    d->base_refitted = isfinite(d->noise_estimate) && d->noise_estimate > 0
                           ? d->base_rms < d->rms - opt.material_fraction * d->noise_estimate
                           : d->base_rms < d->rms;

    if ((rc = dg_transducer_floor(d, h, m0, theta0, fixed, F0, &st, err)) != LF_OK)
        goto fail;
    if ((rc = dg_candidates(d, h, ps, reg, theta0, ssr0, F0, err)) != LF_OK)
        goto fail;
    if ((rc = dg_between_checks(d, h, m0, theta0, ssr0, fixed, err)) != LF_OK)
        goto fail;
    verdict(d);
    d->seconds = dg_now() - t0;
    dg_fit_clear(&f0);
    free(F0);
    lf_registry_free(own);
    *out = d;
    return LF_OK;
fail:
    dg_fit_clear(&f0);
    free(F0);
    lf_diagnosis_free(d);
    lf_registry_free(own);
    return rc ? rc : LF_EINTERNAL;
}
