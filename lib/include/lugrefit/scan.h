/* lugrefit — residual surfaces: the sum of squared residuals over a grid.
 *
 * A scan varies one or two parameters of a model over a grid (each axis
 * linear or log-spaced) while every other parameter is held at a base
 * vector, and evaluates the sum of squared residuals
 *     SSR = Σ (f_measured − f_model)²   [N²]
 * at every grid point with the batched replay (lf_replay_ssr_batch, which
 * runs the parameter sets in parallel).  It then lists every local minimum
 * of the grid, best first.  This is the thesis's §4.2–4.5 study (SSR vs
 * σ0, σ1, σ2 and over the Fs–vs plane, where two local minima appear).
 *
 * Units: every parameter value is SI (the unit of lf_param_info.unit);
 * SSR is in N².
 *
 * Array layout: the SSR grid is row-major, ssr[i * n1 + j], i along the
 * first axis (axis 0, "x"), j along the second (axis 1, "y").  A 1-D scan
 * has n1 == 1, so ssr[i].
 *
 * Life cycle: lf_scan_result_alloc → lf_scan_evaluate → (read the fields)
 * → lf_scan_result_free; or lf_scan_run, which does the first two.
 */
#ifndef LUGREFIT_SCAN_H
#define LUGREFIT_SCAN_H

#include <stddef.h>

#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LF_SCAN_MAX_AXES 2       /* a scan has 1 or 2 axes */
#define LF_SCAN_MAX_POINTS 10000 /* points per axis, at most */

/* One grid axis: n points from lo to hi inclusive (lo < hi, n >= 2), SI
 * units of the parameter.  log == 0: equally spaced; log != 0: equally
 * spaced in log(value), which needs lo > 0. */
typedef struct lf_scan_axis {
    char name[32]; /* parameter name as in the model, e.g. "Fs" */
    double lo, hi; /* SI */
    size_t n;      /* 2 .. LF_SCAN_MAX_POINTS */
    int log;       /* 0 linear, 1 log-spaced */
} lf_scan_axis;

/* Parses the --vary flag text "NAME=LO:HI:N[:log]" (e.g. "Fs=4e4:8e4:41",
 * "vs=1e-4:1e-1:31:log"; a fourth field "lin" is accepted for linear).
 * LO and HI are plain numbers in the parameter's SI unit.  Checks that the
 * model m has the parameter, LO < HI, 2 <= N <= LF_SCAN_MAX_POINTS, log
 * spacing only with LO > 0, and that [LO, HI] lies inside the parameter's
 * physical bounds (strictly positive parameters need LO > 0).  On error
 * returns LF_EUSAGE with one sentence in err quoting the text.  text, m and
 * axis must not be NULL (LF_EUSAGE); *axis is written only on success. */
int lf_scan_axis_parse(const char *text, const lf_model *m,
                       lf_scan_axis *axis, lf_error *err);

/* The same checks for an axis filled by hand.  LF_EUSAGE on failure. */
int lf_scan_axis_check(const lf_scan_axis *axis, const lf_model *m,
                       lf_error *err);

/* Value of grid point k (0 <= k < a->n) [SI]; the end points are exactly
 * lo and hi.  NaN if a is NULL or k is out of range. */
double lf_scan_axis_value(const lf_scan_axis *a, size_t k);

/* A local minimum of the grid.  A plateau of equal values is one minimum;
 * (i, j) is then the plateau cell nearest to the plateau's centroid. */
typedef struct lf_scan_minimum {
    size_t i, j;     /* grid indices (j == 0 in 1-D) */
    double value[2]; /* axis values at (i, j) [SI]; value[1] NaN in 1-D.
                        NaN when found by lf_scan_minima_find (no axes). */
    double ssr;      /* [N²] */
    int on_edge;     /* 1: the minimum (or its plateau) touches the grid
                        boundary, so the true minimum may lie outside */
    size_t cells;    /* number of grid cells in the plateau (1 usually) */
} lf_scan_minimum;

/* Finds every local minimum of a grid.  ssr: row-major n0 × n1 values
 * (n1 == 1 for a 1-D grid: then the neighbours of i are i−1 and i+1 and
 * the edges are i = 0 and i = n0−1; otherwise the 8-neighbourhood).  A cell
 * (or a connected plateau of exactly equal cells) is a local minimum when
 * no neighbour is smaller; NaN cells are ignored (neither minima nor
 * neighbours).  Minima on the boundary are included with on_edge = 1.
 * The list is sorted best first (ascending SSR, ties by grid index).
 * *minima is a malloc'd array of *count entries owned by the caller (free
 * with free()); NULL with *count == 0 when there is none (all NaN).
 * Returns LF_EINTERNAL on bad arguments or out of memory. */
