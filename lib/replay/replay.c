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
    o->threads = 0;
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
    if (!h->v)
        return lf_error_set(err, LF_EUSAGE, "lf_replay: a lean history (no v): use lf_replay_stream");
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
double lf_replay_ssr_one(const lf_model *m, const double *p, const lf_history *h,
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
    if (!h->v)
        return lf_error_set(err, LF_EUSAGE, "lf_replay_ssr: a lean history (no v)");
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    lf_replay_resolve(h, NULL, &rm);
    s = lf_replay_ssr_one(m, p, h, &rm);
    if (!isfinite(s))
        return lf_error_set(err, LF_EINTERNAL, "the sum of squared residuals is not finite");
    *ssr = s;
    if (n_used)
        *n_used = lf_history_count(h);
    return LF_OK;
}

void lf_replay_acc_add(lf_replay_acc *a, const lf_history *h, size_t i0, size_t m,
                       const double *force_chunk)
{
    size_t k;
    double ssr = a->ssr, ff = a->ff;
    if (!h || !h->f)
        return;
    for (k = 0; k < m; k++) {
        const size_t i = i0 + k;
        double r;
        if (h->mask && !h->mask[i])
            continue;
        r = h->f[i] - force_chunk[k];
        ssr += r * r;
        ff += h->f[i] * h->f[i];
        a->n++;
    }
    a->ssr = ssr;
    a->ff = ff;
}

int lf_replay_acc_finish(const lf_replay_acc *a, const lf_history *h, lf_replay_stats *st,
                         lf_error *err)
{
    if (!a || !h || !st)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_acc_finish: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    if (!isfinite(a->ssr) || !isfinite(a->ff))
        return lf_error_set(err, LF_EDATA,
                            "the squared forces overflow a double: the measured or model force "
                            "is beyond 1e154 N somewhere");
    st->n = a->n;
    st->ssr = a->ssr;
    st->rms = a->n ? sqrt(a->ssr / (double)a->n) : NAN;
    /* undefined (NaN) when the measured force is zero at every counted sample */
    st->rel_rms = a->ff > 0.0 ? sqrt(a->ssr / a->ff) : NAN;
    return LF_OK;
}

int lf_replay_stats_compute(const lf_history *h, const double *force_model,
                            lf_replay_stats *st, lf_error *err)
{
    lf_replay_acc a = {0, 0.0, 0.0};
    if (!h || !force_model || !st)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_stats_compute: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force");
    lf_replay_acc_add(&a, h, 0, h->n, force_model);
    return lf_replay_acc_finish(&a, h, st, err);
}

/* a non-finite sample of [i0, i0+m) ends the replay */
static int check_finite(const lf_history *h, size_t i0, size_t m, const double *force,
                        const double *z, lf_error *err)
{
    size_t k;
    for (k = 0; k < m; k++)
        if (!isfinite(force[k]) || (z && !isfinite(z[k])))
            return lf_error_set(err, LF_EINTERNAL,
                                "the replay produced a non-finite force at sample %zu "
                                "(t = %.9g s)",
                                i0 + k + 1, h->t[i0 + k]);
    return LF_OK;
}

int lf_replay_stream(const lf_model *m, const double *p, const lf_history *h,
                     const lf_replay_options *opt, lf_replay_sink sink, void *ctx,
                     lf_error *err)
{
    lf_replay_mode rm;
    double *F = NULL, *Z = NULL, *V = NULL, zs = 0.0;
    size_t i0;
    int rc = LF_OK;
    if (!m || !p || !h || !sink)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_stream: NULL argument");
    if (h->n < 1)
        return lf_error_set(err, LF_EDATA, "empty history");
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    lf_replay_resolve(h, opt, &rm);
    if (m->n_effects) {
        /* the effects see the whole history: all n samples at once */
        if (!h->v)
            return lf_error_set(err, LF_EUSAGE,
                                "a model with effects needs the velocity array: read the "
                                "history without the lean option");
        F = malloc(h->n * sizeof *F);
        Z = malloc(h->n * sizeof *Z);
        if (!F || !Z) {
            rc = lf_error_set(err, LF_EINTERNAL,
                              "out of memory: a model with effects holds the force and z of "
                              "all %zu samples (16 bytes a sample)",
                              h->n);
            goto done;
        }
        run(m, p, h, &rm, F, Z);
        for (i0 = 0; i0 < h->n && rc == LF_OK; i0 += LF_REPLAY_CHUNK) {
            size_t k = h->n - i0 < LF_REPLAY_CHUNK ? h->n - i0 : LF_REPLAY_CHUNK;
            if ((rc = check_finite(h, i0, k, F + i0, Z + i0, err)) == LF_OK)
                rc = sink(ctx, i0, k, F + i0, Z + i0, err);
        }
        goto done;
    }
    F = malloc(LF_REPLAY_CHUNK * sizeof *F);
    Z = malloc(LF_REPLAY_CHUNK * sizeof *Z);
    if (!h->v)
        V = malloc(LF_REPLAY_CHUNK * sizeof *V);
    if (!F || !Z || (!h->v && !V)) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    for (i0 = 0; i0 < h->n && rc == LF_OK; i0 += LF_REPLAY_CHUNK) {
        size_t k = h->n - i0 < LF_REPLAY_CHUNK ? h->n - i0 : LF_REPLAY_CHUNK, j;
        const double *v = h->v ? h->v + i0 : V;
        if (!h->v) /* a lean history: the chords of this chunk */
            for (j = 0; j < k; j++)
                V[j] = lf_history_chord(h, i0 + j);
        if (rm.smooth)
            lf_kernel_s_replay_part(p, h->t, v, h->u, i0, i0 + k, &rm.bt, &zs, F, Z);
        else
            lf_kernel_replay_part(p, h->t, v, i0, i0 + k, &zs, F, Z);
        if ((rc = check_finite(h, i0, k, F, Z, err)) == LF_OK)
            rc = sink(ctx, i0, k, F, Z, err);
    }
done:
    free(F);
    free(Z);
    free(V);
    return rc;
}
