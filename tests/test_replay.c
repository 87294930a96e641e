/* Replay checks.  The linear between-sample model (the exact ZOH update)
 * against an independent high-accuracy integration (GSL odeiv2) of the
 * same ODE on a piecewise-linear stroke, the steady-sliding limit, the
 * presliding stiffness, exactness under resampling.  The smooth model
 * against odeiv2 on the continuous stroke (an analytic multi-sine, the
 * error of the model as a whole), and against odeiv2 along the model's own
 * spline stroke (the stepping converges to that continuous solution, at
 * second order in the sub-step); its Jacobian and sums. */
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
    h->between = LF_BETWEEN_LINEAR; /* the tests of the ZOH update */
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
        want = (vel[k] > 0 ? 1 : -1) * lf_lugre_g(P13, vel[k]) + P13[LF_P_SIGMA2] * vel[k];
        /* both between-sample models: a straight stroke is also its own spline */
        h->between = LF_BETWEEN_LINEAR;
        assert_int_equal(lf_replay(m, P13, h, F, NULL, NULL), LF_OK);
        assert_true(tu_close_rel(F[n - 1], want, 1e-10));
        h->between = LF_BETWEEN_SMOOTH;
        assert_int_equal(lf_replay(m, P13, h, F, NULL, NULL), LF_OK);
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
    for (i = 0; i < 2; i++) {
        h->between = i ? LF_BETWEEN_SMOOTH : LF_BETWEEN_LINEAR;
        assert_int_equal(lf_replay(m, P13, h, F, NULL, NULL), LF_OK);
        slope = (F[n - 1] - F[n / 2]) / (h->x[n - 1] - h->x[n / 2]);
        assert_true(tu_close_rel(slope, P13[LF_P_SIGMA0], 1e-5));
    }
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
    h2->between = LF_BETWEEN_LINEAR;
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
    for (int b = 0; b < 2; b++) {
        h->between = b ? LF_BETWEEN_SMOOTH : LF_BETWEEN_LINEAR;
        assert_int_equal(lf_replay(m, p, h, F, z, NULL), LF_OK);
        for (i = 0; i < h->n; i++) {
            assert_true(isfinite(F[i]));
            assert_true(fabs(p[0] * z[i]) <= p[LF_P_FS] * (1 + 1e-12));
        }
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


/* ---- the smooth between-sample model -------------------------------------- */

/* An analytic stroke: a multi-sine from rest (peak ~amp). */
typedef struct {
    double amp;
} sine_stroke;

static void ms_eval(double t, double amp, double *x, double *v)
{
    static const double f[3] = {0.37, 0.91, 2.3}, a[3] = {0.6, 0.3, 0.1}, ph[3] = {0.0, 1.0, 0.3};
    double s = 0, ds = 0, w = 1.0 - exp(-t), dw = exp(-t);
    int k;
    for (k = 0; k < 3; k++) {
        double om = 2 * M_PI * f[k];
        s += a[k] * sin(om * t + ph[k]);
        ds += a[k] * om * cos(om * t + ph[k]);
    }
    *x = amp * s * w;
    *v = amp * (ds * w + s * dw);
}

typedef struct {
    const double *p;
    double amp;
    /* along a history's spline instead: */
    const lf_history *h;
    size_t i; /* the interval */
} cont_ctx;

static void cont_vel(const cont_ctx *c, double t, double *v)
{
    if (c->h) {
        /* the Hermite cubic of interval i with the spline slopes */
        const lf_history *h = c->h;
        size_t i = c->i;
        double hh = h->t[i] - h->t[i - 1], s = (t - h->t[i - 1]) / hh;
        double ua = h->u[i - 1], ub = h->u[i], vc = h->v[i];
        *v = ua + s * ((-4 * ua - 2 * ub + 6 * vc) + s * (3 * ua + 3 * ub - 6 * vc));
    } else {
        double x;
        ms_eval(t, c->amp, &x, v);
    }
}

static int cont_rhs(double t, const double y[], double dydt[], void *params)
{
    const cont_ctx *c = params;
    double v;
    cont_vel(c, t, &v);
    dydt[0] = v - c->p[LF_P_SIGMA0] * fabs(v) * y[0] / lf_lugre_g(c->p, v);
    return GSL_SUCCESS;
}

static int cont_jac(double t, const double y[], double *dfdy, double dfdt[], void *params)
{
    const cont_ctx *c = params;
    double v;
    (void)y;
    cont_vel(c, t, &v);
    dfdy[0] = -c->p[LF_P_SIGMA0] * fabs(v) / lf_lugre_g(c->p, v);
    dfdt[0] = 0.0;
    return GSL_SUCCESS;
}

/* The force at every sample of h by odeiv2 (msbdf, tight; the stepper is
 * restarted at every sign change of the velocity, found by bisection on a
 * scan of 16 points per interval): on the analytic stroke (spline = 0) or
 * along h's spline. */
static void continuous_reference(const double *p, const lf_history *h, double amp, int spline,
                                 double *F)
{
    cont_ctx c = {p, amp, spline ? h : NULL, 1};
    gsl_odeiv2_system sys = {cont_rhs, cont_jac, 1, &c};
    gsl_odeiv2_driver *d;
    double y[1] = {0.0}, v0;
    size_t i;
    c.i = 1;
    cont_vel(&c, h->t[0], &v0);
    F[0] = (p[LF_P_SIGMA1] + p[LF_P_SIGMA2]) * v0;
    d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_msbdf, 1e-6 * (h->t[1] - h->t[0]),
                                      1e-17, 1e-12);
    assert_non_null(d);
    for (i = 1; i < h->n; i++) {
        const double ta = h->t[i - 1], tb = h->t[i];
        double t = ta, vprev, v;
        int k;
        c.i = i;
        cont_vel(&c, ta, &vprev);
        assert_int_equal(gsl_odeiv2_driver_reset(d), GSL_SUCCESS);
        for (k = 1; k <= 16; k++) {
            double te = ta + (tb - ta) * k / 16.0;
            cont_vel(&c, te, &v);
            if ((v < 0) != (vprev < 0) && v != 0 && vprev != 0) {
                /* a reversal inside: integrate up to it, restart there */
                double lo = te - (tb - ta) / 16.0, hi = te, vl = vprev;
                int it;
                for (it = 0; it < 100; it++) {
                    double mid = 0.5 * (lo + hi), vm;
                    cont_vel(&c, mid, &vm);
                    if ((vm < 0) == (vl < 0))
                        lo = mid, vl = vm;
                    else
                        hi = mid;
                }
                assert_int_equal(gsl_odeiv2_driver_apply(d, &t, hi, y), GSL_SUCCESS);
                assert_int_equal(gsl_odeiv2_driver_reset(d), GSL_SUCCESS);
            }
            vprev = v;
        }
        assert_int_equal(gsl_odeiv2_driver_apply(d, &t, tb, y), GSL_SUCCESS);
        cont_vel(&c, tb, &v);
        {
            double g = lf_lugre_g(p, v), zd = v - p[LF_P_SIGMA0] * fabs(v) * y[0] / g;
            F[i] = p[LF_P_SIGMA0] * y[0] + p[LF_P_SIGMA1] * zd + p[LF_P_SIGMA2] * v;
        }
    }
    gsl_odeiv2_driver_free(d);
}

