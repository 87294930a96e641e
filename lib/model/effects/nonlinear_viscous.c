/* Effect "nonlinear-viscous": a fluid-damper-like viscous term.  The base
 * model's sigma2*v becomes
 *     F_visc = sigma2*v_ref*|v/v_ref|^alpha*sign(v),   v_ref = 0.01 m/s,
 * so sigma2 keeps its unit (N.s/m: the slope of a linear damper that gives
 * the same force at v_ref) and alpha = 1 is the base model exactly.  alpha
 * < 1 is the shear-thinning / orifice-saturating behaviour of fluid
 * dampers.  v is the friction element's velocity.  The hook scales the
 * preset viscous force sigma2*v by |v/v_ref|^(alpha-1), which is the same
 * expression and leaves the term untouched at alpha = 1. */
#include <math.h>

#include "model/effects/catalogue.h"

#define V_REF 0.01 /* [m/s] */

static const lf_param_info params[] = {
    {"alpha", "1", 0.05, 3.0, 1.0, 0.5, 0,
     "viscous exponent: F_visc = sigma2*v_ref*|v/v_ref|^alpha*sign(v), v_ref = 0.01 m/s"},
};

static void viscous(const double *p, const lf_step_input *in, lf_step_level *lvl)
{
    double r = fabs(in->v_elem) / V_REF;
    if (p[0] == 1.0 || r == 0.0)
        return;
    lvl->viscous *= pow(r, p[0] - 1.0);
}

const lf_effect_type lf_effect_nonlinear_viscous = {
    LF_EFFECT_ABI,
    "nonlinear-viscous",
    "viscous term c*|v|^alpha*sign(v) instead of sigma2*v (fluid-damper behaviour)",
    "F_visc = sigma2*v_ref*|v/v_ref|^alpha*sign(v),  v_ref = 0.01 m/s  (alpha = 1: sigma2*v)",
    "the velocity-dependent part of the force is not proportional to the velocity: the "
    "sliding residual grows (or saturates) with speed, like a fluid damper's",
    1, params, 0,
    NULL, NULL, NULL, NULL, viscous, NULL, NULL, NULL,
    NULL, NULL, /* rates, lag */
};
