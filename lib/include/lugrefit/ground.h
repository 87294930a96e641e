/* lugrefit — ground motions for the building simulation (SPEC §4 `building`).
 *
 * A ground motion is a ground-acceleration record a_g(t) [m/s²] given at
 * sample times t[0] = 0 < t[1] < … < t[n-1] [s] and taken as piecewise
 * linear between the samples and zero outside [0, t[n-1]] (the building
 * starts at rest and vibrates freely after the record ends).
 *
 * Sources:
 *  - PEER `.AT2` files, both header styles: the NGA one ("NPTS=  1559, DT=
 *    .02000 SEC" on line 4) and the older one ("4000  0.0100  NPTS, DT").
 *    Units from line 3 ("UNITS OF G", "(g)", "CM/S^2", "CM/SEC/SEC",
 *    "GAL", "M/S^2"); a line 3 naming none is read in g (the PEER
 *    convention) and the description says so.  Values free-format after
 *    line 4, exactly NPTS of them.
 *  - Two-column CSV exports: optional '#' comment lines, a header naming
 *    the columns with their units — time `time`/`t` in `s` or `ms`;
 *    acceleration `accel`/`acceleration`/`acc`/`ag`/`a` in `g`, `m/s2`,
 *    `m/s^2`, `cm/s2`, `gal` — as "accel [g]", "accel (g)" or "accel_g";
 *    separator `,` `;` or tab (detected from the header); time strictly
 *    increasing (irregular sampling is fine; a record starting at t0 ≠ 0
 *    is shifted to start at 0 and the description says so).  Other
 *    columns are ignored.
 *  - A synthetic record (lf_ground_synthetic), so that the building runs
 *    without any file.
 *
 * Errors are one line, "PATH:LINE:COL: message" where a position applies,
 * with the status codes of SPEC §1 (LF_ENOINPUT unreadable file, LF_EDATA
 * anything wrong inside it).  The library never prints.
 */
#ifndef LUGREFIT_GROUND_H
#define LUGREFIT_GROUND_H

#include <stddef.h>
#include <stdint.h>

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct lf_ground {
    size_t n;              /* samples (>= 2) */
    double *t;             /* [n] sample times [s], t[0] = 0, strictly increasing */
    double *a;             /* [n] ground acceleration [m/s²] */
    double dt;             /* the sampling step [s] when uniform, else 0 */
    double pga;            /* max |a| [m/s²] */
    char source[512];      /* the path read, or "synthetic" */
    char description[512]; /* one line: what, units read, length, PGA */
} lf_ground;

/* NULL is a no-op. */
void lf_ground_free(lf_ground *g);

/* Reads a ground motion: ".AT2" (any case) as PEER, anything else as CSV
 * (a file whose line 4 starts with "NPTS=" is read as PEER whatever its
 * name).  Returns a new record (free with lf_ground_free) or NULL with err
 * filled. */
lf_ground *lf_ground_read(const char *path, lf_error *err);
lf_ground *lf_ground_read_at2(const char *path, lf_error *err);
lf_ground *lf_ground_read_csv(const char *path, lf_error *err);

/* The synthetic record.  Defaults (lf_ground_synthetic_default_options):
 * Gaussian white noise (GSL mt19937, seed 1940, gsl_ran_gaussian_ziggurat)
 * sampled every 0.01 s, passed through the Kanai–Tajimi ground filter
 * (ω_g = 15.6 rad/s, ζ_g = 0.6: firm soil, Tajimi 1960) and the
 * Clough–Penzien high-pass (ω_f = 1.5 rad/s, ζ_f = 0.6) that keeps the
 * ground displacement bounded, both advanced exactly over each sample
 * with the noise held; multiplied by the envelope of Jennings, Housner &
 * Tsai (1968): (t/t1)² up to t1 = 2 s, 1 up to t2 = 12 s, then
 * exp(−0.26·(t − t2)); 30 s long; scaled to a PGA of 0.32 g (El Centro
 * 1940 NS reaches 0.319 g).  Deterministic for a given seed on every
 * machine. */
typedef struct lf_ground_synthetic_options {
    uint64_t seed;
    double duration;  /* [s] */
    double dt;        /* [s] */
    double pga;       /* [m/s²] */
    double wg, zg;    /* Kanai–Tajimi [rad/s], [-] */
    double wf, zf;    /* Clough–Penzien high-pass [rad/s], [-] */
    double t1, t2, c; /* envelope [s], [s], [1/s] */
} lf_ground_synthetic_options;

void lf_ground_synthetic_default_options(lf_ground_synthetic_options *opt);

/* opt may be NULL (defaults).  LF_EUSAGE for options out of range. */
lf_ground *lf_ground_synthetic(const lf_ground_synthetic_options *opt, lf_error *err);

/* Multiplies the record by factor (e.g. to scale to a PGA). */
void lf_ground_scale(lf_ground *g, double factor);

/* The ground acceleration at time t [s] (linear between samples, 0
 * outside the record). */
double lf_ground_at(const lf_ground *g, double t);

/* Resampling to an integration step h: out[k] = the mean of a_g over
 * [k·h, (k+1)·h] (the exact integral of the piecewise-linear record over
 * the step, divided by h), k = 0..nsteps-1 — the value a zero-order hold
 * applies over that step.  Holding the step mean instead of the value at
 * the step's start makes the held input second-order accurate in h.
 * out: caller-owned, nsteps values [m/s²].  O(n + nsteps). */
int lf_ground_resample(const lf_ground *g, double h, size_t nsteps, double *out, lf_error *err);

/* The record's length t[n-1] [s]. */
double lf_ground_duration(const lf_ground *g);

#ifdef __cplusplus
}
#endif
#endif
