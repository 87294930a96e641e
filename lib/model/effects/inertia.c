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

static double output(const double *p, const double *state, const lf_step_input *in)
{
    (void)state;
    return p[0] * in->a;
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
};
