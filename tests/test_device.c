/* Device checks: the MFD and MR steps against independent GSL odeiv2
 * integrations of the continuous equations (piecewise-linear strokes, where
 * the MFD step is exact, and a sine, where both must converge), the MFD at
 * full voltage with k = c = 0 against lf_replay, trial/commit/revert, the
 * device files, and the refused effects. */
#include "testutil.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/csv.h"
#include "lugrefit/device.h"
#include "lugrefit/params.h"
#include "lugrefit/replay.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

/* Table 2 of the thesis (fits/README.md's reading) */
static const double P_MFD[LF_P_NBASE] = {5.0e7, 1.0e4, 6500.0, 1.6e5, 187152.0, 0.025};

/* the 200 kN MR damper of fits/mr-bouc-wen-200kN.json (Spencer et al. 1997
 * scaled by S = 161.5 in force) */
#define S_MR 161.5
static const lf_mr_params MR200 = {14000 * S_MR, 69500 * S_MR, 2100 * S_MR, 350 * S_MR,
                                   28300 * S_MR, 295 * S_MR,   4690 * S_MR, 500 * S_MR,
                                   0.143,        3.63e6,       3.63e6,      301.0,
                                   2.0,          190.0,        2.25};

static lf_paramset *make_set(const char *model, const double *base, const char *const *names,
                             const double *values, size_t nextra)
{
    return tu_paramset(model, base, names, values, nextra);
}

/* ---- the MFD at full voltage, k = c = 0, is the replay ------------------ */

static void check_equals_replay(const char *model, const char *const *names,
                                const double *values, size_t nextra)
{
    static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0,
                                           3.048e-3};
    char path[1024];
    lf_error err;
    lf_history *h;
    lf_paramset *ps = make_set(model, P13, names, values, nextra);
    lf_mfd_params mp = {0.0, 0.0, 12.0, 0.0, 0.0};
    lf_device *mfd = lf_device_mfd_new(ps, &mp, &err), *pas = lf_device_passive_new(ps, &err);
    lf_device_state *sm, *sp;
    double *R, emax = 0.0, epas = 0.0, pk;
    size_t i;
    assert_non_null(mfd);
    assert_non_null(pas);
    snprintf(path, sizeof path, "%s/datasets/friction-13kip.csv", tu_srcdir());
    h = lf_csv_read(path, NULL, &err);
    assert_non_null(h);
    /* a device steps with the exact zero-order hold: the linear replay */
    assert_int_equal(lf_history_set_between(h, LF_BETWEEN_LINEAR, &err), LF_OK);
    R = malloc(h->n * sizeof *R);
    assert_non_null(R);
    assert_int_equal(lf_replay(ps->model, ps->value, h, R, NULL, &err), LF_OK);
    sm = lf_device_state_alloc(mfd, &err);
    sp = lf_device_state_alloc(pas, &err);
    lf_device_state_reset(sm, h->x[0], 12.0);
    lf_device_state_reset(sp, h->x[0], 0.0);
    for (i = 1; i < h->n; i++) {
        double Fm, Fp, dx = h->x[i] - h->x[i - 1], dt = h->t[i] - h->t[i - 1];
        /* a trial that is reverted must leave no trace */
        assert_int_equal(lf_device_trial(sm, 3.0 * dx + 1e-4, dt, 6.0, NULL), LF_OK);
        lf_device_revert(sm);
        assert_int_equal(lf_device_trial(sm, dx, dt, 12.0, &Fm), LF_OK);
        assert_int_equal(lf_device_trial(sp, dx, dt, 0.0, &Fp), LF_OK);
        lf_device_commit(sm);
        lf_device_commit(sp);
        emax = fmax(emax, fabs(Fm - R[i]));
        epas = fmax(epas, fabs(Fp - R[i]));
    }
    pk = tu_max_abs(R, h->n);
    print_message("  %-22s MFD(12 V, k = c = 0) vs replay: %.2g of the peak; passive %.2g\n",
                  model, emax / pk, epas / pk);
    assert_true(emax <= 1e-12 * pk);
    assert_true(epas <= 1e-12 * pk);
    lf_device_state_free(sm);
    lf_device_state_free(sp);
    lf_device_free(mfd);
    lf_device_free(pas);
    lf_paramset_free(ps);
    lf_history_free(h);
    free(R);
}

