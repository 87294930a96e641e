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

/* σ1 ← σ1·e, e = exp(−r²), r = v·inv_vd: ∂e = −2r·e·(inv_vd·∂v + v·∂inv_vd) */
LF_DERIVATIVE_HOOK void level_d(const double *p, const double *state, const double *dstate,
                    const lf_step_input *in, const lf_step_input_d *din, lf_step_level *lvl,
                    lf_step_level_d *dlvl, const lf_tangent *tg)
{
    const double r = in->v_elem * p[0], e = exp(-r * r);
    size_t j;
    (void)state;
    (void)dstate;
    for (j = 0; j < tg->nd; j++) {
        double dr = p[0] * din->v_elem[j] + (j == tg->col ? in->v_elem : 0.0);
        dlvl->sigma1[j] = e * dlvl->sigma1[j] - 2.0 * r * e * lvl->sigma1 * dr;
    }
    lvl->sigma1 *= e;
}

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    level_d(p, state, NULL, in, NULL, lvl, NULL, &lf_values_only);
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
    NULL, NULL, level_d, NULL, NULL, NULL, NULL, /* the derivatives */
};
