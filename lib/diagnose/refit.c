/* lugrefit — the diagnosis's refits (see priv.h): the objective of
 * lib/objective over the one history, minimised by the fitter type every
 * fit uses (Ceres' Levenberg–Marquardt), with the diagnosis's own bounds
 * and a looser tolerance. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "diagnose/priv.h"
#include "lugrefit/fit.h"
#include "lugrefit/replay.h"

/* a base parameter fitted in log space stays within this factor of the
 * parameters diagnosed (a refit polishes, it does not search) */
#define DG_BASE_RANGE 1e3
/* the diagnosis needs sums of squares to ~1e-7 relative, not 1e-12 */
#define DG_FUNCTION_TOLERANCE 1e-9
#define DG_PARAMETER_TOLERANCE 1e-10

int dg_counted(const lf_history *h, size_t i)
{
    return !h->mask || h->mask[i];
}

int dg_force(const lf_model *m, const lf_history *h, const double *theta, double *F, double *ssr)
{
    size_t i;
    double s = 0.0;
    if (lf_model_check(m, theta, NULL) != LF_OK)
        return 1;
    if (lf_replay(m, theta, h, F, NULL, NULL) != LF_OK)
        return 1;
    if (ssr) {
        for (i = 0; i < h->n; i++)
            if (dg_counted(h, i)) {
                double r = h->f[i] - F[i];
                s += r * r;
            }
        if (!isfinite(s))
            return 1;
        *ssr = s;
    }
    return 0;
}

void dg_fit_theta_to_u(const dg_fit *c, const double *theta, double *u)
{
    lf_objective_theta_to_u(c->o, theta, u);
}

void dg_fit_u_to_theta(const dg_fit *c, const double *u, double *theta)
{
    lf_objective_u_to_theta(c->o, u, theta);
}

void dg_fit_clear(dg_fit *c)
{
    if (!c)
        return;
    lf_objective_free(c->o);
    free(c->F);
    free(c->J);
    c->o = NULL;
    c->F = c->J = NULL;
}

int dg_fit_init(dg_fit *c, const lf_model *m, const lf_history *h, const double *theta,
                const unsigned char *fixed, lf_error *err)
{
    const lf_history *hs[1] = {h};
    double lo[DG_MAXP], hi[DG_MAXP];
    size_t j;
    int rc;
    memset(c, 0, sizeof *c);
    c->m = m;
    c->h = h;
    for (j = 0; j < m->np; j++) {
        const lf_param_info *pi = &m->param[j];
        lo[j] = hi[j] = NAN;
        if (j < LF_P_NBASE && pi->positive && theta[j] > 0.0) {
            lo[j] = fmax(pi->lo, theta[j] / DG_BASE_RANGE);
            hi[j] = fmin(pi->hi, theta[j] * DG_BASE_RANGE);
        }
    }
    if (!(c->o = lf_objective_alloc(m, hs, 1, NULL, err)))
        return err ? err->status : LF_EINTERNAL;
    if ((rc = lf_objective_map(c->o, theta, fixed, lo, hi, err)) != LF_OK) {
        dg_fit_clear(c);
        return rc;
    }
    c->n = lf_objective_nres(c->o);
    c->nfree = lf_objective_nfree(c->o);
    lf_objective_bounds(c->o, c->lo, c->hi);
    c->F = malloc(h->n * sizeof *c->F);
    c->J = malloc((c->n ? c->n : 1) * (c->nfree ? c->nfree : 1) * sizeof *c->J);
    if (!c->F || !c->J) {
        dg_fit_clear(c);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    return LF_OK;
}

int dg_fit_jacobian(dg_fit *c, const double *theta, size_t first, double *cols)
{
    double u[DG_MAXP];
    size_t i, k;
    const size_t n = c->n, p = c->nfree;
    lf_objective_theta_to_u(c->o, theta, u);
    if (lf_objective_eval(c->o, u, NULL, c->J) != 0)
        return 1;
    /* J = ∂r/∂u = −∂F/∂u, row-major; cols is ∂F/∂u column-major */
    for (k = first; k < p; k++)
        for (i = 0; i < n; i++)
            cols[k * n + i] = -c->J[i * p + k];
    return 0;
}

int dg_fit_run(dg_fit *c, double *theta, int max_iter, double *ssr, lf_error *err)
{
    const lf_history *h = c->h;
    double u[DG_MAXP], th[DG_MAXP], s0 = INFINITY, s;
    lf_fitter_options fo;
    lf_fitter_summary sum;
    lf_error e2;
    if (dg_force(c->m, h, theta, c->F, &s0) != 0)
        return lf_error_set(err, LF_EDATA, "the start of the refit cannot be replayed");
    *ssr = s0;
    if (c->nfree == 0 || max_iter <= 0)
        return LF_OK;
    lf_objective_theta_to_u(c->o, theta, u);
    lf_objective_clamp(c->o, u);
    lf_fitter_default_options(&fo);
    fo.max_iterations = max_iter;
    fo.function_tolerance = DG_FUNCTION_TOLERANCE;
    fo.parameter_tolerance = DG_PARAMETER_TOLERANCE;
    switch (lf_fitter_ceres->minimise(c->o, &fo, u, &sum, &e2)) {
    case LF_OK:
        break;
    case LF_EINTERNAL: /* out of memory, or the solver could not run */
        return lf_error_set(err, LF_EINTERNAL, "%s", e2.msg);
    default: /* the clamped start cannot be replayed: keep theta */
        return LF_OK;
    }
    c->evals += (size_t)sum.jacobian_evaluations;
    lf_objective_u_to_theta(c->o, u, th);
    if (dg_force(c->m, h, th, c->F, &s) == 0 && s < s0) {
        memcpy(theta, th, c->m->np * sizeof *theta);
        *ssr = s;
    }
    return LF_OK;
}
