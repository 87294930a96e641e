/* Effect "asymmetry": the friction level differs between the two sliding
 * directions (a worn or misaligned band, a brake that self-energises in one
 * direction). */
#include <math.h>

#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"asym", "1", -0.9, 0.9, 0.0, 0.05, 0,
     "relative level difference: Fc, Fs x (1 + asym) for v > 0, x (1 - asym) for v < 0"},
};

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    double k = in->v_elem > 0.0 ? 1.0 + p[0] : (in->v_elem < 0.0 ? 1.0 - p[0] : 1.0);
    (void)state;
    lvl->Fc *= k;
    lvl->Fs *= k;
}

const lf_effect_type lf_effect_asymmetry = {
    LF_EFFECT_ABI,
    "asymmetry",
    "friction level differs between the two sliding directions",
    "Fc(v) = Fc*(1 + asym*sign(v)),  Fs(v) = Fs*(1 + asym*sign(v))",
    "the friction level differs between the two sliding directions: the residual has "
    "opposite signs while sliding forwards and backwards",
    1, params, 0,
    NULL, NULL, NULL, level, NULL, NULL, NULL, NULL,
    NULL, NULL, /* rates, lag */
};
