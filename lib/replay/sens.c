/* lugrefit — forward sensitivities of the exact-ZOH replay, and the sums
 * for variable projection.
 *
 * With e = exp(−a·h), c = (1 − e)·z_ss the update is z_i = e·z_{i−1} + c,
 * so for any parameter θ:
 *   ∂z_i = e·∂z_{i−1} + z_{i−1}·∂e + ∂c,   ∂e = −h·e·∂a,
 *   ∂c = −∂e·z_ss + (1 − e)·∂z_ss,
 *   a = σ0|v|/g:  ∂a = a·(∂σ0/σ0 − ∂g/g),   z_ss = sign(v)·g/σ0:
 *   ∂z_ss = z_ss·(∂g/g − ∂σ0/σ0),
 *   g = Fc + (Fs − Fc)·E, E = exp(−(v/vs)²):
 *   ∂g/∂Fc = 1 − E, ∂g/∂Fs = E, ∂g/∂vs = (Fs − Fc)·E·2(v/vs)²/vs,
 * and F = σ0·z + σ1·a·(z_ss − z) + σ2·v gives ∂F by the product rule.
 * The recurrence is the same one the replay runs, so the Jacobian is exact
 * for the discrete model, not a finite-difference approximation. */
#include "lugrefit/replay.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "replay/between.h"
#include "replay/kernel.h"

int lf_replay_jacobian_opt(const lf_model *m, const double *p, const lf_history *h,
                           const lf_replay_options *opt, double *force, double *dF,
                           lf_error *err)
{
    lf_replay_mode rm;
    int rc;
    if (!m || !p || !h || !force || !dF)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_jacobian: NULL argument");
    if (m->n_effects)
        return lf_error_set(err, LF_EUSAGE, "the Jacobian of model '%s' is not available",
                            m->name);
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    lf_replay_resolve(h, opt, &rm);
    if (rm.smooth)
        lf_kernel_s_jacobian(p, h->t, h->v, h->u, h->n, m->np, &rm.bt, force, dF);
    else
        lf_kernel_jacobian(p, h->t, h->v, h->n, m->np, force, dF);
    {
        size_t i;
        for (i = 0; i < h->n; i++) /* every sample (issue 13) */
            if (!isfinite(force[i]))
                return lf_error_set(err, LF_EINTERNAL,
                                    "the replay produced a non-finite force at sample %zu", i + 1);
    }
    return LF_OK;
}

int lf_replay_jacobian(const lf_model *m, const double *p, const lf_history *h, double *force,
                       double *dF, lf_error *err)
{
    return lf_replay_jacobian_opt(m, p, h, NULL, force, dF, err);
}

int lf_replay_vp_sums(const lf_model *m, const double *p, const lf_history *h, double *sums,
                      lf_error *err)
{
    return lf_replay_vp_sums_opt(m, p, h, NULL, sums, err);
}

int lf_replay_vp_sums_opt(const lf_model *m, const double *p, const lf_history *h,
                          const lf_replay_options *opt, double *sums, lf_error *err)
{
    lf_replay_mode rm;
    int rc;
    if (!m || !p || !h || !sums || !h->f)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_vp_sums: NULL argument or no force");
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    lf_replay_resolve(h, opt, &rm);
    if (rm.smooth)
        lf_kernel_s_vp_sums(p, h->t, h->v, h->u, h->f, h->mask, h->n, &rm.bt, sums);
    else
        lf_kernel_vp_sums(p, h->t, h->v, h->f, h->mask, h->n, sums);
    return isfinite(sums[5]) ? LF_OK
                             : lf_error_set(err, LF_EINTERNAL, "non-finite sums in the replay");
}
