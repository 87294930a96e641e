/* Effect "offset": a constant bias of the force sensor. */
#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"F0", "N", -1e12, 1e12, 0.0, 500.0, 0, "constant force-sensor bias added to the measurement"},
};

LF_DERIVATIVE_HOOK double output_d(const double *p, const double *state, const double *dstate,
                       const lf_step_input *in, const lf_step_input_d *din, double *dF,
                       const lf_tangent *tg)
{
    (void)state;
    (void)dstate;
    (void)in;
    (void)din;
    if (tg->nd)
        dF[tg->col] += 1.0;
    return p[0];
}

static double output(const double *p, const double *state, const lf_step_input *in)
{
    return output_d(p, state, NULL, in, NULL, NULL, &lf_values_only);
}

const lf_effect_type lf_effect_offset = {
    LF_EFFECT_ABI,
    "offset",
    "constant force-sensor bias",
    "F_measured = F + F0",
    "the force sensor reads a constant bias: the residual has the same sign in both sliding "
    "directions and at rest",
    1, params, 0,
    NULL, NULL, NULL, NULL, NULL, output, NULL, NULL,
    NULL, NULL, /* rates, lag */
    NULL, NULL, NULL, NULL, output_d, NULL, NULL, /* the derivatives */
};
