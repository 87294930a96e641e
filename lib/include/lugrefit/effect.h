/* lugrefit — the effect interface: physical effects added to the LuGre base.
 *
 * An effect is a type object (GSL style): a parameter table, a number of
 * extra states, and optional hooks called at fixed places of every replay
 * step.  The built-in catalogue and a user's plugin (a shared object loaded
 * with --plugin FILE.so) implement the same interface; nothing else in the
 * toolkit needs to change to add one.
 *
 * One replay step over the interval (t[i-1], t[i]] of length h:
 *
 *   1. in = {t, h, x (stroke at t), v (Δx/h), a (acceleration), volt}
 *   2. kinematics: effects that change the motion the friction element sees
 *      (e.g. backlash) rewrite in.x_elem / in.v_elem;
 *   3. level: effects start from the base parameters in `lvl` and change
 *      the friction element's effective parameters for this interval
 *      (Fc, Fs, vs, the Stribeck exponent, σ0, σ1, the velocity the Stribeck
 *      curve sees);
 *   4. the bristle state z advances by the exact zero-order-hold update with
 *      those effective parameters (held constant over the interval);
 *   5. viscous: an effect may replace σ2·v (lvl.viscous is preset to σ2·v);
 *   6. output: effects add force terms that are not friction (offset, spring,
 *      inertia) to the measured-force prediction;
 *   7. update: effects advance their slow states (thermal energy, lagged
 *      velocity) with the step's friction force and power, using stable
 *      exact-exponential updates;
 *   8. after the whole record: post may transform the force series.
 *
 * With the smooth between-sample model (history.h) an interval is stepped
 * in pieces (split at velocity reversals, sub-stepped where the friction
 * level changes fast): the hooks above then run once per piece, with t, h,
 * x and v those of the piece (v its mean velocity).  The friction level at
 * the piece's two ends comes from extra calls of `level` (and `viscous` at
 * the end) on probes: the same state, the stroke and the velocity AT that
 * instant, h a vanishing fraction of the piece — so `level` and `viscous`
 * must be pure functions of their arguments (they are called more than
 * once per step) and must not divide by in->h without care.  The force at
 * a sample is taken from the probe at its instant.
 *
 * ABI 2 adds two optional hooks after `post`:
 *   rates: the states' time derivatives, for synthetic data from a
 *      continuous stroke (synth integrates the model with an ODE solver,
 *      independent of the replay); an effect with states but no `rates`
 *      cannot be integrated that way (synth says so);
 *   lag: a constant time by which the measured force lags the model force
 *      (a sensor delay): the replay evaluates the model force at t − lag
 *      inside the sample interval, with the between-sample model, instead
 *      of interpolating the force series.
 * A plugin built for ABI 1 still loads; it simply has neither.
 *
 * A plugin is native code run with the user's privileges: see
 * lf_registry_load_plugin for the trust model.
 *
 * Every hook is optional (NULL = not used).  Hooks must be pure functions of
 * their arguments and the effect's own state (no globals, no I/O, no
 * printing) and must not fail: a parameter set they cannot use is rejected
 * earlier by `check`.  All quantities are SI.
 */
#ifndef LUGREFIT_EFFECT_H
#define LUGREFIT_EFFECT_H

#include <stddef.h>

#include "lugrefit/model.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LF_EFFECT_ABI 2           /* bumped when this interface changes */
#define LF_EFFECT_ABI_MIN 1       /* the oldest interface still accepted */
#define LF_EFFECT_MAX_STATES 4

/* What the effects see of one interval. */
typedef struct lf_step_input {
    double t;       /* [s] end of the interval */
    double h;       /* [s] interval length (> 0) */
    double x;       /* [m] measured stroke at t */
    double v;       /* [m/s] stroke velocity over the interval */
    double a;       /* [m/s²] acceleration at t (central difference of v) */
    double volt;    /* [V] command voltage at t, NaN when the data have none */
    double x_elem;  /* [m] the friction element's displacement (= x unless an
                       effect such as backlash changes it) */
    double v_elem;  /* [m/s] its velocity over the interval (= v by default) */
    double t0;      /* [s] time of the first sample (for "early/late") */
} lf_step_input;

/* The friction element's effective parameters for one interval. */
typedef struct lf_step_level {
    double sigma0;   /* [N/m] */
    double sigma1;   /* [N·s/m] */
    double Fc, Fs;   /* [N] levels for this interval's sliding direction */
    double vs;       /* [m/s] */
    double delta;    /* Stribeck exponent (2 in the base model) */
    double v_strib;  /* [m/s] the velocity the Stribeck curve is evaluated at
                        (= v_elem unless e.g. frictional lag changes it) */
    double viscous;  /* [N] the viscous force (preset to σ2·v_elem) */
    int engaged;     /* 1 (preset): the element is driven; 0: it is disconnected
                        (a clearance): it carries no force, its bristles relax
                        (z = 0) and the friction and viscous forces are 0 */
    int stop_at_zero;/* 0 (preset); 1: if z changes sign within this interval
                        from a deflection of more than 1e-3 of the presliding
                        length g/σ0 (a load, not a wiggle), stop it at the exact instant it reaches
                        zero (from the closed-form update) and report that
                        instant in lf_step_output.crossing: the element goes
                        slack there */
} lf_step_level;

/* What the update hook learns of the step. */
typedef struct lf_step_output {
    double friction; /* [N] σ0·z + σ1·dz/dt + viscous: the friction element's force */
    double z;        /* [m] bristle deflection at t */
    double power;    /* [W] friction·v_elem, the power dissipated */
    double crossing; /* with stop_at_zero: the fraction (0, 1] of the interval
                        at which z reached zero (then z = 0 and the force is 0
                        at the end of the interval); 0 when it did not */
} lf_step_output;

