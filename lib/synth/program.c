/* lugrefit — the stroke programs of synth as functions of time: the
 * position, velocity and acceleration at any instant (closed forms), so
 * that the true force can be integrated on the continuous stroke and the
 * samples are that stroke's values at the sample times. */
#include <gsl/gsl_randist.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "synth/priv.h"

#define PI 3.14159265358979323846
#define TAPER_S 2.0
#define STEPS_CORNER_S 0.04 /* [s] the acceleration phase of a steps ramp */

/* A 32-bit seed for stream `stream` of the user's seed (splitmix64 mix),
 * never 0 (mt19937 would replace 0 by its default seed). */
static unsigned long stream_seed(unsigned long seed, unsigned stream)
{
    uint64_t z = (uint64_t)seed + 0x9E3779B97F4A7C15ULL * (uint64_t)stream;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    z ^= z >> 31;
    z &= 0xFFFFFFFFULL;
    return z ? (unsigned long)z : 1UL;
}

gsl_rng *lf_synth_stream_alloc(unsigned long seed, unsigned stream)
{
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    if (r)
        gsl_rng_set(r, stream_seed(seed, stream));
    return r;
}

/* Cosine taper w(t): 0 at both ends, 1 in the middle, ramps sin²(πu/2) of
 * length tt; and its first two derivatives. */
static void taper(double t, double T, double tt, double *w, double *dw, double *ddw)
{
    double u, du, s;
    *w = 1.0;
    *dw = *ddw = 0.0;
    if (tt <= 0.0)
        return;
    if (t < tt) {
        u = t / tt;
        du = 1.0 / tt;
    } else if (t > T - tt) {
        u = (T - t) / tt;
        du = -1.0 / tt;
    } else {
        return;
    }
    if (u < 0.0)
        u = 0.0;
    s = 0.5 * PI * u;
    *w = sin(s) * sin(s);
    *dw = sin(2.0 * s) * 0.5 * PI * du;
    *ddw = cos(2.0 * s) * 0.5 * PI * PI * du * du;
}

/* The thesis history before scaling (see synth.h), with derivatives. */
static void thesis_raw(double t, double T, double tt, double *x, double *v, double *a)
{
    /* A dominant 0.41 Hz component and three incommensurate others (no
     * ratio is rational with small denominators), smaller at the higher
     * frequencies so the velocities stay those of a ±0.2 in, ~0.5 Hz test
     * (peak ~0.65 in/s at the default amplitude).  Over 50 s this gives
     * ~44 reversals at amplitudes from ~0.001 to 0.2 in. */
    static const double fk[4] = {0.41, 0.17, 0.67, 0.93};
    static const double ak[4] = {1.00, 0.50, 0.30, 0.15};
    static const double phk[4] = {0.40, 2.10, 4.30, 1.30};
    const double o1 = 2.0 * PI / 23.0, o2 = 2.0 * PI / 9.7;
    double s = 0.0, ds = 0.0, dds = 0.0, env, denv, ddenv, w, dw, ddw, f, df, ddf;
    int k;
    for (k = 0; k < 4; k++) {
        double om = 2.0 * PI * fk[k], ph = om * t + phk[k], sn = sin(ph), cs = cos(ph);
        s += ak[k] * sn;
        ds += ak[k] * om * cs;
        dds -= ak[k] * om * om * sn;
    }
    /* slowly varying amplitude: two long periods, always > 0.2 */
    env = 0.65 + 0.25 * sin(o1 * t + 0.9) + 0.10 * sin(o2 * t + 2.3);
    denv = 0.25 * o1 * cos(o1 * t + 0.9) + 0.10 * o2 * cos(o2 * t + 2.3);
    ddenv = -0.25 * o1 * o1 * sin(o1 * t + 0.9) - 0.10 * o2 * o2 * sin(o2 * t + 2.3);
    taper(t, T, tt, &w, &dw, &ddw);
    f = env * w;
    df = denv * w + env * dw;
    ddf = ddenv * w + 2.0 * denv * dw + env * ddw;
    *x = f * s;
    *v = df * s + f * ds;
    *a = ddf * s + 2.0 * df * ds + f * dds;
}

/* The random program before scaling: Σ (re·cos kθ − im·sin kθ), θ =
 * 2π·t·rate/N, times the taper. */
