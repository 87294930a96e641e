/* lugrefit — speed figures. */
#include "lugrefit/bench.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lugrefit/fit.h"
#include "lugrefit/model.h"
#include "lugrefit/replay.h"
#include "lugrefit/synth.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Medians (and the replay's quartiles when q1, q3 are given) of repeats
 * timed replays, sums of squares and Jacobians of h at p, ns per sample. */
static int time_replays(const lf_model *m, const double *p, const lf_history *h, size_t repeats,
                        double *F, double *dF, double *T, double *S, double *sink,
                        double *replay, double *q1, double *q3, double *ssr_ns,
                        double *jacobian, lf_error *err)
{
    size_t k, n = h->n;
    double ssr = 0.0;
    int rc;
    for (k = 0; k < repeats; k++) {
        double t0 = now_s();
        if ((rc = lf_replay(m, p, h, F, NULL, err)) != LF_OK)
            return rc;
        T[k] = (now_s() - t0) / (double)n * 1e9;
        *sink += F[n - 1];
        t0 = now_s();
        if ((rc = lf_replay_ssr(m, p, h, &ssr, NULL, err)) != LF_OK)
            return rc;
        S[k] = (now_s() - t0) / (double)n * 1e9;
        *sink += ssr;
    }
    qsort(T, repeats, sizeof *T, cmp_double);
    qsort(S, repeats, sizeof *S, cmp_double);
    *replay = T[repeats / 2];
    if (q1)
        *q1 = T[repeats / 4];
    if (q3)
        *q3 = T[(3 * repeats) / 4];
    *ssr_ns = S[repeats / 2];
    for (k = 0; k < repeats; k++) {
        double t0 = now_s();
        if ((rc = lf_replay_jacobian(m, p, h, F, dF, err)) != LF_OK)
            return rc;
        T[k] = (now_s() - t0) / (double)n * 1e9;
        *sink += dF[n * LF_P_NBASE - 1];
    }
    qsort(T, repeats, sizeof *T, cmp_double);
    *jacobian = T[repeats / 2];
    return LF_OK;
}

void lf_bench_default_options(lf_bench_options *opt)
{
    opt->samples = 12000;
    opt->repeats = 201;
    opt->sets = 256;
    opt->fit_repeats = 9;
    opt->program = NULL;
}

