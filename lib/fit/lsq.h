/* lugrefit — private: the bounded nonlinear least-squares problem that the
 * fit backends (Ceres, NLopt) solve, independent of the friction model.
 *
 *   minimise  ½·Σ r_i(u)²   subject to  lo_j <= u_j <= hi_j
 *
 * u: nu free variables (the fit driver maps them to model parameters, e.g.
 * u = log θ for positive parameters).  Residuals r: nres values.  The
 * Jacobian J is row-major, nres × nu: J[i*nu + j] = ∂r_i/∂u_j.
 */
#ifndef LF_FIT_LSQ_H
#define LF_FIT_LSQ_H

#include <stddef.h>

#include "core/module.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The callback contract (SUNDIALS style): return 0 = ok; > 0 = this trial
 * point is unusable (non-finite, outside the model's domain), reject it and
 * try another (a backend treats it as an infinitely bad step); < 0 = fatal,
 * stop.  r must be filled when non-NULL; J when non-NULL. */
typedef int (*lf_lsq_eval_fn)(void *ctx, const double *u, double *r, double *J);

typedef struct lf_lsq_problem {
    size_t nres;          /* number of residuals (> 0) */
    size_t nu;            /* number of free variables (> 0) */
    const double *lo;     /* [nu] lower bounds (-INFINITY allowed) */
    const double *hi;     /* [nu] upper bounds (INFINITY allowed) */
    lf_lsq_eval_fn eval;  /* residuals and optional Jacobian */
    void *ctx;            /* passed to eval */
} lf_lsq_problem;

typedef struct lf_lsq_options {
    int max_iterations;       /* default 200 */
    double function_tolerance;/* relative cost change, default 1e-12 */
    double gradient_tolerance;/* default 1e-14 */
    double parameter_tolerance;/* relative step, default 1e-10 */
    int max_evaluations;      /* NLopt: cost evaluations, default 20000 */
    double max_seconds;       /* 0 = no limit */
    int threads;              /* Ceres threads, default 1 */
    /* Ceres: converged when the last stall_window accepted steps together
     * lowered Σ r² by less than stall_variances residual variances
     * (Σ r²/(nres − nu) at the current point): further steps could move
     * the estimate by a small fraction of its standard error only (the
     * crawl along a flat, curved valley).  Default 0 (off), window 10. */
    double stall_variances;
    int stall_window;
} lf_lsq_options;

void lf_lsq_default_options(lf_lsq_options *opt);

typedef struct lf_lsq_summary {
    int converged;            /* 1 when a convergence criterion was met */
    int iterations;
    int evaluations;          /* residual evaluations */
    int jacobian_evaluations;
    double initial_cost;      /* ½ Σ r² at the start */
    double final_cost;        /* ½ Σ r² at the returned u */
    char message[256];        /* why it stopped, in the backend's words */
} lf_lsq_summary;

/* Levenberg–Marquardt (Ceres, trust region, dense QR, analytic Jacobian
 * from eval).  u: in = start (inside the bounds), out = solution.
 * Returns LF_OK when the solver ran (check summary->converged), LF_EINTERNAL
 * if it could not run, eval reported a fatal error or the module
 * lugrefit-ceres.so is missing (below); never prints. */
int lf_lsq_ceres(const lf_lsq_problem *pb, const lf_lsq_options *opt, double *u,
                 lf_lsq_summary *summary, lf_error *err);

/* Any NLopt algorithm by name ("LN_BOBYQA", "LD_LBFGS", "GN_DIRECT_L",
 * "GN_CRS2_LM", … — the names of nlopt_algorithm_name / the NLOPT_ enum
 * without the prefix, case-insensitive).  Minimises f(u) = Σ r² (gradient
 * 2·Jᵀr for LD_/GD_ algorithms).  Global (GN_/GD_) algorithms need finite
 * bounds: LF_EUSAGE otherwise.  LF_EUSAGE for an unknown name, listing a
 * few valid ones. */
int lf_lsq_nlopt(const lf_lsq_problem *pb, const char *algorithm, const lf_lsq_options *opt,
                 double *u, lf_lsq_summary *summary, lf_error *err);

/* The modules behind the two backends (core/module.h): lugrefit-ceres.so
 * (fit/ceres.cc) and lugrefit-nlopt.so (fit/nlopt.c).  lf_lsq_ceres and
 * lf_lsq_nlopt load them on their first call and call solve, which has the
 * contract of the function it stands behind.  When the module cannot be
 * loaded those return LF_EINTERNAL with the loader's message, and a cleared
 * summary. */
typedef struct lf_lsq_ceres_module {
    lf_module_head head;
    int (*solve)(const lf_lsq_problem *pb, const lf_lsq_options *opt, double *u,
                 lf_lsq_summary *summary, lf_error *err);
} lf_lsq_ceres_module;

typedef struct lf_lsq_nlopt_module {
    lf_module_head head;
    int (*solve)(const lf_lsq_problem *pb, const char *algorithm, const lf_lsq_options *opt,
                 double *u, lf_lsq_summary *summary, lf_error *err);
} lf_lsq_nlopt_module;

#ifdef __cplusplus
}
#endif
#endif
