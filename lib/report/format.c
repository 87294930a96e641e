/* lugrefit — report helpers: scales, number formatting, labels. */
#include "report/priv.h"

#include <errno.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

int lf_report_scale_parse(const char *text, lf_report_scale *scale, lf_error *err)
{
    if (!text || !scale)
        return lf_error_set(err, LF_EUSAGE, "lf_report_scale_parse: NULL argument");
    if (strcmp(text, "auto") == 0)
        *scale = LF_REPORT_SCALE_AUTO;
    else if (strcmp(text, "log") == 0)
        *scale = LF_REPORT_SCALE_LOG;
    else if (strcmp(text, "linear") == 0 || strcmp(text, "lin") == 0)
        *scale = LF_REPORT_SCALE_LINEAR;
    else
        return lf_error_set(err, LF_EUSAGE,
                            "scale '%s': expected 'auto', 'log' or 'linear'", text);
    return LF_OK;
}

void rp_scale_choose(const double *v, size_t n, lf_report_scale want, rp_scale *s)
{
    size_t k;
    double lo = INFINITY, hi = -INFINITY, minpos = INFINITY;
    memset(s, 0, sizeof *s);
    for (k = 0; k < n; k++) {
        double x = v[k];
        if (!isfinite(x))
            continue;
        if (x < lo)
            lo = x;
        if (x > hi)
            hi = x;
        if (x > 0.0 && x < minpos)
            minpos = x;
    }
    if (!(lo <= hi)) {
        s->valid = 0;
        s->lo = s->hi = s->a = s->b = 0.0;
        s->floor = 1.0;
        return;
    }
    s->valid = 1;
    s->lo = lo;
    s->hi = hi;
    /* A log scale needs non-negative values and something positive. */
    s->log = 0;
    if (lo >= 0.0 && isfinite(minpos)) {
        if (want == LF_REPORT_SCALE_LOG)
            s->log = 1;
        else if (want == LF_REPORT_SCALE_AUTO)
            s->log = hi / minpos > 100.0;
    }
    if (s->log) {
        /* At most RP_LOG_DECADES decades: a noise-free fit (SSR ~ 1e-25 at
         * the truth) would otherwise squeeze the whole surface into the
         * top shade. */
        s->floor = minpos > hi * RP_LOG_FLOOR ? minpos : hi * RP_LOG_FLOOR;
        if (hi == minpos) /* one positive value: give the range a decade */
            s->floor = minpos / 10.0;
        s->a = log10(s->floor);
        s->b = log10(hi);
    } else {
        s->floor = 0.0;
        s->a = lo;
        s->b = hi;
    }
}

double rp_scale_t(const rp_scale *s, double v)
{
    if (isnan(v))
        return NAN;
    if (s->log)
        return log10(v > s->floor ? v : s->floor);
    return v;
}

double rp_scale_level(const rp_scale *s, double v)
{
    double t, u;
    if (isnan(v) || !s->valid)
        return NAN;
    if (s->b <= s->a)
        return 0.0;
    t = rp_scale_t(s, v);
    u = (t - s->a) / (s->b - s->a);
    return u < 0.0 ? 0.0 : (u > 1.0 ? 1.0 : u);
}

double rp_scale_value(const rp_scale *s, double u)
{
    double t = s->a + u * (s->b - s->a);
    return s->log ? pow(10.0, t) : t;
}

void rp_num_exact(char *buf, size_t size, double v)
{
    int prec;
    if (isnan(v)) {
        snprintf(buf, size, "nan");
        return;
    }
    if (isinf(v)) {
        snprintf(buf, size, v > 0 ? "inf" : "-inf");
        return;
    }
    /* the fewest digits from 6 to 17 that read back as v: round trips are
     * monotone in the digits (more correctly rounded digits are closer), so
     * bisect (four or five tries rather than up to twelve: the CSV of a
     * million-point grid is written in seconds) */
    {
        int lo = 6, hi = 17;
        while (lo < hi) {
            prec = (lo + hi) / 2;
            snprintf(buf, size, "%.*g", prec, v);
            if (strtod(buf, NULL) == v)
                hi = prec;
            else
                lo = prec + 1;
        }
        snprintf(buf, size, "%.*g", lo, v);
    }
}

void rp_num_short(char *buf, size_t size, double v)
{
    double a = fabs(v);
    if (v == 0.0)
        snprintf(buf, size, "0");
    else if (!isfinite(v))
        snprintf(buf, size, "%g", v);
    else if (a >= 1e3 && a < 1e6)
        snprintf(buf, size, "%.0f", v);
    else
        snprintf(buf, size, "%.3g", v);
}

const char *rp_axis_unit(const lf_scan_result *r, size_t k)
{
    if (!r || k >= r->ndim || r->index[k] < 0 || !r->model)
        return "";
    return r->model->param[r->index[k]].unit;
}

void rp_axis_label(const lf_scan_result *r, size_t k, char *buf, size_t size)
{
    const char *u = rp_axis_unit(r, k);
    if (u[0])
        snprintf(buf, size, "%s [%s]", r->axis[k].name, u);
    else
        snprintf(buf, size, "%s", r->axis[k].name);
}

int rp_stream_check(FILE *fp, lf_error *err)
{
    errno = 0;
    if (fflush(fp) != 0 || ferror(fp))
        return lf_error_set(err, LF_ECANTCREAT, "cannot write the output: %s",
                            errno ? strerror(errno) : "write error");
    return LF_OK;
}

int rp_result_check(const lf_scan_result *r, const char *fn, lf_error *err)
{
    size_t k;
    if (!r || !r->model || !r->ssr || r->ndim < 1 || r->ndim > LF_SCAN_MAX_AXES)
        return lf_error_set(err, LF_EINTERNAL, "%s: NULL or incomplete scan result", fn);
    for (k = 0; k < r->ndim; k++)
        if (!r->values[k])
            return lf_error_set(err, LF_EINTERNAL, "%s: NULL or incomplete scan result", fn);
    return LF_OK;
}
