/* lugrefit — presentation: terminal heat maps and tables, CSV and JSON
 * outputs, PNG figures.
 *
 * Nothing here prints on its own: every function writes to a FILE* the
 * caller gives (and owns; it is not closed) or creates the file at a path
 * the caller names.  Files are written atomically (a temporary file in the
 * same directory, renamed over the path at the end), so a failure never
 * leaves a half-written file behind.  Errors are returned as status codes
 * with err filled (lf_error_set); a stream that reports a write error
 * gives LF_ECANTCREAT.
 *
 * Units: all values handed in are SI; labels carry the unit of each
 * parameter as the model names it (e.g. "Fs [N]", "vs [m/s]") and SSR is in
 * N².  Text outputs are plain ASCII ("N^2"); figures use UTF-8 ("N²").
 */
#ifndef LUGREFIT_REPORT_H
#define LUGREFIT_REPORT_H

#include <stddef.h>
#include <stdio.h>

#include "lugrefit/fit.h"
#include "lugrefit/history.h"
#include "lugrefit/params.h"
#include "lugrefit/scan.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* How SSR values map to shades.  AUTO: log10 when the positive values span
 * more than two decades (SSR of a good fit is orders of magnitude below its
 * surroundings), linear otherwise.  A log scale covers at most 8 decades
 * below the largest SSR: smaller values, and an SSR of exactly 0, are drawn
 * as the lowest shade (a noise-free synthetic fit would otherwise squeeze
 * the whole surface into the top shade). */
typedef enum {
    LF_REPORT_SCALE_AUTO = 0,
    LF_REPORT_SCALE_LINEAR = 1,
    LF_REPORT_SCALE_LOG = 2
} lf_report_scale;

/* Parses "auto", "log" or "linear" (also "lin").  LF_EUSAGE otherwise. */
int lf_report_scale_parse(const char *text, lf_report_scale *scale,
                          lf_error *err);

/* ------------------------------------------------------------ terminal */

/* Terminal heat map of a 2-D scan (r->ndim == 2, evaluated): the first axis
 * runs across (columns), the second up (rows), one character per display
 * cell from the ramp " .:-=+*#%@" (low SSR blank, high '@'; a display cell
 * covering several grid cells shows their minimum), 'x' for invalid
 * parameter sets, and the local minima marked '1'..'9' in rank order.
 * Below the map: tick values, axis labels with units and a legend with the
 * scale.  width: total columns (0 = 80; at least 40).  LF_EUSAGE if r is
 * not a 2-D result; LF_EINTERNAL for NULL arguments. */
int lf_report_surface_map(FILE *fp, const lf_scan_result *r, int width,
                          lf_report_scale scale, lf_error *err);

/* ASCII curve of a 1-D scan (r->ndim == 1): SSR up, the parameter across,
 * grid points '*', linear interpolation between them '.', minima '1'..'9'.
 * Same width and scale rules as the map.  LF_EUSAGE if r is not 1-D. */
int lf_report_surface_curve(FILE *fp, const lf_scan_result *r, int width,
                            lf_report_scale scale, lf_error *err);

/* The map for a 2-D scan, the curve for a 1-D one. */
int lf_report_surface_text(FILE *fp, const lf_scan_result *r, int width,
                           lf_report_scale scale, lf_error *err);

/* Table of the local minima, best first: rank, the varied parameters'
 * values with units, SSR [N^2], rms [N] (= sqrt(SSR / n_samples)) and a
 * note ("edge" when the minimum lies on the grid boundary, the plateau
 * size when several equal cells form it).  max_rows: 0 = every minimum;
 * otherwise at most that many rows and a line saying how many were left
 * out. */
int lf_report_minima_table(FILE *fp, const lf_scan_result *r,
                           size_t max_rows, lf_error *err);

/* ---------------------------------------------------------- data files */

/* CSV of the grid, one row per grid point in ssr order (i outer, j inner):
 * header "NAME0 [UNIT0],NAME1 [UNIT1],ssr [N^2]" (the second column only
 * in 2-D); values with 17 significant digits at most (exact round trip);
 * an invalid point's ssr is "nan". */
