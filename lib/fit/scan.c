/* lugrefit — residual surfaces (SSR over a 1-D or 2-D parameter grid). */
#include "lugrefit/scan.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lugrefit/replay.h"

#define SCAN_DEFAULT_CHUNK 256

/* ---------------------------------------------------------------- axes */

static void param_list(const lf_model *m, char *buf, size_t size)
{
    size_t i, used = 0;
    buf[0] = '\0';
    for (i = 0; i < m->np && used + 1 < size; i++) {
        int k = snprintf(buf + used, size - used, "%s%s", i ? ", " : "", m->param[i].name);
        if (k < 0)
            break;
        used += (size_t)k;
    }
}

static int axis_check_named(const lf_scan_axis *a, const lf_model *m, const char *text,
                            lf_error *err)
{
    const lf_param_info *pi;
    int idx;
    char list[512];

    if (!a->name[0])
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': the parameter name is missing", text);
    idx = lf_model_index(m, a->name);
    if (idx < 0) {
        param_list(m, list, sizeof list);
        return lf_error_set(err, LF_EUSAGE,
                            "--vary '%s': the model '%s' has no parameter '%s' (it has %s)",
                            text, m->name, a->name, list);
    }
    pi = &m->param[idx];
    if (!isfinite(a->lo) || !isfinite(a->hi))
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': LO and HI must be finite numbers",
                            text);
    if (!(a->lo < a->hi))
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': LO (%g) must be less than HI (%g)",
                            text, a->lo, a->hi);
    if (a->n < 2 || a->n > LF_SCAN_MAX_POINTS)
        return lf_error_set(err, LF_EUSAGE,
                            "--vary '%s': N (%zu) must be between 2 and %d grid points", text,
                            a->n, LF_SCAN_MAX_POINTS);
    if (a->log && !(a->lo > 0.0))
        return lf_error_set(err, LF_EUSAGE,
                            "--vary '%s': a log-spaced axis needs LO > 0 (got %g)", text, a->lo);
    if (pi->positive && !(a->lo > 0.0))
        return lf_error_set(err, LF_EUSAGE,
                            "--vary '%s': %s must be positive, so LO must be > 0 %s (got %g)",
                            text, pi->name, pi->unit, a->lo);
    if (a->lo < pi->lo || a->hi > pi->hi)
        return lf_error_set(err, LF_EUSAGE,
                            "--vary '%s': %s must stay within [%g, %g] %s", text, pi->name,
                            pi->lo, pi->hi, pi->unit);
    return LF_OK;
}

int lf_scan_axis_check(const lf_scan_axis *axis, const lf_model *m, lf_error *err)
{
    char text[160];
    if (!axis || !m)
        return lf_error_set(err, LF_EUSAGE, "lf_scan_axis_check: NULL argument");
    snprintf(text, sizeof text, "%.31s=%g:%g:%zu%s", axis->name, axis->lo, axis->hi, axis->n,
             axis->log ? ":log" : "");
    return axis_check_named(axis, m, text, err);
}

/* Parses a number filling the whole field [s, e). */
static int parse_number(const char *s, const char *e, double *out)
{
    char buf[64];
    char *end;
    size_t len = (size_t)(e - s);
    while (len && isspace((unsigned char)*s)) {
        s++;
        len--;
    }
    while (len && isspace((unsigned char)s[len - 1]))
        len--;
    if (len == 0 || len >= sizeof buf)
        return -1;
    memcpy(buf, s, len);
    buf[len] = '\0';
    errno = 0;
    *out = strtod(buf, &end);
    if (*end || errno == ERANGE)
        return -1;
    return 0;
}

