/* Synthetic test histories: the programs' shapes, sample counts and peaks;
 * reproducible seeds; the injected noise and quantisation are what was
 * asked; the continuous-stroke truth (its check by a second solve, closed
 * forms, every catalogue effect) against the replay of the smooth
 * between-sample model, and the old replay truth ("zoh") exactly; the
 * "thesis" program is non-harmonic; the shipped data set is what its
 * documented command makes. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/csv.h"
#include "lugrefit/effect.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/params.h"
#include "lugrefit/replay.h"
#include "lugrefit/synth.h"
#include "lugrefit/units.h"

/* The true parameters of the shipped 13-kip data sets (datasets/README.md). */
static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

static const double A02 = 0.2 * LF_INCH_M; /* 0.2 in */

static lf_model *lugre(void)
{
    lf_error err;
    lf_model *m = lf_model_alloc("lugre", &err);
    assert_non_null(m);
    return m;
}

static lf_history *make(const lf_model *m, const lf_synth_options *o, lf_history **truth)
{
    lf_error err;
    lf_history *h = lf_synth_make(m, P13, o, truth, &err);
    if (!h)
        fail_msg("lf_synth_make: %s", err.msg);
    return h;
}

static double peak_abs(const double *x, size_t n)
{
    double p = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        if (fabs(x[i]) > p)
            p = fabs(x[i]);
    return p;
}

/* mean and (population) standard deviation of a - b */
static void diff_stats(const double *a, const double *b, size_t n, double *mean, double *sd)
{
    double s = 0.0, ss = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        s += a[i] - b[i];
    *mean = s / (double)n;
    for (i = 0; i < n; i++) {
        double d = a[i] - b[i] - *mean;
        ss += d * d;
    }
    *sd = sqrt(ss / (double)n);
}

static void test_defaults(void **state)
{
    lf_synth_options o;
    (void)state;
    lf_synth_default_options(&o);
    assert_string_equal(o.program, "thesis");
    assert_true(o.duration == 50.0 && o.rate == 200.0);
    assert_true(tu_close_rel(o.amplitude, 0.00508, 1e-15));
    assert_true(o.force_noise == 0.0 && o.stroke_noise == 0.0);
    assert_true(o.stroke_quantum == 0.0 && o.force_quantum == 0.0);
    assert_int_equal(lf_synth_sample_count(&o), 10001);
    assert_int_equal(lf_synth_program_count(), 5);
    assert_non_null(lf_synth_program_find("thesis"));
    assert_non_null(lf_synth_program_find("random"));
    assert_null(lf_synth_program_find("Thesis"));
    assert_null(lf_synth_program_find(NULL));
    assert_null(lf_synth_program_get(5));
}

/* Every program: n = duration·rate + 1, t = i/rate, the peak, rest at t = 0. */
static void test_programs_shape(void **state)
{
    static const struct {
        const char *name;
        double duration, rate, peak_tol;
    } cases[] = {
        {"thesis", 50.0, 200.0, 1e-12}, {"sine", 20.0, 200.0, 1e-9},
        {"chirp", 50.0, 200.0, 2e-3},   {"steps", 30.0, 100.0, 1e-12},
        {"random", 40.0, 250.0, 1e-12}, {"thesis", 12.5, 1000.0, 1e-12},
    };
    lf_model *m = lugre();
    size_t c, i;
    (void)state;
    for (c = 0; c < sizeof cases / sizeof *cases; c++) {
        lf_synth_options o;
        lf_history *h, *tr = NULL;
        size_t n;
        lf_synth_default_options(&o);
        o.program = cases[c].name;
        o.duration = cases[c].duration;
        o.rate = cases[c].rate;
        n = (size_t)(cases[c].duration * cases[c].rate + 0.5) + 1;
        assert_int_equal(lf_synth_sample_count(&o), n);
        h = make(m, &o, &tr);
        assert_non_null(tr);
        assert_int_equal(h->n, n);
        assert_int_equal(tr->n, n);
        assert_non_null(h->f);
        for (i = 0; i < n; i++)
            assert_true(fabs(h->t[i] - (double)i / cases[c].rate) < 1e-12);
        assert_true(fabs(h->t[n - 1] - cases[c].duration) < 1e-9);
        if (!tu_close_rel(peak_abs(tr->x, n), A02, cases[c].peak_tol))
            fail_msg("%s: peak %.9g m, want %.9g m", cases[c].name, peak_abs(tr->x, n), A02);
        assert_true(fabs(tr->x[0]) < 1e-15);
        assert_true(h->v[0] == 0.0 && tr->v[0] == 0.0);
        /* no noise asked: the recording is the truth */
        for (i = 0; i < n; i++) {
            assert_true(h->x[i] == tr->x[i] && h->x_raw[i] == tr->x[i]);
            assert_true(h->f[i] == tr->f[i]);
        }
        lf_history_free(h);
        lf_history_free(tr);
    }
    lf_model_free(m);
}

