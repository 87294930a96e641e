/* Effect checks.
 *
 * For every effect of the built-in catalogue (looping over the registry, so
 * a new effect is covered the day it is registered):
 *   - at its null values the replay equals the plain LuGre replay to 1e-12
 *     (relative to the force range) on the thesis-like synthetic stroke;
 *   - at its typical values it moves the force by more than 1 N rms;
 *   - "lugre+NAME" parses and the effect's parameters follow the six base
 *     ones, in the effect's order, with its names.
 * Then an independent check of each effect's form: exact added terms
 * (spring, inertia, offset), the resampled force (sensor-delay, regular and
 * irregular sampling), steady sliding against the closed-form force
 * (stribeck-shape, nonlinear-viscous, asymmetry, position), GSL odeiv2
 * integrations of the coupled ODEs (thermal, frictional-lag), the play
 * clearance (backlash) and the micro-damping factor (sigma1-velocity). */
#include "testutil.h"

#include <gsl/gsl_errno.h>
#include <gsl/gsl_odeiv2.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#include "lugrefit/effect.h"
#include "lugrefit/history.h"
#include "lugrefit/model.h"
#include "lugrefit/replay.h"
#include "lugrefit/synth.h"

/* The 13-kip friction device of the thesis (Table 1). */
static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

/* ---- helpers ---------------------------------------------------------- */

static double *dalloc(size_t n)
{
    double *a = calloc(n ? n : 1, sizeof *a);
    assert_non_null(a);
    return a;
}

/* The thesis-like synthetic stroke (50 s at 200 Hz, ±0.2 in). */
static lf_history *thesis_history(void)
{
    lf_error err = {0};
    lf_model *m = lf_model_alloc("lugre", &err);
    lf_synth_options opt;
    lf_history *truth = NULL, *rec;
    assert_non_null(m);
    lf_synth_default_options(&opt);
    opt.program = "thesis";
    rec = lf_synth_make(m, P13, &opt, &truth, &err);
    if (!rec)
        print_error("lf_synth_make: %s\n", err.msg);
    assert_non_null(rec);
    assert_non_null(truth);
    lf_history_free(rec);
    lf_model_free(m);
    return truth;
}

/* A history from a stroke function sampled at the given times.  The
 * strokes made here are piecewise linear (ramps, a triangle, steps of
 * velocity), so the linear between-sample model is their exact one. */
static lf_history *history_from(const double *t, const double *x, size_t n)
{
    lf_history *h = lf_history_alloc(n, 1, NULL);
    size_t i;
    assert_non_null(h);
    for (i = 0; i < n; i++) {
        h->t[i] = t[i];
        h->x[i] = h->x_raw[i] = x[i];
    }
    assert_int_equal(lf_history_difference(h, NULL), LF_OK);
    h->between = LF_BETWEEN_LINEAR;
    return h;
}

/* Constant velocity V from x0, `rate` Hz for `dur` s. */
static lf_history *constant_velocity(double V, double x0, double rate, double dur)
{
    size_t n = (size_t)(rate * dur + 0.5) + 1, i;
    double *t = dalloc(n), *x = dalloc(n);
    lf_history *h;
    for (i = 0; i < n; i++) {
        t[i] = (double)i / rate;
        x[i] = x0 + V * t[i];
    }
    h = history_from(t, x, n);
    free(t);
    free(x);
    return h;
}

static lf_model *model_or_fail(const lf_registry *reg, const char *spec)
{
    lf_error err = {0};
    lf_model *m = lf_model_alloc_with(reg, spec, &err);
    if (!m)
        print_error("model '%s': %s\n", spec, err.msg);
    assert_non_null(m);
    return m;
}

/* Base parameters `base` (NULL: P13), every effect parameter at its null
 * value. */
static void null_params(const lf_model *m, const double *base, double *p)
{
    size_t j;
    for (j = 0; j < m->np; j++)
        p[j] = j < LF_P_NBASE ? (base ? base : P13)[j] : m->param[j].null_value;
}

static void set_param(const lf_model *m, double *p, const char *name, double v)
{
    int j = lf_model_index(m, name);
    if (j < 0)
        print_error("model %s has no parameter %s\n", m->name, name);
    assert_true(j >= 0);
    p[j] = v;
}

static void replay_or_fail(const lf_model *m, const double *p, const lf_history *h, double *F,
                           double *z)
{
    lf_error err = {0};
    int rc = lf_replay(m, p, h, F, z, &err);
    if (rc != LF_OK)
        print_error("replay %s: %s\n", m->name, err.msg);
    assert_int_equal(rc, LF_OK);
}

/* max |a - b| / max |b| */
static double max_rel_diff(const double *a, const double *b, size_t n)
{
    double e = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        e = fmax(e, fabs(a[i] - b[i]));
    return e / fmax(tu_max_abs(b, n), 1e-300);
}

static double rms_diff(const double *a, const double *b, size_t n)
{
    double s = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        s += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(s / (double)n);
}

/* The base Stribeck curve with exponent delta. */
static double g_delta(const double *p, double v, double delta)
{
    return p[LF_P_FC] + (p[LF_P_FS] - p[LF_P_FC]) * exp(-pow(fabs(v / p[LF_P_VS]), delta));
}

/* ---- every effect ----------------------------------------------------- */

static void test_null_values_reproduce_lugre(void **state)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_history *h = thesis_history();
    lf_model *base = model_or_fail(reg, "lugre");
    double *F0 = dalloc(h->n), *F = dalloc(h->n), p[LF_MODEL_MAX_PARAMS];
    size_t k, n;
    (void)state;
    assert_non_null(reg);
    n = lf_registry_count(reg);
    assert_int_equal(n, 12);
    replay_or_fail(base, P13, h, F0, NULL);
    for (k = 0; k < n; k++) {
        const lf_effect_type *e = lf_registry_get(reg, k);
        char spec[128];
        lf_model *m;
        double d;
        snprintf(spec, sizeof spec, "lugre+%s", e->name);
        m = model_or_fail(reg, spec);
        null_params(m, NULL, p);
        replay_or_fail(m, p, h, F, NULL);
        d = max_rel_diff(F, F0, h->n);
        print_message("  %-18s null: max |dF| / max |F| = %.3g\n", e->name, d);
        assert_true(d <= 1e-12);
        lf_model_free(m);
    }
    lf_model_free(base);
    lf_history_free(h);
    lf_registry_free(reg);
    free(F0);
    free(F);
}

