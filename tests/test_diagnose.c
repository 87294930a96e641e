/* The diagnosis: with no effect the model is adequate and the noise floor
 * is right; every registered effect, injected into synthetic tests, is
 * named first (or reported indistinguishable from the first and second)
 * and its refit brings the rms to the noise; effects of other functional
 * forms than the catalogue's are put in the right family; the data
 * findings, the JSON keys and the argument checks.
 *
 * Strengths.  An effect is injected along its parameters' typical
 * direction, null + s·(typical − null), with s chosen so that the base
 * model's rms over the noise would be R = 1.5, 2.5 or 5: R is predicted
 * without fitting, from the part of the effect's force change that the
 * base model's Jacobian (at the true parameters) cannot absorb, by
 * bisection on s.  When the base fit's actual ratio falls outside
 * [1.1, 10] (the acceptance range) the strength is corrected by the excess
 * found, then tried at the typical value; a case counts only
 * with its actual ratio in the range, the others are listed as not
 * visible on that program. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/diagnose.h"
#include "lugrefit/effect.h"
#include "lugrefit/fit.h"
#include "lugrefit/replay.h"
#include "lugrefit/synth.h"

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};
#define NOISE (0.005 * 53240.0) /* 0.5 % of Fc, 266 N */
#define DURATION 30.0
#define RATE 200.0

static const char *const PROGRAMS[] = {"thesis", "random", "chirp", "steps"};
#define NPROG 4

/* ---- helpers -------------------------------------------------------------- */

static lf_history *make(const lf_model *m, const double *p, const char *program,
                        unsigned long seed, double noise)
{
    lf_synth_options so;
    lf_error err;
    lf_history *h;
    lf_synth_default_options(&so);
    so.program = program;
    so.seed = seed;
    so.duration = DURATION;
    so.rate = RATE;
    so.force_noise = noise;
    h = lf_synth_make(m, p, &so, NULL, &err);
    if (!h)
        fail_msg("synth %s (%s): %s", program, m->name, err.msg);
    return h;
}

static lf_fit_result *fit_base(const lf_history *h)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    const lf_history *hs[1] = {h};
    lf_fit_result *r = NULL;
    lf_error err;
    if (lf_fit(m, hs, 1, NULL, &r, &err) != LF_OK)
        fail_msg("base fit: %s", err.msg);
    lf_model_free(m);
    return r;
}

static lf_diagnosis *diagnose(const lf_history *h, const lf_paramset *ps,
                              const lf_registry *reg)
{
    lf_diagnose_options o;
    lf_diagnosis *d = NULL;
    lf_error err;
    lf_diagnose_default_options(&o);
    o.registry = reg;
    if (lf_diagnose(h, ps, &o, &d, &err) != LF_OK)
        fail_msg("diagnose: %s", err.msg);
    return d;
}

static const lf_diag_candidate *find_cand(const lf_diagnosis *d, const char *name, size_t *rank)
{
    size_t k;
    for (k = 0; k < d->ncand; k++)
        if (strcmp(d->cand[k].effect, name) == 0) {
            if (rank)
                *rank = k;
            return &d->cand[k];
        }
    return NULL;
}

/* first, or second and reported indistinguishable from the first */
static int named(const lf_diagnosis *d, const char *name)
{
    size_t r = 0, j;
    const lf_diag_candidate *c = find_cand(d, name, &r);
    if (!c)
        return 0;
    if (r == 0)
        return 1;
    if (r == 1)
        for (j = 0; j < c->nindist; j++)
            if (c->indist[j] == 0)
                return 1;
    return 0;
}

/* ---- strength calibration (see the header comment) ------------------------ */

typedef struct calib {
    const lf_history *h; /* noise-free, the base model's force in f */
    size_t n;
    double *Q;           /* n × 6 orthonormal basis of the base Jacobian */
    size_t rank;
    double *F;           /* scratch */
} calib;

static void calib_init(calib *c, const lf_history *h0)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    double *dF, *F;
    size_t i, j, k;
    c->h = h0;
    c->n = h0->n;
    c->Q = calloc(c->n * LF_P_NBASE, sizeof *c->Q);
    c->F = malloc(c->n * sizeof *c->F);
    dF = malloc(c->n * LF_P_NBASE * sizeof *dF);
    F = malloc(c->n * sizeof *F);
    assert_non_null(c->Q);
    assert_non_null(dF);
    assert_int_equal(lf_replay_jacobian(m, P13, h0, F, dF, NULL), LF_OK);
    c->rank = 0;
    for (j = 0; j < LF_P_NBASE; j++) { /* Gram–Schmidt, twice */
        double *q = c->Q + c->rank * c->n, nrm0 = 0, nrm = 0;
        int pass;
        for (i = 0; i < c->n; i++) {
            q[i] = dF[i * LF_P_NBASE + j];
            nrm0 += q[i] * q[i];
        }
        for (pass = 0; pass < 2; pass++)
            for (k = 0; k < c->rank; k++) {
                const double *b = c->Q + k * c->n;
                double s = 0;
                for (i = 0; i < c->n; i++)
                    s += b[i] * q[i];
                for (i = 0; i < c->n; i++)
                    q[i] -= s * b[i];
            }
        for (i = 0; i < c->n; i++)
            nrm += q[i] * q[i];
        if (!(nrm > 1e-20 * nrm0))
            continue;
        nrm = sqrt(nrm);
        for (i = 0; i < c->n; i++)
            q[i] /= nrm;
        c->rank++;
    }
    free(dF);
    free(F);
    lf_model_free(m);
}