typedef struct lf_effect_type {
    int abi;                    /* LF_EFFECT_ABI */
    const char *name;           /* e.g. "thermal"; used in model strings */
    const char *summary;        /* one line: the physical meaning */
    const char *equations;      /* a few lines of text: the equations */
    const char *explanation;    /* a sentence of physics for `diagnose`, e.g.
                                   "friction falls as the device heats: the
                                   residual grows with dissipated energy" */
    size_t np;                  /* number of parameters */
    const lf_param_info *param; /* [np] name, unit, bounds, null value, typical */
    size_t nstate;              /* extra states (<= LF_EFFECT_MAX_STATES) */

    /* Optional: reject a parameter vector (p: this effect's np values) with
     * a message; return LF_OK or LF_EDATA. */
    int (*check)(const double *p, lf_error *err);
    /* Optional: initial states from the first sample. */
    void (*init)(const double *p, double *state, const lf_step_input *first);
    /* Optional hooks of a step (see the header comment). */
    void (*kinematics)(const double *p, double *state, lf_step_input *in);
    void (*level)(const double *p, const double *state, const lf_step_input *in,
                  lf_step_level *lvl);
    void (*viscous)(const double *p, const lf_step_input *in, lf_step_level *lvl);
    double (*output)(const double *p, const double *state, const lf_step_input *in);
    void (*update)(const double *p, double *state, const lf_step_input *in,
                   const lf_step_output *out);
    /* Optional: transform the whole force series in place (t: n times). */
    void (*post)(const double *p, const double *t, double *force, size_t n);

    /* ---- ABI 2 (read only when abi >= 2; see lf_effect_rates_of) ---- */
    /* Optional: dstate[k] = d state[k]/dt [state unit/s] of the continuous
     * model, given the instantaneous input (in->h a vanishing length,
     * in->v = in->v_elem the velocity at in->t) and the friction element's
     * output then (out->crossing 0).
     * Used by synth's continuous truth. */
    void (*rates)(const double *p, const double *state, const lf_step_input *in,
                  const lf_step_output *out, double *dstate);
    /* Optional: the time [s] by which the measured force lags the model's
     * (negative: leads): the replay samples the model force at t − lag. */
    double (*lag)(const double *p);
} lf_effect_type;

/* The ABI-2 hooks of an effect, NULL for an ABI-1 type (whose object is
 * shorter).  e must not be NULL. */
static inline void (*lf_effect_rates_of(const lf_effect_type *e))(const double *,
                                                                   const double *,
                                                                   const lf_step_input *,
                                                                   const lf_step_output *,
                                                                   double *)
{
    return e->abi >= 2 ? e->rates : NULL;
}
static inline double (*lf_effect_lag_of(const lf_effect_type *e))(const double *)
{
    return e->abi >= 2 ? e->lag : NULL;
}

/* ---- registries ------------------------------------------------------- */

/* A set of known effects: the built-in catalogue plus loaded plugins.
 * Models are parsed against a registry.  No global state: each program
 * makes its own. */
typedef struct lf_registry lf_registry;

/* A registry with the built-in catalogue.  NULL on allocation failure. */
lf_registry *lf_registry_alloc(lf_error *err);

/* Frees the registry and unloads its plugins.  Models made from it must be
 * freed first (they point at its effect types).  NULL is a no-op. */
void lf_registry_free(lf_registry *reg);

/* Adds an effect type (not copied: it must outlive the registry).
 * LF_EUSAGE if the name is taken or invalid, the ABI differs, or the
 * parameter table is inconsistent (null value outside the bounds, ...). */
int lf_registry_add(lf_registry *reg, const lf_effect_type *type, lf_error *err);

/* Loads a plugin: dlopen(path) and calls its exported function
 *     int lugrefit_plugin_register(lf_registry *reg, lf_error *err);
 * which adds its effects with lf_registry_add.  LF_ENOINPUT if the file
 * cannot be loaded (missing, not a regular file, not a shared object),
 * LF_EUSAGE if the symbol is missing or it fails (a taken name, another
 * ABI, an inconsistent parameter table).
 *
 * Trust: a plugin is native code.  Loading it runs its constructors and
 * its register function inside the calling process, with that process's
 * privileges (root's, if lugrefit runs as root), and its hooks run during
 * every replay; nothing sandboxes it.  Load only files you would run as a
 * program.  So that the file loaded is the one named, a path without a
 * slash is taken relative to the current directory ("ripple.so" is
 * "./ripple.so"); it is never searched for on the system's library path.
 * The lugrefit program loads plugins only when --plugin is given, and not
 * for --help. */
int lf_registry_load_plugin(lf_registry *reg, const char *path, lf_error *err);

/* Number of effects and effect i (NULL past the end), in catalogue order. */
size_t lf_registry_count(const lf_registry *reg);
const lf_effect_type *lf_registry_get(const lf_registry *reg, size_t i);

/* By name, or NULL. */
const lf_effect_type *lf_registry_find(const lf_registry *reg, const char *name);

/* Parses "lugre[+EFFECT...]" against reg (NULL = the built-in catalogue
 * only) — see lf_model_alloc. */
lf_model *lf_model_alloc_with(const lf_registry *reg, const char *spec, lf_error *err);

/* The model with one more effect appended (a new model; m is unchanged).
 * LF_EUSAGE if m already has it. */
lf_model *lf_model_extend(const lf_model *m, const lf_effect_type *e, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
