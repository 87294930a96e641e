/* lugrefit — batch QA: every test of a production batch fitted, one
 * parameter set each, and a summary table that flags the devices that
 * stand out from the batch (the `fit --batch` command).
 *
 * The fitting itself is lf_fit and lf_diagnose, once per test; this module
 * holds what comes after: one summary row per device, read back from the
 * two documents written for it (the parameter set, SPEC §3, and the
 * `diagnose --json` document), the outlier statistics over the batch, and
 * the summary as a text table, CSV and JSON.
 *
 * Outliers.  Devices built to one design differ a little (manufacturing
 * spread) and their estimates more (each test's noise); a device stands out
 * when it lies far outside that spread.  For every free parameter that is
 * identifiable in most of the batch, x = log(value) for a positive
 * parameter (spreads are relative) or the value itself otherwise; the
 * batch's centre is the median of x and its spread s = 1.4826·MAD (the
 * standard deviation for a normal spread, robust to the outliers
 * themselves).  A device is flagged on that parameter when
 *     |x − median| > z·s              (default z = 6), and
 *     |x − median| > k·se(x)          (default k = 3: beyond its own
 *                                      uncertainty, so a test too weak to
 *                                      pin the parameter is not flagged),
 * with se(x) = stderr/value (log) or stderr.  The same test on
 * log(rms/noise) flags a fit that is worse than the batch's (one side:
 * "fit"), and on log(noise) a noisier channel ("noise").  A diagnosis that
 * is not adequate is flagged too ("model": the effect it names).  No
 * statistics below min_devices devices (default 8): too few to tell a
 * spread from an outlier.
 *
 * Units: SI throughout; rms and noise in N.
 */
#ifndef LUGREFIT_BATCH_H
#define LUGREFIT_BATCH_H

#include <stddef.h>
#include <stdio.h>

#include "lugrefit/model.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Why a device is flagged (bits of lf_batch_row.flags). */
enum {
    LF_BATCH_PARAM = 1,   /* a parameter outside the batch's spread */
    LF_BATCH_FIT = 2,     /* rms/noise above the batch's */
    LF_BATCH_NOISE = 4,   /* the force channel noisier than the batch's */
    LF_BATCH_MODEL = 8,   /* the diagnosis is not adequate */
    LF_BATCH_FAILED = 16  /* the fit failed */
};

typedef struct lf_batch_row {
    char name[256];            /* the test's file name (no folder) */
    int ok;                    /* 1: fitted; 0: failed, error says why */
    char error[512];
    char model[256];
    size_t np;
    char pname[LF_MODEL_MAX_PARAMS][32];
    char unit[LF_MODEL_MAX_PARAMS][16];
    double value[LF_MODEL_MAX_PARAMS];        /* SI */
    double se[LF_MODEL_MAX_PARAMS];           /* standard errors, NaN unknown */
    double ci_lo[LF_MODEL_MAX_PARAMS], ci_hi[LF_MODEL_MAX_PARAMS]; /* 95 % */
    signed char identifiable[LF_MODEL_MAX_PARAMS]; /* -1 unknown, 0, 1 */
    unsigned char fixed[LF_MODEL_MAX_PARAMS];
    unsigned char positive[LF_MODEL_MAX_PARAMS];   /* fitted in log space */
    size_t n;                  /* samples */
    double rms, noise, ratio;  /* [N], [N], rms/noise (NaN unknown) */
    int diagnosed;             /* 1: the diagnosis below was read */
    int adequate;
    char verdict[32];          /* "adequate", "add-effect", ... */
    char suggest[64];          /* the effect it names, "" if none */
    char verdict_text[1024];
    /* lf_batch_flag_outliers */
    double z[LF_MODEL_MAX_PARAMS]; /* (x − median)/s, NaN when not tested */
    double z_ratio, z_noise;
    unsigned flags;            /* LF_BATCH_* */
    char flag_text[1024];      /* why, in words ("" when not flagged) */
} lf_batch_row;

/* A row from the documents of one device: params_text a parameter set
 * (lugrefit-params/1, with its fit block), diag_text the `diagnose --json`
 * document or NULL (no diagnosis); reg: the registry the model needs
 * (plugins), NULL for the built-in catalogue.  name is copied.  LF_EDATA
 * when either document cannot be read (err says where). */
struct lf_registry;
int lf_batch_row_read(const char *name, const char *params_text, const char *diag_text,
                      const struct lf_registry *reg, lf_batch_row *row, lf_error *err);

/* The sha256 of a file's bytes, as 64 hex digits + NUL into hex[65] (the
 * digest a parameter set records for its data: a test whose file changed
 * is fitted again).  LF_ENOINPUT when it cannot be read. */
int lf_batch_file_sha256(const char *path, char hex[65], lf_error *err);

/* A row for a device whose fit failed (message copied). */
void lf_batch_row_failed(const char *name, const char *message, lf_batch_row *row);

typedef struct lf_batch_options {
    double z;           /* robust z beyond which a device stands out, default 6 */
    double k;           /* ... and its own standard errors beyond, default 3 */
    size_t min_devices; /* no statistics below this many fitted devices, default 8 */
} lf_batch_options;

void lf_batch_default_options(lf_batch_options *o);

/* Fills z, z_ratio, z_noise, flags and flag_text of rows[0..n-1] (see the
 * top of this header).  The rows must share one model (else LF_EUSAGE).
 * o: NULL = defaults.  Returns the number of flagged devices in *nflagged
 * (may be NULL). */
int lf_batch_flag_outliers(lf_batch_row *rows, size_t n, const lf_batch_options *o,
                           size_t *nflagged, lf_error *err);

/* The summary as CSV, one row per device: file, status, model, n, for every
 * parameter value, stderr, ci95_lo, ci95_hi, identifiable and z, then rms
 * [N], noise [N], rms_over_noise, z of both, verdict, effect, flags (words
 * separated by '|'), and the flag sentence.  Numbers round-trip exactly. */
int lf_batch_summary_csv(FILE *fp, const lf_batch_row *rows, size_t n, lf_error *err);

/* The summary for a terminal: one line per device — the free parameters'
 * values with their 95 % half-width in percent, rms, rms/noise, the
 * verdict and the flags — then every flagged device with the reasons, and
 * the batch's medians and spreads.  Lines grow with the number of free
 * parameters (about 13 columns each). */
int lf_batch_summary_text(FILE *fp, const lf_batch_row *rows, size_t n,
                          const lf_batch_options *o, lf_error *err);

/* The summary as one JSON document: {"devices": N, "flagged": K,
 * "options": {...}, "batch": {"PARAM": {"median": .., "spread": .., "log":
 * true}, ...}, "rows": [{"file", "ok", "model", "n", "parameters": {NAME:
 * {"value", "stderr", "ci95", "identifiable", "z"}}, "rms", "noise",
 * "rms_over_noise", "verdict", "effect", "flags": [..], "why": ".."}, ...]}. */
int lf_batch_summary_json(FILE *fp, const lf_batch_row *rows, size_t n,
                          const lf_batch_options *o, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
