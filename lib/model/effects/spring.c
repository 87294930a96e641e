/* Effect "spring": a stiffness in parallel with the friction element (the
 * MFD's parallel spring, the rig's elastic restraint, a centring spring):
 *     F_measured = F + k_par*x,
 * x the measured stroke (from the test's zero).  k_par < 0 is allowed (a
 * restraint on the other side of the load cell, a negative-stiffness
 * correction). */
#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"k_par", "N/m", -1e10, 1e10, 0.0, 1e6, 0,
     "stiffness in parallel with the friction element: adds k_par*x"},
};

static double output(const double *p, const double *state, const lf_step_input *in)
{
    (void)state;
    return p[0] * in->x;
}

const lf_effect_type lf_effect_spring = {
    LF_EFFECT_ABI,
    "spring",
    "parallel stiffness (the MFD's spring, rig compliance)",
    "F_measured = F + k_par*x",
    "a stiffness acts in parallel with the friction element: the residual grows linearly "
    "with the stroke and tilts the force-displacement loop",
    1, params, 0,
    NULL, NULL, NULL, NULL, NULL, output, NULL, NULL,
    NULL, NULL, /* rates, lag */
};
