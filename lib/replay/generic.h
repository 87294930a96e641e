/* lugrefit — private: the replay of a model with effects, and its one step.
 *
 * lf_step_start / lf_step_advance are the exact-ZOH step of a model with
 * effects (the base LuGre when it has none), one interval at a time — the
 * linear between-sample model (LF_BETWEEN_LINEAR): the record replay in
 * that model (lf_replay_effects) and the devices (lib/device), the
 * building and the exports (lib/device/export/lfx.h replicates it) all
 * step through this one update.  The smooth between-sample model is the
 * record replay's alone (it needs the spline through the samples on both
 * sides of an interval, which a step-by-step simulator does not have). */
#ifndef LF_REPLAY_GENERIC_H
#define LF_REPLAY_GENERIC_H

#include "lugrefit/effect.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "replay/between.h"

/* The state a model carries from one interval to the next: the bristle
 * deflection z [m], each effect's own states, and whether |z| has once
 * exceeded 1e-3 of the presliding length g/σ0 (a clearance goes slack at a
 * zero crossing of z only after that: before its first load the element
 * has no side yet).  Plain data: copy it to commit or revert. */
typedef struct lf_step_state {
    double z;
    double st[LF_MODEL_MAX_EFFECTS][LF_EFFECT_MAX_STATES];
    int loaded;
} lf_step_state;

/* Relaxed state (z = 0, not loaded) and the effects' init hooks at the
 * first sample; in->t, t0, x, volt (and h, a as known) filled by the
 * caller, v = 0 (x_elem, v_elem are set here).  Returns the sum of the
 * effects' outputs at that sample [N] (the caller adds σ2·v for a non-zero
 * first velocity). */
double lf_step_start(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in);

/* One interval ending at in->t with the velocity held (the exact
 * zero-order hold): the caller fills in->t, h (> 0), x (the stroke at t),
 * v (Δx/h), a, volt and t0; x_elem and v_elem are set here.  Advances s
 * and returns the force at in->t [N]; *z (may be NULL) gets the bristle
 * deflection there.  No checks (p validated by the caller). */
double lf_step_advance(const lf_model *m, const double *p, lf_step_state *s, lf_step_input *in,
                       double *z);

/* force[i] (and zout[i] if non-NULL) for a model with effects, in the
 * between-sample model rm; no checks. */
void lf_replay_effects(const lf_model *m, const double *p, const lf_history *h,
                       const lf_replay_mode *rm, double *force, double *zout);

/* The same replay with the forces' sensitivities: dF row-major
 * h->n × m->np, ∂F_i/∂p_j (generic.c's header says what they follow).
 * Only for a model whose effects all supply the derivatives of their hooks
 * (lf_model_has_sensitivities); no checks. */
void lf_replay_effects_sens(const lf_model *m, const double *p, const lf_history *h,
                            const lf_replay_mode *rm, double *force, double *dF);
/* The SSR of one parameter set in mode rm, base model or effects (no
 * checks; NaN when memory runs out). */
double lf_replay_ssr_one(const lf_model *m, const double *p, const lf_history *h,
                         const lf_replay_mode *rm);

/* The base model's levels of an interval, before any effect changes them:
 * the LuGre parameters of p, the Stribeck exponent 2, the element's
 * velocity v_elem [m/s] for the Stribeck curve and the viscous force
 * σ2·v_elem [N]; engaged, no stop at zero.  The replay and the
 * continuous-stroke truth (synth/truth.c) start from it. */
static inline void lf_step_level_base(const double *p, double v_elem, lf_step_level *lvl)
{
    lvl->sigma0 = p[LF_P_SIGMA0];
    lvl->sigma1 = p[LF_P_SIGMA1];
    lvl->Fc = p[LF_P_FC];
    lvl->Fs = p[LF_P_FS];
    lvl->vs = p[LF_P_VS];
    lvl->delta = 2.0;
    lvl->v_strib = v_elem;
    lvl->viscous = p[LF_P_SIGMA2] * v_elem;
    lvl->engaged = 1;
    lvl->stop_at_zero = 0;
}

#endif
