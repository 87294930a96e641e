/* lugrefit — the replay of the LuGre model: dispatch between the linear
 * (exact zero-order hold) and the smooth between-sample models, with or
 * without effects. */
#include "lugrefit/replay.h"

#include <math.h>
#include <stdlib.h>

#include "replay/between.h"
#include "replay/generic.h"
#include "replay/kernel.h"

void lf_replay_default_options(lf_replay_options *o)
{
    if (!o)
        return;
    o->between = -1;
    o->tol = LF_BETWEEN_TOL;
    o->substeps = 1;
}

void lf_replay_resolve(const lf_history *h, const lf_replay_options *o, lf_replay_mode *rm)
{
    lf_replay_options d;
    if (!o) {
        lf_replay_default_options(&d);
        o = &d;
    }
    rm->smooth = (o->between < 0 ? (int)h->between : o->between) == LF_BETWEEN_SMOOTH &&
                 h->u != NULL;
    lf_bt_opts_make(&rm->bt, o->tol, o->substeps);
}

/* the force series of the base model or a model with effects */
static void run(const lf_model *m, const double *p, const lf_history *h, const lf_replay_mode *rm,
                double *force, double *z)
{
    if (m->n_effects)
        lf_replay_effects(m, p, h, rm, force, z);
    else if (rm->smooth)
        lf_kernel_s_replay(p, h->t, h->v, h->u, h->n, &rm->bt, force, z);
    else
        lf_kernel_replay(p, h->t, h->v, h->n, force, z);
}

int lf_replay_opt(const lf_model *m, const double *p, const lf_history *h,
                  const lf_replay_options *opt, double *force, double *z, lf_error *err)
{
    lf_replay_mode rm;
    int rc;
    if (!m || !p || !h || !force)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay: NULL argument");
    if (h->n < 1)
        return lf_error_set(err, LF_EDATA, "empty history");
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    lf_replay_resolve(h, opt, &rm);
    run(m, p, h, &rm, force, z);
    {
        /* every sample: an effect's output or post hook can spoil one
         * sample without the state carrying it to the last (issue 13) */
        size_t i;
        for (i = 0; i < h->n; i++)
            if (!isfinite(force[i]) || (z && !isfinite(z[i])))
                return lf_error_set(err, LF_EINTERNAL,
                                    "the replay produced a non-finite force at sample %zu "
                                    "(t = %.9g s)",
                                    i + 1, h->t[i]);
    }
    return LF_OK;
}

int lf_replay(const lf_model *m, const double *p, const lf_history *h,
              double *force, double *z, lf_error *err)
{
    return lf_replay_opt(m, p, h, NULL, force, z, err);
}

/* SSR of one parameter set (no checks); allocates only for effects */
static double ssr_of(const lf_model *m, const double *p, const lf_history *h,
                     const lf_replay_mode *rm)
{
    double *F, s = 0.0;
    size_t i;
    if (!m->n_effects)
        return rm->smooth
                   ? lf_kernel_s_ssr(p, h->t, h->v, h->u, h->f, h->mask, h->n, &rm->bt)
                   : lf_kernel_ssr(p, h->t, h->v, h->f, h->mask, h->n);
    F = malloc(h->n * sizeof *F);
    if (!F)
        return NAN;
    lf_replay_effects(m, p, h, rm, F, NULL);
    for (i = 0; i < h->n; i++)
        if (!h->mask || h->mask[i])
            s += (h->f[i] - F[i]) * (h->f[i] - F[i]);
    free(F);
    return s;
}

int lf_replay_ssr(const lf_model *m, const double *p, const lf_history *h,
                  double *ssr, size_t *n_used, lf_error *err)
{
    lf_replay_mode rm;
    int rc;
    double s;
    if (!m || !p || !h || !ssr)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_ssr: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    lf_replay_resolve(h, NULL, &rm);
    s = ssr_of(m, p, h, &rm);
    if (!isfinite(s))
        return lf_error_set(err, LF_EINTERNAL, "the sum of squared residuals is not finite");
    *ssr = s;
    if (n_used)
        *n_used = lf_history_count(h);
    return LF_OK;
}

int lf_replay_ssr_batch(const lf_model *m, const double *P, size_t nsets,
                        const lf_history *h, double *ssr, lf_error *err)
{
    lf_replay_mode rm;
    long k;
    if (!m || (!P && nsets) || !h || (!ssr && nsets))
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_ssr_batch: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    lf_replay_resolve(h, NULL, &rm);
#pragma omp parallel for schedule(dynamic, 1)
    for (k = 0; k < (long)nsets; k++) {
        const double *p = P + (size_t)k * m->np;
        ssr[k] = lf_model_check(m, p, NULL) != LF_OK ? NAN : ssr_of(m, p, h, &rm);
    }
    return LF_OK;
}

int lf_replay_stats_compute(const lf_history *h, const double *force_model,
                            lf_replay_stats *st, lf_error *err)
{
    size_t i, n = 0;
    double ssr = 0.0, ff = 0.0;
    if (!h || !force_model || !st)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_stats_compute: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    for (i = 0; i < h->n; i++) {
        double r;
        if (h->mask && !h->mask[i])
            continue;
        r = h->f[i] - force_model[i];
        ssr += r * r;
        ff += h->f[i] * h->f[i];
        n++;
    }
    if (!isfinite(ssr) || !isfinite(ff))
        return lf_error_set(err, LF_EDATA,
                            "the squared forces overflow a double: the measured or model force "
                            "is beyond 1e154 N somewhere");
    st->n = n;
    st->ssr = ssr;
    st->rms = n ? sqrt(ssr / (double)n) : NAN;
    /* undefined (NaN) when the measured force is zero at every counted sample */
    st->rel_rms = ff > 0.0 ? sqrt(ssr / ff) : NAN;
    return LF_OK;
}
