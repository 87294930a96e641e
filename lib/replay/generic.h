/* lugrefit — private: the replay of a model with effects. */
#ifndef LF_REPLAY_GENERIC_H
#define LF_REPLAY_GENERIC_H

#include "lugrefit/history.h"
#include "lugrefit/model.h"

/* force[i] (and zout[i] if non-NULL) for a model with effects; no checks. */
void lf_replay_effects(const lf_model *m, const double *p, const lf_history *h, double *force,
                       double *zout);

#endif
