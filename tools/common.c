/* Shared flag parsing and printing for the subcommands. */
#include "common.h"

#include <sys/stat.h>

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "lugrefit/atomic.h"
#include "lugrefit/building.h"
#include "lugrefit/device.h"
#include "lugrefit/effect.h"
#include "lugrefit/ground.h"
#include "lugrefit/units.h"

int tool_fail(const lf_error *err)
{
    /* The library escapes what it quotes from files; this is the last line
     * of defence for anything else (a file name from the command line):
     * one line, no terminal control sequences. */
    char line[4 * sizeof err->msg + 8];
    lf_text_escape(line, sizeof line, err->msg[0] ? err->msg : lf_status_string(err->status));
    fprintf(stderr, "lugrefit: %s\n", line);
    return err->status ? err->status : LF_EINTERNAL;
}


int tool_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    char msg[2048], line[4 * sizeof msg + 8];
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    lf_text_escape(line, sizeof line, msg); /* it quotes the command line */
    fprintf(stderr, "lugrefit: %s (see 'lugrefit %s --help')\n", line, cmd);
    return LF_EUSAGE;
}

int tool_is_help(const char *arg)
{
    return strcmp(arg, "-h") == 0 || strcmp(arg, "--help") == 0;
}

int tool_flag(char **argv, int i, const char *name) { return strcmp(argv[i], name) == 0; }

int tool_flag_value(int argc, char **argv, int *i, const char *name, const char **value)
{
    const char *a = argv[*i];
    size_t n = strlen(name);
    if (strncmp(a, name, n) != 0)
        return 0;
    if (a[n] == '=') {
        *value = a + n + 1;
        return 1;
    }
    if (a[n] != '\0')
        return 0;
    if (*i + 1 >= argc) {
        fprintf(stderr, "lugrefit: %s needs a value\n", name);
        return -1;
    }
    *value = argv[++*i];
    return 1;
}

const char tool_data_flags_help[] =
    "data selection and velocity (every command that reads data):\n"
    "  --window T0:T1        use only samples with T0 <= t <= T1 [s] (either end may be empty)\n"
    "  --max-stroke L        residuals count only where |stroke| < L (e.g. 0.2in, 5mm; a bare\n"
    "                        number is in metres); the model is still stepped through every sample\n"
    "  --smooth W|auto       zero-phase smoothing of the stroke before differencing: a local\n"
    "                        quadratic fit with a Gaussian kernel of width W seconds; 'auto'\n"
    "                        picks W from the stroke's own quantisation step and noise\n"
    "  --velocity difference|measured\n"
    "                        'difference' (default): stroke difference over each time step;\n"
    "                        'measured': the file's velocity column\n"
    "  --units time=s,stroke=in,force=kip\n"
    "                        units for columns whose header gives none\n"
    "  --between smooth|linear\n"
    "                        what the model assumes the stroke does between samples:\n"
    "                        'smooth' (default) a C2 cubic spline through the samples, the\n"
    "                        bristle state sub-stepped at reversals and where it moves fast\n"
    "                        (unbiased on data from a smooth stroke); 'linear' a straight line,\n"
    "                        velocity held over each interval (exact for a piecewise-linear one)\n"
    "  --quiet               no notes on stderr\n";

int tool_data_flag(int argc, char **argv, int *i, tool_data_flags *df)
{
    int r;
    if (tool_flag(argv, *i, "--quiet")) {
        df->quiet = 1;
        return 1;
    }
    if ((r = tool_flag_value(argc, argv, i, "--window", &df->window)) != 0)
        return r;
    if ((r = tool_flag_value(argc, argv, i, "--max-stroke", &df->max_stroke)) != 0)
        return r;
    if ((r = tool_flag_value(argc, argv, i, "--smooth", &df->smooth)) != 0)
        return r;
    if ((r = tool_flag_value(argc, argv, i, "--velocity", &df->velocity)) != 0)
        return r;
    if ((r = tool_flag_value(argc, argv, i, "--units", &df->units)) != 0)
        return r;
    if ((r = tool_flag_value(argc, argv, i, "--between", &df->between)) != 0)
        return r;
    return 0;
}

static int parse_window(const char *s, double *t0, double *t1, lf_error *err)
{
    const char *colon = strchr(s, ':');
    char *end;
    *t0 = -INFINITY;
    *t1 = INFINITY;
    if (!colon)
        return lf_error_set(err, LF_EUSAGE, "--window '%s': expected T0:T1 in seconds", s);
    if (colon != s) {
        *t0 = strtod(s, &end);
        if (end != colon)
            return lf_error_set(err, LF_EUSAGE, "--window '%s': '%.*s' is not a number", s,
                                (int)(colon - s), s);
    }
    if (colon[1]) {
        *t1 = strtod(colon + 1, &end);
        if (*end)
            return lf_error_set(err, LF_EUSAGE, "--window '%s': '%s' is not a number", s, colon + 1);
    }
    return LF_OK;
}

