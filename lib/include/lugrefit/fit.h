/* lugrefit — identifying the parameters (the `fit` command).
 *
 * Minimises the sum of squared force residuals over one or more test
 * histories that share one parameter set.  The pipeline:
 *
 *   1. ranges from the data: Fc and σ2 from a straight line through the
 *      sliding force against |v|, the presliding stiffness range from the
 *      stroke amplitude, vs from the velocities the test reaches;
 *   2. the global stage ("grid"): a log grid over σ0 × vs × Fs/Fc with Fc
 *      at its estimate, σ1 and σ2 solved in closed form at every point
 *      (the force is linear in them: variable projection);
 *   3. local refinement from the best distinct grid points ("ceres":
 *      Levenberg–Marquardt with the analytic Jacobian of the replay
 *      recurrence; or any NLopt algorithm), positive parameters in log
 *      space, σ1, σ2 bounded below by 0;
 *   4. uncertainty at the optimum: s² = SSR/(N − p), covariance
 *      s²·(JᵀJ)⁻¹ from an SVD of the column-scaled Jacobian, 95 %
 *      intervals, the correlation matrix, and identifiability;
 *   5. what the data cannot tell: the fit is redone under the other
 *      between-sample assumption (history.h: smooth ↔ linear) — linearised,
 *      a chord Gauss–Newton iteration from the optimum with the Jacobian of
 *      step 4 — and the shift of every estimate is reported.  A parameter
 *      that moves by more than its standard error while the data cannot
 *      tell the two assumptions apart (their sums of squares within
 *      χ²₁(0.999) = 10.83 noise variances) is flagged "between-sample
 *      sensitive", with the reason in words and the sampling rate that
 *      would pin it; when the data reject the alternative that is said
 *      once; when they prefer it, a warning says to refit with it.
 *
 * Fitter backends are type objects (GSL style): lf_fitter_grid,
 * lf_fitter_ceres, lf_fitter_nlopt; `--method auto` is grid → ceres.
 */
#ifndef LUGREFIT_FIT_H
#define LUGREFIT_FIT_H

#include <stddef.h>

#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/params.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lf_fitter_type {
    const char *name;    /* "grid", "ceres", "nlopt" */
    const char *summary; /* one line; static */
} lf_fitter_type;

extern const lf_fitter_type *const lf_fitter_grid;
extern const lf_fitter_type *const lf_fitter_ceres;
extern const lf_fitter_type *const lf_fitter_nlopt;

typedef struct lf_fit_options {
    /* "auto" (grid → ceres), "grid", "ceres", "nlopt:ALGORITHM" (e.g.
     * "nlopt:LN_BOBYQA", "nlopt:GN_CRS2_LM"); NULL = "auto". */
    const char *method;
    /* Start point (values of the same model); NULL = the global stage
     * (for "ceres"/"nlopt" a NULL start means: start from the grid's best). */
    const lf_paramset *start;
    /* Fixed parameters: fixed[j] != 0 holds parameter j at fix_value[j]. */
    unsigned char fixed[LF_MODEL_MAX_PARAMS];
    double fix_value[LF_MODEL_MAX_PARAMS];
    /* Bounds [SI] per parameter; NaN = the default (from the data). */
    double lo[LF_MODEL_MAX_PARAMS], hi[LF_MODEL_MAX_PARAMS];
    int max_iterations;   /* local stage, default 1000 (a test that never slides past
                             the Stribeck range leaves Fc and vs in a long valley);
                             the local stage has also converged once ten accepted
                             steps lower the SSR by less than 0.01 residual
                             variances (the rest could move the estimate by about
                             0.1 standard error) */
    int starts;           /* distinct grid points refined, default 3 (the first to
                             convergence, the others 8 iterations in the linear
                             between-sample model, continued in the histories' own
                             when they overtake it there; none once a start is at the
                             model-free noise floor) */
    /* Progress: called with (done, total) during the global stage;
     * non-zero return cancels (LF_EINTERNAL "cancelled").  May be NULL. */
    int (*progress)(void *ctx, size_t done, size_t total);
    void *progress_ctx;
} lf_fit_options;

