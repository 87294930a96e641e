/* lugrefit surface — the sum of squared residuals over a 1-D or 2-D grid of
 * parameter values (flags and printing only; the work is lib/fit/scan.c
 * and lib/report/). */
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/params.h"
#include "lugrefit/report.h"
#include "lugrefit/scan.h"

static const char surface_usage[] =
    "usage: lugrefit surface DATA.csv --params P.json --vary NAME=LO:HI:N[:log]\n"
    "                        [--vary NAME2=LO:HI:N[:log]] [-o OUT.csv] [--plot OUT.png]\n"
    "                        [--json] [--width COLS] [--scale auto|log|linear] [data flags]\n";

static void surface_help(void)
{
    printf("%s", surface_usage);
    printf(
        "\n"
        "Maps how well the model fits the data as one or two parameters change.\n"
        "For every point of a grid the model is replayed through the measured stroke\n"
        "and the sum of squared residuals is computed,\n"
        "    SSR = sum over samples of (measured force - model force)^2   [N^2],\n"
        "with every parameter that is not varied held at its value in P.json.  A low\n"
        "SSR is a good fit; rms = sqrt(SSR / n) is the typical force error [N].\n"
        "The surface shows what a single fitted number cannot: whether a parameter\n"
        "is pinned down (a narrow valley), free (a flat direction: the data do not\n"
        "determine it), traded off against another (a long diagonal valley), or\n"
        "whether there are several local minima where a fitter could get stuck (the\n"
        "thesis found two in the Fs-vs plane).\n"
        "\n"
        "  DATA.csv              the test history (time, stroke, force; units in the header)\n"
        "  --params P.json       the parameter set (e.g. written by 'lugrefit fit'); every\n"
        "                        parameter keeps its value there except the varied ones\n"
        "  --model M             scan model M (e.g. lugre+thermal) with the values of P;\n"
        "                        effects P lacks start at their null values\n"
        "  --vary NAME=LO:HI:N[:log]\n"
        "                        a grid axis: N points (2..10000) from LO to HI, SI units\n"
        "                        of the parameter (sigma0 N/m, sigma1 and sigma2 N.s/m, Fc\n"
        "                        and Fs N, vs m/s); ':log' spaces them evenly in log (LO > 0).\n"
        "                        Give it once for a curve, twice for a map.\n"
        "  -o, --output OUT.csv  the grid as CSV, one row per point\n"
        "                        (\"NAME [unit],NAME2 [unit],ssr [N^2]\")\n"
        "  --plot OUT.png        a figure: shaded contour map (2-D) or curve (1-D), minima marked\n"
        "  --json                print only the JSON document on stdout:\n"
        "                        {\"grid\": {\"x\": {name, unit, values, log, ...}, \"y\": {...},\n"
        "                        \"held\": {...}}, \"ssr\": [[...]], \"minima\": [{\"NAME\": v,\n"
        "                        \"ssr\": s, \"rms\": r, \"on_edge\": false}, ...]}; ssr[i][j] has\n"
        "                        i along the first --vary and j along the second (one value\n"
        "                        per row for a 1-D scan); minima are sorted best first\n"
        "  --width COLS          width of the terminal map (default 80)\n"
        "  --scale auto|log|linear\n"
        "                        shading of SSR in the map and the figure; auto uses log10\n"
        "                        when SSR spans more than 2 decades\n"
        "\n"
        "%s"
        "\n"
        "Reading the map: the first --vary runs across, the second up.  Each character\n"
        "is one grid cell (or the lowest of several), shaded from ' ' (lowest SSR) through\n"
        "\" .:-=+*#%%@\" to '@' (highest); the legend gives the SSR at both ends.  Digits\n"
        "1-9 mark the local minima in rank order; the table below the map lists every\n"
        "local minimum with its SSR and rms.  A minimum flagged 'edge' lies on the\n"
        "boundary of the grid: the true minimum may be outside it, so widen that axis.\n"
        "A plateau (equal SSR over several cells) means the data cannot tell the values\n"
        "apart.  A long diagonal valley sampled by a coarse grid can show several minima\n"
        "strung along it: refine the grid (more points, a narrower range) to tell a\n"
        "second minimum from a sampling effect.\n"
        "\n"
        "Example (the thesis's Fs-vs study on the 13 kip damper test):\n"
        "  lugrefit surface datasets/friction-13kip.csv --params fit.json \\\n"
        "      --vary Fs=4e4:8e4:41 --vary vs=1e-4:1e-1:41:log --plot fs-vs.png\n"
        "  lugrefit surface datasets/friction-13kip.csv --params fit.json \\\n"
        "      --vary sigma2=0:2e5:81 --json > sigma2.json\n"
        "\n"
        "Exit codes: 0 ok; 64 usage error (e.g. a bad --vary); 65 bad data or parameters;\n"
        "66 DATA.csv or P.json missing or unreadable; 70 internal failure;\n"
        "73 an output file cannot be created (nothing half-written is left behind).\n",
        tool_data_flags_help);
}

static int parse_width(const char *s, int *w)
{
    char *end;
    long v;
    errno = 0;
    v = strtol(s, &end, 10);
    if (*s == '\0' || *end || errno || v < 40 || v > 1000)
        return -1;
    *w = (int)v;
    return 0;
}