int lf_bench_run(const lf_bench_options *opt_in, lf_bench_result *res, lf_error *err)
{
    static const double p13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0,
                                           3.048e-3};
    lf_bench_options opt;
    lf_synth_options so;
    lf_model *m = NULL;
    lf_history *h = NULL;
    double *F = NULL, *T = NULL, *P = NULL, *S = NULL, sink = 0.0;
    size_t k, j, n;
    int rc = LF_OK;

    if (!res)
        return lf_error_set(err, LF_EINTERNAL, "lf_bench_run: NULL result");
    if (opt_in)
        opt = *opt_in;
    else
        lf_bench_default_options(&opt);
    /* bounded, so that a typing slip cannot ask for hours or gigabytes */
    if (opt.samples < 10 || opt.samples > LF_BENCH_MAX_SAMPLES || opt.repeats < 1 ||
        opt.repeats > LF_BENCH_MAX_REPEATS || opt.sets < 1 || opt.sets > LF_BENCH_MAX_SETS ||
        opt.fit_repeats > LF_BENCH_MAX_REPEATS)
        return lf_error_set(err, LF_EUSAGE,
                            "benchmark: samples from 10 to %d, repeats and fit repeats up to %d, "
                            "sets from 1 to %d (got samples %zu, repeats %zu, fit repeats %zu, "
                            "sets %zu)",
                            LF_BENCH_MAX_SAMPLES, LF_BENCH_MAX_REPEATS, LF_BENCH_MAX_SETS,
                            opt.samples, opt.repeats, opt.fit_repeats, opt.sets);
    if ((double)opt.samples * (double)opt.repeats > LF_BENCH_MAX_WORK ||
        (double)opt.samples * (double)opt.sets * (double)(opt.repeats / 10 + 3) >
            10.0 * LF_BENCH_MAX_WORK)
        return lf_error_set(err, LF_EUSAGE,
                            "benchmark: samples x repeats must stay below %.0e, and samples x "
                            "sets x (repeats/10 + 3) below %.0e (about a minute of work)",
                            LF_BENCH_MAX_WORK, 10.0 * LF_BENCH_MAX_WORK);
    memset(res, 0, sizeof *res);
    lf_synth_default_options(&so);
    so.rate = 200.0;
    so.duration = (double)(opt.samples - 1) / so.rate;
    so.force_noise = 300.0;
    if (opt.program)
        so.program = opt.program;
    if (!(m = lf_model_alloc("lugre", err)))
        return err ? err->status : LF_EINTERNAL;
    if (!(h = lf_synth_make(m, p13, &so, NULL, err))) {
        rc = err ? err->status : LF_EINTERNAL;
        goto done;
    }
    n = h->n;
    F = malloc(n * sizeof *F);
    T = malloc(opt.repeats * sizeof *T);
    S = malloc(opt.repeats * sizeof *S);
    P = malloc(opt.sets * LF_P_NBASE * sizeof *P);
    if (!F || !T || !S || !P) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    /* one replay, one sum of squares, one Jacobian: in each between-sample model */
    {
        lf_history hl = *h; /* a view of the same samples, straight lines between them */
        double *dF = malloc(n * LF_P_NBASE * sizeof *dF);
        if (!dF) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        hl.between = LF_BETWEEN_LINEAR;
        h->between = LF_BETWEEN_SMOOTH;
        if ((rc = time_replays(m, p13, h, opt.repeats, F, dF, T, S, &sink, &res->replay_ns_per_sample,
                               &res->replay_ns_per_sample_q1, &res->replay_ns_per_sample_q3,
                               &res->ssr_ns_per_sample, &res->jacobian_ns_per_sample, err)) !=
                LF_OK ||
            (rc = time_replays(m, p13, &hl, opt.repeats, F, dF, T, S, &sink,
                               &res->linear_replay_ns_per_sample, NULL, NULL,
                               &res->linear_ssr_ns_per_sample,
                               &res->linear_jacobian_ns_per_sample, err)) != LF_OK) {
            free(dF);
            goto done;
        }
        free(dF);
    }

    /* batched: the sets differ (a grid over Fs), as in a surface scan */
    for (j = 0; j < opt.sets; j++) {
        memcpy(P + j * LF_P_NBASE, p13, sizeof p13);
        P[j * LF_P_NBASE + LF_P_FS] *= 0.9 + 0.2 * (double)j / (double)opt.sets;
    }
    {
        size_t reps = opt.repeats / 10 + 3, b;
        double *B = malloc(opt.sets * sizeof *B);
        lf_history hl = *h;
        if (!B) {
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        hl.between = LF_BETWEEN_LINEAR;
        for (b = 0; b < 2; b++) {
            for (k = 0; k < reps; k++) {
                double t0 = now_s();
                if ((rc = lf_replay_ssr_batch(m, P, opt.sets, b ? &hl : h, B, err)) != LF_OK) {
                    free(B);
                    goto done;
                }
                T[k] = (now_s() - t0) / ((double)n * (double)opt.sets) * 1e9;
                sink += B[0];
            }
            qsort(T, reps, sizeof *T, cmp_double);
            *(b ? &res->linear_batched_ns_per_sample_per_set
                : &res->batched_ns_per_sample_per_set) = T[reps / 2];
        }
        free(B);
    }
    /* a whole fit with no start file */
    if (opt.fit_repeats > 0) {
        size_t reps = opt.fit_repeats < opt.repeats ? opt.fit_repeats : opt.repeats;
        const lf_history *hs[1];
        hs[0] = h;
        for (k = 0; k < reps; k++) {
            lf_fit_result *fr = NULL;
            double t0 = now_s();
            if ((rc = lf_fit(m, hs, 1, NULL, &fr, err)) != LF_OK)
                goto done;
            T[k] = now_s() - t0;
            sink += fr->rms;
            lf_fit_result_free(fr);
        }
        qsort(T, reps, sizeof *T, cmp_double);
        res->fit_seconds = T[reps / 2];
        res->fit_repeats = reps;
    }
    if (!isfinite(sink))
        rc = lf_error_set(err, LF_EINTERNAL, "benchmark produced a non-finite result");
    res->samples = n;
    res->repeats = opt.repeats;
    res->sets = opt.sets;
#ifdef _OPENMP
    res->threads = omp_get_max_threads();
#else
    res->threads = 1;
#endif
done:
    free(F);
    free(T);
    free(S);
    free(P);
    lf_history_free(h);
    lf_model_free(m);
    return rc;
}