static lf_history *sampled_multisine(double rate, double dur, double amp)
{
    size_t n = (size_t)(rate * dur) + 1, i;
    lf_history *h = lf_history_alloc(n, 1, NULL);
    assert_non_null(h);
    for (i = 0; i < n; i++) {
        double v;
        h->t[i] = (double)i / rate;
        ms_eval(h->t[i], amp, &h->x[i], &v);
        h->x_raw[i] = h->x[i];
    }
    assert_int_equal(lf_history_difference(h, NULL), LF_OK);
    return h;
}

static double rms_diff(const double *a, const double *b, size_t n, double *emax)
{
    double s = 0.0;
    size_t i;
    *emax = 0.0;
    for (i = 0; i < n; i++) {
        s += (a[i] - b[i]) * (a[i] - b[i]);
        *emax = fmax(*emax, fabs(a[i] - b[i]));
    }
    return sqrt(s / (double)n);
}

static void test_smooth_matches_the_continuous_stroke(void **state)
{
    /* 200 Hz, 20 s, thesis-like levels, sigma0 from soft to stiff, sigma1
     * from 2e3 to 2e6: the smooth replay of the samples against odeiv2 on
     * the analytic stroke.  The linear model's error is printed beside it
     * (on this stroke tens of N: the half-sample lag of the held velocity). */
    static const double s0s[3] = {1.6e8, 1.5762e9, 1e10}, s1s[3] = {2e3, 2e5, 2e6};
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = sampled_multisine(200.0, 20.0, 0.00508);
    double *F = malloc(h->n * sizeof *F), *R = malloc(h->n * sizeof *R);
    int a, b;
    (void)state;
    gsl_set_error_handler_off();
    for (a = 0; a < 3; a++)
        for (b = 0; b < 3; b++) {
            double p[LF_P_NBASE], es, el, ms, ml;
            memcpy(p, P13, sizeof p);
            p[LF_P_SIGMA0] = s0s[a];
            p[LF_P_SIGMA1] = s1s[b];
            continuous_reference(p, h, 0.00508, 0, R);
            h->between = LF_BETWEEN_SMOOTH;
            assert_int_equal(lf_replay(m, p, h, F, NULL, NULL), LF_OK);
            es = rms_diff(F, R, h->n, &ms);
            h->between = LF_BETWEEN_LINEAR;
            assert_int_equal(lf_replay(m, p, h, F, NULL, NULL), LF_OK);
            el = rms_diff(F, R, h->n, &ml);
            print_message("  sigma0 %.3g sigma1 %.0e: smooth rms %.3g N (max %.3g), linear rms %.3g "
                          "N (max %.3g)\n",
                          p[0], p[1], es, ms, el, ml);
            /* the bound is 5 % of the noise (15 N for the usual 300 N);
             * this stroke, with its 2.3 Hz part, is harsher than the thesis
             * history, and the smooth model still stays at half of that */
            assert_true(es < 7.5);
            assert_true(ms < 40.0);
            assert_true(el > 5.0 * es);
        }
    free(F);
    free(R);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_smooth_converges_to_its_own_continuous_solution(void **state)
{
    /* Along the model's own spline stroke the continuous solution is known
     * (odeiv2); forcing k sub-steps per piece the error falls as 1/k²
     * (second order) towards the reference's own accuracy. */
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = sampled_multisine(200.0, 10.0, 0.00508);
    double *F = malloc(h->n * sizeof *F), *R = malloc(h->n * sizeof *R), prev = INFINITY;
    double p[LF_P_NBASE];
    unsigned k;
    (void)state;
    gsl_set_error_handler_off();
    memcpy(p, P13, sizeof p);
    p[LF_P_SIGMA1] = 2e6;
    continuous_reference(p, h, 0.0, 1, R);
    for (k = 1; k <= 16; k *= 2) {
        lf_replay_options o;
        double e, emax;
        lf_replay_default_options(&o);
        o.tol = 0.0; /* only the forced sub-steps */
        o.substeps = k;
        assert_int_equal(lf_replay_opt(m, p, h, &o, F, NULL, NULL), LF_OK);
        e = rms_diff(F, R, h->n, &emax);
        print_message("  %2u sub-steps: rms %.3g N, max %.3g N\n", k, e, emax);
        if (k > 1 && prev > 1e-3)
            assert_true(e < 0.35 * prev); /* ~1/4 per halving */
        prev = e;
    }
    assert_true(prev < 0.1);
    /* and the adaptive default is within a few N of it */
    assert_int_equal(lf_replay(m, p, h, F, NULL, NULL), LF_OK);
    {
        double emax, e = rms_diff(F, R, h->n, &emax);
        print_message("  adaptive (tol %g): rms %.3g N, max %.3g N\n", LF_BETWEEN_TOL, e, emax);
        assert_true(e < 6.0);
    }
    free(F);
    free(R);
    lf_history_free(h);
    lf_model_free(m);
}

static void check_jacobian(const lf_history *h, const double *p0, const lf_replay_options *o)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    size_t n = h->n, i, j;
    double *F = malloc(n * sizeof *F), *dF = malloc(n * LF_P_NBASE * sizeof *dF);
    double *Fp = malloc(n * sizeof *Fp), *Fm = malloc(n * sizeof *Fm), *F2 = malloc(n * sizeof *F2);
    assert_int_equal(lf_replay_jacobian_opt(m, p0, h, o, F, dF, NULL), LF_OK);
    assert_int_equal(lf_replay_opt(m, p0, h, o, F2, NULL, NULL), LF_OK);
    for (i = 0; i < n; i++)
        assert_true(fabs(F[i] - F2[i]) <= 1e-9 * fabs(p0[LF_P_FS]));
    for (j = 0; j < LF_P_NBASE; j++) {
        double p[LF_P_NBASE], hstep = 1e-6 * p0[j], emax = 0.0, cmax = 0.0;
        memcpy(p, p0, sizeof p);
        p[j] = p0[j] + hstep;
        lf_replay_opt(m, p, h, o, Fp, NULL, NULL);
        p[j] = p0[j] - hstep;
        lf_replay_opt(m, p, h, o, Fm, NULL, NULL);
        for (i = 0; i < n; i++) {
            double fd = (Fp[i] - Fm[i]) / (2 * hstep);
            emax = fmax(emax, fabs(dF[i * LF_P_NBASE + j] - fd));
            cmax = fmax(cmax, fabs(fd));
        }
        print_message("  tol %g, %u sub-steps, %-6s: max |analytic - FD| / max |FD| = %.2e\n",
                      o->tol, o->substeps, m->param[j].name, emax / cmax);
        assert_true(emax <= 1e-5 * cmax);
    }
    free(F);
    free(dF);
    free(Fp);
    free(Fm);
    free(F2);
    lf_model_free(m);
}

