/* Effect "thermal": friction fades as the device heats.  A first-order
 * thermal state Q [J] (heat stored above ambient) is driven by the friction
 * power and relaxes with time constant tau:
 *     dQ/dt = |F·v| − Q/tau,      levels × exp(−fade·Q).
 * With the power held over a sample interval the update is exact:
 *     Q ← Q·e^(−h/tau) + tau·P·(1 − e^(−h/tau)). */
#include <math.h>

#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"fade", "1/J", 0.0, 1.0, 0.0, 1e-6, 0, "friction fade per joule of stored heat"},
    {"tau", "s", 1e-3, 1e6, 60.0, 60.0, 1, "thermal time constant (cooling)"},
};

/* k = exp(−fade·Q): ∂k = −k·(Q·∂fade + fade·∂Q) */
LF_DERIVATIVE_HOOK void level_d(const double *p, const double *state, const double *dstate,
                    const lf_step_input *in, const lf_step_input_d *din, lf_step_level *lvl,
                    lf_step_level_d *dlvl, const lf_tangent *tg)
{
    const double k = exp(-p[0] * state[0]);
    double dk[LF_MODEL_MAX_PARAMS];
    size_t j;
    (void)in;
    (void)din;
    for (j = 0; j < tg->nd; j++)
        dk[j] = -k * ((j == tg->col ? state[0] : 0.0) + p[0] * dstate[j]);
    lf_step_level_scale(lvl, dlvl, k, dk, tg);
}

/* Q ← Q·e + tau·|P|·(1 − e), e = exp(−h/tau):
 * ∂e = e·(h·∂tau/tau² − ∂h/tau) */
LF_DERIVATIVE_HOOK void update_d(const double *p, double *state, double *dstate, const lf_step_input *in,
                     const lf_step_input_d *din, const lf_step_output *out,
                     const lf_step_output_d *dout, const lf_tangent *tg)
{
    const double tau = p[1], e = exp(-in->h / tau), P = fabs(out->power);
    const double sp = out->power > 0.0 ? 1.0 : (out->power < 0.0 ? -1.0 : 0.0);
    size_t j;
    for (j = 0; j < tg->nd; j++) {
        const double dtau = j == tg->col + 1 ? 1.0 : 0.0;
        const double de = e * (in->h * dtau / (tau * tau) - din->h[j] / tau);
        dstate[j] = dstate[j] * e + state[0] * de + dtau * P * (1.0 - e) +
                    tau * sp * dout->power[j] * (1.0 - e) - tau * P * de;
    }
    state[0] = state[0] * e + tau * P * (1.0 - e);
}

/* The plain hooks: the derivative hooks with no directions (effect ABI 3).
 * The same few wrapper lines stand in every effect file that has these
 * hooks, deliberately: each effect is a self-contained unit with the
 * ABI's two faces, as a plugin's must be, and the wrappers are inlined
 * into the value replay (no shared macro to read through). */
static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    level_d(p, state, NULL, in, NULL, lvl, NULL, &lf_values_only);
}

static void update(const double *p, double *state, const lf_step_input *in,
                   const lf_step_output *out)
{
    update_d(p, state, NULL, in, NULL, out, NULL, &lf_values_only);
}

static void rates(const double *p, const double *state, const lf_step_input *in,
                  const lf_step_output *out, double *dstate)
{
    (void)in;
    dstate[0] = fabs(out->power) - state[0] / p[1];
}

const lf_effect_type lf_effect_thermal = {
    LF_EFFECT_ABI,
    "thermal",
    "friction fades as the device heats (first-order thermal state driven by friction power)",
    "dQ/dt = |F*v| - Q/tau,   Fc, Fs x exp(-fade*Q)",
    "friction falls as the device heats: the residual grows with the dissipated energy",
    2, params, 1,
    NULL, NULL, NULL, level, NULL, NULL, update, NULL,
    rates, NULL,
    NULL, NULL, level_d, NULL, NULL, update_d, NULL, /* the derivatives */
};
