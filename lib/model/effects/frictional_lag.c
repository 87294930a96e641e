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

static void init(const double *p, double *state, const lf_step_input *first)
{
    (void)p;
    state[0] = first->v_elem;
}

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    double v = in->v_elem, x;
    if (p[0] == 0.0)
        return;
    x = in->h / p[0];
    /* x -> 0 (a probe at an instant): the lagged velocity itself */
    lvl->v_strib = v + (state[0] - v) * (x > 1e-12 ? -expm1(-x) / x : 1.0 - 0.5 * x);
}

static void update(const double *p, double *state, const lf_step_input *in,
                   const lf_step_output *out)
{
    double v = in->v_elem;
    (void)out;
    if (p[0] == 0.0)
        state[0] = v;
    else
        state[0] = v + (state[0] - v) * exp(-in->h / p[0]);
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
};
