/* Coverage: do the fit's 95 % intervals contain the truth?  60 independent
 * synthetic tests from the continuous-stroke truth (synth's ODE solve, not
 * the fit's replay), each with its own seed and parameters drawn across
 * the thesis-like range — sigma0 5e8–5e9 N/m, sigma1 2e3–2e6 N·s/m
 * (log-uniform, both ends included), sigma2 5e4–3e5 N·s/m, Fc 3e4–8e4 N,
 * Fs/Fc 1.05–1.3, vs 1.5–6 mm/s — on the thesis program (and the random
 * one for a quarter), 30 s at 200 Hz, force noise 0.5 % of Fc, fitted with
 * no start file in the default (smooth) between-sample model.
 *
 * Counted per parameter: the seeds whose interval contains the truth, and
 * the seeds where it does not but the fit flags the parameter with a
 * reason (not identifiable, or between-sample sensitive).  The acceptance
 * of the between-sample issue: covered or flagged in at least 90 % of the
 * seeds, for every parameter; and at sigma1 = 2e3 no seed reports sigma1
 * as identified away from zero. */
#include "testutil.h"

#include <gsl/gsl_rng.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/fit.h"
#include "lugrefit/synth.h"

#define NSEEDS 60

static void test_interval_coverage(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    gsl_rng *r = gsl_rng_alloc(gsl_rng_mt19937);
    size_t covered[LF_P_NBASE] = {0}, flagged[LF_P_NBASE] = {0}, k, j, low_s1 = 0;
    double zmax[LF_P_NBASE] = {0};
    (void)state;
    assert_non_null(m);
    assert_non_null(r);
    gsl_rng_set(r, 20240607UL);
    for (k = 0; k < NSEEDS; k++) {
        lf_synth_options so;
        lf_history *h;
        const lf_history *hs[1];
        lf_fit_result *res = NULL;
        lf_error err;
        double p[LF_P_NBASE], fc;
        const lf_paramset *ps;
        /* the parameters: sigma1 at its two ends for the first seeds */
        fc = 3e4 + 5e4 * gsl_rng_uniform(r);
        p[LF_P_SIGMA0] = 5e8 * pow(10.0, gsl_rng_uniform(r));
        p[LF_P_SIGMA1] = k < 4 ? 2e3 : (k < 6 ? 2e6 : 2e3 * pow(1e3, gsl_rng_uniform(r)));
        p[LF_P_SIGMA2] = 5e4 + 2.5e5 * gsl_rng_uniform(r);
        p[LF_P_FC] = fc;
        p[LF_P_FS] = fc * (1.05 + 0.25 * gsl_rng_uniform(r));
        p[LF_P_VS] = 1.5e-3 + 4.5e-3 * gsl_rng_uniform(r);
        lf_synth_default_options(&so);
        so.program = k % 4 == 3 ? "random" : "thesis";
        so.f0 = 0.1;
        so.f1 = 0.8;
        so.duration = 30.0;
        so.rate = 200.0;
        so.force_noise = 0.005 * fc;
        so.seed = 500 + (unsigned long)k;
        h = lf_synth_make(m, p, &so, NULL, &err);
        if (!h)
            fail_msg("synth: %s", err.msg);
        hs[0] = h;
        if (lf_fit(m, hs, 1, NULL, &res, &err) != LF_OK)
            fail_msg("fit (seed %zu): %s", k, err.msg);
        ps = res->params;
        print_message("  %2zu %-6s s0 %.3g s1 %.3g s2 %.3g Fc %.4g Fs/Fc %.3f vs %.3g: ", k,
                      so.program, p[0], p[1], p[2], p[3], p[4] / p[3], p[5]);
        for (j = 0; j < LF_P_NBASE; j++) {
            int in = ps->ci_lo[j] <= p[j] && p[j] <= ps->ci_hi[j];
            int flag = ps->identifiable[j] == 0 || ps->between_sensitive[j] > 0;
            double z = fabs(ps->value[j] - p[j]) / ps->stderr_[j];
            covered[j] += in;
            flagged[j] += !in && flag;
            if (isfinite(z))
                zmax[j] = fmax(zmax[j], z);
            print_message("%s%s%s%s", j ? " " : "", in ? "" : "MISS:", m->param[j].name,
                          flag ? "*" : "");
            if (!in && flag)
                assert_true(res->explain[j] || ps->between_note[j]); /* with its reason */
        }
        print_message("  rms/noise %.3f\n", res->rms / so.force_noise);
        if (p[LF_P_SIGMA1] == 2e3) {
            low_s1++;
            /* sigma1 = 2e3 is far below what 200 Hz data can see */
            assert_int_equal(ps->identifiable[LF_P_SIGMA1], 0);
        }
        lf_fit_result_free(res);
        lf_history_free(h);
    }
    print_message("  coverage of the 95 %% intervals over %d continuous-stroke tests "
                  "(* = flagged):\n",
                  NSEEDS);
    for (j = 0; j < LF_P_NBASE; j++) {
        print_message("    %-6s covered %2zu/%d, flagged among the misses %zu; worst |error| "
                      "%.2f stderr\n",
                      m->param[j].name, covered[j], NSEEDS, flagged[j], zmax[j]);
        assert_true((covered[j] + flagged[j]) * 10 >= 9 * NSEEDS);
    }
    assert_int_equal(low_s1, 4);
    gsl_rng_free(r);
    lf_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_interval_coverage),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
