/* lugrefit — a test history: time, stroke, velocity, measured force.
 *
 * One immutable object, SI units throughout, built once at the edge (the CSV
 * reader, synth) and then passed by const pointer.  Arrays are owned by the
 * history, all of length n, indexed by sample.
 *
 * Velocity convention:
 *   v[i], i >= 1, is the mean velocity over the interval (t[i-1], t[i]]:
 *   by default v[i] = (x[i] - x[i-1]) / (t[i] - t[i-1]), the velocity of a
 *   piecewise-linear stroke.  v[0] is the velocity before the first sample
 *   and is 0 (the device starts at rest).
 *   u[i] is the velocity AT t[i] of the smooth between-sample stroke: the
 *   slope at t[i] of the C² cubic spline through the samples (not-a-knot
 *   end conditions), computed from the chord velocities v[1..n-1] by
 *   lf_history_slopes (lf_history_difference and every function below that
 *   changes v call it).
 *
 * Between samples (README "Test data (CSV)" "--between"): what the replay assumes the
 * stroke does inside a sample interval.
 *   LF_BETWEEN_SMOOTH (the default): the cubic Hermite interpolant with the
 *     spline slopes u — a C² stroke through the (possibly smoothed)
 *     samples.  Unbiased on data from a smooth stroke (replay.h says how it
 *     is stepped).
 *   LF_BETWEEN_LINEAR: the piecewise-linear stroke, velocity v[i] held over
 *     the interval (the classic exact zero-order hold).  Exact for a stroke
 *     that really is piecewise linear.
 */
#ifndef LUGREFIT_HISTORY_H
#define LUGREFIT_HISTORY_H

#include <stddef.h>

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What the stroke does between samples (see the header comment). */
typedef enum lf_between {
    LF_BETWEEN_SMOOTH = 0, /* C² cubic interpolant, sub-stepped: the default */
    LF_BETWEEN_LINEAR = 1  /* straight line, velocity held over the interval */
} lf_between;

/* Lean histories (issue 13: 10^7 samples in bounded memory).  A history
 * read with lf_csv_options.lean has v == NULL: the chord velocity of each
 * interval is computed when needed, by lf_history_chord, bit for bit the
 * value lf_history_difference would have stored.  lf_history_difference,
 * lf_history_slopes, lf_history_smooth, lf_history_window,
 * lf_history_max_stroke, lf_history_set_between and
 * lf_history_use_measured_velocity (which allocates v: no longer lean)
 * accept one; of the replay, lf_replay_stream only (lf_replay_opt and
 * lf_replay_ssr return LF_EUSAGE).  Nothing else may be given one. */
typedef struct lf_history {
    size_t n;             /* number of samples (>= 2 for a usable history) */
    double *t;            /* [s], strictly increasing */
    double *x;            /* [m], stroke used for the velocity (smoothed if asked) */
    double *x_raw;        /* [m], stroke as measured (== x values when not smoothed;
                             in a history from lf_history_adopt, the very same array
                             as x until lf_history_smooth gives x its own: write a
                             stroke through x_raw and lf_history_smooth, never x) */
    double *v;            /* [m/s], see the convention above */
    double *f;            /* [N], measured force; NULL when the history has none */
    double *volt;         /* [V], command voltage; NULL when absent */
    double *v_meas;       /* [m/s], measured velocity column; NULL when absent */
    unsigned char *mask;  /* 1 = sample counts in objectives; NULL = all count */
    double smooth_width;  /* [s] smoothing width applied to x (0 = none) */
    char *source;         /* file the data came from, or a description; may be NULL */
    char sha256[65];      /* hex digest of the source file bytes, "" if none */
    char columns[512];    /* human-readable note of which columns were used */
    double *u;            /* [m/s], velocity at t[i] of the smooth stroke (see above) */
    lf_between between;   /* the between-sample model replays use (default smooth) */
} lf_history;

/* Allocates a history of n samples with zeroed t, x, x_raw, v, u and,
 * when with_force is non-zero, f.  volt, v_meas, mask stay NULL; between
 * is LF_BETWEEN_SMOOTH.  Returns NULL on allocation failure (err filled).
 * Free with lf_history_free. */
lf_history *lf_history_alloc(size_t n, int with_force, lf_error *err);

/* Builds a history of n samples around arrays the caller allocated with
 * malloc (each of n doubles): takes ownership of t [s], x [m] and f [N]
 * (f may be NULL), whatever the outcome.  x becomes both x and x_raw (one
 * array: 8 bytes a sample less, issue 13); v and u are allocated zeroed,
 * to be filled by lf_history_difference.  NULL (err filled) on n = 0 or
 * allocation failure. */
lf_history *lf_history_adopt(size_t n, double *t, double *x, double *f, lf_error *err);

/* Frees everything the history owns.  NULL is a no-op. */
void lf_history_free(lf_history *h);

/* Deep copy (x and x_raw always separate arrays in the copy); NULL on
 * failure. */
lf_history *lf_history_copy(const lf_history *h, lf_error *err);

/* Recomputes v from x by differencing (the default convention), then u
 * (lf_history_slopes).  Requires strictly increasing t.  Returns LF_EDATA
 * if t is not increasing. */
int lf_history_difference(lf_history *h, lf_error *err);

