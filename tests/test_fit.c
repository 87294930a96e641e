/* The fit: recovering known parameters from synthetic tests with no start
 * file (several seeds and stroke programs), identifiability of sigma1,
 * honest failure reporting. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/fit.h"
#include "lugrefit/replay.h"
#include "lugrefit/synth.h"

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

/* noise 0.5 % of Fc, 200 Hz, as the acceptance criteria say */
static lf_history *make(const char *program, unsigned long seed, double duration, double rate,
                        const double *p)
{
    lf_synth_options so;
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h;
    lf_synth_default_options(&so);
    so.program = program;
    so.seed = seed;
    so.duration = duration;
    so.rate = rate;
    so.force_noise = 0.005 * p[LF_P_FC];
    if (strcmp(program, "steps") == 0)
        so.frequency = 0.25;
    if (strcmp(program, "random") == 0) {
        so.f0 = 0.1;
        so.f1 = 0.8;
    }
    h = lf_synth_make(m, p, &so, NULL, NULL);
    assert_non_null(h);
    lf_model_free(m);
    return h;
}

static void check_recovery(const char *program, unsigned long seed)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make(program, seed, 60.0, 200.0, P13);
    const lf_history *hs[1] = {h};
    lf_fit_result *r = NULL;
    lf_error err;
    const double *v;
    double noise = 0.005 * P13[LF_P_FC];
    int rc = lf_fit(m, hs, 1, NULL, &r, &err);
    if (rc != LF_OK)
        fail_msg("fit failed: %s", err.msg);
    v = r->params->value;
    print_message("  %-6s seed %lu: s0 %+.2f%% s1 %+.1f%% (%s) s2 %+.3f%% Fc %+.3f%% Fs %+.3f%% "
                  "vs %+.2f%%, rms/noise %.4f, %.3f s\n",
                  program, seed, 100 * (v[0] / P13[0] - 1), 100 * (v[1] / P13[1] - 1),
                  r->params->identifiable[1] ? "identified" : "not identifiable",
                  100 * (v[2] / P13[2] - 1), 100 * (v[3] / P13[3] - 1), 100 * (v[4] / P13[4] - 1),
                  100 * (v[5] / P13[5] - 1), r->rms / noise, r->seconds);
    assert_true(tu_close_rel(v[LF_P_FC], P13[LF_P_FC], 0.01));
    assert_true(tu_close_rel(v[LF_P_FS], P13[LF_P_FS], 0.01));
    assert_true(tu_close_rel(v[LF_P_SIGMA2], P13[LF_P_SIGMA2], 0.01));
    assert_true(tu_close_rel(v[LF_P_VS], P13[LF_P_VS], 0.03));
    assert_true(tu_close_rel(v[LF_P_SIGMA0], P13[LF_P_SIGMA0], 0.05));
    assert_true(fabs(r->rms / noise - 1.0) < 0.02);
    assert_true(r->converged);
    /* the truth lies inside the 95 % intervals of the identifiable ones
     * (not asserted per parameter per seed: 5 % may miss by chance) */
    lf_fit_result_free(r);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_recovers_thesis_program(void **state)
{
    unsigned long s;
    (void)state;
    for (s = 1; s <= 3; s++)
        check_recovery("thesis", s);
}

static void test_recovers_other_programs(void **state)
{
    (void)state;
    check_recovery("random", 11);
    check_recovery("chirp", 12);
    check_recovery("sine", 13);
}

static void test_sigma1_not_identifiable_when_it_is_not(void **state)
{
    /* σ1 = 2e3 N·s/m: its effect (~1-10 N) is far below the 266 N noise */
    double p[LF_P_NBASE];
    unsigned long seed;
    lf_model *m = lf_model_alloc("lugre", NULL);
    (void)state;
    memcpy(p, P13, sizeof p);
    p[LF_P_SIGMA1] = 2e3;
    for (seed = 3; seed <= 5; seed++) {
        lf_history *h = make("thesis", seed, 60.0, 200.0, p);
        const lf_history *hs[1] = {h};
        lf_fit_result *r = NULL;
        size_t j;
        assert_int_equal(lf_fit(m, hs, 1, NULL, &r, NULL), LF_OK);
        print_message("  seed %lu: sigma1 = %.4g (identifiable %d)\n", seed,
                      r->params->value[LF_P_SIGMA1], r->params->identifiable[LF_P_SIGMA1]);
        assert_int_equal(r->params->identifiable[LF_P_SIGMA1], 0);
        assert_non_null(r->explain[LF_P_SIGMA1]);
        assert_non_null(strstr(r->explain[LF_P_SIGMA1], "dither"));
        for (j = 0; j < LF_P_NBASE; j++)
            if (j != LF_P_SIGMA1)
                assert_int_equal(r->params->identifiable[j], 1);
        /* ended on 0: it says so */
        if (r->params->value[LF_P_SIGMA1] == 0.0) {
            assert_int_equal(r->at_bound[LF_P_SIGMA1], 1);
            assert_non_null(strstr(r->warnings, "sigma1"));
        }
        lf_fit_result_free(r);
        lf_history_free(h);
    }
    lf_model_free(m);
}

