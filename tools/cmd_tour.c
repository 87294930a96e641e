/* lugrefit tour — the main job on the shipped default data.
 *
 * For now: replay the 13-kip friction test with the thesis's Table 1 and
 * with the parameters the synthetic test was made with, then the residual
 * surfaces the thesis drew (SSR against sigma0, sigma1, sigma2, and over the
 * Fs–vs plane).  Each step is an ordinary subcommand, printed first so the
 * user can rerun it. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "common.h"
#include "lugrefit/diagnose.h"
#include "lugrefit/effect.h"

#ifndef LUGREFIT_SRC_DATADIR
#define LUGREFIT_SRC_DATADIR ""
#endif
#ifndef LUGREFIT_INSTALL_DATADIR
#define LUGREFIT_INSTALL_DATADIR ""
#endif

static void help(void)
{
    printf("usage: lugrefit tour [--data DIR] [--out DIR] [--quick] [--between smooth|linear]\n\n"
           "The main job on the shipped default data (datasets/friction-13kip.csv, a\n"
           "synthetic 13-kip friction test modelled on the thesis's Taylor Devices test):\n"
           "  1. replay the stroke with the thesis's Table 1 parameters;\n"
           "  2. fit the six parameters with no start file (grid, then Levenberg-Marquardt),\n"
           "     with standard errors and which parameters the test cannot determine;\n"
           "  3. replay with the fit (the error falls to the injected force noise);\n"
           "  4. the residual surfaces of the thesis around the fit: SSR against sigma0,\n"
           "     sigma1 and sigma2, and the Fs-vs map with every local minimum;\n"
           "  5. a test with a hidden effect (datasets/friction-13kip-hot.csv): the base\n"
           "     fit, where it fails, which effect is missing (ranked, with p-values), the\n"
           "     refit with that effect, the error falling to the noise floor, adequate;\n"
           "  6. the 200 kN MFD scaled from Table 1 (the thesis's Table 2) and its loops\n"
           "     at 0-100 %% of 12 V (Figures 35-36), beside the 200 kN MR damper's;\n"
           "  7. the building check: that MFD at storey 1 of the thesis's 3-storey\n"
           "     building on the synthetic record, passive, beside the uncontrolled one.\n"
           "Each step is printed as the lugrefit command that does it.\n\n"
           "  --data DIR   where the datasets are (default: ./datasets, then the\n"
           "               source tree's, then the installed copy; env LUGREFIT_DATA)\n"
           "  --out DIR    where figures and CSVs go (default: out/tour)\n"
           "  --quick      coarser grids\n"
           "  --between smooth|linear\n"
           "               the between-sample model of steps 1-5, which replay a record\n"
           "               (default: smooth; see lugrefit replay --help); the device and\n"
           "               the building of steps 6-7 step with the exact zero-order hold\n");
}

static int is_dir_with(const char *dir, const char *file)
{
    char p[4096];
    snprintf(p, sizeof p, "%s/%s", dir, file);
    return access(p, R_OK) == 0;
}

/* --between, passed on to every step that replays a record (NULL: each
 * command's default). */
static const char *tour_between;

static int run(int (*fn)(int, char **), int argc, char **argv)
{
    char *av[24], flag[] = "--between", value[32];
    const int replays = fn == cmd_replay || fn == cmd_fit || fn == cmd_surface || fn == cmd_compare;
    int i, rc;
    if (tour_between && replays && argc + 3 <= (int)(sizeof av / sizeof av[0])) {
        snprintf(value, sizeof value, "%s", tour_between);
        for (i = 0; i < argc; i++)
            av[i] = argv[i];
        av[argc++] = flag;
        av[argc++] = value;
        av[argc] = NULL;
        argv = av;
    }
    printf("\n$ lugrefit");
    for (i = 0; i < argc; i++)
        printf(" %s", argv[i]);
    printf("\n");
    fflush(stdout);
    rc = fn(argc, argv);
    fflush(stdout);
    if (rc != 0)
        fprintf(stderr, "lugrefit: tour: step '%s' failed (exit %d)\n", argv[0], rc);
    return rc;
}

