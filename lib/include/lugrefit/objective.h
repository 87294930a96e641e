/* lugrefit — the objective: what every fit of the toolkit minimises.
 *
 * One problem description (in the style of GSL's multifit_nlinear_fdf): a
 * model, one or several test histories that share one parameter set, a
 * weight per history, the between-sample model the replays use, and the
 * parameter map — which parameters are free and in which coordinates they
 * are fitted.  `fit`, `fit --profile`, joint fits, the diagnosis's
 * screening and refits all evaluate their residuals, sums of squares and
 * Jacobians here, and every solver (lf_fitter_type, fit.h) consumes it
 * the same way.
 *
 * Residuals.  For history f (weight w_f) and each sample i that counts
 * (its mask: --max-stroke, --window), in file order then sample order,
 *     r = √w_f · (f_meas,i − F_model,i)      [N]
 * and SSR = Σ r² [N²].  nres is the number of such samples.
 *
 * The parameter map (defined here once).  Free parameter k is model
 * parameter j = free_index[k]; its coordinate is
 *     u_k = ln θ_j          for a positive parameter (lf_param_info.positive),
 *     u_k = θ_j / scale_k   otherwise,
 * with bounds [lo, hi] in θ mapped the same way (a positive parameter's
 * lower bound <= 0 becomes hi·1e-12).  Fixed parameters keep the value of
 * the reference vector.  The scales (the Fc-scale rule): σ1 and σ2 (and
 * any parameter in N·s/m) Fc/v_max, Fc the reference vector's Coulomb
 * level and v_max the fastest |v| of the histories; a parameter in N
 * 1 % of Fc; any other |typical − null|, else |typical|, else 1.  Scales
 * only condition the problem (and set the finite-difference steps); they
 * do not change its solution.
 *
 * The Jacobian J = ∂r/∂u (nres × nfree, row-major) comes from the forward
 * sensitivities of the replay (lf_replay_sensitivities, replay.h): exact
 * for the discrete model, for the base model and every effect that
 * supplies the derivatives of its hooks (effect.h, ABI 3: the whole
 * built-in catalogue), in both between-sample models.  A model with an
 * effect that has no derivative hooks (a plugin written for ABI 1 or 2)
 * falls back to central differences in u; lf_objective_jacobian_method
 * says which, and `fit` prints it.
 *
 * Thread safety.  An lf_objective holds scratch buffers and counters: one
 * objective must not be evaluated from two threads at once; objectives
 * built over the same (read-only) model and histories may be used
 * concurrently, one per thread.  The model, the registry its effects come
 * from and the histories must outlive the objective and stay unchanged.
 */
#ifndef LUGREFIT_OBJECTIVE_H
#define LUGREFIT_OBJECTIVE_H

#include <stddef.h>

#include "lugrefit/api.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lf_objective lf_objective;

/* Which between-sample model the replays of an objective use. */
enum {
    LF_OBJECTIVE_OWN = -1,  /* each history's own (h->between): the default */
    LF_OBJECTIVE_OTHER = -2 /* each history's other one (smooth <-> linear) */
    /* or LF_BETWEEN_SMOOTH / LF_BETWEEN_LINEAR for every history */
};

/* A new objective over histories h[0..nh-1] (each with a force channel
 * and at least 2 samples) for model m.  weights: nh values > 0 (copied),
 * or NULL for 1 each.  The map starts with every parameter free, at the
 * model's typical values, within its own bounds (see lf_objective_map).
 * NULL on failure (LF_EDATA for unusable histories or weights,
 * LF_EINTERNAL out of memory).  The array h is copied; the model and the
 * histories it points to are not. */
LF_API lf_objective *lf_objective_alloc(const lf_model *m, const lf_history *const *h, size_t nh,
                                        const double *weights, lf_error *err);

/* NULL is a no-op. */
LF_API void lf_objective_free(lf_objective *o);

/* Sets the parameter map.  theta: m->np reference values (SI; fixed
 * parameters keep theirs, and Fc sets the scales); fixed: m->np flags
 * (nonzero = held at theta), or NULL; lo, hi: m->np bounds in θ, NaN (or
 * NULL arrays) for the parameter's own bounds (lf_param_info).  Returns
 * LF_EUSAGE when a free parameter's lower bound is not below its upper
 * one (naming it). */
LF_API int lf_objective_map(lf_objective *o, const double *theta, const unsigned char *fixed,
                            const double *lo, const double *hi, lf_error *err);

/* Sets which between-sample model the replays use (LF_OBJECTIVE_OWN,
 * LF_OBJECTIVE_OTHER, LF_BETWEEN_SMOOTH or LF_BETWEEN_LINEAR); returns
 * the previous setting. */
