/* lugrefit — residual surfaces: the sum of squared residuals over a grid.
 *
 * A scan varies one to five parameters of a model over a grid (each axis
 * linear or log-spaced) while every other parameter is held at a base
 * vector, and evaluates the sum of squared residuals
 *     SSR = Σ (f_measured − f_model)²   [N²]
 * at every grid point with the batched replay (lf_replay_ssr_batch_opt:
 * parameter sets in SIMD lanes, in parallel, and one replay for all the
 * sets that differ only in σ1 and σ2, on which the bristle state does not
 * depend).  Every grid point's SSR is lf_replay_ssr's for that set, bit for
 * bit.  It then lists every local minimum of the grid, best first, and
 * gives its projections: the profile of the SSR along an axis or over a
 * pair of axes, minimised over the other axes.  This is the thesis's
 * §4.2–4.5 study (SSR vs σ0, σ1, σ2 and over the Fs–vs plane, where two
 * local minima appear), and its full scan over five parameters.
 *
 * Units: every parameter value is SI (the unit of lf_param_info.unit);
 * SSR is in N².
 *
 * Array layout: the SSR grid is row-major over the axes, the last axis
 * fastest: cell (i0, i1, …) is ssr[((i0·n1 + i1)·n2 + i2)…] with nk =
 * shape[k].  n0 = shape[0] and n1 = ncell / n0 (the other axes flattened),
 * so ssr[i * n1 + j] holds in every dimension: in 2-D j is the second
 * axis's index, in 1-D n1 == 1.
 *
 * Evaluation order.  The grid is evaluated in a fixed order of its cells
 * (lf_scan_cell_of): row-major over the axes with the σ1 and σ2 axes of a
 * model without effects moved last, so that each chunk holds whole blocks
 * of sets sharing one trajectory.  A partial evaluation (a checkpoint, the
 * work of one MPI rank) is a range of that order.
 *
 * Life cycle: lf_scan_result_alloc → lf_scan_evaluate → (read the fields)
 * → lf_scan_result_free; or lf_scan_run, which does the first two; or, to
 * split or resume the work, lf_scan_result_alloc → lf_scan_evaluate_range
 * (any ranges, in any process) → lf_scan_result_store → lf_scan_finish.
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

#define LF_SCAN_MAX_AXES 5       /* a scan has 1 to 5 axes */
#define LF_SCAN_MAX_POINTS 10000 /* points per axis, at most */
#define LF_SCAN_MAX_CELLS 100000000 /* grid points in all, at most (0.8 GB of SSR) */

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
 * its cell is then the plateau cell nearest to the plateau's centroid. */
