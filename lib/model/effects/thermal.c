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

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    double k = exp(-p[0] * state[0]);
    (void)in;
    lvl->Fc *= k;
    lvl->Fs *= k;
}

static void update(const double *p, double *state, const lf_step_input *in,
                   const lf_step_output *out)
{
    double e = exp(-in->h / p[1]);
    state[0] = state[0] * e + p[1] * fabs(out->power) * (1.0 - e);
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
};