static void random_raw(const lf_program *pg, double t, double *x, double *v, double *a)
{
    const double om = 2.0 * PI * pg->rate / (double)pg->N, th = om * t;
    double c1 = cos(th), s1 = sin(th), ck = cos((double)pg->klo * th);
    double sk = sin((double)pg->klo * th), sx = 0.0, sv = 0.0, sa = 0.0, w, dw, ddw;
    size_t k;
    for (k = pg->klo; k <= pg->khi; k++) {
        const double re = pg->re[k - pg->klo], im = pg->im[k - pg->klo], wk = om * (double)k;
        double cn;
        sx += re * ck - im * sk;
        sv += wk * (-re * sk - im * ck);
        sa += wk * wk * (-re * ck + im * sk);
        /* rotate by θ: (cos, sin)(k+1)θ */
        cn = ck * c1 - sk * s1;
        sk = sk * c1 + ck * s1;
        ck = cn;
        if (((k - pg->klo) & 63) == 63) {
            /* refresh against the slow drift of the recurrence */
            ck = cos((double)(k + 1) * th);
            sk = sin((double)(k + 1) * th);
        }
    }
    taper(t, pg->T, pg->tt, &w, &dw, &ddw);
    *x = w * sx;
    *v = dw * sx + w * sv;
    *a = ddw * sx + 2.0 * dw * sv + w * sa;
}

/* Level index of move j of the staircase: 0 1 2 3 4 3 2 1 0 -1 -2 -3 -4 -3 -2 -1, … */
static int steps_level(long j)
{
    long m = j % 16;
    if (m <= 4)
        return (int)m;
    if (m <= 12)
        return (int)(8 - m);
    return (int)(m - 16);
}

/* ∫0^τ β, β the ramp's velocity shape: (1 − cos(πτ/c))/2 up to c, 1, and
 * the mirror image down to 0 at Tr; and β, β'. */
static void ramp_shape(double tau, double Tr, double c, double *B, double *beta, double *dbeta)
{
    if (tau <= 0.0) {
        *B = 0.0;
        *beta = *dbeta = 0.0;
    } else if (tau >= Tr) {
        *B = Tr - c;
        *beta = *dbeta = 0.0;
    } else if (tau < c) {
        *B = 0.5 * tau - 0.5 * c / PI * sin(PI * tau / c);
        *beta = 0.5 * (1.0 - cos(PI * tau / c));
        *dbeta = 0.5 * PI / c * sin(PI * tau / c);
    } else if (tau <= Tr - c) {
        *B = 0.5 * c + (tau - c);
        *beta = 1.0;
        *dbeta = 0.0;
    } else {
        double r = Tr - tau;
        *B = (Tr - c) - (0.5 * r - 0.5 * c / PI * sin(PI * r / c));
        *beta = 0.5 * (1.0 - cos(PI * r / c));
        *dbeta = -0.5 * PI / c * sin(PI * r / c);
    }
}

static void steps_eval(const lf_program *pg, double t, double *x, double *v, double *a)
{
    const double f = pg->f, q = pg->A / 4.0, Tr = 0.5 / f;
    const double c = STEPS_CORNER_S < 0.25 * Tr ? STEPS_CORNER_S : 0.25 * Tr;
    double s = t * f, B, beta, dbeta;
    long j = (long)floor(s);
    double from = q * steps_level(j), to = q * steps_level(j + 1), V;
    V = (to - from) / (Tr - c);
    ramp_shape((s - (double)j) / f, Tr, c, &B, &beta, &dbeta);
    *x = from + V * B;
    *v = V * beta;
    *a = V * dbeta;
}

void lf_program_eval(const void *ctx, double t, double *x, double *v, double *a)
{
    const lf_program *pg = ctx;
    double X = 0.0, V = 0.0, Acc = 0.0;
    switch (pg->kind) {
    case LF_PROG_THESIS:
        thesis_raw(t, pg->T, pg->tt, &X, &V, &Acc);
        X *= pg->scale;
        V *= pg->scale;
        Acc *= pg->scale;
        break;
    case LF_PROG_SINE: {
        double om = 2.0 * PI * pg->f;
        X = pg->A * sin(om * t);
        V = pg->A * om * cos(om * t);
        Acc = -om * om * X;
        break;
    }
    case LF_PROG_CHIRP: {
        const double k = (pg->f1 - pg->f0) / (pg->T > 0.0 ? pg->T : 1.0);
        const double ph = 2.0 * PI * (pg->f0 * t + 0.5 * k * t * t);
        const double om = 2.0 * PI * (pg->f0 + k * t), dom = 2.0 * PI * k;
        X = pg->A * sin(ph);
        V = pg->A * om * cos(ph);
        Acc = pg->A * (dom * cos(ph) - om * om * sin(ph));
        break;
    }
    case LF_PROG_STEPS:
        steps_eval(pg, t, &X, &V, &Acc);
        break;
    case LF_PROG_RANDOM:
        random_raw(pg, t, &X, &V, &Acc);
        X *= pg->scale;
        V *= pg->scale;
        Acc *= pg->scale;
        break;
    default:
        break;
    }
    if (pg->dither_a > 0.0) {
        double w, dw, ddw, om = 2.0 * PI * pg->dither_f, sn = sin(om * t), cs = cos(om * t);
        taper(t, pg->T, pg->tt, &w, &dw, &ddw);
        X += pg->dither_a * w * sn;
        V += pg->dither_a * (dw * sn + w * om * cs);
        Acc += pg->dither_a * (ddw * sn + 2.0 * dw * om * cs - w * om * om * sn);
    }
    *x = X;
    *v = V;
    *a = Acc;
}