static void calib_free(calib *c)
{
    free(c->Q);
    free(c->F);
}

/* Predicted base-fit rms over the noise with the effect at p. */
static double predicted_ratio(const calib *c, const lf_model *m, const double *p)
{
    size_t i, k;
    double ss = 0.0;
    if (lf_replay(m, p, c->h, c->F, NULL, NULL) != LF_OK)
        return NAN;
    for (i = 0; i < c->n; i++)
        c->F[i] -= c->h->f[i];
    for (k = 0; k < c->rank; k++) {
        const double *b = c->Q + k * c->n;
        double s = 0;
        for (i = 0; i < c->n; i++)
            s += b[i] * c->F[i];
        for (i = 0; i < c->n; i++)
            c->F[i] -= s * b[i];
    }
    for (i = 0; i < c->n; i++)
        ss += c->F[i] * c->F[i];
    return sqrt(1.0 + ss / (double)c->n / (NOISE * NOISE));
}

/* The direction of an effect's strength: typical − null, or a scale for a
 * parameter whose typical value is its null (a bias of 1 % of Fc). */
static double direction(const lf_param_info *pi)
{
    if (pi->typical != pi->null_value)
        return pi->typical - pi->null_value;
    if (strcmp(pi->unit, "N") == 0)
        return 0.01 * P13[LF_P_FC];
    if (isfinite(pi->lo) && isfinite(pi->hi))
        return 0.01 * (pi->hi - pi->null_value);
    return 1.0;
}

static void at_strength(const lf_model *m, size_t off, double s, double *p)
{
    size_t j;
    memcpy(p, P13, sizeof P13);
    for (j = off; j < m->np; j++) {
        const lf_param_info *pi = &m->param[j];
        double v = pi->null_value + s * direction(pi);
        p[j] = fmin(fmax(v, pi->lo), pi->hi);
    }
}

/* Bisection on log s for the predicted ratio `target`; fills p. */
static double calibrate(const calib *c, const lf_model *m, size_t off, double target, double *p)
{
    double lo = -8.0, hi = 3.0, mid = 0.0;
    int it;
    for (it = 0; it < 40; it++) {
        double r;
        mid = 0.5 * (lo + hi);
        at_strength(m, off, pow(10.0, mid), p);
        r = predicted_ratio(c, m, p);
        if (!isfinite(r) || r > target)
            hi = mid;
        else
            lo = mid;
    }
    at_strength(m, off, pow(10.0, mid), p);
    return pow(10.0, mid);
}

/* ---- (a) no effect --------------------------------------------------------- */

/* Twenty continuous-stroke tests (the default truth: the model integrated on
 * the program's analytic stroke), four programs, sigma1 from 2e3 to 2e6
 * (five seeds each): the model exact up to its between-sample assumption
 * is adequate. */
static void test_no_effect(void **state)
{
    static const double S1[4] = {2e3, 2e4, 2e5, 2e6};
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_registry *reg = lf_registry_alloc(NULL);
    size_t k, ok = 0, noise_ok = 0, total = 0, ok_stiff = 0;
    double worst = 0.0;
    (void)state;
    for (k = 0; k < 20; k++) {
        const char *prog = PROGRAMS[k % NPROG];
        double p[LF_P_NBASE];
        lf_history *h;
        memcpy(p, P13, sizeof p);
        p[LF_P_SIGMA1] = S1[k / 5];
        h = make(m, p, prog, 7000 + k, NOISE);
        lf_fit_result *r = fit_base(h);
        lf_diagnosis *d = diagnose(h, r->params, reg);
        double e = fabs(d->noise_estimate / NOISE - 1.0);
        total++;
        ok += d->adequate != 0;
        ok_stiff += d->adequate != 0 && k / 5 == 3;
        noise_ok += e < 0.10;
        worst = fmax(worst, e);
        if (!d->adequate)
            print_message("  not adequate: %s sigma1 %.0e seed %zu, rms/noise %.3f, top %s p %.3g "
                          "(%s)\n",
                          prog, p[LF_P_SIGMA1], 7000 + k, d->rms_over_noise,
                          d->ncand ? d->cand[0].effect : "-",
                          d->ncand ? d->cand[0].p_value : 1.0, d->verdict_text);
        assert_int_equal(d->verdict == LF_DIAG_ADEQUATE, d->adequate != 0);
        lf_diagnosis_free(d);
        lf_fit_result_free(r);
        lf_history_free(h);
    }
    print_message("  no effect: adequate %zu/%zu (sigma1 = 2e6: %zu/5), noise estimate within "
                  "10 %% %zu/%zu (worst %.1f %%)\n",
                  ok, total, ok_stiff, noise_ok, total, 100 * worst);
    assert_true(ok * 100 >= 95 * total);
    assert_int_equal(noise_ok, total);
    lf_registry_free(reg);
    lf_model_free(m);
}

