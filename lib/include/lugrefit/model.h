/* lugrefit — model descriptions: the LuGre base plus effects.
 *
 * A model is a description, not a simulation: its name ("lugre" or
 * "lugre+EFFECT[+EFFECT…]"), and a flat parameter table (names, SI units,
 * bounds, null values).  Parameter vectors are plain double arrays of
 * length model->np, in table order, SI units.  No I/O happens here.
 *
 * The LuGre base (parameter indices LF_P_*):
 *   dz/dt = v − σ0·|v|·z / g(v),   g(v) = Fc + (Fs − Fc)·exp(−(v/vs)²)
 *   F     = σ0·z + σ1·dz/dt + σ2·v
 */
#ifndef LUGREFIT_MODEL_H
#define LUGREFIT_MODEL_H

#include <stddef.h>

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LF_MODEL_MAX_PARAMS 48
#define LF_MODEL_MAX_EFFECTS 12

/* Indices of the base parameters in every LuGre-family model. */
enum { LF_P_SIGMA0 = 0, LF_P_SIGMA1, LF_P_SIGMA2, LF_P_FC, LF_P_FS, LF_P_VS,
       LF_P_NBASE };

typedef struct lf_param_info {
    const char *name;   /* e.g. "sigma0"; static storage */
    const char *unit;   /* SI unit as written in parameter files, e.g. "N/m" */
    double lo, hi;      /* physical bounds (inclusive); hi may be INFINITY */
    double null_value;  /* the value at which the term vanishes (effects) */
    double typical;     /* a plausible magnitude, used for scaling and defaults */
    int positive;       /* 1: strictly positive, fitted in log space */
    const char *meaning;/* one-line description; static */
} lf_param_info;

struct lf_effect_type;

typedef struct lf_model {
    char name[256];                        /* canonical spelling */
    size_t np;                             /* number of parameters */
    lf_param_info param[LF_MODEL_MAX_PARAMS];
    size_t n_effects;                      /* 0 for plain "lugre" */
    const char *effect[LF_MODEL_MAX_EFFECTS]; /* effect names; owned by the types */
    /* the effect types (owned by their registry, which must outlive the
     * model) and the index of each effect's first parameter in p[] */
    const struct lf_effect_type *etype[LF_MODEL_MAX_EFFECTS];
    size_t eoffset[LF_MODEL_MAX_EFFECTS];
} lf_model;

/* Parses a model string against the built-in effect catalogue and returns a
 * new description (free with lf_model_free).  NULL or "" means "lugre".
 * Unknown effects give LF_EUSAGE with the list of known ones.  Effects from
 * plugins: lf_model_alloc_with (effect.h). */
lf_model *lf_model_alloc(const char *spec, lf_error *err);

/* Deep copy; NULL on allocation failure. */
lf_model *lf_model_copy(const lf_model *m, lf_error *err);

/* NULL is a no-op. */
void lf_model_free(lf_model *m);

/* Index of a parameter by name, or -1.  m and name must not be NULL. */
int lf_model_index(const lf_model *m, const char *name);

/* Writes the model's typical values into p[0..np-1]. */
void lf_model_typical(const lf_model *m, double *p);

/* Checks p against the bounds and for finiteness; LF_EDATA names the first
 * offending parameter.  Also runs each effect's own check. */
int lf_model_check(const lf_model *m, const double *p, lf_error *err);

/* Whether a replay of model m can give its forward sensitivities
 * (lf_replay_sensitivities, replay.h): every effect supplies the
 * derivatives of its hooks (effect.h, ABI 3).  When not, a sentence naming
 * the first effect that does not goes into why (size bytes; may be NULL).
 * m must not be NULL. */
int lf_model_has_sensitivities(const lf_model *m, char *why, size_t size);

/* The LuGre Stribeck curve g(v) [N] for base parameters p (SI). */
double lf_lugre_g(const double *p, double v);

#ifdef __cplusplus
}
#endif
#endif
