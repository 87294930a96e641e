/* History: selection, measured velocity, zero-phase smoothing, stroke
 * quality, and the quantised-stroke acceptance check for --smooth auto. */
#include "testutil.h"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "lugrefit/csv.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/replay.h"

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

static lf_history *ramp(size_t n)
{
    lf_history *h = lf_history_alloc(n, 1, NULL);
    size_t i;
    for (i = 0; i < n; i++) {
        h->t[i] = 0.01 * (double)i;
        h->x[i] = h->x_raw[i] = 0.001 * (double)i;
        h->f[i] = (double)i;
    }
    lf_history_difference(h, NULL);
    return h;
}

static void test_window_and_max_stroke(void **state)
{
    lf_history *h = ramp(101);
    lf_error err;
    (void)state;
    assert_int_equal(lf_history_window(h, 0.2, 0.5, NULL), LF_OK);
    assert_int_equal(h->n, 31);
    assert_true(h->t[0] == 0.2 && h->f[0] == 20.0);
    assert_true(h->v[0] == 0.0 && fabs(h->v[1] - 0.1) < 1e-12);
    assert_int_equal(lf_history_window(h, 10, 20, &err), LF_EDATA);
    assert_int_equal(lf_history_max_stroke(h, 0.03, NULL), LF_OK);
    assert_int_equal(lf_history_count(h), 10);
    assert_int_equal(h->n, 31); /* the model is still stepped through all */
    assert_int_equal(lf_history_max_stroke(h, 1e-9, &err), LF_EDATA);
    lf_history_free(h);
}

/* The slopes with the checkpointed scratch (issue 13) are the bits of the
 * textbook Thomas solve with an n-long scratch array (written here from
 * the system in history.c), over many blocks and irregular steps; a lean
 * history (no v: chords computed) gives the same bits; lf_history_adopt
 * shares x and x_raw until lf_history_smooth parts them. */
static void test_slopes_checkpointed_and_lean(void **state)
{
    const size_t n = 20011; /* five blocks of 4096 and a tail */
    lf_history *h = lf_history_alloc(n, 1, NULL), *g;
    double *cp = malloc(n * sizeof *cp), *u = malloc(n * sizeof *u), *t, *x, *f;
    size_t i;
    (void)state;
    assert_non_null(h);
    for (i = 0; i < n; i++) {
        h->t[i] = 1e-3 * (double)i + 2e-4 * sin(0.37 * (double)i) * 1e-3;
        h->x[i] = h->x_raw[i] = 0.005 * sin(2.0 * M_PI * 0.41 * h->t[i]) + 1e-6 * cos((double)i);
    }
    assert_int_equal(lf_history_difference(h, NULL), LF_OK);
    {
        const double *T = h->t, *V = h->v;
        double h0 = T[1] - T[0], h1 = T[2] - T[1];
        cp[0] = (h0 + h1) / h1;
        u[0] = ((h0 + 2.0 * (h0 + h1)) * h1 * V[1] + h0 * h0 * V[2]) / (h0 + h1) / h1;
        for (i = 1; i < n; i++) {
            double a, b, c, r, den;
            if (i + 1 < n) {
                double hl = T[i] - T[i - 1], hr = T[i + 1] - T[i];
                a = hr, b = 2.0 * (hl + hr), c = hl, r = 3.0 * (hr * V[i] + hl * V[i + 1]);
            } else {
                double hl = T[i - 1] - T[i - 2], hr = T[i] - T[i - 1];
                a = hl + hr, b = hl, c = 0.0;
                r = (hr * hr * V[i - 1] + (2.0 * (hl + hr) + hr) * hl * V[i]) / (hl + hr);
            }
            den = b - a * cp[i - 1];
            cp[i] = c / den;
            u[i] = (r - a * u[i - 1]) / den;
        }
        for (i = n - 1; i-- > 0;)
            u[i] -= cp[i] * u[i + 1];
    }
    for (i = 0; i < n; i++)
        if (memcmp(&u[i], &h->u[i], sizeof u[i]) != 0)
            fail_msg("slope %zu: %.17g against the textbook %.17g", i, h->u[i], u[i]);
    /* the same samples as a lean history built by adoption */
    t = malloc(n * sizeof *t), x = malloc(n * sizeof *x), f = malloc(n * sizeof *f);
    memcpy(t, h->t, n * sizeof *t);
    memcpy(x, h->x, n * sizeof *x);
    memset(f, 0, n * sizeof *f);
    g = lf_history_adopt(n, t, x, f, NULL);
    assert_non_null(g);
    assert_ptr_equal(g->x, g->x_raw);
    free(g->v);
    g->v = NULL;
    assert_int_equal(lf_history_difference(g, NULL), LF_OK);
    assert_memory_equal(g->u, h->u, n * sizeof *u);
    for (i = 0; i < n; i++)
        assert_memory_equal(&h->v[i], &(double){lf_history_chord(g, i)}, sizeof(double));
    /* smoothing gives x its own array; the raw stroke stays */
    assert_int_equal(lf_history_smooth(g, 0.01, NULL), LF_OK);
    assert_ptr_not_equal(g->x, g->x_raw);
    assert_memory_equal(g->x_raw, h->x_raw, n * sizeof(double));
    assert_int_equal(lf_history_smooth(g, 0.0, NULL), LF_OK);
    assert_memory_equal(g->x, h->x_raw, n * sizeof(double));
    lf_history_free(g);
    lf_history_free(h);
    free(cp);
    free(u);
}