static void test_mfd_full_voltage_is_the_replay(void **state)
{
    static const char *const th[] = {"fade", "tau"};
    static const double thv[] = {3e-6, 60.0};
    static const char *const bl[] = {"gap"};
    static const double blv[] = {5e-4};
    static const char *const fl[] = {"tau_lag", "asym"};
    static const double flv[] = {0.02, 0.05};
    (void)state;
    check_equals_replay("lugre", NULL, NULL, 0);
    check_equals_replay("lugre+thermal", th, thv, 2);
    check_equals_replay("lugre+backlash", bl, blv, 1);
    check_equals_replay("lugre+frictional-lag+asymmetry", fl, flv, 2);
}

/* ---- the MFD against odeiv2 -------------------------------------------- */

/* the interval the reference integrates: command volt (held), and the
 * piecewise-linear stroke x = x0 + v (t - t0) (or, sine = 1, A sin(w t)) */
typedef struct seg {
    double volt, x0, v, t0;
    int sine;
    double A, w;
} seg;

typedef struct mfd_ode {
    seg g; /* first: the shared driver sets it */
    const double *p;
    const lf_mfd_params *mp;
} mfd_ode;

static double ode_level(const mfd_ode *c, double veff)
{
    double r0 = c->mp->drag0 / c->p[LF_P_FC], u = veff / c->mp->vmax;
    u = u < 0 ? 0 : u > 1 ? 1 : u;
    return r0 + (1.0 - r0) * u;
}

static double ode_vel(const mfd_ode *c, double t)
{
    return c->g.sine ? c->g.A * c->g.w * cos(c->g.w * t) : c->g.v;
}

/* y = {z, V_eff} */
static int mfd_rhs(double t, const double y[], double dy[], void *params)
{
    const mfd_ode *c = params;
    double v = ode_vel(c, t), s = ode_level(c, c->mp->tau_v > 0 ? y[1] : c->g.volt);
    double q[LF_P_NBASE];
    memcpy(q, c->p, sizeof q);
    q[LF_P_FC] *= s;
    q[LF_P_FS] *= s;
    dy[0] = v - c->p[LF_P_SIGMA0] * fabs(v) * y[0] / lf_lugre_g(q, v);
    dy[1] = c->mp->tau_v > 0 ? (c->g.volt - y[1]) / c->mp->tau_v : 0.0;
    return GSL_SUCCESS;
}

static double mfd_force(const mfd_ode *c, double t, const double y[])
{
    double dy[2], v = ode_vel(c, t);
    double x = c->g.sine ? c->g.A * sin(c->g.w * t) : c->g.x0 + c->g.v * (t - c->g.t0);
    mfd_rhs(t, y, dy, (void *)c);
    return c->p[LF_P_SIGMA0] * y[0] + c->p[LF_P_SIGMA1] * dy[0] + c->p[LF_P_SIGMA2] * v +
           c->mp->k * x + c->mp->c * v;
}

/* command: 12 V, then 0 V from 0.4 s, then 6 V from 0.9 s */
static double command(double t) { return t < 0.4 ? 12.0 : t < 0.9 ? 0.0 : 6.0; }

/* max |F_device − F_ode| / max |F| over 1.6 s of the thesis sine sampled at
 * `rate`; piecewise-linear (the samples of the sine joined by lines) or the
 * sine itself */
/* max |F_device − F_ode| / max |F| over 1.6 s of the thesis sine sampled at
 * `rate`: the reference integrates sys (state y, context starting with a
 * seg) interval by interval with rk8pd, on the piecewise-linear stroke (the
 * samples of the sine joined by lines) or (sine) the sine itself; ref gives
 * its force; the device gets the same command, scaled by vscale */