/* ---- (b) every registered effect ---------------------------------------- */

static void test_registered_effects(void **state)
{
    static const double targets[3] = {1.5, 2.5, 5.0};
    lf_registry *reg = lf_registry_alloc(NULL);
    lf_model *base = lf_model_alloc("lugre", NULL);
    size_t e, all_hits = 0, all_cases = 0, failures = 0;
    calib cal[NPROG];
    lf_history *h0[NPROG];
    int pi;
    (void)state;
    for (pi = 0; pi < NPROG; pi++) {
        h0[pi] = make(base, P13, PROGRAMS[pi], 1, 0.0);
        calib_init(&cal[pi], h0[pi]);
    }
    for (e = 0; e < lf_registry_count(reg); e++) {
        const lf_effect_type *E = lf_registry_get(reg, e);
        lf_model *m = lf_model_extend(base, E, NULL);
        size_t hits = 0, rms_ok = 0, cases = 0, skipped = 0;
        double tmax = 0.0;
        assert_non_null(m);
        for (pi = 0; pi < NPROG; pi++) {
            size_t t;
            for (t = 0; t < 3; t++) {
                double p[LF_MODEL_MAX_PARAMS], s, ratio, prms = NAN;
                unsigned long seed = 100 + 10 * (unsigned long)e + (unsigned long)t;
                lf_history *h;
                lf_fit_result *r;
                lf_diagnosis *d;
                const lf_diag_candidate *c;
                int hit, rok, attempt;
                s = calibrate(&cal[pi], m, LF_P_NBASE, targets[t], p);
                h = make(m, p, PROGRAMS[pi], seed, NOISE);
                r = fit_base(h);
                ratio = r->rms / NOISE;
                /* the linear prediction can be far off (the base fit absorbs
                 * more, or less): correct the strength by the excess rms
                 * found, twice at most */
                for (attempt = 0; attempt < 2 && !(ratio >= 1.1 && ratio <= 10.0); attempt++) {
                    double want = targets[t] * targets[t] - 1.0;
                    double got = fmax(ratio * ratio - 1.0, 1e-3);
                    /* then the typical value itself (an effect whose
                     * visibility is not monotonic in its strength) */
                    s = attempt == 0 ? s * sqrt(want / got) : 1.0;
                    at_strength(m, LF_P_NBASE, s, p);
                    lf_fit_result_free(r);
                    lf_history_free(h);
                    h = make(m, p, PROGRAMS[pi], seed, NOISE);
                    r = fit_base(h);
                    ratio = r->rms / NOISE;
                }
                if (!(ratio >= 1.1 && ratio <= 10.0)) {
                    skipped++;
                    lf_fit_result_free(r);
                    lf_history_free(h);
                    continue;
                }
                d = diagnose(h, r->params, reg);
                tmax = fmax(tmax, d->seconds);
                c = find_cand(d, E->name, NULL);
                if (c)
                    prms = c->predicted_rms;
                hit = named(d, E->name);
                rok = fabs(prms / NOISE - 1.0) < 0.10;
                cases++;
                hits += hit != 0;
                rms_ok += rok != 0;
                if (!hit || !rok)
                    print_message("  %s on %s, R %.2f (strength %.3g): first %s, the effect's "
                                  "refit rms %.4g N\n",
                                  E->name, PROGRAMS[pi], ratio, s,
                                  d->ncand ? d->cand[0].effect : "-", prms);
                lf_diagnosis_free(d);
                lf_fit_result_free(r);
                lf_history_free(h);
            }
        }
        print_message("  %-17s named %zu/%zu, refit rms at the noise %zu/%zu (%zu not visible "
                      "in [1.1, 10]); slowest %.2f s\n",
                      E->name, hits, cases, rms_ok, cases, skipped, tmax);
        all_hits += hits;
        all_cases += cases;
        if (cases && hits * 10 < 9 * cases) {
            print_message("  FAILED: %s named first below 90 %%\n", E->name);
            failures++;
        }
        if (cases && rms_ok * 10 < 9 * cases) {
            print_message("  FAILED: %s refit at the noise below 90 %%\n", E->name);
            failures++;
        }
        lf_model_free(m);
    }
    print_message("  all effects: named %zu/%zu\n", all_hits, all_cases);
    for (pi = 0; pi < NPROG; pi++) {
        calib_free(&cal[pi]);
        lf_history_free(h0[pi]);
    }
    lf_model_free(base);
    lf_registry_free(reg);
    assert_int_equal(failures, 0);
}

/* ---- (c) other functional forms ------------------------------------------ */

