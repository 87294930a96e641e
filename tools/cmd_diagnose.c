/* lugrefit diagnose — where and why a model fails, and which effect is
 * missing (flags and printing only; the analysis is lf_diagnose). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/diagnose.h"
#include "lugrefit/effect.h"
#include "lugrefit/params.h"

static void help(void)
{
    printf(
        "usage: lugrefit diagnose DATA.csv --params FIT.json [--json] [--plots DIR]\n"
        "                         [--candidates all|E1,E2] [options] [data flags]\n\n"
        "Where and why the model of FIT.json fails on DATA.csv, which physical effect is\n"
        "missing, and what the error would fall to with it. In order:\n"
        "  1. the data, judged before the model: stroke quantisation or noise that makes the\n"
        "     differenced velocity chatter (its force consequence sigma0*q/sqrt(12) against\n"
        "     the force noise), clipped channels, a force offset at rest before the first\n"
        "     motion, a drifting force zero, gaps in the sampling - each with what to do;\n"
        "  2. the noise floor: a model-free estimate of the force channel's white noise\n"
        "     (fourth differences) and rms/noise;\n"
        "  3. where it fails: the rms residual while sticking, sliding each way,\n"
        "     accelerating / decelerating, near reversals, early / middle / late in the test\n"
        "     and in stroke bins, the worst named;\n"
        "  4. the residual itself: lag-1 autocorrelation, Ljung-Box whiteness, correlation\n"
        "     with velocity, stroke, time and the dissipated energy;\n"
        "  5. which effect is missing: every effect of the catalogue (and of --plugin files)\n"
        "     that the model lacks is tested as an extension of it - a score (Lagrange\n"
        "     multiplier) test at the fitted parameters for all, and for the most promising\n"
        "     a refit and a likelihood-ratio test, n*ln(SSR0/SSR1) against chi2(k), k = the\n"
        "     effect's parameters. Significant at p < alpha/(effects tested), material when\n"
        "     the rms falls by at least 2%% of the noise, ranked by delta BIC =\n"
        "     n*ln(SSR1/SSR0) + k*ln(n). Effects whose fitted force changes look alike\n"
        "     (cosine > 0.9, gains within 10%%) are reported as indistinguishable, with the\n"
        "     test that would separate them;\n"
        "  6. the verdict: adequate (rms/noise below 1.1 and no candidate significant and\n"
        "     material), add an effect (with the fit command), fix the data first, refit,\n"
        "     or unexplained.\n\n"
        "options:\n"
        "  --params FIT.json      the parameter set to diagnose (lugrefit-params/1); required\n"
        "  --json                 print one JSON document on stdout:\n"
        "                         {\"n\", \"rms\", \"noise_estimate\", \"rms_over_noise\",\n"
        "                         \"adequate\", \"regimes\": [{\"name\", \"n\", \"rms\", ...}],\n"
        "                         \"candidates\": [{\"effect\", \"statistic\", \"p_value\",\n"
        "                         \"significant\", \"predicted_rms\", \"explanation\",\n"
        "                         \"indistinguishable_from\", ...}], \"data\": [{\"kind\",\n"
        "                         \"severity\", \"message\", \"action\"}], \"whiteness\",\n"
        "                         \"correlations\", \"worst_regime\", \"indistinguishable\",\n"
        "                         \"verdict\", \"seconds\", ...} (SI; null where no number exists)\n"
        "  --plots DIR            residual against time, velocity, stroke and dissipated\n"
        "                         energy: DIR/diagnose-residual-{time,velocity,stroke,energy}.png\n"
        "  --candidates LIST      all (default) or a comma list of effects to test\n"
        "  -o START.json          write the suggested model's parameters as the diagnosis\n"
        "                         refitted them (lugrefit-params/1), a start for\n"
        "                         'lugrefit fit DATA --model M+E --start START.json'; nothing is\n"
        "                         written when there is nothing to add\n"
        "  --alpha A              family-wise significance level (default 0.01)\n"
        "  --refit N              refit at most N candidates (default 4)\n"
        "%s\n"
        "example:\n"
        "  lugrefit fit test.csv -o fit.json\n"
        "  lugrefit diagnose test.csv --params fit.json\n"
        "  lugrefit fit test.csv --model lugre+thermal -o fit2.json   (if it says: add thermal)\n\n"
        "exit codes: 0 ok (whatever the verdict), 64 usage, 65 bad data or parameters,\n"
        "66 a file missing or unreadable, 70 internal failure, 73 a figure cannot be created\n",
        tool_data_flags_help);
}

/* -o: the suggested candidate's refitted parameters as a start file. */
static int save_start(const lf_diagnosis *d, const char *path, lf_error *err)
{
    const lf_diag_candidate *c = NULL;
    lf_model *m = NULL;
    lf_paramset *ps = NULL;
    size_t k;
    int rc;
    for (k = 0; k < d->ncand && d->suggest; k++)
        if (strcmp(d->cand[k].effect, d->suggest) == 0)
            c = &d->cand[k];
    if (!c) {
        fprintf(stderr, "lugrefit: diagnose: nothing to add, so no start file written (%s)\n",
                path);
        return LF_OK;
    }
    if (!(m = tool_model_alloc(c->model, err)))
        return err->status ? err->status : LF_EINTERNAL;
    if (m->np != c->np) {
        lf_model_free(m);
        return lf_error_set(err, LF_EINTERNAL, "model %s: parameter count mismatch", c->model);
    }
    if (!(ps = lf_paramset_alloc(m, err))) {
        lf_model_free(m);
        return LF_EINTERNAL;
    }
    memcpy(ps->value, c->theta, m->np * sizeof(double));
    rc = lf_paramset_write(ps, path, err);
    lf_paramset_free(ps);
    lf_model_free(m);
    return rc;
}

