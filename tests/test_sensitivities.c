/* The analytic Jacobian of the replay (forward sensitivities through the
 * effects' derivative hooks, lib/replay/generic.c) against central
 * differences of the replay itself, column by column: every catalogue
 * effect alone and all of them at once, on two parameter sets, in both
 * between-sample models.  And the objective's Jacobian (the map, the
 * masks, the weights) against central differences of its residuals, its
 * fallback to central differences for an effect without derivative hooks.
 *
 * The differences: a relative step of 1e-4 (of |θ|, or of the effect's
 * |typical − null|), extrapolated (Richardson, steps h and h/2) so that
 * the truncation error is O(h⁴): the comparison is then limited by the
 * replays' rounding, ~1e-9 of a column.  The parameter sets keep every
 * effect away from its null and the sensor delay inside a sample
 * interval (at a sample the derivative in the delay is the one from the
 * left, which central differences straddle). */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/effect.h"
#include "lugrefit/fit.h"
#include "lugrefit/objective.h"
#include "lugrefit/replay.h"
#include "lugrefit/synth.h"

#define TOL 1e-6 /* the acceptance: column by column, relative */
#define STEP 1e-4

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};
/* the second base set: a softer, slower device */
static const double P2[LF_P_NBASE] = {6.0e8, 8.0e4, 2.4e5, 41000.0, 52000.0, 6.0e-3};

static lf_history *history(void)
{
    lf_model *b = lf_model_alloc("lugre", NULL);
    lf_synth_options so;
    lf_error err;
    lf_history *h;
    lf_synth_default_options(&so);
    so.program = "thesis";
    so.duration = 8.0;
    so.rate = 200.0;
    so.seed = 3;
    so.force_noise = 0.0;
    h = lf_synth_make(b, P13, &so, NULL, &err);
    if (!h)
        fail_msg("synth: %s", err.msg);
    lf_model_free(b);
    return h;
}

/* The parameter set: base values and every effect at null + s·(typical − null). */
static void params_at(const lf_model *m, const double *base, double s, double *p)
{
    size_t j;
    memcpy(p, base, LF_P_NBASE * sizeof *p);
    for (j = LF_P_NBASE; j < m->np; j++) {
        const lf_param_info *pi = &m->param[j];
        p[j] = pi->null_value + s * (pi->typical - pi->null_value);
    }
}

/* Central difference of the force in parameter j with step d. */
static void central(const lf_model *m, const double *p, const lf_history *h, size_t j, double d,
                    double *Fp, double *Fm, double *D)
{
    double q[LF_MODEL_MAX_PARAMS];
    size_t i;
    lf_error err;
    memcpy(q, p, m->np * sizeof *q);
    q[j] = p[j] + d;
    if (lf_replay(m, q, h, Fp, NULL, &err) != LF_OK)
        fail_msg("%s: replay at %s + d: %s", m->name, m->param[j].name, err.msg);
    q[j] = p[j] - d;
    if (lf_replay(m, q, h, Fm, NULL, &err) != LF_OK)
        fail_msg("%s: replay at %s - d: %s", m->name, m->param[j].name, err.msg);
    for (i = 0; i < h->n; i++)
        D[i] = (Fp[i] - Fm[i]) / (2.0 * d);
}

/* The worst column's relative difference ‖J_a − J_fd‖/‖J_fd‖. */
static double compare(const lf_model *m, const double *p, const lf_history *h, const char *what)
{
    const size_t n = h->n, np = m->np;
    double *F = malloc(n * sizeof *F), *dF = malloc(n * np * sizeof *dF);
    double *Fp = malloc(n * sizeof *Fp), *Fm = malloc(n * sizeof *Fm);
    double *D1 = malloc(n * sizeof *D1), *D2 = malloc(n * sizeof *D2), worst = 0.0;
    size_t i, j;
    lf_error err;
    assert_non_null(F && dF && Fp && Fm && D1 && D2);
    if (lf_replay_sensitivities(m, p, h, NULL, F, dF, &err) != LF_OK)
        fail_msg("%s: %s", m->name, err.msg);
    /* the sensitivity replay's forces are the replay's, to the bit */
    if (lf_replay(m, p, h, Fp, NULL, &err) != LF_OK)
        fail_msg("%s: %s", m->name, err.msg);
    for (i = 0; i < n; i++)
        if (F[i] != Fp[i])
            fail_msg("%s (%s): the sensitivity replay's force %zu differs from the replay's "
                     "(%.17g, %.17g)",
                     m->name, what, i, F[i], Fp[i]);
    for (j = 0; j < np; j++) {
        const lf_param_info *pi = &m->param[j];
        const double d = STEP * fmax(fabs(p[j]), fabs(pi->typical - pi->null_value));
        double num = 0.0, den = 0.0, rel;
        central(m, p, h, j, d, Fp, Fm, D1);
        central(m, p, h, j, 0.5 * d, Fp, Fm, D2);
        for (i = 0; i < n; i++) {
            const double fd = (4.0 * D2[i] - D1[i]) / 3.0, e = dF[i * np + j] - fd;
            num += e * e;
            den += fd * fd;
        }
        rel = den > 0.0 ? sqrt(num / den) : sqrt(num);
        if (!(rel <= TOL))
            print_message("  %s (%s): column %s differs by %.3g (relative)\n", m->name, what,
                          pi->name, rel);
        if (!(rel <= worst))
            worst = rel;
        /* a column that is zero would make the comparison empty */
        assert_true(den > 0.0);
    }
    free(F);
    free(dF);
    free(Fp);
    free(Fm);
    free(D1);
    free(D2);
    return worst;
}

