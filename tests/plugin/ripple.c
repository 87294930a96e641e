/* A worked example of a user's effect, loaded with --plugin: a periodic
 * friction ripple along the stroke.
 *
 * A machined or ground friction surface (a band with a lay, a rod with a
 * thread-like grinding pattern, a segmented pad) gives a friction level that
 * repeats with the surface pattern's wavelength:
 *     Fc(x), Fs(x) = Fc, Fs x (1 + ripple_amp*sin(2*pi*x/ripple_wavelength)),
 * x the friction element's displacement.  ripple_amp = 0 is the plain model.
 *
 * Build (outside the source tree, against an installed lugrefit):
 *     gcc -shared -fPIC -O2 -I<prefix>/include ripple.c -o ripple.so
 * Use:
 *     lugrefit effects --plugin ./ripple.so ripple
 *     lugrefit fit data.csv --plugin ./ripple.so --model lugre+ripple
 *
 * The plugin needs only the header: lf_registry_add is resolved from the
 * lugrefit program that loads it. */
#include <math.h>

#include "lugrefit/effect.h"

/* The parameter table: name, SI unit, bounds [lo, hi], the null value (the
 * effect vanishes), a typical value (scaling, and a second start of a fit),
 * positive (1: fitted in log space), meaning.  Names must not clash with
 * any other effect's. */
static const lf_param_info ripple_params[] = {
    {"ripple_amp", "1", -0.5, 0.5, 0.0, 0.05, 0,
     "relative amplitude of the friction ripple along the stroke"},
    {"ripple_wavelength", "m", 1e-4, 1.0, 2e-3, 2e-3, 1,
     "wavelength of the surface pattern along the stroke"},
};

/* Rejects a parameter set the hooks cannot use (here: none beyond the
 * bounds, but a level that may turn negative is worth a message). */
static int ripple_check(const double *p, lf_error *err)
{
    if (fabs(p[0]) >= 1.0)
        return lf_error_set(err, LF_EDATA, "ripple_amp = %g: |ripple_amp| must be below 1",
                            p[0]);
    return LF_OK;
}

/* Step 3 of a replay step: scale this interval's friction levels.  The
 * derivative hook (ABI 3, optional) does the same and carries the
 * tangents, so that fits use the exact Jacobian: with
 *     k = 1 + A·sin(φ),  φ = 2π·x/λ,
 *     ∂k = sin(φ)·∂A + A·cos(φ)·(2π/λ)·(∂x − x·∂λ/λ),
 * A and λ being this effect's parameters 0 and 1 (directions tg->col and
 * tg->col + 1), ∂x the element displacement's tangent. */
static void ripple_level_d(const double *p, const double *state, const double *dstate,
                           const lf_step_input *in, const lf_step_input_d *din,
                           lf_step_level *lvl, lf_step_level_d *dlvl, const lf_tangent *tg)
{
    const double two_pi = 6.283185307179586, x = in->x_elem, lam = p[1];
    const double phi = two_pi * x / lam, s = sin(phi), c = cos(phi);
    double dk[LF_MODEL_MAX_PARAMS];
    size_t j;
    (void)state;
    (void)dstate;
    for (j = 0; j < tg->nd; j++) {
        double dx = din->x_elem[j] - (j == tg->col + 1 ? x / lam : 0.0);
        dk[j] = (j == tg->col ? s : 0.0) + p[0] * c * two_pi / lam * dx;
    }
    lf_step_level_scale(lvl, dlvl, 1.0 + p[0] * s, dk, tg);
}

/* The plain hook: the derivative hook with no directions. */
static void ripple_level(const double *p, const double *state, const lf_step_input *in,
                         lf_step_level *lvl)
{
    static const lf_tangent values_only = {0, 0};
    ripple_level_d(p, state, NULL, in, NULL, lvl, NULL, &values_only);
}

static const lf_effect_type ripple = {
    LF_EFFECT_ABI,
    "ripple",
    "periodic friction ripple along the stroke (surface pattern of the friction band)",
    "Fc(x), Fs(x) = Fc, Fs x (1 + ripple_amp*sin(2*pi*x/ripple_wavelength))",
    "the friction level repeats along the stroke with the surface pattern: the sliding "
    "residual is periodic in the stroke position",
    2, ripple_params, 0,               /* np, param, nstate */
    ripple_check, NULL, NULL,          /* check, init, kinematics */
    ripple_level, NULL, NULL, NULL,    /* level, viscous, output, update */
    NULL,                              /* post */
    NULL, NULL,                        /* rates, lag (ABI 2) */
    NULL, NULL, ripple_level_d,        /* init_d, kinematics_d, level_d (ABI 3) */
    NULL, NULL, NULL, NULL,            /* viscous_d, output_d, update_d, lag_d */
};

/* The one symbol lugrefit looks for. */
int lugrefit_plugin_register(lf_registry *reg, lf_error *err);

int lugrefit_plugin_register(lf_registry *reg, lf_error *err)
{
    return lf_registry_add(reg, &ripple, err);
}
