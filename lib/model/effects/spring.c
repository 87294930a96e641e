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

LF_DERIVATIVE_HOOK double output_d(const double *p, const double *state, const double *dstate,
                       const lf_step_input *in, const lf_step_input_d *din, double *dF,
                       const lf_tangent *tg)
{
    size_t j;
    (void)state;
    (void)dstate;
    for (j = 0; j < tg->nd; j++)
        dF[j] += p[0] * din->x[j] + (j == tg->col ? in->x : 0.0);
    return p[0] * in->x;
}

static double output(const double *p, const double *state, const lf_step_input *in)
{
    return output_d(p, state, NULL, in, NULL, NULL, &lf_values_only);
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
    NULL, NULL, NULL, NULL, output_d, NULL, NULL, /* the derivatives */
};