/* thermal with two time constants (5 s and 300 s) */
static const lf_param_info P_TH2[] = {
    {"t2_fade", "1/J", 0.0, 1.0, 0.0, 1e-6, 0, "fade per joule"},
    {"t2_tau_fast", "s", 1e-3, 1e6, 5.0, 5.0, 1, "fast time constant"},
    {"t2_tau_slow", "s", 1e-3, 1e6, 300.0, 300.0, 1, "slow time constant"},
};
static void th2_level(const double *p, const double *st, const lf_step_input *in,
                      lf_step_level *l)
{
    double k = exp(-p[0] * 0.5 * (st[0] + st[1]));
    (void)in;
    l->Fc *= k;
    l->Fs *= k;
}
static void th2_update(const double *p, double *st, const lf_step_input *in,
                       const lf_step_output *o)
{
    double e1 = exp(-in->h / p[1]), e2 = exp(-in->h / p[2]), w = fabs(o->power);
    st[0] = st[0] * e1 + p[1] * w * (1.0 - e1);
    st[1] = st[1] * e2 + p[2] * w * (1.0 - e2);
}
/* the continuous form, for the continuous-stroke truth of synth */
static void th2_rates(const double *p, const double *st, const lf_step_input *in,
                      const lf_step_output *o, double *ds)
{
    (void)in;
    ds[0] = fabs(o->power) - st[0] / p[1];
    ds[1] = fabs(o->power) - st[1] / p[2];
}
static const lf_effect_type T_THERMAL2 = {
    LF_EFFECT_ABI, "test-thermal2", "fade with two thermal time constants", "", "",
    3, P_TH2, 2, NULL, NULL, NULL, th2_level, NULL, NULL, th2_update, NULL, th2_rates, NULL};

/* a linear fade with the dissipated energy, no recovery */
static const lf_param_info P_LIN[] = {
    {"lin_fade", "1/J", 0.0, 1e-3, 0.0, 1e-7, 0, "relative fade per joule dissipated"}};
static void lin_level(const double *p, const double *st, const lf_step_input *in,
                      lf_step_level *l)
{
    double k = fmax(0.05, 1.0 - p[0] * st[0]);
    (void)in;
    l->Fc *= k;
    l->Fs *= k;
}
static void lin_update(const double *p, double *st, const lf_step_input *in,
                       const lf_step_output *o)
{
    (void)p;
    st[0] += fabs(o->power) * in->h;
}
static void lin_rates(const double *p, const double *st, const lf_step_input *in,
                      const lf_step_output *o, double *ds)
{
    (void)p;
    (void)st;
    (void)in;
    ds[0] = fabs(o->power);
}
static const lf_effect_type T_LINFADE = {
    LF_EFFECT_ABI, "test-linfade", "linear fade with dissipated energy", "", "",
    1, P_LIN, 1, NULL, NULL, NULL, lin_level, NULL, NULL, lin_update, NULL, lin_rates, NULL};

/* asymmetry of the Stribeck hump: vs and Fs - Fc differ per direction */
static const lf_param_info P_AVS[] = {
    {"avs", "1", -0.9, 0.9, 0.0, 0.3, 0, "vs, Fs - Fc x (1 + avs sign v)"}};
static void avs_level(const double *p, const double *st, const lf_step_input *in,
                      lf_step_level *l)
{
    double k = in->v_elem > 0 ? 1.0 + p[0] : (in->v_elem < 0 ? 1.0 - p[0] : 1.0);
    (void)st;
    l->vs *= k;
    l->Fs = l->Fc + (l->Fs - l->Fc) * k;
}
static const lf_effect_type T_ASYM_VS = {
    LF_EFFECT_ABI, "test-asym-vs", "the Stribeck hump differs per direction", "", "",
    1, P_AVS, 0, NULL, NULL, NULL, avs_level, NULL, NULL, NULL, NULL, NULL, NULL};

/* the friction level a sine along the stroke (wavelength 6 mm) */
static const lf_param_info P_PSIN[] = {
    {"psin", "1", -0.9, 0.9, 0.0, 0.05, 0, "relative amplitude"}};
static void psin_level(const double *p, const double *st, const lf_step_input *in,
                       lf_step_level *l)
{
    double k = 1.0 + p[0] * sin(2.0 * 3.14159265358979 * in->x / 0.006);
    (void)st;
    l->Fc *= k;
    l->Fs *= k;
}
static const lf_effect_type T_POS_SINE = {
    LF_EFFECT_ABI, "test-pos-sine", "friction level a sine along the stroke", "", "",
    1, P_PSIN, 0, NULL, NULL, NULL, psin_level, NULL, NULL, NULL, NULL, NULL, NULL};

