/* lugrefit — private: the built-in effects catalogue, in the order of the
 * README's effect table.  Each effect is one file in lib/model/effects/ defining
 * `const lf_effect_type lf_effect_<id>`; add it here to register it. */
#ifndef LF_EFFECTS_CATALOGUE_H
#define LF_EFFECTS_CATALOGUE_H

#include "lugrefit/effect.h"

#define LF_EFFECT_CATALOGUE(X) \
    X(stribeck_shape)          \
    X(asymmetry)               \
    X(position)                \
    X(thermal)                 \
    X(nonlinear_viscous)       \
    X(frictional_lag)          \
    X(sensor_delay)            \
    X(offset)                  \
    X(spring)                  \
    X(inertia)                 \
    X(sigma1_velocity)         \
    X(backlash)

/* The built-in effects implement only the derivative hooks (effect.h, ABI
 * 3); their plain hooks call them with no directions, so that a value and
 * its derivative come from the same lines. */
static const lf_tangent lf_values_only = {0, 0};

/* A derivative hook: inlined into its plain hook (which calls it with no
 * directions), so that the value replay pays no extra call. */
#if defined(__GNUC__)
#define LF_DERIVATIVE_HOOK static inline __attribute__((always_inline))
#else
#define LF_DERIVATIVE_HOOK static inline
#endif

#define LF_EFFECT_DECLARE_(id) extern const lf_effect_type lf_effect_##id;
LF_EFFECT_CATALOGUE(LF_EFFECT_DECLARE_)
#undef LF_EFFECT_DECLARE_

#endif