int lf_scan_axis_parse(const char *text, const lf_model *m, lf_scan_axis *axis, lf_error *err)
{
    lf_scan_axis a;
    const char *eq, *f[4], *fe[4];
    const char *p;
    size_t nf = 0, nlen;
    double nval;
    static const char form[] = "expected NAME=LO:HI:N[:log], e.g. Fs=4e4:8e4:41 or "
                               "vs=1e-4:1e-1:31:log";

    if (!text || !m || !axis)
        return lf_error_set(err, LF_EUSAGE, "lf_scan_axis_parse: NULL argument");
    memset(&a, 0, sizeof a);
    eq = strchr(text, '=');
    if (!eq)
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': %s", text, form);
    nlen = (size_t)(eq - text);
    if (nlen == 0)
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': the parameter name is missing (%s)",
                            text, form);
    if (nlen >= sizeof a.name)
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': the parameter name is too long", text);
    memcpy(a.name, text, nlen);
    a.name[nlen] = '\0';

    p = eq + 1;
    for (;;) {
        const char *c = strchr(p, ':');
        if (nf == 4)
            return lf_error_set(err, LF_EUSAGE, "--vary '%s': too many ':' fields (%s)", text,
                                form);
        f[nf] = p;
        fe[nf] = c ? c : p + strlen(p);
        nf++;
        if (!c)
            break;
        p = c + 1;
    }
    if (nf < 3)
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': %s", text, form);
    if (parse_number(f[0], fe[0], &a.lo) != 0)
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': LO '%.*s' is not a number", text,
                            (int)(fe[0] - f[0]), f[0]);
    if (parse_number(f[1], fe[1], &a.hi) != 0)
        return lf_error_set(err, LF_EUSAGE, "--vary '%s': HI '%.*s' is not a number", text,
                            (int)(fe[1] - f[1]), f[1]);
    if (parse_number(f[2], fe[2], &nval) != 0 || nval != floor(nval))
        return lf_error_set(err, LF_EUSAGE,
                            "--vary '%s': N '%.*s' is not a whole number of grid points", text,
                            (int)(fe[2] - f[2]), f[2]);
    if (nval < 2.0 || nval > (double)LF_SCAN_MAX_POINTS)
        return lf_error_set(err, LF_EUSAGE,
                            "--vary '%s': N (%.0f) must be between 2 and %d grid points", text,
                            nval, LF_SCAN_MAX_POINTS);
    a.n = (size_t)nval;
    if (nf == 4) {
        size_t sl = (size_t)(fe[3] - f[3]);
        if (sl == 3 && strncmp(f[3], "log", 3) == 0)
            a.log = 1;
        else if (sl == 3 && strncmp(f[3], "lin", 3) == 0)
            a.log = 0;
        else
            return lf_error_set(err, LF_EUSAGE,
                                "--vary '%s': unknown spacing '%.*s' (expected 'log', or "
                                "nothing for linear)",
                                text, (int)sl, f[3]);
    }
    {
        int rc = axis_check_named(&a, m, text, err);
        if (rc != LF_OK)
            return rc;
    }
    *axis = a;
    return LF_OK;
}

double lf_scan_axis_value(const lf_scan_axis *a, size_t k)
{
    double u;
    if (!a || k >= a->n || a->n < 2)
        return NAN;
    if (k == 0)
        return a->lo;
    if (k == a->n - 1)
        return a->hi;
    u = (double)k / (double)(a->n - 1);
    if (a->log)
        return exp(log(a->lo) + u * (log(a->hi) - log(a->lo)));
    return a->lo + u * (a->hi - a->lo);
}

/* -------------------------------------------------------------- minima */

static int minimum_cmp(const void *pa, const void *pb)
{
    const lf_scan_minimum *a = pa, *b = pb;
    if (a->ssr < b->ssr)
        return -1;
    if (a->ssr > b->ssr)
        return 1;
    if (a->i != b->i)
        return a->i < b->i ? -1 : 1;
    if (a->j != b->j)
        return a->j < b->j ? -1 : 1;
    return 0;
}