static void test_smooth_jacobian_matches_central_differences(void **state)
{
    /* through the reversal pieces, the adaptive sub-steps (and their blend
     * between two counts), and forced sub-steps */
    lf_history *h = make_history(200.0, 20.0, 0.00508);
    lf_replay_options o;
    double p[LF_P_NBASE];
    (void)state;
    h->between = LF_BETWEEN_SMOOTH;
    memcpy(p, P13, sizeof p);
    lf_replay_default_options(&o);
    check_jacobian(h, p, &o);
    o.tol = 1e-6; /* many intervals sub-stepped */
    check_jacobian(h, p, &o);
    o.tol = LF_BETWEEN_TOL;
    o.substeps = 3;
    p[LF_P_SIGMA0] = 2e7;
    p[LF_P_FC] = 5000.0;
    p[LF_P_FS] = 7000.0;
    p[LF_P_VS] = 2e-3;
    check_jacobian(h, p, &o);
    lf_history_free(h);
}

static void test_smooth_sums_and_ssr(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make_history(200.0, 10.0, 0.00508);
    double S[6], F[2001], ssr, p[LF_P_NBASE], P[2 * LF_P_NBASE], ssrb[2];
    size_t i;
    (void)state;
    h->between = LF_BETWEEN_SMOOTH;
    assert_true(h->n <= 2001);
    lf_replay(m, P13, h, F, NULL, NULL);
    for (i = 0; i < h->n; i++)
        h->f[i] = F[i] + 50.0 * sin(0.37 * (double)i);
    memcpy(p, P13, sizeof p);
    p[LF_P_SIGMA1] = 3.3e5;
    p[LF_P_SIGMA2] = 1.1e5;
    assert_int_equal(lf_replay_vp_sums(m, p, h, S, NULL), LF_OK);
    assert_int_equal(lf_replay_ssr(m, p, h, &ssr, NULL, NULL), LF_OK);
    {
        double s1 = p[LF_P_SIGMA1], s2 = p[LF_P_SIGMA2];
        double vp = S[5] - 2 * s1 * S[3] - 2 * s2 * S[4] + s1 * s1 * S[0] + 2 * s1 * s2 * S[1] +
                    s2 * s2 * S[2];
        assert_true(tu_close_rel(vp, ssr, 1e-8));
    }
    memcpy(P, p, sizeof p);
    memcpy(P + LF_P_NBASE, P13, sizeof P13);
    assert_int_equal(lf_replay_ssr_batch(m, P, 2, h, ssrb, NULL), LF_OK);
    assert_true(tu_close_rel(ssrb[0], ssr, 1e-12));
    assert_true(tu_close_rel(ssrb[1], 2500.0 * (double)h->n / 2.0, 0.05));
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
        cmocka_unit_test(test_smooth_matches_the_continuous_stroke),
        cmocka_unit_test(test_smooth_converges_to_its_own_continuous_solution),
        cmocka_unit_test(test_smooth_jacobian_matches_central_differences),
        cmocka_unit_test(test_smooth_sums_and_ssr),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
