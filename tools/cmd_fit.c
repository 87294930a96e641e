/* lugrefit fit — identify the parameters from one or more tests. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/fit.h"
#include "lugrefit/modules.h"
#include "lugrefit/params.h"
#include "lugrefit/replay.h"
#include "lugrefit/report.h"

#define MAXFILES 64

static void help(void)
{
    printf(
        "usage: lugrefit fit DATA.csv [DATA2.csv ...] [options] [data flags]\n\n"
        "Finds sigma0, sigma1, sigma2, Fc, Fs, vs minimising the sum of squared force\n"
        "residuals (SSR), with no start file needed. Several files share one parameter set.\n\n"
        "How: (1) ranges from the data (Fc and sigma2 from the sliding force against |v|);\n"
        "(2) a global grid over sigma0 x vs x Fs/Fc with sigma1, sigma2 solved in closed\n"
        "form at every point (the force is linear in them); (3) Levenberg-Marquardt\n"
        "(Ceres) from the best distinct grid points, with the analytic Jacobian of the\n"
        "replay recurrence, positive parameters in log space; (4) standard errors and 95%%\n"
        "intervals from s^2 (J'J)^-1, correlations, and which parameters this test cannot\n"
        "determine (\"identifiable\": false), with the reason and a test that would pin them.\n\n"
        "options:\n"
        "  --model M              model (default lugre)\n"
        "  --method auto|grid|ceres|nlopt:ALG\n"
        "                         auto = grid then ceres (default); nlopt:ALG runs any NLopt\n"
        "                         algorithm, e.g. nlopt:LN_BOBYQA, nlopt:LD_LBFGS,\n"
        "                         nlopt:GN_DIRECT_L, nlopt:GN_CRS2_LM\n"
        "  --start P.json         start from P instead of the grid\n"
        "  --fix NAME=VALUE       hold a parameter (SI; N and m/s values may carry a unit,\n"
        "                         e.g. Fc=12kip); repeatable\n"
        "  --bounds NAME=LO:HI    bounds for a parameter (SI); repeatable\n"
        "  --profile NAME[=LO:HI:N[:log]]\n"
        "                         SSR profile over NAME with the others re-optimised\n"
        "  --starts K             grid points refined locally (default 3)\n"
        "  --max-iterations N     local solver iterations (default 1000)\n"
        "  -o FIT.json            write the parameter set (atomically)\n"
        "  --json                 print the parameter-set JSON on stdout\n"
        "  --report FIT.md        a Markdown report: data, method, fit quality (rms, noise\n"
        "                         ratio, AIC/BIC), parameters with intervals and\n"
        "                         identifiability, correlations, and the residual surfaces\n"
        "                         SSR vs sigma0, sigma1, sigma2 and over Fs-vs (thesis 4.2-4.5)\n"
        "  --plots DIR            PNG figures in DIR (created if missing): per file\n"
        "                         fit-K-force.png (force, residual, loops) and\n"
        "                         fit-K-residual-velocity.png; surface-sigma0.png,\n"
        "                         surface-sigma1.png, surface-sigma2.png, surface-Fs-vs.png\n"
        "                         (linked from the report when both are given)\n"
        "%s\n"
        "example:\n"
        "  lugrefit fit datasets/friction-13kip.csv -o fits/friction-13kip.json\n\n"
        "exit codes: 0 ok, 64 usage, 65 bad data, 66 missing input, 70 the fit failed\n"
        "(no convergence, NaN), 73 output cannot be created\n",
        tool_data_flags_help);
}

static int parse_fix(const lf_model *m, const char *s, lf_fit_options *opt)
{
    const char *eq = strchr(s, '=');
    char name[64], *end;
    int j;
    double v;
    if (!eq || eq == s || (size_t)(eq - s) >= sizeof name)
        return tool_usage_error("fit", "--fix '%s': expected NAME=VALUE", s);
    memcpy(name, s, (size_t)(eq - s));
    name[eq - s] = '\0';
    if ((j = lf_model_index(m, name)) < 0)
        return tool_usage_error("fit", "--fix: model '%s' has no parameter '%s'", m->name, name);
    v = strtod(eq + 1, &end);
    if (end == eq + 1)
        return tool_usage_error("fit", "--fix %s: '%s' is not a number", name, eq + 1);
    if (*end) {
        lf_dimension dim = strcmp(m->param[j].unit, "N") == 0     ? LF_DIM_FORCE
                           : strcmp(m->param[j].unit, "m/s") == 0 ? LF_DIM_VELOCITY
                                                                  : LF_DIM_NONE;
        int has;
        if (dim == LF_DIM_NONE || lf_quantity_parse(eq + 1, dim, &v, &has) != 0)
            return tool_usage_error("fit", "--fix %s: cannot read '%s' (SI %s)", name, eq + 1,
                                    m->param[j].unit);
    }
    opt->fixed[j] = 1;
    opt->fix_value[j] = v;
    return 0;
}

static int parse_bounds(const lf_model *m, const char *s, lf_fit_options *opt)
{
    const char *eq = strchr(s, '=');
    char name[64], *end;
    int j;
    double lo, hi;
    if (!eq || eq == s || (size_t)(eq - s) >= sizeof name)
        return tool_usage_error("fit", "--bounds '%s': expected NAME=LO:HI", s);
    memcpy(name, s, (size_t)(eq - s));
    name[eq - s] = '\0';
    if ((j = lf_model_index(m, name)) < 0)
        return tool_usage_error("fit", "--bounds: model '%s' has no parameter '%s'", m->name, name);
    lo = strtod(eq + 1, &end);
    if (*end != ':')
        return tool_usage_error("fit", "--bounds %s: expected LO:HI", name);
    hi = strtod(end + 1, &end);
    if (*end || !(lo < hi))
        return tool_usage_error("fit", "--bounds %s: expected LO:HI with LO < HI", name);
    opt->lo[j] = lo;
    opt->hi[j] = hi;
    return 0;
}

static void print_result(const lf_fit_result *r, const lf_history *const *h, size_t nh)
{
    const lf_paramset *ps = r->params;
    const lf_model *m = ps->model;
    size_t j, k, f;
    double noise = 0.0;
    size_t nn = 0;
    for (f = 0; f < nh; f++) {
        double e = lf_force_noise_estimate(h[f]);
        if (isfinite(e)) {
            noise += e * e * (double)h[f]->n;
            nn += h[f]->n;
        }
    }
    noise = nn ? sqrt(noise / (double)nn) : NAN;
    printf("fit of model %s to %zu file%s, %zu samples (method %s, %.3g s)\n", m->name, nh,
           nh == 1 ? "" : "s", r->n, r->method, r->seconds);
    printf("\n  %-7s %14s %-6s %11s %27s  %-12s %s\n", "param", "value", "unit", "stderr",
           "95% interval", "identifiable", ps->fit.between_alt[0] ? "between" : "");
    for (j = 0; j < m->np; j++) {
        char ci[64] = "", bt[48] = "";
        if (isfinite(ps->ci_lo[j]))
            snprintf(ci, sizeof ci, "[%.5g, %.5g]", ps->ci_lo[j], ps->ci_hi[j]);
        /* how far the estimate moves under the other between-sample model,
         * in standard errors; "SENSITIVE" above one */
        if (!ps->fixed[j] && isfinite(ps->between_shift[j]) && isfinite(ps->stderr_[j]) &&
            ps->stderr_[j] > 0)
            snprintf(bt, sizeof bt, "%.2g se%s", fabs(ps->between_shift[j]) / ps->stderr_[j],
                     ps->between_sensitive[j] > 0 ? " SENSITIVE" : "");
        printf("  %-7s %14.6g %-6s %11.3g %27s  %-12s %s%s\n", m->param[j].name, ps->value[j],
               m->param[j].unit, ps->stderr_[j], ci,
               ps->fixed[j] ? "fixed" : (ps->identifiable[j] ? "yes" : "NO"), bt,
               r->at_bound[j] ? " (at bound)" : "");
    }
    if (ps->fit.between_alt[0])
        printf("\n  (between: how far each estimate moves when the stroke between samples is "
               "taken %s instead of %s — see --between)\n",
               strcmp(ps->fit.between_alt, "linear") == 0 ? "as a straight line" : "as smooth",
               strcmp(ps->fit.between_alt, "linear") == 0 ? "as smooth" : "as a straight line");
    printf("\n  rms residual   %.6g N (%.4g kip), %.4g %% of the rms force\n", r->rms,
           r->rms / 4448.2216152605, 100.0 * ps->fit.rel_rms);
    if (isfinite(noise))
        printf("  force noise    %.6g N (model-free estimate) -> rms/noise = %.3f\n", noise,
               r->rms / noise);
    printf("  AIC %.6g, BIC %.6g; %zu grid points, %zu solver iterations\n", ps->fit.aic,
           ps->fit.bic, r->grid_points, r->iterations);
    if (r->warnings[0])
        printf("\n  warning: %s\n", r->warnings);
    for (j = 0; j < m->np; j++)
        if (r->explain[j])
            printf("\n  %s\n", r->explain[j]);
    for (j = 0; j < m->np; j++)
        if (ps->between_note[j])
            printf("\n  %s\n", ps->between_note[j]);
    if (r->between_summary[0])
        printf("\n  %s\n", r->between_summary);
    if (r->nfree > 1) {
        printf("\n  correlation\n  %-7s", "");
        for (k = 0; k < r->nfree; k++)
            printf(" %7s", m->param[r->free_index[k]].name);
        printf("\n");
        for (j = 0; j < r->nfree; j++) {
            printf("  %-7s", m->param[r->free_index[j]].name);
            for (k = 0; k < r->nfree; k++)
                printf(" %+7.3f", r->corr[(size_t)r->free_index[j] * m->np +
                                          (size_t)r->free_index[k]]);
            printf("\n");
        }
    }
}