int tool_load_history(const char *path, const tool_data_flags *df, int require_force,
                      lf_history **out, lf_error *err)
{
    lf_csv_options opt;
    char *units_store = NULL;
    lf_history *h = NULL;
    int rc;

    *out = NULL;
    (void)lf_atomic_protect(path, NULL); /* no output of this run may replace it */
    lf_csv_default_options(&opt);
    opt.require_force = require_force;
    /* --velocity measured fills v: no point in a lean read */
    opt.lean = df->lean && !(df->velocity && strcmp(df->velocity, "measured") == 0);
    if (df->units && (rc = lf_csv_parse_units_flag(df->units, &opt, &units_store, err)) != LF_OK)
        goto fail;
    h = lf_csv_read(path, &opt, err);
    if (!h) {
        rc = err->status;
        goto fail;
    }
    if (df->window) {
        double t0, t1;
        if ((rc = parse_window(df->window, &t0, &t1, err)) != LF_OK)
            goto fail;
        if ((rc = lf_history_window(h, t0, t1, err)) != LF_OK)
            goto fail;
    }
    if (df->velocity && strcmp(df->velocity, "measured") == 0) {
        if ((rc = lf_history_use_measured_velocity(h, err)) != LF_OK)
            goto fail;
        if (df->smooth) {
            rc = lf_error_set(err, LF_EUSAGE, "--smooth applies to a differenced stroke; "
                                              "it cannot be combined with --velocity measured");
            goto fail;
        }
    } else if (df->velocity && strcmp(df->velocity, "difference") != 0) {
        rc = lf_error_set(err, LF_EUSAGE, "--velocity '%s': expected 'difference' or 'measured'",
                          df->velocity);
        goto fail;
    }
    if (df->smooth) {
        double w;
        if (strcmp(df->smooth, "auto") == 0) {
            lf_stroke_quality q;
            if ((rc = lf_history_stroke_quality(h, &q, err)) != LF_OK)
                goto fail;
            w = q.width;
            if (!df->quiet)
                fprintf(stderr,
                        "lugrefit: --smooth auto: stroke step %.3g m, noise %.3g m, dt %.3g s "
                        "-> width %.3g s\n",
                        q.quantum, q.noise, q.dt, w);
        } else {
            char *end;
            w = strtod(df->smooth, &end);
            if (*end || !(w >= 0.0) || !isfinite(w)) {
                rc = lf_error_set(err, LF_EUSAGE,
                                  "--smooth '%s': expected a width in seconds or 'auto'", df->smooth);
                goto fail;
            }
        }
        if ((rc = lf_history_smooth(h, w, err)) != LF_OK)
            goto fail;
    }
    if (df->max_stroke) {
        double L;
        int has_unit;
        if (lf_quantity_parse(df->max_stroke, LF_DIM_LENGTH, &L, &has_unit) != 0) {
            rc = lf_error_set(err, LF_EUSAGE, "--max-stroke '%s': expected a length such as 0.2in",
                              df->max_stroke);
            goto fail;
        }
        if ((rc = lf_history_max_stroke(h, L, err)) != LF_OK)
            goto fail;
    }
    if (df->between) {
        lf_between b;
        if ((rc = lf_between_parse(df->between, &b, err)) != LF_OK ||
            (rc = lf_history_set_between(h, b, err)) != LF_OK)
            goto fail;
    }
    if (!df->quiet && h->columns[0])
        fprintf(stderr, "lugrefit: %s: %zu samples; %s\n", path, h->n, h->columns);
    free(units_store);
    *out = h;
    return LF_OK;
fail:
    free(units_store);
    lf_history_free(h);
    return rc;
}

int tool_stderr_is_tty(void) { return isatty(STDERR_FILENO); }


void tool_progress_init(tool_progress *p, const char *label)
{
    p->start = lf_clock_seconds();
    p->enabled = tool_stderr_is_tty();
    p->drawn = 0;
    p->label = label;
}

int tool_progress_cb(void *ctx, size_t done, size_t total)
{
    tool_progress *p = ctx;
    double el;
    int width = 30, k;
    if (!p || !p->enabled || !total)
        return 0;
    el = lf_clock_seconds() - p->start;
    if (el < 1.0)
        return 0;
    k = (int)((double)width * (double)done / (double)total);
    fprintf(stderr, "\r%s [", p->label ? p->label : "working");
    for (int j = 0; j < width; j++)
        fputc(j < k ? '#' : '.', stderr);
    fprintf(stderr, "] %3.0f%%  %.1f s", 100.0 * (double)done / (double)total, el);
    if (done > 0 && done < total)
        fprintf(stderr, ", ~%.0f s left", el * (double)(total - done) / (double)done);
    fputs("   ", stderr);
    fflush(stderr);
    p->drawn = 1;
    return 0;
}

void tool_progress_end(tool_progress *p)
{
    if (p && p->drawn) {
        fputc('\n', stderr);
        p->drawn = 0;
    }
}

/* The tools' one registry (tools may keep process state; the library not). */
static lf_registry *the_registry;

lf_registry *tool_registry(void) { return the_registry; }

