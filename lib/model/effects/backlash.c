/* Effect "backlash": a clearance (band slack, pin clearance) between the
 * actuator, whose stroke x is measured, and the friction element.
 *
 * While engaged, the element follows the stroke.  After a reversal its
 * bristles first unload elastically (the LuGre presliding branch); when
 * their deflection z reaches zero the connection goes slack: no force is
 * transmitted (F = 0, z = 0) while the stroke crosses the clearance.  The
 * element re-engages, from z = 0, once the stroke has travelled `gap` past
 * the point where it went slack (or comes back to that point).  So each
 * reversal shows a flat zero-force segment of width gap in the force-stroke
 * loop, and the loop's reversals are shifted by gap.
 *
 * The instant of going slack is found inside the sample interval from the
 * closed-form bristle update (the engine's stop_at_zero), and the return of
 * contact likewise, so the force is continuous in every parameter.
 *
 * States: [0] engaged (1/0), [1] stroke where the connection went slack,
 * [2] direction of motion then (±1).
 * gap = 0: every hook returns at once — the base model exactly.
 *
 * Derivatives: the slack point moves with the crossing instant the engine
 * reports (its tangent in lf_step_output_d.crossing), the return of
 * contact with the gap and the slack point; the engaged flag and the
 * direction are switches (no tangent). */
#include <math.h>

#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"gap", "m", 0.0, 0.01, 0.0, 5e-4, 0,
     "clearance the stroke crosses, at zero force, after the element unloads at a reversal"},
};

LF_DERIVATIVE_HOOK void init_d(const double *p, double *state, double *dstate, const lf_step_input *first,
                   const lf_step_input_d *dfirst, const lf_tangent *tg)
{
    size_t j;
    (void)p;
    (void)first;
    (void)dfirst;
    state[0] = 1.0;
    state[1] = 0.0;
    state[2] = 0.0;
    for (j = 0; j < 3 * tg->nd; j++)
        dstate[j] = 0.0;
}

LF_DERIVATIVE_HOOK void kinematics_d(const double *p, double *state, double *dstate, lf_step_input *in,
                         lf_step_input_d *din, const lf_tangent *tg)
{
    const double *ds1 = dstate ? dstate + tg->nd : NULL;
    double s;
    size_t j;
    if (p[0] == 0.0 || state[0] != 0.0)
        return;
    /* slack: how far past the slack point, in the direction of motion then */
    s = (in->x - state[1]) * state[2];
    if (s >= p[0] || s <= 0.0) {
        /* contact again within this interval: the element moves only by the
         * stroke beyond the contact point (sub-sample exact, so the force is
         * continuous in gap) */
        const int far = s >= p[0];
        const double beyond = far ? s - p[0] : s;
        for (j = 0; j < tg->nd; j++) {
            const double dbeyond =
                (din->x[j] - ds1[j]) * state[2] - (far && j == tg->col ? 1.0 : 0.0);
            din->v_elem[j] =
                state[2] * (dbeyond / in->h - beyond * din->h[j] / (in->h * in->h));
        }
        state[0] = 1.0;
        in->v_elem = state[2] * beyond / in->h;
        return;
    }
    in->v_elem = 0.0;
    for (j = 0; j < tg->nd; j++)
        din->v_elem[j] = 0.0;
}

LF_DERIVATIVE_HOOK void level_d(const double *p, const double *state, const double *dstate,
                    const lf_step_input *in, const lf_step_input_d *din, lf_step_level *lvl,
                    lf_step_level_d *dlvl, const lf_tangent *tg)
{
    (void)in;
    (void)dstate;
    (void)din;
    (void)dlvl;
    (void)tg;
    if (p[0] == 0.0)
        return;
    if (state[0] == 0.0)
        lvl->engaged = 0;
    else
        lvl->stop_at_zero = 1; /* go slack at the exact instant z reaches 0 */
}

/* the slack point x0 + c·(x − x0), x0 = x − v·h the interval's start */
LF_DERIVATIVE_HOOK void update_d(const double *p, double *state, double *dstate, const lf_step_input *in,
                     const lf_step_input_d *din, const lf_step_output *out,
                     const lf_step_output_d *dout, const lf_tangent *tg)
{
    const double c = out->crossing, x0 = in->x - in->v * in->h;
    double *ds1 = dstate ? dstate + tg->nd : NULL;
    size_t j;
    if (p[0] == 0.0 || state[0] == 0.0 || !(c > 0.0))
        return;
    /* the bristles unloaded to zero at this fraction of the interval (the
     * engine stopped z there): the connection goes slack at that point of
     * the stroke, continuous in every parameter */
    for (j = 0; j < tg->nd; j++) {
        const double dx0 = din->x[j] - din->v[j] * in->h - in->v * din->h[j];
        ds1[j] = dx0 + dout->crossing[j] * (in->x - x0) + c * (din->x[j] - dx0);
    }
    state[0] = 0.0;
    state[1] = x0 + c * (in->x - x0);
    state[2] = in->v_elem > 0.0 ? 1.0 : -1.0;
}

/* The plain hooks: the derivative hooks with no directions (effect ABI 3).
 * The same few wrapper lines stand in every effect file that has these
 * hooks, deliberately: each effect is a self-contained unit with the
 * ABI's two faces, as a plugin's must be, and the wrappers are inlined
 * into the value replay (no shared macro to read through). */
static void init(const double *p, double *state, const lf_step_input *first)
{
    init_d(p, state, NULL, first, NULL, &lf_values_only);
}

static void kinematics(const double *p, double *state, lf_step_input *in)
{
    kinematics_d(p, state, NULL, in, NULL, &lf_values_only);
}

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    level_d(p, state, NULL, in, NULL, lvl, NULL, &lf_values_only);
}

static void update(const double *p, double *state, const lf_step_input *in,
                   const lf_step_output *out)
{
    update_d(p, state, NULL, in, NULL, out, NULL, &lf_values_only);
}

const lf_effect_type lf_effect_backlash = {
    LF_EFFECT_ABI,
    "backlash",
    "a dead band after each reversal: the friction element re-engages only after the "
    "stroke has travelled a gap",
    "engaged: the element follows x; after a reversal, when z unloads to 0 the connection "
    "goes slack: F = 0, z = 0 until x has travelled gap (band slack, pin clearance)",
    "the friction element re-engages only after the stroke has travelled a gap: after each "
    "reversal the force sits at zero over the gap before it builds up again",
    1, params, 3,
    NULL, init, kinematics, level, NULL, NULL, update, NULL,
    NULL, NULL, /* rates, lag */
    init_d, kinematics_d, level_d, NULL, NULL, update_d, NULL, /* the derivatives */
};