LF_API int lf_objective_set_between(lf_objective *o, int between);

/* Sizes: counted samples of all histories (the residuals), free
 * parameters, model parameters. */
LF_API size_t lf_objective_nres(const lf_objective *o);
LF_API size_t lf_objective_nfree(const lf_objective *o);
LF_API const lf_model *lf_objective_model(const lf_objective *o);

/* Model index of free parameter k (k < nfree), or -1. */
LF_API int lf_objective_free_index(const lf_objective *o, size_t k);

/* Whether free parameter k is fitted as ln θ (1) or θ/scale (0), and its
 * scale [parameter unit per unit of u] (1 for a log coordinate). */
LF_API int lf_objective_is_log(const lf_objective *o, size_t k);
LF_API double lf_objective_scale(const lf_objective *o, size_t k);

/* The reference vector (m->np values; fixed parameters' values). */
LF_API const double *lf_objective_reference(const lf_objective *o);

/* Coordinates <-> parameters.  u: nfree values; theta: m->np values
 * (u_to_theta fills the fixed ones from the reference vector). */
LF_API void lf_objective_u_to_theta(const lf_objective *o, const double *u, double *theta);
LF_API void lf_objective_theta_to_u(const lf_objective *o, const double *theta, double *u);

/* The bounds in u (nfree values each; ±INFINITY where unbounded). */
LF_API void lf_objective_bounds(const lf_objective *o, double *lo, double *hi);

/* Clamps u into the bounds in place. */
LF_API void lf_objective_clamp(const lf_objective *o, double *u);

/* dθ_j/du_k of free parameter k at theta (θ_j for a log coordinate, the
 * scale otherwise). */
LF_API double lf_objective_dtheta_du(const lf_objective *o, size_t k, const double *theta);

/* Residuals r (nres, may be NULL) and Jacobian J (nres × nfree row-major,
 * ∂r_i/∂u_k, may be NULL) at u.  The solver callback contract (fit/lsq.h):
 * 0 ok; 1 the point is unusable (parameters out of the model's domain, a
 * non-finite force) — reject it; < 0 fatal (out of memory). */
LF_API int lf_objective_eval(lf_objective *o, const double *u, double *r, double *J);

/* Residuals r (nres) at the full parameter vector theta (m->np values,
 * free ones included); *ssr (may be NULL) their sum of squares.  0 ok,
 * 1 theta cannot be replayed. */
LF_API int lf_objective_residuals(lf_objective *o, const double *theta, double *r, double *ssr);

/* The sum of squares at the full parameter vector theta [N²] (weighted),
 * NaN when theta cannot be replayed. */
LF_API double lf_objective_ssr(lf_objective *o, const double *theta);

/* The model force of history f at theta into F (h[f]->n values, every
 * sample, caller-owned).  LF_EDATA for invalid parameters, LF_EINTERNAL
 * for a non-finite force. */
LF_API int lf_objective_force(lf_objective *o, size_t f, const double *theta, double *F,
                              lf_error *err);

/* How the Jacobian is computed: 1 analytic (forward sensitivities), 0
 * central differences.  *why (may be NULL) points at a sentence the
 * objective owns for the latter ("effect 'ripple' was built for effect
 * ABI 2, ..."), "" otherwise. */
LF_API int lf_objective_jacobian_analytic(const lf_objective *o, const char **why);

/* Evaluations so far: residual vectors and Jacobians. */
LF_API size_t lf_objective_evaluations(const lf_objective *o);
LF_API size_t lf_objective_jacobians(const lf_objective *o);

/* What the data say before any model is fitted (the fit's stage 1 and the
 * grid's lattice): over all histories, the fastest |v| [m/s], the median
 * |v| of moving samples, the largest stroke excursion from the mean [m],
 * and a straight line through the sliding force against |v| at speeds
 * above 0.3·v_max (intercept fc0 [N], slope s2_0 [N·s/m]), and the rms
 * measured force [N] over the counted samples. */
typedef struct lf_data_ranges {
    double vmax, vmed, xamp, fc0, s2_0, frms;
} lf_data_ranges;

/* LF_EDATA when the stroke never moves or the force is zero. */
LF_API int lf_objective_data_ranges(const lf_objective *o, lf_data_ranges *dr, lf_error *err);

/* The histories (not copied), their number, and the weight of history f
 * (NULL / NaN past the end). */
LF_API const lf_history *lf_objective_history(const lf_objective *o, size_t f);
LF_API size_t lf_objective_nhist(const lf_objective *o);
LF_API double lf_objective_weight(const lf_objective *o, size_t f);

#ifdef __cplusplus
}
#endif
#endif