/* Fills *opt with the defaults (auto, no start, nothing fixed, data bounds). */
void lf_fit_default_options(lf_fit_options *opt);

typedef struct lf_fit_result {
    lf_paramset *params;      /* owned: values, stderr, ci95, identifiable, fixed, fit */
    size_t np;                /* model parameters */
    size_t nfree;             /* free parameters */
    size_t n;                 /* residuals (samples that count, all files) */
    double ssr, rms, sigma;   /* sigma = sqrt(SSR/(n − nfree)) [N] */
    double *cov;              /* [np × np] row-major covariance, SI; NaN for fixed */
    double *corr;             /* [np × np] correlation; NaN for fixed */
    double singular[LF_MODEL_MAX_PARAMS]; /* of the relative-sensitivity matrix / sigma */
    double *null_vector;      /* [nfree] the least-determined combination (relative units) */
    int free_index[LF_MODEL_MAX_PARAMS];  /* model index of free parameter k */
    double rel_effect[LF_MODEL_MAX_PARAMS]; /* rms force change [N] for a 100 % change (linear) */
    char *explain[LF_MODEL_MAX_PARAMS];   /* owned sentences, NULL where identifiable */
    unsigned char at_bound[LF_MODEL_MAX_PARAMS]; /* 1 = ended on a bound */
    char warnings[2048];      /* plain sentences, "" if none */
    char method[64];          /* what ran, e.g. "grid+ceres" */
    char solver_message[256]; /* the local solver's last word on the returned point */
    int converged;            /* local stage met a convergence criterion */
    size_t grid_points, evaluations, iterations;
    double seconds;
    /* step 5 (params holds the shifts, flags and notes per parameter) */
    int between;              /* the between-sample model fitted (of the first file) */
    double between_value[LF_MODEL_MAX_PARAMS]; /* the estimates under the alternative,
                                                  NaN for fixed / not computed */
    double between_rms;       /* [N] the alternative's rms there (NaN: not computed) */
    double between_dchi;      /* (SSR_alt − SSR)/σ²: > 10.83 the data reject the
                                 alternative, < −10.83 they prefer it (a warning) */
    char between_summary[512];/* a sentence when the data reject the alternative
                                 although the estimates would move; "" otherwise */
} lf_fit_result;

/* Fits model m to histories h[0..nh-1] (each with a force channel; they
 * share one parameter set).  On success *out is a new result (free with
 * lf_fit_result_free).  Errors: LF_EUSAGE (bad method or options),
 * LF_EDATA (unusable data), LF_EINTERNAL (the solver failed, did not
 * converge, or produced NaN — the message says why — or its module,
 * lugrefit-ceres.so or lugrefit-nlopt.so, cannot be loaded: see
 * lugrefit/modules.h; lf_fit starts loading it in the background before the
 * grid stage).  A result that ends on a bound is returned with LF_OK and
 * says so in warnings/at_bound. */
int lf_fit(const lf_model *m, const lf_history *const *h, size_t nh, const lf_fit_options *opt,
           lf_fit_result **out, lf_error *err);

/* NULL is a no-op. */
void lf_fit_result_free(lf_fit_result *r);

/* Profile of the SSR over parameter `name`, the other free parameters
 * re-optimised (warm-started along the grid).  values[k], k < npts: the
 * grid (log-spaced when log != 0), filled in; ssr[k]: the profiled SSR
 * (NaN where the refit failed).  base: the fit to start from. */
int lf_fit_profile(const lf_model *m, const lf_history *const *h, size_t nh,
                   const lf_fit_result *base, const char *name, double lo, double hi,
                   size_t npts, int log, double *values, double *ssr, lf_error *err);

/* A model-free estimate of the measured force's white-noise level [N],
 * from its fourth differences (var(d4) = 70σ²), robust to the signal. */
double lf_force_noise_estimate(const lf_history *h);

#ifdef __cplusplus
}
#endif
#endif
