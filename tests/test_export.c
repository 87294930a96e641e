/* Export checks: the step every code export carries (lib/device/export/
 * lfx.h) against lf_replay for the base model and every exportable effect
 * on the shipped 13-kip test, the refusals (sensor-delay, inertia, MFD
 * devices in code formats), and the ZIP writer.  The exports themselves are
 * compiled and run by tests/cli/export.sh (C, Octave, the FMI host, the
 * OpenSees stand-in). */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "device/export/lfx.h"
#include "io/numfmt.h"
#include "lugrefit/csv.h"
#include "lugrefit/export.h"
#include "lugrefit/params.h"
#include "lugrefit/replay.h"
#include "lugrefit/units.h"

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

static lf_paramset *make_set(const char *model, const char *const *names, const double *values,
                             size_t nextra)
{
    return tu_paramset(model, P13, names, values, nextra);
}

/* lfx parameters of a set, by name (independent of the library's mapping) */
static void to_lfx(const lf_paramset *ps, lfx_params *p)
{
    size_t k;
    int i;
    memset(p, 0, sizeof *p);
    p->delta = 2.0;
    p->alpha = 1.0;
    p->tau = 60.0;
    for (k = 0; k < ps->model->np; k++)
        for (i = 0; i < LFX_NPARAMS; i++)
            if (strcmp(ps->model->param[k].name, lfx_param_name(i)) == 0) {
                *lfx_param_slot(p, i) = ps->value[k];
                p->effects |= lfx_param_flag(i);
            }
}

static void check(const char *model, const char *const *names, const double *values, size_t n)
{
    char path[1024];
    lf_error err;
    lf_paramset *ps = make_set(model, names, values, n);
    lf_history *h;
    lfx_params p;
    lfx_state s;
    double *R, *F, e = 0.0, es = 0.0, pk = 0.0;
    size_t i;
    snprintf(path, sizeof path, "%s/datasets/friction-13kip.csv", tu_srcdir());
    h = lf_csv_read(path, NULL, &err);
    assert_non_null(h);
    /* the exported step is the exact zero-order hold: the linear replay */
    assert_int_equal(lf_history_set_between(h, LF_BETWEEN_LINEAR, &err), LF_OK);
    R = malloc(h->n * sizeof *R);
    F = malloc(h->n * sizeof *F);
    assert_non_null(R);
    assert_non_null(F);
    assert_int_equal(lf_replay(ps->model, ps->value, h, R, NULL, &err), LF_OK);
    to_lfx(ps, &p);
    assert_int_equal(lfx_replay(&p, h->t, h->x, h->n, F, NULL), 0);
    lfx_init(&p, &s, h->x[0]);
    for (i = 0; i < h->n; i++) {
        pk = fmax(pk, fabs(R[i]));
        e = fmax(e, fabs(F[i] - R[i]));
        if (i > 0) {
            /* the simulator's form: increments, with a rejected trial between */
            lfx_state trial = s;
            lfx_step(&p, &trial, 1e-4, h->t[i] - h->t[i - 1]);
            es = fmax(es, fabs(lfx_step(&p, &s, h->x[i] - h->x[i - 1], h->t[i] - h->t[i - 1]) -
                               R[i]));
        }
    }
    print_message("  %-34s exported step vs lf_replay: %.2g (record), %.2g (increments) of the "
                  "peak %.0f N\n",
                  model, e / pk, es / pk, pk);
    assert_true(e <= 1e-12 * pk);
    assert_true(es <= 1e-9 * pk);
    free(R);
    free(F);
    lf_history_free(h);
    lf_paramset_free(ps);
}

static void test_exported_step_is_the_replay(void **state)
{
    static const char *const th[] = {"fade", "tau"};
    static const double thv[] = {3e-6, 60.0};
    static const char *const bl[] = {"gap"};
    static const double blv[] = {5e-5};
    static const char *const fl[] = {"tau_lag"};
    static const double flv[] = {0.02};
    static const char *const all[] = {"delta", "asym", "pos1", "pos2", "alpha",
                                      "F0",    "k_par", "inv_vd"};
    static const double allv[] = {1.4, 0.05, 10.0, 2000.0, 0.7, 500.0, 1e6, 300.0};
    static const char *const mix[] = {"fade", "tau", "gap", "tau_lag", "asym"};
    static const double mixv[] = {3e-6, 60.0, 5e-5, 0.02, -0.04};
    (void)state;
    check("lugre", NULL, NULL, 0);
    check("lugre+thermal", th, thv, 2);
    check("lugre+backlash", bl, blv, 1);
    check("lugre+frictional-lag", fl, flv, 1);
    check("lugre+stribeck-shape+asymmetry+position+nonlinear-viscous+offset+spring+"
          "sigma1-velocity",
          all, allv, 8);
    check("lugre+thermal+backlash+frictional-lag+asymmetry", mix, mixv, 5);
}