int tool_registry_init(int *argc, char **argv)
{
    lf_error err = {0};
    int i, j = 1, help = 0;
    the_registry = lf_registry_alloc(&err);
    if (!the_registry)
        return tool_fail(&err);
    /* --help only prints: no plugin (native code) is loaded for it */
    for (i = 1; i < *argc; i++)
        if (tool_is_help(argv[i]))
            help = 1;
    for (i = 1; i < *argc; i++) {
        const char *path = NULL;
        if (strcmp(argv[i], "--plugin") == 0) {
            if (i + 1 >= *argc) {
                fprintf(stderr, "lugrefit: --plugin needs a file (a shared object, FILE.so)\n");
                return LF_EUSAGE;
            }
            path = argv[++i];
        } else if (strncmp(argv[i], "--plugin=", 9) == 0) {
            path = argv[i] + 9;
        }
        if (path) {
            (void)lf_atomic_protect(path, NULL);
            if (!help && lf_registry_load_plugin(the_registry, path, &err) != LF_OK)
                return tool_fail(&err);
            continue;
        }
        argv[j++] = argv[i];
    }
    argv[j] = NULL;
    *argc = j;
    return LF_OK;
}

void tool_registry_free(void)
{
    lf_registry_free(the_registry);
    the_registry = NULL;
}

lf_model *tool_model_alloc(const char *spec, lf_error *err)
{
    return lf_model_alloc_with(the_registry, spec, err);
}

lf_paramset *tool_params_read(const char *path, lf_error *err)
{
    (void)lf_atomic_protect(path, NULL); /* an input: no output may replace it */
    return lf_paramset_read_with(the_registry, path, err);
}

lf_paramset *tool_params_for_model(const char *path, const char *model, int quiet,
                                   lf_error *err)
{
    lf_paramset *ps = tool_params_read(path, err), *conv;
    lf_model *m;
    size_t missing = 0;
    if (!ps || !model)
        return ps;
    if (!(m = tool_model_alloc(model, err))) {
        lf_paramset_free(ps);
        return NULL;
    }
    conv = lf_paramset_convert(ps, m, &missing, err);
    if (conv && missing && !quiet)
        fprintf(stderr, "lugrefit: %s has no values for %zu parameter%s of %s; they start at "
                        "their null values (the effect is off)\n",
                path, missing, missing == 1 ? "" : "s", m->name);
    lf_model_free(m);
    lf_paramset_free(ps);
    return conv;
}

int tool_same_file(const char *a, const char *b)
{
    struct stat sa, sb;
    if (!a || !b || stat(a, &sa) != 0 || stat(b, &sb) != 0)
        return 0;
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
}

lf_device *tool_device_read(const char *path, lf_error *err)
{
    (void)lf_atomic_protect(path, NULL); /* an input: no output may replace it */
    return lf_device_read(path, the_registry, err);
}

lf_ground *tool_ground_read(const char *path, lf_error *err)
{
    (void)lf_atomic_protect(path, NULL);
    return lf_ground_read(path, err);
}

lf_structure *tool_structure_read(const char *path, lf_error *err)
{
    (void)lf_atomic_protect(path, NULL);
    return lf_structure_read(path, err);
}

int tool_output_check(const char *path)
{
    lf_error err = {0};
    if (!path || lf_atomic_check(path, &err) == LF_OK)
        return LF_OK;
    return tool_fail(&err);
}

const char *tool_esc(const char *s)
{
    static char buf[4][4 * 4096 + 8];
    static unsigned k;
    char *b = buf[k++ % 4];
    return lf_text_escape(b, sizeof buf[0], s);
}

#ifndef LUGREFIT_SRC_DATADIR
#define LUGREFIT_SRC_DATADIR ""
#endif
#ifndef LUGREFIT_INSTALL_DATADIR
#define LUGREFIT_INSTALL_DATADIR ""
#endif

const char *tool_shipped_fit(const char *file, char *buf, size_t cap)
{
    const char *dirs[2] = {LUGREFIT_SRC_DATADIR, LUGREFIT_INSTALL_DATADIR};
    int k;
    snprintf(buf, cap, "fits/%s", file);
    if (access(buf, R_OK) == 0)
        return buf;
    for (k = 0; k < 2; k++) {
        if (!*dirs[k])
            continue;
        snprintf(buf, cap, "%s/../fits/%s", dirs[k], file);
        if (access(buf, R_OK) == 0)
            return buf;
    }
    snprintf(buf, cap, "fits/%s", file);
    return buf;
}

int tool_mkdir_p(const char *path)
{
    char buf[4096];
    size_t i, n = strlen(path);
    if (n >= sizeof buf) {
        errno = ENAMETOOLONG;
        return -1;
    }
    memcpy(buf, path, n + 1);
    for (i = 1; i <= n; i++) {
        if (buf[i] == '/' || buf[i] == '\0') {
            char c = buf[i];
            buf[i] = '\0';
            if (mkdir(buf, 0777) != 0 && errno != EEXIST)
                return -1;
            buf[i] = c;
        }
    }
    return 0;
}
