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

#include "lugrefit/history.h"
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

/* Options for the PNG figures (PLplot, cairo "pngcairo" device). */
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

#ifdef __cplusplus
}
#endif
#endif
