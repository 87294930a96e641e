/* Effect "asymmetry": the friction level differs between the two sliding
 * directions (a worn or misaligned band, a brake that self-energises in one
 * direction). */
#include <math.h>

#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"asym", "1", -0.9, 0.9, 0.0, 0.05, 0,
     "relative level difference: Fc, Fs x (1 + asym) for v > 0, x (1 - asym) for v < 0"},
};

/* k = 1 ± asym by the element's direction (1 at rest): ∂k/∂asym = ±1 */
LF_DERIVATIVE_HOOK void level_d(const double *p, const double *state, const double *dstate,
                    const lf_step_input *in, const lf_step_input_d *din, lf_step_level *lvl,
                    lf_step_level_d *dlvl, const lf_tangent *tg)
{
    const double sg = in->v_elem > 0.0 ? 1.0 : (in->v_elem < 0.0 ? -1.0 : 0.0);
    double dk[LF_MODEL_MAX_PARAMS];
    size_t j;
    (void)state;
    (void)dstate;
    (void)din;
    for (j = 0; j < tg->nd; j++)
        dk[j] = j == tg->col ? sg : 0.0;
    lf_step_level_scale(lvl, dlvl, 1.0 + sg * p[0], dk, tg);
}

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    level_d(p, state, NULL, in, NULL, lvl, NULL, &lf_values_only);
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
    NULL, NULL, level_d, NULL, NULL, NULL, NULL, /* the derivatives */
};
