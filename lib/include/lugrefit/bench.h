/* lugrefit — speed figures (the `bench` command).
 *
 * Every figure is the median over repeated runs on a synthetic history made
 * by lf_synth_make (the "thesis" stroke program at 200 Hz, 12,000 samples,
 * the thesis-like 13-kip parameters, 300 N force noise), so that runs on
 * different days and machines measure the same work.  Another stroke
 * program may be named: the smooth between-sample model's cost depends on
 * how many intervals its criterion sub-steps, i.e. on the stroke.  Timing uses the
 * monotonic clock; nothing is printed.
 */
#ifndef LUGREFIT_BENCH_H
#define LUGREFIT_BENCH_H

#include <stddef.h>

#include "lugrefit/status.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Bounds of the options (LF_EUSAGE beyond them): a benchmark stays within
 * about a minute of work and a few hundred MB, whatever is typed.  The
 * work limits: samples x repeats <= LF_BENCH_MAX_WORK, and
 * samples x sets x (repeats/10 + 3) <= 10 x LF_BENCH_MAX_WORK. */
#define LF_BENCH_MAX_SAMPLES 1000000
#define LF_BENCH_MAX_REPEATS 10001
#define LF_BENCH_MAX_SETS 4096
#define LF_BENCH_MAX_WORK 1e9

typedef struct lf_bench_options {
    size_t samples;  /* history length, default 12000; at most LF_BENCH_MAX_SAMPLES */
    size_t repeats;  /* timed runs per figure, default 201 (odd: a true median);
                        at most LF_BENCH_MAX_REPEATS, as fit_repeats */
    size_t sets;     /* parameter sets per batched call, default 256; at most
                        LF_BENCH_MAX_SETS */
    size_t fit_repeats; /* fits timed, default 9 (0 = skip the fit figure) */
    const char *program; /* the stroke program (synth.h), NULL = "thesis"; borrowed */
} lf_bench_options;

void lf_bench_default_options(lf_bench_options *opt);

typedef struct lf_bench_result {
    size_t samples, repeats, sets;
    int threads;                          /* OpenMP threads available */
    double replay_ns_per_sample;          /* lf_replay (forces stored), median */
    double replay_ns_per_sample_q1, replay_ns_per_sample_q3; /* quartiles */
    double ssr_ns_per_sample;             /* lf_replay_ssr, median */
    double batched_ns_per_sample_per_set; /* lf_replay_ssr_batch wall time / (n·sets) */
    double jacobian_ns_per_sample;        /* lf_replay_jacobian (force + 6 sensitivities) */
    /* The figures above are for the default between-sample model (smooth);
     * these for the same samples replayed with --between linear: */
    double linear_replay_ns_per_sample, linear_ssr_ns_per_sample, linear_jacobian_ns_per_sample;
    double linear_batched_ns_per_sample_per_set;
    double fit_seconds;                   /* lf_fit with no start (grid + ceres), median */
    size_t fit_repeats;
} lf_bench_result;

/* Runs the benchmarks.  opt may be NULL (defaults).  Returns LF_OK, or
 * LF_EINTERNAL (allocation failure, non-finite result). */
int lf_bench_run(const lf_bench_options *opt, lf_bench_result *res, lf_error *err);

#ifdef __cplusplus
}
#endif
#endif