static void test_refusals(void **state)
{
    static const char *const nm[] = {"delay"};
    static const double dv[] = {0.005};
    char path[1024];
    lf_error err;
    lf_paramset *ps = make_set("lugre", NULL, NULL, 0);
    lf_device *d;
    lf_export_format f;
    (void)state;
    /* sensor-delay: no device, so no export */
    {
        lf_paramset *sd = make_set("lugre+sensor-delay", nm, dv, 1);
        assert_null(lf_device_passive_new(sd, &err));
        assert_int_equal(err.status, LF_EUSAGE);
        assert_non_null(strstr(err.msg, "sensor-delay"));
        assert_non_null(strstr(err.msg, "simulator"));
        lf_paramset_free(sd);
    }
    /* an MFD in a code format */
    snprintf(path, sizeof path, "%s/fits/thesis-table2-mfd200.json", tu_srcdir());
    d = lf_device_read(path, NULL, &err);
    assert_non_null(d);
    snprintf(path, sizeof path, "%s/mfd.fmu", tu_tmpdir());
    assert_int_equal(lf_export(d, LF_EXPORT_FMU, path, NULL, &err), LF_EUSAGE);
    assert_non_null(strstr(err.msg, "json, csv or ssv"));
    snprintf(path, sizeof path, "%s/mfd.ssv", tu_tmpdir());
    assert_int_equal(lf_export(d, LF_EXPORT_SSV, path, NULL, &err), LF_OK);
    lf_device_free(d);
    /* names */
    d = lf_device_passive_new(ps, &err);
    assert_non_null(d);
    snprintf(path, sizeof path, "%s/9lives.h", tu_tmpdir());
    assert_int_equal(lf_export(d, LF_EXPORT_C, path, NULL, &err), LF_EUSAGE);
    snprintf(path, sizeof path, "%s/_x.m", tu_tmpdir());
    assert_int_equal(lf_export(d, LF_EXPORT_MATLAB, path, NULL, &err), LF_EUSAGE);
    assert_int_equal(lf_export_format_parse("fmu", &f, &err), LF_OK);
    assert_int_equal(f, LF_EXPORT_FMU);
    assert_int_equal(lf_export_format_parse("exe", &f, &err), LF_EUSAGE);
    lf_device_free(d);
    lf_paramset_free(ps);
}

static unsigned rd16(const unsigned char *p) { return (unsigned)p[0] | ((unsigned)p[1] << 8); }
static unsigned long rd32(const unsigned char *p)
{
    return (unsigned long)rd16(p) | ((unsigned long)rd16(p + 2) << 16);
}

static void test_zip(void **state)
{
    char path[1024];
    lf_error err;
    lf_zip *z;
    unsigned char buf[512];
    FILE *fp;
    size_t n;
    (void)state;
    snprintf(path, sizeof path, "%s/t.zip", tu_tmpdir());
    z = lf_zip_open(path, &err);
    assert_non_null(z);
    assert_int_equal(lf_zip_add(z, "a.txt", "hello\n", 6, 0644, &err), LF_OK);
    assert_int_equal(lf_zip_add(z, "d/b.bin", "", 0, 0755, &err), LF_OK);
    assert_int_equal(lf_zip_close(z, &err), LF_OK);
    fp = fopen(path, "rb");
    assert_non_null(fp);
    n = fread(buf, 1, sizeof buf, fp);
    fclose(fp);
    assert_true(n > 22);
    assert_int_equal(rd32(buf), 0x04034b50ul);
    assert_int_equal(rd32(buf + 14), 0x363a3020ul); /* CRC-32 of "hello\n" */
    assert_int_equal(rd32(buf + n - 22), 0x06054b50ul);
    assert_int_equal(rd16(buf + n - 22 + 10), 2); /* two entries */
}

/* numbers are written as the shortest decimal that reads back bit for bit */
static unsigned long long rnd_state = 0x9e3779b97f4a7c15ull;
static unsigned long long rnd(void)
{
    rnd_state ^= rnd_state << 13;
    rnd_state ^= rnd_state >> 7;
    rnd_state ^= rnd_state << 17;
    return rnd_state;
}

