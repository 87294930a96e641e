/* lugrefit — synthetic test histories (the `synth` command).
 *
 * A synthetic test is made the way a test lab records one, except that the
 * truth is known:
 *
 *   1. the TRUE stroke x(t) is a function of time: a stroke program's
 *      closed form (position, velocity and acceleration at any instant),
 *      or, for a user's history (lf_synth_from_stroke), the natural cubic
 *      spline through its samples; the samples are its values at the
 *      sample times t[i] = i/rate, i = 0..n-1, n = round(duration·rate) + 1;
 *   2. the TRUE force is, by default (LF_SYNTH_TRUTH_CONTINUOUS), the
 *      model integrated on that continuous stroke by an ODE solver that
 *      owes nothing to the replay — GSL odeiv2's implicit BDF (msbdf, any
 *      σ0) at a relative tolerance truth_tol, the step bounded by half the
 *      sample interval, split at every velocity reversal, and checked
 *      against a second solve at 16× the tolerance and twice the step
 *      bound (lf_synth_truth_report) — sampled at t[i] (at t[i] − delay
 *      with a sensor delay).  The bristle state starts relaxed.  The
 *      effects are integrated in their continuous form: their states by
 *      their `rates` hooks (effect.h, ABI 2), the backlash clearance as a
 *      hybrid state whose slack and contact instants are located.  An
 *      effect with states but no continuous form is refused (LF_EUSAGE).
 *      LF_SYNTH_TRUTH_ZOH is the replay with the linear between-sample
 *      model on the sampled stroke — data that obey the fit's own
 *      discretisation exactly (an inverse crime; only for studying the
 *      discretisation); LF_SYNTH_TRUTH_REPLAY the replay with the
 *      between-sample model `between`;
 *   3. the RECORDED force is the true force plus white Gaussian noise
 *      (std force_noise), then rounded to multiples of force_quantum;
 *   4. the RECORDED stroke is the true stroke plus white Gaussian noise
 *      (std stroke_noise), then rounded to multiples of stroke_quantum, as
 *      an LVDT read through an ADC is; its velocity is re-differenced.
 *
 * Hence replaying the true stroke at the true parameters reproduces the
 * recorded force up to the injected force noise (and quantisation) plus
 * the replay's own between-sample error, while replaying the recorded
 * stroke shows what transducer noise and quantisation do to an
 * identification.
 *
 * Randomness: every random draw comes from GSL's gsl_rng_mt19937 seeded
 * explicitly from opt->seed; there is no global state.  Three independent
 * streams are derived from the seed (the "random" program, the force
 * noise, the stroke noise), so switching one on or changing its level does
 * not change the others' realisations.  Same seed and options → bit-for-bit
 * identical output.
 *
 * Everything is SI: s, Hz, m, m/s, N.
 */
#ifndef LUGREFIT_SYNTH_H
#define LUGREFIT_SYNTH_H

#include <stddef.h>

#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/params.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The stroke programs, by name.  Each shape below is x(t) before the
 * recording noise; A = amplitude, T = duration.
 *
 * "thesis"  the multi-amplitude, non-harmonic history of the Taylor Devices
 *           13-kip friction test (thesis Figure 25): four incommensurate
 *           sines (0.41 Hz dominant; 0.17, 0.67, 0.93 Hz) under a slowly
 *           varying envelope (periods 23 s and 9.7 s), so the reversals come
 *           at irregular times and at many different amplitudes (~44 over
 *           50 s, from ~0.5 % to 100 % of A); 2 s cosine tapers at both ends (starts
 *           and ends at rest at x = 0); scaled so max|x| over the samples
 *           is exactly A.  Uses amplitude, duration.  Default: ±0.2 in over
 *           50 s.
 * "sine"    x = A·sin(2π·frequency·t).  Uses amplitude, frequency.
 * "chirp"   x = A·sin(2π·(f0·t + (f1 − f0)·t²/(2T))): the frequency sweeps
 *           linearly from f0 at t = 0 to f1 at t = T.  Uses amplitude, f0, f1.
 * "steps"   ramp-and-hold: a staircase 0 → A/4 → A/2 → 3A/4 → A → 3A/4 …
 *           → −A → … → 0, repeated; each move lasts 1/frequency s, the
 *           first half a constant-velocity ramp (speed A·frequency/2), the
 *           second half a hold (v = 0), so the element sticks at every hold
 *           and breaks away again, in the same direction or after a
 *           reversal.  Peak A from the fourth move on.  Uses amplitude,
 *           frequency.
 * "random"  band-limited Gaussian random stroke: white Gaussian spectrum
 *           confined to f0..f1 Hz (inverse FFT, random amplitudes and
 *           phases from the seed), 2 s cosine tapers, scaled so max|x| = A.
 *           Uses amplitude, f0, f1, seed.
 */