static void test_time_must_increase(void **state)
{
    lf_history *h = ramp(10);
    lf_error err;
    (void)state;
    h->t[5] = h->t[4];
    assert_int_equal(lf_history_difference(h, &err), LF_EDATA);
    assert_non_null(strstr(err.msg, "sample 6"));
    lf_history_free(h);
}

static void test_measured_velocity(void **state)
{
    lf_history *h = ramp(10);
    size_t i;
    (void)state;
    assert_int_equal(lf_history_use_measured_velocity(h, NULL), LF_EDATA);
    h->v_meas = malloc(10 * sizeof(double));
    for (i = 0; i < 10; i++)
        h->v_meas[i] = (double)i;
    assert_int_equal(lf_history_use_measured_velocity(h, NULL), LF_OK);
    assert_true(h->v[3] == 2.5 && h->v[0] == 0.0);
    lf_history_free(h);
}

static void test_smoothing_is_zero_phase_and_keeps_quadratics(void **state)
{
    size_t n = 2001, i;
    lf_history *h = lf_history_alloc(n, 0, NULL);
    double emax = 0;
    (void)state;
    /* irregular sampling, quadratic stroke: reproduced exactly */
    for (i = 0; i < n; i++) {
        h->t[i] = 0.005 * (double)i + 0.001 * sin((double)i);
        h->x_raw[i] = 1e-3 + 2e-3 * h->t[i] - 3e-4 * h->t[i] * h->t[i];
    }
    assert_int_equal(lf_history_smooth(h, 0.1, NULL), LF_OK);
    for (i = 0; i < n; i++)
        emax = fmax(emax, fabs(h->x[i] - h->x_raw[i]));
    assert_true(emax < 1e-15);
    /* a sine keeps its phase: the smoothed zero crossings stay put */
    for (i = 0; i < n; i++) {
        h->t[i] = 0.005 * (double)i;
        h->x_raw[i] = sin(2 * M_PI * 0.5 * h->t[i]);
    }
    assert_int_equal(lf_history_smooth(h, 0.1, NULL), LF_OK);
    /* zero crossing at t = 1 s (sample 200) */
    assert_true(fabs(h->x[200]) < 1e-12);
    assert_true(fabs(h->x[400]) < 1e-12);
    assert_true(h->smooth_width == 0.1);
    assert_int_equal(lf_history_smooth(h, 0.0, NULL), LF_OK);
    assert_true(h->x[123] == h->x_raw[123]);
    lf_history_free(h);
}

/* The thesis-like non-harmonic ±0.2 in stroke at 200 Hz, force at the
 * truth plus 300 N of noise, stroke recorded with an LVDT step q [in] and
 * white noise xn [in]. */
static lf_history *quantised_test(unsigned long seed, double q_in, double xn_in)
{
    const double rate = 200.0, q = q_in * 0.0254, noise = 300.0;
    size_t n = (size_t)(50 * rate) + 1, i;
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = lf_history_alloc(n, 1, NULL);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    double *F = malloc(n * sizeof *F), ph = 0.7 * (double)seed;
    gsl_rng_set(r, seed);
    for (i = 0; i < n; i++) {
        double t = (double)i / rate;
        h->t[i] = t;
        h->x[i] = 0.00508 *
                  (0.5 * sin(2 * M_PI * 0.23 * t + ph) + 0.3 * sin(2 * M_PI * 0.61 * t + 1 + ph) +
                   0.2 * sin(2 * M_PI * 0.97 * t + 2)) *
                  (0.6 + 0.4 * sin(2 * M_PI * t / 50));
    }
    lf_history_difference(h, NULL);
    lf_replay(m, P13, h, F, NULL, NULL);
    for (i = 0; i < n; i++) {
        double x = h->x[i] + (xn_in > 0 ? gsl_ran_gaussian(r, xn_in * 0.0254) : 0.0);
        h->f[i] = F[i] + gsl_ran_gaussian(r, noise);
        h->x[i] = h->x_raw[i] = q > 0 ? q * round(x / q) : x;
    }
    lf_history_difference(h, NULL);
    free(F);
    gsl_rng_free(r);
    lf_model_free(m);
    return h;
}

