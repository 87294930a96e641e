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
           "                    the force-stroke loops (PNG); holds the whole record's force\n"
           "                    (without --plot the replay streams: about 33 bytes a sample)\n"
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

/* What the replay's chunks feed: the statistics, the worst residual, the
 * peak force and the rows of -o, so that no n-long force array is kept
 * (issue 13) unless --plot needs it. */
typedef struct sink_ctx {
    const lf_history *h;
    lf_replay_acc acc;
    double rmax, tmax, fpk;
    FILE *fp;      /* the -o stream, or NULL */
    double t_sink; /* [s] spent here, not in the replay */
} sink_ctx;

static int sink(void *ctx, size_t i0, size_t m, const double *F, const double *z, lf_error *err)
{
    sink_ctx *c = ctx;
    const lf_history *h = c->h;
    double t0 = lf_clock_seconds();
    size_t k;
    (void)err;
    lf_replay_acc_add(&c->acc, h, i0, m, F);
    for (k = 0; k < m; k++) {
        const size_t i = i0 + k;
        if (h->mask && !h->mask[i])
            continue;
        if (fabs(h->f[i] - F[k]) > c->rmax) {
            c->rmax = fabs(h->f[i] - F[k]);
            c->tmax = h->t[i];
        }
        c->fpk = fmax(c->fpk, fabs(h->f[i]));
        if (c->fp)
            fprintf(c->fp, "%.10g,%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n", h->t[i], h->x[i],
                    lf_history_chord(h, i), h->f[i], F[k], h->f[i] - F[k], z[k]);
    }
    c->t_sink += lf_clock_seconds() - t0;
    return LF_OK;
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
    lf_atomic *ao = NULL;
    sink_ctx sc = {0};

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
    /* streamed (no --plot), the base model needs no v array: 8 bytes a
     * sample less (issue 13) */
    df.lean = !plot && !ps->model->n_effects;
    if ((rc = tool_load_history(data, &df, 1, &h, &err)) != LF_OK)
        goto fail;
    sc.h = h;
    if (out) {
        if (!(ao = lf_atomic_open(out, &err))) {
            rc = LF_ECANTCREAT;
            goto fail;
        }
        sc.fp = lf_atomic_stream(ao);
        fprintf(sc.fp, "time [s],stroke [m],velocity [m/s],force_measured [N],force_model [N],"
                       "residual [N],z [m]\n");
    }
    t0 = lf_clock_seconds();
    if (!plot) {
        /* in chunks: the model force is never held whole */
        if ((rc = lf_replay_stream(ps->model, ps->value, h, NULL, sink, &sc, &err)) != LF_OK)
            goto fail;
        secs = lf_clock_seconds() - t0 - sc.t_sink;
    } else {
        /* the plot needs the whole force: 16 bytes a sample more */
        size_t i0;
        F = malloc(h->n * sizeof *F);
        z = malloc(h->n * sizeof *z);
        if (!F || !z) {
            rc = lf_error_set(&err, LF_EINTERNAL,
                              "out of memory: --plot holds the model force and z of all %zu "
                              "samples (16 bytes a sample); replay without --plot streams",
                              h->n);
            goto fail;
        }
        if ((rc = lf_replay(ps->model, ps->value, h, F, z, &err)) != LF_OK)
            goto fail;
        secs = lf_clock_seconds() - t0;
        for (i0 = 0; i0 < h->n; i0 += LF_REPLAY_CHUNK)
            sink(&sc, i0, h->n - i0 < LF_REPLAY_CHUNK ? h->n - i0 : LF_REPLAY_CHUNK, F + i0,
                 z + i0, &err);
    }
    if ((rc = lf_replay_acc_finish(&sc.acc, h, &st, &err)) != LF_OK)
        goto fail;
    if (ao) {
        rc = lf_atomic_commit(ao, &err);
        ao = NULL;
        if (rc != LF_OK)
            goto fail;
    }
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
        const double rmax = sc.rmax, tmax = sc.tmax, fpk = sc.fpk;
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
    if (ao)
        lf_atomic_abort(ao);
    free(F);
    free(z);
    lf_history_free(h);
    lf_paramset_free(ps);
    return rc;
}