int cmd_diagnose(int argc, char **argv)
{
    tool_data_flags df = {0};
    const char *data = NULL, *params = NULL, *plots = NULL, *cands = NULL, *out = NULL;
    int json = 0, i, r, rc = LF_OK;
    lf_error err = {0};
    lf_history *h = NULL;
    lf_paramset *ps = NULL;
    lf_diagnosis *d = NULL;
    lf_diagnose_options opt;

    lf_diagnose_default_options(&opt);
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v;
        if (tool_is_help(a)) {
            help();
            return 0;
        }
        if ((r = tool_data_flag(argc, argv, &i, &df)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--params", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            if (params)
                return tool_usage_error("diagnose", "--params given twice");
            params = v;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--plots", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            plots = v;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "-o", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            out = v;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--candidates", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            cands = v;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--alpha", &v)) != 0) {
            char *end;
            if (r < 0)
                return LF_EUSAGE;
            opt.alpha = strtod(v, &end);
            if (*end || !(opt.alpha > 0 && opt.alpha < 1))
                return tool_usage_error("diagnose", "--alpha '%s': expected a number in (0, 1)",
                                        v);
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--refit", &v)) != 0) {
            char *end;
            long k;
            if (r < 0)
                return LF_EUSAGE;
            k = strtol(v, &end, 10);
            if (*end || k < 0 || k > 64)
                return tool_usage_error("diagnose", "--refit '%s': expected 0..64", v);
            opt.refit_max = (size_t)k;
            if (opt.refit_min > opt.refit_max)
                opt.refit_min = opt.refit_max;
            continue;
        }
        if (tool_flag(argv, i, "--json")) {
            json = 1;
            continue;
        }
        if (a[0] == '-' && a[1])
            return tool_usage_error("diagnose", "unknown option '%s'", a);
        if (data)
            return tool_usage_error("diagnose", "one data file at a time (got '%s' and '%s')",
                                    data, a);
        data = a;
    }
    if (!data)
        return tool_usage_error("diagnose", "no data file given");
    if (!params)
        return tool_usage_error("diagnose", "no parameter set given (--params FIT.json; make "
                                            "one with 'lugrefit fit DATA.csv -o FIT.json')");
    if (!(ps = tool_params_read(params, &err))) {
        rc = tool_fail(&err);
        goto done;
    }
    if ((rc = tool_load_history(data, &df, 1, &h, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    opt.registry = tool_registry();
    opt.candidates = cands;
    if ((rc = lf_diagnose(h, ps, &opt, &d, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (plots && (rc = lf_diagnosis_plots(plots, d, h, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (out && (rc = save_start(d, out, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    rc = json ? lf_diagnosis_write_json(stdout, d, &err)
              : lf_diagnosis_write_text(stdout, d, data, &err);
    if (rc != LF_OK)
        tool_fail(&err);
    else if (out && d->suggest && !df.quiet)
        fprintf(stderr, "lugrefit: wrote %s (the refit of %s+%s): lugrefit fit %s --model %s+%s "
                        "--start %s\n",
                out, d->model, d->suggest, data, d->model, d->suggest, out);
    if (plots && !json && rc == LF_OK && !df.quiet)
        fprintf(stderr, "lugrefit: figures in %s/diagnose-residual-*.png\n", plots);
done:
    lf_diagnosis_free(d);
    lf_history_free(h);
    lf_paramset_free(ps);
    return rc;
}
