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
    opt->stall_variances = 0.0;
    opt->stall_window = 10;
}

/* The backend's table (core/module.h), or NULL with err set and the summary
 * cleared as the backends' solve functions would leave it. */
static const void *backend(const char *name, size_t size, const char *what,
                           lf_lsq_summary *summary, lf_error *err)
{
    const void *t;
    if (lf_module_load(name, size, what, &t, err) == LF_OK)
        return t;
    if (summary) {
        memset(summary, 0, sizeof *summary);
        summary->initial_cost = summary->final_cost = NAN;
    }
    return NULL;
}

int lf_lsq_ceres(const lf_lsq_problem *pb, const lf_lsq_options *opt, double *u,
                 lf_lsq_summary *summary, lf_error *err)
{
    const lf_lsq_ceres_module *m =
        backend("ceres", sizeof *m, "the Ceres backend of the fit (--method auto or ceres)",
                summary, err);
    return m ? m->solve(pb, opt, u, summary, err) : LF_EINTERNAL;
}

int lf_lsq_nlopt(const lf_lsq_problem *pb, const char *algorithm, const lf_lsq_options *opt,
                 double *u, lf_lsq_summary *summary, lf_error *err)
{
    const lf_lsq_nlopt_module *m =
        backend("nlopt", sizeof *m, "the NLopt backend of the fit (--method nlopt:ALGORITHM)",
                summary, err);
    return m ? m->solve(pb, algorithm, opt, u, summary, err) : LF_EINTERNAL;
}
