/* lugrefit synth — make a synthetic test history (flags and printing only;
 * the work is in lib/synth). */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common.h"
#include "lugrefit/atomic.h"
#include "lugrefit/model.h"
#include "lugrefit/params.h"
#include "lugrefit/synth.h"
#include "lugrefit/units.h"

/* Prints text word-wrapped to 79 columns, continuation lines indented. */
static void put_wrapped(FILE *fp, const char *text, int first_col, int indent)
{
    int col = first_col;
    const char *p = text;
    while (*p) {
        const char *w = p;
        int len;
        while (*w && *w != ' ')
            w++;
        len = (int)(w - p);
        if (col > indent && col + 1 + len > 79) {
            fprintf(fp, "\n%*s", indent, "");
            col = indent;
        } else if (col > indent) {
            fputc(' ', fp);
            col++;
        }
        fwrite(p, 1, (size_t)len, fp);
        col += len;
        p = *w ? w + 1 : w;
    }
    fputc('\n', fp);
}

static void synth_help(FILE *fp)
{
    size_t i;
    fprintf(fp,
            "usage: lugrefit synth --params P.json [--model lugre] [--program NAME | --stroke FILE.csv]\n"
            "                      [--duration S] [--rate HZ] [--amplitude L] [--frequency HZ]\n"
            "                      [--f0 HZ] [--f1 HZ] [--noise F] [--stroke-noise L] [--quantize L]\n"
            "                      [--force-quantum F] [--seed K] [--units time=s,stroke=in,force=kip]\n"
            "                      [--truth-model continuous|zoh|replay] [--truth-tol R]\n"
            "                      [--truth FILE.json] -o OUT.csv\n"
            "\n"
            "Makes a test history whose truth is known: a TRUE stroke (a program below, a closed\n"
            "form in time; or the stroke of a real test with --stroke, a cubic spline through its\n"
            "samples), the model's force on it at the parameters of P.json, and then the\n"
            "recording: white Gaussian noise and quantisation on the force channel and on the\n"
            "stroke channel, as a load cell and an LVDT behind an ADC would add.\n"
            "\n"
            "The true force (--truth-model):\n"
            "  continuous (default)  the model integrated on the continuous stroke by an ODE solver\n"
            "                      that owes nothing to the replay (GSL's implicit BDF, msbdf, any\n"
            "                      sigma0; relative tolerance --truth-tol, default 1e-10; step at\n"
            "                      most half a sample; split at every velocity reversal), checked\n"
            "                      against a second solve at 16x the tolerance and twice the step:\n"
            "                      the truth file records the largest force difference.  Effects are\n"
            "                      integrated in their continuous form (thermal heat and lagged\n"
            "                      velocity as ODE states, the backlash slack and contact instants\n"
            "                      located, a sensor delay sampled at t - delay)\n"
            "  zoh                 the replay with a straight line between samples: data that obey\n"
            "                      the fit's own discretisation exactly (an inverse crime; for\n"
            "                      studying the discretisation only)\n"
            "  replay              the replay with the between-sample model of --between\n"
            "\n"
            "Writes OUT.csv in the shape of the Taylor Devices exports (\"time [s],stroke [in],\n"
            "force [kip]\", with '#' lines saying it is synthetic and how it was made) and\n"
            "OUT.truth.json (OUT without .csv): the true parameters as a lugrefit-params/1 file\n"
            "plus a \"synth\" block with the program, options, seed and realised noise.\n"
            "Both are written atomically (temporary file + rename).\n"
            "\n"
            "stroke programs (--program, default thesis):\n");
    for (i = 0; i < lf_synth_program_count(); i++) {
        const lf_synth_program_info *pi = lf_synth_program_get(i);
        fprintf(fp, "  %-8s ", pi->name);
        put_wrapped(fp, pi->summary, 11, 11);
        fprintf(fp, "%11suses: %s\n", "", pi->uses);
    }
    fprintf(fp,
            "\n"
            "options (a bare number is SI; a unit may be attached: 0.2in, 5mm, 300N, 0.067kip):\n"
            "  --params P.json     the true parameters (required); SI, lugrefit-params/1\n"
            "  --model M           model to synthesise (default: the model of P.json); only\n"
            "                      'lugre' so far\n"
            "  --program NAME      stroke program (above), default thesis\n"
            "  --stroke FILE.csv   take the true stroke (and its sample times) from a test file\n"
            "                      instead of a program; its force column, if any, is ignored.\n"
            "                      --window T0:T1 and --smooth W|auto apply to it\n"
            "  --duration S        record length, default 50 s (e.g. 50, 50s, 20000ms)\n"
            "  --rate HZ           sample rate, default 200 Hz (e.g. 200, 200Hz)\n"
            "  --amplitude L       peak |stroke|, default 0.2in (= 0.00508 m)\n"
            "  --frequency HZ      sine frequency / steps move rate, default 0.5 Hz\n"
            "  --f0 HZ, --f1 HZ    chirp start/end frequency, random band; default 0.1, 1 Hz\n"
            "  --noise F           std of the force noise, default 0 (e.g. 300N, 0.067kip)\n"
            "  --stroke-noise L    std of the stroke noise, default 0 (e.g. 1e-4in, 2um)\n"
            "  --quantize L        stroke step: the recorded stroke is rounded to multiples of L\n"
            "  --dither L          add a sinusoidal dither of amplitude L to the true stroke\n"
            "                      (below Fc/sigma0 it stays in presliding and excites sigma1)\n"
            "  --dither-frequency HZ   its frequency (default 20 Hz)\n"
            "                      (an LVDT/ADC step, e.g. 1e-5in); default 0 = none\n"
            "  --force-quantum F   force step of the recorded force, default 0 = none\n"
            "  --seed K            seed of the random numbers (gsl_rng_mt19937), an integer\n"
            "                      0..4294967295, default 1; same seed, same file\n"
            "  --units time=U,stroke=U,force=U\n"
            "                      units of the output columns (default time=s,stroke=in,\n"
            "                      force=kip; time s|ms, stroke m|mm|cm|in, force N|kN|lbf|kip);\n"
            "                      also read for --stroke columns whose header gives no unit\n"
            "  -o, --output OUT.csv  the history to write (required)\n"
            "  --truth FILE.json   where the truth goes (default OUT.truth.json)\n"
            "  --quiet             no summary on stderr\n"
            "\n"
            "example (the shipped default data set, modelled on the thesis's 13-kip test):\n"
            "  lugrefit synth --params datasets/friction-13kip.params.json --program thesis \\\n"
            "      --duration 50 --rate 200 --amplitude 0.2in --noise 300N --quantize 1e-5in \\\n"
            "      --seed 1 -o friction-13kip.csv\n"
            "  lugrefit synth --params P.json --program sine --frequency 0.5 --duration 20 -o sine.csv\n"
            "  lugrefit synth --params P.json --stroke real-test.csv --noise 0.067kip -o twin.csv\n"
            "\n"
            "exit codes: 0 ok, 64 usage, 65 bad parameter or stroke data, 66 --params/--stroke\n"
            "file missing or unreadable, 70 internal failure, 73 output cannot be created.\n");
}

