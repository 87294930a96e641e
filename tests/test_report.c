/* Fit reports: the Markdown report of a fit on a synthetic thesis-like
 * test (parameters, rms, identifiability, the four residual surfaces each
 * with its best grid point at the fit, figure links relative to the
 * report), the --plots figures (PNG signatures, mkdir -p, an impossible
 * directory), and the comparison of parameter sets (the truth beats a
 * wrong Fs in rms/AIC/BIC; the velocity regimes partition the samples,
 * checked exactly on a hand-made velocity record). */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "lugrefit/atomic.h"
#include "lugrefit/fit.h"
#include "lugrefit/params.h"
#include "lugrefit/report.h"
#include "lugrefit/synth.h"

/* Under LeakSanitizer: fontconfig (loaded by the cairo PNG driver) keeps
 * its cache until exit by design. */
const char *__lsan_default_suppressions(void);
const char *__lsan_default_suppressions(void)
{
    return "leak:libfontconfig\nleak:libcairo\nleak:libpango\n";
}

static const double P13[LF_P_NBASE] = {1.5762e9, 2.0e5, 1.7513e5, 53240.0, 62275.0, 3.048e-3};

typedef struct fixture {
    lf_model *m;
    lf_history *h;
    lf_fit_result *fit;
} fixture;

static int setup(void **state)
{
    fixture *fx = calloc(1, sizeof *fx);
    lf_synth_options so;
    lf_error err;
    const lf_history *hs[1];
    if (!fx)
        return -1;
    fx->m = lf_model_alloc("lugre", NULL);
    lf_synth_default_options(&so);
    so.program = "thesis";
    so.duration = 30.0;
    so.rate = 200.0;
    so.force_noise = 266.0;
    so.seed = 1;
    fx->h = lf_synth_make(fx->m, P13, &so, NULL, &err);
    if (!fx->m || !fx->h)
        return -1;
    hs[0] = fx->h;
    if (lf_fit(fx->m, hs, 1, NULL, &fx->fit, &err) != LF_OK) {
        fprintf(stderr, "fit failed: %s\n", err.msg);
        return -1;
    }
    *state = fx;
    return 0;
}

static int teardown(void **state)
{
    fixture *fx = *state;
    if (fx) {
        lf_fit_result_free(fx->fit);
        lf_history_free(fx->h);
        lf_model_free(fx->m);
        free(fx);
    }
    return 0;
}

static char *slurp(const char *path)
{
    FILE *fp = fopen(path, "rb");
    long n;
    char *buf;
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    n = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    buf = malloc((size_t)n + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)n, fp), (size_t)n);
    buf[n] = '\0';
    fclose(fp);
    return buf;
}

static int is_png(const char *path)
{
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    unsigned char b[8];
    FILE *fp = fopen(path, "rb");
    size_t n;
    if (!fp)
        return 0;
    n = fread(b, 1, 8, fp);
    fclose(fp);
    return n == 8 && memcmp(b, sig, 8) == 0;
}

static lf_paramset *paramset(const lf_model *m, const double *p)
{
    lf_paramset *ps = lf_paramset_alloc(m, NULL);
    size_t j;
    assert_non_null(ps);
    for (j = 0; j < LF_P_NBASE; j++)
        ps->value[j] = p[j];
    return ps;
}

/* ---------------------------------------------------------- markdown */

