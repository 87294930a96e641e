/* lugrefit — the fitter types (fit.h): one table of functions, every fit
 * of the toolkit goes through it.  The local types adapt an objective
 * (objective.h) to the bounded least-squares backends of fit/lsq.h; the
 * grid is fit/grid.c. */
#include <stdio.h>
#include <string.h>

#include "fit/grid.h"
#include "fit/lsq.h"
#include "lugrefit/fit.h"
#include "lugrefit/objective.h"

void lf_fitter_default_options(lf_fitter_options *opt) { lf_lsq_default_options(opt); }

/* the backends' callback: the objective itself */
static int eval_objective(void *ctx, const double *u, double *r, double *J)
{
    return lf_objective_eval(ctx, u, r, J);
}

static int problem_of(lf_objective *o, double *lo, double *hi, lf_lsq_problem *pb,
                      lf_error *err)
{
    pb->nres = lf_objective_nres(o);
    pb->nu = lf_objective_nfree(o);
    if (pb->nu == 0)
        return lf_error_set(err, LF_EUSAGE, "nothing to fit: every parameter is fixed");
    lf_objective_bounds(o, lo, hi);
    pb->lo = lo;
    pb->hi = hi;
    pb->eval = eval_objective;
    pb->ctx = o;
    return LF_OK;
}

static int ceres_minimise(lf_objective *o, const lf_fitter_options *opt, double *u,
                          lf_fitter_summary *s, lf_error *err)
{
    double lo[LF_MODEL_MAX_PARAMS], hi[LF_MODEL_MAX_PARAMS];
    lf_lsq_problem pb;
    int rc = problem_of(o, lo, hi, &pb, err);
    if (rc != LF_OK)
        return rc;
    return lf_lsq_ceres(&pb, opt, u, s, err);
}

static int nlopt_minimise(lf_objective *o, const lf_fitter_options *opt, double *u,
                          lf_fitter_summary *s, lf_error *err)
{
    double lo[LF_MODEL_MAX_PARAMS], hi[LF_MODEL_MAX_PARAMS];
    lf_lsq_problem pb;
    int rc;
    if (!opt->variant || !*opt->variant)
        return lf_error_set(err, LF_EUSAGE, "nlopt: name the algorithm (nlopt:LN_BOBYQA)");
    if ((rc = problem_of(o, lo, hi, &pb, err)) != LF_OK)
        return rc;
    return lf_lsq_nlopt(&pb, opt->variant, opt, u, s, err);
}

static const lf_fitter_type grid_type = {
    "grid",
    "log grid over sigma0 x vs x Fs/Fc with sigma1, sigma2 solved in closed form (variable "
    "projection)",
    1, 0, lf_grid_minimise};
static const lf_fitter_type ceres_type = {
    "ceres", "Levenberg-Marquardt (Ceres, dense QR) with the objective's Jacobian", 0, 0,
    ceres_minimise};
static const lf_fitter_type nlopt_type = {"nlopt", "any NLopt algorithm on the SSR", 0, 1,
                                          nlopt_minimise};

const lf_fitter_type *const lf_fitter_grid = &grid_type;
const lf_fitter_type *const lf_fitter_ceres = &ceres_type;
const lf_fitter_type *const lf_fitter_nlopt = &nlopt_type;

static const lf_fitter_type *const table[] = {&grid_type, &ceres_type, &nlopt_type};
#define NTYPES (sizeof table / sizeof *table)

size_t lf_fitter_count(void) { return NTYPES; }

const lf_fitter_type *lf_fitter_get(size_t i) { return i < NTYPES ? table[i] : NULL; }

const lf_fitter_type *lf_fitter_find(const char *method, const char **variant)
{
    size_t i, len;
    const char *colon;
    if (variant)
        *variant = NULL;
    if (!method)
        return NULL;
    colon = strchr(method, ':');
    len = colon ? (size_t)(colon - method) : strlen(method);
    for (i = 0; i < NTYPES; i++)
        if (strlen(table[i]->name) == len && strncmp(table[i]->name, method, len) == 0) {
            if (table[i]->needs_variant != (colon != NULL && colon[1] != '\0'))
                return NULL;
            if (variant && colon)
                *variant = colon + 1;
            return table[i];
        }
    return NULL;
}