int lf_scan_minima_find(const double *ssr, size_t n0, size_t n1, lf_scan_minimum **minima,
                        size_t *count, lf_error *err)
{
    size_t ncell, c, nmin = 0, cap = 0;
    unsigned char *seen = NULL;
    size_t *queue = NULL;
    lf_scan_minimum *list = NULL;
    const int two_d = n1 > 1;
    int rc = LF_OK;

    if (!minima || !count)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: NULL argument");
    *minima = NULL;
    *count = 0;
    if (n1 == 0)
        n1 = 1;
    if (!ssr || n0 == 0)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: empty grid");
    if (n0 > (size_t)-1 / n1)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: grid too large");
    ncell = n0 * n1;
    seen = calloc(ncell, 1);
    queue = malloc(ncell * sizeof *queue);
    if (!seen || !queue)
        goto oom;

    for (c = 0; c < ncell; c++) {
        size_t head = 0, tail = 0, k, best = 0;
        double v = ssr[c], si = 0.0, sj = 0.0, bestd = INFINITY;
        int is_min = 1, edge = 0;
        if (seen[c] || isnan(v))
            continue;
        seen[c] = 1;
        queue[tail++] = c;
        /* Flood the plateau of cells exactly equal to v (8-neighbourhood). */
        while (head < tail) {
            size_t q = queue[head++];
            size_t i = q / n1, j = q % n1;
            int di, dj;
            if (i == 0 || i == n0 - 1 || (two_d && (j == 0 || j == n1 - 1)))
                edge = 1;
            for (di = -1; di <= 1; di++) {
                for (dj = -1; dj <= 1; dj++) {
                    size_t ni, nj, nb;
                    if (di == 0 && dj == 0)
                        continue;
                    if ((di < 0 && i == 0) || (di > 0 && i + 1 >= n0))
                        continue;
                    if ((dj < 0 && j == 0) || (dj > 0 && j + 1 >= n1))
                        continue;
                    ni = di < 0 ? i - 1 : (di > 0 ? i + 1 : i);
                    nj = dj < 0 ? j - 1 : (dj > 0 ? j + 1 : j);
                    nb = ni * n1 + nj;
                    if (isnan(ssr[nb]))
                        continue;
                    if (ssr[nb] < v)
                        is_min = 0;
                    else if (ssr[nb] == v && !seen[nb]) {
                        seen[nb] = 1;
                        queue[tail++] = nb;
                    }
                }
            }
        }
        if (!is_min)
            continue;
        /* The plateau cell nearest to its centroid represents it. */
        for (k = 0; k < tail; k++) {
            si += (double)(queue[k] / n1);
            sj += (double)(queue[k] % n1);
        }
        si /= (double)tail;
        sj /= (double)tail;
        for (k = 0; k < tail; k++) {
            double di = (double)(queue[k] / n1) - si, dj = (double)(queue[k] % n1) - sj;
            double d = di * di + dj * dj;
            if (d < bestd || (d == bestd && queue[k] < best)) {
                bestd = d;
                best = queue[k];
            }
        }
        if (nmin == cap) {
            size_t ncap = cap ? 2 * cap : 16;
            lf_scan_minimum *tmp = realloc(list, ncap * sizeof *tmp);
            if (!tmp)
                goto oom;
            list = tmp;
            cap = ncap;
        }
        list[nmin].i = best / n1;
        list[nmin].j = best % n1;
        list[nmin].value[0] = NAN;
        list[nmin].value[1] = NAN;
        list[nmin].ssr = v;
        list[nmin].on_edge = edge;
        list[nmin].cells = tail;
        nmin++;
    }
    if (nmin > 1)
        qsort(list, nmin, sizeof *list, minimum_cmp);
    if (nmin == 0) {
        free(list);
        list = NULL;
    }
    *minima = list;
    *count = nmin;
    list = NULL;
    goto done;
oom:
    rc = lf_error_set(err, LF_EINTERNAL, "out of memory while looking for local minima");
done:
    free(list);
    free(seen);
    free(queue);
    return rc;
}

/* -------------------------------------------------------------- result */

