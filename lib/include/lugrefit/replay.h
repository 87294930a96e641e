/* lugrefit — stepping a model through a history.
 *
 * What the stroke does between samples is the history's `between` model
 * (history.h; the --between flag), or a replay option:
 *
 * LF_BETWEEN_LINEAR — the exact zero-order hold.  Over (t[i-1], t[i]] the
 * velocity is held at v[i], so the z equation is linear with constant
 * coefficients,
 *     dz/dt = v − a·z,   a = σ0·|v| / g(v),
 * and is solved in closed form:
 *     z(t[i]) = z_ss + (z(t[i-1]) − z_ss)·exp(−a·h),  z_ss = v / a,
 * (z unchanged when v == 0).  Exact for a piecewise-linear stroke and
 * unconditionally stable at any σ0 and any step h.  The force at t[i] is
 * F = σ0·z + σ1·dz/dt + σ2·v with dz/dt at the end of the interval.
 *
 * LF_BETWEEN_SMOOTH (the default) — the stroke is the C² cubic spline
 * through the samples (the slopes u of history.h).  Inside an interval the
 * bristle state is advanced piece by piece: the interval is split at every
 * velocity reversal of the spline inside it, and a piece into sub-steps
 * where the friction level changes along it while the bristles relax; each
 * piece is stepped with an exact update for a presliding length that
 * varies linearly along the displacement (see lib/replay/between.h for the
 * formulas and the criterion).  It converges to the continuous solution as
 * the tolerance goes to 0 (second order in the sub-step), is
 * unconditionally stable at any σ0, and where no piece is needed costs
 * what the linear update costs.  The force at t[i] uses the velocity there:
 * F = σ0·z + σ1·dz/dt + σ2·u[i], dz/dt = u[i] − σ0·|u[i]|·z/g(u[i]).
 *
 * Both start relaxed: z(t[0]) = 0.
 */
#ifndef LUGREFIT_REPLAY_H
#define LUGREFIT_REPLAY_H

#include <stddef.h>

#include "lugrefit/api.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The sub-step tolerance of the smooth replay: the estimated force error
 * of one step relative to the friction level (between.h). */
#define LF_BETWEEN_TOL 1e-4

/* How a replay treats the stroke between samples. */
typedef struct lf_replay_options {
    int between;       /* -1 (the default): the history's h->between; else an
                          lf_between value */
    double tol;        /* smooth: the criterion's tolerance, default
                          LF_BETWEEN_TOL; <= 0 turns the adaptive sub-steps
                          off (reversals are still split) */
    unsigned substeps; /* smooth: at least this many equal sub-steps per
                          monotone piece (default 1; for convergence checks) */
    int threads;       /* batched calls: OpenMP threads over the parameter
                          sets; 0 (the default) = the OpenMP default
                          (lf_threads_set, OMP_NUM_THREADS), 1 = none */
} lf_replay_options;

/* Fills *o with the defaults above.  o must not be NULL. */
void lf_replay_default_options(lf_replay_options *o);

/* Model force for the history's stroke.  p: model->np values (SI).
 * force: caller-owned array of h->n values, filled [N]; z: array of h->n
 * bristle deflections [m], or NULL.  Returns LF_EDATA for invalid
 * parameters, LF_EINTERNAL if the result is not finite. */
int lf_replay(const lf_model *m, const double *p, const lf_history *h,
              double *force, double *z, lf_error *err);

/* lf_replay with explicit options (NULL = the defaults). */
int lf_replay_opt(const lf_model *m, const double *p, const lf_history *h,
                  const lf_replay_options *opt, double *force, double *z, lf_error *err);

/* Sum of squared residuals Σ (f_meas − f_model)² over the samples that
 * count (mask), without allocating.  h must have a force channel.
 * *ssr [N²]; n_used may be NULL. */
int lf_replay_ssr(const lf_model *m, const double *p, const lf_history *h,
                  double *ssr, size_t *n_used, lf_error *err);

/* SSR for many parameter sets at once: P is row-major nsets × m->np, ssr
 * has nsets entries (NaN for a set that is invalid).  The batched kernel:
 * the sets of the base model are stepped LF_BATCH_LANES at a time in
 * lock-step, in SIMD lanes; a model with effects is replayed set by set.
 * The groups run in parallel (OpenMP).  Each set's SSR is the same, bit
 * for bit, as lf_replay_ssr's for it, whatever nsets, the set's position
 * in P and the number of threads.  Returns LF_OK unless the arguments are
 * unusable (LF_EINTERNAL, or LF_EDATA when h has no force). */
int lf_replay_ssr_batch(const lf_model *m, const double *P, size_t nsets,
                        const lf_history *h, double *ssr, lf_error *err);

/* lf_replay_ssr_batch with explicit options (NULL = the defaults): the
 * between-sample model and the threads. */
int lf_replay_ssr_batch_opt(const lf_model *m, const double *P, size_t nsets,
                            const lf_history *h, const lf_replay_options *opt, double *ssr,
                            lf_error *err);

/* The variable-projection sums (lf_replay_vp_sums_opt) of many parameter
 * sets at once, with the batched kernel: P row-major nsets × m->np; sums
 * row-major nsets × 6, a row of NaN for an invalid set.  Bit for bit what
 * lf_replay_vp_sums_opt gives for each set.  The base model only (its
 * effect parameters, if any, are ignored, as in lf_replay_vp_sums). */
