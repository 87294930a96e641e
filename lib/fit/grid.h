/* lugrefit — private: the grid fitter type (fit.h, "grid"). */
#ifndef LF_FIT_GRID_H
#define LF_FIT_GRID_H

#include "lugrefit/fit.h"

/* The variable-projection grid over the objective's free base parameters
 * (σ0, vs, Fs; Fc at the data's sliding level unless fixed; σ1, σ2 in
 * closed form); the other parameters at the objective's reference values.
 * u: out, the best point; s->starts: the best points that are not grid
 * neighbours of a better one, best first.  The lattice is ranked in the
 * straight-line between-sample model (the cheapest; it only ranks
 * starting points a factor 3-5 apart). */
int lf_grid_minimise(lf_objective *o, const lf_fitter_options *opt, double *u,
                     lf_fitter_summary *s, lf_error *err);

#endif
