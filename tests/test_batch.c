/* Batch QA checks (lugrefit/batch.h): rows read back from the documents a
 * batch writes; the outlier rule on a batch with a known spread — planted
 * devices flagged on the right parameter, no other device, over many
 * batches; a test too weak to pin a parameter not flagged on it; too few
 * devices, failed fits, mixed models; the summary's CSV, JSON and text. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/batch.h"
#include "lugrefit/params.h"

static const double NOMINAL[6] = {1.6e9, 2e5, 1.75e5, 5.3e4, 6.2e4, 3e-3};

/* a normal deviate (Box–Muller) from a 64-bit LCG */
static double gauss(unsigned long long *s)
{
    double u1, u2;
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    u1 = ((double)(*s >> 11) + 0.5) / 9007199254740992.0;
    *s = *s * 6364136223846793005ull + 1442695040888963407ull;
    u2 = (double)(*s >> 11) / 9007199254740992.0;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

/* A row as read from a fit of model lugre: values, 1 % standard errors
 * (0.1 % for Fc, Fs), rms/noise about 1, adequate. */
static void make_row(lf_batch_row *r, const char *name, const double *v, double noise)
{
    static const char *const pn[6] = {"sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs"};
    size_t j;
    lf_batch_row_failed(name, "", r);
    r->flags = 0;
    r->flag_text[0] = '\0';
    r->ok = 1;
    strcpy(r->model, "lugre");
    r->np = 6;
    for (j = 0; j < 6; j++) {
        double se = (j == 3 || j == 4 ? 1e-3 : 1e-2) * v[j];
        strcpy(r->pname[j], pn[j]);
        strcpy(r->unit[j], "-");
        r->value[j] = v[j];
        r->se[j] = se;
        r->ci_lo[j] = v[j] - 1.96 * se;
        r->ci_hi[j] = v[j] + 1.96 * se;
        r->identifiable[j] = 1;
        r->positive[j] = j == 0 || j >= 3;
    }
    r->n = 6000;
    r->noise = noise;
    r->rms = noise;
    r->ratio = 1.0;
    r->diagnosed = 1;
    r->adequate = 1;
    strcpy(r->verdict, "adequate");
}

/* text says "NAME P% WHERE the batch median" with lo <= P <= hi */
static int pct_in(const char *text, const char *name, const char *where, double lo, double hi)
{
    char key[64], w[16];
    const char *q;
    double pct;
    snprintf(key, sizeof key, "%s ", name);
    for (q = strstr(text, key); q; q = strstr(q + 1, key))
        if ((q == text || q[-1] == ' ') && sscanf(q + strlen(key), "%lf%% %15s", &pct, w) == 2 &&
            strcmp(w, where) == 0)
        {
            if (!(pct >= lo && pct <= hi))
                print_message("  %s %g%% %s: outside [%g, %g]\n", name, pct, where, lo, hi);
            return pct >= lo && pct <= hi;
        }
    print_message("  no '%s ... %% %s' in: %s\n", name, where, text);
    return 0;
}

static void test_planted_outliers_over_many_batches(void **state)
{
    enum { N = 60, B = 40 };
    lf_batch_row *rows = calloc(N, sizeof *rows);
    unsigned long long seed = 7;
    int b;
    (void)state;
    for (b = 0; b < B; b++) {
        size_t k, nf;
        for (k = 0; k < N; k++) {
            double v[6];
            char name[32];
            size_t j;
            static const double spread[6] = {0.08, 0.0, 0.04, 0.015, 0.015, 0.04};
            for (j = 0; j < 6; j++)
                v[j] = NOMINAL[j] * (1.0 + spread[j] * gauss(&seed));
            v[1] = NOMINAL[1] + 3e4 * gauss(&seed);
            if (k == 5) /* a worn lining */
                v[3] *= 0.82, v[4] *= 0.82;
            if (k == 17) /* a stiff rig */
                v[0] *= 2.5;
            snprintf(name, sizeof name, "dev-%02zu.csv", k);
            make_row(&rows[k], name, v, 300.0 * (1.0 + 0.01 * gauss(&seed)));
            rows[k].ratio = 1.0 + 0.02 * gauss(&seed);
            if (k == 33) { /* a noisy load cell, its fit as good as any */
                rows[k].noise *= 3.0;
                rows[k].rms *= 3.0;
            }
            if (k == 41) { /* a missing effect: a worse fit, and the diagnosis says so */
                rows[k].ratio = 1.6;
                rows[k].rms = 480.0;
                rows[k].adequate = 0;
                strcpy(rows[k].verdict, "add-effect");
                strcpy(rows[k].verdict_text, "add thermal");
            }
        }
        assert_int_equal(lf_batch_flag_outliers(rows, N, NULL, &nf, NULL), LF_OK);
        if (nf != 4)
            for (k = 0; k < N; k++)
                if (rows[k].flags)
                    print_message("batch %d dev %zu: %s\n", b, k, rows[k].flag_text);
        assert_int_equal(nf, 4);
        assert_int_equal(rows[5].flags, LF_BATCH_PARAM);
        /* 18 % low, give or take the device's own spread */
        assert_true(pct_in(rows[5].flag_text, "Fc", "below", 13.0, 23.0));
        assert_true(pct_in(rows[5].flag_text, "Fs", "below", 13.0, 23.0));
        assert_int_equal(rows[17].flags, LF_BATCH_PARAM);
        assert_true(pct_in(rows[17].flag_text, "sigma0", "above", 50.0, 300.0));
        assert_int_equal(rows[33].flags, LF_BATCH_NOISE);
        assert_int_equal(rows[41].flags, LF_BATCH_FIT | LF_BATCH_MODEL);
        assert_non_null(strstr(rows[41].flag_text, "add thermal"));
        for (k = 0; k < N; k++)
            if (k != 5 && k != 17 && k != 33 && k != 41)
                assert_int_equal(rows[k].flags, 0);
    }
    free(rows);
}

static void test_weak_test_and_small_batches(void **state)
{
    enum { N = 20 };
    lf_batch_row rows[N];
    size_t k, nf;
    unsigned long long seed = 3;
    (void)state;
    for (k = 0; k < N; k++) {
        double v[6];
        size_t j;
        for (j = 0; j < 6; j++)
            v[j] = NOMINAL[j] * (1.0 + 0.01 * gauss(&seed));
        make_row(&rows[k], "d.csv", v, 300.0);
    }
    /* far off, but its own interval is wider still: not flagged */
    rows[3].value[2] *= 1.5;
    rows[3].se[2] = 0.4 * rows[3].value[2];
    /* not identifiable: left out */
    rows[4].value[1] *= 3.0;
    rows[4].identifiable[1] = 0;
    assert_int_equal(lf_batch_flag_outliers(rows, N, NULL, &nf, NULL), LF_OK);
    assert_int_equal(nf, 0);
    assert_true(fabs(rows[3].z[2]) > 5.0);
    assert_true(isnan(rows[4].z[1]));
    /* too few devices: no statistics at all */
    rows[0].value[3] *= 0.5;
    assert_int_equal(lf_batch_flag_outliers(rows, 5, NULL, &nf, NULL), LF_OK);
    assert_int_equal(nf, 0);
    assert_true(isnan(rows[0].z[3]));
    /* a failed fit counts as flagged; mixed models are refused */
    lf_batch_row_failed("bad.csv", "cannot read 'x'", &rows[1]);
    assert_int_equal(lf_batch_flag_outliers(rows, N, NULL, &nf, NULL), LF_OK);
    assert_true(rows[1].flags & LF_BATCH_FAILED);
    strcpy(rows[2].model, "lugre+thermal");
    {
        lf_error err;
        lf_error_clear(&err);
        assert_int_equal(lf_batch_flag_outliers(rows, N, NULL, NULL, &err), LF_EUSAGE);
        assert_non_null(strstr(err.msg, "mixes models"));
    }
}

static void test_rows_read_back_and_summaries(void **state)
{
    const char *dir = tu_tmpdir();
    lf_paramset *ps = tu_paramset("lugre", NOMINAL, NULL, NULL, 0);
    char *text, *buf = NULL;
    size_t len = 0, j;
    lf_batch_row rows[12];
    FILE *fp;
    const char *diag = "{\"noise_estimate\": 301.5, \"rms_over_noise\": 1.02, \"adequate\": true, "
                       "\"rms\": 307.5, \"verdict\": {\"kind\": \"adequate\", \"effect\": null, "
                       "\"text\": \"adequate: at the floor\"}}";
    (void)state;
    (void)dir;
    for (j = 0; j < 6; j++) {
        ps->stderr_[j] = 1e-3 * ps->value[j];
        ps->ci_lo[j] = ps->value[j] * 0.998;
        ps->ci_hi[j] = ps->value[j] * 1.002;
        ps->identifiable[j] = 1;
    }
    ps->fit.present = 1;
    ps->fit.n = 6001;
    ps->fit.rms = 307.5;
    text = lf_paramset_dump(ps, NULL);
    assert_non_null(text);
    assert_int_equal(lf_batch_row_read("dev-1.csv", text, diag, NULL, &rows[0], NULL), LF_OK);
    assert_int_equal(rows[0].ok, 1);
    assert_string_equal(rows[0].model, "lugre");
    assert_int_equal(rows[0].np, 6);
    assert_true(rows[0].value[3] == NOMINAL[3]);
    assert_true(rows[0].se[3] == 1e-3 * NOMINAL[3]);
    assert_int_equal(rows[0].n, 6001);
    assert_true(rows[0].noise == 301.5 && rows[0].ratio == 1.02 && rows[0].adequate);
    assert_string_equal(rows[0].verdict, "adequate");
    {
        lf_error err;
        lf_error_clear(&err);
        assert_int_equal(lf_batch_row_read("x.csv", text, "{bad", NULL, &rows[1], &err), LF_EDATA);
        assert_non_null(strstr(err.msg, "x.csv"));
    }
    for (j = 1; j < 12; j++) {
        rows[j] = rows[0];
        rows[j].value[0] *= 1.0 + 0.001 * (double)j;
    }
    lf_batch_row_failed("broken.csv", "cannot read 'nope'", &rows[11]);
    assert_int_equal(lf_batch_flag_outliers(rows, 12, NULL, NULL, NULL), LF_OK);
    fp = open_memstream(&buf, &len);
    assert_int_equal(lf_batch_summary_csv(fp, rows, 12, NULL), LF_OK);
    fclose(fp);
    assert_non_null(strstr(buf, "file,status,model,n,sigma0 [N/m],sigma0_stderr"));
    assert_non_null(strstr(buf, "broken.csv,failed"));
    {
        size_t lines = 0;
        const char *q;
        for (q = buf; *q; q++)
            lines += *q == '\n';
        assert_int_equal(lines, 13);
    }
    free(buf);
    buf = NULL;
    fp = open_memstream(&buf, &len);
    assert_int_equal(lf_batch_summary_json(fp, rows, 12, NULL, NULL), LF_OK);
    fclose(fp);
    assert_non_null(strstr(buf, "\"devices\": 12"));
    assert_non_null(strstr(buf, "\"flagged\": 1"));
    free(buf);
    buf = NULL;
    fp = open_memstream(&buf, &len);
    assert_int_equal(lf_batch_summary_text(fp, rows, 12, NULL, NULL), LF_OK);
    fclose(fp);
    assert_non_null(strstr(buf, "12 devices, model lugre"));
    assert_non_null(strstr(buf, "broken.csv"));
    assert_non_null(strstr(buf, "1 device flagged"));
    free(buf);
    free(text);
    lf_paramset_free(ps);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_planted_outliers_over_many_batches),
        cmocka_unit_test(test_weak_test_and_small_batches),
        cmocka_unit_test(test_rows_read_back_and_summaries),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