static void test_markdown_report(void **state)
{
    fixture *fx = *state;
    const lf_history *hs[1] = {fx->h};
    const char *dir = tu_tmpdir();
    char path[4200], figs[4200], rms[64], *text, *sec;
    lf_report_fit_options o;
    lf_error err;
    lf_atomic *a;
    static const char *const names[] = {"sigma0", "sigma1", "sigma2", "Fc", "Fs", "vs"};
    static const char *const sections[] = {
        "### SSR against sigma0", "### SSR against sigma1", "### SSR against sigma2",
        "### SSR over Fs and vs"};
    static const char *const pngs[] = {"](figs/surface-sigma0.png)", "](figs/surface-sigma1.png)",
                                       "](figs/surface-sigma2.png)", "](figs/surface-Fs-vs.png)",
                                       "](figs/fit-1-force.png)",
                                       "](figs/fit-1-residual-velocity.png)"};
    size_t k;
    int rc;

    snprintf(path, sizeof path, "%s/fit.md", dir);
    snprintf(figs, sizeof figs, "%s/figs", dir);
    lf_report_fit_default_options(&o);
    o.figures = figs;
    o.report_path = path;
    o.command = "lugrefit fit synthetic.csv --report fit.md --plots figs";
    a = lf_atomic_open(path, &err);
    assert_non_null(a);
    rc = lf_report_fit_markdown(lf_atomic_stream(a), fx->fit, hs, 1, &o, &err);
    if (rc != LF_OK)
        fail_msg("report failed: %s", err.msg);
    assert_int_equal(lf_atomic_commit(a, &err), LF_OK);
    /* no clock here: speed is measured by lugrefit bench (a wall-clock
     * figure means nothing on a loaded machine or under the sanitizers) */
    print_message("  report with four surfaces (rms %.4g N)\n", fx->fit->rms);

    text = slurp(path);
    assert_non_null(strstr(text, "# Fit report: lugre"));
    for (k = 0; k < 6; k++) {
        char cell[32];
        snprintf(cell, sizeof cell, "| %s |", names[k]);
        if (!strstr(text, cell))
            fail_msg("no parameter row for %s", names[k]);
    }
    snprintf(rms, sizeof rms, "| rms residual [N] | %.6g |", fx->fit->rms);
    assert_non_null(strstr(text, rms));
    assert_non_null(strstr(text, "rms residual [kip]"));
    assert_non_null(strstr(text, "| identifiable |"));
    assert_non_null(strstr(text, "rms / noise"));
    assert_non_null(strstr(text, "| AIC |"));
    assert_non_null(strstr(text, "| BIC |"));
    assert_non_null(strstr(text, "## Correlations"));
    assert_non_null(strstr(text, "sha256"));
    assert_non_null(strstr(text, o.command));
    /* the links are relative to the report's folder */
    for (k = 0; k < sizeof pngs / sizeof *pngs; k++)
        if (!strstr(text, pngs[k]))
            fail_msg("no link %s", pngs[k]);
    /* every surface: a drawing, a minima table, the best grid point at the fit */
    for (k = 0; k < 4; k++) {
        const char *end, *steps;
        size_t nsteps = 99;
        sec = strstr(text, sections[k]);
        if (!sec)
            fail_msg("no section '%s'", sections[k]);
        end = k < 3 ? strstr(sec, sections[k + 1]) : sec + strlen(sec);
        assert_non_null(end);
        assert_non_null(strstr(sec, "```text"));
        assert_true(strstr(sec, "local minim") && strstr(sec, "local minim") < end);
        steps = strstr(sec, "grid step");
        assert_true(steps && steps < end);
        while (steps > sec && steps[-1] != '(')
            steps--;
        assert_int_equal(sscanf(steps, "%zu", &nsteps), 1);
        print_message("  %-28s best grid point %zu step(s) from the fit\n", sections[k] + 4,
                      nsteps);
        /* sigma1 may be undetermined by this test: then its curve is flat
         * and the report must say so instead */
        if (k == 1 && fx->fit->params->identifiable[LF_P_SIGMA1] == 0 && nsteps > 1)
            assert_true(strstr(sec, "does not determine") || strstr(sec, "valley is flat"));
        else
            assert_true(nsteps <= 1);
    }
    free(text);

    /* without figures there is no link; NULL arguments are refused */
    {
        FILE *fp = tmpfile();
        assert_non_null(fp);
        lf_report_fit_default_options(&o);
        o.surfaces = 0;
        assert_int_equal(lf_report_fit_markdown(fp, fx->fit, hs, 1, &o, &err), LF_OK);
        rewind(fp);
        {
            char line[1024];
            while (fgets(line, sizeof line, fp))
                assert_null(strstr(line, "!["));
        }
        fclose(fp);
        assert_int_equal(lf_report_fit_markdown(NULL, fx->fit, hs, 1, NULL, &err), LF_EINTERNAL);
        assert_int_equal(lf_report_fit_markdown(stdout, NULL, hs, 1, NULL, &err), LF_EINTERNAL);
        assert_int_equal(lf_report_fit_markdown(stdout, fx->fit, hs, 0, NULL, &err),
                         LF_EINTERNAL);
    }
}

/* ----------------------------------------------------------- figures */

static void test_plot_fit(void **state)
{
    fixture *fx = *state;
    const lf_history *hs[1] = {fx->h};
    const char *dir = tu_tmpdir();
    static const char *const which[] = {"force", "residual-velocity", "sigma0", "sigma1",
                                        "sigma2", "Fs-vs"};
    char figs[4200], path[4400], name[64], *blocker;
    lf_error err;
    size_t k;
    int rc;

    snprintf(figs, sizeof figs, "%s/deep/er/figs", dir); /* mkdir -p */
    rc = lf_plot_fit(figs, fx->fit, hs, 1, &err);
    if (rc != LF_OK)
        fail_msg("lf_plot_fit: %s", err.msg);
    for (k = 0; k < 6; k++) {
        assert_non_null(lf_plot_fit_name(which[k], 0, name, sizeof name));
        snprintf(path, sizeof path, "%s/%s", figs, name);
        if (!is_png(path))
            fail_msg("%s is not a PNG", path);
    }
    assert_string_equal(lf_plot_fit_name("force", 1, name, sizeof name), "fit-2-force.png");
    assert_null(lf_plot_fit_name("nonsense", 0, name, sizeof name));
    /* a directory that cannot exist: under a regular file */
    blocker = tu_write_file(dir, "plain-file", "x", 0);
    snprintf(figs, sizeof figs, "%s/figs", blocker);
    assert_int_equal(lf_plot_fit(figs, fx->fit, hs, 1, &err), LF_ECANTCREAT);
    assert_non_null(strstr(err.msg, "plain-file"));
    free(blocker);
    if (getenv("LF_TEST_KEEP"))
        print_message("  figures kept in %s/deep/er/figs\n", dir);
}