static double device_vs_ode(const lf_device *d, gsl_odeiv2_system *sys, double *y, seg *g,
                            double (*ref)(void *ctx, double t, const double *y), double vscale,
                            double rate, double hstart, double epsabs, double epsrel)
{
    const double dur = 1.6;
    size_t n = (size_t)(rate * dur), i;
    double t = 0.0, emax = 0.0, pk = 0.0, xprev = 0.0, h = 1.0 / rate;
    lf_error err;
    lf_device_state *s = lf_device_state_alloc(d, &err);
    assert_non_null(s);
    lf_device_state_reset(s, 0.0, 12.0 * vscale);
    for (i = 1; i <= n; i++) {
        double ti = (double)i * h, x = g->A * sin(g->w * ti), F, R;
        gsl_odeiv2_driver *dr;
        g->volt = command(ti - 0.5 * h) * vscale;
        g->x0 = xprev;
        g->t0 = t;
        g->v = (x - xprev) / h;
        dr = gsl_odeiv2_driver_alloc_y_new(sys, gsl_odeiv2_step_rk8pd, hstart * h, epsabs, epsrel);
        assert_int_equal(gsl_odeiv2_driver_apply(dr, &t, ti, y), GSL_SUCCESS);
        gsl_odeiv2_driver_free(dr);
        t = ti;
        R = ref(sys->params, ti, y);
        assert_int_equal(lf_device_trial(s, x - xprev, h, g->volt, &F), LF_OK);
        lf_device_commit(s);
        emax = fmax(emax, fabs(F - R));
        pk = fmax(pk, fabs(R));
        xprev = x;
    }
    lf_device_state_free(s);
    return emax / pk;
}

static double mfd_ref(void *ctx, double t, const double *y) { return mfd_force(ctx, t, y); }

static double mfd_error(const lf_mfd_params *mp, double rate, int sine)
{
    mfd_ode c = {{12.0, 0, 0, 0, sine, 0.0152, 2 * M_PI * 0.66}, P_MFD, mp};
    gsl_odeiv2_system sys = {mfd_rhs, NULL, 2, &c};
    double y[2] = {0.0, 12.0}, e;
    lf_error err;
    lf_paramset *ps = make_set("lugre", P_MFD, NULL, NULL, 0);
    lf_device *d = lf_device_mfd_new(ps, mp, &err);
    assert_non_null(d);
    e = device_vs_ode(d, &sys, y, &c.g, mfd_ref, 1.0, rate, 1e-3, 1e-16, 1e-13);
    lf_device_free(d);
    lf_paramset_free(ps);
    return e;
}

static void test_mfd_matches_odeiv2(void **state)
{
    lf_mfd_params nolag = {2.0e5, 1.0e5, 12.0, 0.0, 2.0e4};
    lf_mfd_params lag = {2.0e5, 1.0e5, 12.0, 0.05, 0.0};
    double e1, e2, e3;
    (void)state;
    gsl_set_error_handler_off();
    /* piecewise-linear stroke, voltage steps, no lag: exact */
    e1 = mfd_error(&nolag, 500.0, 0);
    print_message("  MFD, piecewise-linear stroke, no lag, 500 Hz: %.3g of the peak\n", e1);
    assert_true(e1 < 1e-9);
    /* with the lag the levels move inside a step: the step is cut into
     * sub-steps over which the level changes by at most 0.5 %; the error is
     * set by that rule (first order in it), not by the step */
    e1 = mfd_error(&lag, 500.0, 0);
    e2 = mfd_error(&lag, 2000.0, 0);
    print_message("  MFD, piecewise-linear, tau_v = 50 ms: %.3g (500 Hz), %.3g (2 kHz)\n", e1, e2);
    assert_true(e1 < 2e-5 && e2 < 2e-5);
    /* the sine itself: the step holds the mean velocity of each interval */
    e1 = mfd_error(&lag, 500.0, 1);
    e2 = mfd_error(&lag, 2000.0, 1);
    e3 = mfd_error(&lag, 8000.0, 1);
    print_message("  MFD, sine: %.3g (500 Hz), %.3g (2 kHz), %.3g (8 kHz)\n", e1, e2, e3);
    assert_true(e2 < e1 / 2.5 && e3 < e2 / 2.5);
    assert_true(e3 < 2e-3);
}

/* ---- the MR damper against odeiv2 --------------------------------------- */