/* Shapes checked against their closed forms. */
static void test_sine_chirp_steps_values(void **state)
{
    lf_synth_options o;
    size_t n, i;
    double *t, *x;
    lf_error err;
    (void)state;

    lf_synth_default_options(&o);
    o.program = "sine";
    o.frequency = 0.7;
    o.duration = 10.0;
    n = lf_synth_sample_count(&o);
    t = malloc(n * sizeof *t);
    x = malloc(n * sizeof *x);
    assert_non_null(t);
    assert_non_null(x);
    assert_int_equal(lf_synth_stroke(&o, t, x, n, &err), LF_OK);
    for (i = 0; i < n; i++)
        assert_true(fabs(x[i] - A02 * sin(2 * 3.14159265358979323846 * 0.7 * t[i])) < 1e-15);
    /* a wrong n is refused */
    assert_int_equal(lf_synth_stroke(&o, t, x, n - 1, &err), LF_EINTERNAL);

    /* chirp: the instantaneous frequency (from zero crossings) rises f0 → f1 */
    o.program = "chirp";
    o.f0 = 0.2;
    o.f1 = 2.0;
    assert_int_equal(lf_synth_stroke(&o, t, x, n, &err), LF_OK);
    {
        double first = -1, last = -1, prev = -1;
        double gap_first = 0, gap_last = 0;
        for (i = 1; i < n; i++)
            if ((x[i - 1] < 0) != (x[i] < 0)) {
                if (prev >= 0) {
                    if (first < 0) {
                        first = t[i];
                        gap_first = t[i] - prev;
                    }
                    last = t[i];
                    gap_last = t[i] - prev;
                }
                prev = t[i];
            }
        assert_true(first > 0 && last > first);
        /* half-period near the start ~1/(2·0.55 Hz), at the end 1/(2·2 Hz) */
        assert_true(gap_first > 0.7 && gap_first < 1.2);
        assert_true(gap_last > 0.2 && gap_last < 0.3);
    }

    /* steps: only the levels k·A/4 are held; between the smooth corners
     * (0.04 s of cosine acceleration) the ramps move at V = (A/4)/(T_r −
     * 0.04 s), T_r = 1/(2f) = 1 s; holds exist */
    o.program = "steps";
    o.frequency = 0.5;
    o.duration = 40.0;
    free(t);
    free(x);
    n = lf_synth_sample_count(&o);
    t = malloc(n * sizeof *t);
    x = malloc(n * sizeof *x);
    assert_non_null(t);
    assert_non_null(x);
    assert_int_equal(lf_synth_stroke(&o, t, x, n, &err), LF_OK);
    {
        size_t holds = 0, ramps = 0;
        int seen[9] = {0}, k;
        for (i = 1; i < n; i++) {
            double v = (x[i] - x[i - 1]) * o.rate;
            if (fabs(v) < 1e-15) {
                double lev = x[i] / (A02 / 4.0);
                assert_true(fabs(lev - round(lev)) < 1e-9);
                seen[(int)round(lev) + 4] = 1;
                holds++;
            } else {
                /* interior ramp samples move at V */
                if (fabs(fabs(v) - (A02 / 4.0) / (1.0 - 0.04)) < 1e-9)
                    ramps++;
            }
        }
        for (k = 0; k < 9; k++)
            assert_true(seen[k]); /* every level −A..A was held */
        assert_true(holds > n / 3 && ramps > n / 3);
    }
    free(t);
    free(x);
}

/* Same seed → identical; different seed → different; streams independent. */
static void test_seeds(void **state)
{
    lf_model *m = lugre();
    lf_synth_options o;
    lf_history *a, *b, *c, *d, *ta = NULL, *tc = NULL;
    size_t i, ndiff = 0;
    (void)state;
    lf_synth_default_options(&o);
    o.force_noise = 300.0;
    o.stroke_noise = 1e-6;
    o.seed = 42;
    a = make(m, &o, &ta);
    b = make(m, &o, NULL);
    for (i = 0; i < a->n; i++) {
        assert_true(a->f[i] == b->f[i]);
        assert_true(a->x[i] == b->x[i]);
    }
    o.seed = 43;
    c = make(m, &o, &tc);
    for (i = 0; i < a->n; i++) {
        ndiff += a->f[i] != c->f[i];
        assert_true(ta->x[i] == tc->x[i]); /* the thesis program does not use the seed */
    }
    assert_true(ndiff > a->n - 10);
    /* switching the stroke noise off leaves the force noise realisation alone */
    o.seed = 42;
    o.stroke_noise = 0.0;
    d = make(m, &o, NULL);
    for (i = 0; i < a->n; i++)
        assert_true(d->f[i] == a->f[i]);
    lf_history_free(a);
    lf_history_free(b);
    lf_history_free(c);
    lf_history_free(d);
    lf_history_free(ta);
    lf_history_free(tc);

    /* the random program's shape depends on the seed, reproducibly */
    {
        lf_history *r1, *r2, *r3, *t1 = NULL, *t2 = NULL, *t3 = NULL;
        lf_synth_default_options(&o);
        o.program = "random";
        o.seed = 5;
        r1 = make(m, &o, &t1);
        r2 = make(m, &o, &t2);
        o.seed = 6;
        r3 = make(m, &o, &t3);
        ndiff = 0;
        for (i = 0; i < r1->n; i++) {
            assert_true(t1->x[i] == t2->x[i]);
            ndiff += t1->x[i] != t3->x[i];
        }
        assert_true(ndiff > r1->n / 2);
        lf_history_free(r1);
        lf_history_free(r2);
        lf_history_free(r3);
        lf_history_free(t1);
        lf_history_free(t2);
        lf_history_free(t3);
    }
    lf_model_free(m);
}

/* The injected force noise has the requested std (±3 % on 10,001 samples),
 * zero mean, and no correlation between neighbours. */