int lf_report_surface_csv(FILE *fp, const lf_scan_result *r, lf_error *err);

/* Same, written atomically to path.  LF_ECANTCREAT when the file cannot be
 * created (nothing is left behind). */
int lf_report_surface_csv_write(const char *path, const lf_scan_result *r,
                                lf_error *err);

/* The `surface --json` document (SPEC §4), one line plus a newline:
 *   {"grid": {"dims": D, "model": "lugre",
 *             "x": {"name": "Fs", "unit": "N", "lo": .., "hi": .., "n": ..,
 *                   "log": false, "values": [..]},
 *             "y": {...}                       (2-D only),
 *             "held": {"sigma0": 1.6e9, ...}   (the other parameters, SI)},
 *    "n": SAMPLES, "seconds": S, "ssr_unit": "N^2",
 *    "ssr": [[..], ..],
 *    "minima": [{"Fs": v, "vs": v, "ssr": s, "rms": r, "on_edge": false,
 *                "cells": 1, "index": [i, j]}, ..]}
 * ssr is always a list of rows, ssr[i][j] with i along x and j along y (in
 * 1-D every row holds one value); NaN is written as null.  minima are
 * sorted best first; "index" holds the grid indices ([i] in 1-D), "cells"
 * the plateau size, rms = sqrt(ssr / n) [N] (null when n is 0).  Numbers
 * are written with the fewest digits that read back exactly. */
int lf_report_surface_json(FILE *fp, const lf_scan_result *r, lf_error *err);

/* ------------------------------------------------------------- figures */

/* Options for the PNG figures (PLplot, cairo "pngcairo" device).  PLplot is
 * loaded with the first figure (the module lugrefit-plplot.so,
 * lugrefit/modules.h): every figure function of the library returns
 * LF_EINTERNAL, naming the module, when it cannot be loaded, and writes
 * nothing. */
typedef struct lf_plot_options {
    int width, height;     /* pixels (0 = default: 1000 x 760 for a
                              surface, 1400 x 820 for a replay) */
    const char *title;     /* NULL = a default title; "" = none */
    lf_report_scale scale; /* SSR shading / axis scale (surface plots) */
} lf_plot_options;

/* Defaults: size 0 (automatic), title NULL, scale AUTO.  opt may be NULL. */
void lf_plot_default_options(lf_plot_options *opt);

/* PNG of a scan.  2-D: shaded contour map of the SSR (log10 when the scale
 * is log) with contour lines, a colour bar, the local minima marked and
 * numbered in rank order (the best one a star); 1-D: SSR against the
 * parameter with the grid points and the minima marked.  Axes are labelled
 * with units and are logarithmic for log-spaced axes.  opt may be NULL.
 * Written atomically to path; LF_ECANTCREAT when it cannot be created,
 * LF_EUSAGE when r holds no valid point.  PLplot prints nothing; it is not
 * thread-safe, so do not call these from several threads at once. */
int lf_plot_surface(const char *path, const lf_scan_result *r,
                    const lf_plot_options *opt, lf_error *err);

/* PNG of a replay, three panels on one page: measured and model force
 * against time (legend), the residual (measured − model) against time
 * below it, and the force–stroke loops, measured and model, on the right.
 * h: the history (needs f); force_model: h->n model forces [N] (caller
 * owned).  Forces are shown in kN when they exceed 1 kN, the stroke in mm.
 * Samples outside h->mask are drawn too (the mask only affects fits).
 * opt may be NULL.  Written atomically; LF_EDATA when h has no force. */
int lf_plot_replay(const char *path, const lf_history *h,
                   const double *force_model, const lf_plot_options *opt,
                   lf_error *err);