typedef struct mr_ode {
    seg g; /* first: the shared driver sets it */
    const lf_mr_params *m;
} mr_ode;

static double mr_x(const mr_ode *c, double t)
{
    return c->g.sine ? c->g.A * sin(c->g.w * t) : c->g.x0 + c->g.v * (t - c->g.t0);
}
static double mr_v(const mr_ode *c, double t)
{
    return c->g.sine ? c->g.A * c->g.w * cos(c->g.w * t) : c->g.v;
}

/* y = {z, y, u}: the continuous equations, written from Spencer et al. (1997) */
static int mr_rhs(double t, const double y[], double dy[], void *params)
{
    const mr_ode *c = params;
    const lf_mr_params *m = c->m;
    double u = y[2], x = mr_x(c, t), xd = mr_v(c, t);
    double al = m->alpha_a + m->alpha_b * u, c0 = m->c0a + m->c0b * u, c1 = m->c1a + m->c1b * u;
    double yd = (al * y[0] + c0 * xd + m->k0 * (x - y[1])) / (c0 + c1), r = xd - yd;
    dy[0] = -m->gamma * fabs(r) * y[0] * pow(fabs(y[0]), m->n - 1) -
            m->beta * r * pow(fabs(y[0]), m->n) + m->A * r;
    dy[1] = yd;
    dy[2] = -m->eta * (u - c->g.volt);
    return GSL_SUCCESS;
}

static double mr_ref(void *ctx, double t, const double *y)
{
    mr_ode *c = ctx;
    double dy[3];
    mr_rhs(t, y, dy, c);
    return (c->m->c1a + c->m->c1b * y[2]) * dy[1] + c->m->k1 * (mr_x(c, t) - c->m->x0);
}

static double mr_error(double rate, int sine)
{
    mr_ode c = {{0, 0, 0, 0, sine, 0.0152, 2 * M_PI * 0.66}, &MR200};
    gsl_odeiv2_system sys = {mr_rhs, NULL, 3, &c};
    double y[3] = {0.0, 0.0, MR200.vmax}, e;
    lf_error err;
    lf_device *d = lf_device_mr_new(&MR200, &err);
    assert_non_null(d);
    e = device_vs_ode(d, &sys, y, &c.g, mr_ref, MR200.vmax / 12.0, rate, 1e-4, 1e-15, 1e-12);
    lf_device_free(d);
    return e;
}

static void test_mr_matches_odeiv2(void **state)
{
    double e1, e2, e3;
    (void)state;
    gsl_set_error_handler_off();
    /* same piecewise-linear stroke: only the sub-stepped RK4 differs */
    e1 = mr_error(200.0, 0);
    e2 = mr_error(1000.0, 0);
    print_message("  MR, piecewise-linear stroke: %.3g (200 Hz), %.3g (1 kHz) of the peak\n", e1,
                  e2);
    assert_true(e1 < 1e-7 && e2 < 1e-7);
    /* the sine itself: converges as the steps shrink */
    e1 = mr_error(500.0, 1);
    e2 = mr_error(2000.0, 1);
    e3 = mr_error(8000.0, 1);
    print_message("  MR, sine: %.3g (500 Hz), %.3g (2 kHz), %.3g (8 kHz)\n", e1, e2, e3);
    assert_true(e2 < e1 / 2.5 && e3 < e2 / 2.5);
    assert_true(e3 < 2e-3);
}

/* ---- files, refusals, semantics ------------------------------------------ */