static void test_all_effects_at_once(void **state)
{
    /* the twelve together: null = base; typical values give a finite force */
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_history *h = thesis_history();
    lf_model *base = model_or_fail(reg, "lugre"), *m;
    double *F0 = dalloc(h->n), *F = dalloc(h->n), p[LF_MODEL_MAX_PARAMS];
    char spec[256] = "lugre";
    size_t k, i;
    (void)state;
    for (k = 0; k < lf_registry_count(reg); k++) {
        strcat(spec, "+");
        strcat(spec, lf_registry_get(reg, k)->name);
    }
    m = model_or_fail(reg, spec);
    assert_int_equal(m->n_effects, lf_registry_count(reg));
    replay_or_fail(base, P13, h, F0, NULL);
    null_params(m, NULL, p);
    replay_or_fail(m, p, h, F, NULL);
    assert_true(max_rel_diff(F, F0, h->n) <= 1e-12);
    for (i = LF_P_NBASE; i < m->np; i++)
        p[i] = m->param[i].typical;
    replay_or_fail(m, p, h, F, NULL);
    for (i = 0; i < h->n; i++)
        assert_true(isfinite(F[i]));
    lf_model_free(m);
    lf_model_free(base);
    lf_history_free(h);
    lf_registry_free(reg);
    free(F0);
    free(F);
}

static void test_typical_values_move_the_force(void **state)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_history *h = thesis_history();
    lf_model *base = model_or_fail(reg, "lugre");
    double *F0 = dalloc(h->n), *F = dalloc(h->n), p[LF_MODEL_MAX_PARAMS];
    size_t k, j;
    int bad = 0;
    (void)state;
    replay_or_fail(base, P13, h, F0, NULL);
    for (k = 0; k < lf_registry_count(reg); k++) {
        const lf_effect_type *e = lf_registry_get(reg, k);
        char spec[128];
        lf_model *m;
        double r;
        int moved = 0;
        snprintf(spec, sizeof spec, "lugre+%s", e->name);
        m = model_or_fail(reg, spec);
        null_params(m, NULL, p);
        for (j = 0; j < e->np; j++) {
            p[LF_P_NBASE + j] = e->param[j].typical;
            if (e->param[j].typical != e->param[j].null_value)
                moved = 1;
        }
        replay_or_fail(m, p, h, F, NULL);
        r = rms_diff(F, F0, h->n);
        print_message("  %-18s typical: rms change %.4g N%s\n", e->name, r,
                      moved ? "" : " (every typical value equals its null value)");
        if (!moved || !(r > 1.0)) {
            print_error("  %s: the typical values do not move the force (> 1 N rms)\n",
                        e->name);
            bad++;
        }
        lf_model_free(m);
    }
    assert_int_equal(bad, 0);
    lf_model_free(base);
    lf_history_free(h);
    lf_registry_free(reg);
    free(F0);
    free(F);
}

static void test_model_strings_append_parameters(void **state)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    size_t k, j;
    (void)state;
    for (k = 0; k < lf_registry_count(reg); k++) {
        const lf_effect_type *e = lf_registry_get(reg, k);
        char spec[128];
        lf_model *m, *m2;
        assert_int_equal(e->abi, LF_EFFECT_ABI);
        assert_non_null(e->summary);
        assert_non_null(e->equations);
        assert_non_null(e->explanation);
        assert_true(e->nstate <= LF_EFFECT_MAX_STATES);
        snprintf(spec, sizeof spec, "lugre+%s", e->name);
        m = model_or_fail(reg, spec);
        assert_string_equal(m->name, spec);
        assert_int_equal(m->n_effects, 1);
        assert_ptr_equal(m->etype[0], e);
        assert_int_equal(m->eoffset[0], LF_P_NBASE);
        assert_int_equal(m->np, LF_P_NBASE + e->np);
        for (j = 0; j < e->np; j++) {
            const lf_param_info *q = &e->param[j];
            assert_string_equal(m->param[LF_P_NBASE + j].name, q->name);
            assert_string_equal(m->param[LF_P_NBASE + j].unit, q->unit);
            assert_int_equal(lf_model_index(m, q->name), (int)(LF_P_NBASE + j));
            assert_true(q->lo <= q->null_value && q->null_value <= q->hi);
            assert_true(q->lo <= q->typical && q->typical <= q->hi);
            assert_non_null(q->meaning);
        }
        /* the built-in catalogue parses the same string without a registry */
        m2 = lf_model_alloc(spec, NULL);
        assert_non_null(m2);
        assert_int_equal(m2->np, m->np);
        /* with a second effect, its parameters follow */
        lf_model_free(m2);
        snprintf(spec, sizeof spec, "lugre+%s+%s", e->name,
                 strcmp(e->name, "offset") ? "offset" : "spring");
        m2 = model_or_fail(reg, spec);
        assert_int_equal(m2->n_effects, 2);
        assert_int_equal(m2->eoffset[1], LF_P_NBASE + e->np);
        assert_string_equal(m2->param[LF_P_NBASE + e->np].name,
                            strcmp(e->name, "offset") ? "F0" : "k_par");
        lf_model_free(m2);
        lf_model_free(m);
    }
    {
        lf_error err = {0};
        assert_null(lf_model_alloc_with(reg, "lugre+backlash+backlash", &err));
        assert_int_equal(err.status, LF_EUSAGE);
        assert_null(lf_model_alloc_with(reg, "lugre+no-such-effect", &err));
        assert_int_equal(err.status, LF_EUSAGE);
    }
    lf_registry_free(reg);
}

/* ---- output terms: spring, inertia, offset ----------------------------- */