int lf_scan_minima_find(const double *ssr, size_t n0, size_t n1,
                        lf_scan_minimum **minima, size_t *count,
                        lf_error *err);

/* A scan: its set-up and, once evaluated, its results.  Owned by the
 * caller; every pointer member is owned by the result. */
typedef struct lf_scan_result {
    lf_model *model;          /* copy of the model scanned */
    double *base;             /* [model->np] held values (SI); the varied
                                 entries keep their base value */
    size_t ndim;              /* 1 or 2 */
    lf_scan_axis axis[LF_SCAN_MAX_AXES];
    int index[LF_SCAN_MAX_AXES];      /* parameter index of each axis
                                         (-1 for an unused axis) */
    double *values[LF_SCAN_MAX_AXES]; /* [axis[k].n] grid values (SI);
                                         values[1] NULL in 1-D */
    size_t n0, n1;            /* grid shape; n1 == 1 in 1-D */
    double *ssr;              /* [n0 * n1] row-major [N²]; NaN = invalid
                                 parameter set or not evaluated yet */
    lf_scan_minimum *minima;  /* [n_minima], best first */
    size_t n_minima;
    size_t n_samples;         /* samples that count in the SSR (0 before
                                 evaluation); rms = sqrt(ssr / n_samples) */
    double seconds;           /* wall time of the evaluation */
    int evaluated;            /* 1 once lf_scan_evaluate has succeeded */
} lf_scan_result;

/* Sets up a scan of model m around base (m->np SI values, copied) over
 * naxes (1 or 2) axes, each checked as by lf_scan_axis_check; the two axes
 * must name different parameters.  ssr is allocated and filled with NaN,
 * minima are empty.  Returns NULL on failure: LF_EUSAGE for bad axes,
 * LF_EINTERNAL for NULL arguments or out of memory.  Free with
 * lf_scan_result_free. */
lf_scan_result *lf_scan_result_alloc(const lf_model *m, const double *base,
                                     const lf_scan_axis *axes, size_t naxes,
                                     lf_error *err);

/* Frees the result and everything it owns.  NULL is a no-op. */
void lf_scan_result_free(lf_scan_result *r);

/* (Re)computes r->minima from r->ssr with lf_scan_minima_find and fills
 * their axis values.  Useful after filling r->ssr by hand. */
int lf_scan_result_minima(lf_scan_result *r, lf_error *err);

/* Parameter vector of grid cell (i, j) (j ignored in 1-D) into
 * p[0..np-1] (caller-owned).  LF_EINTERNAL when out of range. */
int lf_scan_result_point(const lf_scan_result *r, size_t i, size_t j,
                         double *p, lf_error *err);

/* Progress callback: called with done = 0 before the first chunk and
 * after every chunk (done grid points of total).  Return 0 to go on;
 * any other value cancels the scan. */
typedef int (*lf_scan_progress_fn)(void *ctx, size_t done, size_t total);

typedef struct lf_scan_options {
    size_t chunk;                 /* parameter sets per batched replay call
                                     (0 = default, 256) */
    lf_scan_progress_fn progress; /* may be NULL */
    void *progress_ctx;           /* passed to progress */
} lf_scan_options;

/* Fills *opt with the defaults (chunk 0 = automatic, no progress). */
void lf_scan_default_options(lf_scan_options *opt);

/* Evaluates the SSR at every grid point over the history h (which must
 * have a force channel; its mask is honoured), then finds the minima.
 * opt may be NULL (defaults).  Returns LF_OK; LF_EDATA when h has no force
 * or when every grid point is an invalid parameter set (the message says
 * why); LF_EINTERNAL when the progress callback cancelled the scan (the
 * message says so; r->ssr then holds the points evaluated so far and NaN
 * elsewhere) or on out of memory. */
int lf_scan_evaluate(lf_scan_result *r, const lf_history *h,
                     const lf_scan_options *opt, lf_error *err);

/* lf_scan_result_alloc + lf_scan_evaluate.  On success *out is a new
 * result (caller frees); on failure *out is NULL. */
int lf_scan_run(const lf_model *m, const double *base, const lf_history *h,
                const lf_scan_axis *axes, size_t naxes,
                const lf_scan_options *opt, lf_scan_result **out,
                lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
