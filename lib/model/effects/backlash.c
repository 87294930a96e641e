/* Effect "backlash": a dead band (band slack, pin clearance) between the
 * stroke and the friction element.  The element's displacement x_e follows
 * the stroke x through a play operator of width gap:
 *     x_e <- clamp(x_e, x - gap/2, x + gap/2),
 * so after each reversal the stroke travels up to the gap before it drives
 * the element again; while it crosses the gap the element stands still
 * (v_e = 0): its bristle deflection, and so its friction force, is held,
 * and the viscous term, which follows v_e, is zero.  v_e over an interval
 * is (x_e(t) - x_e(t-h))/h.  x_e starts at the first sample's stroke (the
 * element centred in the gap).  gap = 0: x_e = x, the base model exactly.
 *
 * This is the play model of the effect interface (the hooks change the
 * element's motion, not its force law); a clearance through which no force
 * at all is transmitted would also need the force to drop in the gap. */
#include "model/effects/catalogue.h"

static const lf_param_info params[] = {
    {"gap", "m", 0.0, 0.01, 0.0, 5e-5, 0,
     "total free play the stroke travels after a reversal before it drives the element"},
};

static void init(const double *p, double *state, const lf_step_input *first)
{
    (void)p;
    state[0] = first->x_elem;
}

static void kinematics(const double *p, double *state, lf_step_input *in)
{
    double half = 0.5 * p[0], x = in->x_elem, xe = state[0];
    if (p[0] == 0.0) {
        state[0] = x;
        return;
    }
    if (xe < x - half)
        xe = x - half;
    else if (xe > x + half)
        xe = x + half;
    in->v_elem = (xe - state[0]) / in->h;
    in->x_elem = xe;
    state[0] = xe;
}

const lf_effect_type lf_effect_backlash = {
    LF_EFFECT_ABI,
    "backlash",
    "a dead band after each reversal: the friction element re-engages only after the "
    "stroke has travelled a gap",
    "x_e = clamp(x_e, x - gap/2, x + gap/2),  v_e = dx_e/dt;  the friction element "
    "sees x_e, v_e",
    "the friction element re-engages only after the stroke has travelled a gap: after each "
    "reversal the force stays flat over the gap before it reverses, widening the loop",
    1, params, 1,
    NULL, init, kinematics, NULL, NULL, NULL, NULL, NULL,
};