/* --- --report FIT.md and --plots DIR (lib/report/fit_report.c) ---------- */

/* The command line as the user typed it, quoted where the shell needs it. */
static char *command_line(int argc, char **argv)
{
    size_t n = 16, k;
    int i;
    char *s;
    for (i = 0; i < argc; i++)
        n += 3 + 4 * strlen(argv[i]);
    if (!(s = malloc(n)))
        return NULL;
    k = (size_t)snprintf(s, n, "lugrefit");
    for (i = 0; i < argc; i++) {
        const char *a = argv[i];
        int quote = *a == '\0' || strpbrk(a, " \t\n'\"\\$`!*?[]{}()<>|&;#~") != NULL;
        s[k++] = ' ';
        if (quote)
            s[k++] = '\'';
        for (; *a; a++) {
            if (*a == '\'' && quote) {
                memcpy(s + k, "'\\''", 4);
                k += 4;
            } else
                s[k++] = *a;
        }
        if (quote)
            s[k++] = '\'';
    }
    s[k] = '\0';
    return s;
}

/* Figures first, so the report can link them. */
static int write_report_and_plots(const char *report, const char *plots, const lf_fit_result *res,
                                  const lf_history *const *h, size_t nh, int argc, char **argv,
                                  lf_error *err)
{
    lf_report_fit_options ro;
    lf_atomic *a;
    char *cmd;
    int rc;
    if (plots && (rc = lf_plot_fit(plots, res, h, nh, err)) != LF_OK)
        return rc;
    if (!report)
        return LF_OK;
    if (!(a = lf_atomic_open(report, err)))
        return LF_ECANTCREAT;
    cmd = command_line(argc, argv);
    lf_report_fit_default_options(&ro);
    ro.figures = plots;
    ro.report_path = report;
    ro.command = cmd;
    rc = lf_report_fit_markdown(lf_atomic_stream(a), res, h, nh, &ro, err);
    free(cmd);
    if (rc != LF_OK) {
        lf_atomic_abort(a);
        if (rc == LF_ECANTCREAT)
            lf_error_prefix(err, report); /* the report's name with the cause */
        return rc;
    }
    return lf_atomic_commit(a, err);
}