/* Parses a quantity of dimension dim into *out; prints a usage error. */
static int parse_quantity(const char *flag, const char *text, lf_dimension dim, double *out)
{
    char known[128];
    if (lf_quantity_parse(text, dim, out, NULL) == 0)
        return LF_OK;
    lf_unit_names(dim, known, sizeof known);
    return tool_usage_error("synth", "%s '%s': expected a %s such as 0.5 (SI) or with a unit (%s)",
                            flag, text, lf_dimension_name(dim), known);
}

/* A frequency: a number with an optional "Hz" (any case). */
static int parse_hz(const char *flag, const char *text, double *out)
{
    char *end;
    errno = 0;
    *out = strtod(text, &end);
    if (end != text) {
        while (isspace((unsigned char)*end))
            end++;
        if ((end[0] == 'H' || end[0] == 'h') && (end[1] == 'z' || end[1] == 'Z'))
            end += 2;
        while (isspace((unsigned char)*end))
            end++;
    }
    if (end == text || *end || errno == ERANGE || !isfinite(*out))
        return tool_usage_error("synth", "%s '%s': expected a frequency in Hz, e.g. 0.5 or 200Hz",
                                flag, text);
    return LF_OK;
}

static int parse_seed(const char *text, unsigned long *out)
{
    char *end;
    unsigned long long v;
    const char *p = text;
    while (isspace((unsigned char)*p))
        p++;
    errno = 0;
    v = strtoull(p, &end, 10);
    if (!isdigit((unsigned char)*p) || *end || errno == ERANGE || v > 4294967295ULL)
        return tool_usage_error("synth", "--seed '%s': expected an integer 0..4294967295", text);
    *out = (unsigned long)v;
    return LF_OK;
}