/* Runs and prints a diagnosis (as `lugrefit diagnose` would); returns its
 * verdict's suggested effect in *suggest (static, NULL when none) and
 * whether it is adequate. */
static int tour_diagnose(const char *csv, const char *params, char *suggest, size_t size,
                         int *adequate)
{
    tool_data_flags df = {0};
    lf_history *h = NULL;
    lf_paramset *ps = NULL;
    lf_diagnosis *d = NULL;
    lf_diagnose_options opt;
    lf_error err = {0};
    int rc;
    printf("\n$ lugrefit diagnose %s --params %s%s%s\n", csv, params,
           tour_between ? " --between " : "", tour_between ? tour_between : "");
    fflush(stdout);
    df.quiet = 1;
    df.between = tour_between;
    suggest[0] = '\0';
    *adequate = 0;
    if (!(ps = tool_params_read(params, &err))) {
        rc = tool_fail(&err);
        goto done;
    }
    if ((rc = tool_load_history(csv, &df, 1, &h, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    lf_diagnose_default_options(&opt);
    opt.registry = tool_registry();
    if ((rc = lf_diagnose(h, ps, &opt, &d, &err)) != LF_OK ||
        (rc = lf_diagnosis_write_text(stdout, d, csv, &err)) != LF_OK) {
        tool_fail(&err);
        goto done;
    }
    if (d->suggest)
        snprintf(suggest, size, "%s", d->suggest);
    *adequate = d->adequate;
done:
    lf_diagnosis_free(d);
    lf_history_free(h);
    lf_paramset_free(ps);
    return rc;
}

/* issue 10: the 200 kN MFD scaled from Table 1 (or the fit), its loops
 * (the thesis's Figures 35-36) and the MR damper it is compared with */
static int tour_device(const char *out, const char *table1, const char *fit)
{
    char mfd[4096], png[4096], csv[4096], mrpng[4096];
    const char *src = access(table1, R_OK) == 0 ? table1 : fit;
    int rc;
    printf("\n== 6. The 200 kN Modified Friction Device: the thesis's scaling (Table 2) and "
           "its loops (Figures 35-36) ==\n");
    snprintf(mfd, sizeof mfd, "%s/mfd200.json", out);
    snprintf(png, sizeof png, "%s/mfd200-loops.png", out);
    snprintf(csv, sizeof csv, "%s/mfd200-loops.csv", out);
    snprintf(mrpng, sizeof mrpng, "%s/mr200-loops.png", out);
    {
        char *a[] = {"scale", (char *)src, "--preset", "thesis-mfd200", "-o", mfd, NULL};
        if ((rc = run(cmd_scale, 6, a)) != 0)
            return rc;
    }
    {
        char *a[] = {"loops", mfd, "--plot", png, "-o", csv, NULL};
        if ((rc = run(cmd_loops, 6, a)) != 0)
            return rc;
    }
    {
        char *a[] = {"loops", "--damper", "mr", "--plot", mrpng, NULL};
        if ((rc = run(cmd_loops, 5, a)) != 0)
            return rc;
    }
    return 0;
}

int cmd_tour(int argc, char **argv)
{
    const char *data = getenv("LUGREFIT_DATA"), *out = "out/tour";
    char csv[4096], truth[4096], table1[4096], f[12][4096];
    int i, rc, quick = 0;
    tour_between = NULL;
    for (i = 1; i < argc; i++) {
        int r;
        if (tool_is_help(argv[i])) {
            help();
            return 0;
        }
        if (tool_flag(argv, i, "--quick")) {
            quick = 1;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--data", &data)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--out", &out)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--between", &tour_between)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        return tool_usage_error("tour", "unknown option '%s'", argv[i]);
    }
    if (tour_between) {
        lf_between b;
        lf_error e = {0};
        if (lf_between_parse(tour_between, &b, &e) != LF_OK)
            return tool_usage_error("tour", "%s", e.msg);
    }
    if (!data || !*data) {
        if (is_dir_with("datasets", "friction-13kip.csv"))
            data = "datasets";
        else if (*LUGREFIT_SRC_DATADIR && is_dir_with(LUGREFIT_SRC_DATADIR, "friction-13kip.csv"))
            data = LUGREFIT_SRC_DATADIR;
        else
            data = LUGREFIT_INSTALL_DATADIR;
    }
    if (!is_dir_with(data, "friction-13kip.csv")) {
        fprintf(stderr, "lugrefit: tour: cannot find friction-13kip.csv in '%s' "
                        "(give --data DIR)\n", data);
        return LF_ENOINPUT;
    }
    if (tool_mkdir_p(out) != 0) {
        fprintf(stderr, "lugrefit: tour: cannot create the output folder '%s': %s\n", out,
                strerror(errno));
        return LF_ECANTCREAT;
    }
    snprintf(csv, sizeof csv, "%s/friction-13kip.csv", data);
    snprintf(truth, sizeof truth, "%s/friction-13kip.params.json", data);
    snprintf(table1, sizeof table1, "%s/../fits/thesis-table1-13kip.json", data);

    printf("lugrefit tour: the 13-kip friction test (synthetic; see %s/README.md)\n", data);
    printf("\n== 1. The thesis's Table 1 on this test (sigma1 as printed) ==\n");
    if (access(table1, R_OK) == 0) {
        char *a[] = {"replay", csv, "--params", table1, "--quiet", NULL};
        if ((rc = run(cmd_replay, 5, a)) != 0)
            return rc;
    } else {
        printf("(fits/thesis-table1-13kip.json not found beside the datasets; skipped)\n");
    }
    printf("\n== 2. Fit with no start file: grid, then Levenberg-Marquardt ==\n");
    snprintf(f[7], sizeof f[7], "%s/fit.json", out);
    {
        char *a[] = {"fit", csv, "-o", f[7], "--quiet", NULL};
        if ((rc = run(cmd_fit, 5, a)) != 0)
            return rc;
    }
    printf("\n(the test was made with the parameters in %s)\n", truth);
    printf("\n== 3. Replay with the fit ==\n");
    snprintf(f[0], sizeof f[0], "%s/replay.csv", out);
    snprintf(f[1], sizeof f[1], "%s/replay.png", out);
    {
        char *a[] = {"replay", csv, "--params", f[7], "-o", f[0], "--plot", f[1], "--quiet",
                     NULL};
        if ((rc = run(cmd_replay, 9, a)) != 0)
            return rc;
    }
    printf("\n== 4. Residual surfaces around the fit (thesis Figures 28-33) ==\n");
    {
        const char *n1 = quick ? "21" : "41", *n2 = quick ? "21" : "41";
        char v0[128], v1[128], v2[128], vfs[128], vvs[128];
        snprintf(v0, sizeof v0, "sigma0=1e8:1e10:%s:log", n1);
        snprintf(v1, sizeof v1, "sigma1=1e3:1e7:%s:log", n1);
        snprintf(v2, sizeof v2, "sigma2=0:4e5:%s", n1);
        snprintf(vfs, sizeof vfs, "Fs=53300:75000:%s", n2);
        snprintf(vvs, sizeof vvs, "vs=3e-4:3e-2:%s:log", n2);
        snprintf(f[2], sizeof f[2], "%s/surface-sigma0.png", out);
        snprintf(f[3], sizeof f[3], "%s/surface-sigma1.png", out);
        snprintf(f[4], sizeof f[4], "%s/surface-sigma2.png", out);
        snprintf(f[5], sizeof f[5], "%s/surface-Fs-vs.png", out);
        snprintf(f[6], sizeof f[6], "%s/surface-Fs-vs.csv", out);
        {
            char *a[] = {"surface", csv, "--params", f[7], "--vary", v0, "--plot", f[2],
                         "--quiet", NULL};
            if ((rc = run(cmd_surface, 9, a)) != 0)
                return rc;
        }
        {
            char *a[] = {"surface", csv, "--params", f[7], "--vary", v1, "--plot", f[3],
                         "--quiet", NULL};
            if ((rc = run(cmd_surface, 9, a)) != 0)
                return rc;
        }
        {
            char *a[] = {"surface", csv, "--params", f[7], "--vary", v2, "--plot", f[4],
                         "--quiet", NULL};
            if ((rc = run(cmd_surface, 9, a)) != 0)
                return rc;
        }
        {
            char *a[] = {"surface", csv, "--params", f[7], "--vary", vfs, "--vary", vvs,
                         "--plot", f[5], "-o", f[6], "--quiet", NULL};
            if ((rc = run(cmd_surface, 13, a)) != 0)
                return rc;
        }
    }
    printf("\n== 5. A test with something missing: see where the model fails, learn which "
           "effect is missing, add it ==\n");
    {
        char hot[4096], hfit[4096], hfit2[4096], model[128], suggest[64];
        int adequate;
        snprintf(hot, sizeof hot, "%s/friction-13kip-hot.csv", data);
        snprintf(hfit, sizeof hfit, "%s/hot-fit.json", out);
        snprintf(hfit2, sizeof hfit2, "%s/hot-fit-extended.json", out);
        if (access(hot, R_OK) != 0) {
            printf("(friction-13kip-hot.csv not found beside the datasets; skipped)\n");
            goto end;
        }
        printf("(datasets/README.md says what is hidden in this test; the diagnosis does not "
               "read it)\n");
        {
            char *a[] = {"fit", hot, "-o", hfit, "--quiet", NULL};
            if ((rc = run(cmd_fit, 5, a)) != 0)
                return rc;
        }
        if ((rc = tour_diagnose(hot, hfit, suggest, sizeof suggest, &adequate)) != 0)
            return rc;
        if (!suggest[0]) {
            printf("\nThe diagnosis proposes nothing to add%s.\n",
                   adequate ? ": the base model is adequate" : "");
            goto end;
        }
        snprintf(model, sizeof model, "lugre+%s", suggest);
        {
            char *a[] = {"fit", hot, "--model", model, "--start", hfit, "-o", hfit2, "--quiet",
                         NULL};
            if ((rc = run(cmd_fit, 9, a)) != 0)
                return rc;
        }
        {
            char *a[] = {"compare", hot, "--params", hfit, "--params", hfit2, "--quiet", NULL};
            if ((rc = run(cmd_compare, 7, a)) != 0)
                return rc;
        }
        if ((rc = tour_diagnose(hot, hfit2, suggest, sizeof suggest, &adequate)) != 0)
            return rc;
    }
end:
    if ((rc = tour_device(out, table1, f[7])) != 0)
        return rc;
    /* ---- issue 11: the building check (keep this block the last step) ---- */
    printf("\n== 7. The building check: the thesis's 3-storey building on the default "
           "(synthetic) record, uncontrolled and with the passive 200 kN MFD of step 6 at "
           "storey 1 ==\n");
    {
        char bdir[4096], bdev[4096];
        snprintf(bdir, sizeof bdir, "%s/building", out);
        snprintf(bdev, sizeof bdev, "%s/mfd200.json", out);
        {
            char *a[] = {"building", "--device", bdev, "--storeys", "1", "--control", "passive",
                         "--plots", bdir, "--quiet", NULL};
            if ((rc = run(cmd_building, 10, a)) != 0)
                return rc;
        }
    }
    /* ---- end of the building check ---- */
    printf("\nFigures and tables are in %s/.\n", out);
    return 0;
}