static void test_force_noise_level(void **state)
{
    static const double levels[] = {300.0, 50.0, 2000.0};
    lf_model *m = lugre();
    size_t k;
    (void)state;
    for (k = 0; k < 3; k++) {
        lf_synth_options o;
        lf_history *h, *tr = NULL;
        double mean, sd, r1 = 0.0;
        size_t i;
        lf_synth_default_options(&o);
        o.force_noise = levels[k];
        o.seed = 1000 + (unsigned long)k;
        h = make(m, &o, &tr);
        assert_int_equal(h->n, 10001);
        diff_stats(h->f, tr->f, h->n, &mean, &sd);
        if (!tu_close_rel(sd, levels[k], 0.03))
            fail_msg("noise %g N: measured std %g N", levels[k], sd);
        assert_true(fabs(mean) < 4.0 * levels[k] / sqrt((double)h->n));
        for (i = 1; i < h->n; i++)
            r1 += (h->f[i] - tr->f[i]) * (h->f[i - 1] - tr->f[i - 1]);
        r1 /= (double)(h->n - 1) * sd * sd;
        assert_true(fabs(r1) < 0.05);
        /* the stroke is untouched without stroke noise/quantum */
        for (i = 0; i < h->n; i++)
            assert_true(h->x[i] == tr->x[i]);
        lf_history_free(h);
        lf_history_free(tr);
    }
    lf_model_free(m);
}

/* The quanta really quantise, and the stroke noise has its std. */
static void test_quantum(void **state)
{
    lf_model *m = lugre();
    lf_synth_options o;
    lf_history *h, *tr = NULL;
    const double q = 1e-4 * LF_INCH_M, fq = 10.0;
    double mean, sd;
    size_t i, zero_v = 0, distinct = 0;
    (void)state;
    lf_synth_default_options(&o);
    o.stroke_quantum = q;
    o.force_quantum = fq;
    h = make(m, &o, &tr);
    for (i = 0; i < h->n; i++) {
        double k = h->x[i] / q, kf = h->f[i] / fq;
        assert_true(fabs(k - round(k)) < 1e-6);
        assert_true(fabs(kf - round(kf)) < 1e-6);
        assert_true(fabs(h->x[i] - tr->x[i]) <= 0.5 * q * (1 + 1e-9));
        assert_true(fabs(h->f[i] - tr->f[i]) <= 0.5 * fq * (1 + 1e-9));
        assert_true(h->x_raw[i] == h->x[i]);
        if (i > 0 && h->v[i] == 0.0)
            zero_v++;
        if (i > 0 && h->x[i] != h->x[i - 1])
            distinct++;
    }
    /* rounding error of a moving signal: uniform, std q/√12 */
    diff_stats(h->x, tr->x, h->n, &mean, &sd);
    assert_true(tu_close_rel(sd, q / sqrt(12.0), 0.05));
    /* the velocity is re-differenced from the recorded stroke */
    for (i = 1; i < h->n; i++)
        assert_true(fabs(h->v[i] - (h->x[i] - h->x[i - 1]) * 200.0) < 1e-12);
    assert_true(zero_v > 0);
    assert_true(distinct > h->n / 2);
    lf_history_free(h);
    lf_history_free(tr);

    /* stroke noise: std as asked */
    lf_synth_default_options(&o);
    o.stroke_noise = 2e-6;
    o.seed = 9;
    h = make(m, &o, &tr);
    diff_stats(h->x, tr->x, h->n, &mean, &sd);
    assert_true(tu_close_rel(sd, 2e-6, 0.03));
    lf_history_free(h);
    lf_history_free(tr);
    lf_model_free(m);
}

/* With the replay truth ("zoh"): replaying the TRUE stroke at the TRUE
 * parameters with the linear model, the residual is exactly the injected
 * noise (the noisy run minus the noise-free run, same seed). */
static void test_replay_truth_residual_is_noise(void **state)
{
    lf_model *m = lugre();
    lf_synth_options o;
    lf_history *noisy, *clean, *tr = NULL, *tr0 = NULL;
    double *F;
    double mean, sd, ssr;
    lf_error err;
    size_t i, used;
    (void)state;
    lf_synth_default_options(&o);
    o.truth_model = LF_SYNTH_TRUTH_ZOH;
    clean = make(m, &o, &tr0);
    o.force_noise = 300.0;
    o.stroke_quantum = 1e-5 * LF_INCH_M;
    o.seed = 77;
    noisy = make(m, &o, &tr);
    F = malloc(tr->n * sizeof *F);
    assert_non_null(F);
    tr->between = LF_BETWEEN_LINEAR;
    assert_int_equal(lf_replay(m, P13, tr, F, NULL, &err), LF_OK);
    for (i = 0; i < tr->n; i++) {
        double injected = noisy->f[i] - clean->f[i];
        assert_true(F[i] == tr->f[i]);       /* the truth is the replay */
        assert_true(F[i] == clean->f[i]);    /* and the noise-free recording */
        assert_true(tr->x[i] == tr0->x[i]);  /* the true stroke does not see the noise */
        assert_true(fabs((noisy->f[i] - F[i]) - injected) <= 1e-9 * fabs(F[i]) + 1e-9);
    }
    diff_stats(noisy->f, F, tr->n, &mean, &sd);
    assert_true(tu_close_rel(sd, 300.0, 0.03));
    /* the same through the objective: SSR of the truth history against the
     * recorded force = n·(noise rms)² */
    {
        lf_history *cp = lf_history_copy(tr, &err);
        assert_non_null(cp);
        assert_int_equal(cp->between, LF_BETWEEN_LINEAR);
        memcpy(cp->f, noisy->f, cp->n * sizeof *cp->f);
        assert_int_equal(lf_replay_ssr(m, P13, cp, &ssr, &used, &err), LF_OK);
        assert_int_equal(used, cp->n);
        assert_true(tu_close_rel(sqrt(ssr / (double)used), sqrt(mean * mean + sd * sd), 1e-9));
        lf_history_free(cp);
    }
    free(F);
    lf_history_free(noisy);
    lf_history_free(clean);
    lf_history_free(tr);
    lf_history_free(tr0);
    lf_model_free(m);
}