/* "lugrefit synth ..." with shell quoting where needed; malloc'd. */
static char *command_line(int argc, char **argv)
{
    size_t cap = 16, len, i;
    char *s, *p;
    int k;
    for (k = 0; k < argc; k++)
        cap += 4 * strlen(argv[k]) + 4;
    s = malloc(cap);
    if (!s)
        return NULL;
    strcpy(s, "lugrefit");
    p = s + strlen(s);
    for (k = 0; k < argc; k++) {
        const char *a = argv[k];
        int plain = *a != '\0';
        len = strlen(a);
        for (i = 0; i < len; i++)
            if (!isalnum((unsigned char)a[i]) && !strchr("_./=:,+-@%", a[i]))
                plain = 0;
        *p++ = ' ';
        if (plain) {
            memcpy(p, a, len);
            p += len;
            continue;
        }
        *p++ = '\'';
        for (i = 0; i < len; i++) {
            if (a[i] == '\'') {
                memcpy(p, "'\\''", 4);
                p += 4;
            } else if (a[i] == '\n' || a[i] == '\r') {
                *p++ = ' '; /* keep the comment on one line */
            } else {
                *p++ = a[i];
            }
        }
        *p++ = '\'';
    }
    *p = '\0';
    return s;
}

/* OUT.csv -> OUT.truth.json (any other name: NAME.truth.json); malloc'd. */
static char *truth_path_for(const char *out)
{
    size_t n = strlen(out), base = n;
    char *s;
    if (n > 4 && out[n - 4] == '.' && tolower((unsigned char)out[n - 3]) == 'c' &&
        tolower((unsigned char)out[n - 2]) == 's' && tolower((unsigned char)out[n - 1]) == 'v')
        base = n - 4;
    s = malloc(base + sizeof ".truth.json");
    if (!s)
        return NULL;
    memcpy(s, out, base);
    strcpy(s + base, ".truth.json");
    return s;
}