int lf_replay_vp_sums_batch(const lf_model *m, const double *P, size_t nsets,
                            const lf_history *h, const lf_replay_options *opt, double *sums,
                            lf_error *err);

/* Parameter sets per SIMD group of the batched kernel. */
#define LF_BATCH_LANES 8

/* Summary statistics of a replay (the `replay --json` keys). */
typedef struct lf_replay_stats {
    size_t n;        /* samples that count */
    double ssr;      /* [N²] */
    double rms;      /* [N] */
    double rel_rms;  /* rms / rms(measured force over the same samples);
                        NaN (undefined) when that measured force is zero */
} lf_replay_stats;

/* Computes the statistics from a model force array (length h->n).
 * LF_EDATA when the squares overflow (forces beyond 1e154 N). */
int lf_replay_stats_compute(const lf_history *h, const double *force_model,
                            lf_replay_stats *st, lf_error *err);

/* The same statistics summed chunk by chunk (lf_replay_stream): zero an
 * lf_replay_acc, add consecutive chunks (force_chunk[k] is the model force
 * of sample i0 + k, k < m, i0 + m <= h->n), then finish.  Chunks added in
 * order 0..n-1 give the bits of lf_replay_stats_compute.  finish fails as
 * lf_replay_stats_compute does; LF_EDATA if h has no measured force. */
typedef struct lf_replay_acc {
    size_t n;  /* samples that counted so far */
    double ssr; /* [N²] */
    double ff;  /* Σ f_meas² [N²] */
} lf_replay_acc;
void lf_replay_acc_add(lf_replay_acc *a, const lf_history *h, size_t i0, size_t m,
                       const double *force_chunk);
int lf_replay_acc_finish(const lf_replay_acc *a, const lf_history *h, lf_replay_stats *st,
                         lf_error *err);

/* The replay in chunks, for records too long to hold the model force
 * whole (issue 13: 10^7 samples).  sink(ctx, i0, m, force, z, err) is
 * called for consecutive chunks of at most LF_REPLAY_CHUNK samples, i0 =
 * 0, LF_REPLAY_CHUNK, ...: force[k], z[k] are the model force [N] and
 * bristle deflection [m] of sample i0 + k, valid during the call only;
 * a non-zero return (an lf_status, err filled) stops the replay and is
 * returned.  The values are bit for bit those of lf_replay_opt.
 * Memory: O(LF_REPLAY_CHUNK) for the base model; a model with effects
 * cannot be stepped in pieces (its effects see the whole history) and
 * holds the force and z of all n samples (16 bytes a sample).  Checks and
 * errors as lf_replay_opt (a non-finite sample ends the replay before its
 * chunk reaches the sink). */
#define LF_REPLAY_CHUNK 65536
typedef int (*lf_replay_sink)(void *ctx, size_t i0, size_t m, const double *force,
                              const double *z, lf_error *err);
int lf_replay_stream(const lf_model *m, const double *p, const lf_history *h,
                     const lf_replay_options *opt, lf_replay_sink sink, void *ctx,
                     lf_error *err);

/* Model force and its forward sensitivities (the Jacobian of the force
 * with respect to the parameters), from the same recurrence as the replay.
 * force: h->n values [N]; dF: row-major h->n × m->np, dF[i*np + j] =
 * ∂F_i/∂p_j [N per parameter unit].  Both caller-owned.  Only the plain
 * "lugre" model (LF_EUSAGE otherwise). */
int lf_replay_jacobian(const lf_model *m, const double *p, const lf_history *h,
                       double *force, double *dF, lf_error *err);

/* lf_replay_jacobian with explicit options (NULL = the defaults).  In the
 * smooth model the sensitivities are chained through the pieces and
 * sub-steps of every interval. */
int lf_replay_jacobian_opt(const lf_model *m, const double *p, const lf_history *h,
                           const lf_replay_options *opt, double *force, double *dF,
                           lf_error *err);

/* Model force and its forward sensitivities for any model whose effects
 * all supply the derivatives of their hooks (lf_model_has_sensitivities,
 * effect.h): the base model and every built-in effect, in both
 * between-sample models.  force: h->n values [N]; dF: row-major
 * h->n × m->np, dF[i*np + j] = ∂F_i/∂p_j.  opt NULL = the defaults.
 * LF_EUSAGE for a model without them, LF_EDATA for invalid parameters,
 * LF_EINTERNAL for a non-finite force. */
LF_API int lf_replay_sensitivities(const lf_model *m, const double *p, const lf_history *h,
                                   const lf_replay_options *opt, double *force, double *dF,
                                   lf_error *err);

/* Variable projection: the force is linear in σ1 and σ2,
 *   F = σ0·z + σ1·w + σ2·v,  w = dz/dt,
 * with z and w independent of them (v: the interval velocity v[i] in the
 * linear model, the velocity at the sample u[i] in the smooth one).  Fills
 * sums[6] over the counted samples, with y = f_meas − σ0·z:
 *   {Σw², Σw·v, Σv², Σw·y, Σv·y, Σy²}
 * (σ1 and σ2 in p are not used).  h must have a force channel. */
int lf_replay_vp_sums(const lf_model *m, const double *p, const lf_history *h,
                      double *sums, lf_error *err);

/* lf_replay_vp_sums with explicit options (NULL = the defaults). */
int lf_replay_vp_sums_opt(const lf_model *m, const double *p, const lf_history *h,
                          const lf_replay_options *opt, double *sums, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
