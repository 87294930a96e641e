/* lugrefit — private: the replay of a model with effects. */
#ifndef LF_REPLAY_GENERIC_H
#define LF_REPLAY_GENERIC_H

#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "replay/between.h"

/* force[i] (and zout[i] if non-NULL) for a model with effects, in the
 * between-sample model rm; no checks. */
void lf_replay_effects(const lf_model *m, const double *p, const lf_history *h,
                       const lf_replay_mode *rm, double *force, double *zout);

/* The SSR of one parameter set in mode rm, base model or effects (no
 * checks; NaN when memory runs out). */
double lf_replay_ssr_one(const lf_model *m, const double *p, const lf_history *h,
                         const lf_replay_mode *rm);

#endif