/* every effect alone and all of them together, two sets, both models */
static void test_catalogue(void **state)
{
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_history *h = history();
    const size_t ne = lf_registry_count(reg);
    lf_model *all = lf_model_alloc("lugre", NULL);
    double worst = 0.0;
    size_t e, cases = 0;
    int b;
    (void)state;
    assert_non_null(reg);
    assert_true(ne >= 12);
    for (e = 0; e < ne; e++) {
        lf_model *next = lf_model_extend(all, lf_registry_get(reg, e), NULL);
        assert_non_null(next);
        lf_model_free(all);
        all = next;
    }
    assert_int_equal(all->n_effects, ne);
    for (b = 0; b < 2; b++) {
        assert_int_equal(lf_history_set_between(h, b ? LF_BETWEEN_LINEAR : LF_BETWEEN_SMOOTH,
                                                NULL),
                         LF_OK);
        for (e = 0; e <= ne; e++) {
            lf_model *m = NULL;
            const lf_model *mm;
            double p[LF_MODEL_MAX_PARAMS];
            int set;
            if (e < ne) {
                lf_model *base = lf_model_alloc("lugre", NULL);
                m = lf_model_extend(base, lf_registry_get(reg, e), NULL);
                lf_model_free(base);
                assert_non_null(m);
                mm = m;
            } else {
                mm = all;
            }
            assert_true(lf_model_has_sensitivities(mm, NULL, 0));
            for (set = 0; set < 2; set++) {
                char what[64];
                double w;
                snprintf(what, sizeof what, "%s, set %d", b ? "linear" : "smooth", set + 1);
                params_at(mm, set ? P2 : P13, set ? 1.3 : 0.7, p);
                w = compare(mm, p, h, what);
                worst = fmax(worst, w);
                cases++;
                assert_true(w <= TOL);
            }
            lf_model_free(m);
        }
    }
    print_message("  %zu models (each effect alone and all %zu together) x 2 sets x 2 "
                  "between-sample models: worst column %.2e relative\n",
                  cases / 4, ne, worst);
    lf_model_free(all);
    lf_history_free(h);
    lf_registry_free(reg);
}

/* ---- the objective --------------------------------------------------------- */

/* An effect of ABI 2 (no derivative hooks): a level that grows with the
 * stroke, as a plugin written before ABI 3 would. */
static const lf_param_info old_params[] = {
    {"old_k", "1/m", -100.0, 100.0, 0.0, 5.0, 0, "a level slope along the stroke"},
};
static void old_level(const double *p, const double *state, const lf_step_input *in,
                      lf_step_level *lvl)
{
    double k = 1.0 + p[0] * in->x_elem;
    (void)state;
    lvl->Fc *= k;
    lvl->Fs *= k;
}
static const lf_effect_type old_effect = {
    2, "old-slope", "an ABI-2 effect", "Fc, Fs x (1 + old_k*x)", "a test effect", 1,
    old_params, 0, NULL, NULL, NULL, old_level, NULL, NULL, NULL, NULL, NULL, NULL,
};

/* ∂r/∂u against central differences of the objective's residuals */
static double objective_check(lf_objective *o, const double *u)
{
    const size_t n = lf_objective_nres(o), p = lf_objective_nfree(o);
    double *r = malloc(n * sizeof *r), *J = malloc(n * p * sizeof *J);
    double *rp = malloc(n * sizeof *rp), *rm = malloc(n * sizeof *rm), worst = 0.0;
    double up[LF_MODEL_MAX_PARAMS];
    size_t i, k;
    assert_non_null(r && J && rp && rm);
    assert_int_equal(lf_objective_eval(o, u, r, J), 0);
    for (k = 0; k < p; k++) {
        const double d = 1e-5 * fmax(1.0, fabs(u[k]));
        double num = 0.0, den = 0.0;
        memcpy(up, u, p * sizeof *up);
        up[k] = u[k] + d;
        assert_int_equal(lf_objective_eval(o, up, rp, NULL), 0);
        up[k] = u[k] - d;
        assert_int_equal(lf_objective_eval(o, up, rm, NULL), 0);
        for (i = 0; i < n; i++) {
            const double fd = (rp[i] - rm[i]) / (2.0 * d), e = J[i * p + k] - fd;
            num += e * e;
            den += fd * fd;
        }
        worst = fmax(worst, sqrt(num / den));
    }
    free(r);
    free(J);
    free(rp);
    free(rm);
    return worst;
}

