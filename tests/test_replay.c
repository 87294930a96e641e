/* Replay checks: the exact-ZOH update against an independent high-accuracy
 * integration (GSL odeiv2) of the same ODE on a piecewise-linear stroke, the
 * steady-sliding limit, the presliding stiffness, and exactness under
 * resampling. */
#include "testutil.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/replay.h"
#include "replay/kernel.h"

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

typedef struct {
    const double *p;
    double v;
} ode_ctx;

static int rhs(double t, const double y[], double dydt[], void *params)
{
    const ode_ctx *c = params;
    double g = lf_lugre_g(c->p, c->v);
    (void)t;
    dydt[0] = c->v - c->p[LF_P_SIGMA0] * fabs(c->v) * y[0] / g;
    return GSL_SUCCESS;
}

static int jac(double t, const double y[], double *dfdy, double dfdt[], void *params)
{
    const ode_ctx *c = params;
    (void)t;
    (void)y;
    dfdy[0] = -c->p[LF_P_SIGMA0] * fabs(c->v) / lf_lugre_g(c->p, c->v);
    dfdt[0] = 0.0;
    return GSL_SUCCESS;
}

/* A non-harmonic stroke at `rate` Hz for `dur` s with peak ~amp. */
static lf_history *make_history(double rate, double dur, double amp)
{
    size_t n = (size_t)(rate * dur) + 1, i;
    lf_history *h = lf_history_alloc(n, 1, NULL);
    assert_non_null(h);
    for (i = 0; i < n; i++) {
        double t = (double)i / rate;
        h->t[i] = t;
        h->x[i] = h->x_raw[i] =
            amp * (0.6 * sin(2 * M_PI * 0.37 * t) + 0.3 * sin(2 * M_PI * 0.91 * t + 1.0) +
                   0.1 * sin(2 * M_PI * 2.3 * t + 0.3)) *
            (1.0 - exp(-t));
    }
    assert_int_equal(lf_history_difference(h, NULL), LF_OK);
    return h;
}

/* Integrate the z ODE interval by interval with the given stepper. */
static void reference_force(const double *p, const lf_history *h, const gsl_odeiv2_step_type *T,
                            double *F)
{
    ode_ctx c = {p, 0.0};
    gsl_odeiv2_system sys = {rhs, jac, 1, &c};
    double y[1] = {0.0};
    size_t i;
    F[0] = 0.0;
    for (i = 1; i < h->n; i++) {
        double t = h->t[i - 1];
        gsl_odeiv2_driver *d;
        c.v = h->v[i];
        d = gsl_odeiv2_driver_alloc_y_new(&sys, T, 1e-6 * (h->t[i] - h->t[i - 1]), 1e-15, 1e-13);
        assert_non_null(d);
        assert_int_equal(gsl_odeiv2_driver_apply(d, &t, h->t[i], y), GSL_SUCCESS);
        gsl_odeiv2_driver_free(d);
        {
            double dz;
            rhs(0, y, &dz, &c);
            F[i] = p[LF_P_SIGMA0] * y[0] + p[LF_P_SIGMA1] * dz + p[LF_P_SIGMA2] * c.v;
        }
    }
}

static double max_rel_error(const double *a, const double *b, size_t n)
{
    double emax = 0.0, fmax_ = 0.0;
    size_t i;
    for (i = 0; i < n; i++) {
        emax = fmax(emax, fabs(a[i] - b[i]));
        fmax_ = fmax(fmax_, fabs(b[i]));
    }
    return emax / fmax_;
}

static void check_against_odeiv2(const double *p, double rate, const gsl_odeiv2_step_type *T)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make_history(rate, 20.0, 0.00508);
    double *F = malloc(h->n * sizeof *F), *R = malloc(h->n * sizeof *R);
    double e;
    assert_non_null(F);
    assert_non_null(R);
    assert_int_equal(lf_replay(m, p, h, F, NULL, NULL), LF_OK);
    reference_force(p, h, T, R);
    e = max_rel_error(F, R, h->n);
    print_message("  rate %g Hz, sigma0 %.3g: max |dF| / max |F| = %.3g\n", rate, p[0], e);
    assert_true(e < 1e-6);
    free(F);
    free(R);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_matches_odeiv2_thesis_params(void **state)
{
    (void)state;
    gsl_set_error_handler_off();
    check_against_odeiv2(P13, 200.0, gsl_odeiv2_step_rk8pd);
}