/* --- end of --report / --plots -------------------------------------------- */

int cmd_fit(int argc, char **argv)
{
    tool_data_flags df = {0};
    const char *files[MAXFILES], *model = NULL, *start = NULL, *out = NULL, *profile = NULL;
    const char *fixes[64], *bounds[64];
    const char *report = NULL, *plots = NULL; /* --report FIT.md, --plots DIR */
    size_t nfiles = 0, nfix = 0, nbounds = 0, f;
    int json = 0, i, r, rc = LF_OK;
    lf_error err = {0};
    lf_history *h[MAXFILES] = {0};
    lf_model *m = NULL;
    lf_paramset *ps0 = NULL;
    lf_fit_options opt;
    lf_fit_result *res = NULL;
    tool_progress prog;

    lf_fit_default_options(&opt);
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
        if ((r = tool_flag_value(argc, argv, &i, "--model", &model)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--start", &start)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--method", &opt.method)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--profile", &profile)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "-o", &out)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--report", &report)) != 0 || /* fit reports */
            (r = tool_flag_value(argc, argv, &i, "--plots", &plots)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--output", &out)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--fix", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            if (nfix < 64)
                fixes[nfix++] = v;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--bounds", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            if (nbounds < 64)
                bounds[nbounds++] = v;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--starts", &v)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--max-iterations", &v)) != 0) {
            char *end;
            long x;
            if (r < 0)
                return LF_EUSAGE;
            x = strtol(v, &end, 10);
            if (*end || x < 1 || x > 100000)
                return tool_usage_error("fit", "%s '%s': expected a positive whole number",
                                        argv[i - 1], v);
            if (strstr(argv[i - 1], "starts"))
                opt.starts = (int)x;
            else
                opt.max_iterations = (int)x;
            continue;
        }
        if (tool_flag(argv, i, "--json")) {
            json = 1;
            continue;
        }
        if (a[0] == '-' && a[1])
            return tool_usage_error("fit", "unknown option '%s'", a);
        if (nfiles >= MAXFILES)
            return tool_usage_error("fit", "at most %d data files", MAXFILES);
        files[nfiles++] = a;
    }
    if (!nfiles)
        return tool_usage_error("fit", "no data file given");
    /* what the fit will need loads while the data are read (modules.h) */
    if (!opt.method || strncmp(opt.method, "nlopt:", 6) != 0) {
        if (!opt.method || strcmp(opt.method, "grid") != 0)
            lf_module_prefetch("ceres");
    } else {
        lf_module_prefetch("nlopt");
    }
    if (plots)
        lf_module_prefetch("plplot");
    if (!(m = tool_model_alloc(model, &err))) {
        rc = tool_fail(&err);
        goto done;
    }
    for (f = 0; f < nfix; f++)
        if ((rc = parse_fix(m, fixes[f], &opt)) != 0)
            goto done;
    for (f = 0; f < nbounds; f++)
        if ((rc = parse_bounds(m, bounds[f], &opt)) != 0)
            goto done;
    if (start) {
        if (!(ps0 = tool_params_read(start, &err))) {
            rc = tool_fail(&err);
            goto done;
        }
        opt.start = ps0;
    }
    for (f = 0; f < nfiles; f++)
        if ((rc = tool_load_history(files[f], &df, 1, &h[f], &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
    tool_progress_init(&prog, "grid");
    opt.progress = tool_progress_cb;
    opt.progress_ctx = &prog;
    rc = lf_fit(m, (const lf_history *const *)h, nfiles, &opt, &res, &err);
    tool_progress_end(&prog);
    if (rc != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (out && (rc = lf_paramset_write(res->params, out, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if ((report || plots) &&
        (rc = write_report_and_plots(report, plots, res, (const lf_history *const *)h, nfiles,
                                     argc, argv, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (json) {
        char *text = lf_paramset_dump(res->params, &err);
        if (!text) {
            rc = tool_fail(&err);
            goto done;
        }
        printf("%s\n", text);
        free(text);
    } else {
        print_result(res, (const lf_history *const *)h, nfiles);
        if (out)
            printf("\n  wrote %s\n", out);
        if (report)
            printf("%s  wrote %s\n", out ? "" : "\n", report);
        if (plots)
            printf("%s  wrote the figures in %s/\n", out || report ? "" : "\n", plots);
    }
    if (profile) {
        char name[64], *end;
        const char *eq = strchr(profile, '=');
        double lo, hi, vals[1001], ssr[1001];
        size_t npts = 21, q;
        int lg = 0, j;
        snprintf(name, sizeof name, "%.*s", eq ? (int)(eq - profile) : (int)strlen(profile),
                 profile);
        if ((j = lf_model_index(m, name)) < 0) {
            rc = tool_usage_error("fit", "--profile: no parameter '%s'", name);
            goto done;
        }
        lo = res->params->value[j] * 0.5;
        hi = res->params->value[j] * 2.0;
        lg = m->param[j].positive;
        if (eq) {
            lo = strtod(eq + 1, &end);
            if (*end == ':')
                hi = strtod(end + 1, &end);
            if (*end == ':')
                npts = (size_t)strtoul(end + 1, &end, 10);
            if (*end == ':')
                lg = strcmp(end + 1, "log") == 0, end += strlen(end);
            if (*end || npts < 2 || npts > 1001 || !(lo < hi)) {
                rc = tool_usage_error("fit", "--profile %s: expected NAME=LO:HI:N[:log]", profile);
                goto done;
            }
        }
        if (lo <= 0 && lg)
            lg = 0;
        if ((rc = lf_fit_profile(m, (const lf_history *const *)h, nfiles, res, name, lo, hi, npts,
                                 lg, vals, ssr, &err)) != LF_OK) {
            tool_fail(&err);
            goto done;
        }
        printf("\n  profile of the SSR over %s (others re-optimised)\n  %14s %14s %10s\n", name,
               name, "SSR [N^2]", "rms [N]");
        for (q = 0; q < npts; q++)
            printf("  %14.6g %14.6g %10.4g%s\n", vals[q], ssr[q], sqrt(ssr[q] / (double)res->n),
                   fabs(vals[q] - res->params->value[j]) <=
                           0.5 * fabs(vals[npts > 1 ? 1 : 0] - vals[0])
                       ? "  <- fit"
                       : "");
    }
    rc = LF_OK;
done:
    for (f = 0; f < nfiles; f++)
        lf_history_free(h[f]);
    lf_fit_result_free(res);
    lf_paramset_free(ps0);
    lf_model_free(m);
    return rc;
}
