/* lugrefit — the bounded least-squares problem: default options, and the two
 * backends' entry points, which load their modules on first use
 * (core/module.h). */
#include "fit/lsq.h"

#include <math.h>
#include <string.h>

void lf_lsq_default_options(lf_lsq_options *opt)
{
    if (!opt)
        return;
    opt->max_iterations = 200;
    opt->function_tolerance = 1e-12;
    opt->gradient_tolerance = 1e-14;
    opt->parameter_tolerance = 1e-10;
    opt->max_evaluations = 20000;
    opt->max_seconds = 0.0;
    opt->threads = 1;
}

/* What the backends' solve functions leave in a summary they could not
 * fill. */
static void summary_clear(lf_lsq_summary *s)
{
    if (!s)
        return;
    memset(s, 0, sizeof *s);
    s->initial_cost = s->final_cost = NAN;
}

int lf_lsq_ceres(const lf_lsq_problem *pb, const lf_lsq_options *opt, double *u,
                 lf_lsq_summary *summary, lf_error *err)
{
    const void *t;
    int rc = lf_module_load("ceres", sizeof(lf_lsq_ceres_module),
                            "the Ceres backend of the fit (--method auto or ceres)", &t, err);
    if (rc != LF_OK) {
        summary_clear(summary);
        return rc;
    }
    return ((const lf_lsq_ceres_module *)t)->solve(pb, opt, u, summary, err);
}

int lf_lsq_nlopt(const lf_lsq_problem *pb, const char *algorithm, const lf_lsq_options *opt,
                 double *u, lf_lsq_summary *summary, lf_error *err)
{
    const void *t;
    int rc = lf_module_load("nlopt", sizeof(lf_lsq_nlopt_module),
                            "the NLopt backend of the fit (--method nlopt:ALGORITHM)", &t, err);
    if (rc != LF_OK) {
        summary_clear(summary);
        return rc;
    }
    return ((const lf_lsq_nlopt_module *)t)->solve(pb, algorithm, opt, u, summary, err);
}
