/* lugrefit — the bounded least-squares problem: default options. */
#include "fit/lsq.h"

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