static void test_matches_odeiv2_soft_and_fast_sampling(void **state)
{
    double p[LF_P_NBASE] = {2.0e7, 5.0e4, 1.0e4, 5000.0, 7000.0, 2e-3};
    (void)state;
    gsl_set_error_handler_off();
    check_against_odeiv2(p, 1024.0, gsl_odeiv2_step_rk8pd);
    check_against_odeiv2(p, 50.0, gsl_odeiv2_step_rk8pd);
}

static void test_matches_odeiv2_stiff(void **state)
{
    /* σ0 so large that a·h ~ 10³ per 5 ms step: explicit Euler would need
     * sub-steps of ~1 µs; the implicit BDF reference handles it. */
    double p[LF_P_NBASE] = {1.0e12, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};
    (void)state;
    gsl_set_error_handler_off();
    check_against_odeiv2(p, 200.0, gsl_odeiv2_step_msbdf);
}

static void test_steady_sliding_limit(void **state)
{
    static const double vel[] = {-0.05, -0.003, -1e-4, 2e-4, 0.003048, 0.01, 0.2};
    lf_model *m = lf_model_alloc("lugre", NULL);
    size_t k, n = 4001, i;
    (void)state;
    for (k = 0; k < sizeof vel / sizeof *vel; k++) {
        lf_history *h = lf_history_alloc(n, 1, NULL);
        double *F = malloc(n * sizeof *F), want;
        for (i = 0; i < n; i++) {
            h->t[i] = 0.005 * (double)i;
            h->x[i] = h->x_raw[i] = vel[k] * h->t[i];
        }
        lf_history_difference(h, NULL);
        assert_int_equal(lf_replay(m, P13, h, F, NULL, NULL), LF_OK);
        want = (vel[k] > 0 ? 1 : -1) * lf_lugre_g(P13, vel[k]) + P13[LF_P_SIGMA2] * vel[k];
        assert_true(tu_close_rel(F[n - 1], want, 1e-10));
        free(F);
        lf_history_free(h);
    }
    lf_model_free(m);
}