lf_scan_result *lf_scan_result_alloc(const lf_model *m, const double *base,
                                     const lf_scan_axis *axes, size_t naxes, lf_error *err)
{
    lf_scan_result *r = NULL;
    size_t k, ncell;

    if (!m || !base || !axes) {
        lf_error_set(err, LF_EINTERNAL, "lf_scan_result_alloc: NULL argument");
        return NULL;
    }
    if (naxes < 1 || naxes > LF_SCAN_MAX_AXES) {
        lf_error_set(err, LF_EUSAGE, "a scan needs one or two --vary axes (got %zu)", naxes);
        return NULL;
    }
    for (k = 0; k < naxes; k++)
        if (lf_scan_axis_check(&axes[k], m, err) != LF_OK)
            return NULL;
    if (naxes == 2 && strcmp(axes[0].name, axes[1].name) == 0) {
        lf_error_set(err, LF_EUSAGE, "--vary: %s is varied twice; the two axes must name "
                                     "different parameters",
                     axes[0].name);
        return NULL;
    }
    r = calloc(1, sizeof *r);
    if (!r)
        goto oom;
    r->model = lf_model_copy(m, err);
    if (!r->model)
        goto fail;
    r->base = malloc(m->np * sizeof *r->base);
    if (!r->base)
        goto oom;
    memcpy(r->base, base, m->np * sizeof *r->base);
    r->ndim = naxes;
    r->index[0] = r->index[1] = -1;
    for (k = 0; k < naxes; k++) {
        size_t q;
        r->axis[k] = axes[k];
        r->index[k] = lf_model_index(m, axes[k].name);
        r->values[k] = malloc(axes[k].n * sizeof *r->values[k]);
        if (!r->values[k])
            goto oom;
        for (q = 0; q < axes[k].n; q++)
            r->values[k][q] = lf_scan_axis_value(&axes[k], q);
    }
    r->n0 = axes[0].n;
    r->n1 = naxes == 2 ? axes[1].n : 1;
    ncell = r->n0 * r->n1;
    r->ssr = malloc(ncell * sizeof *r->ssr);
    if (!r->ssr)
        goto oom;
    for (k = 0; k < ncell; k++)
        r->ssr[k] = NAN;
    return r;
oom:
    lf_error_set(err, LF_EINTERNAL, "out of memory while setting up the scan");
fail:
    lf_scan_result_free(r);
    return NULL;
}

void lf_scan_result_free(lf_scan_result *r)
{
    if (!r)
        return;
    lf_model_free(r->model);
    free(r->base);
    free(r->values[0]);
    free(r->values[1]);
    free(r->ssr);
    free(r->minima);
    free(r);
}

int lf_scan_result_minima(lf_scan_result *r, lf_error *err)
{
    lf_scan_minimum *list = NULL;
    size_t n = 0, k;
    int rc;
    if (!r || !r->ssr)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_result_minima: NULL result");
    rc = lf_scan_minima_find(r->ssr, r->n0, r->n1, &list, &n, err);
    if (rc != LF_OK)
        return rc;
    for (k = 0; k < n; k++) {
        list[k].value[0] = r->values[0][list[k].i];
        list[k].value[1] = r->ndim == 2 ? r->values[1][list[k].j] : NAN;
    }
    free(r->minima);
    r->minima = list;
    r->n_minima = n;
    return LF_OK;
}

int lf_scan_result_point(const lf_scan_result *r, size_t i, size_t j, double *p, lf_error *err)
{
    if (!r || !p)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_result_point: NULL argument");
    if (r->ndim < 2)
        j = 0;
    if (i >= r->n0 || j >= r->n1)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_result_point: (%zu, %zu) is outside "
                                               "the %zu x %zu grid",
                            i, j, r->n0, r->n1);
    memcpy(p, r->base, r->model->np * sizeof *p);
    p[r->index[0]] = r->values[0][i];
    if (r->ndim == 2)
        p[r->index[1]] = r->values[1][j];
    return LF_OK;
}