/* Reversal amplitudes (|x| at the stroke's local extrema) of x[0..n-1]. */
static size_t reversals(const double *x, const double *t, size_t n, double *amp, double *when,
                        size_t cap)
{
    size_t i, k = 0;
    for (i = 1; i + 1 < n && k < cap; i++)
        if ((x[i] - x[i - 1]) * (x[i + 1] - x[i]) < 0.0) {
            amp[k] = fabs(x[i]);
            when[k] = t[i];
            k++;
        }
    return k;
}

/* "thesis": many reversals at many different amplitudes and irregular
 * intervals, unlike a sine. */
static void test_thesis_is_non_harmonic(void **state)
{
    lf_synth_options o;
    size_t n, k, i, j, bins_used = 0;
    double *t, *x, amp[400], when[400], lo = INFINITY, hi = 0.0;
    double gmean = 0.0, gsd = 0.0;
    int bins[10] = {0};
    lf_error err;
    (void)state;
    lf_synth_default_options(&o);
    n = lf_synth_sample_count(&o);
    t = malloc(n * sizeof *t);
    x = malloc(n * sizeof *x);
    assert_non_null(t);
    assert_non_null(x);
    assert_int_equal(lf_synth_stroke(&o, t, x, n, &err), LF_OK);
    assert_true(fabs(x[0]) < 1e-15 && fabs(x[n - 1]) < 1e-6 * A02); /* starts, ends at rest */
    k = reversals(x, t, n, amp, when, 400);
    assert_true(k >= 30 && k <= 120);
    for (i = 0; i < k; i++) {
        int b = (int)(10.0 * amp[i] / A02);
        if (b > 9)
            b = 9;
        bins[b]++;
        if (amp[i] > hi)
            hi = amp[i];
        if (amp[i] < lo)
            lo = amp[i];
    }
    for (j = 0; j < 10; j++)
        bins_used += bins[j] > 0;
    /* several distinct amplitudes: reversals in at least 7 of 10 amplitude
     * bands, from below 10 % to the full amplitude */
    if (bins_used < 7)
        fail_msg("reversal amplitudes fill only %zu of 10 bands", bins_used);
    assert_true(hi > 0.9 * A02 && lo < 0.1 * A02);
    /* irregular timing: the half-periods vary */
    for (i = 1; i < k; i++)
        gmean += when[i] - when[i - 1];
    gmean /= (double)(k - 1);
    for (i = 1; i < k; i++)
        gsd += (when[i] - when[i - 1] - gmean) * (when[i] - when[i - 1] - gmean);
    gsd = sqrt(gsd / (double)(k - 1));
    assert_true(gsd / gmean > 0.2);

    /* a sine, for contrast: one amplitude, one half-period */
    o.program = "sine";
    assert_int_equal(lf_synth_stroke(&o, t, x, n, &err), LF_OK);
    k = reversals(x, t, n, amp, when, 400);
    assert_true(k >= 45);
    for (i = 0; i < k; i++)
        assert_true(amp[i] > 0.999 * A02);
    free(t);
    free(x);
}

/* The default test reaches ~±13 kip: Fc + σ2·v while sliding, up to Fs at
 * breakaway; not beyond ~15 kip. */
static void test_force_range_13kip(void **state)
{
    lf_model *m = lugre();
    lf_synth_options o;
    lf_history *h, *tr = NULL;
    lf_synth_info info;
    lf_error err;
    const double kip = 1000.0 * LF_LBF_N;
    (void)state;
    lf_synth_default_options(&o);
    o.force_noise = 300.0;
    h = make(m, &o, &tr);
    assert_int_equal(lf_synth_info_compute(h, tr, &info, &err), LF_OK);
    assert_int_equal(info.n, 10001);
    assert_true(fabs(info.duration - 50.0) < 1e-9);
    assert_true(tu_close_rel(info.stroke_peak, A02, 1e-12));
    assert_true(info.force_max > 12.5 * kip && info.force_max < 15.0 * kip);
    assert_true(info.force_min < -12.5 * kip && info.force_min > -15.0 * kip);
    assert_true(info.velocity_peak > 0.3 * LF_INCH_M && info.velocity_peak < 1.0 * LF_INCH_M);
    assert_true(tu_close_rel(info.force_noise_rms, 300.0, 0.03));
    assert_true(info.stroke_noise_rms == 0.0);
    lf_history_free(h);
    lf_history_free(tr);
    lf_model_free(m);
}