/* ----------------------------------------------------------- compare */

static void test_compare_truth_beats_wrong_fs(void **state)
{
    fixture *fx = *state;
    double wrong[LF_P_NBASE];
    lf_paramset *truth, *bad;
    const lf_paramset *sets[2];
    const char *names[2] = {"truth.json", "wrong-Fs.json"};
    lf_compare_stats a, b;
    lf_error err;
    size_t k, n;
    char buf[8192];
    FILE *fp;

    memcpy(wrong, P13, sizeof wrong);
    wrong[LF_P_FS] *= 1.10;
    truth = paramset(fx->m, P13);
    bad = paramset(fx->m, wrong);
    sets[0] = truth;
    sets[1] = bad;

    assert_int_equal(lf_report_compare_stats(fx->h, truth, &a, &err), LF_OK);
    assert_int_equal(lf_report_compare_stats(fx->h, bad, &b, &err), LF_OK);
    print_message("  truth: rms %.4g N, rms/noise %.4f, AIC %.6g; Fs+10%%: rms %.4g N, AIC "
                  "%.6g\n",
                  a.rms, a.rms_over_noise, a.aic, b.rms, b.aic);
    assert_int_equal(a.n, fx->h->n);
    assert_int_equal(a.k, 6);
    assert_true(a.rms < b.rms);
    assert_true(a.aic < b.aic);
    assert_true(a.bic < b.bic);
    assert_true(a.rel_rms < b.rel_rms);
    assert_true(fabs(a.rms / 266.0 - 1.0) < 0.05);    /* the injected noise */
    assert_true(fabs(a.rms_over_noise - 1.0) < 0.1);  /* model-free estimate agrees */
    /* AIC/BIC by their definitions */
    assert_true(tu_close_rel(a.aic, (double)a.n * log(a.ssr / (double)a.n) + 12.0, 1e-12));
    assert_true(tu_close_rel(a.bic, (double)a.n * log(a.ssr / (double)a.n) +
                                        6.0 * log((double)a.n), 1e-12));
    /* sticking + sliding± partition the samples; near reversal overlays */
    n = a.regime_n[0] + a.regime_n[1] + a.regime_n[2];
    assert_int_equal(n, a.n);
    assert_true(a.regime_n[0] > 0 && a.regime_n[1] > 0 && a.regime_n[2] > 0);
    assert_true(a.regime_n[3] > 0 && a.regime_n[3] < a.n);
    for (k = 0; k < LF_REPORT_NREGIMES; k++) {
        assert_int_equal(a.regime_n[k], b.regime_n[k]); /* model-independent */
        assert_string_equal(a.regime_name[k], b.regime_name[k]);
    }
    {
        /* the regimes' SSR add up to the total */
        double s = 0.0;
        for (k = 0; k < 3; k++)
            s += a.regime_rms[k] * a.regime_rms[k] * (double)a.regime_n[k];
        assert_true(tu_close_rel(s, a.ssr, 1e-9));
    }
    /* a fixed parameter is not counted in k */
    truth->fixed[LF_P_SIGMA1] = 1;
    assert_int_equal(lf_report_compare_stats(fx->h, truth, &b, &err), LF_OK);
    assert_int_equal(b.k, 5);
    assert_true(tu_close_rel(a.aic - b.aic, 2.0, 1e-9));
    truth->fixed[LF_P_SIGMA1] = 0;

    /* JSON */
    fp = tmpfile();
    assert_non_null(fp);
    assert_int_equal(lf_report_compare(fp, fx->h, sets, names, 2, 1, &err), LF_OK);
    rewind(fp);
    memset(buf, 0, sizeof buf);
    assert_true(fread(buf, 1, sizeof buf - 1, fp) > 0);
    fclose(fp);
    assert_int_equal(buf[0], '{');
    assert_non_null(strstr(buf, "\"sets\": [{\"name\": \"truth.json\", \"model\": \"lugre\""));
    assert_non_null(strstr(buf, "\"name\": \"wrong-Fs.json\""));
    assert_non_null(strstr(buf, "\"regimes\": [{\"name\": \"sticking\", \"n\": "));
    assert_non_null(strstr(buf, "\"rms_over_noise\": "));
    assert_null(strstr(buf, "nan"));
    assert_int_equal(buf[strlen(buf) - 1], '\n');

    /* text: the truth's column carries the marks */
    fp = tmpfile();
    assert_non_null(fp);
    assert_int_equal(lf_report_compare(fp, fx->h, sets, names, 2, 0, &err), LF_OK);
    rewind(fp);
    memset(buf, 0, sizeof buf);
    assert_true(fread(buf, 1, sizeof buf - 1, fp) > 0);
    fclose(fp);
    {
        const char *row = strstr(buf, "\nAIC ");
        const char *eol, *star;
        assert_non_null(row);
        eol = strchr(row + 1, '\n');
        star = strchr(row, '*');
        assert_true(star && star < eol);
        /* the star follows the first column's number, not the second */
        assert_true(strchr(star + 1, '*') == NULL || strchr(star + 1, '*') > eol);
        assert_true(strspn(star + 1, " ") > 2);
    }
    fputs(buf, stdout);

    /* errors */
    assert_int_equal(lf_report_compare(fp = tmpfile(), fx->h, sets, names, 0, 0, &err),
                     LF_EINTERNAL);
    fclose(fp);
    assert_int_equal(lf_report_compare(stdout, NULL, sets, names, 2, 0, &err), LF_EINTERNAL);
    lf_paramset_free(truth);
    lf_paramset_free(bad);
}

