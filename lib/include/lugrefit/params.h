/* lugrefit — parameter sets: the "lugrefit-params/1" JSON files (SPEC §3).
 *
 * A parameter set owns its model description and, per parameter, a value
 * (SI), and optionally a standard error, a 95 % interval, an
 * identifiability verdict and a "fixed" flag; plus the fit summary and the
 * data provenance written by `fit`.  The JSON document it was read from is
 * kept (privately) so that unknown keys survive a rewrite.
 */
#ifndef LUGREFIT_PARAMS_H
#define LUGREFIT_PARAMS_H

#include <stddef.h>

#include "lugrefit/model.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LF_PARAMS_FORMAT "lugrefit-params/1"

typedef struct lf_fit_info {
    int present;          /* 0: no "fit" block is written */
    size_t n;             /* samples used */
    double ssr;           /* [N²] */
    double rms;           /* [N] */
    double rel_rms;       /* rms / rms(measured force) */
    double aic, bic;
    char method[64];
    size_t evaluations;
    double seconds;
    /* the between-sample assumption (history.h): the model fitted and the
     * alternative the fit was also (linearly) refitted under, "" if none */
    char between[16], between_alt[16];
    double between_alt_rms; /* [N] the alternative's rms there, NaN if unknown */
} lf_fit_info;

typedef struct lf_data_ref {
    char *path;           /* owned */
    char sha256[65];
    size_t samples;
} lf_data_ref;

typedef struct lf_paramset {
    lf_model *model;          /* owned */
    double *value;            /* [np], SI */
    double *stderr_;          /* [np], NaN = unknown */
    double *ci_lo, *ci_hi;    /* [np], NaN = unknown */
    signed char *identifiable;/* [np], -1 unknown, 0 no, 1 yes */
    unsigned char *fixed;     /* [np], 0/1 */
    /* [np] how far the estimate moves under the alternative between-sample
     * assumption (fit.between_alt): the shift [SI] (NaN unknown), whether it
     * exceeds the standard error (-1 unknown), and the sentence saying why
     * (owned, NULL when not sensitive) */
    double *between_shift;
    signed char *between_sensitive;
    char **between_note;
    lf_fit_info fit;
    lf_data_ref *data;        /* [ndata], owned */
    size_t ndata;
    void *doc_;               /* private: the JSON read, for unknown keys */
} lf_paramset;

/* New set for model m (copied) with the model's typical values.  NULL on
 * failure.  Free with lf_paramset_free. */
lf_paramset *lf_paramset_alloc(const lf_model *m, lf_error *err);

/* NULL is a no-op. */
void lf_paramset_free(lf_paramset *ps);

/* Reads a parameter file.  Required: "format" == "lugrefit-params/1",
 * "model", and parameters.NAME.value for every parameter of the model.
 * A "unit" given on input must be the SI unit of that parameter (accepted
 * spellings: "N.s/m", "N*s/m", "N s/m", "Ns/m", "N·s/m"); anything else is
 * LF_EDATA naming the parameter.  Values must be finite and inside the
 * model's bounds.  LF_ENOINPUT when the file cannot be read; LF_EDATA with
 * "PATH:LINE:COL:" for malformed JSON. */
lf_paramset *lf_paramset_read(const char *path, lf_error *err);

/* Same, from a NUL-terminated string; `name` is used in messages. */
lf_paramset *lf_paramset_parse(const char *text, const char *name,
                               lf_error *err);

struct lf_registry;
/* As lf_paramset_read / _parse, with the model parsed against `reg` (the
 * built-in catalogue plus loaded plugins; NULL = built-ins only). */
lf_paramset *lf_paramset_read_with(const struct lf_registry *reg, const char *path,
                                   lf_error *err);
lf_paramset *lf_paramset_parse_with(const struct lf_registry *reg, const char *text,
                                    const char *name, lf_error *err);

/* Serialises to a malloc'd NUL-terminated JSON string (caller frees), the
 * document read (if any) updated with the current values, so unknown keys
 * are kept.  NULL on failure. */
char *lf_paramset_dump(const lf_paramset *ps, lf_error *err);

/* Writes the JSON atomically (temporary file + rename).  LF_ECANTCREAT when
 * the output cannot be created. */
int lf_paramset_write(const lf_paramset *ps, const char *path, lf_error *err);

/* Value by name; LF_EUSAGE if the model has no such parameter. */
int lf_paramset_get(const lf_paramset *ps, const char *name, double *value,
                    lf_error *err);
int lf_paramset_set(lf_paramset *ps, const char *name, double value,
                    lf_error *err);

/* A new set for model m with the values of ps copied by parameter name;
 * parameters ps lacks take their null values (an effect that is not there
 * yet) and *missing (may be NULL) counts them.  Parameters of ps that m
 * lacks are dropped.  Uncertainty fields are not carried over. */
lf_paramset *lf_paramset_convert(const lf_paramset *ps, const lf_model *m, size_t *missing,
                                 lf_error *err);

/* Appends a provenance record (path copied).  */
int lf_paramset_add_data(lf_paramset *ps, const char *path,
                         const char *sha256, size_t samples, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