static void test_shortest_numbers(void **state)
{
    char buf[32], ref[40];
    char json[] = "{\"a\": 0.025000000000000001, \"b\": [1.0000000000000001e-05, 200000.0, 12, "
                  "-2.5e+300], \"s\": \"0.10000000000000001\", \"t\": \"a\\\"1.5000000000000000\"}";
    long i;
    (void)state;
    assert_string_equal(lf_format_double(buf, sizeof buf, 0.025), "0.025");
    assert_string_equal(lf_format_double(buf, sizeof buf, 0.1 + 0.2), "0.30000000000000004");
    assert_string_equal(lf_format_double(buf, sizeof buf, 1e-5), "1e-05");
    assert_string_equal(lf_format_double(buf, sizeof buf, 2e5), "200000");
    assert_string_equal(lf_format_double(buf, sizeof buf, -0.0), "-0");
    for (i = 0; i < 200000; i++) {
        unsigned long long bits = rnd();
        double x, back;
        int p;
        memcpy(&x, &bits, sizeof x);
        if (!isfinite(x))
            continue;
        lf_format_double(buf, sizeof buf, x);
        back = strtod(buf, NULL);
        assert_memory_equal(&back, &x, sizeof x);
        /* the first of 15, 16, 17 digits that reads back */
        for (p = 15; p <= 17; p++) {
            double y;
            snprintf(ref, sizeof ref, "%.*g", p, x);
            y = strtod(ref, NULL);
            if (memcmp(&y, &x, sizeof x) == 0)
                break;
        }
        assert_string_equal(buf, ref);
    }
    /* JSON as jansson writes it: reals shortened, integers and strings kept */
    lf_json_shorten_reals(json);
    assert_string_equal(json, "{\"a\": 0.025, \"b\": [1e-5, 200000.0, 12, -2.5e300], \"s\": "
                              "\"0.10000000000000001\", \"t\": \"a\\\"1.5000000000000000\"}");
}

/* parameter and device files keep every double bit for bit */
static void test_files_round_trip(void **state)
{
    static const char *const nm[] = {"fade", "tau", "gap", "tau_lag", "asym"};
    static const double v0[5] = {3e-6, 60.0, 5e-5, 0.02, -0.04};
    double v[5], base[LF_P_NBASE];
    lf_error err;
    int r;
    size_t j;
    (void)state;
    for (r = 0; r < 200; r++) {
        lf_paramset *ps, *back;
        lf_mfd_params mp = {2e5, 1e5, 12.0, 0.02, 0.0}, mb;
        lf_device *d, *db;
        char *text;
        /* odd r: values of 17 digits; even r: short decimals (k/1000 is the
         * double nearest to that decimal) */
        for (j = 0; j < LF_P_NBASE; j++)
            base[j] = r % 2 ? P13[j] * (1.0 + 1e-3 * (double)(rnd() % 1000) / 7.0)
                            : (double)llround(P13[j] * 1e3 * (1.0 + 1e-3 * (double)(rnd() % 9))) / 1e3;
        for (j = 0; j < 5; j++)
            v[j] = r % 2 ? v0[j] * (1.0 + 1e-4 * (double)(rnd() % 1000) / 3.0) : v0[j];
        mp.k *= r % 2 ? 1.0 + (double)(rnd() % 1000) / 999.0 : 1.0;
        mp.tau_v = r % 4 == 0 ? 0.025 : 0.02 / 3.0;
        ps = make_set("lugre+thermal+backlash+frictional-lag+asymmetry", nm, v, 5);
        memcpy(ps->value, base, sizeof base);
        text = lf_paramset_dump(ps, &err);
        assert_non_null(text);
        if (r % 2 == 0) /* no %.17g tails such as 0.025000000000000001 */
            assert_null(strstr(text, "0000000000"));
        back = lf_paramset_parse(text, "round trip", &err);
        assert_non_null(back);
        assert_memory_equal(back->value, ps->value, ps->model->np * sizeof(double));
        free(text);
        lf_paramset_free(back);
        /* an MFD with the same element */
        d = lf_device_mfd_new(ps, &mp, &err);
        assert_non_null(d);
        text = lf_device_dump(d, &err);
        assert_non_null(text);
        if (r % 4 == 0)
            assert_non_null(strstr(text, "\"value\": 0.025,"));
        db = lf_device_parse(text, "round trip", NULL, &err);
        assert_non_null(db);
        assert_memory_equal(lf_device_friction(db)->value, ps->value,
                            ps->model->np * sizeof(double));
        mb = *lf_device_mfd(db);
        assert_memory_equal(&mb, &mp, sizeof mp);
        free(text);
        lf_device_free(db);
        lf_device_free(d);
        lf_paramset_free(ps);
    }
}

/* the units the exports write for the step's parameters are the catalogue's */
static void test_param_units(void **state)
{
    lf_error err;
    lf_model *m = lf_model_alloc("lugre+stribeck-shape+asymmetry+position+thermal+"
                                 "nonlinear-viscous+frictional-lag+offset+spring+"
                                 "sigma1-velocity+backlash",
                                 &err);
    int i;
    (void)state;
    assert_non_null(m);
    for (i = 0; i < LFX_NPARAMS; i++) {
        int k = lf_model_index(m, lfx_param_name(i));
        assert_true(k >= 0);
        assert_string_equal(lfx_param_unit(i), m->param[k].unit);
    }
    lf_model_free(m);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exported_step_is_the_replay),
        cmocka_unit_test(test_refusals),
        cmocka_unit_test(test_zip),
        cmocka_unit_test(test_shortest_numbers),
        cmocka_unit_test(test_files_round_trip),
        cmocka_unit_test(test_param_units),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