static void test_bad_options(void **state)
{
    lf_model *m = lugre();
    lf_synth_options o;
    lf_history *tr = (lf_history *)1;
    lf_error err;
    double bad[LF_P_NBASE];
    (void)state;

    lf_synth_default_options(&o);
    o.program = "square";
    assert_null(lf_synth_make(m, P13, &o, &tr, &err));
    assert_null(tr);
    assert_int_equal(err.status, LF_EUSAGE);
    assert_non_null(strstr(err.msg, "thesis"));

    lf_synth_default_options(&o);
    o.program = "sine";
    o.frequency = 120.0; /* above Nyquist at 200 Hz */
    assert_int_equal(lf_synth_options_check(&o, 1, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "Nyquist"));

    lf_synth_default_options(&o);
    o.force_noise = -1.0;
    assert_int_equal(lf_synth_options_check(&o, 1, &err), LF_EUSAGE);
    lf_synth_default_options(&o);
    o.stroke_quantum = NAN;
    assert_int_equal(lf_synth_options_check(&o, 0, &err), LF_EUSAGE);
    lf_synth_default_options(&o);
    o.duration = 0.0;
    assert_int_equal(lf_synth_options_check(&o, 1, &err), LF_EUSAGE);
    assert_int_equal(lf_synth_sample_count(&o), 0);
    assert_int_equal(lf_synth_options_check(&o, 0, &err), LF_OK); /* shape not checked */
    lf_synth_default_options(&o);
    o.amplitude = -0.1;
    assert_int_equal(lf_synth_options_check(&o, 1, &err), LF_EUSAGE);
    lf_synth_default_options(&o);
    o.program = "random";
    o.f0 = 1.0;
    o.f1 = 0.5;
    assert_int_equal(lf_synth_options_check(&o, 1, &err), LF_EUSAGE);

    /* invalid parameters: LF_EDATA from the model check */
    memcpy(bad, P13, sizeof bad);
    bad[LF_P_FC] = -1.0;
    lf_synth_default_options(&o);
    assert_null(lf_synth_make(m, bad, &o, NULL, &err));
    assert_int_equal(err.status, LF_EDATA);
    /* NULL options = defaults */
    {
        lf_history *h = lf_synth_make(m, P13, NULL, NULL, &err);
        assert_non_null(h);
        assert_int_equal(h->n, 10001);
        lf_history_free(h);
    }
    lf_model_free(m);
}

/* A user's stroke: its times and stroke are the truth; noise as asked. */
static void test_from_stroke(void **state)
{
    lf_model *m = lugre();
    lf_synth_options o;
    lf_history *s, *h, *tr = NULL;
    lf_error err;
    double mean, sd, *F;
    size_t i, n = 3001;
    (void)state;
    s = lf_history_alloc(n, 0, &err);
    assert_non_null(s);
    for (i = 0; i < n; i++) {
        /* irregular sampling, a two-tone stroke */
        s->t[i] = 0.01 * (double)i + 0.002 * sin(0.3 * (double)i);
        s->x[i] = s->x_raw[i] =
            0.003 * sin(2.0 * s->t[i]) + 0.001 * sin(5.1 * s->t[i] + 0.4);
    }
    assert_int_equal(lf_history_difference(s, &err), LF_OK);
    lf_synth_default_options(&o);
    o.program = "no-such-program"; /* ignored with a user stroke */
    o.duration = -1.0;             /* ignored too */
    o.force_noise = 150.0;
    o.seed = 3;
    /* the replay truth: exactly the replay of the stroke */
    o.truth_model = LF_SYNTH_TRUTH_ZOH;
    h = lf_synth_from_stroke(m, P13, s, &o, &tr, &err);
    if (!h)
        fail_msg("lf_synth_from_stroke: %s", err.msg);
    assert_int_equal(h->n, n);
    F = malloc(n * sizeof *F);
    assert_non_null(F);
    s->between = LF_BETWEEN_LINEAR;
    assert_int_equal(lf_replay(m, P13, s, F, NULL, &err), LF_OK);
    for (i = 0; i < n; i++) {
        assert_true(h->t[i] == s->t[i] && tr->t[i] == s->t[i]);
        assert_true(tr->x[i] == s->x[i] && h->x[i] == s->x[i]);
        assert_true(tr->f[i] == F[i]);
    }
    diff_stats(h->f, F, n, &mean, &sd);
    assert_true(tu_close_rel(sd, 150.0, 0.06)); /* 3001 samples: ±1.3 % per σ */
    lf_history_free(h);
    lf_history_free(tr);
    /* the continuous truth on the spline through the stroke: the smooth
     * replay of the samples is within a fraction of a newton of it */
    o.truth_model = LF_SYNTH_TRUTH_CONTINUOUS;
    h = lf_synth_from_stroke(m, P13, s, &o, &tr, &err);
    if (!h)
        fail_msg("lf_synth_from_stroke: %s", err.msg);
    s->between = LF_BETWEEN_SMOOTH;
    assert_int_equal(lf_replay(m, P13, s, F, NULL, &err), LF_OK);
    diff_stats(tr->f, F, n, &mean, &sd);
    print_message("  --stroke, continuous truth: smooth replay - truth: mean %.3g N, sd %.3g N\n",
                  mean, sd);
    assert_true(sqrt(mean * mean + sd * sd) < 3.0);
    lf_history_free(h);
    lf_history_free(tr);

    /* too short */
    s->n = 1;
    assert_null(lf_synth_from_stroke(m, P13, s, &o, NULL, &err));
    assert_int_equal(err.status, LF_EDATA);
    s->n = n;
    /* noise options are still checked */
    o.force_noise = -5.0;
    assert_null(lf_synth_from_stroke(m, P13, s, &o, NULL, &err));
    assert_int_equal(err.status, LF_EUSAGE);
    free(F);
    lf_history_free(s);
    lf_model_free(m);
}

/* The truth file is a valid parameter file with the true values and a
 * "synth" block. */
