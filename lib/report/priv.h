/* lugrefit — private helpers shared by the report files. */
#ifndef LF_REPORT_PRIV_H
#define LF_REPORT_PRIV_H

#include <stddef.h>
#include <stdio.h>

#include "lugrefit/report.h"

/* The mapping of SSR values to [0, 1] chosen for a grid. */
typedef struct rp_scale {
    int log;       /* 1: log10 */
    int valid;     /* 0: no finite value at all */
    double lo, hi; /* smallest / largest finite value */
    double floor;  /* log scale: values below are drawn as floor (> 0) */
    double a, b;   /* mapped range: linear lo..hi or log10 floor..hi */
} rp_scale;

/* A log scale spans at most 8 decades below the largest value; smaller
 * values (and 0) are drawn at the floor. */
#define RP_LOG_FLOOR 1e-8

/* Chooses the scale for n values (NaN/inf ignored). */
void rp_scale_choose(const double *v, size_t n, lf_report_scale want, rp_scale *s);

/* Level in [0, 1] of value v (NaN for NaN). */
double rp_scale_level(const rp_scale *s, double v);

/* The value at level u in [0, 1] (inverse of rp_scale_level). */
double rp_scale_value(const rp_scale *s, double u);

/* Transformed value: log10(max(v, floor)) on a log scale, v otherwise. */
double rp_scale_t(const rp_scale *s, double v);

/* Shortest "%.Ng" (N <= 17) that reads back as exactly v; "nan"/"inf"
 * spelled out.  buf needs 32 bytes. */
void rp_num_exact(char *buf, size_t size, double v);

/* A short human-readable number for ticks (3-4 significant digits; plain
 * digits for 1e3 <= |v| < 1e6). */
void rp_num_short(char *buf, size_t size, double v);

/* "NAME [UNIT]" of axis k of r. */
void rp_axis_label(const lf_scan_result *r, size_t k, char *buf, size_t size);

/* Unit of axis k ("" if unknown); static storage of the model. */
const char *rp_axis_unit(const lf_scan_result *r, size_t k);

/* Checks that fp has no error; LF_ECANTCREAT otherwise. */
int rp_stream_check(FILE *fp, lf_error *err);

/* Common checks of a result handed to a report function. */
int rp_result_check(const lf_scan_result *r, const char *fn, lf_error *err);

/* ------------------------------------------------ figures (plot.c) */

/* The cmap0 colours every figure is drawn with (plcol0 indices). */
enum {
    RP_C_BG = 0,
    RP_C_FG = 1,    /* axes, text */
    RP_C_GRID = 2,  /* light grid lines */
    RP_C_MEAS = 3,  /* measured */
    RP_C_MODEL = 4, /* model */
    RP_C_RESID = 5, /* residual */
    RP_C_CONT = 6,  /* contour lines on the map */
    RP_C_WHITE = 7,
    RP_C_BEST = 8,  /* best minimum */
    RP_C_MARK = 9,  /* other minima */
    RP_C_ZERO = 10, /* zero line */
    RP_C_N = 11
};

/* A figure being drawn: its own PLplot stream on the pngcairo device,
 * writing into an atomic file.  Opaque; created by rp_figure_begin (which
 * leaves the new stream current, the page advanced and the colours set)
 * and freed by rp_figure_end.  Draw with plain PLplot calls in between. */
typedef struct rp_figure rp_figure;

/* LF_ECANTCREAT when path cannot be created, LF_EINTERNAL when PLplot has
 * no pngcairo device; *out is NULL then. */
int rp_figure_begin(rp_figure **out, const char *path, int width, int height, lf_error *err);

/* Ends the stream; when rc == LF_OK checks the PNG and renames it over
 * path, otherwise removes it.  Returns the final status; frees fig. */
int rp_figure_end(rp_figure *fig, const char *path, int rc, lf_error *err);

/* Draws a binned mean (solid) and ±rms (dashed) over bins of x, in the
 * model colour, for the bins with at least 5 points: cnt[b] points, mean
 * mu[b], rms rm[b] at centre xc[b]; nbins <= 256.  Nothing when fewer than
 * two bins qualify. */
void rp_binned_lines(size_t nbins, const double *xc, const double *mu, const double *rm,
                     const size_t *cnt);

/* Frame, ticks and tick labels of the current viewport/window (world
 * coordinates log10 of the values on a log axis; ranges are the values),
 * optional light grid, x tick values only when xnumbers. */
void rp_figure_axes(rp_figure *fig, int xlog, double x0, double x1, int ylog, double y0,
                    double y1, int grid, int xnumbers);

/* Axis names placed clear of the tick labels drawn by the last
 * rp_figure_axes call, and a panel title (any may be NULL). */
void rp_figure_labels(rp_figure *fig, const char *x, const char *y, const char *title);

/* Page title with a smaller subtitle line under it (either may be NULL). */
void rp_figure_titles(const char *title, const char *subtitle);

#endif
