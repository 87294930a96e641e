/* lugrefit — where and why a model fails (the `diagnose` command).
 *
 * Given a test history and a parameter set, the diagnosis answers, in this
 * order:
 *
 *   1. the data, judged before the model ("data" findings): stroke
 *      quantisation or noise that makes the differenced velocity chatter
 *      (its force consequence sigma0*sqrt(q^2/12 + s^2) against the force
 *      noise), clipped or saturated channels, a force offset at rest before
 *      the first motion, a slow drift of the force zero, gaps in the
 *      sampling.  Each finding says what to do;
 *   2. the noise floor: a model-free estimate of the measured force's white
 *      noise (lf_force_noise_estimate: fourth differences) and
 *      rms_over_noise;
 *   3. where the model fails: the residual by regime (sticking, sliding in
 *      each direction, accelerating / decelerating, near reversals, early /
 *      middle / late, stroke bins), each with n, rms and mean, and the worst
 *      one named in a sentence;
 *   4. how the residual looks: lag-1 autocorrelation and a Ljung–Box
 *      statistic (whiteness), and its correlation with velocity, stroke,
 *      time and the cumulative dissipated energy;
 *   5. which effect is missing: every effect of the registry (the built-in
 *      catalogue and loaded plugins) that the model does not already have
 *      is tested as an extension of it (see "The candidate tests" below);
 *      effects the test cannot tell apart are reported as such;
 *   6. the verdict: adequate (nothing to add), add an effect, fix the data
 *      first, refit the parameters, or unexplained.
 *
 * The candidate tests.
 *   Null: the model of the parameter set, refitted on these data from the
 *   given values (Levenberg–Marquardt; parameters the set marks fixed stay
 *   fixed), SSR0 over the n counted samples.  σ² = SSR0/n.
 *   Screening (every candidate, in parallel):
 *   - a Lagrange-multiplier (score) test at the null: r = the residual,
 *     J0 = the base Jacobian (analytic for plain lugre, central
 *     differences otherwise), Je = central-difference columns of the
 *     effect's parameters at their null values; LM = rᵀ·P·r / σ², P the
 *     projection onto Je orthogonalised against J0 (Gram–Schmidt; a column
 *     with less than 1e-7 of its norm outside the others is dropped, so a
 *     parameter that does nothing at the null — a time constant while its
 *     amplitude is zero — costs no degree of freedom), against χ²(rank);
 *   - a ladder of strengths null + f·(typical − null), f = 1e-4 … 10 in
 *     half decades (both signs for a parameter that may take either), at
 *     the base parameters, one replay each, and a Gauss–Newton step from
 *     the best rung: it sees what a derivative at the null cannot (a null
 *     that is a flat spot, an effect that does not switch on continuously);
 *   - the screening SSR is the smallest of the linearised and the actual
 *     SSRs found; all the points are kept as starts for a refit.
 *   Refit (by screening ΔBIC: every candidate whose screening LR is
 *   significant, at least `refit_min`, at most `refit_max`, plus up to two
 *   whose screening beats every refit): Levenberg–Marquardt over all the
 *   parameters from the best of the starts; SSR1; the likelihood-ratio
 *   statistic LR = n·ln(SSR0/SSR1) against χ²(k), k = the effect's
 *   parameters (conservative where the null lies on a bound or a nuisance
 *   parameter vanishes under it).
 *   Deep search (only when the model is clearly off the floor: the null's
 *   rms/noise ≥ `adequate_ratio`): when no candidate brings the rms to
 *   within 2.5·`material_fraction` of the noise, every candidate, else the
 *   refitted ones whose refit stayed at the null, get a ladder of starts
 *   (f = 1e-4 … 100 in decades, a few iterations over all the parameters
 *   at each rung, the base carried from rung to rung) and a refit from the
 *   best point, in screening order, until one reaches the floor.  A lag, a
 *   delay or a clearance well beyond its typical size sits behind a local
 *   minimum at the null that neither the score test nor a refit from the
 *   null can see past.  This is the slow path (measured 0.4–0.9 s on
 *   12,000 samples, against 0.2–0.3 s without it).
 *   Significance: p < alpha / (number of candidates tested) (Bonferroni:
 *   alpha is the family-wise level).  Material: the predicted rms (the
 *   refit's, or for a screened-only candidate the screening one) is at
 *   least `material_fraction` of the noise estimate below the null rms.
 *   Ranking: by ΔBIC = n·ln(SSR1/SSR0) + k·ln n (most negative first;
 *   refitted candidates before screened-only ones).  BIC rather than AIC:
 *   on 10^4 samples AIC's 2 per parameter lets a flexible two-parameter
 *   effect win on a difference that is only noise, BIC's ln n ≈ 9 does not,
 *   and BIC is consistent (it picks the true model with probability → 1).
 *   Indistinguishable: two significant refitted candidates whose fitted
 *   force changes F_A − F_0 and F_B − F_0 have |cosine| > `indistinct_corr`,
 *   whose SSR reductions agree within `indistinct_gain` (relative) and
 *   whose predicted rms values differ by less than the material amount
 *   are reported as indistinguishable, with the regime where they differ
 *   most and a sentence on which test would separate them.
 *   Adequate: no candidate is both significant and material, and
 *   rms_over_noise < `adequate_ratio`.
 *   Verdict: adequate; else fix the data first when a data finding is a
 *   warning; else add the best significant and material candidate; else
 *   refit (when the null's refit is materially better than the given
 *   parameters); else unexplained.
 *
 * Between samples and the transducer.
 *   The floor: after --smooth (h->smooth_width > 0) the model is judged
 *   against sqrt(noise² + e_hi²), e_F the model-force error the stroke's
 *   remaining quantisation and noise leave beyond what the parameters
 *   absorb (a parametric bootstrap, 16 replicates: the smoothed stroke
 *   re-quantised with the detected step and noise, smoothed again, replayed
 *   at the null's refit; e_F their rms, e_hi their upper decile, since one
 *   record's error is one draw of a wide distribution); "adequate" is then
 *   rms/floor < `adequate_ratio` ("at the floor this transducer allows"),
 *   and a candidate is material only if its SSR reduction per sample also
 *   exceeds e_hi² (less could be the transducer's error refitted).
 *   A delay of at most half a sample interval (an effect with a lag, e.g.
 *   sensor-delay) that is significant and material counts only if it is so
 *   under the other between-sample model too (null and candidate refitted
 *   there); otherwise it is marked ambiguous, with the reason.
 *   When the verdict would not be adequate, the null is refitted under the
 *   other between-sample model; if that reaches the floor (materially
 *   below the null, and no candidate does materially better), the model is
 *   exact up to its between-sample assumption: the verdict is adequate,
 *   with the advice to refit with --between OTHER.
 *
 * Nothing here prints: the result is a value; lf_diagnosis_write_json and
 * lf_diagnosis_write_text present it.  All quantities SI.
 */