static void test_sigma1_identified_by_a_designed_test(void **state)
{
    /* The design: the thesis history plus a 20 um, 20 Hz dither, sampled at
     * 1 kHz.  The dither is smaller than the presliding range Fc/σ0 = 34 um,
     * so around every slow passage the bristles oscillate elastically and
     * F = σ0·x + (σ1 + σ2)·v: the damping shows in the force's phase;
     * σ2 alone is pinned by the sliding parts. */
    lf_synth_options so;
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h;
    const lf_history *hs[1];
    lf_fit_result *r = NULL;
    (void)state;
    lf_synth_default_options(&so);
    so.duration = 60.0;
    so.rate = 1000.0;
    so.force_noise = 0.005 * P13[LF_P_FC];
    so.dither_amplitude = 20e-6;
    so.dither_frequency = 20.0;
    so.seed = 21;
    h = lf_synth_make(m, P13, &so, NULL, NULL);
    assert_non_null(h);
    hs[0] = h;
    assert_int_equal(lf_fit(m, hs, 1, NULL, &r, NULL), LF_OK);
    print_message("  dithered test: sigma1 %+.2f%% (stderr %.2f%%)\n",
                  100 * (r->params->value[LF_P_SIGMA1] / P13[LF_P_SIGMA1] - 1),
                  100 * r->params->stderr_[LF_P_SIGMA1] / P13[LF_P_SIGMA1]);
    assert_int_equal(r->params->identifiable[LF_P_SIGMA1], 1);
    assert_true(tu_close_rel(r->params->value[LF_P_SIGMA1], P13[LF_P_SIGMA1], 0.10));
    lf_fit_result_free(r);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_honest_failures(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make("thesis", 9, 20.0, 200.0, P13);
    const lf_history *hs[1] = {h};
    lf_fit_result *r = NULL;
    lf_fit_options opt;
    lf_error err;
    double keep;
    (void)state;
    /* cannot converge in the iterations allowed: an error, with the reason */
    lf_fit_default_options(&opt);
    opt.max_iterations = 1;
    assert_int_equal(lf_fit(m, hs, 1, &opt, &r, &err), LF_EINTERNAL);
    assert_null(r);
    assert_non_null(strstr(err.msg, "did not converge"));
    /* an unknown method */
    lf_fit_default_options(&opt);
    opt.method = "simplex";
    assert_int_equal(lf_fit(m, hs, 1, &opt, &r, &err), LF_EUSAGE);
    /* NaN in the data: refused, nothing fitted */
    keep = h->f[100];
    h->f[100] = NAN;
    assert_int_equal(lf_fit(m, hs, 1, NULL, &r, &err), LF_EDATA);
    assert_non_null(strstr(err.msg, "sample 101"));
    h->f[100] = keep;
    /* a bound that the optimum lies beyond: returned, and said */
    lf_fit_default_options(&opt);
    opt.hi[LF_P_FS] = 60000.0;
    assert_int_equal(lf_fit(m, hs, 1, &opt, &r, &err), LF_OK);
    assert_int_equal(r->at_bound[LF_P_FS], 1);
    assert_non_null(strstr(r->warnings, "Fs ended on its upper bound"));
    assert_true(isfinite(r->ssr));
    lf_fit_result_free(r);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_fixed_parameters_and_joint_fit(void **state)
{
    /* two tests of the same device fitted jointly, sigma1 held */
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *a = make("thesis", 31, 30.0, 200.0, P13), *b = make("steps", 32, 30.0, 200.0, P13);
    const lf_history *hs[2] = {a, b};
    lf_fit_result *r = NULL;
    lf_fit_options opt;
    lf_error err;
    (void)state;
    lf_fit_default_options(&opt);
    opt.fixed[LF_P_SIGMA1] = 1;
    opt.fix_value[LF_P_SIGMA1] = P13[LF_P_SIGMA1];
    if (lf_fit(m, hs, 2, &opt, &r, &err) != LF_OK)
        fail_msg("%s", err.msg);
    assert_int_equal(r->n, a->n + b->n);
    assert_int_equal(r->nfree, 5);
    assert_true(r->params->value[LF_P_SIGMA1] == P13[LF_P_SIGMA1]);
    assert_int_equal(r->params->fixed[LF_P_SIGMA1], 1);
    assert_true(tu_close_rel(r->params->value[LF_P_FS], P13[LF_P_FS], 0.01));
    assert_true(tu_close_rel(r->params->value[LF_P_VS], P13[LF_P_VS], 0.03));
    lf_fit_result_free(r);
    lf_history_free(a);
    lf_history_free(b);
    lf_model_free(m);
}

static void test_nlopt_and_grid_methods(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make("thesis", 41, 30.0, 200.0, P13);
    const lf_history *hs[1] = {h};
    lf_fit_result *r = NULL, *g = NULL;
    lf_fit_options opt;
    lf_error err;
    (void)state;
    lf_fit_default_options(&opt);
    opt.method = "grid";
    assert_int_equal(lf_fit(m, hs, 1, &opt, &g, &err), LF_OK);
    opt.method = "nlopt:LN_BOBYQA";
    opt.max_iterations = 2000;
    if (lf_fit(m, hs, 1, &opt, &r, &err) != LF_OK)
        fail_msg("%s", err.msg);
    print_message("  grid rms %.1f N, grid+BOBYQA rms %.1f N\n", g->rms, r->rms);
    assert_true(r->rms < g->rms);
    assert_true(fabs(r->rms / (0.005 * P13[LF_P_FC]) - 1.0) < 0.03);
    lf_fit_result_free(r);
    lf_fit_result_free(g);
    lf_history_free(h);
    lf_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_recovers_thesis_program),
        cmocka_unit_test(test_recovers_other_programs),
        cmocka_unit_test(test_sigma1_not_identifiable_when_it_is_not),
        cmocka_unit_test(test_sigma1_identified_by_a_designed_test),
        cmocka_unit_test(test_honest_failures),
        cmocka_unit_test(test_fixed_parameters_and_joint_fit),
        cmocka_unit_test(test_nlopt_and_grid_methods),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