static void test_device_files(void **state)
{
    char path[1024], *text;
    lf_error err;
    lf_device *d, *d2;
    (void)state;
    /* the legacy Table 2 file reads as an MFD */
    snprintf(path, sizeof path, "%s/fits/thesis-table2-mfd200.json", tu_srcdir());
    d = lf_device_read(path, NULL, &err);
    assert_non_null(d);
    assert_int_equal(lf_device_kind_of(d), LF_DEVICE_MFD);
    assert_true(lf_device_mfd(d)->k == 2e5 && lf_device_mfd(d)->c == 1e5);
    assert_true(lf_device_vmax(d) == 12.0);
    assert_string_equal(lf_device_model(d), "mfd");
    assert_int_equal(lf_device_set_note(d, "k", "Table 2", &err), LF_OK);
    assert_int_equal(lf_device_set_note(d, "nonsense", "x", &err), LF_EUSAGE);
    text = lf_device_dump(d, &err);
    assert_non_null(text);
    assert_non_null(strstr(text, "\"model\": \"mfd\""));
    assert_non_null(strstr(text, "\"from\": \"Table 2\""));
    d2 = lf_device_parse(text, "dump", NULL, &err);
    assert_non_null(d2);
    assert_true(lf_device_friction(d2)->value[LF_P_SIGMA0] == 5e7);
    assert_true(lf_device_mfd(d2)->c == 1e5 && lf_device_mfd(d2)->vmax == 12.0);
    free(text);
    lf_device_free(d2);
    lf_device_free(d);
    /* the shipped MR damper */
    snprintf(path, sizeof path, "%s/fits/mr-bouc-wen-200kN.json", tu_srcdir());
    d = lf_device_read(path, NULL, &err);
    if (!d)
        print_message("%s\n", err.msg);
    assert_non_null(d);
    assert_int_equal(lf_device_kind_of(d), LF_DEVICE_MR);
    assert_true(tu_close_rel(lf_device_mr(d)->alpha_a, MR200.alpha_a, 1e-12));
    assert_true(lf_device_mr(d)->eta == 190.0);
    text = lf_device_dump(d, &err);
    d2 = lf_device_parse(text, "dump", NULL, &err);
    assert_non_null(d2);
    assert_memory_equal(lf_device_mr(d), lf_device_mr(d2), sizeof(lf_mr_params));
    free(text);
    lf_device_free(d2);
    lf_device_free(d);
    /* errors name the parameter */
    d = lf_device_parse("{\"format\":\"lugrefit-params/1\",\"model\":\"mfd\",\"parameters\":{"
                        "\"sigma0\":5e7,\"sigma1\":1e4,\"sigma2\":6500,\"Fc\":1.6e5,"
                        "\"Fs\":1.8e5,\"vs\":0.025,\"k\":2e5,\"vmax\":12}}",
                        "x.json", NULL, &err);
    assert_null(d);
    assert_int_equal(err.status, LF_EDATA);
    assert_non_null(strstr(err.msg, "'c'"));
    d = lf_device_parse("{\"format\":\"lugrefit-params/1\",\"model\":\"mfd\",\"parameters\":{"
                        "\"sigma0\":5e7,\"sigma1\":1e4,\"sigma2\":6500,\"Fc\":1.6e5,"
                        "\"Fs\":1.8e5,\"vs\":0.025,\"k\":{\"value\":200,\"unit\":\"kN/m\"},"
                        "\"c\":1e5,\"vmax\":12}}",
                        "x.json", NULL, &err);
    assert_null(d);
    assert_non_null(strstr(err.msg, "kN/m"));
}

static void test_refused_effects(void **state)
{
    static const char *const nm[] = {"delay"};
    static const double dv[] = {0.005};
    static const char *const im[] = {"mass"};
    static const double iv[] = {100.0};
    lf_error err;
    lf_paramset *a = make_set("lugre+sensor-delay", P_MFD, nm, dv, 1);
    lf_paramset *b = make_set("lugre+inertia", P_MFD, im, iv, 1);
    (void)state;
    assert_null(lf_device_passive_new(a, &err));
    assert_int_equal(err.status, LF_EUSAGE);
    assert_non_null(strstr(err.msg, "sensor-delay"));
    assert_null(lf_device_passive_new(b, &err));
    assert_non_null(strstr(err.msg, "inertia"));
    lf_paramset_free(a);
    lf_paramset_free(b);
}