/* F(effect at value) - F(plain lugre), on the thesis stroke. */
static void added_force(const lf_history *h, const char *effect, const char *param, double value,
                        double *dF)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    char spec[64];
    lf_model *b = model_or_fail(reg, "lugre"), *m;
    double p[LF_MODEL_MAX_PARAMS], *F0 = dalloc(h->n);
    size_t i;
    snprintf(spec, sizeof spec, "lugre+%s", effect);
    m = model_or_fail(reg, spec);
    null_params(m, NULL, p);
    set_param(m, p, param, value);
    replay_or_fail(b, P13, h, F0, NULL);
    replay_or_fail(m, p, h, dF, NULL);
    for (i = 0; i < h->n; i++)
        dF[i] -= F0[i];
    lf_model_free(m);
    lf_model_free(b);
    lf_registry_free(reg);
    free(F0);
}

static void test_spring_adds_k_x(void **state)
{
    lf_history *h = thesis_history();
    double *dF = dalloc(h->n), k = 2.5e6, tol = 1e-12 * 7e4;
    size_t i;
    (void)state;
    added_force(h, "spring", "k_par", k, dF);
    for (i = 0; i < h->n; i++)
        assert_true(fabs(dF[i] - k * h->x[i]) <= tol);
    lf_history_free(h);
    free(dF);
}

static void test_offset_adds_f0(void **state)
{
    lf_history *h = thesis_history();
    double *dF = dalloc(h->n), F0 = -1234.5, tol = 1e-12 * 7e4;
    size_t i;
    (void)state;
    added_force(h, "offset", "F0", F0, dF);
    for (i = 0; i < h->n; i++)
        assert_true(fabs(dF[i] - F0) <= tol);
    lf_history_free(h);
    free(dF);
}

/* The acceleration the replay uses at t[i]: linear, the second difference
 * of x on an irregular grid; smooth, the spline's second derivative
 * (2u[i-1] + 4u[i] − 6v[i])/h at the end of interval i (at t[0] the start
 * of interval 1, (−4u[0] − 2u[1] + 6v[1])/h). */
static double accel(const lf_history *h, size_t i)
{
    size_t n = h->n;
    if (h->between == LF_BETWEEN_SMOOTH) {
        if (i == 0)
            return (-4.0 * h->u[0] - 2.0 * h->u[1] + 6.0 * h->v[1]) / (h->t[1] - h->t[0]);
        return (2.0 * h->u[i - 1] + 4.0 * h->u[i] - 6.0 * h->v[i]) / (h->t[i] - h->t[i - 1]);
    }
    if (i == 0)
        i = 1;
    if (i >= n - 1)
        i = n - 2;
    return 2.0 *
           ((h->x[i + 1] - h->x[i]) / (h->t[i + 1] - h->t[i]) -
            (h->x[i] - h->x[i - 1]) / (h->t[i] - h->t[i - 1])) /
           (h->t[i + 1] - h->t[i - 1]);
}

static void test_inertia_adds_m_a(void **state)
{
    lf_history *h = thesis_history();
    double *dF = dalloc(h->n), m = 750.0, tol = 1e-12 * 7e4;
    size_t i;
    int b;
    (void)state;
    for (b = 0; b < 2; b++) {
        h->between = b ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH;
        added_force(h, "inertia", "mass", m, dF);
        for (i = 0; i < h->n; i++)
            assert_true(fabs(dF[i] - m * accel(h, i)) <= tol);
    }
    lf_history_free(h);
    free(dF);

    /* and on a sine the acceleration is -A w^2 sin(w t), in both models */
    for (b = 0; b < 2; b++) {
        double rate = 2000.0, A = 0.005, f = 2.0, w = 2 * M_PI * f, emax = 0.0;
        size_t n = 4001;
        double *t = dalloc(n), *x = dalloc(n);
        for (i = 0; i < n; i++) {
            t[i] = (double)i / rate;
            x[i] = A * sin(w * t[i]);
        }
        h = history_from(t, x, n);
        h->between = b ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH;
        dF = dalloc(n);
        added_force(h, "inertia", "mass", m, dF);
        for (i = 1; i + 1 < n; i++)
            emax = fmax(emax, fabs(dF[i] - m * (-A * w * w * sin(w * t[i]))));
        print_message("  inertia on a 2 Hz sine (%s): max |dF - m*a| = %.3g N of %.3g N\n",
                      lf_between_name(h->between), emax, m * A * w * w);
        assert_true(emax < 1e-4 * m * A * w * w);
        free(t);
        free(x);
        free(dF);
        lf_history_free(h);
    }
}

/* ---- sensor-delay ----------------------------------------------------- */

/* The replay evaluates the model force at t − delay inside the interval.
 * On a piecewise-linear stroke (the linear model) that is exactly the base
 * replay of the same stroke sampled at the union of the sample times and
 * the shifted ones (the update is exact under resampling); outside the
 * record the force is held.  In either model a delay of k whole samples
 * (uniform sampling) shifts the series by k. */