typedef struct lf_scan_minimum {
    size_t i, j;     /* grid indices along axes 0 and 1 (j == 0 in 1-D) */
    double value[LF_SCAN_MAX_AXES]; /* axis values at the cell [SI]; NaN past
                        the grid's dimension, and when found by
                        lf_scan_minima_find (no axes) */
    double ssr;      /* [N²] */
    int on_edge;     /* 1: the minimum (or its plateau) touches the grid
                        boundary, so the true minimum may lie outside */
    size_t cells;    /* number of grid cells in the plateau (1 usually) */
    size_t idx[LF_SCAN_MAX_AXES]; /* the cell's index along every axis
                        (idx[0] == i, idx[1] == j); 0 past the dimension */
    size_t cell;     /* its position in the row-major grid */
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

/* The same for a grid of ndim (1..LF_SCAN_MAX_AXES) axes of shape[k]
 * points, row-major (the last axis fastest): a cell is a local minimum when
 * none of its 3^ndim − 1 neighbours (the cells that differ by at most one
 * step along every axis) is smaller; plateaus of exactly equal connected
 * cells count once; NaN cells are ignored; minima on the boundary are
 * included with on_edge = 1.  Sorted best first (ties by cell).  For
 * ndim <= 2 the same list as lf_scan_minima_find. */
int lf_scan_minima_find_nd(const double *ssr, size_t ndim, const size_t *shape,
                           lf_scan_minimum **minima, size_t *count, lf_error *err);

/* A scan: its set-up and, once evaluated, its results.  Owned by the
 * caller; every pointer member is owned by the result. */
typedef struct lf_scan_result {
    lf_model *model;          /* copy of the model scanned */
    double *base;             /* [model->np] held values (SI); the varied
                                 entries keep their base value */
    size_t ndim;              /* 1 to LF_SCAN_MAX_AXES */
    lf_scan_axis axis[LF_SCAN_MAX_AXES];
    int index[LF_SCAN_MAX_AXES];      /* parameter index of each axis
                                         (-1 for an unused axis) */
    double *values[LF_SCAN_MAX_AXES]; /* [axis[k].n] grid values (SI);
                                         NULL past ndim */
    size_t n0, n1;            /* shape[0] and ncell / shape[0] (see above);
                                 n1 == 1 in 1-D */
    double *ssr;              /* [ncell] row-major [N²]; NaN = invalid
                                 parameter set or not evaluated yet */
    lf_scan_minimum *minima;  /* [n_minima], best first */
    size_t n_minima;
    size_t n_samples;         /* samples that count in the SSR (0 before
                                 evaluation); rms = sqrt(ssr / n_samples) */
    double seconds;           /* wall time of the evaluation */
    int evaluated;            /* 1 once lf_scan_evaluate has succeeded */
    size_t shape[LF_SCAN_MAX_AXES]; /* points along each axis (1 past ndim) */
    size_t ncell;             /* grid points in all */
    int order[LF_SCAN_MAX_AXES]; /* the evaluation order: axes by speed of
                                 change, slowest first (see above) */
    size_t *argmin;           /* a projection (lf_scan_project): for each of
                                 its cells the parent grid's cell of the
                                 minimum; NULL otherwise */
} lf_scan_result;

/* Sets up a scan of model m around base (m->np SI values, copied) over
 * naxes (1 to LF_SCAN_MAX_AXES) axes, each checked as by
 * lf_scan_axis_check; the axes must name different parameters, and the
 * grid may have at most LF_SCAN_MAX_CELLS points.  ssr is allocated and filled with NaN,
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

/* Parameter vector of grid cell (i, j) (j ignored in 1-D; in 3-D and up j
 * is the flattened index of the other axes, as in ssr[i * n1 + j]) into
 * p[0..np-1] (caller-owned).  LF_EINTERNAL when out of range. */
int lf_scan_result_point(const lf_scan_result *r, size_t i, size_t j,
                         double *p, lf_error *err);

/* The row-major cell (index into ssr) evaluated at position e of the
 * evaluation order (0 <= e < ncell); (size_t)-1 when out of range. */
size_t lf_scan_cell_of(const lf_scan_result *r, size_t e);

/* The index along every axis of a row-major cell into idx[r->ndim]. */
void lf_scan_cell_index(const lf_scan_result *r, size_t cell, size_t *idx);

/* Progress callback: called with done = 0 before the first chunk and
 * after every chunk (done grid points of total).  Return 0 to go on;
 * any other value cancels the scan. */
typedef int (*lf_scan_progress_fn)(void *ctx, size_t done, size_t total);

typedef struct lf_scan_options {
    size_t chunk;                 /* parameter sets per batched replay call
                                     (0 = default: 8192, rounded to whole
                                     blocks of shared trajectories) */
    lf_scan_progress_fn progress; /* may be NULL */
    void *progress_ctx;           /* passed to progress */
    int threads;                  /* OpenMP threads (0 = the default) */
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

/* The chunk size lf_scan_evaluate uses (opt->chunk rounded, or the
 * default): ranges of this many positions keep shared trajectories whole. */
size_t lf_scan_chunk(const lf_scan_result *r, const lf_scan_options *opt);

/* Evaluates positions [first, first + count) of the evaluation order into
 * out[count] (caller-owned; out[k] is the SSR of cell
 * lf_scan_cell_of(r, first + k), NaN for an invalid set).  r is only read,
 * so separate processes (MPI ranks) may each evaluate a share of the grid
 * on their own copy.  opt: threads (chunk and progress are ignored).
 * LF_EDATA when h has no force, LF_EINTERNAL on bad arguments. */
int lf_scan_evaluate_range(const lf_scan_result *r, const lf_history *h, size_t first,
                           size_t count, const lf_scan_options *opt, double *out,
                           lf_error *err);

/* Stores count values of positions first.. (as lf_scan_evaluate_range
 * produced them) into r->ssr. */
void lf_scan_result_store(lf_scan_result *r, size_t first, size_t count, const double *vals);

/* After every position is stored: the number of samples, the minima, and
 * the evaluated flag (seconds is the caller's to set).  LF_EDATA when no
 * grid point is a valid parameter set (the message says why). */
int lf_scan_finish(lf_scan_result *r, const lf_history *h, lf_error *err);

/* The projection of an evaluated grid onto axis a alone (b < 0: a 1-D
 * profile) or onto axes a and b (a != b; the result's first axis is a):
 * each cell the minimum of the SSR over the other axes (NaN only where
 * every such cell is NaN), its minima found, and argmin[] naming the full
 * grid's cell of each minimum.  A new result (free with
 * lf_scan_result_free); NULL on failure (LF_EUSAGE for bad axes). */
lf_scan_result *lf_scan_project(const lf_scan_result *r, size_t a, int b, lf_error *err);

/* A checkpoint: a file that keeps the values of a scan as they are
 * evaluated, so that an interrupted scan resumes (the surface command's
 * --checkpoint).  It holds positions 0.. of the evaluation order and a
 * digest of what the values depend on (the history's samples and
 * between-sample model, the model, held values and axes). */
typedef struct lf_scan_checkpoint lf_scan_checkpoint;

/* Opens the checkpoint at path for scan r over h.  A checkpoint of this
 * very scan there: its values are stored into r and *done is their number
 * (positions 0..*done−1 need no evaluation); no file: one is created
 * (*done = 0).  A file that is another scan's checkpoint, or no checkpoint
 * at all, is refused with LF_EUSAGE (the message says what to do) unless
 * restart != 0: then it is replaced.  NULL on failure (err filled). */
lf_scan_checkpoint *lf_scan_checkpoint_open(const char *path, lf_scan_result *r,
                                            const lf_history *h, int restart, size_t *done,
                                            lf_error *err);

/* Appends the values of the next count positions (flushed to the file
 * before it returns).  LF_ECANTCREAT on a write error. */
int lf_scan_checkpoint_append(lf_scan_checkpoint *c, const double *vals, size_t count,
                              lf_error *err);

/* Closes it; remove_file != 0 deletes the file (the scan is complete and
 * its outputs are written).  NULL is a no-op. */
void lf_scan_checkpoint_close(lf_scan_checkpoint *c, int remove_file);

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