static const char *base_name(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

/* Decimals so that the print step is at most `res` (SI) in a unit of
 * `factor` SI per unit. */
static int decimals_for(double res, double factor)
{
    double d = ceil(-log10(res / factor) - 1e-9);
    if (!(d >= 0.0))
        d = 0.0;
    if (d > 15.0)
        d = 15.0;
    return (int)d;
}

/* The print resolution [SI]: the coarser of floor_res and 1 % of the
 * smallest non-zero of a, b (the noise and the quantum); tiny if neither. */
static double resolution(double floor_res, double a, double b, double exact_res)
{
    double m = INFINITY;
    if (a > 0.0)
        m = a;
    if (b > 0.0 && b < m)
        m = b;
    if (!isfinite(m))
        return exact_res;
    m *= 1e-2;
    return m < floor_res ? m : floor_res;
}

/* Prints v with d decimals, without a "-0.000" for values that round to 0. */
static void put_fixed(FILE *fp, double v, int d)
{
    char buf[64];
    const char *p;
    snprintf(buf, sizeof buf, "%.*f", d, v);
    p = buf;
    if (buf[0] == '-' && strspn(buf + 1, "0.") == strlen(buf + 1))
        p = buf + 1;
    fputs(p, fp);
}

typedef struct {
    const char *time_unit, *stroke_unit, *force_unit;
    double time_factor, stroke_factor, force_factor;
} out_units;

static int resolve_unit(const char *name, lf_dimension want, const char *role, double *factor,
                        lf_error *err)
{
    lf_dimension dim;
    if (lf_unit_lookup(name, &dim, factor) != 0 || dim != want) {
        char known[128];
        lf_unit_names(want, known, sizeof known);
        return lf_error_set(err, LF_EUSAGE, "--units %s=%s: not a %s unit (%s)", role, name,
                            lf_dimension_name(want), known);
    }
    return LF_OK;
}

static void write_csv(FILE *fp, const lf_history *h, const lf_synth_options *o,
                      const out_units *u, const char *command, const char *model_name,
                      const char *truth_name, const char *stroke_path,
                      const lf_synth_truth_report *rep)
{
    size_t i;
    double dtmin = INFINITY;
    int dt_dec, dx_dec, df_dec;
    for (i = 1; i < h->n; i++)
        if (h->t[i] - h->t[i - 1] < dtmin)
            dtmin = h->t[i] - h->t[i - 1];
    dt_dec = decimals_for(isfinite(dtmin) ? 1e-2 * dtmin : 1e-6, u->time_factor);
    if (dt_dec < 4)
        dt_dec = 4;
    dx_dec = decimals_for(resolution(1e-7 * LF_INCH_M, o->stroke_noise, o->stroke_quantum, 1e-12),
                          u->stroke_factor);
    df_dec = decimals_for(resolution(1e-6 * 1000.0 * LF_LBF_N, o->force_noise, o->force_quantum,
                                     1e-6),
                          u->force_factor);

    fprintf(fp, "# synthetic test history (NOT a measurement), made by lugrefit %s: %s\n",
            lf_version(), command);
    if (stroke_path)
        fprintf(fp, "# model %s at the true parameters in %s; true stroke from %s; ", model_name,
                truth_name, stroke_path);
    else
        fprintf(fp,
                "# model %s at the true parameters in %s; program %s, %.9g s at %.9g Hz, "
                "amplitude %.9g m; ",
                model_name, truth_name, o->program, o->duration, o->rate, o->amplitude);
    fprintf(fp,
            "force noise %.9g N, stroke noise %.9g m, stroke step %.9g m, force step %.9g N; "
            "seed %lu (gsl_rng_mt19937)\n",
            o->force_noise, o->stroke_noise, o->stroke_quantum, o->force_quantum, o->seed);
    if (rep->model == LF_SYNTH_TRUTH_CONTINUOUS)
        fprintf(fp,
                "# true force: the model integrated on the continuous stroke (GSL odeiv2 msbdf, "
                "rtol %.3g, step <= %.3g s; a check solve agrees within %.3g N)\n",
                rep->rtol, rep->hmax, rep->check_diff);
    else
        fprintf(fp, "# true force: the replay on the sampled stroke, %s between samples (%s)\n",
                rep->between == LF_BETWEEN_LINEAR ? "a straight line" : "a smooth stroke",
                lf_synth_truth_name(rep->model));
    fprintf(fp, "time [%s],stroke [%s],force [%s]\n", u->time_unit, u->stroke_unit, u->force_unit);
    for (i = 0; i < h->n; i++) {
        put_fixed(fp, h->t[i] / u->time_factor, dt_dec);
        fputc(',', fp);
        put_fixed(fp, h->x_raw[i] / u->stroke_factor, dx_dec);
        fputc(',', fp);
        put_fixed(fp, h->f[i] / u->force_factor, df_dec);
        fputc('\n', fp);
    }
}

int cmd_synth(int argc, char **argv)
{
    const char *params_path = NULL, *model_spec = NULL, *program = NULL, *stroke_path = NULL;
    const char *out_path = NULL, *truth_arg = NULL, *units_spec = NULL, *v;
    const char *truth_model = NULL, *truth_tol = NULL;
    lf_synth_options opt;
    tool_data_flags df;
    lf_csv_options uopt;
    out_units ou;
    char *units_store = NULL, *truth_path = NULL, *command = NULL, *truth_text = NULL;
    lf_paramset *ps_in = NULL, *ps_truth = NULL;
    lf_model *m = NULL;
    lf_history *stroke = NULL, *rec = NULL, *truth = NULL;
    lf_atomic *acsv = NULL, *ajson = NULL;
    lf_synth_info info;
    lf_synth_truth_report report;
    lf_error err;
    int i, r, rc = LF_OK, program_opts = 0;
    size_t k;

    lf_error_clear(&err);
    lf_synth_default_options(&opt);
    memset(&df, 0, sizeof df);

    for (i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (tool_is_help(a)) {
            synth_help(stdout);
            return LF_OK;
        }
#define FLAG(name, var)                                                                \
    if ((r = tool_flag_value(argc, argv, &i, name, &var)) != 0) {                      \
        if (r < 0)                                                                     \
            return LF_EUSAGE;                                                          \
        continue;                                                                      \
    }
#define QFLAG(name, dim, field, prog)                                                  \
    if ((r = tool_flag_value(argc, argv, &i, name, &v)) != 0) {                        \
        if (r < 0 || parse_quantity(name, v, dim, &opt.field) != LF_OK)                \
            return LF_EUSAGE;                                                          \
        program_opts |= prog;                                                          \
        continue;                                                                      \
    }
#define HZFLAG(name, field)                                                            \
    if ((r = tool_flag_value(argc, argv, &i, name, &v)) != 0) {                        \
        if (r < 0 || parse_hz(name, v, &opt.field) != LF_OK)                           \
            return LF_EUSAGE;                                                          \
        program_opts |= 1;                                                             \
        continue;                                                                      \
    }
        FLAG("--params", params_path)
        FLAG("--model", model_spec)
        FLAG("--program", program)
        FLAG("--stroke", stroke_path)
        FLAG("--output", out_path)
        FLAG("-o", out_path)
        FLAG("--truth", truth_arg)
        FLAG("--truth-model", truth_model)
        FLAG("--truth-tol", truth_tol)
        FLAG("--units", units_spec)
        QFLAG("--duration", LF_DIM_TIME, duration, 1)
        QFLAG("--amplitude", LF_DIM_LENGTH, amplitude, 1)
        QFLAG("--noise", LF_DIM_FORCE, force_noise, 0)
        QFLAG("--stroke-noise", LF_DIM_LENGTH, stroke_noise, 0)
        QFLAG("--quantize", LF_DIM_LENGTH, stroke_quantum, 0)
        QFLAG("--quantise", LF_DIM_LENGTH, stroke_quantum, 0)
        QFLAG("--force-quantum", LF_DIM_FORCE, force_quantum, 0)
        QFLAG("--dither", LF_DIM_LENGTH, dither_amplitude, 0)
        HZFLAG("--dither-frequency", dither_frequency)
        HZFLAG("--rate", rate)
        HZFLAG("--frequency", frequency)
        HZFLAG("--f0", f0)
        HZFLAG("--f1", f1)
#undef FLAG
#undef QFLAG
#undef HZFLAG
        if ((r = tool_flag_value(argc, argv, &i, "--seed", &v)) != 0) {
            if (r < 0 || parse_seed(v, &opt.seed) != LF_OK)
                return LF_EUSAGE;
            continue;
        }
        if ((r = tool_data_flag(argc, argv, &i, &df)) != 0) {
            if (r < 0)
                return LF_EUSAGE;
            continue;
        }
        if (a[0] == '-')
            return tool_usage_error("synth", "unknown option '%s'", a);
        return tool_usage_error("synth", "unexpected argument '%s' (synth reads no data file; "
                                         "use --stroke FILE.csv for a stroke)", a);
    }

    if (!params_path)
        return tool_usage_error("synth", "--params P.json (the true parameters) is required");
    if (!out_path || !*out_path)
        return tool_usage_error("synth", "-o OUT.csv is required");
    if (stroke_path && program)
        return tool_usage_error("synth", "--program and --stroke exclude each other");
    if (stroke_path && program_opts)
        return tool_usage_error("synth", "--duration, --rate, --amplitude, --frequency, --f0 and "
                                         "--f1 shape a program; with --stroke the file gives the "
                                         "stroke and its times");
    if (!stroke_path && (df.window || df.smooth))
        return tool_usage_error("synth", "--window and --smooth apply to a --stroke file");
    if (df.max_stroke || df.velocity)
        return tool_usage_error("synth", "--max-stroke and --velocity do not apply to synth");
    if (program)
        opt.program = program;
    if (truth_model && lf_synth_truth_parse(truth_model, &opt.truth_model, &err) != LF_OK)
        return tool_usage_error("synth", "%s", err.msg);
    if (truth_tol) {
        char *end;
        opt.truth_tol = strtod(truth_tol, &end);
        if (*end || end == truth_tol)
            return tool_usage_error("synth", "--truth-tol '%s': expected a number such as 1e-10",
                                    truth_tol);
    }
    if (df.between) {
        lf_between b;
        if (lf_between_parse(df.between, &b, &err) != LF_OK)
            return tool_usage_error("synth", "%s", err.msg);
        if (opt.truth_model != LF_SYNTH_TRUTH_REPLAY)
            return tool_usage_error("synth", "--between shapes the replay truth: use it with "
                                             "--truth-model replay");
        opt.between = (int)b;
    }
    if ((rc = lf_synth_options_check(&opt, !stroke_path, &err)) != LF_OK) {
        tool_usage_error("synth", "%s", err.msg);
        return rc;
    }

    /* output units */
    lf_csv_default_options(&uopt);
    if (units_spec && (rc = lf_csv_parse_units_flag(units_spec, &uopt, &units_store, &err)))
        goto fail;
    ou.time_unit = uopt.time_unit ? uopt.time_unit : "s";
    ou.stroke_unit = uopt.stroke_unit ? uopt.stroke_unit : "in";
    ou.force_unit = uopt.force_unit ? uopt.force_unit : "kip";
    if ((rc = resolve_unit(ou.time_unit, LF_DIM_TIME, "time", &ou.time_factor, &err)) ||
        (rc = resolve_unit(ou.stroke_unit, LF_DIM_LENGTH, "stroke", &ou.stroke_factor, &err)) ||
        (rc = resolve_unit(ou.force_unit, LF_DIM_FORCE, "force", &ou.force_factor, &err)))
        goto fail;
    df.units = units_spec;

    /* the truth */
    ps_in = tool_params_read(params_path, &err);
    if (!ps_in) {
        rc = err.status;
        goto fail;
    }
    m = tool_model_alloc(model_spec ? model_spec : ps_in->model->name, &err);
    if (!m) {
        rc = err.status;
        goto fail;
    }
    ps_truth = lf_paramset_alloc(m, &err);
    if (!ps_truth) {
        rc = err.status;
        goto fail;
    }
    for (k = 0; k < m->np; k++) {
        int j = lf_model_index(ps_in->model, m->param[k].name);
        if (j < 0) {
            rc = lf_error_set(&err, LF_EDATA, "%s: model '%s' has no parameter '%s' needed by '%s'",
                              params_path, ps_in->model->name, m->param[k].name, m->name);
            goto fail;
        }
        ps_truth->value[k] = ps_in->value[j];
    }

    /* the stroke */
    if (stroke_path) {
        if ((rc = tool_load_history(stroke_path, &df, 0, &stroke, &err)) != LF_OK)
            goto fail;
        /* the stroke file's own between-sample model is not the truth's */
        rec = lf_synth_from_stroke_ex(m, ps_truth->value, stroke, &opt, &truth, &report, &err);
    } else {
        rec = lf_synth_make_ex(m, ps_truth->value, &opt, &truth, &report, &err);
    }
    if (!rec) {
        rc = err.status;
        goto fail;
    }
    if ((rc = lf_synth_info_compute(rec, truth, &info, &err)) != LF_OK)
        goto fail;
    info.truth = report;

    /* the outputs: both are complete before either is renamed into place */
    command = command_line(argc, argv);
    truth_path = truth_arg ? malloc(strlen(truth_arg) + 1) : truth_path_for(out_path);
    if (!command || !truth_path) {
        rc = lf_error_set(&err, LF_EINTERNAL, "out of memory");
        goto fail;
    }
    if (truth_arg)
        strcpy(truth_path, truth_arg);
    if (strcmp(truth_path, out_path) == 0) {
        rc = lf_error_set(&err, LF_EUSAGE, "--truth must differ from -o (%s)", out_path);
        goto fail;
    }
    truth_text = lf_synth_truth_dump(ps_truth, &opt, stroke, &info, command, &err);
    if (!truth_text) {
        rc = err.status;
        goto fail;
    }
    acsv = lf_atomic_open(out_path, &err);
    if (!acsv) {
        rc = err.status ? err.status : LF_ECANTCREAT;
        goto fail;
    }
    write_csv(lf_atomic_stream(acsv), rec, &opt, &ou, command, m->name,
              truth_arg ? truth_path : base_name(truth_path), stroke_path, &report);
    ajson = lf_atomic_open(truth_path, &err);
    if (!ajson) {
        rc = err.status ? err.status : LF_ECANTCREAT;
        goto fail;
    }
    fputs(truth_text, lf_atomic_stream(ajson));
    rc = lf_atomic_commit(acsv, &err);
    acsv = NULL;
    if (rc != LF_OK)
        goto fail;
    rc = lf_atomic_commit(ajson, &err);
    ajson = NULL;
    if (rc != LF_OK) {
        remove(out_path); /* never leave a history without its truth */
        goto fail;
    }
    if (!df.quiet)
        fprintf(stderr,
                "lugrefit: synth: wrote %s (%zu samples over %.6g s; true stroke peak %.4g in, "
                "velocity peak %.4g in/s; model force %.4g..%.4g kip; force noise rms %.4g N, "
                "stroke noise rms %.3g in) and %s\n",
                out_path, info.n, info.duration, info.stroke_peak / LF_INCH_M,
                info.velocity_peak / LF_INCH_M, info.force_min / (1000.0 * LF_LBF_N),
                info.force_max / (1000.0 * LF_LBF_N), info.force_noise_rms,
                info.stroke_noise_rms / LF_INCH_M, truth_path);
    rc = LF_OK;
    goto done;
fail:
    tool_fail(&err);
    if (!rc)
        rc = LF_EINTERNAL;
done:
    lf_atomic_abort(acsv);
    lf_atomic_abort(ajson);
    free(units_store);
    free(truth_path);
    free(command);
    free(truth_text);
    lf_history_free(stroke);
    lf_history_free(rec);
    lf_history_free(truth);
    lf_paramset_free(ps_truth);
    lf_paramset_free(ps_in);
    lf_model_free(m);
    return rc;
}