static void check_delay(const lf_history *h, double d)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *b = model_or_fail(reg, "lugre"), *m = model_or_fail(reg, "lugre+sensor-delay");
    double p[LF_MODEL_MAX_PARAMS], *F0 = dalloc(h->n), *F = dalloc(h->n), e = 0.0, fm;
    size_t n = h->n, i, j = 0, k = 0, nu = 0, *at = calloc(n, sizeof *at);
    double *tu = dalloc(2 * n), *xu = dalloc(2 * n);
    lf_history *hu;
    assert_non_null(at);
    assert_int_equal(h->between, LF_BETWEEN_LINEAR);
    null_params(m, NULL, p);
    set_param(m, p, "delay", d);
    replay_or_fail(b, P13, h, F0, NULL);
    replay_or_fail(m, p, h, F, NULL);
    fm = tu_max_abs(F0, n);
    /* the union of t[i] and t[i] − d inside the record, on the linear stroke */
    while (j < n || k < n) {
        double tk = k < n ? h->t[k] - d : INFINITY, tj = j < n ? h->t[j] : INFINITY, tt;
        if (k < n && (tk <= h->t[0] || tk >= h->t[n - 1])) {
            k++; /* held at an end: checked below */
            continue;
        }
        tt = tj <= tk ? tj : tk;
        if (!nu || tt > tu[nu - 1] + 1e-12) {
            size_t q = 0;
            double x;
            while (q + 1 < n && h->t[q + 1] <= tt)
                q++;
            x = q + 1 < n ? h->x[q] + (h->x[q + 1] - h->x[q]) * (tt - h->t[q]) /
                                          (h->t[q + 1] - h->t[q])
                          : h->x[n - 1];
            tu[nu] = tt;
            xu[nu++] = x;
        }
        if (tk == tt || (k < n && fabs(tk - tt) <= 1e-12))
            at[k++] = nu - 1;
        if (j < n && (tj == tt || fabs(tj - tt) <= 1e-12))
            j++;
    }
    hu = history_from(tu, xu, nu);
    {
        double *Fu = dalloc(nu);
        replay_or_fail(b, P13, hu, Fu, NULL);
        for (i = 0; i < n; i++) {
            double tt = h->t[i] - d, want = tt <= h->t[0] ? F0[0]
                                                           : (tt >= h->t[n - 1] ? F0[n - 1]
                                                                                : Fu[at[i]]);
            e = fmax(e, fabs(F[i] - want));
        }
        free(Fu);
    }
    print_message("  sensor-delay %+g s: max |F - F0(t - d)| / max |F| = %.3g\n", d, e / fm);
    assert_true(e <= 1e-9 * fm);
    lf_history_free(hu);
    free(tu);
    free(xu);
    free(at);
    lf_model_free(m);
    lf_model_free(b);
    lf_registry_free(reg);
    free(F0);
    free(F);
}

/* k whole samples of delay: F[i] = F0[i − k], both models */
static void check_whole_sample_delay(lf_history *h, int k)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *b = model_or_fail(reg, "lugre"), *m = model_or_fail(reg, "lugre+sensor-delay");
    double p[LF_MODEL_MAX_PARAMS], *F0 = dalloc(h->n), *F = dalloc(h->n), fm;
    const double dt = h->t[1] - h->t[0];
    size_t i;
    int bm;
    for (bm = 0; bm < 2; bm++) {
        double e = 0.0;
        h->between = bm ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH;
        null_params(m, NULL, p);
        set_param(m, p, "delay", k * dt);
        replay_or_fail(b, P13, h, F0, NULL);
        replay_or_fail(m, p, h, F, NULL);
        fm = tu_max_abs(F0, h->n);
        for (i = 0; i < h->n; i++) {
            long src = (long)i - k;
            if (src < 0)
                src = 0;
            if (src > (long)h->n - 1)
                src = (long)h->n - 1;
            e = fmax(e, fabs(F[i] - F0[src]));
        }
        print_message("  sensor-delay of %d samples (%s): max |F[i] - F0[i-k]| / max |F| = %.3g\n",
                      k, lf_between_name(h->between), e / fm);
        assert_true(e <= 1e-9 * fm);
    }
    lf_model_free(m);
    lf_model_free(b);
    lf_registry_free(reg);
    free(F0);
    free(F);
}

static void test_sensor_delay_resamples(void **state)
{
    lf_history *h = thesis_history();
    size_t n = 6001, i;
    double *t = dalloc(n), *x = dalloc(n), tt = 0.0;
    (void)state;
    check_whole_sample_delay(h, 1);
    check_whole_sample_delay(h, 20);
    check_whole_sample_delay(h, -3);
    h->between = LF_BETWEEN_LINEAR;
    check_delay(h, 0.0123);
    check_delay(h, -0.0077);
    check_delay(h, 0.005); /* one sample exactly */
    check_delay(h, 0.1);
    lf_history_free(h);
    /* irregular sampling: intervals between 0.2 and 1.8 ms, pseudo-random */
    {
        unsigned long s = 12345;
        for (i = 0; i < n; i++) {
            double u;
            s = s * 6364136223846793005UL + 1442695040888963407UL;
            u = (double)(s >> 11) / 9007199254740992.0;
            t[i] = tt;
            x[i] = 0.004 * sin(2 * M_PI * 0.8 * tt) + 0.001 * sin(2 * M_PI * 3.1 * tt + 0.4);
            tt += 2e-4 + 1.6e-3 * u;
        }
    }
    h = history_from(t, x, n);
    check_delay(h, 0.0031);
    check_delay(h, -0.0047);
    check_delay(h, 0.00033);
    lf_history_free(h);
    free(t);
    free(x);
}

/* Delays below the time resolution (issue 13): a 3-sample test with
 * delay = +-1e-20 s, and epoch-style time stamps (t ~ 1.7e9 s, one ulp is
 * 2.4e-7 s) with delays below, at and above one ulp.  The interpolation
 * must stay inside the arrays (ASan and valgrind runs of this test check
 * that) and give the resampled force of the reference. */
static void test_sensor_delay_below_resolution(void **state)
{
    static const double t3[3] = {0.0, 0.005, 0.01}, x3[3] = {0.0, 1e-4, 3e-4};
    static const double dd[] = {1e-20, -1e-20, 1e-8, -1e-8, 2.4e-7, -2.4e-7, 7.3e-7, -7.3e-7,
                                0.0021, -0.0021};
    double t[400], x[400];
    lf_history *h = history_from(t3, x3, 3);
    size_t i;
    (void)state;
    check_delay(h, 1e-20);
    check_delay(h, -1e-20);
    lf_history_free(h);
    for (i = 0; i < 400; i++) {
        t[i] = 1.7e9 + 0.005 * (double)i;
        x[i] = 0.004 * sin(2 * M_PI * 0.9 * 0.005 * (double)i);
    }
    h = history_from(t, x, 400);
    for (i = 0; i < sizeof dd / sizeof *dd; i++)
        check_delay(h, dd[i]);
    lf_history_free(h);
}

