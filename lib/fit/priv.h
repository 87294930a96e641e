/* lugrefit — private: the stages of the fit pipeline (lib/fit/). */
#ifndef LF_FIT_PRIV_H
#define LF_FIT_PRIV_H

#include "lugrefit/fit.h"
#include "lugrefit/objective.h"

/* χ²₁ at p = 0.001: the data decide between the between-sample models */
#define LF_FIT_BETWEEN_DECISIVE 10.83

/* Appends a sentence to res->warnings (truncated when full). */
void lf_fit_warn(lf_fit_result *res, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;

/* A malloc'ed formatted string (NULL on failure). */
char *lf_fit_dupfmt(const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 1, 2)))
#endif
    ;

/* Stages 4 and 5 (fit.h) at the optimum u of objective o: standard
 * errors, intervals corrected along the profile, correlations,
 * identifiability with its sentences, and the dependence on the
 * between-sample model.  res->ssr and res->rms must be set; fills the
 * rest of the uncertainty fields of res and res->params. */
int lf_fit_uncertainty(lf_objective *o, const double *u, lf_fit_result *res, lf_error *err);

#endif