#ifndef LUGREFIT_DIAGNOSE_H
#define LUGREFIT_DIAGNOSE_H

#include <stddef.h>
#include <stdio.h>

#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/params.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

struct lf_registry;
struct lf_effect_type;

typedef struct lf_diagnose_options {
    /* Effects to test: NULL = the built-in catalogue (a private registry is
     * made and freed); otherwise this registry (e.g. with plugins).  Must
     * be the registry the parameter set's model was parsed against when
     * that model has plugin effects. */
    const struct lf_registry *registry;
    /* NULL, "" or "all" = every effect the model does not have; or a comma
     * list "asymmetry,thermal" (LF_EUSAGE for an unknown name). */
    const char *candidates;
    double alpha;             /* family-wise significance level, default 0.01 */
    double material_fraction; /* rms drop that counts, × noise; default 0.02 */
    double adequate_ratio;    /* rms/noise below it = at the floor; default 1.1 */
    double indistinct_corr;   /* |cos(ΔF_A, ΔF_B)| above it ...; default 0.9 */
    double indistinct_gain;   /* ... and SSR reductions within this; default 0.1 */
    size_t refit_max;         /* candidates refitted at most; default 4 */
    size_t refit_min;         /* ... and at least (when there are); default 2 */
    int max_iterations;       /* per refit (Levenberg–Marquardt); default 40 */
    /* (the deep search refits at most refit_max more) */
    int refit_base;           /* refit the null model first (default 1) */
    size_t ljung_box_lags;    /* default 20 */
    size_t stroke_bins;       /* default 5 */
} lf_diagnose_options;