static void test_trial_semantics(void **state)
{
    lf_error err;
    lf_device *d = lf_device_mr_new(&MR200, &err);
    lf_device_state *s = lf_device_state_alloc(d, &err);
    lf_device_vars a, b;
    double F1, F2, F3, k;
    (void)state;
    assert_int_equal(lf_device_trial(s, 1e-4, 1e-3, 1.0, &F1), LF_OK);
    assert_int_equal(lf_device_trial(s, 5e-4, 1e-3, 2.0, &F2), LF_OK);
    assert_int_equal(lf_device_trial(s, 1e-4, 1e-3, 1.0, &F3), LF_OK);
    assert_true(F1 == F3 && F1 != F2); /* each trial starts from the committed state */
    k = lf_device_tangent(s);
    assert_true(isfinite(k) && k > 0.0);
    lf_device_get(s, 1, &a);
    lf_device_get(s, 0, &b);
    assert_true(a.x == 1e-4 && b.x == 0.0);
    lf_device_commit(s);
    lf_device_get(s, 0, &b);
    assert_true(b.x == 1e-4 && b.force == F1);
    assert_int_equal(lf_device_trial(s, 1e-4, 0.0, 1.0, &F1), LF_EDATA);
    assert_int_equal(lf_device_trial(s, NAN, 1e-3, 1.0, &F1), LF_EDATA);
    lf_device_state_free(s);
    lf_device_free(d);
}


/* ---- the similarity law --------------------------------------------------- */

static void test_similarity_law(void **state)
{
    static const char *const nm[] = {"fade", "tau", "gap", "asym", "tau_lag"};
    static const double vv[] = {3e-6, 60.0, 5e-4, 0.05, 0.02};
    lf_scale_factors one = {1.0, 1.0, 1.0}, f = {3.7, 0.2, 5.1}, inv = {1 / 3.7, 1 / 0.2, 1 / 5.1};
    lf_paramset *ps = make_set("lugre+thermal+backlash+asymmetry+frictional-lag", P_MFD, nm, vv, 5);
    lf_paramset *a, *b;
    lf_error err;
    double k;
    size_t i;
    (void)state;
    a = lf_scale_params(ps, &one, &err);
    assert_non_null(a);
    assert_memory_equal(a->value, ps->value, ps->model->np * sizeof *ps->value);
    lf_paramset_free(a);
    a = lf_scale_params(ps, &f, &err);
    assert_non_null(a);
    /* by dimension: sigma0 lF/lx, sigma1 lF/lv, vs lv, fade 1/(lF lx), tau lx/lv, gap lx */
    assert_true(tu_close_rel(a->value[LF_P_SIGMA0], ps->value[LF_P_SIGMA0] * 3.7 / 0.2, 1e-15));
    assert_true(tu_close_rel(a->value[LF_P_SIGMA1], ps->value[LF_P_SIGMA1] * 3.7 / 5.1, 1e-15));
    assert_true(tu_close_rel(a->value[LF_P_FS], ps->value[LF_P_FS] * 3.7, 1e-15));
    assert_true(tu_close_rel(a->value[LF_P_VS], ps->value[LF_P_VS] * 5.1, 1e-15));
    assert_true(tu_close_rel(a->value[lf_model_index(a->model, "fade")], 3e-6 / (3.7 * 0.2), 1e-15));
    assert_true(tu_close_rel(a->value[lf_model_index(a->model, "tau")], 60.0 * 0.2 / 5.1, 1e-15));
    assert_true(tu_close_rel(a->value[lf_model_index(a->model, "gap")], 5e-4 * 0.2, 1e-15));
    assert_true(a->value[lf_model_index(a->model, "asym")] == 0.05);
    b = lf_scale_params(a, &inv, &err);
    assert_non_null(b);
    for (i = 0; i < ps->model->np; i++)
        assert_true(tu_close_rel(b->value[i], ps->value[i], 1e-15));
    assert_int_equal(lf_scale_unit_factor("N/(m.V)", &f, &k, &err), LF_OK);
    assert_true(tu_close_rel(k, 3.7 / 0.2, 1e-15));
    assert_int_equal(lf_scale_unit_factor("kg", &f, &k, &err), LF_OK);
    assert_true(tu_close_rel(k, 3.7 * (0.2 / 5.1) * (0.2 / 5.1) / 0.2, 1e-15));
    assert_int_equal(lf_scale_unit_factor("furlong", &f, &k, &err), LF_EUSAGE);
    lf_paramset_free(a);
    lf_paramset_free(b);
    lf_paramset_free(ps);
}

