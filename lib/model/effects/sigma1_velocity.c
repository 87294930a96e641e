/* Effect "sigma1-velocity": micro-damping that fades with velocity,
 *     sigma1(v) = sigma1*exp(-(v/vd)^2),
 * which keeps the bristle damping in presliding but removes it in gross
 * sliding, where a constant sigma1 adds a spurious damping (Olsson et al.
 * 1998).  It is parametrised by inv_vd = 1/vd so that the null value,
 * inv_vd = 0 (vd infinite), is the base model exactly. */
#include <math.h>

#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"inv_vd", "s/m", 0.0, 1e5, 0.0, 300.0, 0,
     "1/vd, vd the velocity over which the micro-damping fades: sigma1*exp(-(v*inv_vd)^2)"},
};

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    double r = in->v_elem * p[0];
    (void)state;
    lvl->sigma1 *= exp(-r * r);
}

const lf_effect_type lf_effect_sigma1_velocity = {
    LF_EFFECT_ABI,
    "sigma1-velocity",
    "micro-damping that fades with velocity, sigma1*exp(-(v/vd)^2)",
    "sigma1(v) = sigma1*exp(-(v*inv_vd)^2),  inv_vd = 1/vd",
    "the bristle micro-damping acts in presliding but fades in gross sliding: the residual "
    "appears where the bristle deflection changes while the element slides fast",
    1, params, 0,
    NULL, NULL, NULL, level, NULL, NULL, NULL, NULL,
    NULL, NULL, /* rates, lag */
};