/* Fills *opt with the defaults above. */
void lf_diagnose_default_options(lf_diagnose_options *opt);

/* Severity of a data finding. */
typedef enum {
    LF_DIAG_INFO = 0,    /* worth knowing, harmless */
    LF_DIAG_WARNING = 1, /* bears on the residual: fix before adding effects */
    LF_DIAG_ERROR = 2    /* the data cannot support a diagnosis as they are */
} lf_diag_severity;

typedef struct lf_diag_finding {
    char kind[32];           /* "stroke-quantisation", "stroke-noise", "velocity-chatter",
                                "clipped-force", "clipped-stroke", "offset-at-rest",
                                "force-drift", "force-midline", "sampling-gaps",
                                "smoothed" */
    lf_diag_severity severity;
    double value;            /* the finding's number (see message), SI */
    char message[512];       /* what was found, with numbers and units */
    char action[512];        /* what to do, e.g. "rerun with --smooth auto" */
} lf_diag_finding;

typedef struct lf_diag_regime {
    char name[48];           /* "sticking", "sliding +", "sliding -", "accelerating",
                                "decelerating", "near reversal", "early", "middle",
                                "late", "stroke 1/5" ... */
    char group[16];          /* "motion", "acceleration", "reversal", "time", "stroke" */
    size_t n;
    double rms;              /* [N], NaN when n = 0 */
    double mean;             /* [N] mean residual (bias), NaN when n = 0 */
    double lo, hi;           /* range of the defining quantity (s for time, m for
                                stroke), NaN where not applicable */
} lf_diag_regime;

/* Correlations of the residual r with velocity, stroke, time, cumulative
 * dissipated energy and speed |v|; and of the "level residual" sign(v)·r
 * over the sliding samples (how the friction level the model misses
 * varies) with stroke, time and energy. */
#define LF_DIAG_NCORR 8
typedef struct lf_diag_corr {
    const char *name;        /* "velocity", "stroke", "time", "energy", "speed",
                                "level~stroke", "level~time", "level~energy" (static) */
    double r;                /* Pearson correlation */
    size_t n;                /* samples it is over */
    int notable;             /* |r| > max(0.1, 3/sqrt(n)) */
} lf_diag_corr;

typedef struct lf_diag_candidate {
    const struct lf_effect_type *type; /* owned by the registry */
    char effect[64];         /* its name */
    size_t k;                /* its parameters */
    int refit;               /* 1: LR test with a refit; 0: score test only */
    double statistic;        /* LR (refit) or LM (score only) */
    double df;               /* degrees of freedom used for p_value */
    double p_value;
    int significant;         /* p_value < alpha / candidates tested */
    int material;            /* predicted_rms <= rms0 - material_fraction·noise */
    double predicted_rms;    /* [N] the refit's rms (or linearised, score only) */
    double score;            /* the LM statistic at the null */
    double score_df, score_p;
    double screen_reduction; /* [N²] linearised SSR reduction used for screening */
    double ssr;              /* [N²] refit SSR (linearised when not refit) */
    double delta_aic, delta_bic; /* relative to the null model */
    double value[LF_MODEL_MAX_PARAMS]; /* [k] fitted effect parameters (refit), else
                                          the Gauss-Newton estimate */
    const char *explanation; /* the effect's sentence of physics (static) */
    char model[256];         /* the extended model, e.g. "lugre+thermal" */
    size_t np;               /* its parameters */
    double theta[LF_MODEL_MAX_PARAMS]; /* [np] its fitted values (SI): the refit,
                                          or the best start for a screened-only one;
                                          a start for `fit --start` */
    size_t nindist;          /* candidates it cannot be told from ... */
    size_t indist[8];        /* ... their indices in the candidate list */
    int error;               /* the refit failed (statistic from the score test) */
    int ambiguous;           /* a delay of at most half a sample interval that is not
                                significant and material under the other between-sample
                                model too: not counted (material = 0); see note */
    char note[512];          /* why it is not counted ("" when it is) */
} lf_diag_candidate;