static void test_truth_dump(void **state)
{
    lf_model *m = lugre();
    lf_paramset *ps, *back;
    lf_synth_options o;
    lf_history *h, *tr = NULL;
    lf_synth_info info;
    lf_error err;
    char *text;
    size_t i;
    (void)state;
    ps = lf_paramset_alloc(m, &err);
    assert_non_null(ps);
    memcpy(ps->value, P13, sizeof P13);
    lf_synth_default_options(&o);
    o.force_noise = 300.0;
    o.seed = 11;
    h = make(m, &o, &tr);
    assert_int_equal(lf_synth_info_compute(h, tr, &info, &err), LF_OK);
    text = lf_synth_truth_dump(ps, &o, NULL, &info, "lugrefit synth --seed 11", &err);
    assert_non_null(text);
    assert_true(text[strlen(text) - 1] == '\n');
    assert_non_null(strstr(text, "\"format\": \"lugrefit-params/1\""));
    assert_non_null(strstr(text, "\"synth\""));
    assert_non_null(strstr(text, "\"program\": \"thesis\""));
    assert_non_null(strstr(text, "\"seed\": 11"));
    assert_non_null(strstr(text, "\"samples\": 10001"));
    assert_non_null(strstr(text, "\"force_noise_rms\""));
    assert_non_null(strstr(text, "lugrefit synth --seed 11"));
    back = lf_paramset_parse(text, "truth", &err);
    if (!back)
        fail_msg("truth file does not parse: %s", err.msg);
    for (i = 0; i < LF_P_NBASE; i++)
        assert_true(back->value[i] == P13[i]); /* exact round trip */
    /* a rewrite keeps the synth block (unknown keys survive) */
    {
        char *again = lf_paramset_dump(back, &err);
        assert_non_null(again);
        assert_non_null(strstr(again, "\"synth\""));
        free(again);
    }
    free(text);
    lf_paramset_free(back);
    lf_paramset_free(ps);
    lf_history_free(h);
    lf_history_free(tr);
    lf_model_free(m);
}

/* The shipped default data set is what its documented command makes: read
 * it, regenerate it in memory, compare within the print rounding. */
static void test_shipped_dataset(void **state)
{
    char csv[4096], par[4096];
    lf_history *d, *h, *tr = NULL;
    lf_paramset *ps;
    lf_model *m = lugre();
    lf_synth_options o;
    lf_error err;
    size_t i;
    double dx = 0.0, dfmax = 0.0;
    FILE *fp;
    (void)state;
    snprintf(csv, sizeof csv, "%s/datasets/friction-13kip.csv", tu_srcdir());
    snprintf(par, sizeof par, "%s/datasets/friction-13kip.params.json", tu_srcdir());
    fp = fopen(csv, "r");
    if (!fp) {
        lf_model_free(m);
        skip();
    }
    fclose(fp);
    d = lf_csv_read(csv, NULL, &err);
    if (!d)
        fail_msg("%s", err.msg);
    ps = lf_paramset_read(par, &err);
    if (!ps)
        fail_msg("%s", err.msg);
    for (i = 0; i < LF_P_NBASE; i++)
        assert_true(tu_close_rel(ps->value[i], P13[i], 1e-12));
    /* the options of datasets/make-datasets.sh */
    lf_synth_default_options(&o);
    o.force_noise = 300.0;
    o.stroke_quantum = 1e-5 * LF_INCH_M;
    o.seed = 1;
    h = make(m, &o, &tr);
    assert_int_equal(d->n, 10001);
    assert_int_equal(h->n, d->n);
    for (i = 0; i < d->n; i++) {
        assert_true(fabs(d->t[i] - h->t[i]) < 1e-9);
        if (fabs(d->x_raw[i] - h->x_raw[i]) > dx)
            dx = fabs(d->x_raw[i] - h->x_raw[i]);
        if (fabs(d->f[i] - h->f[i]) > dfmax)
            dfmax = fabs(d->f[i] - h->f[i]);
    }
    assert_true(dx < 1e-12);                          /* quantised: exact multiples */
    assert_true(dfmax <= 0.5e-6 * 1000.0 * LF_LBF_N * 1.001); /* %.6f kip */
    lf_history_free(d);
    lf_history_free(h);
    lf_history_free(tr);
    lf_paramset_free(ps);
    lf_model_free(m);
}


/* ---- the continuous-stroke truth ------------------------------------------ */

static double rms_of_diff(const double *a, const double *b, size_t n)
{
    double s = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        s += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(s / (double)n);
}

static void test_continuous_truth_is_converged(void **state)
{
    /* The default solve's own check (16x the tolerance, twice the step)
     * agrees within 0.1 N; a solve at 1/100 of the tolerance agrees with
     * the default within a hundredth of that; both at σ0 up to 1e10 N/m. */
    static const double s0s[2] = {1.5762e9, 1e10};
    lf_model *m = lugre();
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        lf_synth_options o;
        lf_synth_truth_report r1, r2;
        lf_history *h1, *h2, *t1 = NULL, *t2 = NULL;
        double p[LF_P_NBASE], d;
        lf_error err;
        memcpy(p, P13, sizeof p);
        p[LF_P_SIGMA0] = s0s[k];
        p[LF_P_SIGMA1] = 2e6;
        lf_synth_default_options(&o);
        o.duration = 20.0;
        h1 = lf_synth_make_ex(m, p, &o, &t1, &r1, &err);
        if (!h1)
            fail_msg("%s", err.msg);
        o.truth_tol = 1e-12;
        h2 = lf_synth_make_ex(m, p, &o, &t2, &r2, &err);
        if (!h2)
            fail_msg("%s", err.msg);
        d = 0.0;
        for (size_t i = 0; i < t1->n; i++)
            d = fmax(d, fabs(t1->f[i] - t2->f[i]));
        print_message("  sigma0 %.3g: check solve within %.3g N (%zu steps); at 1e-12: within "
                      "%.3g N\n",
                      p[0], r1.check_diff, r1.steps, d);
        assert_int_equal(r1.model, LF_SYNTH_TRUTH_CONTINUOUS);
        assert_true(r1.check_diff < 0.1);
        assert_true(d < 0.1 * r1.check_diff + 1e-3);
        lf_history_free(h1);
        lf_history_free(h2);
        lf_history_free(t1);
        lf_history_free(t2);
    }
    lf_model_free(m);
}