/* the scale that makes the largest |x| over the samples A */
static double peak_scale(const lf_program *pg, size_t n, double rate,
                         void (*raw)(const lf_program *, double, double *, double *, double *))
{
    double peak = 0.0, x, v, a;
    size_t i;
    for (i = 0; i < n; i++) {
        raw(pg, (double)i / rate, &x, &v, &a);
        if (fabs(x) > peak)
            peak = fabs(x);
    }
    return peak > 0.0 ? pg->A / peak : 1.0;
}

static void thesis_adapter(const lf_program *pg, double t, double *x, double *v, double *a)
{
    thesis_raw(t, pg->T, pg->tt, x, v, a);
}

int lf_program_init(lf_program *pg, const lf_synth_options *o, size_t n, lf_error *err)
{
    memset(pg, 0, sizeof *pg);
    pg->kind = lf_synth_program_index(o->program ? o->program : "thesis");
    if (pg->kind < 0 || n < 2)
        return lf_error_set(err, LF_EUSAGE, "unknown stroke program '%s'",
                            o->program ? o->program : "(null)");
    pg->A = o->amplitude;
    pg->f = o->frequency;
    pg->f0 = o->f0;
    pg->f1 = o->f1;
    pg->rate = o->rate;
    pg->T = (double)(n - 1) / o->rate;
    pg->tt = pg->T / 4.0 < TAPER_S ? pg->T / 4.0 : TAPER_S;
    pg->scale = 1.0;
    pg->dither_a = o->dither_amplitude;
    pg->dither_f = o->dither_frequency;
    if (pg->kind == LF_PROG_THESIS)
        pg->scale = peak_scale(pg, n, o->rate, thesis_adapter);
    if (pg->kind == LF_PROG_RANDOM) {
        /* band-limited Gaussian noise: a random half-complex spectrum in
         * f0..f1 of an N = 2^k >= n point record (the first n samples are
         * used, so the record does not repeat) */
        size_t N = 1, k, klo, khi;
        double df;
        gsl_rng *r;
        while (N < n)
            N <<= 1;
        if (N < 4)
            N = 4;
        df = o->rate / (double)N;
        klo = (size_t)ceil(o->f0 / df);
        khi = (size_t)floor(o->f1 / df);
        if (klo < 1)
            klo = 1;
        if (khi > N / 2 - 1)
            khi = N / 2 - 1;
        if (khi < klo)
            return lf_error_set(err, LF_EUSAGE,
                                "the band %g..%g Hz holds no frequency of a %g s record "
                                "(resolution %.3g Hz); widen it or lengthen the record",
                                o->f0, o->f1, pg->T, df);
        pg->N = N;
        pg->klo = klo;
        pg->khi = khi;
        pg->re = malloc((khi - klo + 1) * sizeof *pg->re);
        pg->im = malloc((khi - klo + 1) * sizeof *pg->im);
        r = lf_synth_stream_alloc(o->seed, LF_STREAM_PROGRAM);
        if (!pg->re || !pg->im || !r) {
            gsl_rng_free(r);
            lf_program_clear(pg);
            return lf_error_set(err, LF_EINTERNAL, "out of memory making a random stroke");
        }
        for (k = klo; k <= khi; k++) {
            pg->re[k - klo] = gsl_ran_gaussian(r, 1.0);
            pg->im[k - klo] = gsl_ran_gaussian(r, 1.0);
        }
        gsl_rng_free(r);
        pg->scale = peak_scale(pg, n, o->rate, random_raw);
    }
    return LF_OK;
}

void lf_program_clear(lf_program *pg)
{
    if (!pg)
        return;
    free(pg->re);
    free(pg->im);
    pg->re = pg->im = NULL;
}
