/* lugrefit — speed figures. */
#include "lugrefit/bench.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#ifdef _OPENMP
#include <omp.h>
#endif

#include "lugrefit/fit.h"
#include "lugrefit/model.h"
#include "lugrefit/replay.h"
#include "lugrefit/scan.h"
#include "lugrefit/synth.h"
#include "lugrefit/threads.h"


static double thread_cpu_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The straightforward scalar implementation of the linear replay's SSR: the
 * textbook loop, libm's exp, no blocks, no SIMD (the comparison the
 * kernel's figures are measured against). */
static double naive_ssr(const double *p, const lf_history *h)
{
    double z = 0.0, r = h->f[0] - p[LF_P_SIGMA2] * h->v[0], ssr = r * r;
    size_t i;
    for (i = 1; i < h->n; i++) {
        double v = h->v[i], dt = h->t[i] - h->t[i - 1], zdot = 0.0;
        double g = p[LF_P_FC] + (p[LF_P_FS] - p[LF_P_FC]) * exp(-(v / p[LF_P_VS]) * (v / p[LF_P_VS]));
        if (v != 0.0) {
            double a = p[LF_P_SIGMA0] * fabs(v) / g, zss = v / a;
            z = zss + (z - zss) * exp(-a * dt);
            zdot = a * (zss - z);
        }
        r = h->f[i] - (p[LF_P_SIGMA0] * z + p[LF_P_SIGMA1] * zdot + p[LF_P_SIGMA2] * v);
        ssr += r * r;
    }
    return ssr;
}

