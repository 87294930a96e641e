/* lugrefit replay — model force for a measured stroke. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/modules.h"
#include "lugrefit/params.h"
#include "lugrefit/replay.h"
#include "lugrefit/report.h"
#include "lugrefit/units.h"

static void help(void)
{
    printf("usage: lugrefit replay DATA.csv --params P.json [-o OUT.csv] [--json] [data flags]\n\n"
           "Steps the measured stroke of DATA.csv through the model in P.json and\n"
           "compares the model force with the measured force.\n\n"
           "The bristle state is advanced with the exact zero-order-hold update: the\n"
           "velocity is held over each sample interval and the linear z equation is\n"
           "solved in closed form, so the result is exact for a piecewise-linear\n"
           "stroke at any sampling rate and any sigma0. The state starts relaxed (z = 0).\n\n"
           "options:\n"
           "  --params P.json   parameter set (lugrefit-params/1, SI units)\n"
           "  --model M         replay model M (e.g. lugre+thermal) with the values of P;\n"
           "                    effects P lacks start at their null values (off)\n"
           "  -o OUT.csv        write time [s],stroke [m],velocity [m/s],force_measured [N],\n"
           "                    force_model [N],residual [N],z [m] (only the samples that\n"
           "                    count, see --max-stroke); written atomically\n"
           "  --plot OUT.png    measured and model force against time, the residual, and\n"
           "                    the force-stroke loops (PNG)\n"
           "  --json            print {\"n\",\"ssr\",\"rms\",\"rel_rms\",\"seconds\"} on stdout\n"
           "%s\n"
           "The residual is measured minus model; rms = sqrt(ssr/n); rel_rms = rms of\n"
           "the residual over rms of the measured force.\n\n"
           "example:\n"
           "  lugrefit replay datasets/friction-13kip.csv --params fits/thesis-table1-13kip.json\n"
           "  lugrefit replay datasets/friction-13kip-lvdt.csv --params datasets/friction-13kip.params.json --smooth auto\n\n"
           "exit codes: 0 ok, 64 usage, 65 bad data or parameters, 66 missing input,\n"
           "70 non-finite result, 73 output cannot be created\n",
           tool_data_flags_help);
}

static int write_csv(const char *path, const lf_history *h, const double *F, const double *z,
                     lf_error *err)
{
    lf_atomic *a = lf_atomic_open(path, err);
    FILE *fp;
    size_t i;
    if (!a)
        return LF_ECANTCREAT;
    fp = lf_atomic_stream(a);
    fprintf(fp, "time [s],stroke [m],velocity [m/s],force_measured [N],force_model [N],"
                "residual [N],z [m]\n");
    for (i = 0; i < h->n; i++) {
        if (h->mask && !h->mask[i])
            continue;
        fprintf(fp, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", h->t[i], h->x[i], h->v[i],
                h->f[i], F[i], h->f[i] - F[i], z[i]);
    }
    return lf_atomic_commit(a, err);
}

int cmd_replay(int argc, char **argv)
{
    tool_data_flags df = {0};
    const char *data = NULL, *params = NULL, *out = NULL, *plot = NULL, *model = NULL;
    int json = 0, i, r, rc;
    lf_error err = {0};
    lf_history *h = NULL;
    lf_paramset *ps = NULL;
    double *F = NULL, *z = NULL, t0, secs;
    lf_replay_stats st;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (tool_is_help(a)) {
            help();
            return 0;
        }
        if ((r = tool_data_flag(argc, argv, &i, &df)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--params", &params)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--model", &model)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "-o", &out)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--plot", &plot)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--output", &out)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if (tool_flag(argv, i, "--json")) {
            json = 1;
            continue;
        }
        if (a[0] == '-' && a[1])
            return tool_usage_error("replay", "unknown option '%s'", a);
        if (data)
            return tool_usage_error("replay", "one data file at a time (got '%s' and '%s')",
                                    data, a);
        data = a;
    }
    if (!data)
        return tool_usage_error("replay", "no data file given");
    if (!params)
        return tool_usage_error("replay", "--params P.json is required");
    if (plot) /* loads while the data are read (modules.h) */
        lf_module_prefetch("plplot");

    ps = tool_params_for_model(params, model, df.quiet, &err);
    if (!ps)
        return tool_fail(&err);
    if ((rc = tool_load_history(data, &df, 1, &h, &err)) != LF_OK)
        goto fail;
    F = malloc(h->n * sizeof *F);
    z = malloc(h->n * sizeof *z);
    if (!F || !z) {
        rc = lf_error_set(&err, LF_EINTERNAL, "out of memory");
        goto fail;
    }
    t0 = lf_clock_seconds();
    if ((rc = lf_replay(ps->model, ps->value, h, F, z, &err)) != LF_OK)
        goto fail;
    secs = lf_clock_seconds() - t0;
    if ((rc = lf_replay_stats_compute(h, F, &st, &err)) != LF_OK)
        goto fail;
    if (out && (rc = write_csv(out, h, F, z, &err)) != LF_OK)
        goto fail;
    if (plot && (rc = lf_plot_replay(plot, h, F, NULL, &err)) != LF_OK)
        goto fail;
    if (json) {
        /* rel_rms is null when the measured force is zero (undefined) */
        char rel[32] = "null";
        if (isfinite(st.rel_rms))
            snprintf(rel, sizeof rel, "%.10g", st.rel_rms);
        printf("{\"n\": %zu, \"ssr\": %.10g, \"rms\": %.10g, \"rel_rms\": %s, "
               "\"seconds\": %.6g}\n",
               st.n, st.ssr, st.rms, rel, secs);
    } else {
        double rmax = 0.0, tmax = 0.0, fpk = 0.0;
        size_t k;
        for (k = 0; k < h->n; k++) {
            if (h->mask && !h->mask[k])
                continue;
            if (fabs(h->f[k] - F[k]) > rmax) {
                rmax = fabs(h->f[k] - F[k]);
                tmax = h->t[k];
            }
            fpk = fmax(fpk, fabs(h->f[k]));
        }
        printf("replay of %s with model %s from %s\n", data, ps->model->name, params);
        printf("  samples        %zu of %zu (%.6g s to %.6g s)\n", st.n, h->n, h->t[0],
               h->t[h->n - 1]);
        printf("  peak |force|   %.6g N (%.4g kip)\n", fpk, fpk / LF_KIP_N);
        printf("  rms residual   %.6g N (%.4g kip)\n", st.rms, st.rms / LF_KIP_N);
        if (isfinite(st.rel_rms))
            printf("  rel rms        %.4g %%\n", 100.0 * st.rel_rms);
        else
            printf("  rel rms        undefined (the measured force is zero)\n");
        printf("  worst residual %.6g N at t = %.6g s\n", rmax, tmax);
        printf("  ssr            %.6g N^2\n", st.ssr);
        if (out)
            printf("  wrote          %s\n", out);
        if (plot)
            printf("  wrote          %s\n", plot);
    }
    rc = LF_OK;
fail:
    if (rc != LF_OK)
        tool_fail(&err);
    free(F);
    free(z);
    lf_history_free(h);
    lf_paramset_free(ps);
    return rc;
}