static void test_other_forms(void **state)
{
    const lf_effect_type *T[4] = {&T_THERMAL2, &T_LINFADE, &T_ASYM_VS, &T_POS_SINE};
    const char *family[4] = {"thermal", "thermal", "asymmetry", "position"};
    lf_registry *builtin = lf_registry_alloc(NULL), *local = lf_registry_alloc(NULL);
    lf_model *base = lf_model_alloc("lugre", NULL);
    calib cal[NPROG];
    lf_history *h0[NPROG];
    size_t k, failures = 0;
    int pi;
    (void)state;
    for (k = 0; k < 4; k++)
        assert_int_equal(lf_registry_add(local, T[k], NULL), LF_OK);
    for (pi = 0; pi < NPROG; pi++) {
        h0[pi] = make(base, P13, PROGRAMS[pi], 1, 0.0);
        calib_init(&cal[pi], h0[pi]);
    }
    for (k = 0; k < 4; k++) {
        lf_model *m = lf_model_extend(base, lf_registry_find(local, T[k]->name), NULL);
        size_t hits = 0, cases = 0;
        assert_non_null(m);
        for (pi = 0; pi < NPROG - 1; pi++) {
            double p[LF_MODEL_MAX_PARAMS], ratio;
            lf_history *h;
            lf_fit_result *r;
            lf_diagnosis *d;
            int hit;
            calibrate(&cal[pi], m, LF_P_NBASE, 2.5, p);
            h = make(m, p, PROGRAMS[pi], 300 + k, NOISE);
            r = fit_base(h);
            ratio = r->rms / NOISE;
            if (!(ratio >= 1.1 && ratio <= 10.0)) {
                print_message("  %s on %s: R %.2f, not visible\n", T[k]->name, PROGRAMS[pi],
                              ratio);
                lf_fit_result_free(r);
                lf_history_free(h);
                continue;
            }
            d = diagnose(h, r->params, builtin);
            assert_null(find_cand(d, T[k]->name, NULL)); /* not in the built-in catalogue */
            hit = named(d, family[k]);
            cases++;
            hits += hit != 0;
            if (!hit)
                print_message("  %s on %s (R %.2f): first %s, not %s\n", T[k]->name,
                              PROGRAMS[pi], ratio, d->ncand ? d->cand[0].effect : "-",
                              family[k]);
            lf_diagnosis_free(d);
            lf_fit_result_free(r);
            lf_history_free(h);
        }
        print_message("  %-14s -> %-9s named %zu/%zu\n", T[k]->name, family[k], hits, cases);
        if (cases && hits * 10 < 9 * cases)
            failures++;
        lf_model_free(m);
    }
    for (pi = 0; pi < NPROG; pi++) {
        calib_free(&cal[pi]);
        lf_history_free(h0[pi]);
    }
    lf_model_free(base);
    lf_registry_free(local);
    lf_registry_free(builtin);
    assert_int_equal(failures, 0);
}

/* ---- the data, the output, the arguments ---------------------------------- */

/* A quantised stroke makes the differenced velocity chatter: a data
 * finding with the action --smooth auto, and the verdict is about the
 * data, not a missing effect.  A force offset before the first motion is
 * found without the model. */