static void set_axis(lf_scan_axis *a, const char *name, double lo, double hi, size_t n, int lg)
{
    memset(a, 0, sizeof *a);
    snprintf(a->name, sizeof a->name, "%s", name);
    a->lo = lo;
    a->hi = hi;
    a->n = n;
    a->log = lg;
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
        double t0 = lf_clock_seconds();
        if ((rc = lf_replay(m, p, h, F, NULL, err)) != LF_OK)
            return rc;
        T[k] = (lf_clock_seconds() - t0) / (double)n * 1e9;
        *sink += F[n - 1];
        t0 = lf_clock_seconds();
        if ((rc = lf_replay_ssr(m, p, h, &ssr, NULL, err)) != LF_OK)
            return rc;
        S[k] = (lf_clock_seconds() - t0) / (double)n * 1e9;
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
        double t0 = lf_clock_seconds();
        if ((rc = lf_replay_jacobian(m, p, h, F, dF, err)) != LF_OK)
            return rc;
        T[k] = (lf_clock_seconds() - t0) / (double)n * 1e9;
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
                double t0 = lf_clock_seconds();
                if ((rc = lf_replay_ssr_batch(m, P, opt.sets, b ? &hl : h, B, err)) != LF_OK) {
                    free(B);
                    goto done;
                }
                T[k] = (lf_clock_seconds() - t0) / ((double)n * (double)opt.sets) * 1e9;
                sink += B[0];
            }
            qsort(T, reps, sizeof *T, cmp_double);
            *(b ? &res->linear_batched_ns_per_sample_per_set
                : &res->batched_ns_per_sample_per_set) = T[reps / 2];
        }
        free(B);
    }
    /* the batched kernel on one thread (CPU time), the same sets one by one,
     * and the straightforward implementation */
    {
        size_t reps = opt.repeats / 20 + 3 < opt.repeats ? opt.repeats / 20 + 3 : opt.repeats, b;
        double *B = malloc(opt.sets * sizeof *B), *T2 = malloc(reps * sizeof *T2);
        lf_history hl = *h;
        lf_replay_options ro;
        if (!B || !T2) {
            free(B);
            free(T2);
            rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
            goto done;
        }
        lf_replay_default_options(&ro);
        ro.threads = 1;
        hl.between = LF_BETWEEN_LINEAR;
        for (b = 0; b < 2; b++) {
            const lf_history *hb = b ? &hl : h;
            for (k = 0; k < reps; k++) {
                double t0 = thread_cpu_s(), s;
                if ((rc = lf_replay_ssr_batch_opt(m, P, opt.sets, hb, &ro, B, err)) != LF_OK)
                    break;
                T[k] = (thread_cpu_s() - t0) / ((double)n * (double)opt.sets) * 1e9;
                t0 = thread_cpu_s();
                for (j = 0; j < opt.sets && rc == LF_OK; j++) {
                    rc = lf_replay_ssr(m, P + j * LF_P_NBASE, hb, &s, NULL, err);
                    sink += s;
                }
                T2[k] = (thread_cpu_s() - t0) / ((double)n * (double)opt.sets) * 1e9;
                sink += B[0];
            }
            if (rc != LF_OK)
                break;
            qsort(T, reps, sizeof *T, cmp_double);
            qsort(T2, reps, sizeof *T2, cmp_double);
            *(b ? &res->linear_batched_1t_ns_per_sample_per_set
                : &res->batched_1t_ns_per_sample_per_set) = T[reps / 2];
            *(b ? &res->linear_one_by_one_ns_per_sample_per_set
                : &res->one_by_one_ns_per_sample_per_set) = T2[reps / 2];
        }
        for (k = 0; k < reps && rc == LF_OK; k++) {
            double t0 = thread_cpu_s(), s = naive_ssr(p13, &hl), sk;
            T[k] = (thread_cpu_s() - t0) / (double)n * 1e9;
            sink += s;
            /* the textbook loop and the kernel agree (a check of both) */
            if ((rc = lf_replay_ssr(m, p13, &hl, &sk, NULL, err)) == LF_OK && !(fabs(s - sk) <= 1e-9 * sk))
                rc = lf_error_set(err, LF_EINTERNAL, "benchmark: the straightforward replay "
                                                     "disagrees with the kernel (%.17g, %.17g)",
                                  s, sk);
        }
        if (rc == LF_OK) {
            qsort(T, reps, sizeof *T, cmp_double);
            res->naive_ns_per_sample = T[reps / 2];
        }
        free(B);
        free(T2);
        if (rc != LF_OK)
            goto done;
    }
    /* a surface: Fs x vs, on one thread and on all; and sigma1 x sigma2 */
    {
        lf_scan_axis ax[2];
        lf_scan_result *sr = NULL;
        lf_scan_options so2;
        size_t reps = opt.repeats / 40 + 3 < opt.repeats ? opt.repeats / 40 + 3 : opt.repeats;
        size_t q, side = 2;
        int t, nt = lf_threads_max();
        double tw[2] = {0, 0};
        while (side * side < opt.sets)
            side++;
        for (t = 0; t < 2 && rc == LF_OK; t++) {
            set_axis(&ax[0], "Fs", 0.95 * p13[LF_P_FS], 1.10 * p13[LF_P_FS], side, 0);
            set_axis(&ax[1], "vs", 0.5 * p13[LF_P_VS], 2.0 * p13[LF_P_VS], side, 1);
            if (!(sr = lf_scan_result_alloc(m, p13, ax, 2, err))) {
                rc = err ? err->status : LF_EINTERNAL;
                break;
            }
            lf_scan_default_options(&so2);
            so2.threads = t ? nt : 1;
            for (q = 0; q < reps && rc == LF_OK; q++) {
                double t0 = lf_clock_seconds();
                rc = lf_scan_evaluate(sr, h, &so2, err);
                T[q] = lf_clock_seconds() - t0;
            }
            qsort(T, reps, sizeof *T, cmp_double);
            tw[t] = T[reps / 2];
            if (rc == LF_OK)
                sink += sr->minima ? sr->minima[0].ssr : 0.0;
            lf_scan_result_free(sr);
            sr = NULL;
        }
        if (rc != LF_OK)
            goto done;
        res->grid_updates_per_second_1t = (double)n * (double)(side * side) / tw[0];
        res->grid_updates_per_second = (double)n * (double)(side * side) / tw[1];
        res->grid_thread_speedup = tw[0] / tw[1];
        /* sigma1 x sigma2: every grid point shares one trajectory */
        set_axis(&ax[0], "sigma1", 0.0, 4.0 * p13[LF_P_SIGMA1], side, 0);
        set_axis(&ax[1], "sigma2", 0.8 * p13[LF_P_SIGMA2], 1.2 * p13[LF_P_SIGMA2], side, 0);
        if (!(sr = lf_scan_result_alloc(m, p13, ax, 2, err))) {
            rc = err ? err->status : LF_EINTERNAL;
            goto done;
        }
        lf_scan_default_options(&so2);
        so2.threads = 1;
        for (q = 0; q < reps && rc == LF_OK; q++) {
            double t0 = thread_cpu_s();
            rc = lf_scan_evaluate(sr, h, &so2, err);
            T[q] = (thread_cpu_s() - t0) / ((double)n * (double)(side * side)) * 1e9;
        }
        lf_scan_result_free(sr);
        if (rc != LF_OK)
            goto done;
        qsort(T, reps, sizeof *T, cmp_double);
        res->shared_ns_per_sample_per_set = T[reps / 2];
    }
    /* a whole fit with no start file */
    if (opt.fit_repeats > 0) {
        size_t reps = opt.fit_repeats < opt.repeats ? opt.fit_repeats : opt.repeats;
        const lf_history *hs[1];
        hs[0] = h;
        for (k = 0; k < reps; k++) {
            lf_fit_result *fr = NULL;
            double t0 = lf_clock_seconds();
            if ((rc = lf_fit(m, hs, 1, NULL, &fr, err)) != LF_OK)
                goto done;
            T[k] = lf_clock_seconds() - t0;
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