static void test_objective(void **state)
{
    lf_history *h1 = history(), *h2 = history();
    lf_model *m = lf_model_alloc("lugre+thermal+backlash+sensor-delay", NULL);
    const lf_history *hs[2];
    const double w[2] = {1.0, 4.0};
    double th[LF_MODEL_MAX_PARAMS], u[LF_MODEL_MAX_PARAMS], r0, s;
    unsigned char fixed[LF_MODEL_MAX_PARAMS] = {0};
    lf_objective *o;
    lf_error err;
    size_t i, n1;
    const char *why;
    (void)state;
    assert_non_null(m);
    /* the second file counts only where |x| is below 3 mm */
    assert_int_equal(lf_history_max_stroke(h2, 3e-3, NULL), LF_OK);
    hs[0] = h1;
    hs[1] = h2;
    o = lf_objective_alloc(m, hs, 2, w, &err);
    assert_non_null(o);
    params_at(m, P13, 0.7, th);
    fixed[LF_P_SIGMA1] = 1;
    assert_int_equal(lf_objective_map(o, th, fixed, NULL, NULL, &err), LF_OK);
    assert_int_equal(lf_objective_nfree(o), m->np - 1);
    n1 = lf_history_count(h1);
    assert_int_equal(lf_objective_nres(o), n1 + lf_history_count(h2));
    assert_true(lf_history_count(h2) < h2->n);
    assert_true(lf_objective_jacobian_analytic(o, &why));
    lf_objective_theta_to_u(o, th, u);
    {
        double e = objective_check(o, u);
        print_message("  objective (2 files, a weight, a mask, a fixed parameter): worst "
                      "column %.2e\n",
                      e);
        assert_true(e <= TOL);
    }
    /* the weights: the second file's residuals count √4 = 2 times */
    {
        double *r = malloc(lf_objective_nres(o) * sizeof *r), *F = malloc(h2->n * sizeof *F);
        size_t row = n1;
        assert_int_equal(lf_objective_residuals(o, th, r, &r0), 0);
        assert_int_equal(lf_objective_force(o, 1, th, F, NULL), LF_OK);
        for (i = 0; i < h2->n; i++)
            if (h2->mask[i]) {
                assert_true(tu_close_rel(r[row], 2.0 * (h2->f[i] - F[i]), 1e-12));
                row++;
            }
        s = lf_objective_ssr(o, th);
        assert_true(tu_close_rel(s, r0, 1e-10));
        free(r);
        free(F);
    }
    lf_objective_free(o);
    lf_model_free(m);

    /* an effect without derivative hooks: central differences, and said */
    {
        lf_registry *reg = lf_registry_alloc(NULL);
        lf_model *b = lf_model_alloc("lugre", NULL), *mo;
        char text[256];
        assert_int_equal(lf_registry_add(reg, &old_effect, NULL), LF_OK);
        mo = lf_model_extend(b, lf_registry_find(reg, "old-slope"), NULL);
        assert_non_null(mo);
        assert_false(lf_model_has_sensitivities(mo, text, sizeof text));
        assert_non_null(strstr(text, "old-slope"));
        o = lf_objective_alloc(mo, hs, 1, NULL, &err);
        assert_non_null(o);
        params_at(mo, P13, 1.0, th);
        assert_int_equal(lf_objective_map(o, th, NULL, NULL, NULL, &err), LF_OK);
        assert_false(lf_objective_jacobian_analytic(o, &why));
        assert_non_null(strstr(why, "old-slope"));
        lf_objective_theta_to_u(o, th, u);
        assert_true(objective_check(o, u) < 1e-4);
        {
            double *F = malloc(h1->n * sizeof *F), *dF = malloc(h1->n * mo->np * sizeof *dF);
            lf_error e2;
            assert_int_equal(lf_replay_sensitivities(mo, th, h1, NULL, F, dF, &e2), LF_EUSAGE);
            free(F);
            free(dF);
        }
        lf_objective_free(o);
        lf_model_free(mo);
        lf_model_free(b);
        lf_registry_free(reg);
    }
    lf_history_free(h1);
    lf_history_free(h2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_catalogue),
        cmocka_unit_test(test_objective),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
