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

#include "replay/kernel.h"

int lf_replay_jacobian(const lf_model *m, const double *p, const lf_history *h, double *force,
                       double *dF, lf_error *err)
{
    const double s0 = p[LF_P_SIGMA0], s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
    const double fc = p[LF_P_FC], fs = p[LF_P_FS], vs = p[LF_P_VS];
    const size_t np = m ? m->np : 0;
    /* sensitivities of z to σ0, Fc, Fs, vs */
    double z = 0.0, dz[4] = {0, 0, 0, 0};
    size_t i;
    int rc;
    if (!m || !p || !h || !force || !dF)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_jacobian: NULL argument");
    if (m->n_effects)
        return lf_error_set(err, LF_EUSAGE, "the Jacobian of model '%s' is not available",
                            m->name);
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    force[0] = s2 * h->v[0];
    memset(dF, 0, np * sizeof *dF);
    dF[LF_P_SIGMA2] = h->v[0];
    for (i = 1; i < h->n; i++) {
        const double v = h->v[i], hh = h->t[i] - h->t[i - 1];
        const double r = v / vs, E = lf_exp_nonpos(-r * r);
        const double g = fc + (fs - fc) * E;
        const double a = s0 * fabs(v) / g;
        const double sgn = (double)((v > 0.0) - (v < 0.0));
        const double zss = sgn * g / s0;
        const double e = lf_exp_nonpos(-a * hh);
        const double zprev = z;
        /* ∂g for Fc, Fs, vs; index k: 0 = σ0, 1 = Fc, 2 = Fs, 3 = vs */
        const double dg[4] = {0.0, 1.0 - E, E, (fs - fc) * E * 2.0 * r * r / vs};
        double *row = dF + i * np;
        double w;
        int k;
        z = e * zprev + (1.0 - e) * zss;
        w = a * (zss - z);
        for (k = 0; k < 4; k++) {
            const double rs0 = k == 0 ? 1.0 / s0 : 0.0;
            const double da = a * (rs0 - dg[k] / g);
            const double dzss = zss * (dg[k] / g - rs0);
            const double de = -hh * e * da;
            const double dzk = e * dz[k] + zprev * de - de * zss + (1.0 - e) * dzss;
            const double dw = da * (zss - z) + a * (dzss - dzk);
            dz[k] = dzk;
            row[k == 0 ? LF_P_SIGMA0 : (size_t)(LF_P_FC + k - 1)] =
                (k == 0 ? z : 0.0) + s0 * dzk + s1 * dw;
        }
        row[LF_P_SIGMA1] = w;
        row[LF_P_SIGMA2] = v;
        force[i] = s0 * z + s1 * w + s2 * v;
    }
    if (!isfinite(force[h->n - 1]))
        return lf_error_set(err, LF_EINTERNAL, "the replay produced a non-finite force");
    return LF_OK;
}

int lf_replay_vp_sums(const lf_model *m, const double *p, const lf_history *h, double *sums,
                      lf_error *err)
{
    const double s0 = p[LF_P_SIGMA0];
    double z = 0.0, S[6] = {0, 0, 0, 0, 0, 0};
    size_t i;
    int rc;
    if (!m || !p || !h || !sums || !h->f)
        return lf_error_set(err, LF_EINTERNAL, "lf_replay_vp_sums: NULL argument or no force");
    if ((rc = lf_model_check(m, p, err)) != LF_OK)
        return rc;
    for (i = 0; i < h->n; i++) {
        double v = h->v[i], w = 0.0, y;
        if (i > 0) {
            const double r = v / p[LF_P_VS];
            const double g = p[LF_P_FC] + (p[LF_P_FS] - p[LF_P_FC]) * lf_exp_nonpos(-r * r);
            const double a = s0 * fabs(v) / g;
            const double zss = (double)((v > 0.0) - (v < 0.0)) * g / s0;
            const double e = lf_exp_nonpos(-a * (h->t[i] - h->t[i - 1]));
            z = e * z + (1.0 - e) * zss;
            w = a * (zss - z);
        }
        if (h->mask && !h->mask[i])
            continue;
        y = h->f[i] - s0 * z;
        S[0] += w * w;
        S[1] += w * v;
        S[2] += v * v;
        S[3] += w * y;
        S[4] += v * y;
        S[5] += y * y;
    }
    memcpy(sums, S, sizeof S);
    return isfinite(S[5]) ? LF_OK
                          : lf_error_set(err, LF_EINTERNAL, "non-finite sums in the replay");
}