/* ---- designing an MFD: its parts scale with it, the rating is met -------- */

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

static void test_mfd_design_parts(void **state)
{
    lf_paramset *ps = make_set("lugre", P_MFD, NULL, NULL, 0);
    lf_mfd_params in = {2e5, 5e4, 12.0, 0.02, 1000.0};
    lf_mfd_design ds, back;
    lf_device *d, *d2;
    lf_error err;
    (void)state;
    /* factor 1: the parts of the MFD are kept, bit for bit */
    lf_mfd_design_init(&ds, ps);
    ds.from = &in;
    d = lf_mfd_design_solve(&ds, &err);
    assert_non_null(d);
    assert_memory_equal(lf_device_mfd(d), &in, sizeof in);
    lf_device_free(d);
    /* scaled: k x lF/lx, c x lF/lv, tau_v x lx/lv, drag0 x lF, vmax kept; and back */
    lf_mfd_design_init(&ds, ps);
    ds.from = &in;
    ds.f.force = 2.5;
    ds.f.length = 3.0;
    ds.f.velocity = 0.5;
    d = lf_mfd_design_solve(&ds, &err);
    assert_non_null(d);
    assert_true(tu_close_rel(lf_device_mfd(d)->k, 2e5 * 2.5 / 3.0, 1e-15));
    assert_true(tu_close_rel(lf_device_mfd(d)->c, 5e4 * 2.5 / 0.5, 1e-15));
    assert_true(tu_close_rel(lf_device_mfd(d)->tau_v, 0.02 * 3.0 / 0.5, 1e-15));
    assert_true(tu_close_rel(lf_device_mfd(d)->drag0, 1000.0 * 2.5, 1e-15));
    assert_true(lf_device_mfd(d)->vmax == 12.0);
    lf_mfd_design_init(&back, lf_device_friction(d));
    back.from = lf_device_mfd(d);
    back.f.force = 1 / 2.5;
    back.f.length = 1 / 3.0;
    back.f.velocity = 1 / 0.5;
    d2 = lf_mfd_design_solve(&back, &err);
    assert_non_null(d2);
    assert_true(tu_close_rel(lf_device_mfd(d2)->k, in.k, 1e-15));
    assert_true(tu_close_rel(lf_device_mfd(d2)->c, in.c, 1e-15));
    assert_true(tu_close_rel(lf_device_mfd(d2)->tau_v, in.tau_v, 1e-15));
    assert_true(tu_close_rel(lf_device_mfd(d2)->drag0, in.drag0, 1e-15));
    lf_device_free(d2);
    lf_device_free(d);
    /* a part given replaces the input's */
    lf_mfd_design_init(&ds, ps);
    ds.from = &in;
    ds.parts.c = 7.0;
    d = lf_mfd_design_solve(&ds, &err);
    assert_non_null(d);
    assert_true(lf_device_mfd(d)->c == 7.0 && lf_device_mfd(d)->k == in.k);
    lf_device_free(d);
    lf_paramset_free(ps);
}

/* The rating: with lx = lv = 1 the friction element's force scales exactly
 * with lF, so over the test's sine F(t) = lF a(t) + k x(t) + c v(t) with a
 * the element's own loop at lF = 1 (k = c = 0).  The lF that makes max|F|
 * the rating, found on those arrays by bisection, must be the design's. */
