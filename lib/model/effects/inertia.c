/* Effect "inertia": the moving mass between the load cell and the friction
 * surface (piston, rod, clevis):
 *     F_measured = F + mass*a,
 * a the stroke acceleration at the sample (central difference of the
 * interval velocities, as the replay computes it).  mass < 0 is allowed:
 * a mass on the other side of the load cell is subtracted. */
#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"mass", "kg", -1e5, 1e5, 0.0, 500.0, 0,
     "moving mass between the load cell and the friction surface: adds mass*a"},
};

LF_DERIVATIVE_HOOK double output_d(const double *p, const double *state, const double *dstate,
                       const lf_step_input *in, const lf_step_input_d *din, double *dF,
                       const lf_tangent *tg)
{
    size_t j;
    (void)state;
    (void)dstate;
    for (j = 0; j < tg->nd; j++)
        dF[j] += p[0] * din->a[j] + (j == tg->col ? in->a : 0.0);
    return p[0] * in->a;
}

static double output(const double *p, const double *state, const lf_step_input *in)
{
    return output_d(p, state, NULL, in, NULL, NULL, &lf_values_only);
}

const lf_effect_type lf_effect_inertia = {
    LF_EFFECT_ABI,
    "inertia",
    "moving mass m*a",
    "F_measured = F + mass*a,  a = d2x/dt2 (central difference)",
    "a moving mass adds an inertial force: the residual follows the acceleration, largest "
    "at the reversals of a fast stroke and growing with the frequency squared",
    1, params, 0,
    NULL, NULL, NULL, NULL, NULL, output, NULL, NULL,
    NULL, NULL, /* rates, lag */
    NULL, NULL, NULL, NULL, output_d, NULL, NULL, /* the derivatives */
};
