/* lugrefit — residual surfaces (SSR over a 1-D to 5-D parameter grid). */
#include "lugrefit/scan.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "lugrefit/replay.h"
#include "lugrefit/threads.h"

#define SCAN_DEFAULT_CHUNK 8192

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
    if (a->cell != b->cell)
        return a->cell < b->cell ? -1 : 1;
    return 0;
}

/* the row-major strides of a shape */
static void strides_of(size_t ndim, const size_t *shape, size_t *stride)
{
    size_t k = ndim, s = 1;
    while (k-- > 0) {
        stride[k] = s;
        s *= shape[k];
    }
}

static void index_of(size_t ndim, const size_t *shape, size_t cell, size_t *idx)
{
    size_t k = ndim;
    while (k-- > 0) {
        idx[k] = cell % shape[k];
        cell /= shape[k];
    }
}

/* Some neighbour along an axis is smaller (then c is no minimum). */
static int axis_smaller(const double *ssr, size_t ndim, const size_t *shape,
                        const size_t *stride, const size_t *idx, size_t c, double v)
{
    size_t k;
    for (k = 0; k < ndim; k++) {
        if (idx[k] > 0 && ssr[c - stride[k]] < v)
            return 1;
        if (idx[k] + 1 < shape[k] && ssr[c + stride[k]] < v)
            return 1;
    }
    return 0;
}

