/* Effect "frictional-lag": frictional memory.  The Stribeck curve does not
 * follow the sliding velocity v instantly but a lagged velocity v_l,
 *     dv_l/dt = (v - v_l)/tau_lag,    g = g(v_l),
 * so after a change of speed the friction level takes about tau_lag to
 * settle (the hysteresis of the friction-velocity loop seen in unsteady
 * sliding).  With v held over a sample interval of length h the update is
 * exact:  v_l <- v + (v_l - v)*exp(-h/tau_lag).  Over the interval the
 * Stribeck curve is evaluated at the interval mean of v_l,
 *     v + (v_l0 - v)*(1 - exp(-h/tau_lag))*tau_lag/h,
 * (second-order accurate for the z equation).  tau_lag = 0: v_l = v, the
 * base model exactly.  v_l starts at the first sample's velocity (0: at
 * rest). */
#include <math.h>

#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"tau_lag", "s", 0.0, 1.0, 0.0, 0.02, 0,
     "time constant of the lagged velocity the Stribeck curve follows"},
};

LF_DERIVATIVE_HOOK void init_d(const double *p, double *state, double *dstate, const lf_step_input *first,
                   const lf_step_input_d *dfirst, const lf_tangent *tg)
{
    size_t j;
    (void)p;
    state[0] = first->v_elem;
    for (j = 0; j < tg->nd; j++)
        dstate[j] = dfirst->v_elem[j];
}

/* φ(x) = (1 − e^{−x})/x and φ'(x), accurate for small x (x -> 0: a probe
 * at an instant) */
static double phi(double x, double *dphi)
{
    *dphi = x > 1e-4 ? (exp(-x) * (1.0 + x) - 1.0) / (x * x) : -0.5 + x * (1.0 / 3.0 - x / 8.0);
    return x > 1e-12 ? -expm1(-x) / x : 1.0 - 0.5 * x;
}

/* The mean of the lagged velocity over the interval (the input held):
 * v_strib = v + (v_l − v)·φ(h/tau);  a probe (h → 0): v_l itself. */
LF_DERIVATIVE_HOOK void level_d(const double *p, const double *state, const double *dstate,
                    const lf_step_input *in, const lf_step_input_d *din, lf_step_level *lvl,
                    lf_step_level_d *dlvl, const lf_tangent *tg)
{
    const double v = in->v_elem, tau = p[0];
    double x, f, df;
    size_t j;
    if (tau == 0.0)
        return;
    x = in->h / tau;
    f = phi(x, &df);
    for (j = 0; j < tg->nd; j++) {
        const double dx = din->h[j] / tau - (j == tg->col ? x / tau : 0.0);
        dlvl->v_strib[j] = din->v_elem[j] + (dstate[j] - din->v_elem[j]) * f +
                           (state[0] - v) * df * dx;
    }
    lvl->v_strib = v + (state[0] - v) * f;
}

/* v_l ← v + (v_l − v)·e, e = exp(−h/tau): ∂e = e·(h·∂tau/tau² − ∂h/tau) */
LF_DERIVATIVE_HOOK void update_d(const double *p, double *state, double *dstate, const lf_step_input *in,
                     const lf_step_input_d *din, const lf_step_output *out,
                     const lf_step_output_d *dout, const lf_tangent *tg)
{
    const double v = in->v_elem, tau = p[0];
    double e;
    size_t j;
    (void)out;
    (void)dout;
    if (tau == 0.0) {
        state[0] = v;
        for (j = 0; j < tg->nd; j++)
            dstate[j] = din->v_elem[j];
        return;
    }
    e = exp(-in->h / tau);
    for (j = 0; j < tg->nd; j++) {
        const double dtau = j == tg->col ? 1.0 : 0.0;
        const double de = e * (in->h * dtau / (tau * tau) - din->h[j] / tau);
        dstate[j] = din->v_elem[j] + (dstate[j] - din->v_elem[j]) * e + (state[0] - v) * de;
    }
    state[0] = v + (state[0] - v) * e;
}

/* The plain hooks: the derivative hooks with no directions (effect ABI 3).
 * The same few wrapper lines stand in every effect file that has these
 * hooks, deliberately: each effect is a self-contained unit with the
 * ABI's two faces, as a plugin's must be, and the wrappers are inlined
 * into the value replay (no shared macro to read through). */
static void init(const double *p, double *state, const lf_step_input *first)
{
    init_d(p, state, NULL, first, NULL, &lf_values_only);
}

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
    (void)out;
    dstate[0] = p[0] > 0.0 ? (in->v_elem - state[0]) / p[0] : 0.0;
}

const lf_effect_type lf_effect_frictional_lag = {
    LF_EFFECT_ABI,
    "frictional-lag",
    "the Stribeck curve follows a lagged velocity (frictional memory)",
    "dv_l/dt = (v - v_l)/tau_lag,   g = Fc + (Fs - Fc)*exp(-(v_l/vs)^2)",
    "the friction level lags behind the velocity (frictional memory): the residual is "
    "largest just after the speed changes and has opposite signs while accelerating and "
    "decelerating",
    1, params, 1,
    NULL, init, NULL, level, NULL, NULL, update, NULL,
    rates, NULL,
    init_d, NULL, level_d, NULL, NULL, update_d, NULL, /* the derivatives */
};
