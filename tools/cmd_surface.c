/* lugrefit surface — the sum of squared residuals over a 1-D to 5-D grid of
 * parameter values (flags, the checkpoint and the MPI split of the work;
 * the work itself is lib/fit/scan.c and lib/report/). */
#include <errno.h>
#include <signal.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/params.h"
#include "lugrefit/report.h"
#include "lugrefit/scan.h"
#include "mpi/lugrefit_mpi.h"

static const char surface_usage[] =
    "usage: lugrefit surface DATA.csv --params P.json --vary NAME=LO:HI:N[:log]\n"
    "                        [--vary NAME2=LO:HI:N[:log] ... up to five] [-o OUT.csv]\n"
    "                        [--plot OUT.png] [--json] [--width COLS] [--scale auto|log|linear]\n"
    "                        [--threads N] [--checkpoint FILE] [--restart] [data flags]\n"
    "       mpirun -np N lugrefit surface ...   (the grid split across the ranks)\n";

static void surface_help(void)
{
    printf("%s", surface_usage);
    printf(
        "\n"
        "Maps how well the model fits the data as one to five parameters change.\n"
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
        "                        Give it once for a curve, twice for a map, up to five\n"
        "                        times for the full scan (e.g. 20 points each: 3.2 million\n"
        "                        grid points); from three axes on, the terminal and the\n"
        "                        figure show projections: the map of every pair of axes\n"
        "                        and the curve of every axis, each point the lowest SSR\n"
        "                        over the axes it hides (a profile), and the table lists\n"
        "                        every local minimum of the whole grid\n"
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
        "  --threads N           threads for the grid (default: every core; OMP_NUM_THREADS);\n"
        "                        the result is the same, bit for bit, with any number\n"
        "  --checkpoint FILE     keep the grid points done so far in FILE, so that an\n"
        "                        interrupted scan (Ctrl-C, a killed job) resumes where it\n"
        "                        stopped when the same command is run again; with -o OUT.csv\n"
        "                        the default is OUT.csv.partial.  Deleted once the outputs\n"
        "                        are written.  A FILE that holds another scan is refused\n"
        "  --restart             start afresh over an existing checkpoint\n"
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
        "Speed: every grid point's SSR is exactly what 'lugrefit replay' gives for that\n"
        "parameter set.  Parameter sets are replayed eight at a time in SIMD lanes, on\n"
        "every thread; the sets that differ only in sigma1 and sigma2 (the bristle state\n"
        "does not depend on them) share one replay.  Under mpirun each rank takes a share\n"
        "of the grid and rank 0 gathers it; the output is that of one process.\n"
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

/* Ctrl-C / SIGTERM: finish the chunk at hand, keep the checkpoint, stop. */
static volatile sig_atomic_t surface_stop;
static void on_signal(int sig) { surface_stop = sig; }

/* Rank 0's status after each round, sent to every rank: go on (0), stop
 * with an error (the exit code), or stop on a signal (-signal). */
static int round_status(int st)
{
    const lugrefit_mpi_ops *mpi = tool_mpi();
    if (mpi && mpi->bcast(&st, sizeof st) != 0)
        return LF_EINTERNAL;
    return st;
}

/* Evaluates positions [start, ncell) of the grid in rounds: every rank one
 * chunk a round, rank 0 storing them in order (and appending them to the
 * checkpoint).  Returns LF_OK, an exit code, or -signal when interrupted. */
static int surface_evaluate(lf_scan_result *res, const lf_history *h, size_t start,
                            lf_scan_checkpoint *ck, tool_progress *prog, lf_error *err)
{
    const lugrefit_mpi_ops *mpi = tool_mpi();
    const int rank = tool_rank(), nr = tool_ranks();
    lf_scan_options so;
    size_t chunk, pos = start;
    double *buf = NULL, *all = NULL;
    int rc = LF_OK;
    lf_scan_default_options(&so);
    chunk = lf_scan_chunk(res, &so);
    /* one slot of status + chunk values per rank */
    buf = malloc((chunk + 1) * sizeof *buf);
    if (rank == 0)
        all = malloc((size_t)nr * (chunk + 1) * sizeof *all);
    if (!buf || (rank == 0 && !all)) {
        free(buf);
        free(all);
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    }
    tool_progress_cb(prog, pos, res->ncell);
    while (pos < res->ncell) {
        /* this round: chunk (pos + r·chunk) for rank r */
        size_t mine = pos + (size_t)rank * chunk, cnt = 0;
        int st = LF_OK;
        if (mine < res->ncell) {
            cnt = res->ncell - mine < chunk ? res->ncell - mine : chunk;
            st = lf_scan_evaluate_range(res, h, mine, cnt, &so, buf + 1, err);
        }
        buf[0] = (double)st;
        if (mpi) {
            size_t counts[1024];
            size_t *cp = nr <= 1024 ? counts : malloc((size_t)nr * sizeof *cp);
            if (!cp || mpi->gather_bytes(buf, (cnt + 1) * sizeof *buf, all, cp) != 0) {
                if (cp != counts)
                    free(cp);
                rc = lf_error_set(err, LF_EINTERNAL, "MPI: gathering the grid failed");
                tool_mpi_abort(rc);
                break;
            }
            if (rank == 0) {
                /* unpack: rank r's status then its values, in rank order */
                size_t off = 0;
                int r;
                for (r = 0; r < nr && rc == LF_OK; r++) {
                    size_t nval = cp[r] / sizeof(double);
                    size_t first = pos + (size_t)r * chunk;
                    int rst = (int)all[off];
                    if (rst != LF_OK)
                        rc = lf_error_set(err, rst, "rank %d could not evaluate its share of "
                                                    "the grid",
                                          r);
                    else if (nval > 1) {
                        lf_scan_result_store(res, first, nval - 1, all + off + 1);
                        if (ck && lf_scan_checkpoint_append(ck, all + off + 1, nval - 1, err) !=
                                      LF_OK)
                            rc = err->status;
                    }
                    off += nval;
                }
            }
            if (cp != counts)
                free(cp);
        } else if (st != LF_OK) {
            rc = st;
        } else {
            lf_scan_result_store(res, mine, cnt, buf + 1);
            if (ck && (rc = lf_scan_checkpoint_append(ck, buf + 1, cnt, err)) != LF_OK)
                rc = err->status;
        }
        pos += (size_t)nr * chunk;
        if (pos > res->ncell)
            pos = res->ncell;
        if (rank == 0)
            tool_progress_cb(prog, pos, res->ncell);
        rc = round_status(rc != LF_OK ? rc : (surface_stop ? -(int)surface_stop : LF_OK));
        if (rc != LF_OK)
            break;
    }
    free(buf);
    free(all);
    return rc;
}

int cmd_surface(int argc, char **argv)
{
    const char *data = NULL, *params = NULL, *out_csv = NULL, *out_png = NULL, *model = NULL;
    const char *vary[LF_SCAN_MAX_AXES + 1] = {NULL};
    const char *width_s = NULL, *scale_s = NULL, *ck_path = NULL;
    char *ck_default = NULL;
    size_t nvary = 0, k, q, done = 0;
    int json = 0, width = 80, i, r, rc = LF_OK, restart = 0;
    lf_report_scale scale = LF_REPORT_SCALE_AUTO;
    tool_data_flags df;
    lf_error err;
    lf_paramset *ps = NULL;
    lf_history *h = NULL;
    lf_scan_result *res = NULL;
    lf_scan_axis axes[LF_SCAN_MAX_AXES];
    lf_atomic *csv = NULL;
    lf_scan_checkpoint *ck = NULL;
    tool_progress prog;
    double t0;
    void (*old_int)(int) = SIG_DFL, (*old_term)(int) = SIG_DFL;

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
            (r = tool_flag_value(argc, argv, &i, "--model", &model)) != 0 ||
            (r = tool_flag_value(argc, argv, &i, "--checkpoint", &ck_path)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_flag_value(argc, argv, &i, "--vary", &v)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            if (nvary == LF_SCAN_MAX_AXES)
                return tool_usage_error("surface", "--vary is given more than %d times: a "
                                                   "surface has one to %d axes",
                                        LF_SCAN_MAX_AXES, LF_SCAN_MAX_AXES);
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
        if (tool_flag(argv, i, "--restart")) {
            restart = 1;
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
        for (q = 0; q < k; q++)
            if (strcmp(axes[k].name, axes[q].name) == 0) {
                rc = tool_usage_error("surface", "--vary names %s twice; the axes must be "
                                                 "different parameters",
                                      axes[k].name);
                goto done;
            }
    }
    if (!(res = lf_scan_result_alloc(ps->model, ps->value, axes, nvary, &err))) {
        rc = err.status == LF_EUSAGE ? tool_usage_error("surface", "%s", err.msg)
                                     : tool_fail(&err);
        goto done;
    }

    /* Fail on an output that cannot be created before the work starts (and
     * create nothing yet: an interrupted scan leaves only its checkpoint):
     * lf_atomic_check, what lf_atomic_open would refuse. */
    if (tool_rank() == 0) {
        const char *outs[2];
        outs[0] = out_csv;
        outs[1] = out_png;
        for (k = 0; k < 2; k++)
            if (outs[k] && lf_atomic_check(outs[k], &err) != LF_OK) {
                rc = tool_fail(&err);
                goto done;
            }
    }

    if ((rc = tool_load_history(data, &df, 1, &h, &err)) != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }
    if (h->n < 2) {
        lf_error_set(&err, LF_EDATA, "%s: fewer than 2 samples", data);
        rc = tool_fail(&err);
        goto done;
    }

    /* the checkpoint: rank 0 keeps it, and tells the others where to start */
    if (!ck_path && out_csv) {
        ck_default = malloc(strlen(out_csv) + 9);
        if (ck_default) {
            sprintf(ck_default, "%s.partial", out_csv);
            ck_path = ck_default;
        }
    }
    if (ck_path && tool_rank() == 0) {
        ck = lf_scan_checkpoint_open(ck_path, res, h, restart, &done, &err);
        if (!ck) {
            rc = err.status == LF_EUSAGE ? tool_usage_error("surface", "%s", err.msg)
                                         : tool_fail(&err);
            done = (size_t)-1; /* tells the other ranks to stop */
        } else if (done && !df.quiet) {
            fprintf(stderr, "lugrefit: resuming from %s: %zu of %zu grid points already done\n",
                    ck_path, done, res->ncell);
        }
    }
    if (tool_mpi() && tool_mpi()->bcast(&done, sizeof done) != 0) {
        lf_error_set(&err, LF_EINTERNAL, "MPI: broadcast failed");
        rc = tool_fail(&err);
        goto done;
    }
    if (done == (size_t)-1) {
        if (rc == LF_OK)
            rc = LF_EUSAGE;
        goto done;
    }

    tool_progress_init(&prog, "surface");
    if (df.quiet || tool_rank() != 0)
        prog.enabled = 0; /* --quiet: nothing on stderr but errors */
    surface_stop = 0;
    old_int = signal(SIGINT, on_signal);
    old_term = signal(SIGTERM, on_signal);
    t0 = lf_clock_seconds();
    rc = surface_evaluate(res, h, done, ck, &prog, &err);
    signal(SIGINT, old_int);
    signal(SIGTERM, old_term);
    tool_progress_end(&prog);
    if (rc < 0) {
        /* interrupted: what is done stays in the checkpoint */
        if (tool_rank() == 0) {
            if (ck)
                fprintf(stderr, "lugrefit: interrupted; the grid points done so far are kept "
                                "in %s: run the same command again to resume\n",
                        ck_path);
            else
                fprintf(stderr, "lugrefit: interrupted (give --checkpoint FILE, or -o, to be "
                                "able to resume a scan)\n");
        }
        lf_scan_checkpoint_close(ck, 0);
        ck = NULL;
        rc = 128 - rc; /* 128 + the signal, as a shell reports it */
        goto done;
    }
    if (rc != LF_OK) {
        if (tool_rank() == 0)
            tool_fail(&err);
        goto done;
    }
    if (tool_rank() != 0)
        goto done; /* rank 0 has the grid and writes everything */
    if ((rc = lf_scan_finish(res, h, &err)) != LF_OK) {
        rc = tool_fail(&err);
        goto done;
    }
    res->seconds = lf_clock_seconds() - t0;
    if (!df.quiet)
        fprintf(stderr, "lugrefit: %zu grid points over %zu samples in %.2f s%s\n", res->ncell,
                res->n_samples, res->seconds,
                done ? " (this run; the rest came from the checkpoint)" : "");

    if (out_csv) {
        csv = lf_atomic_open(out_csv, &err);
        if (!csv) {
            rc = tool_fail(&err);
            goto done;
        }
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
    } else {
        /* every output is written: the checkpoint has done its job */
        lf_scan_checkpoint_close(ck, 1);
        ck = NULL;
    }
done:
    lf_scan_checkpoint_close(ck, 0);
    lf_atomic_abort(csv);
    lf_scan_result_free(res);
    lf_history_free(h);
    lf_paramset_free(ps);
    free(ck_default);
    return rc;
}