static double rms_at_truth(const lf_history *h)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    double ssr;
    assert_int_equal(lf_replay_ssr(m, P13, h, &ssr, NULL, NULL), LF_OK);
    lf_model_free(m);
    return sqrt(ssr / (double)h->n);
}

static void test_stroke_quality_finds_quantum_and_noise(void **state)
{
    lf_stroke_quality q;
    lf_history *h = quantised_test(3, 1e-4, 0.0);
    (void)state;
    assert_int_equal(lf_history_stroke_quality(h, &q, NULL), LF_OK);
    assert_true(tu_close_rel(q.quantum, 1e-4 * 0.0254, 1e-6));
    assert_true(q.noise < 0.1 * q.quantum);
    assert_true(fabs(q.dt - 0.005) < 1e-12);
    assert_true(q.width > 0.02 && q.width < 0.15);
    lf_history_free(h);
    h = quantised_test(4, 0.0, 2e-4);
    assert_int_equal(lf_history_stroke_quality(h, &q, NULL), LF_OK);
    assert_true(q.quantum == 0.0);
    assert_true(tu_close_rel(q.noise, 2e-4 * 0.0254, 0.05));
    lf_history_free(h);
    h = quantised_test(5, 0.0, 0.0);
    assert_int_equal(lf_history_stroke_quality(h, &q, NULL), LF_OK);
    assert_true(q.width == 0.0); /* a clean record is left alone */
    lf_history_free(h);
}

static void test_quantum_of_a_symmetric_sine(void **state)
{
    /* sampled symmetrically, a sine never moves by a single step at its
     * peaks: the smallest change is 2q, and q must still be found */
    const double q = 1e-5 * 0.0254;
    size_t n = 4001, i;
    lf_history *h = lf_history_alloc(n, 0, NULL);
    lf_stroke_quality sq;
    (void)state;
    for (i = 0; i < n; i++) {
        h->t[i] = 0.005 * (double)i;
        h->x_raw[i] = q * round(0.00508 * sin(2 * M_PI * 0.5 * h->t[i]) / q);
    }
    assert_int_equal(lf_history_stroke_quality(h, &sq, NULL), LF_OK);
    assert_true(tu_close_rel(sq.quantum, q, 1e-6));
    lf_history_free(h);
}

static void test_quantum_of_the_real_brfd_record(void **state)
{
    /* measured: an LVDT step of about 5.9e-5 in (PROVENANCE.md), slightly
     * non-uniform across the range */
    const char *path =
        tu_shared_dataset("real/brfd-friction-damper/dataset-3_1Hz30lbtension1amplitude.csv");
    lf_history *h;
    lf_stroke_quality sq;
    (void)state;
    if (!path)
        skip();
    h = lf_csv_read(path, NULL, NULL);
    assert_non_null(h);
    assert_int_equal(lf_history_stroke_quality(h, &sq, NULL), LF_OK);
    print_message("  BRFD stroke step %.4g in, noise %.3g in\n", sq.quantum / 0.0254,
                  sq.noise / 0.0254);
    assert_true(tu_close_rel(sq.quantum, 5.9e-5 * 0.0254, 0.02));
    lf_history_free(h);
}

static void test_smooth_auto_on_quantised_stroke(void **state)
{
    /* Acceptance: with the stroke quantised to 1e-4 in, replay at the true
     * parameters after --smooth auto is within 25 % of the injected force
     * noise; naive differencing is much worse. */
    unsigned long seed;
    (void)state;
    for (seed = 1; seed <= 5; seed++) {
        lf_history *h = quantised_test(seed, 1e-4, 0.0);
        lf_stroke_quality q;
        double naive = rms_at_truth(h), smoothed;
        assert_int_equal(lf_history_stroke_quality(h, &q, NULL), LF_OK);
        assert_int_equal(lf_history_smooth(h, q.width, NULL), LF_OK);
        smoothed = rms_at_truth(h);
        print_message("  seed %lu: naive %.3f x noise, --smooth auto (%.3f s) %.3f x noise\n",
                      seed, naive / 300.0, q.width, smoothed / 300.0);
        assert_true(smoothed < 1.25 * 300.0);
        assert_true(naive > 2.0 * 300.0);
        lf_history_free(h);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_window_and_max_stroke),
        cmocka_unit_test(test_time_must_increase),
        cmocka_unit_test(test_slopes_checkpointed_and_lean),
        cmocka_unit_test(test_measured_velocity),
        cmocka_unit_test(test_smoothing_is_zero_phase_and_keeps_quadratics),
        cmocka_unit_test(test_stroke_quality_finds_quantum_and_noise),
        cmocka_unit_test(test_quantum_of_a_symmetric_sine),
        cmocka_unit_test(test_quantum_of_the_real_brfd_record),
        cmocka_unit_test(test_smooth_auto_on_quantised_stroke),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