/* Recomputes u from t and the chord velocities v[1..n-1]: the slopes of
 * the C² cubic spline whose interval means are v (not-a-knot end
 * conditions: a cubic stroke is reproduced exactly; n = 3: the parabola,
 * n = 2: u = v[1]).  O(n) time, O(n/4096 + 4096) scratch.  Call it after changing v by
 * hand.  LF_EDATA for n < 2, LF_EINTERNAL out of memory. */
int lf_history_slopes(lf_history *h, lf_error *err);

/* Sets the between-sample model (LF_BETWEEN_SMOOTH or LF_BETWEEN_LINEAR);
 * LF_EUSAGE for anything else. */
int lf_history_set_between(lf_history *h, lf_between between, lf_error *err);

/* Parses "smooth" / "linear" (the --between flag).  LF_EUSAGE with the
 * valid spellings otherwise.  name may be NULL (LF_EUSAGE). */
int lf_between_parse(const char *name, lf_between *out, lf_error *err);

/* "smooth" or "linear" (static). */
const char *lf_between_name(lf_between between);

/* v[i] of the history, stored or (lean history) computed from t and x:
 * 0 for i = 0, else (x[i] − x[i−1]) / (t[i] − t[i−1]) (with v stored:
 * whatever v holds).  h must not be NULL, i < h->n. */
static inline double lf_history_chord(const lf_history *h, size_t i)
{
    if (h->v)
        return h->v[i];
    return i ? (h->x[i] - h->x[i - 1]) / (h->t[i] - h->t[i - 1]) : 0.0;
}

/* Number of samples that count in objectives (mask == NULL: n). */
size_t lf_history_count(const lf_history *h);

/* Zero-phase smoothing of the stroke before differencing.
 *
 * Method: a local quadratic regression (Savitzky–Golay for irregular
 * sampling) with a Gaussian kernel of standard deviation width/2 seconds,
 * truncated at ±1.5·width, evaluated at every sample of x_raw; the result
 * replaces x and v is recomputed.  Being a symmetric fit it has no phase
 * lag, and a quadratic fit keeps the stroke's curvature at reversals.
 * width <= 0 restores x = x_raw.  Returns LF_EDATA on a non-finite width. */
int lf_history_smooth(lf_history *h, double width, lf_error *err);

/* What the stroke record says about itself (used by --smooth auto and by
 * diagnose).  quantum: the transducer step [m] (0 if none is detectable);
 * noise: the rms of the stroke's white noise [m] (from its high-frequency
 * content); dt: median sample interval [s]; chatter: fraction of intervals
 * whose differenced velocity is exactly 0 while the neighbours move. */
typedef struct lf_stroke_quality {
    double quantum;
    double noise;
    double dt;
    double chatter;
    double width; /* recommended smoothing width [s] (0 = none needed) */
} lf_stroke_quality;

/* Analyses x_raw.  Never fails on a valid history (n >= 3). */
int lf_history_stroke_quality(const lf_history *h, lf_stroke_quality *q,
                              lf_error *err);

/* Uses the measured-velocity column: v[i] = (v_meas[i-1] + v_meas[i]) / 2
 * and u[i] = v_meas[i].  LF_EDATA if the history has no v_meas. */
int lf_history_use_measured_velocity(lf_history *h, lf_error *err);

/* Selection (README "Test data (CSV)").  Window: keep samples with t0 <= t <= t1 (the history
 * is cut; t is not shifted).  Pass t0 = -INFINITY / t1 = INFINITY for open
 * ends.  LF_EDATA if fewer than 2 samples remain. */
int lf_history_window(lf_history *h, double t0, double t1, lf_error *err);

/* --max-stroke: samples with |x_raw| >= max_abs [m] stop counting in
 * objectives (mask = 0).  They stay in the history, because the model's
 * state must still be stepped through them.  LF_EDATA if none remain. */
int lf_history_max_stroke(lf_history *h, double max_abs, lf_error *err);

/* The motion regimes: flags per sample, in the bits below.  Sticking:
 * |v| below LF_REGIME_STICK_FRACTION of the fastest |v| (of the counted
 * samples); sliding either way: the rest, by the sign of v (the three
 * partition the counted samples), and accelerating / decelerating by
 * whether |v| grows or falls from the sample before to the one after;
 * near a reversal: the samples from two before to two after each sign
 * change of v.  Samples that do not count (mask) get 0. */
enum {
    LF_REGIME_STICKING = 1,
    LF_REGIME_SLIDING_POS = 2,
    LF_REGIME_SLIDING_NEG = 4,
    LF_REGIME_REVERSAL = 8,
    LF_REGIME_ACCELERATING = 16,
    LF_REGIME_DECELERATING = 32
};
#define LF_REGIME_STICK_FRACTION 0.02

/* flags: h->n values, filled.  h and flags must not be NULL. */
void lf_history_regimes(const lf_history *h, unsigned char *flags);

/* A model-free estimate of the measured force's white-noise level [N],
 * from its fourth differences (var(d4) = 70σ², each d4² capped at 25
 * times their median so that the signal's reversals and spikes do not
 * count).  NaN without a force channel or below 5 samples. */
double lf_force_noise_estimate(const lf_history *h);

/* The noise level of several histories together [N]: the rms of their
 * estimates weighted by their counted samples (and by weights[f] when
 * weights is not NULL: a weighted objective's residual scale), over the
 * histories that have one; NaN when none has. */
double lf_force_noise_pooled(const lf_history *const *h, size_t nh, const double *weights);

#ifdef __cplusplus
}
#endif
#endif
