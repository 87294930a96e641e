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

/* Step 3 of a replay step: scale this interval's friction levels. */
static void ripple_level(const double *p, const double *state, const lf_step_input *in,
                         lf_step_level *lvl)
{
    const double two_pi = 6.283185307179586;
    double k = 1.0 + p[0] * sin(two_pi * in->x_elem / p[1]);
    (void)state;
    lvl->Fc *= k;
    lvl->Fs *= k;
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
};

/* The one symbol lugrefit looks for. */
int lugrefit_plugin_register(lf_registry *reg, lf_error *err);

int lugrefit_plugin_register(lf_registry *reg, lf_error *err)
{
    return lf_registry_add(reg, &ripple, err);
}