typedef struct lf_diag_pair {
    size_t a, b;             /* candidate indices (a ranked above b) */
    double cosine;           /* of the fitted force changes */
    double gain_ratio;       /* smaller / larger SSR reduction */
    double delta_bic;        /* BIC(b) − BIC(a) */
    char where[48];          /* regime where the two force changes differ most */
    char separate[512];      /* the test that would separate them */
} lf_diag_pair;

typedef enum {
    LF_DIAG_ADEQUATE = 0,    /* at the noise floor; nothing to add */
    LF_DIAG_ADD_EFFECT = 1,  /* a candidate is significant and material */
    LF_DIAG_FIX_DATA = 2,    /* a data finding bears on the residual: fix it first */
    LF_DIAG_REFIT = 3,       /* the parameters do not fit these data; refit them */
    LF_DIAG_UNEXPLAINED = 4  /* above the floor, but no candidate explains it */
} lf_diag_verdict;

typedef struct lf_diagnosis {
    char *source;            /* the data's name (h->source), NULL if none; owned */
    char model[256];         /* the parameter set's model */
    size_t n;                /* samples that count */
    double rms;              /* [N] at the given parameters */
    double noise_estimate;   /* [N] model-free, lf_force_noise_estimate */
    double rms_over_noise;
    int adequate;
    double base_rms;         /* [N] the null model refitted (= rms when not refitted) */
    double base_ssr;         /* [N²] */
    int base_refitted;       /* the refit lowered the rms by > material_fraction·noise */
    size_t base_k;           /* free parameters of the null model */

    lf_diag_finding *data;   /* [ndata], owned */
    size_t ndata;

    lf_diag_regime *regime;  /* [nregime], owned */
    size_t nregime;
    size_t worst;            /* index of the worst regime, (size_t)-1 if none */
    char worst_text[512];    /* the sentence naming it */

    double lag1;             /* lag-1 autocorrelation of the residual */
    double ljung_box;        /* Q(lags) */
    size_t lags;
    double ljung_box_p;      /* χ²(lags) upper tail */
    int white;               /* ljung_box_p >= 0.01 */
    lf_diag_corr corr[LF_DIAG_NCORR];

    lf_diag_candidate *cand; /* [ncand], owned, ranked most likely first */
    size_t ncand;
    size_t ntested;          /* candidates tested (the Bonferroni count) */
    int deep_search;         /* the deep search ran (see "The candidate tests") */
    lf_diag_pair *pair;      /* [npair], owned */
    size_t npair;

    /* What the data cannot tell (see "Between samples and the transducer"). */
    double stroke_force_error; /* [N] e_F: what the smoothed stroke's remaining
                                  quantisation and noise leave in the model force;
                                  NaN when the stroke was not smoothed */
    double stroke_force_error_hi; /* [N] its upper decile over the bootstrap replicates */
    double transducer_floor; /* [N] sqrt(noise² + e_hi²), NaN when not estimated */
    double rms_over_floor;   /* rms / transducer_floor */
    char between[8];         /* the history's between-sample model, "smooth" / "linear" */
    char between_alt[8];     /* the other one */
    double between_alt_rms;  /* [N] the null refitted under the other, NaN if not run */
    int between_explains;    /* it reaches the floor (and no candidate does materially
                                better): exact up to the between-sample assumption */

    lf_diag_verdict verdict;
    const char *suggest;     /* the effect to add (ADD_EFFECT), else NULL */
    char verdict_text[1024]; /* one sentence */

    /* Series for figures (owned, length h->n): residual at the given
     * parameters [N], model force [N], cumulative dissipated energy [J]. */
    size_t nseries;
    double *residual, *force_model, *energy;

    double seconds;          /* wall time of lf_diagnose */
    double seconds_screen, seconds_refit;
    /* the options used (thresholds are quoted in the reports) */
    lf_diagnose_options opt;
} lf_diagnosis;