/* =========================================================== fit reports
 *
 * What a fit found, for people and for the record: the Markdown report of
 * `lugrefit fit --report FIT.md`, the figures of `--plots DIR`, and the
 * side-by-side table of `lugrefit compare`.  Same conventions as above:
 * the caller owns every argument (nothing is kept or freed), streams are
 * not closed, files are written atomically, all values are SI (forces N,
 * stroke m, velocity m/s, SSR N^2; the report also gives kip where a lab
 * would expect it).  Histories must have a force channel (LF_EDATA
 * otherwise); their masks are honoured in every statistic.  The Markdown
 * report is UTF-8 (σ, N², ×); the compare table and JSON are ASCII.
 *
 * The residual surfaces (thesis §4.2–4.5) are computed around the fitted
 * values with the other parameters held there, the SSR summed over all
 * the histories of the fit:
 *   sigma0  ×0.1 … ×10 of the fit, 31 points, log-spaced;
 *   sigma1  10^-2 … 10^2 × max(sigma1, sigma0 · 1e-4 s), 31 points, log
 *           (the floor keeps a fitted sigma1 of 0 from collapsing the axis);
 *   sigma2  0 … 3 × max(sigma2, 0.01 · Fc / max|v|), 31 points, linear;
 *   Fs × vs Fs ±30 % (linear) × vs ×0.2 … ×5 (log), 25 × 25 points.
 * Odd point counts put the fitted value itself on every axis (the middle
 * point; for sigma2 the point 1/3 along, unless its floor applies).  On a 12,000-sample history the
 * four take a few tens of milliseconds (batched replay).
 */

/* Options of the Markdown fit report. */
typedef struct lf_report_fit_options {
    /* Directory holding the lf_plot_fit PNGs, as a path relative to the
     * working directory (or absolute); NULL = no figures are linked.  The
     * links are written relative to the directory of report_path when
     * that is given (so the report still finds them when both move
     * together), else as this path verbatim. */
    const char *figures;
    const char *report_path; /* where the report is written, or NULL */
    const char *command;     /* the command line to record, or NULL */
    const char *title;       /* NULL = "Fit report: MODEL on FILE…" */
    int width;               /* columns of the text maps/curves (0 = 76; 40..200) */
    int surfaces;            /* 1 = the residual-surface section (default), 0 = leave out */
} lf_report_fit_options;

/* Defaults: no figures, no command, default title, width 0, surfaces on.
 * opt may be NULL (no-op). */
void lf_report_fit_default_options(lf_report_fit_options *opt);

/* Writes the Markdown report of a fit to fp: title and provenance (tool
 * version, UTC time, command line); the data (per file: path, samples
 * and samples counted, duration and sampling rate, sha256, the columns
 * used, stroke/velocity/force ranges); the method and its timing; the fit
 * quality (n, SSR, rms in N and kip, rel_rms, the residual standard
 * deviation, the model-free force-noise estimate of every file
 * (lf_force_noise_estimate) and rms/noise with a one-sentence reading,
 * AIC, BIC); the parameter table (value, unit, stderr, 95 % interval,
 * identifiable, fixed, at bound); the identifiability notes (r->explain,
 * plain sentences) and warnings; the correlation matrix of the free
 * parameters (and the pairs with |r| > 0.9 named); and the four residual
 * surfaces as text curves/maps in ``` blocks, each with its minima table,
 * where its best grid point lies relative to the fitted value, and a link
 * to its PNG when opt->figures is set.
 * r: the fit of h[0..nh-1] (the same histories, in the same order; nh >=
 * 1).  Ranges in the data table are over the samples that count.  opt
 * may be NULL (defaults).  LF_EINTERNAL for NULL arguments or a model
 * without the LuGre base; LF_ECANTCREAT when writing fails; a surface
 * that cannot be computed is reported in the text instead of failing the
 * report. */
int lf_report_fit_markdown(FILE *fp, const lf_fit_result *r,
                           const lf_history *const *h, size_t nh,
                           const lf_report_fit_options *opt, lf_error *err);

/* The figures of `fit --plots DIR`, PNG files in dir (created, with its
 * parents, if missing; LF_ECANTCREAT if that is impossible):
 *   fit-K-force.png              per data file K = 1..nh: measured and
 *                                model force against time, the residual
 *                                against time and the force–stroke loops
 *                                (lf_plot_replay);
 *   fit-K-residual-velocity.png  per file: residual against velocity, a
 *                                scatter with the binned mean and rms of
 *                                the residual and ±vs marked;
 *   surface-sigma0.png, surface-sigma1.png, surface-sigma2.png,
 *   surface-Fs-vs.png            the residual surfaces described above
 *                                (lf_plot_surface).
 * Each file is written atomically; existing files of those names are
 * replaced, others in dir are left alone.  Not thread-safe (PLplot). */