static void test_presliding_stiffness(void **state)
{
    /* A slow, tiny ramp from rest: dF/dx -> σ0 as x -> 0. */
    lf_model *m = lf_model_alloc("lugre", NULL);
    size_t n = 1001, i;
    lf_history *h = lf_history_alloc(n, 1, NULL);
    double *F = malloc(n * sizeof *F), slope;
    (void)state;
    for (i = 0; i < n; i++) {
        h->t[i] = 0.001 * (double)i;
        h->x[i] = h->x_raw[i] = 1e-10 * h->t[i]; /* 0.1 nm over 1 s */
    }
    lf_history_difference(h, NULL);
    assert_int_equal(lf_replay(m, P13, h, F, NULL, NULL), LF_OK);
    slope = (F[n - 1] - F[n / 2]) / (h->x[n - 1] - h->x[n / 2]);
    assert_true(tu_close_rel(slope, P13[LF_P_SIGMA0], 1e-5));
    free(F);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_exact_under_resampling(void **state)
{
    /* Subdividing each interval of a piecewise-linear stroke changes nothing:
     * the update is exact, not an approximation that improves with h. */
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make_history(100.0, 10.0, 0.00508);
    size_t sub = 7, n2 = (h->n - 1) * sub + 1, i, j;
    lf_history *h2 = lf_history_alloc(n2, 1, NULL);
    double *F = malloc(h->n * sizeof *F), *F2 = malloc(n2 * sizeof *F2), e = 0, fm = 0;
    (void)state;
    for (i = 0; i + 1 < h->n; i++)
        for (j = 0; j < sub; j++) {
            double a = (double)j / (double)sub;
            h2->t[i * sub + j] = h->t[i] + a * (h->t[i + 1] - h->t[i]);
            h2->x[i * sub + j] = h->x[i] + a * (h->x[i + 1] - h->x[i]);
        }
    h2->t[n2 - 1] = h->t[h->n - 1];
    h2->x[n2 - 1] = h->x[h->n - 1];
    lf_history_difference(h2, NULL);
    assert_int_equal(lf_replay(m, P13, h, F, NULL, NULL), LF_OK);
    assert_int_equal(lf_replay(m, P13, h2, F2, NULL, NULL), LF_OK);
    for (i = 0; i < h->n; i++) {
        e = fmax(e, fabs(F[i] - F2[i * sub]));
        fm = fmax(fm, fabs(F[i]));
    }
    assert_true(e / fm < 1e-9);
    free(F);
    free(F2);
    lf_history_free(h);
    lf_history_free(h2);
    lf_model_free(m);
}

static void test_bounded_at_extreme_stiffness(void **state)
{
    double p[LF_P_NBASE] = {1e16, 0.0, 0.0, 53240.0, 62275.0, 3.048e-3};
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make_history(200.0, 5.0, 0.00508);
    double *F = malloc(h->n * sizeof *F), *z = malloc(h->n * sizeof *z);
    size_t i;
    (void)state;
    assert_int_equal(lf_replay(m, p, h, F, z, NULL), LF_OK);
    for (i = 0; i < h->n; i++) {
        assert_true(isfinite(F[i]));
        assert_true(fabs(p[0] * z[i]) <= p[LF_P_FS] * (1 + 1e-12));
    }
    free(F);
    free(z);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_ssr_and_stats(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make_history(200.0, 5.0, 0.00508);
    double *F = malloc(h->n * sizeof *F), ssr, P[2 * LF_P_NBASE], ssrb[2];
    lf_replay_stats st;
    size_t i, nu;
    lf_error err;
    (void)state;
    assert_int_equal(lf_replay(m, P13, h, F, NULL, NULL), LF_OK);
    for (i = 0; i < h->n; i++)
        h->f[i] = F[i] + (i % 2 ? 100.0 : -100.0);
    assert_int_equal(lf_replay_ssr(m, P13, h, &ssr, &nu, NULL), LF_OK);
    assert_int_equal(nu, h->n);
    assert_true(tu_close_rel(ssr, 1e4 * (double)h->n, 1e-9));
    assert_int_equal(lf_replay_stats_compute(h, F, &st, NULL), LF_OK);
    assert_true(tu_close_rel(st.rms, 100.0, 1e-9));
    for (i = 0; i < LF_P_NBASE; i++)
        P[i] = P[LF_P_NBASE + i] = P13[i];
    P[LF_P_NBASE + LF_P_VS] = -1.0; /* invalid */
    assert_int_equal(lf_replay_ssr_batch(m, P, 2, h, ssrb, NULL), LF_OK);
    assert_true(tu_close_rel(ssrb[0], ssr, 1e-12));
    assert_true(isnan(ssrb[1]));
    assert_int_equal(lf_replay_ssr(m, P + LF_P_NBASE, h, &ssr, NULL, &err), LF_EDATA);
    assert_non_null(strstr(err.msg, "vs"));
    free(F);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_kernel_exp_matches_libm(void **state)
{
    /* the vectorisable exp of the kernel against libm over its domain */
    double emax = 0.0, x;
    int k;
    (void)state;
    for (k = 0; k <= 2000000; k++) {
        x = -708.0 * (double)k / 2000000.0;
        emax = fmax(emax, fabs(lf_exp_nonpos(x) - exp(x)) / exp(x));
    }
    for (x = -1e-3; x > -1e-300; x *= 0.5)
        emax = fmax(emax, fabs(lf_exp_nonpos(x) - exp(x)) / exp(x));
    print_message("  max relative error %.3g\n", emax);
    assert_true(emax < 1e-15);
    assert_true(lf_exp_nonpos(0.0) == 1.0);
    assert_true(lf_exp_nonpos(-1e4) > 0.0 && lf_exp_nonpos(-1e4) < 1e-307);
}

static void test_jacobian_matches_central_differences(void **state)
{
    /* each column against (F(p + h e_j) − F(p − h e_j)) / 2h, h = 1e-6·p_j */
    static const double sets[2][LF_P_NBASE] = {
        {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3},
        {2.0e7, 5.0e4, 1.0e4, 5000.0, 7000.0, 2e-3}};
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make_history(200.0, 20.0, 0.00508);
    size_t n = h->n, i, j, s;
    double *F = malloc(n * sizeof *F), *dF = malloc(n * LF_P_NBASE * sizeof *dF);
    double *Fp = malloc(n * sizeof *Fp), *Fm = malloc(n * sizeof *Fm), *F2 = malloc(n * sizeof *F2);
    (void)state;
    for (s = 0; s < 2; s++) {
        const double *p0 = sets[s];
        assert_int_equal(lf_replay_jacobian(m, p0, h, F, dF, NULL), LF_OK);
        assert_int_equal(lf_replay(m, p0, h, F2, NULL, NULL), LF_OK);
        for (i = 0; i < n; i++)
            assert_true(fabs(F[i] - F2[i]) <= 1e-9 * fabs(p0[LF_P_FS]));
        for (j = 0; j < LF_P_NBASE; j++) {
            double p[LF_P_NBASE], hstep = 1e-6 * p0[j], emax = 0.0, cmax = 0.0;
            memcpy(p, p0, sizeof p);
            p[j] = p0[j] + hstep;
            lf_replay(m, p, h, Fp, NULL, NULL);
            p[j] = p0[j] - hstep;
            lf_replay(m, p, h, Fm, NULL, NULL);
            for (i = 0; i < n; i++) {
                double fd = (Fp[i] - Fm[i]) / (2 * hstep);
                emax = fmax(emax, fabs(dF[i * LF_P_NBASE + j] - fd));
                cmax = fmax(cmax, fabs(fd));
            }
            print_message("  set %zu, %-6s: max |analytic - FD| / max |FD| = %.2e\n", s,
                          m->param[j].name, emax / cmax);
            assert_true(emax <= 1e-5 * cmax);
        }
    }
    free(F);
    free(dF);
    free(Fp);
    free(Fm);
    free(F2);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_variable_projection_sums(void **state)
{
    /* SSR(σ1, σ2) rebuilt from the sums equals the direct SSR */
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make_history(200.0, 10.0, 0.00508);
    double S[6], F[2001], ssr, p[LF_P_NBASE];
    size_t i;
    (void)state;
    assert_true(h->n <= 2001);
    lf_replay(m, P13, h, F, NULL, NULL);
    for (i = 0; i < h->n; i++)
        h->f[i] = F[i] + 50.0 * sin(0.37 * (double)i);
    memcpy(p, P13, sizeof p);
    p[LF_P_SIGMA1] = 3.3e5;
    p[LF_P_SIGMA2] = 1.1e5;
    assert_int_equal(lf_replay_vp_sums(m, p, h, S, NULL), LF_OK);
    lf_replay_ssr(m, p, h, &ssr, NULL, NULL);
    {
        double s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
        double vp = S[5] - 2 * s1 * S[3] - 2 * s2 * S[4] + s1 * s1 * S[0] + 2 * s1 * s2 * S[1] +
                    s2 * s2 * S[2];
        assert_true(tu_close_rel(vp, ssr, 1e-8));
    }
    lf_history_free(h);
    lf_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_matches_odeiv2_thesis_params),
        cmocka_unit_test(test_matches_odeiv2_soft_and_fast_sampling),
        cmocka_unit_test(test_matches_odeiv2_stiff),
        cmocka_unit_test(test_steady_sliding_limit),
        cmocka_unit_test(test_presliding_stiffness),
        cmocka_unit_test(test_exact_under_resampling),
        cmocka_unit_test(test_bounded_at_extreme_stiffness),
        cmocka_unit_test(test_ssr_and_stats),
        cmocka_unit_test(test_kernel_exp_matches_libm),
        cmocka_unit_test(test_jacobian_matches_central_differences),
        cmocka_unit_test(test_variable_projection_sums),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