int cmd_surface(int argc, char **argv)
{
    const char *data = NULL, *params = NULL, *out_csv = NULL, *out_png = NULL, *model = NULL;
    const char *vary[LF_SCAN_MAX_AXES + 1] = {NULL, NULL, NULL};
    const char *width_s = NULL, *scale_s = NULL;
    size_t nvary = 0, k;
    int json = 0, width = 80, i, r, rc = LF_OK;
    lf_report_scale scale = LF_REPORT_SCALE_AUTO;
    tool_data_flags df;
    lf_error err;
    lf_paramset *ps = NULL;
    lf_history *h = NULL;
    lf_scan_result *res = NULL;
    lf_scan_axis axes[LF_SCAN_MAX_AXES];
    lf_atomic *csv = NULL;
    lf_scan_options so;
    tool_progress prog;

    memset(&df, 0, sizeof df);
    lf_error_clear(&err);
    for (i = 1; i < argc; i++) {
        const char *v;
        if (tool_is_help(argv[i])) {
            surface_help();
            return 0;
        }
        if ((r = tool_data_flag(argc, argv, &i, &df)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--params", &params)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--model", &model)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--vary", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            if (nvary == LF_SCAN_MAX_AXES)
                return tool_usage_error("surface", "--vary is given more than twice: a surface "
                                                   "has one or two axes");
            vary[nvary++] = v;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "-o", &out_csv)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--output", &out_csv)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--plot", &out_png)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--width", &width_s)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--scale", &scale_s)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if (tool_flag(argv, i, "--json")) {
            json = 1;
            continue;
        }
        if (argv[i][0] == '-' && argv[i][1] != '\0')
            return tool_usage_error("surface", "unknown option '%s'", argv[i]);
        if (data)
            return tool_usage_error("surface", "one data file only ('%s' and '%s' given)", data,
                                    argv[i]);
        data = argv[i];
    }
    if (!data)
        return tool_usage_error("surface", "no data file given");
    if (!params)
        return tool_usage_error("surface", "--params P.json is required (the values held "
                                           "fixed while the --vary parameters change)");
    if (nvary == 0)
        return tool_usage_error("surface", "at least one --vary NAME=LO:HI:N[:log] is required");
    if (width_s && parse_width(width_s, &width) != 0)
        return tool_usage_error("surface", "--width '%s': expected a number of columns "
                                           "from 40 to 1000",
                                width_s);
    if (scale_s && lf_report_scale_parse(scale_s, &scale, &err) != LF_OK)
        return tool_usage_error("surface", "--%s", err.msg);

    ps = tool_params_for_model(params, model, df.quiet, &err);
    if (!ps) {
        rc = tool_fail(&err);
        goto done;
    }
    for (k = 0; k < nvary; k++) {
        if (lf_scan_axis_parse(vary[k], ps->model, &axes[k], &err) != LF_OK) {
            rc = tool_usage_error("surface", "%s", err.msg);
            goto done;
        }
    }
    if (nvary == 2 && strcmp(axes[0].name, axes[1].name) == 0) {
        rc = tool_usage_error("surface", "--vary names %s twice; the two axes must be "
                                         "different parameters",
                              axes[0].name);
        goto done;
    }

    /* Fail on an output that cannot be created before the work starts. */
    if (out_csv) {
        csv = lf_atomic_open(out_csv, &err);
        if (!csv) {
            rc = tool_fail(&err);
            goto done;
        }
    }
    if (out_png && lf_atomic_check(out_png, &err) != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }

    if ((rc = tool_load_history(data, &df, 1, &h, &err)) != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }

    lf_scan_default_options(&so);
    tool_progress_init(&prog, "surface");
    if (df.quiet)
        prog.enabled = 0; /* --quiet: nothing on stderr but errors */
    so.progress = tool_progress_cb;
    so.progress_ctx = &prog;
    rc = lf_scan_run(ps->model, ps->value, h, axes, nvary, &so, &res, &err);
    tool_progress_end(&prog);
    if (rc != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }
    if (!df.quiet)
        fprintf(stderr, "lugrefit: %zu grid points over %zu samples in %.2f s\n",
                res->n0 * res->n1, res->n_samples, res->seconds);

    if (csv) {
        if ((rc = lf_report_surface_csv(lf_atomic_stream(csv), res, &err)) != LF_OK) {
            lf_atomic_abort(csv);
            csv = NULL;
            lf_error_prefix(&err, out_csv);
            rc = tool_fail(&err);
            goto done;
        }
        rc = lf_atomic_commit(csv, &err);
        csv = NULL;
        if (rc != LF_OK) {
            rc = tool_fail(&err);
            goto done;
        }
        if (!df.quiet)
            fprintf(stderr, "lugrefit: wrote %s\n", out_csv);
    }
    if (out_png) {
        lf_plot_options po;
        lf_plot_default_options(&po);
        po.scale = scale;
        if ((rc = lf_plot_surface(out_png, res, &po, &err)) != LF_OK) {
            rc = tool_fail(&err);
            goto done;
        }
        if (!df.quiet)
            fprintf(stderr, "lugrefit: wrote %s\n", out_png);
    }

    if (json) {
        rc = lf_report_surface_json(stdout, res, &err);
    } else {
        rc = lf_report_surface_text(stdout, res, width, scale, &err);
        if (rc == LF_OK) {
            putchar('\n');
            rc = lf_report_minima_table(stdout, res, 0, &err);
        }
    }
    if (rc != LF_OK) {
        lf_error_prefix(&err, "stdout");
        rc = tool_fail(&err);
    }
done:
    lf_atomic_abort(csv);
    lf_scan_result_free(res);
    lf_history_free(h);
    lf_paramset_free(ps);
    return rc;
}