/* An effect with no parameters and param == NULL (as a plugin may declare
 * it): registering it and extending a model with it must not pass NULL to
 * memcpy (UBSan's nonnull check, issue 13), and its output hook runs. */
static double unit_output(const double *p, const double *state, const lf_step_input *in)
{
    (void)p, (void)state, (void)in;
    return 1.0;
}

static void test_effect_without_parameters(void **state)
{
    static const lf_effect_type bare = {
        LF_EFFECT_ABI, "bare", "adds one newton", "F += 1 N", "a constant newton", 0, NULL, 0,
        NULL, NULL, NULL, NULL, NULL, unit_output, NULL, NULL,
    };
    lf_error err = {0};
    lf_registry *reg = lf_registry_alloc(&err);
    lf_model *b, *m;
    lf_history *h = thesis_history();
    double *F0 = dalloc(h->n), *F = dalloc(h->n);
    size_t i;
    (void)state;
    assert_non_null(reg);
    assert_int_equal(lf_registry_add(reg, &bare, &err), LF_OK);
    b = model_or_fail(reg, "lugre");
    m = model_or_fail(reg, "lugre+bare");
    assert_int_equal(m->np, LF_P_NBASE);
    assert_int_equal(m->n_effects, 1);
    replay_or_fail(b, P13, h, F0, NULL);
    replay_or_fail(m, P13, h, F, NULL);
    for (i = 0; i < h->n; i++)
        assert_true(fabs(F[i] - F0[i] - 1.0) <= 1e-9 * fabs(F0[i]) + 1e-9);
    lf_model_free(m);
    lf_model_free(b);
    lf_registry_free(reg);
    lf_history_free(h);
    free(F0);
    free(F);
}

/* ---- steady sliding: stribeck-shape, nonlinear-viscous, asymmetry ------ */

/* The force at the end of a long constant-velocity stroke. */
static double steady_force(const char *spec, const char *name, double value, double V)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *m = model_or_fail(reg, spec);
    lf_history *h = constant_velocity(V, 0.0, 200.0, 3.0);
    double p[LF_MODEL_MAX_PARAMS], *F = dalloc(h->n), r;
    null_params(m, NULL, p);
    if (name)
        set_param(m, p, name, value);
    replay_or_fail(m, p, h, F, NULL);
    r = F[h->n - 1];
    lf_model_free(m);
    lf_history_free(h);
    lf_registry_free(reg);
    free(F);
    return r;
}

static void test_stribeck_shape_steady_sliding(void **state)
{
    static const double deltas[] = {0.5, 1.0, 2.0, 3.0, 7.0};
    static const double vels[] = {0.001, 0.003, 0.006, -0.002, -0.0045};
    size_t a, b;
    (void)state;
    for (a = 0; a < sizeof deltas / sizeof *deltas; a++)
        for (b = 0; b < sizeof vels / sizeof *vels; b++) {
            double V = vels[b], F = steady_force("lugre+stribeck-shape", "delta", deltas[a], V);
            double want = g_delta(P13, V, deltas[a]) * (V > 0 ? 1 : -1) + P13[LF_P_SIGMA2] * V;
            assert_true(tu_close_rel(F, want, 1e-10));
        }
    /* delta = 2 is the base model */
    assert_true(steady_force("lugre+stribeck-shape", "delta", 2.0, 0.002) ==
                steady_force("lugre+stribeck-shape", NULL, 0, 0.002));
    assert_true(tu_close_rel(steady_force("lugre", NULL, 0, 0.002),
                             steady_force("lugre+stribeck-shape", "delta", 2.0, 0.002), 1e-12));
    /* and delta != 2 changes it */
    assert_false(tu_close_rel(steady_force("lugre+stribeck-shape", "delta", 1.0, 0.002),
                              steady_force("lugre", NULL, 0, 0.002), 1e-3));
}

static void test_nonlinear_viscous_steady_sliding(void **state)
{
    static const double alphas[] = {0.1, 0.5, 1.0, 1.7, 3.0};
    static const double vels[] = {0.015, 0.004, 0.01, -0.012, -0.0007};
    const double vref = 0.01;
    size_t a, b;
    (void)state;
    for (a = 0; a < sizeof alphas / sizeof *alphas; a++)
        for (b = 0; b < sizeof vels / sizeof *vels; b++) {
            double V = vels[b], s = V > 0 ? 1 : -1;
            double F = steady_force("lugre+nonlinear-viscous", "alpha", alphas[a], V);
            double want = g_delta(P13, V, 2.0) * s +
                          P13[LF_P_SIGMA2] * vref * pow(fabs(V / vref), alphas[a]) * s;
            assert_true(tu_close_rel(F, want, 1e-10));
        }
    /* at v = v_ref the exponent does not matter */
    assert_true(tu_close_rel(steady_force("lugre+nonlinear-viscous", "alpha", 0.3, vref),
                             steady_force("lugre", NULL, 0, vref), 1e-12));
}

static void test_asymmetry_steady_sliding(void **state)
{
    const double asym = 0.12, V = 0.005;
    double fp = steady_force("lugre+asymmetry", "asym", asym, V);
    double fn = steady_force("lugre+asymmetry", "asym", asym, -V);
    double g = g_delta(P13, V, 2.0);
    (void)state;
    assert_true(tu_close_rel(fp, g * (1 + asym) + P13[LF_P_SIGMA2] * V, 1e-10));
    assert_true(tu_close_rel(fn, -g * (1 - asym) - P13[LF_P_SIGMA2] * V, 1e-10));
}

/* ---- position: steady sliding along the stroke ------------------------ */