void lf_scan_default_options(lf_scan_options *opt)
{
    if (!opt)
        return;
    opt->chunk = 0;
    opt->progress = NULL;
    opt->progress_ctx = NULL;
}


int lf_scan_evaluate(lf_scan_result *r, const lf_history *h, const lf_scan_options *opt,
                     lf_error *err)
{
    lf_scan_options o;
    size_t ncell, chunk, start, k, np, nvalid = 0;
    double *P = NULL;
    double t0;
    int rc = LF_OK;

    if (!r || !h)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_evaluate: NULL argument");
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force, so there is "
                                           "no residual to scan");
    if (h->n < 2)
        return lf_error_set(err, LF_EDATA, "the history has fewer than 2 samples");
    if (opt)
        o = *opt;
    else
        lf_scan_default_options(&o);
    t0 = lf_clock_seconds();
    np = r->model->np;
    ncell = r->n0 * r->n1;
    chunk = o.chunk ? o.chunk : SCAN_DEFAULT_CHUNK;
    if (chunk > ncell)
        chunk = ncell;
    P = malloc(chunk * np * sizeof *P);
    if (!P)
        return lf_error_set(err, LF_EINTERNAL, "out of memory while scanning");
    r->evaluated = 0;
    for (k = 0; k < ncell; k++)
        r->ssr[k] = NAN;
    if (o.progress && o.progress(o.progress_ctx, 0, ncell) != 0) {
        rc = lf_error_set(err, LF_EINTERNAL, "the scan was cancelled before it started");
        goto done;
    }
    for (start = 0; start < ncell; start += chunk) {
        size_t cnt = ncell - start < chunk ? ncell - start : chunk;
        for (k = 0; k < cnt; k++) {
            size_t cell = start + k;
            (void)lf_scan_result_point(r, cell / r->n1, cell % r->n1, P + k * np, NULL);
        }
        if ((rc = lf_replay_ssr_batch(r->model, P, cnt, h, r->ssr + start, err)) != LF_OK)
            goto done;
        if (o.progress && o.progress(o.progress_ctx, start + cnt, ncell) != 0) {
            rc = lf_error_set(err, LF_EINTERNAL,
                              "the scan was cancelled after %zu of %zu grid points",
                              start + cnt, ncell);
            goto done;
        }
    }
    for (k = 0; k < ncell; k++)
        if (!isnan(r->ssr[k]))
            nvalid++;
    if (nvalid == 0) {
        /* Say why: the model's own check of the first grid point. */
        lf_error e;
        lf_error_clear(&e);
        (void)lf_scan_result_point(r, 0, 0, P, NULL);
        if (lf_model_check(r->model, P, &e) != LF_OK)
            rc = lf_error_set(err, LF_EDATA, "no grid point is a valid parameter set: %s",
                              e.msg);
        else
            rc = lf_error_set(err, LF_EINTERNAL,
                              "the sum of squared residuals is not finite anywhere on the grid");
        goto done;
    }
    r->n_samples = lf_history_count(h);
    if ((rc = lf_scan_result_minima(r, err)) != LF_OK)
        goto done;
    r->seconds = lf_clock_seconds() - t0;
    r->evaluated = 1;
done:
    free(P);
    return rc;
}

int lf_scan_run(const lf_model *m, const double *base, const lf_history *h,
                const lf_scan_axis *axes, size_t naxes, const lf_scan_options *opt,
                lf_scan_result **out, lf_error *err)
{
    lf_scan_result *r;
    lf_error local;
    int rc;
    if (!err)
        err = &local;
    lf_error_clear(err);
    if (!out)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_run: NULL argument");
    *out = NULL;
    r = lf_scan_result_alloc(m, base, axes, naxes, err);
    if (!r)
        return err->status ? err->status : LF_EINTERNAL;
    rc = lf_scan_evaluate(r, h, opt, err);
    if (rc != LF_OK) {
        lf_scan_result_free(r);
        return rc;
    }
    *out = r;
    return LF_OK;
}