static void test_mfd_design_rating(void **state)
{
    lf_paramset *ps = make_set("lugre", P13, NULL, NULL, 0);
    lf_mfd_params bare = {0.0, 0.0, 12.0, 0.0, 0.0};
    lf_mfd_design ds;
    lf_device *d, *d1;
    lf_loop l;
    lf_error err;
    double lo = 0.1, hi = 10.0, k = 2e5, c = 5e4, R = 2e5, pf, pz;
    size_t i;
    int it;
    (void)state;
    lf_mfd_design_init(&ds, ps);
    ds.parts.k = k;
    ds.parts.c = c;
    ds.rating = R;
    d = lf_mfd_design_solve(&ds, &err);
    assert_non_null(d);
    assert_true(tu_close_rel(ds.peak_full, R, 1e-9));
    assert_int_equal(lf_device_rating(d, NULL, &pf, &pz, &err), LF_OK);
    assert_true(tu_close_rel(pf, R, 1e-9));
    /* the independent root */
    d1 = lf_device_mfd_new(ps, &bare, &err);
    assert_non_null(d1);
    assert_int_equal(lf_device_loop(d1, 12.0, NULL, &l, &err), LF_OK);
    for (it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi), pk = 0.0;
        for (i = 1; i < l.n; i++)
            pk = fmax(pk, fabs(mid * l.F[i] + k * l.x[i] + c * l.v[i]));
        if (pk < R)
            lo = mid;
        else
            hi = mid;
    }
    print_message("    rating 200 kN: lF %.12g (design) vs %.12g (bisection on the lF = 1 "
                  "loop); 0 V peak %.4g kN\n",
                  ds.f.force, 0.5 * (lo + hi), pz / 1e3);
    assert_true(tu_close_rel(ds.f.force, 0.5 * (lo + hi), 1e-8));
    lf_loop_free(&l);
    lf_device_free(d1);
    lf_device_free(d);
    /* a rating the spring alone exceeds is refused with the reason */
    lf_mfd_design_init(&ds, ps);
    ds.parts.k = 1e9;
    ds.rating = R;
    assert_null(lf_mfd_design_solve(&ds, &err));
    assert_int_equal(err.status, LF_EUSAGE);
    assert_non_null(strstr(err.msg, "leaves nothing"));
    /* 20 kN at 0 V with the Table 2 element: k, c solved in the rating test */
    lf_paramset_free(ps);
    ps = make_set("lugre", P_MFD, NULL, NULL, 0);
    lf_mfd_design_init(&ds, ps);
    ds.zero_volt_force = 2e4;
    d = lf_mfd_design_solve(&ds, &err);
    assert_non_null(d);
    assert_true(tu_close_rel(ds.peak_zero, 2e4, 1e-9));
    assert_true(tu_close_rel(lf_device_mfd(d)->k, 2.0 * lf_device_mfd(d)->c, 1e-15));
    lf_device_free(d);
    lf_paramset_free(ps);
}

/* the loops run to a settled cycle: the MR damper's slow internal mode */
static void test_loops_settle(void **state)
{
    lf_device *mr;
    lf_loop a, b;
    lf_loops_options o;
    lf_error err;
    (void)state;
    mr = lf_device_mr_new(&MR200, &err);
    assert_non_null(mr);
    lf_loops_default_options(&o);
    assert_int_equal(lf_device_loop(mr, 0.0, &o, &a, &err), LF_OK);
    assert_true(a.settled && a.cycles > 3 && a.change < 1e-5);
    o.cycles = 3;
    assert_int_equal(lf_device_loop(mr, 0.0, &o, &b, &err), LF_OK);
    assert_int_equal(b.cycles, 3);
    assert_false(b.settled); /* 3 cycles are not enough at 0 V */
    lf_loop_free(&b);
    o.cycles = a.cycles + 30;
    assert_int_equal(lf_device_loop(mr, 0.0, &o, &b, &err), LF_OK);
    print_message("    MR at 0 V: settled after %zu cycles (change %.2g), peak %.6g kN; after "
                  "%zu cycles %.6g kN\n",
                  a.cycles, a.change, a.peak / 1e3, b.cycles, b.peak / 1e3);
    /* 30 cycles more move the settled peak by less than 1e-4 */
    assert_true(tu_close_rel(a.peak, b.peak, 1e-4));
    lf_loop_free(&a);
    lf_loop_free(&b);
    lf_device_free(mr);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mfd_full_voltage_is_the_replay),
        cmocka_unit_test(test_mfd_matches_odeiv2),
        cmocka_unit_test(test_mr_matches_odeiv2),
        cmocka_unit_test(test_device_files),
        cmocka_unit_test(test_refused_effects),
        cmocka_unit_test(test_trial_semantics),
        cmocka_unit_test(test_similarity_law),
        cmocka_unit_test(test_mfd_design_parts),
        cmocka_unit_test(test_mfd_design_rating),
        cmocka_unit_test(test_loops_settle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