static void test_position_steady_sliding(void **state)
{
    /* A stiff element (sigma0 = 1e12 N/m) relaxes within every sample, so
     * the force at each sample is the steady-sliding force of the level at
     * that position: k(x)*g(V) + sigma2*V. */
    const double base[LF_P_NBASE] = {1e12, 0.0, 1.7513e5, 53240.0, 62275.0, 3.048e-3};
    const double V = 0.004, pos1 = 12.0, pos2 = 3000.0;
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *m = model_or_fail(reg, "lugre+position");
    lf_history *h = constant_velocity(V, -0.004, 200.0, 2.0), *hb;
    double p[LF_MODEL_MAX_PARAMS], *F = dalloc(h->n), g = g_delta(base, V, 2.0);
    size_t i, checked = 0;
    (void)state;
    null_params(m, base, p);
    set_param(m, p, "pos1", pos1);
    set_param(m, p, "pos2", pos2);
    replay_or_fail(m, p, h, F, NULL);
    for (i = 20; i < h->n; i++) {
        double x = h->x[i], k = 1 + pos1 * x + pos2 * x * x;
        assert_true(tu_close_rel(F[i], k * g + base[LF_P_SIGMA2] * V, 1e-9));
        checked++;
    }
    assert_true(checked > 300);
    /* two positions, sliding backwards too */
    hb = constant_velocity(-V, 0.004, 200.0, 2.0);
    replay_or_fail(m, p, hb, F, NULL);
    for (i = 20; i < hb->n; i++) {
        double x = hb->x[i], k = 1 + pos1 * x + pos2 * x * x;
        assert_true(tu_close_rel(F[i], -k * g - base[LF_P_SIGMA2] * V, 1e-9));
    }
    /* a level driven below zero is clamped at 1e-3 of the base level */
    set_param(m, p, "pos1", -1000.0);
    set_param(m, p, "pos2", 0.0);
    replay_or_fail(m, p, h, F, NULL);
    assert_true(tu_close_rel(F[h->n - 1], 1e-3 * g + base[LF_P_SIGMA2] * V, 1e-9));
    lf_model_free(m);
    lf_history_free(h);
    lf_history_free(hb);
    lf_registry_free(reg);
    free(F);
}

/* ---- thermal against odeiv2 ------------------------------------------- */

typedef struct {
    const double *p; /* base parameters */
    double V, fade, tau, vl_tau;
} ode_ctx;

/* y = (z, Q): the LuGre element with the thermal state. */
static int thermal_rhs(double t, const double y[], double dydt[], void *params)
{
    const ode_ctx *c = params;
    const double *p = c->p;
    double g = g_delta(p, c->V, 2.0) * exp(-c->fade * y[1]);
    double zdot = c->V - p[LF_P_SIGMA0] * fabs(c->V) * y[0] / g;
    double F = p[LF_P_SIGMA0] * y[0] + p[LF_P_SIGMA1] * zdot + p[LF_P_SIGMA2] * c->V;
    (void)t;
    dydt[0] = zdot;
    dydt[1] = fabs(F * c->V) - y[1] / c->tau;
    return GSL_SUCCESS;
}

static void test_thermal_matches_odeiv2(void **state)
{
    const double V = 0.01, fade = 5e-5, tau = 4.0, rate = 5000.0, dur = 6.0;
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *m = model_or_fail(reg, "lugre+thermal");
    lf_history *h = constant_velocity(V, 0.0, rate, dur);
    double p[LF_MODEL_MAX_PARAMS], *F = dalloc(h->n), *R = dalloc(h->n);
    ode_ctx c = {P13, V, fade, tau, 0.0};
    gsl_odeiv2_system sys = {thermal_rhs, NULL, 2, &c};
    gsl_odeiv2_driver *d;
    double y[2] = {0.0, 0.0}, t = 0.0, e, fall;
    size_t i;
    (void)state;
    gsl_set_error_handler_off();
    null_params(m, NULL, p);
    set_param(m, p, "fade", fade);
    set_param(m, p, "tau", tau);
    replay_or_fail(m, p, h, F, NULL);
    d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-7, 1e-14, 1e-13);
    assert_non_null(d);
    R[0] = 0.0;
    for (i = 1; i < h->n; i++) {
        double dy[2];
        assert_int_equal(gsl_odeiv2_driver_apply(d, &t, h->t[i], y), GSL_SUCCESS);
        thermal_rhs(t, y, dy, &c);
        R[i] = P13[LF_P_SIGMA0] * y[0] + P13[LF_P_SIGMA1] * dy[0] + P13[LF_P_SIGMA2] * V;
    }
    gsl_odeiv2_driver_free(d);
    e = max_rel_diff(F + 1, R + 1, h->n - 1);
    fall = 1.0 - F[h->n - 1] / F[h->n / 100];
    print_message("  thermal, %g Hz: max |dF| / max |F| = %.3g (the force fades %.2f %%)\n",
                  rate, e, 100 * fall);
    assert_true(fall > 0.05); /* the effect is visible */
    assert_true(e < 1e-6);
    lf_model_free(m);
    lf_history_free(h);
    lf_registry_free(reg);
    free(F);
    free(R);
}

/* ---- frictional-lag against odeiv2 ------------------------------------ */

/* y = (z, v_l) on an interval of constant velocity c->V. */
static int lag_rhs(double t, const double y[], double dydt[], void *params)
{
    const ode_ctx *c = params;
    const double *p = c->p;
    double g = g_delta(p, y[1], 2.0);
    (void)t;
    dydt[0] = c->V - p[LF_P_SIGMA0] * fabs(c->V) * y[0] / g;
    dydt[1] = (c->V - y[1]) / c->vl_tau;
    return GSL_SUCCESS;
}

/* Max relative force error of the replay against odeiv2 on a velocity step
 * 0.0005 -> 0.006 m/s at t = 0.5 s (and -0.004 m/s at 1.2 s). */
