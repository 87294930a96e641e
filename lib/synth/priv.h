/* lugrefit — private to lib/synth: the continuous stroke and the
 * continuous-stroke truth. */
#ifndef LF_SYNTH_PRIV_H
#define LF_SYNTH_PRIV_H

#include <gsl/gsl_rng.h>
#include <stddef.h>

#include "lugrefit/model.h"
#include "lugrefit/status.h"
#include "lugrefit/synth.h"

/* A stroke defined at every instant: x [m], v [m/s], a [m/s²] at t [s]. */
typedef struct lf_stroke_fn {
    void (*eval)(const void *ctx, double t, double *x, double *v, double *a);
    const void *ctx;
} lf_stroke_fn;

/* ---- program.c: the stroke programs as functions of time -------------- */

enum { LF_PROG_THESIS, LF_PROG_SINE, LF_PROG_CHIRP, LF_PROG_STEPS, LF_PROG_RANDOM,
       LF_PROG_COUNT };

/* The random streams of a seed (synth.h: independent per purpose). */
enum { LF_STREAM_PROGRAM = 1, LF_STREAM_FORCE = 2, LF_STREAM_STROKE = 3 };
gsl_rng *lf_synth_stream_alloc(unsigned long seed, unsigned stream);

/* Index of a program name, -1 if unknown or NULL. */
int lf_synth_program_index(const char *name);

typedef struct lf_program {
    int kind;               /* the program's index */
    double A, f, f0, f1;    /* amplitude, frequencies (copied from the options) */
    double T, tt;           /* record length [s], taper length [s] */
    double scale;           /* thesis, random: factor that makes max |x(t_i)| = A */
    double dither_a, dither_f;
    /* random: the spectrum, bins klo..khi of an N-point record at `rate` */
    size_t klo, khi, N;
    double rate;
    double *re, *im;        /* [khi - klo + 1] */
} lf_program;

/* Sets up the program of opt for the sample times i/rate, i < n (n =
 * lf_synth_sample_count(opt)).  LF_EUSAGE for bad options, LF_EINTERNAL
 * out of memory.  Free with lf_program_clear. */
int lf_program_init(lf_program *pg, const lf_synth_options *opt, size_t n, lf_error *err);
void lf_program_clear(lf_program *pg);

/* x, v, a of the program (dither included) at any t in [0, T]. */
void lf_program_eval(const void *pg, double t, double *x, double *v, double *a);

/* ---- truth.c: the model integrated on a continuous stroke -------------- */

typedef struct lf_truth_result {
    double rtol;       /* the relative tolerance of the reported solve */
    double hmax;       /* its step bound [s] */
    double check_diff; /* [N] max |F| difference to the solve at 16×rtol, 2×hmax */
    size_t steps;      /* accepted solver steps of the reported solve */
    size_t events;     /* backlash slack / contact instants located */
} lf_truth_result;

/* The noise-free force of model m at p on the continuous stroke fn at the
 * sample times t[0..n-1] (strictly increasing), by GSL's implicit BDF
 * (msbdf) with a bounded step, split at every velocity reversal, checked
 * by a second solve at 16× the tolerance and twice the step bound.
 * force: n values [N] (caller-owned); z: n bristle states [m] or NULL.
 * LF_EUSAGE when an effect has states without a continuous form (no
 * `rates` hook) or a kinematics hook other than the built-in backlash;
 * LF_EINTERNAL when the solver fails. */
int lf_truth_continuous(const lf_model *m, const double *p, const lf_stroke_fn *fn,
                        const double *t, size_t n, double rtol, double *force, double *z,
                        lf_truth_result *res, lf_error *err);

#endif