/* A hand-made velocity record with known regimes:
 *   i       0   1..6  7,8   9..14  15..19
 *   v       0   +1    0     -1     +0.01   (max|v| = 1: sticking < 0.02)
 * sign changes 6 -> 9 and 14 -> 15, so near reversal = 4..11 ∪ 12..17. */
static void test_compare_regimes_exact(void **state)
{
    lf_model *m = lf_model_alloc("lugre", NULL);
    lf_history *h = lf_history_alloc(20, 1, NULL);
    lf_paramset *ps;
    lf_compare_stats st;
    lf_error err;
    double v[20];
    size_t i;
    (void)state;
    assert_non_null(m);
    assert_non_null(h);
    for (i = 0; i < 20; i++)
        v[i] = i == 0 ? 0.0 : i <= 6 ? 1.0 : i <= 8 ? 0.0 : i <= 14 ? -1.0 : 0.01;
    for (i = 0; i < 20; i++) {
        h->t[i] = 0.01 * (double)i;
        h->x[i] = h->x_raw[i] = i ? h->x[i - 1] + 0.01 * v[i] : 0.0;
        h->f[i] = 0.0;
    }
    assert_int_equal(lf_history_difference(h, &err), LF_OK);
    for (i = 0; i < 20; i++)
        assert_true(fabs(h->v[i] - v[i]) < 1e-9);
    ps = lf_paramset_alloc(m, NULL);
    assert_non_null(ps);
    assert_int_equal(lf_report_compare_stats(h, ps, &st, &err), LF_OK);
    assert_int_equal(st.n, 20);
    assert_string_equal(st.regime_name[0], "sticking");
    assert_int_equal(st.regime_n[0], 8);  /* 0, 7, 8, 15..19 */
    assert_int_equal(st.regime_n[1], 6);  /* 1..6 */
    assert_int_equal(st.regime_n[2], 6);  /* 9..14 */
    assert_int_equal(st.regime_n[3], 14); /* 4..17 */
    /* masked samples are left out of every regime */
    h->mask = calloc(20, 1);
    assert_non_null(h->mask);
    for (i = 0; i < 10; i++)
        h->mask[i] = 1;
    assert_int_equal(lf_report_compare_stats(h, ps, &st, &err), LF_OK);
    assert_int_equal(st.n, 10);
    assert_int_equal(st.regime_n[0] + st.regime_n[1] + st.regime_n[2], 10);
    assert_int_equal(st.regime_n[3], 6); /* 4..9 */
    /* no force: bad data */
    free(h->f);
    h->f = NULL;
    assert_int_equal(lf_report_compare_stats(h, ps, &st, &err), LF_EDATA);
    lf_paramset_free(ps);
    lf_history_free(h);
    lf_model_free(m);
}

int main(void)
{
    const struct CMUnitTest fit_tests[] = {
        cmocka_unit_test(test_markdown_report),
        cmocka_unit_test(test_plot_fit),
        cmocka_unit_test(test_compare_truth_beats_wrong_fs),
    };
    const struct CMUnitTest plain[] = {
        cmocka_unit_test(test_compare_regimes_exact),
    };
    int fails = cmocka_run_group_tests_name("report (fit)", fit_tests, setup, teardown);
    fails += cmocka_run_group_tests_name("report (regimes)", plain, NULL, NULL);
    return fails;
}
