/* Effect "offset": a constant bias of the force sensor. */
#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"F0", "N", -1e12, 1e12, 0.0, 500.0, 0, "constant force-sensor bias added to the measurement"},
};

static double output(const double *p, const double *state, const lf_step_input *in)
{
    (void)state;
    (void)in;
    return p[0];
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
};