/* Diagnoses parameter set ps on history h (which needs a force channel).
 * opt: NULL = defaults.  On success *out is a new diagnosis (free with
 * lf_diagnosis_free).  Errors: LF_EUSAGE (an unknown candidate name, bad
 * options), LF_EDATA (no force, fewer than 20 counted samples, non-finite
 * samples, parameters the model rejects), LF_EINTERNAL (out of memory, a
 * replay that is not finite). */
int lf_diagnose(const lf_history *h, const lf_paramset *ps, const lf_diagnose_options *opt,
                lf_diagnosis **out, lf_error *err);

/* NULL is a no-op. */
void lf_diagnosis_free(lf_diagnosis *d);

/* Static names: "adequate", "add-effect", "fix-data", "refit", "unexplained";
 * and "info", "warning", "error". */
const char *lf_diag_verdict_name(lf_diag_verdict v);
const char *lf_diag_severity_name(lf_diag_severity s);

/* The JSON document (SPEC §4, `diagnose --json`): the fixed keys
 *   n, rms, noise_estimate, rms_over_noise, adequate,
 *   regimes: [{name, n, rms}], candidates: [{effect, statistic, p_value,
 *   significant, predicted_rms, explanation}], data: [{kind, severity,
 *   message, action}]
 * plus: source, model, thresholds, base {rms, ssr, k, refitted},
 * regimes[].{group, mean, lo, hi}, worst_regime {name, text},
 * whiteness {lag1, ljung_box, lags, p_value, white},
 * correlations [{with, r, notable}], candidates[].{k, test, df, material,
 * score, score_p, delta_aic, delta_bic, parameters {NAME: value},
 * indistinguishable_from [names], separate}, indistinguishable [{a, b,
 * cosine, gain_ratio, delta_bic, differ_most, separate}], verdict {kind,
 * effect, text, command}, seconds {total, screen, refit}.
 * Non-finite numbers are null.  Returns a malloc'd NUL-terminated string
 * (caller frees) or NULL (err). */
char *lf_diagnosis_json(const lf_diagnosis *d, lf_error *err);

/* The same, with a newline, to fp.  LF_ECANTCREAT when writing fails. */
int lf_diagnosis_write_json(FILE *fp, const lf_diagnosis *d, lf_error *err);

/* An engineer's note: data findings, noise floor and rms/noise, where it
 * fails, whiteness and correlations, the ranked candidates (p-values,
 * predicted rms, explanation), indistinguishable pairs, and a final verdict
 * line ("adequate: ..." or "add E: lugrefit fit DATA --model M+E").
 * data_path: the file name to quote in the suggested command (NULL = the
 * diagnosis' source).  LF_ECANTCREAT when writing fails. */
int lf_diagnosis_write_text(FILE *fp, const lf_diagnosis *d, const char *data_path,
                            lf_error *err);

/* Figures of the residual (PNG, PLplot pngcairo) in directory dir (created
 * if missing): diagnose-residual-velocity.png (the residual against the
 * velocity) and diagnose-residual-time.png, -stroke.png, -energy.png (the
 * friction level the model misses, sign(v)·residual over the clearly
 * sliding samples, against time, stroke and cumulative dissipated energy:
 * a fade or a wear track shows as a trend), each with the binned mean and
 * rms.  h must be the history
 * the diagnosis was made on.  LF_ECANTCREAT when a file cannot be written,
 * LF_EINTERNAL without a PNG device. */
int lf_diagnosis_plots(const char *dir, const lf_diagnosis *d, const lf_history *h,
                       lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