static void test_continuous_truth_closed_forms(void **state)
{
    /* a ramp at constant speed from rest: the spline through it is the
     * ramp, the force settles at the steady sliding force g(V) + σ2·V; a
     * creep of 0.1 nm in 1 s stays in presliding: dF/dx = σ0 */
    lf_model *m = lugre();
    lf_synth_options o;
    size_t n = 2001, i;
    lf_history *s = lf_history_alloc(n, 0, NULL), *h, *tr = NULL;
    lf_error err;
    const double V = 0.004;
    double want;
    (void)state;
    assert_non_null(s);
    lf_synth_default_options(&o);
    for (i = 0; i < n; i++) {
        s->t[i] = 0.001 * (double)i;
        s->x[i] = s->x_raw[i] = V * s->t[i];
    }
    assert_int_equal(lf_history_difference(s, &err), LF_OK);
    h = lf_synth_from_stroke(m, P13, s, &o, &tr, &err);
    assert_non_null(h);
    want = lf_lugre_g(P13, V) + P13[LF_P_SIGMA2] * V;
    print_message("  ramp: F(end) = %.9g N, closed form %.9g N\n", tr->f[n - 1], want);
    assert_true(tu_close_rel(tr->f[n - 1], want, 1e-8));
    lf_history_free(h);
    lf_history_free(tr);
    for (i = 0; i < n; i++)
        s->x[i] = s->x_raw[i] = 1e-10 * s->t[i] * 0.5;
    assert_int_equal(lf_history_difference(s, &err), LF_OK);
    h = lf_synth_from_stroke(m, P13, s, &o, &tr, &err);
    assert_non_null(h);
    {
        double slope = (tr->f[n - 1] - tr->f[n / 2]) / (s->x[n - 1] - s->x[n / 2]);
        assert_true(tu_close_rel(slope, P13[LF_P_SIGMA0], 1e-4));
    }
    lf_history_free(h);
    lf_history_free(tr);
    lf_history_free(s);
    lf_model_free(m);
}

static void test_replay_of_the_continuous_truth(void **state)
{
    /* The acceptance of the between-sample issue: the replay at the true
     * parameters of a continuous-stroke test differs from the noise-free
     * true force by at most 5 % of the noise (15 N for 300 N); measured
     * for the smooth model on every program, soft to stiff σ0, σ1 from 2e3
     * to 2e6; the linear model is shown beside it. */
    static const char *const progs[4] = {"thesis", "random", "chirp", "steps"};
    static const double s0s[3] = {1.6e8, 1.5762e9, 1e10}, s1s[2] = {2e3, 2e6};
    lf_model *m = lugre();
    double worst = 0.0, worst_lin = INFINITY;
    int a, b, c;
    (void)state;
    for (a = 0; a < 4; a++)
        for (b = 0; b < 3; b++)
            for (c = 0; c < 2; c++) {
                lf_synth_options o;
                lf_history *h, *tr = NULL;
                double p[LF_P_NBASE], *F, es, el;
                lf_error err;
                memcpy(p, P13, sizeof p);
                p[LF_P_SIGMA0] = s0s[b];
                p[LF_P_SIGMA1] = s1s[c];
                lf_synth_default_options(&o);
                o.program = progs[a];
                o.duration = 30.0;
                if (a == 1) {
                    o.f0 = 0.1;
                    o.f1 = 0.8;
                }
                h = lf_synth_make(m, p, &o, &tr, &err);
                assert_non_null(h);
                F = malloc(tr->n * sizeof *F);
                assert_non_null(F);
                tr->between = LF_BETWEEN_SMOOTH;
                assert_int_equal(lf_replay(m, p, tr, F, NULL, &err), LF_OK);
                es = rms_of_diff(F, tr->f, tr->n);
                tr->between = LF_BETWEEN_LINEAR;
                assert_int_equal(lf_replay(m, p, tr, F, NULL, &err), LF_OK);
                el = rms_of_diff(F, tr->f, tr->n);
                worst = fmax(worst, es);
                worst_lin = fmin(worst_lin, el);
                if (c == 1)
                    print_message("  %-6s sigma0 %.2g sigma1 %.0e: smooth %.3g N rms, linear "
                                  "%.3g N\n",
                                  progs[a], p[0], p[1], es, el);
                free(F);
                lf_history_free(h);
                lf_history_free(tr);
            }
    print_message("  the smooth replay at the truth: worst rms %.3g N (5 %% of 300 N = 15 N); "
                  "the linear: at best %.3g N\n",
                  worst, worst_lin);
    assert_true(worst <= 0.05 * 300.0 * 0.5); /* half the acceptance bound */
    lf_model_free(m);
}

