/* lugrefit compare — several parameter sets side by side on one test
 * (flags and printing only; the numbers come from lf_report_compare). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/params.h"
#include "lugrefit/report.h"

#define MAXSETS 32

static void help(void)
{
    printf(
        "usage: lugrefit compare DATA.csv --params A.json --params B.json [...] [--json]\n"
        "                        [data flags]\n\n"
        "Replays every parameter set through the measured stroke of DATA.csv and prints\n"
        "them side by side: how large the residual is, how it compares with the noise of\n"
        "the force channel, which set the information criteria prefer, and where (in which\n"
        "velocity regime) each set misses. The sets may come from different models\n"
        "(e.g. a fit of lugre and one of lugre+thermal) or be one model's fits to\n"
        "different tests.\n\n"
        "options:\n"
        "  --params P.json   a parameter set (lugrefit-params/1); give it once per set\n"
        "                    (at most %d); the columns are named after the files\n"
        "  --json            print one JSON document on stdout:\n"
        "                    {\"data\": PATH, \"n\": N, \"noise_estimate\": S, \"sets\": [{\"name\",\n"
        "                    \"model\", \"k\", \"n\", \"ssr\", \"rms\", \"rel_rms\", \"aic\", \"bic\",\n"
        "                    \"rms_over_noise\", \"regimes\": [{\"name\", \"n\", \"rms\"}, ...]}, ...]}\n"
        "                    (SI units: rms in N; null where a number does not exist)\n"
        "%s\n"
        "What the rows mean:\n"
        "  rms, rel_rms   sqrt(SSR/n) [N] and rms over the rms of the measured force.\n"
        "  rms / noise    the rms over a model-free estimate of the force channel's white\n"
        "                 noise (from fourth differences of the measured force). Near 1:\n"
        "                 the residual is only noise and no model can do better on these\n"
        "                 data. Clearly above 1 (say 1.2 and up): the model misses\n"
        "                 something systematic - 'lugrefit diagnose' says what.\n"
        "  AIC, BIC       information criteria, AIC = n ln(SSR/n) + 2k and\n"
        "                 BIC = n ln(SSR/n) + k ln(n), k = the number of parameters the set\n"
        "                 does not mark \"fixed\". Both reward a smaller residual and charge\n"
        "                 for every extra parameter (BIC more so on long records), so they\n"
        "                 tell whether an added effect earns its parameters. Only differences\n"
        "                 between sets on the same data mean anything: a difference below 2\n"
        "                 is no evidence, 4-7 some, above 10 decisive for the lower one.\n"
        "  regimes        rms residual where the damper sticks (|v| < 2%% of max|v|),\n"
        "                 slides each way (sliding +/-; the three partition the samples),\n"
        "                 and near reversals (within 3 samples of a sign change of v; an\n"
        "                 overlay on the others). A set that is good overall but poor near\n"
        "                 reversals has the presliding part (sigma0, sigma1) wrong; poor\n"
        "                 sticking points to Fs/vs; poor sliding to Fc, sigma2.\n"
        "The best (lowest) value of each row is marked '*'.\n\n"
        "example:\n"
        "  lugrefit compare datasets/friction-13kip.csv --params fits/thesis-table1-13kip.json \\\n"
        "      --params fit.json\n\n"
        "exit codes: 0 ok, 64 usage, 65 bad data or parameters (or a set that cannot be\n"
        "replayed on the data), 66 DATA.csv or a parameter file missing or unreadable,\n"
        "70 internal failure\n",
        MAXSETS, tool_data_flags_help);
}

int cmd_compare(int argc, char **argv)
{
    tool_data_flags df = {0};
    const char *data = NULL, *files[MAXSETS];
    lf_paramset *sets[MAXSETS] = {0};
    size_t nsets = 0, k;
    int json = 0, i, r, rc = LF_OK;
    lf_error err = {0};
    lf_history *h = NULL;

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
            if (nsets == MAXSETS)
                return tool_usage_error("compare", "at most %d parameter sets", MAXSETS);
            files[nsets++] = v;
            continue;
        }
        if (tool_flag(argv, i, "--json")) {
            json = 1;
            continue;
        }
        if (a[0] == '-' && a[1])
            return tool_usage_error("compare", "unknown option '%s'", a);
        if (data)
            return tool_usage_error("compare", "one data file at a time (got '%s' and '%s')",
                                    data, a);
        data = a;
    }
    if (!data)
        return tool_usage_error("compare", "no data file given");
    if (!nsets)
        return tool_usage_error("compare", "no parameter set given (--params P.json, once per "
                                           "set)");
    for (k = 0; k < nsets; k++)
        if (!(sets[k] = tool_params_read(files[k], &err))) {
            rc = tool_fail(&err);
            goto done;
        }
    if ((rc = tool_load_history(data, &df, 1, &h, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if ((rc = lf_report_compare(stdout, h, (const lf_paramset *const *)sets, files, nsets, json,
                                &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
done:
    lf_history_free(h);
    for (k = 0; k < nsets; k++)
        lf_paramset_free(sets[k]);
    return rc;
}