int lf_plot_fit(const char *dir, const lf_fit_result *r,
                const lf_history *const *h, size_t nh, lf_error *err);

/* File name (no directory) of figure `which` of lf_plot_fit for data
 * file k (0-based; ignored for surfaces): which is "force",
 * "residual-velocity", "sigma0", "sigma1", "sigma2" or "Fs-vs".  Writes
 * into buf (64 bytes suffice); returns buf, or NULL for an unknown name. */
const char *lf_plot_fit_name(const char *which, size_t k, char *buf, size_t size);

/* Side-by-side comparison of parameter sets on one history (the
 * `compare` command).  For every set k (sets[k], shown as names[k]; names
 * may be NULL or hold NULLs: "set K"), with the set's own model:
 *   n        samples that count (h's mask);
 *   rms      sqrt(SSR / n) [N]; rel_rms = rms / rms(measured force);
 *   aic      n·ln(SSR/n) + 2k,  bic = n·ln(SSR/n) + k·ln(n), where k is the
 *            number of parameters of the set not marked fixed (lower is
 *            better; only differences between sets on the same data mean
 *            anything);
 *   rms_over_noise  rms / lf_force_noise_estimate(h) (1 = at the noise
 *            floor; null when the noise cannot be estimated);
 *   regimes  rms per velocity regime, each with its n.  The regimes come
 *            from the velocity alone, so they are the same for every set:
 *            "sticking"   |v| < 2 % of max|v| (over the counted samples),
 *            "sliding +"  v ≥ that threshold, "sliding -" v ≤ −threshold
 *            — these three partition the counted samples — and
 *            "near reversal", an overlay on those three: the samples
 *            within 3 samples of a sign change of v — for a change
 *            between sample j (the last of one sign) and sample i (the
 *            first of the other; exact zeros between them included), the
 *            samples j−2 … i+2.  A regime with n = 0 has rms NaN.
 * json == 0: a text table, the sets as columns, the best value in each
 * row marked '*'.  json != 0: one line plus a newline,
 *   {"data": PATH, "n": N, "noise_estimate": S,
 *    "sets": [{"name": .., "model": .., "k": K, "n": .., "ssr": .., "rms": ..,
 *              "rel_rms": .., "aic": .., "bic": .., "rms_over_noise": ..,
 *              "regimes": [{"name": "sticking", "n": .., "rms": ..}, ..]}, ..]}
 * (non-finite numbers as null; PATH is h->source, null when absent).
 * LF_EDATA when a set cannot be replayed on h (the message names it),
 * LF_EINTERNAL for NULL arguments or nsets == 0, LF_ECANTCREAT when
 * writing fails. */
int lf_report_compare(FILE *fp, const lf_history *h,
                      const lf_paramset *const *sets, const char *const *names,
                      size_t nsets, int json, lf_error *err);

/* The numbers behind lf_report_compare, for one set (regimes in the order
 * above: sticking, sliding +, sliding -, near reversal).  Filled by
 * lf_report_compare_stats. */
#define LF_REPORT_NREGIMES 4
typedef struct lf_compare_stats {
    size_t n;              /* samples that count */
    size_t k;              /* parameters not marked fixed */
    double ssr;            /* [N²] */
    double rms, rel_rms;   /* [N], [-] */
    double aic, bic;       /* as defined above */
    double noise;          /* lf_force_noise_estimate(h) [N], NaN if unknown */
    double rms_over_noise; /* NaN when noise is unknown */
    const char *regime_name[LF_REPORT_NREGIMES]; /* static strings */
    size_t regime_n[LF_REPORT_NREGIMES];
    double regime_rms[LF_REPORT_NREGIMES];       /* [N], NaN when n = 0 */
} lf_compare_stats;

/* Computes the statistics of one parameter set on h (as described for
 * lf_report_compare).  Errors as there. */
int lf_report_compare_stats(const lf_history *h, const lf_paramset *set,
                            lf_compare_stats *st, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
