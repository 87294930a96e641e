/* Effect "stribeck-shape": the exponent of the Stribeck curve.  The base
 * model's Gaussian decay exp(-(v/vs)^2) becomes exp(-|v/vs|^delta): delta < 2
 * makes the friction fall more steeply just after breakaway and approach Fc
 * more slowly (common for lubricated and polymer contacts), delta > 2 keeps
 * the static level longer and then drops it more abruptly.  delta = 2 is the
 * base model exactly (the replay then evaluates (v/vs)^2 as a product). */
#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"delta", "1", 0.2, 10.0, 2.0, 1.0, 0,
     "Stribeck exponent: g(v) = Fc + (Fs - Fc)*exp(-|v/vs|^delta); 2 = the base model"},
};

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    (void)state;
    (void)in;
    lvl->delta = p[0];
}

const lf_effect_type lf_effect_stribeck_shape = {
    LF_EFFECT_ABI,
    "stribeck-shape",
    "Stribeck exponent delta != 2",
    "g(v) = Fc + (Fs - Fc)*exp(-|v/vs|^delta)   (delta = 2: the base model)",
    "the friction falls from the static to the Coulomb level with a different shape than "
    "the Gaussian Stribeck curve: the residual is systematic at low sliding speeds, just "
    "after each breakaway",
    1, params, 0,
    NULL, NULL, NULL, level, NULL, NULL, NULL, NULL,
    NULL, NULL, /* rates, lag */
};