static void test_continuous_truth_with_effects(void **state)
{
    /* Every catalogue effect at its typical value in the continuous truth
     * (thermal heat and lagged velocity as ODE states, the backlash slack
     * and contact instants located, the sensor delay sampled at t − d), on
     * the thesis program at 200 Hz: the smooth replay at the true
     * parameters reproduces it within a few newtons — far below both the
     * effect itself and the usual noise. */
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *base = lugre();
    size_t k;
    double worst = 0.0;
    (void)state;
    assert_non_null(reg);
    for (k = 0; k < lf_registry_count(reg); k++) {
        const lf_effect_type *e = lf_registry_get(reg, k);
        lf_model *m = lf_model_extend(base, e, NULL);
        lf_synth_options o;
        lf_synth_truth_report rep;
        lf_history *h, *tr = NULL, *tr0 = NULL, *h0;
        double p[LF_MODEL_MAX_PARAMS], *F, es, eff;
        lf_error err;
        size_t j;
        assert_non_null(m);
        memcpy(p, P13, sizeof P13);
        for (j = LF_P_NBASE; j < m->np; j++)
            p[j] = m->param[j].typical;
        lf_synth_default_options(&o);
        o.duration = 30.0;
        h = lf_synth_make_ex(m, p, &o, &tr, &rep, &err);
        if (!h)
            fail_msg("%s: %s", e->name, err.msg);
        h0 = lf_synth_make(base, P13, &o, &tr0, &err);
        assert_non_null(h0);
        F = malloc(tr->n * sizeof *F);
        assert_non_null(F);
        assert_int_equal(lf_replay(m, p, tr, F, NULL, &err), LF_OK);
        es = rms_of_diff(F, tr->f, tr->n);
        eff = rms_of_diff(tr->f, tr0->f, tr->n);
        print_message("  %-17s effect %8.4g N rms; smooth replay - truth %.3g N rms "
                      "(check %.2g N, %zu events)\n",
                      e->name, eff, es, rep.check_diff, rep.events);
        worst = fmax(worst, es);
        assert_true(es < 10.0);
        assert_true(es < 0.05 * eff + 2.0);
        if (strcmp(e->name, "backlash") == 0)
            assert_true(rep.events > 40); /* slack and contact at every reversal */
        free(F);
        lf_history_free(h);
        lf_history_free(tr);
        lf_history_free(h0);
        lf_history_free(tr0);
        lf_model_free(m);
    }
    print_message("  worst %.3g N rms\n", worst);
    /* a clearance far smaller than the displacement of one sample (4 um):
     * it goes slack and makes contact again inside one interval, which the
     * replay steps again from the slack instant */
    {
        lf_model *m = lf_model_alloc_with(reg, "lugre+backlash", NULL);
        lf_synth_options o;
        lf_history *h, *tr = NULL;
        double p[LF_P_NBASE + 1], *F, es;
        memcpy(p, P13, sizeof P13);
        p[LF_P_NBASE] = 4e-6;
        lf_synth_default_options(&o);
        o.duration = 30.0;
        h = lf_synth_make(m, p, &o, &tr, NULL);
        assert_non_null(h);
        F = malloc(tr->n * sizeof *F);
        assert_non_null(F);
        assert_int_equal(lf_replay(m, p, tr, F, NULL, NULL), LF_OK);
        es = rms_of_diff(F, tr->f, tr->n);
        print_message("  backlash, gap 4 um: smooth replay - truth %.3g N rms\n", es);
        assert_true(es < 10.0);
        free(F);
        lf_history_free(h);
        lf_history_free(tr);
        lf_model_free(m);
    }
    lf_model_free(base);
    lf_registry_free(reg);
}

/* A stateful plugin effect without a continuous form is refused, with the
 * way out named. */
static void st_update(const double *p, double *st, const lf_step_input *in,
                      const lf_step_output *out)
{
    (void)p;
    (void)in;
    st[0] += fabs(out->power);
}
static const lf_param_info st_params[] = {
    {"st_k", "1", 0.0, 1.0, 0.0, 0.1, 0, "a test parameter"}};
static const lf_effect_type T_STATEFUL = {
    LF_EFFECT_ABI, "test-stateful", "a state without rates", "", "", 1, st_params, 1,
    NULL, NULL, NULL, NULL, NULL, NULL, st_update, NULL, NULL, NULL};

static void test_continuous_truth_refuses_what_it_cannot_integrate(void **state)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *base = lugre(), *m;
    lf_synth_options o;
    lf_error err;
    double p[LF_P_NBASE + 1];
    (void)state;
    assert_int_equal(lf_registry_add(reg, &T_STATEFUL, &err), LF_OK);
    m = lf_model_extend(base, &T_STATEFUL, &err);
    assert_non_null(m);
    memcpy(p, P13, sizeof P13);
    p[LF_P_NBASE] = 0.1;
    lf_synth_default_options(&o);
    o.duration = 2.0;
    assert_null(lf_synth_make(m, p, &o, NULL, &err));
    assert_int_equal(err.status, LF_EUSAGE);
    assert_non_null(strstr(err.msg, "test-stateful"));
    assert_non_null(strstr(err.msg, "zoh"));
    o.truth_model = LF_SYNTH_TRUTH_ZOH;
    {
        lf_history *h = lf_synth_make(m, p, &o, NULL, &err);
        assert_non_null(h);
        lf_history_free(h);
    }
    lf_model_free(m);
    lf_model_free(base);
    lf_registry_free(reg);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults),
        cmocka_unit_test(test_programs_shape),
        cmocka_unit_test(test_sine_chirp_steps_values),
        cmocka_unit_test(test_seeds),
        cmocka_unit_test(test_force_noise_level),
        cmocka_unit_test(test_quantum),
        cmocka_unit_test(test_replay_truth_residual_is_noise),
        cmocka_unit_test(test_thesis_is_non_harmonic),
        cmocka_unit_test(test_force_range_13kip),
        cmocka_unit_test(test_bad_options),
        cmocka_unit_test(test_from_stroke),
        cmocka_unit_test(test_truth_dump),
        cmocka_unit_test(test_shipped_dataset),
        cmocka_unit_test(test_continuous_truth_is_converged),
        cmocka_unit_test(test_continuous_truth_closed_forms),
        cmocka_unit_test(test_replay_of_the_continuous_truth),
        cmocka_unit_test(test_continuous_truth_with_effects),
        cmocka_unit_test(test_continuous_truth_refuses_what_it_cannot_integrate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