typedef struct lf_synth_program_info {
    const char *name;    /* e.g. "thesis"; static */
    const char *summary; /* one-line description; static */
    const char *uses;    /* the options it reads, e.g. "amplitude, frequency" */
} lf_synth_program_info;

/* Number of programs, and program i (0 <= i < count; NULL otherwise). */
size_t lf_synth_program_count(void);
const lf_synth_program_info *lf_synth_program_get(size_t i);

/* Program by name (exact, case-sensitive), or NULL.  name may be NULL. */
const lf_synth_program_info *lf_synth_program_find(const char *name);

typedef struct lf_synth_options {
    const char *program;   /* program name (not copied); NULL = "thesis" */
    double duration;       /* [s] record length, default 50 */
    double rate;           /* [Hz] sample rate, default 200 */
    double amplitude;      /* [m] peak |stroke|, default 0.00508 (0.2 in) */
    double frequency;      /* [Hz] "sine", "steps"; default 0.5 */
    double f0, f1;         /* [Hz] "chirp" sweep, "random" band; 0.1, 1.0 */
    double force_noise;    /* [N] std of the recorded force noise, default 0 */
    double stroke_noise;   /* [m] std of the recorded stroke noise, default 0 */
    double stroke_quantum; /* [m] stroke step (LVDT/ADC), 0 = none (default) */
    double force_quantum;  /* [N] force step, 0 = none (default) */
    /* A small sinusoidal dither added to any program's true stroke (same
     * tapers), to excite the presliding regime and so sigma1: amplitude
     * [m] (0 = none, default) at dither_frequency [Hz] (default 20). */
    double dither_amplitude;
    double dither_frequency;
    unsigned long seed;    /* RNG seed, default 1 */
    /* How the true force is made (see the header comment): an
     * lf_synth_truth value, default LF_SYNTH_TRUTH_CONTINUOUS. */
    int truth_model;
    int between;           /* LF_SYNTH_TRUTH_REPLAY: an lf_between, default smooth */
    double truth_tol;      /* LF_SYNTH_TRUTH_CONTINUOUS: relative tolerance, 1e-10 */
} lf_synth_options;

typedef enum lf_synth_truth {
    LF_SYNTH_TRUTH_CONTINUOUS = 0, /* ODE solve on the continuous stroke (default) */
    LF_SYNTH_TRUTH_ZOH = 1,        /* lf_replay, linear between samples (the old way) */
    LF_SYNTH_TRUTH_REPLAY = 2      /* lf_replay with the between-sample model `between` */
} lf_synth_truth;

/* "continuous", "zoh", "replay" (static); NULL for an unknown value. */
const char *lf_synth_truth_name(int truth_model);

/* Parses those names; LF_EUSAGE otherwise. */
int lf_synth_truth_parse(const char *name, int *truth_model, lf_error *err);

/* How the true force was made. */
typedef struct lf_synth_truth_report {
    int model;          /* the lf_synth_truth used */
    int between;        /* LF_SYNTH_TRUTH_ZOH / _REPLAY: the between-sample model */
    double rtol;        /* CONTINUOUS: the solve's relative tolerance */
    double hmax;        /* CONTINUOUS: its step bound [s] */
    double check_diff;  /* CONTINUOUS: [N] max |force − the check solve's force| */
    size_t steps;       /* CONTINUOUS: accepted solver steps */
    size_t events;      /* CONTINUOUS: backlash slack/contact instants located */
} lf_synth_truth_report;

/* Fills *opt with the defaults above.  opt must not be NULL. */
void lf_synth_default_options(lf_synth_options *opt);

/* Samples a program makes: round(duration·rate) + 1.  0 if the options
 * are unusable (non-positive or non-finite duration or rate, or more than
 * 100 million samples). */
size_t lf_synth_sample_count(const lf_synth_options *opt);

/* Checks the options (program known, positive finite duration/rate/
 * amplitude/frequencies below the Nyquist rate, f0 < f1 for "random",
 * non-negative noise levels and quanta).  LF_EUSAGE with a message naming
 * the option otherwise.  check_program = 0 skips the program-shape checks
 * (used with a user stroke, where only the noise options matter). */
int lf_synth_options_check(const lf_synth_options *opt, int check_program,
                           lf_error *err);

/* The true stroke of a program: t[i] = i/rate and x[i] [m] for
 * i = 0..n-1, where n must equal lf_synth_sample_count(opt).  t and x are
 * caller-owned arrays of n doubles.  No noise is added.  Returns LF_EUSAGE
 * for bad options, LF_EINTERNAL on allocation failure. */
int lf_synth_stroke(const lf_synth_options *opt, double *t, double *x,
                    size_t n, lf_error *err);

