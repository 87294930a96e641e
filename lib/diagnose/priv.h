/* lugrefit — private: the pieces of the diagnosis (lib/diagnose/). */
#ifndef LF_DIAGNOSE_PRIV_H
#define LF_DIAGNOSE_PRIV_H

#include <stddef.h>

#include "lugrefit/diagnose.h"
#include "lugrefit/effect.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"

#define DG_MAXP LF_MODEL_MAX_PARAMS

/* ---- refit.c: a quick bounded least-squares refit ----------------------
 *
 * The free parameters are mapped to u (log θ for positive parameters,
 * θ/scale otherwise), the residuals are f − F over the counted samples,
 * the Jacobian comes from lf_replay_jacobian (plain lugre) or from central
 * differences in u (one-sided at a bound), the columns evaluated in
 * parallel (OpenMP).  Levenberg–Marquardt is Ceres' (fit/lsq.h) with a
 * loose tolerance: the diagnosis needs SSR to ~1e-7 relative, not 1e-12. */
typedef struct dg_fit {
    const lf_model *m;
    const lf_history *h;
    size_t n;                 /* counted samples */
    size_t nfree;
    int idx[DG_MAXP];         /* model index of free variable k */
    int logp[DG_MAXP];
    double scale[DG_MAXP];
    double lo[DG_MAXP], hi[DG_MAXP]; /* bounds in u */
    double theta[DG_MAXP];    /* the full vector (fixed values kept) */
    double *F;                /* h->n scratch */
    double *dF;               /* h->n × np scratch (analytic Jacobian) */
    double *fd;               /* nthreads × 2 × h->n scratch (finite differences) */
    int nthreads;
    size_t evals;
} dg_fit;

/* Sets up the map around theta (m->np values): parameter j is free unless
 * fixed[j] (fixed may be NULL).  Bounds: the parameter's own, and for the
 * base parameters in log space a factor 1e3 either side of theta.  Returns
 * LF_OK or LF_EINTERNAL (out of memory). */
int dg_fit_init(dg_fit *c, const lf_model *m, const lf_history *h, const double *theta,
                const unsigned char *fixed, lf_error *err);
void dg_fit_clear(dg_fit *c);

void dg_fit_theta_to_u(const dg_fit *c, const double *theta, double *u);
void dg_fit_u_to_theta(const dg_fit *c, const double *u, double *theta);

/* Model force at theta (full vector) into F (h->n); SSR over the counted
 * samples into *ssr (may be NULL).  0 ok, 1 unusable parameters / NaN. */
int dg_force(const lf_model *m, const lf_history *h, const double *theta, double *F,
             double *ssr);

/* The Jacobian of the model force with respect to the free u at theta:
 * cols[k*n + i] = ∂F_i/∂u_k over the counted samples i (column-major,
 * n = c->n).  Columns `first`..nfree-1 only (first = 0: all).  0 ok. */
int dg_fit_jacobian(dg_fit *c, const double *theta, size_t first, double *cols);

/* Levenberg–Marquardt from theta (in/out: the best point found, always at
 * least as good as the start).  *ssr: its SSR.  max_iter iterations.
 * Returns LF_OK unless nothing could be evaluated. */
int dg_fit_run(dg_fit *c, double *theta, int max_iter, double *ssr, lf_error *err);

/* ---- linalg.c: small dense linear algebra ------------------------------ */

/* Orthonormalises the p columns of A (n × p, column-major, overwritten by
 * Q) against the nb orthonormal columns of B (may be NULL) and among
 * themselves: modified Gram–Schmidt, two passes.  Column j is dropped
 * (Q_j = 0, keep[j] = 0) when less than tol of its norm is left.  R
 * (p × p, R[i*p + j]) is the upper-triangular factor of the part of A
 * outside B.  Returns the rank. */
size_t dg_gs_orth(const double *B, size_t nb, double *A, size_t n, size_t p, double tol,
                  double *R, unsigned char *keep);
/* g = Qᵀy (0 for dropped columns). */
void dg_gs_project(const double *Q, size_t n, size_t p, const unsigned char *keep,
                   const double *y, double *g);