static double lag_error(const double *base, double rate, double tau_lag, double *rms_effect)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *m = model_or_fail(reg, "lugre+frictional-lag"), *b = model_or_fail(reg, "lugre");
    size_t n = (size_t)(2.0 * rate + 0.5) + 1, i;
    double *t = dalloc(n), *x = dalloc(n), *F, *R, *F0, p[LF_MODEL_MAX_PARAMS], e;
    lf_history *h;
    ode_ctx c = {base, 0.0, 0.0, 1.0, tau_lag};
    gsl_odeiv2_system sys = {lag_rhs, NULL, 2, &c};
    gsl_odeiv2_driver *d;
    double y[2] = {0.0, 0.0}, tt = 0.0;
    for (i = 0; i < n; i++) {
        double ti = (double)i / rate;
        t[i] = ti;
        x[i] = ti <= 0.5 ? 0.0005 * ti
                         : (ti <= 1.2 ? 0.00025 + 0.006 * (ti - 0.5)
                                      : 0.00025 + 0.0042 - 0.004 * (ti - 1.2));
    }
    h = history_from(t, x, n);
    F = dalloc(n);
    R = dalloc(n);
    F0 = dalloc(n);
    null_params(m, base, p);
    set_param(m, p, "tau_lag", tau_lag);
    replay_or_fail(m, p, h, F, NULL);
    replay_or_fail(b, base, h, F0, NULL);
    d = gsl_odeiv2_driver_alloc_y_new(&sys, gsl_odeiv2_step_rk8pd, 1e-8, 1e-15, 1e-14);
    assert_non_null(d);
    for (i = 1; i < n; i++) {
        double dy[2];
        c.V = h->v[i];
        /* v jumps between intervals: restart the stepper at each one */
        assert_int_equal(gsl_odeiv2_driver_reset(d), GSL_SUCCESS);
        assert_int_equal(gsl_odeiv2_driver_apply(d, &tt, h->t[i], y), GSL_SUCCESS);
        lag_rhs(tt, y, dy, &c);
        R[i] = base[LF_P_SIGMA0] * y[0] + base[LF_P_SIGMA1] * dy[0] + base[LF_P_SIGMA2] * c.V;
    }
    gsl_odeiv2_driver_free(d);
    e = max_rel_diff(F + 1, R + 1, n - 1);
    if (rms_effect)
        *rms_effect = rms_diff(F, F0, n);
    lf_model_free(m);
    lf_model_free(b);
    lf_history_free(h);
    lf_registry_free(reg);
    free(t);
    free(x);
    free(F);
    free(R);
    free(F0);
    return e;
}

static void test_frictional_lag_matches_odeiv2(void **state)
{
    double eff, e1, e2, e3;
    (void)state;
    gsl_set_error_handler_off();
    e1 = lag_error(P13, 1000.0, 0.05, &eff);
    e2 = lag_error(P13, 4000.0, 0.05, NULL);
    e3 = lag_error(P13, 4000.0, 0.002, NULL);
    print_message("  frictional-lag tau 0.05 s: max |dF| / max |F| = %.3g at 1 kHz, %.3g at "
                  "4 kHz (order %.2f); tau 2 ms at 4 kHz: %.3g; effect %.4g N rms\n",
                  e1, e2, log(e1 / e2) / log(4.0), e3, eff);
    assert_true(eff > 100.0);
    assert_true(e2 < 3e-5);
    assert_true(e3 < 1e-3);
    /* The bristle state is second-order accurate (the Stribeck curve sees
     * the interval mean of v_l); the sigma1*dz/dt term of the force is
     * first order, because the replay evaluates dz/dt at the end of the
     * interval with the interval's level.  Without sigma1: */
    assert_true(e1 / e2 > 4.0);
    {
        double q[LF_P_NBASE], f1, f2;
        memcpy(q, P13, sizeof q);
        q[LF_P_SIGMA1] = 0.0;
        f1 = lag_error(q, 1000.0, 0.05, NULL);
        f2 = lag_error(q, 4000.0, 0.05, NULL);
        print_message("  frictional-lag, sigma1 = 0: %.3g at 1 kHz, %.3g at 4 kHz (order %.2f)\n",
                      f1, f2, log(f1 / f2) / log(4.0));
        assert_true(f2 < 5e-6);
        assert_true(f1 / f2 > 12.0); /* second order in the sample interval */
    }
}

/* ---- backlash --------------------------------------------------------- */

/* A triangle stroke: forward to +A, back to −A, forward to +A, at speed V. */
static lf_history *triangle(double A, double V, double rate)
{
    double T = A / V, dur = 4.0 * T;
    size_t n = (size_t)(dur * rate + 0.5) + 1, i;
    double *t = dalloc(n), *x = dalloc(n);
    lf_history *h;
    for (i = 0; i < n; i++) {
        double ti = (double)i / rate, ph = fmod(ti, 4.0 * T);
        t[i] = ti;
        x[i] = ph < T ? V * ph : (ph < 3.0 * T ? A - V * (ph - T) : -A + V * (ph - 3.0 * T));
    }
    h = history_from(t, x, n);
    free(t);
    free(x);
    return h;
}

static void test_backlash_is_a_clearance(void **state)
{
    /* After the reversal at +A the bristles unload through z = 0; then the
     * force is exactly zero while the stroke crosses the clearance; then it
     * builds up again from z = 0, and the element slides at −g.  Checked
     * against the base model replayed on the same stroke: the loaded parts
     * are a shifted copy of it. */
    const double gap = 5e-4, A = 0.004, V = 0.004, rate = 4000.0;
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *m = model_or_fail(reg, "lugre+backlash");
    lf_history *h = triangle(A, V, rate);
    double p[LF_MODEL_MAX_PARAMS], *F = dalloc(h->n), *z = dalloc(h->n), g, dq = V / rate;
    size_t i, turn = (size_t)(A / V * rate + 0.5), zero_start = 0, zero_end = 0, nzero = 0;
    (void)state;
    null_params(m, NULL, p);
    set_param(m, p, "gap", gap);
    replay_or_fail(m, p, h, F, z);
    g = g_delta(P13, V, 2.0) + P13[LF_P_SIGMA2] * V;
    /* sliding forward just before the first turn */
    assert_true(tu_close_rel(F[turn - 1], g, 1e-6));
    for (i = turn; i < 3 * turn; i++)
        if (F[i] == 0.0) {
            if (!nzero)
                zero_start = i;
            zero_end = i;
            nzero++;
        }
    print_message("  backlash: %zu samples at exactly zero force, %.4g m of stroke (gap %.4g m)\n",
                  nzero, (double)nzero * dq, gap);
    /* one contiguous zero-force segment whose stroke equals the gap */
    assert_int_equal(zero_end - zero_start + 1, nzero);
    assert_true(fabs((double)nzero * dq - gap) <= 2.0 * dq);
    for (i = zero_start; i <= zero_end; i++)
        assert_true(z[i] == 0.0);
    /* before it: unloading (force falls monotonically from +g to ~0) */
    for (i = turn + 1; i < zero_start; i++)
        assert_true(F[i] <= F[i - 1] + 1e-9);
    /* after it: loading from z = 0 towards −g, then sliding at −g */
    assert_true(F[zero_end + 1] < 0.0);
    assert_true(tu_close_rel(F[3 * turn - 1], -g, 1e-6));
    lf_model_free(m);
    lf_history_free(h);
    lf_registry_free(reg);
    free(F);
    free(z);
}

