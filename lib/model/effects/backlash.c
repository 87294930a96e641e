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
 * gap = 0: every hook returns at once — the base model exactly. */
#include <math.h>

#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"gap", "m", 0.0, 0.01, 0.0, 5e-4, 0,
     "clearance the stroke crosses, at zero force, after the element unloads at a reversal"},
};

static void init(const double *p, double *state, const lf_step_input *first)
{
    (void)p;
    (void)first;
    state[0] = 1.0;
    state[1] = 0.0;
    state[2] = 0.0;
}

static void kinematics(const double *p, double *state, lf_step_input *in)
{
    double s;
    if (p[0] == 0.0 || state[0] != 0.0)
        return;
    /* slack: how far past the slack point, in the direction of motion then */
    s = (in->x - state[1]) * state[2];
    if (s >= p[0] || s <= 0.0) {
        /* contact again within this interval: the element moves only by the
         * stroke beyond the contact point (sub-sample exact, so the force is
         * continuous in gap) */
        double beyond = s >= p[0] ? s - p[0] : s;
        state[0] = 1.0;
        in->v_elem = state[2] * beyond / in->h;
        return;
    }
    in->v_elem = 0.0;
}

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    (void)in;
    if (p[0] == 0.0)
        return;
    if (state[0] == 0.0)
        lvl->engaged = 0;
    else
        lvl->stop_at_zero = 1; /* go slack at the exact instant z reaches 0 */
}

static void update(const double *p, double *state, const lf_step_input *in,
                   const lf_step_output *out)
{
    double x0;
    if (p[0] == 0.0 || state[0] == 0.0 || !(out->crossing > 0.0))
        return;
    /* the bristles unloaded to zero at this fraction of the interval (the
     * engine stopped z there): the connection goes slack at that point of
     * the stroke, continuous in every parameter */
    x0 = in->x - in->v * in->h;
    state[0] = 0.0;
    state[1] = x0 + out->crossing * (in->x - x0);
    state[2] = in->v_elem > 0.0 ? 1.0 : -1.0;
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
};