/* Makes a synthetic test from a stroke program.
 *
 * m, p: the model and its parameter vector (m->np values, SI) that make
 * the true force (any model, with or without effects).  opt: NULL = defaults.
 *
 * Returns a new history (caller frees with lf_history_free): t, the
 * recorded stroke in x and x_raw (equal), v differenced from it, and the
 * recorded force f.  When truth is non-NULL, *truth receives a second new
 * history (caller frees) on the same t: the true stroke in x and x_raw,
 * its differenced v, and the noise-free model force in f — replaying it
 * at p reproduces truth->f exactly.  On failure returns NULL, sets *truth
 * to NULL and fills err (LF_EUSAGE bad options, LF_EDATA bad parameters,
 * LF_EINTERNAL out of memory or a non-finite force). */
lf_history *lf_synth_make(const lf_model *m, const double *p,
                          const lf_synth_options *opt, lf_history **truth,
                          lf_error *err);

/* lf_synth_make that also says how the true force was made (rep: NULL or
 * filled on success). */
lf_history *lf_synth_make_ex(const lf_model *m, const double *p,
                             const lf_synth_options *opt, lf_history **truth,
                             lf_synth_truth_report *rep, lf_error *err);

/* Same, with the true stroke taken from a user's history (for example a
 * real test's stroke read with lf_csv_read): its t and x (the stroke used
 * for the velocity, i.e. smoothed if the caller smoothed it) are the true
 * stroke; its force, if any, is ignored.  Only the noise, quantum and seed
 * fields of opt are used.  stroke must have n >= 2 and strictly
 * increasing t (LF_EDATA otherwise).  The returned histories' source is
 * copied from stroke->source. */
lf_history *lf_synth_from_stroke(const lf_model *m, const double *p,
                                 const lf_history *stroke,
                                 const lf_synth_options *opt,
                                 lf_history **truth, lf_error *err);

/* lf_synth_from_stroke with the report of lf_synth_make_ex. */
lf_history *lf_synth_from_stroke_ex(const lf_model *m, const double *p,
                                    const lf_history *stroke,
                                    const lf_synth_options *opt, lf_history **truth,
                                    lf_synth_truth_report *rep, lf_error *err);

/* What a synthetic test came out as (for messages and the truth file). */
typedef struct lf_synth_info {
    size_t n;                /* samples */
    double duration;         /* [s] t[n-1] − t[0] */
    double stroke_peak;      /* [m] max |true stroke| */
    double velocity_peak;    /* [m/s] max |true differenced velocity| */
    double force_min;        /* [N] min of the noise-free model force */
    double force_max;        /* [N] max of the noise-free model force */
    double force_noise_rms;  /* [N] rms(recorded − true force), realised */
    double stroke_noise_rms; /* [m] rms(recorded − true stroke), realised */
    lf_synth_truth_report truth; /* how the truth was made: lf_synth_info_compute leaves
                                    it zero; the caller copies the report in */
} lf_synth_info;

/* Computes *info from a recorded history and its truth (as returned by
 * lf_synth_make / lf_synth_from_stroke; same n, both with force).
 * LF_EINTERNAL on NULL or mismatched arguments. */
int lf_synth_info_compute(const lf_history *recorded, const lf_history *truth,
                          lf_synth_info *info, lf_error *err);

/* The truth file: the parameter-set JSON of `truth` (as lf_paramset_dump
 * writes it, "format": "lugrefit-params/1") plus a top-level "synth" block
 * recording how the data were made:
 *   {"program": NAME | "stroke": {"path": …, "sha256": …},
 *    "samples": n, "duration": {"value": …, "unit": "s"},
 *    "rate": {…"Hz"}, "amplitude": {…"m"}, "frequency"/"f0"/"f1" {…"Hz"}
 *    (those the program uses), "force_noise": {…"N"},
 *    "stroke_noise": {…"m"}, "stroke_quantum": {…"m"},
 *    "force_quantum": {…"N"}, "seed": K,
 *    "realised": {"force_noise_rms": {…"N"}, "stroke_noise_rms": {…"m"},
 *                 "force_min": {…"N"}, "force_max": {…"N"},
 *                 "stroke_peak": {…"m"}, "velocity_peak": {…"m/s"}},
 *    "truth": {"model": "continuous" | "zoh" | "replay",
 *              continuous: "solver": "gsl odeiv2 msbdf", "rtol": …,
 *                "max_step": {…"s"}, "check": {"rtol": …, "max_step": {…"s"},
 *                "max_force_difference": {…"N"}}, "steps": …, "events": …;
 *              zoh / replay: "between": "linear" | "smooth"},
 *    "command": "…"}
 * stroke_input: the user's stroke history for lf_synth_from_stroke, or
 * NULL for a program.  info: may be NULL (no "realised" block).  command:
 * the command line to record, or NULL.  Returns a malloc'd NUL-terminated
 * string ending in a newline (caller frees), NULL on failure (err). */
char *lf_synth_truth_dump(const lf_paramset *truth, const lf_synth_options *opt,
                          const lf_history *stroke_input,
                          const lf_synth_info *info, const char *command,
                          lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