int lf_scan_minima_find_nd(const double *ssr, size_t ndim, const size_t *shape,
                           lf_scan_minimum **minima, size_t *count, lf_error *err)
{
    size_t ncell = 1, c, nmin = 0, cap = 0, k, nnb = 1;
    size_t stride[LF_SCAN_MAX_AXES], idx[LF_SCAN_MAX_AXES], qi[LF_SCAN_MAX_AXES];
    unsigned char *seen = NULL;
    size_t *queue = NULL;
    lf_scan_minimum *list = NULL;
    int rc = LF_OK;

    if (!minima || !count)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: NULL argument");
    *minima = NULL;
    *count = 0;
    if (!ssr || !shape || ndim < 1 || ndim > LF_SCAN_MAX_AXES)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: empty grid");
    for (k = 0; k < ndim; k++) {
        if (shape[k] == 0)
            return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: empty grid");
        if (ncell > (size_t)-1 / shape[k])
            return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: grid too large");
        ncell *= shape[k];
        nnb *= 3;
    }
    strides_of(ndim, shape, stride);
    seen = calloc(ncell, 1);
    queue = malloc(ncell * sizeof *queue);
    if (!seen || !queue)
        goto oom;

    for (c = 0; c < ncell; c++) {
        size_t head = 0, tail = 0, best = 0, q;
        double v = ssr[c], cen[LF_SCAN_MAX_AXES], bestd = INFINITY;
        int is_min = 1, edge = 0;
        if (seen[c] || isnan(v))
            continue;
        index_of(ndim, shape, c, idx);
        if (axis_smaller(ssr, ndim, shape, stride, idx, c, v))
            continue; /* not a minimum; its plateau, if any, is judged from a cell of it */
        seen[c] = 1;
        queue[tail++] = c;
        /* Flood the plateau of cells exactly equal to v (every neighbour
         * that differs by at most one step along each axis). */
        while (head < tail) {
            size_t qc = queue[head++], o;
            index_of(ndim, shape, qc, qi);
            for (k = 0; k < ndim; k++)
                if (qi[k] == 0 || qi[k] + 1 == shape[k])
                    edge = 1;
            for (o = 0; o < nnb; o++) {
                size_t oo = o, nb = qc;
                int ok = 1, zero = 1;
                for (k = 0; k < ndim && ok; k++) {
                    int d = (int)(oo % 3) - 1;
                    oo /= 3;
                    if (d)
                        zero = 0;
                    if ((d < 0 && qi[k] == 0) || (d > 0 && qi[k] + 1 >= shape[k]))
                        ok = 0;
                    else if (d < 0)
                        nb -= stride[k];
                    else if (d > 0)
                        nb += stride[k];
                }
                if (!ok || zero || isnan(ssr[nb]))
                    continue;
                if (ssr[nb] < v)
                    is_min = 0;
                else if (ssr[nb] == v && !seen[nb]) {
                    seen[nb] = 1;
                    queue[tail++] = nb;
                }
            }
        }
        if (!is_min)
            continue;
        /* The plateau cell nearest to its centroid represents it. */
        for (k = 0; k < ndim; k++)
            cen[k] = 0.0;
        for (q = 0; q < tail; q++) {
            index_of(ndim, shape, queue[q], qi);
            for (k = 0; k < ndim; k++)
                cen[k] += (double)qi[k];
        }
        for (k = 0; k < ndim; k++)
            cen[k] /= (double)tail;
        for (q = 0; q < tail; q++) {
            double d = 0.0;
            index_of(ndim, shape, queue[q], qi);
            for (k = 0; k < ndim; k++)
                d += ((double)qi[k] - cen[k]) * ((double)qi[k] - cen[k]);
            if (d < bestd || (d == bestd && queue[q] < best)) {
                bestd = d;
                best = queue[q];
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
        memset(&list[nmin], 0, sizeof list[nmin]);
        index_of(ndim, shape, best, list[nmin].idx);
        list[nmin].i = list[nmin].idx[0];
        list[nmin].j = ndim > 1 ? list[nmin].idx[1] : 0;
        for (k = 0; k < LF_SCAN_MAX_AXES; k++)
            list[nmin].value[k] = NAN;
        list[nmin].ssr = v;
        list[nmin].on_edge = edge;
        list[nmin].cells = tail;
        list[nmin].cell = best;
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

int lf_scan_minima_find(const double *ssr, size_t n0, size_t n1, lf_scan_minimum **minima,
                        size_t *count, lf_error *err)
{
    size_t shape[2];
    if (!minima || !count)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_minima_find: NULL argument");
    if (n1 == 0)
        n1 = 1;
    shape[0] = n0;
    shape[1] = n1;
    return lf_scan_minima_find_nd(ssr, n1 > 1 ? 2 : 1, shape, minima, count, err);
}

/* -------------------------------------------------------------- result */

/* σ1 and σ2 of a model without effects: the bristle state does not depend
 * on them, so their axes are evaluated innermost (shared trajectories). */
static int linear_axis(const lf_model *m, int index)
{
    return !m->n_effects && (index == LF_P_SIGMA1 || index == LF_P_SIGMA2);
}

lf_scan_result *lf_scan_result_alloc(const lf_model *m, const double *base,
                                     const lf_scan_axis *axes, size_t naxes, lf_error *err)
{
    lf_scan_result *r = NULL;
    size_t k, q, ncell = 1;
    int no = 0;

    if (!m || !base || !axes) {
        lf_error_set(err, LF_EINTERNAL, "lf_scan_result_alloc: NULL argument");
        return NULL;
    }
    if (naxes < 1 || naxes > LF_SCAN_MAX_AXES) {
        lf_error_set(err, LF_EUSAGE, "a scan needs one to %d --vary axes (got %zu)",
                     LF_SCAN_MAX_AXES, naxes);
        return NULL;
    }
    for (k = 0; k < naxes; k++) {
        if (lf_scan_axis_check(&axes[k], m, err) != LF_OK)
            return NULL;
        for (q = 0; q < k; q++)
            if (strcmp(axes[k].name, axes[q].name) == 0) {
                lf_error_set(err, LF_EUSAGE, "--vary: %s is varied twice; the axes must name "
                                             "different parameters",
                             axes[k].name);
                return NULL;
            }
        if (ncell > (size_t)LF_SCAN_MAX_CELLS / axes[k].n) {
            lf_error_set(err, LF_EUSAGE, "--vary: the grid has more than %d points; use fewer "
                                         "points per axis",
                         LF_SCAN_MAX_CELLS);
            return NULL;
        }
        ncell *= axes[k].n;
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
    for (k = 0; k < LF_SCAN_MAX_AXES; k++) {
        r->index[k] = -1;
        r->shape[k] = 1;
    }
    for (k = 0; k < naxes; k++) {
        r->axis[k] = axes[k];
        r->index[k] = lf_model_index(m, axes[k].name);
        r->shape[k] = axes[k].n;
        r->values[k] = malloc(axes[k].n * sizeof *r->values[k]);
        if (!r->values[k])
            goto oom;
        for (q = 0; q < axes[k].n; q++)
            r->values[k][q] = lf_scan_axis_value(&axes[k], q);
    }
    /* evaluation order: the other axes in their order, then σ1 and σ2 */
    for (k = 0; k < naxes; k++)
        if (!linear_axis(m, r->index[k]))
            r->order[no++] = (int)k;
    for (k = 0; k < naxes; k++)
        if (linear_axis(m, r->index[k]))
            r->order[no++] = (int)k;
    r->ncell = ncell;
    r->n0 = axes[0].n;
    r->n1 = ncell / axes[0].n;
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
    size_t k;
    if (!r)
        return;
    lf_model_free(r->model);
    free(r->base);
    for (k = 0; k < LF_SCAN_MAX_AXES; k++)
        free(r->values[k]);
    free(r->ssr);
    free(r->minima);
    free(r->argmin);
    free(r);
}

void lf_scan_cell_index(const lf_scan_result *r, size_t cell, size_t *idx)
{
    index_of(r->ndim, r->shape, cell, idx);
}

int lf_scan_result_minima(lf_scan_result *r, lf_error *err)
{
    lf_scan_minimum *list = NULL;
    size_t n = 0, k, d;
    int rc;
    if (!r || !r->ssr)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_result_minima: NULL result");
    rc = lf_scan_minima_find_nd(r->ssr, r->ndim, r->shape, &list, &n, err);
    if (rc != LF_OK)
        return rc;
    for (k = 0; k < n; k++)
        for (d = 0; d < r->ndim; d++)
            list[k].value[d] = r->values[d][list[k].idx[d]];
    free(r->minima);
    r->minima = list;
    r->n_minima = n;
    return LF_OK;
}

/* the parameter vector of a row-major cell */
static void cell_point(const lf_scan_result *r, size_t cell, double *p)
{
    size_t idx[LF_SCAN_MAX_AXES], k;
    index_of(r->ndim, r->shape, cell, idx);
    memcpy(p, r->base, r->model->np * sizeof *p);
    for (k = 0; k < r->ndim; k++)
        p[r->index[k]] = r->values[k][idx[k]];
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
    cell_point(r, i * r->n1 + j, p);
    return LF_OK;
}

size_t lf_scan_cell_of(const lf_scan_result *r, size_t e)
{
    size_t idx[LF_SCAN_MAX_AXES], k, cell = 0;
    if (!r || e >= r->ncell)
        return (size_t)-1;
    k = r->ndim;
    while (k-- > 0) {
        size_t a = (size_t)r->order[k];
        idx[a] = e % r->shape[a];
        e /= r->shape[a];
    }
    for (k = 0; k < r->ndim; k++)
        cell = cell * r->shape[k] + idx[k];
    return cell;
}

void lf_scan_default_options(lf_scan_options *opt)
{
    if (!opt)
        return;
    opt->chunk = 0;
    opt->progress = NULL;
    opt->progress_ctx = NULL;
    opt->threads = 0;
}

size_t lf_scan_chunk(const lf_scan_result *r, const lf_scan_options *opt)
{
    size_t chunk = opt && opt->chunk ? opt->chunk : SCAN_DEFAULT_CHUNK, block = 1, k;
    if (!r)
        return chunk;
    /* whole blocks of the σ1/σ2 axes (the innermost of the order) */
    for (k = r->ndim; k-- > 0;) {
        int a = r->order[k];
        if (!linear_axis(r->model, r->index[a]))
            break;
        block *= r->shape[a];
    }
    if (block > 1)
        chunk = (chunk + block - 1) / block * block;
    return chunk < r->ncell ? chunk : r->ncell;
}


int lf_scan_evaluate_range(const lf_scan_result *r, const lf_history *h, size_t first,
                           size_t count, const lf_scan_options *opt, double *out,
                           lf_error *err)
{
    lf_replay_options ro;
    size_t np, part, done;
    double *P;
    int rc = LF_OK;
    if (!r || !h || (!out && count))
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_evaluate_range: NULL argument");
    if (first > r->ncell || count > r->ncell - first)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_evaluate_range: [%zu, %zu) is outside "
                                               "the %zu grid points",
                            first, first + count, r->ncell);
    if (!h->f)
        return lf_error_set(err, LF_EDATA, "the history has no measured force, so there is "
                                           "no residual to scan");
    np = r->model->np;
    part = count < SCAN_DEFAULT_CHUNK * 4 ? count : SCAN_DEFAULT_CHUNK * 4;
    lf_replay_default_options(&ro);
    ro.threads = opt ? opt->threads : 0;
    P = malloc((part ? part : 1) * np * sizeof *P);
    if (!P)
        return lf_error_set(err, LF_EINTERNAL, "out of memory while scanning");
    for (done = 0; done < count && rc == LF_OK; done += part) {
        size_t cnt = count - done < part ? count - done : part;
        const int nt = ro.threads > 0 ? ro.threads : lf_threads_max();
        long q;
#pragma omp parallel for schedule(static) num_threads(nt) if (cnt > 4096)
        for (q = 0; q < (long)cnt; q++)
            cell_point(r, lf_scan_cell_of(r, first + done + (size_t)q), P + (size_t)q * np);
        (void)nt;
        rc = lf_replay_ssr_batch_opt(r->model, P, cnt, h, &ro, out + done, err);
    }
    free(P);
    return rc;
}

void lf_scan_result_store(lf_scan_result *r, size_t first, size_t count, const double *vals)
{
    size_t k;
    if (!r || !vals || first > r->ncell)
        return;
    if (count > r->ncell - first)
        count = r->ncell - first;
    for (k = 0; k < count; k++)
        r->ssr[lf_scan_cell_of(r, first + k)] = vals[k];
}

int lf_scan_finish(lf_scan_result *r, const lf_history *h, lf_error *err)
{
    size_t k, nvalid = 0;
    int rc;
    if (!r || !h)
        return lf_error_set(err, LF_EINTERNAL, "lf_scan_finish: NULL argument");
    r->evaluated = 0;
    for (k = 0; k < r->ncell; k++)
        if (!isnan(r->ssr[k]))
            nvalid++;
    if (nvalid == 0) {
        /* Say why: the model's own check of the first grid point. */
        lf_error e;
        double *P = malloc(r->model->np * sizeof *P);
        if (!P)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        lf_error_clear(&e);
        cell_point(r, 0, P);
        if (lf_model_check(r->model, P, &e) != LF_OK)
            rc = lf_error_set(err, LF_EDATA, "no grid point is a valid parameter set: %s",
                              e.msg);
        else
            rc = lf_error_set(err, LF_EINTERNAL,
                              "the sum of squared residuals is not finite anywhere on the grid");
        free(P);
        return rc;
    }
    r->n_samples = lf_history_count(h);
    if ((rc = lf_scan_result_minima(r, err)) != LF_OK)
        return rc;
    r->evaluated = 1;
    return LF_OK;
}

int lf_scan_evaluate(lf_scan_result *r, const lf_history *h, const lf_scan_options *opt,
                     lf_error *err)
{
    lf_scan_options o;
    size_t chunk, start, k;
    double t0, *buf = NULL;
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
    chunk = lf_scan_chunk(r, &o);
    buf = malloc(chunk * sizeof *buf);
    if (!buf)
        return lf_error_set(err, LF_EINTERNAL, "out of memory while scanning");
    r->evaluated = 0;
    for (k = 0; k < r->ncell; k++)
        r->ssr[k] = NAN;
    if (o.progress && o.progress(o.progress_ctx, 0, r->ncell) != 0) {
        rc = lf_error_set(err, LF_EINTERNAL, "the scan was cancelled before it started");
        goto done;
    }
    for (start = 0; start < r->ncell; start += chunk) {
        size_t cnt = r->ncell - start < chunk ? r->ncell - start : chunk;
        if ((rc = lf_scan_evaluate_range(r, h, start, cnt, &o, buf, err)) != LF_OK)
            goto done;
        lf_scan_result_store(r, start, cnt, buf);
        if (o.progress && o.progress(o.progress_ctx, start + cnt, r->ncell) != 0) {
            rc = lf_error_set(err, LF_EINTERNAL,
                              "the scan was cancelled after %zu of %zu grid points",
                              start + cnt, r->ncell);
            goto done;
        }
    }
    if ((rc = lf_scan_finish(r, h, err)) != LF_OK)
        goto done;
    r->seconds = lf_clock_seconds() - t0;
done:
    free(buf);
    return rc;
}

/* ---------------------------------------------------------- projections */

lf_scan_result *lf_scan_project(const lf_scan_result *r, size_t a, int b, lf_error *err)
{
    lf_scan_result *p = NULL;
    size_t idx[LF_SCAN_MAX_AXES], c, k, nout;
    const int two = b >= 0;
    if (!r || !r->ssr) {
        lf_error_set(err, LF_EINTERNAL, "lf_scan_project: NULL result");
        return NULL;
    }
    if (a >= r->ndim || (two && ((size_t)b >= r->ndim || (size_t)b == a))) {
        lf_error_set(err, LF_EUSAGE, "lf_scan_project: no such axes (%zu, %d) in a %zu-D grid",
                     a, b, r->ndim);
        return NULL;
    }
    if (!(p = calloc(1, sizeof *p)))
        goto oom;
    if (!(p->model = lf_model_copy(r->model, err)))
        goto fail;
    if (!(p->base = malloc(r->model->np * sizeof *p->base)))
        goto oom;
    memcpy(p->base, r->base, r->model->np * sizeof *p->base);
    p->ndim = two ? 2 : 1;
    for (k = 0; k < LF_SCAN_MAX_AXES; k++) {
        p->index[k] = -1;
        p->shape[k] = 1;
    }
    for (k = 0; k < p->ndim; k++) {
        size_t src = k == 0 ? a : (size_t)b;
        p->axis[k] = r->axis[src];
        p->index[k] = r->index[src];
        p->shape[k] = r->shape[src];
        p->order[k] = (int)k;
        if (!(p->values[k] = malloc(p->shape[k] * sizeof *p->values[k])))
            goto oom;
        memcpy(p->values[k], r->values[src], p->shape[k] * sizeof *p->values[k]);
    }
    nout = p->shape[0] * p->shape[1];
    p->ncell = nout;
    p->n0 = p->shape[0];
    p->n1 = p->shape[1];
    p->ssr = malloc(nout * sizeof *p->ssr);
    p->argmin = malloc(nout * sizeof *p->argmin);
    if (!p->ssr || !p->argmin)
        goto oom;
    for (k = 0; k < nout; k++) {
        p->ssr[k] = NAN;
        p->argmin[k] = (size_t)-1;
    }
    for (k = 0; k < r->ndim; k++)
        idx[k] = 0;
    for (c = 0; c < r->ncell; c++) {
        double v = r->ssr[c];
        size_t o = two ? idx[a] * p->shape[1] + idx[b] : idx[a];
        if (!isnan(v) && (isnan(p->ssr[o]) || v < p->ssr[o])) {
            p->ssr[o] = v;
            p->argmin[o] = c;
        }
        for (k = r->ndim; k-- > 0;) { /* the next cell's index */
            if (++idx[k] < r->shape[k])
                break;
            idx[k] = 0;
        }
    }
    p->n_samples = r->n_samples;
    p->seconds = r->seconds;
    if (lf_scan_result_minima(p, err) != LF_OK)
        goto fail;
    p->evaluated = 1;
    return p;
oom:
    lf_error_set(err, LF_EINTERNAL, "out of memory while projecting the grid");
fail:
    lf_scan_result_free(p);
    return NULL;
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