static void test_backlash_reengages_on_the_old_side(void **state)
{
    /* a reversal that turns back before crossing the clearance: contact is
     * made again on the old side, and the element slides forwards again */
    const double gap = 1e-3, V = 0.004, rate = 4000.0, x1 = 0.002, back = 0.3e-3;
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *m = model_or_fail(reg, "lugre+backlash");
    double p[LF_MODEL_MAX_PARAMS];
    double T1 = x1 / V, T2 = back / V, dur = T1 + 2 * T2 + 0.5;
    size_t n = (size_t)(dur * rate + 0.5) + 1, i;
    double *t = dalloc(n), *x = dalloc(n), *F = dalloc(n), g;
    lf_history *h;
    (void)state;
    for (i = 0; i < n; i++) {
        double ti = (double)i / rate;
        t[i] = ti;
        x[i] = ti < T1 ? V * ti : (ti < T1 + T2 ? x1 - V * (ti - T1)
                                                 : x1 - back + V * (ti - T1 - T2));
    }
    h = history_from(t, x, n);
    null_params(m, NULL, p);
    set_param(m, p, "gap", gap);
    replay_or_fail(m, p, h, F, NULL);
    g = g_delta(P13, V, 2.0) + P13[LF_P_SIGMA2] * V;
    assert_true(tu_close_rel(F[n - 1], g, 1e-6)); /* sliding forwards again */
    {
        size_t zeros = 0;
        for (i = 0; i < n; i++)
            zeros += F[i] == 0.0;
        assert_true(zeros > 0); /* it did go slack in between */
    }
    lf_model_free(m);
    lf_history_free(h);
    lf_registry_free(reg);
    free(t);
    free(x);
    free(F);
}

/* ---- sigma1-velocity -------------------------------------------------- */

static void test_sigma1_velocity_factor(void **state)
{
    const double inv_vd = 250.0;
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *m = model_or_fail(reg, "lugre+sigma1-velocity"), *b = model_or_fail(reg, "lugre");
    lf_history *h = thesis_history();
    double p[LF_MODEL_MAX_PARAMS], *F = dalloc(h->n), *z = dalloc(h->n), *F0 = dalloc(h->n),
                                   *z0 = dalloc(h->n), *F1 = dalloc(h->n), emax = 0.0;
    size_t i;
    (void)state;
    null_params(m, NULL, p);
    /* inv_vd = 0 is the base model */
    replay_or_fail(m, p, h, F1, NULL);
    replay_or_fail(b, P13, h, F0, z0);
    assert_true(max_rel_diff(F1, F0, h->n) <= 1e-12);
    /* otherwise only the damping term changes, by exp(-(v*inv_vd)^2) */
    set_param(m, p, "inv_vd", inv_vd);
    replay_or_fail(m, p, h, F, z);
    for (i = 1; i < h->n; i++) {
        /* the velocity of the force at t[i]: the spline's there (smooth) */
        double v = h->between == LF_BETWEEN_SMOOTH ? h->u[i] : h->v[i];
        double damp = F0[i] - P13[LF_P_SIGMA0] * z0[i] - P13[LF_P_SIGMA2] * v;
        double want = P13[LF_P_SIGMA0] * z0[i] + damp * exp(-(v * inv_vd) * (v * inv_vd)) +
                      P13[LF_P_SIGMA2] * v;
        assert_true(fabs(z[i] - z0[i]) <= 1e-12 * fabs(P13[LF_P_FS] / P13[LF_P_SIGMA0]));
        emax = fmax(emax, fabs(F[i] - want));
    }
    print_message("  sigma1-velocity: max |F - predicted| = %.3g N; rms effect %.4g N\n", emax,
                  rms_diff(F, F0, h->n));
    assert_true(emax < 1e-7 * tu_max_abs(F0, h->n));
    lf_model_free(m);
    lf_model_free(b);
    lf_history_free(h);
    lf_registry_free(reg);
    free(F);
    free(z);
    free(F0);
    free(z0);
    free(F1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_null_values_reproduce_lugre),
        cmocka_unit_test(test_all_effects_at_once),
        cmocka_unit_test(test_typical_values_move_the_force),
        cmocka_unit_test(test_model_strings_append_parameters),
        cmocka_unit_test(test_spring_adds_k_x),
        cmocka_unit_test(test_offset_adds_f0),
        cmocka_unit_test(test_inertia_adds_m_a),
        cmocka_unit_test(test_sensor_delay_resamples),
        cmocka_unit_test(test_sensor_delay_below_resolution),
        cmocka_unit_test(test_effect_without_parameters),
        cmocka_unit_test(test_stribeck_shape_steady_sliding),
        cmocka_unit_test(test_nonlinear_viscous_steady_sliding),
        cmocka_unit_test(test_asymmetry_steady_sliding),
        cmocka_unit_test(test_position_steady_sliding),
        cmocka_unit_test(test_thermal_matches_odeiv2),
        cmocka_unit_test(test_frictional_lag_matches_odeiv2),
        cmocka_unit_test(test_backlash_is_a_clearance),
        cmocka_unit_test(test_backlash_reengages_on_the_old_side),
        cmocka_unit_test(test_sigma1_velocity_factor),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