static void test_data_findings(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_synth_options so;
    lf_history *h;
    lf_fit_result *r;
    lf_diagnosis *d;
    size_t k;
    int quant = 0;
    (void)state;
    lf_synth_default_options(&so);
    so.duration = DURATION;
    so.force_noise = NOISE;
    so.stroke_quantum = 2.54e-6; /* 1e-4 in */
    so.seed = 5;
    h = lf_synth_make(m, P13, &so, NULL, NULL);
    assert_non_null(h);
    r = fit_base(h);
    d = diagnose(h, r->params, NULL);
    for (k = 0; k < d->ndata; k++)
        if (strcmp(d->data[k].kind, "stroke-quantisation") == 0) {
            quant = 1;
            assert_int_equal(d->data[k].severity, LF_DIAG_WARNING);
            assert_non_null(strstr(d->data[k].action, "--smooth auto"));
        }
    assert_true(quant);
    assert_int_not_equal(d->verdict, LF_DIAG_ADD_EFFECT);
    lf_diagnosis_free(d);
    lf_fit_result_free(r);
    lf_history_free(h);

    /* a clean record: no finding at all */
    so.stroke_quantum = 0.0;
    h = lf_synth_make(m, P13, &so, NULL, NULL);
    r = fit_base(h);
    d = diagnose(h, r->params, NULL);
    for (k = 0; k < d->ndata; k++)
        print_message("  unexpected finding on clean data: %s: %s\n", d->data[k].kind,
                      d->data[k].message);
    assert_int_equal(d->ndata, 0);
    lf_diagnosis_free(d);
    lf_fit_result_free(r);

    /* a rest before the first motion with a 2 kN offset on the force */
    {
        lf_history *hr = lf_history_alloc(h->n + 200, 1, NULL);
        double dt = h->t[1] - h->t[0];
        unsigned long lcg = 12345;
        assert_non_null(hr);
        for (k = 0; k < hr->n; k++) {
            size_t j = k < 200 ? 0 : k - 200;
            double u;
            lcg = lcg * 6364136223846793005UL + 1442695040888963407UL;
            u = (double)(lcg >> 11) / 9007199254740992.0 - 0.5; /* uniform, rms 1/sqrt(12) */
            hr->t[k] = (double)k * dt;
            hr->x[k] = hr->x_raw[k] = h->x_raw[j];
            /* at rest: the sensor's offset and its noise */
            hr->f[k] = (k < 200 ? NOISE * sqrt(12.0) * u : h->f[j]) + 2000.0;
        }
        assert_int_equal(lf_history_difference(hr, NULL), LF_OK);
        r = fit_base(hr);
        d = diagnose(hr, r->params, NULL);
        quant = 0;
        for (k = 0; k < d->ndata; k++)
            if (strcmp(d->data[k].kind, "offset-at-rest") == 0) {
                quant = 1;
                assert_true(fabs(d->data[k].value - 2000.0) < 200.0);
            }
        assert_true(quant);
        assert_string_equal(d->cand[0].effect, "offset");
        lf_diagnosis_free(d);
        lf_fit_result_free(r);
        lf_history_free(hr);
    }
    /* a force zero that drifts by 1.5 kN over the test: a data problem,
     * named as such and put first */
    lf_history_free(h);
    so.seed = 6;
    h = lf_synth_make(m, P13, &so, NULL, NULL);
    assert_non_null(h);
    for (k = 0; k < h->n; k++)
        h->f[k] += 1500.0 * (h->t[k] - h->t[0]) / (h->t[h->n - 1] - h->t[0]);
    r = fit_base(h);
    d = diagnose(h, r->params, NULL);
    quant = 0;
    for (k = 0; k < d->ndata; k++)
        if (strcmp(d->data[k].kind, "force-drift") == 0) {
            quant = 1;
            assert_true(fabs(d->data[k].value - 1500.0) < 300.0);
        }
    assert_true(quant);
    assert_int_equal(d->verdict, LF_DIAG_FIX_DATA);
    lf_diagnosis_free(d);
    lf_fit_result_free(r);

    /* the force channel clipped at 90 % of its peak */
    {
        double peak = 0.0;
        for (k = 0; k < h->n; k++)
            h->f[k] -= 1500.0 * (h->t[k] - h->t[0]) / (h->t[h->n - 1] - h->t[0]);
        for (k = 0; k < h->n; k++)
            peak = fmax(peak, fabs(h->f[k]));
        for (k = 0; k < h->n; k++)
            h->f[k] = fmin(fmax(h->f[k], -0.9 * peak), 0.9 * peak);
    }
    r = fit_base(h);
    d = diagnose(h, r->params, NULL);
    quant = 0;
    for (k = 0; k < d->ndata; k++)
        if (strcmp(d->data[k].kind, "clipped-force") == 0)
            quant = 1;
    assert_true(quant);
    assert_int_equal(d->verdict, LF_DIAG_FIX_DATA);
    lf_diagnosis_free(d);
    lf_fit_result_free(r);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_json_and_text(void **state)
{
    static const char *const keys[] = {
        "\"n\":", "\"rms\":", "\"noise_estimate\":", "\"rms_over_noise\":", "\"adequate\":",
        "\"regimes\":", "\"candidates\":", "\"effect\":", "\"statistic\":", "\"p_value\":",
        "\"significant\":", "\"predicted_rms\":", "\"explanation\":", "\"data\":",
        "\"whiteness\":", "\"correlations\":", "\"worst_regime\":", "\"indistinguishable\":",
        "\"indistinguishable_from\":", "\"verdict\":", "\"seconds\":"};
    lf_model *m = lf_model_alloc("lugre+thermal", NULL);
    double p[LF_MODEL_MAX_PARAMS];
    lf_history *h;
    lf_fit_result *r;
    lf_diagnosis *d;
    char *js, *txt = NULL;
    size_t k, len = 0;
    FILE *fp;
    (void)state;
    memcpy(p, P13, sizeof P13);
    p[LF_P_NBASE] = 3e-6;
    p[LF_P_NBASE + 1] = 60.0;
    h = make(m, p, "thesis", 9, NOISE);
    r = fit_base(h);
    d = diagnose(h, r->params, NULL);
    assert_string_equal(d->cand[0].effect, "thermal");
    assert_false(d->adequate);
    assert_int_equal(d->verdict, LF_DIAG_ADD_EFFECT);
    js = lf_diagnosis_json(d, NULL);
    assert_non_null(js);
    for (k = 0; k < sizeof keys / sizeof *keys; k++)
        if (!strstr(js, keys[k]))
            fail_msg("JSON key %s missing", keys[k]);
    assert_non_null(strstr(js, "\"effect\": \"thermal\""));
    free(js);
    fp = open_memstream(&txt, &len);
    assert_non_null(fp);
    assert_int_equal(lf_diagnosis_write_text(fp, d, "test.csv", NULL), LF_OK);
    fclose(fp);
    assert_non_null(strstr(txt, "add thermal: lugrefit fit test.csv --model lugre+thermal"));
    free(txt);
    lf_diagnosis_free(d);
    lf_fit_result_free(r);
    lf_history_free(h);
    lf_model_free(m);
}

static void test_arguments(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = make(m, P13, "sine", 1, NOISE);
    lf_paramset *ps = lf_paramset_alloc(m, NULL);
    lf_diagnose_options o;
    lf_diagnosis *d = NULL;
    lf_error err;
    (void)state;
    memcpy(ps->value, P13, sizeof P13);
    lf_diagnose_default_options(&o);
    o.candidates = "thermal,nonsense";
    assert_int_equal(lf_diagnose(h, ps, &o, &d, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "nonsense"));
    assert_null(d);
    o.candidates = "offset";
    assert_int_equal(lf_diagnose(h, ps, &o, &d, &err), LF_OK);
    assert_int_equal(d->ncand, 1);
    assert_true(d->adequate);
    lf_diagnosis_free(d);
    d = NULL;
    o.candidates = NULL;
    o.alpha = 2.0;
    assert_int_equal(lf_diagnose(h, ps, &o, &d, &err), LF_EUSAGE);
    lf_diagnose_default_options(&o);
    h->f[3] = NAN;
    assert_int_equal(lf_diagnose(h, ps, &o, &d, &err), LF_EDATA);
    assert_int_equal(lf_diagnose(NULL, ps, &o, &d, &err), LF_EINTERNAL);
    lf_diagnosis_free(NULL);
    lf_paramset_free(ps);
    lf_history_free(h);
    lf_model_free(m);
}

/* ---- (d) sigma1-velocity on the test designed for sigma1 ----------------- */

/* On the four stroke programs above, a micro-damping that fades with
 * velocity is absorbed by the base fit (it lowers σ1): no strength raises
 * the base rms by 10 %.  It shows on the test that excites σ1 — the thesis
 * history plus a 20 µm, 20 Hz dither (inside the presliding range) at
 * 1 kHz — with a stiff micro-damping, σ1 = 2e6 N·s/m.  There the criterion
 * holds as for the other effects: named first, refit at the noise. */
static void test_sigma1_velocity_on_the_designed_test(void **state)
{
    static const double ivs[2] = {300.0, 1000.0};
    const double noise = 266.0;
    lf_model *base = lf_model_alloc("lugre", NULL), *m = lf_model_alloc("lugre+sigma1-velocity", NULL);
    size_t hits = 0, ok = 0, cases = 0, k, seed;
    (void)state;
    assert_non_null(m);
    for (seed = 1; seed <= 3; seed++)
        for (k = 0; k < 2; k++) {
            double p[LF_P_NBASE + 1] = {1.5762e9, 2.0e6, 1.7513e5, 53240.0, 62275.0, 3.048e-3,
                                        ivs[k]};
            lf_synth_options so;
            lf_history *h;
            const lf_history *hs[1];
            lf_fit_result *fr = NULL;
            lf_diagnosis *d = NULL;
            lf_synth_default_options(&so);
            so.duration = 30.0;
            so.rate = 1000.0;
            so.force_noise = noise;
            so.dither_amplitude = 20e-6;
            so.dither_frequency = 20.0;
            so.seed = 100 + seed;
            h = lf_synth_make(m, p, &so, NULL, NULL);
            assert_non_null(h);
            hs[0] = h;
            assert_int_equal(lf_fit(base, hs, 1, NULL, &fr, NULL), LF_OK);
            assert_int_equal(lf_diagnose(h, fr->params, NULL, &d, NULL), LF_OK);
            if (d->rms_over_noise >= 1.1 && d->rms_over_noise <= 10.0) {
                cases++;
                if (d->ncand && strcmp(d->cand[0].effect, "sigma1-velocity") == 0) {
                    hits++;
                    ok += fabs(d->cand[0].predicted_rms / d->noise_estimate - 1.0) <= 0.10;
                }
            }
            print_message("  sigma1-velocity, inv_vd %g, seed %zu: base rms/noise %.3f, first %s "
                          "(%.4g), refit rms %.1f N (noise %.1f N)\n",
                          ivs[k], seed, d->rms_over_noise, d->ncand ? d->cand[0].effect : "-",
                          d->ncand ? d->cand[0].value[0] : NAN,
                          d->ncand ? d->cand[0].predicted_rms : NAN, d->noise_estimate);
            lf_diagnosis_free(d);
            lf_fit_result_free(fr);
            lf_history_free(h);
        }
    print_message("  sigma1-velocity (designed test): named %zu/%zu, refit at the noise %zu/%zu\n",
                  hits, cases, ok, cases);
    assert_true(cases >= 5);
    assert_true(hits * 10 >= 9 * cases);
    assert_true(ok * 10 >= 9 * cases);
    lf_model_free(m);
    lf_model_free(base);
}

/* ---- (e) what the data cannot tell ------------------------------------------ */

/* The between-sample assumption and the transducer (diagnose.h, "Between
 * samples and the transducer"): (a) a stroke that really is a straight line
 * between samples (the old zero-order-hold truth), diagnosed with the
 * smooth model: adequate up to the between-sample assumption, and a delay
 * of a fraction of a sample that mimics it is ambiguous, not a finding;
 * (b) a smooth stroke diagnosed with the linear model: no delay found;
 * (c) a coarsely quantised stroke after --smooth auto: judged against the
 * floor the transducer allows, adequate. */
static void test_between_and_transducer(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_synth_options so;
    lf_history *h;
    lf_fit_result *r;
    lf_diagnosis *d;
    const lf_diag_candidate *c;
    double p[LF_P_NBASE];
    (void)state;
    memcpy(p, P13, sizeof p);
    p[LF_P_SIGMA0] = 6e9;
    p[LF_P_SIGMA1] = 2e6;
    lf_synth_default_options(&so);
    so.program = "random";
    so.duration = DURATION;
    so.seed = 9;

    /* (a) */
    so.force_noise = 50.0;
    so.truth_model = LF_SYNTH_TRUTH_ZOH;
    h = lf_synth_make(m, p, &so, NULL, NULL);
    assert_non_null(h);
    r = fit_base(h);
    d = diagnose(h, r->params, NULL);
    print_message("  straight-line stroke, smooth model: rms/noise %.3f, with linear %.4g N: %s\n",
                  d->rms_over_noise, d->between_alt_rms, d->verdict_text);
    assert_true(d->between_explains);
    assert_true(d->adequate);
    assert_int_equal(d->verdict, LF_DIAG_ADEQUATE);
    assert_non_null(strstr(d->verdict_text, "between-sample assumption"));
    c = find_cand(d, "sensor-delay", NULL);
    assert_non_null(c);
    print_message("  ... its sensor-delay: %s%s (delay %.3g ms, sample interval 5 ms)\n",
                  c->significant ? "significant" : "not significant",
                  c->ambiguous ? ", ambiguous" : "", 1e3 * c->value[0]);
    if (c->significant) {
        assert_true(c->ambiguous);
        assert_false(c->material);
        assert_non_null(strstr(c->note, "half the sample interval"));
    }
    lf_diagnosis_free(d);
    lf_fit_result_free(r);
    lf_history_free(h);

    /* (b) */
    so.force_noise = NOISE;
    so.truth_model = LF_SYNTH_TRUTH_CONTINUOUS;
    h = lf_synth_make(m, p, &so, NULL, NULL);
    assert_non_null(h);
    assert_int_equal(lf_history_set_between(h, LF_BETWEEN_LINEAR, NULL), LF_OK);
    r = fit_base(h);
    d = diagnose(h, r->params, NULL);
    c = find_cand(d, "sensor-delay", NULL);
    assert_non_null(c);
    print_message("  smooth stroke, linear model: sensor-delay %s%s (delay %.3g ms); %s\n",
                  c->significant ? "significant" : "not significant",
                  c->ambiguous ? ", ambiguous" : "", 1e3 * c->value[0], d->verdict_text);
    assert_false(c->significant && c->material);
    assert_int_not_equal(d->verdict, LF_DIAG_ADD_EFFECT);
    lf_diagnosis_free(d);
    lf_fit_result_free(r);
    lf_history_free(h);

    /* (c) */
    {
        lf_stroke_quality q;
        so.program = "thesis";
        so.seed = 11;
        so.stroke_quantum = 1.27e-5; /* 5e-4 in */
        h = lf_synth_make(m, P13, &so, NULL, NULL);
        assert_non_null(h);
        assert_int_equal(lf_history_stroke_quality(h, &q, NULL), LF_OK);
        assert_true(q.width > 0.0);
        assert_int_equal(lf_history_smooth(h, q.width, NULL), LF_OK);
        r = fit_base(h);
        d = diagnose(h, r->params, NULL);
        print_message("  quantised 12.7 um, smoothed over %.3g ms: rms/noise %.3f, the stroke "
                      "leaves %.4g N (upper decile %.4g N), rms/floor %.3f: %s\n",
                      1e3 * q.width, d->rms_over_noise, d->stroke_force_error,
                      d->stroke_force_error_hi, d->rms_over_floor, d->verdict_text);
        assert_true(isfinite(d->transducer_floor));
        assert_true(d->rms_over_noise > d->opt.adequate_ratio); /* the floor matters here */
        assert_true(d->adequate);
        assert_non_null(strstr(d->verdict_text, "at the floor this transducer allows"));
        lf_diagnosis_free(d);
        lf_fit_result_free(r);
        lf_history_free(h);
    }
    lf_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_arguments),
        cmocka_unit_test(test_json_and_text),
        cmocka_unit_test(test_data_findings),
        cmocka_unit_test(test_no_effect),
        cmocka_unit_test(test_other_forms),
        cmocka_unit_test(test_registered_effects),
        cmocka_unit_test(test_sigma1_velocity_on_the_designed_test),
        cmocka_unit_test(test_between_and_transducer),
    };
    if (getenv("LF_TEST_FILTER")) /* e.g. LF_TEST_FILTER=test_data* */
        cmocka_set_test_filter(getenv("LF_TEST_FILTER"));
    return cmocka_run_group_tests(tests, NULL, NULL);
}
