/* Effect "position": the friction level varies along the stroke (a wear
 * track, a misaligned or tapered band, uneven clamping).  A quadratic
 * profile in the friction element's displacement x (stroke, or the element's
 * own displacement when e.g. backlash is on):
 *     Fc(x), Fs(x) = Fc, Fs x k(x),   k(x) = 1 + pos1*x + pos2*x^2.
 * pos1 tilts the level along the stroke, pos2 makes it rise (or fall)
 * towards both ends.  A level cannot turn negative: k is clamped at
 * K_MIN (a parameter set that drives it that low over the stroke is far
 * outside the plausible range; the clamp keeps the replay defined). */
#include "model/effects/catalogue.h"

#define K_MIN 1e-3

static const lf_param_info params[] = {
    {"pos1", "1/m", -1e3, 1e3, 0.0, 10.0, 0,
     "linear variation of the friction level along the stroke: k(x) = 1 + pos1*x + pos2*x^2"},
    {"pos2", "1/m^2", -1e6, 1e6, 0.0, 2000.0, 0,
     "quadratic variation of the friction level along the stroke (rise towards both ends)"},
};

static void level(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl)
{
    double x = in->x_elem, k = 1.0 + (p[0] + p[1] * x) * x;
    (void)state;
    if (k < K_MIN)
        k = K_MIN;
    lvl->Fc *= k;
    lvl->Fs *= k;
}

const lf_effect_type lf_effect_position = {
    LF_EFFECT_ABI,
    "position",
    "friction level varies along the stroke (wear track, misalignment)",
    "Fc(x) = Fc*k(x),  Fs(x) = Fs*k(x),  k(x) = max(1 + pos1*x + pos2*x^2, 1e-3)",
    "the friction level changes along the stroke (a wear track, misalignment): the sliding "
    "residual correlates with the stroke position rather than with time or velocity",
    2, params, 0,
    NULL, NULL, NULL, level, NULL, NULL, NULL, NULL,
    NULL, NULL, /* rates, lag */
};