/* Solves R·β = g over the kept columns (β = 0 for dropped ones). */
void dg_gs_solve(const double *R, size_t p, const unsigned char *keep, const double *g,
                 double *beta);
/* One-sided Jacobi SVD of the p × p row-major W: W = U·diag(sigma)·Vᵀ; W is
 * overwritten by U·diag(sigma). */
void dg_svd_small(double *W, size_t p, double *sigma, double *V);

/* What the raw stroke's record error is made of (analysed once per
 * diagnosis: the stroke-quality analysis is not cheap): ok = 0 when it
 * cannot be analysed; q the stroke-quality analysis; quantum the
 * transducer step [m] (0 when the record's scatter does not show one);
 * white the white noise beyond it [m] (rms); scatter the whole white
 * scatter [m]. */
typedef struct dg_stroke {
    int ok;
    lf_stroke_quality q;
    double quantum, white, scatter;
} dg_stroke;
void dg_stroke_analyse(const lf_history *h, dg_stroke *st);

/* ---- data.c: the data judged before the model -------------------------- */

/* Appends the findings for h to d->data (noise: the force-noise estimate,
 * p: the parameter set's values, for σ0 and Fc; m its model). */
int dg_data_findings(lf_diagnosis *d, const lf_history *h, const lf_model *m, const double *p,
                     const dg_stroke *st, lf_error *err);

/* ---- floor.c: what the data cannot tell -------------------------------- */

/* After --smooth (h->smooth_width > 0): the model-force error the stroke's
 * remaining quantisation and noise leave, e_F, by a parametric bootstrap
 * (the smoothed stroke re-quantised with the detected step and noise,
 * smoothed again with the same width, replayed at theta; the rms change of
 * the force over the counted samples outside the span of the null's
 * Jacobian (what a refit cannot absorb), over a few replicates); sets
 * d->stroke_force_error, d->transducer_floor = sqrt(noise² + e_F²) and
 * d->rms_over_floor.  F: the replay of h at theta.  Leaves them NaN when
 * the stroke was not smoothed.  LF_OK or LF_EINTERNAL (out of memory). */
int dg_transducer_floor(lf_diagnosis *d, const lf_history *h, const lf_model *m,
                        const double *theta, const unsigned char *fixed, const double *F,
                        const dg_stroke *st, lf_error *err);

/* The between-sample checks (after the candidates): a significant, material
 * candidate whose effect is a delay of at most half a sample interval
 * counts only when it is so under the other between-sample model too; and
 * when the verdict would not be "adequate", whether the null model refitted
 * under the other between-sample model reaches the floor (the model is then
 * exact up to its between-sample assumption).  theta0, ssr0: the null's
 * refit; fixed: the parameter set's fixed flags. */
int dg_between_checks(lf_diagnosis *d, const lf_history *h, const lf_model *m0,
                      const double *theta0, double ssr0, const unsigned char *fixed,
                      lf_error *err);

/* ---- regimes.c: the residual by regime, whiteness, correlations -------- */

int dg_regimes(lf_diagnosis *d, const lf_history *h, const double *resid, lf_error *err);
void dg_whiteness(lf_diagnosis *d, const lf_history *h, const double *resid);
void dg_correlations(lf_diagnosis *d, const lf_history *h, const double *resid);

/* Regime flags of sample i for the named regime (the same definitions as
 * dg_regimes), used to say where two candidates differ.  Returns the
 * number of regimes written (names into names[], flags into fl: n × nreg
 * row-major, 1 = in the regime). */
size_t dg_regime_masks(const lf_history *h, size_t bins, unsigned char **fl,
                       char (*names)[48], char (*groups)[16], double *lo, double *hi,
                       size_t maxreg);

/* ---- candidates.c: the tests --------------------------------------------- */

int dg_candidates(lf_diagnosis *d, const lf_history *h, const lf_paramset *ps,
                  const struct lf_registry *reg, const double *theta0, double ssr0,
                  const double *F0, lf_error *err);

/* ---- shared helpers ------------------------------------------------------ */

double dg_now(void);
int dg_counted(const lf_history *h, size_t i);
lf_diag_finding *dg_add_finding(lf_diagnosis *d, const char *kind, lf_diag_severity sev,
                                double value);

#endif
