/* lugrefit — the test-history object. */
#include "lugrefit/history.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double *dup_array(const double *src, size_t n)
{
    double *d;
    if (!src)
        return NULL;
    d = malloc(n * sizeof *d);
    if (d)
        memcpy(d, src, n * sizeof *d);
    return d;
}

lf_history *lf_history_alloc(size_t n, int with_force, lf_error *err)
{
    lf_history *h = calloc(1, sizeof *h);
    if (!h)
        goto fail;
    h->n = n;
    h->t = calloc(n ? n : 1, sizeof(double));
    h->x = calloc(n ? n : 1, sizeof(double));
    h->x_raw = calloc(n ? n : 1, sizeof(double));
    h->v = calloc(n ? n : 1, sizeof(double));
    h->u = calloc(n ? n : 1, sizeof(double));
    h->between = LF_BETWEEN_SMOOTH;
    if (!h->t || !h->x || !h->x_raw || !h->v || !h->u)
        goto fail;
    if (with_force) {
        h->f = calloc(n ? n : 1, sizeof(double));
        if (!h->f)
            goto fail;
    }
    return h;
fail:
    lf_history_free(h);
    lf_error_set(err, LF_EINTERNAL, "out of memory allocating a history of %zu samples", n);
    return NULL;
}

lf_history *lf_history_adopt(size_t n, double *t, double *x, double *f, lf_error *err)
{
    lf_history *h = calloc(1, sizeof *h);
    if (!h || !n) {
        free(h);
        free(t);
        free(x);
        free(f);
        lf_error_set(err, n ? LF_EINTERNAL : LF_EDATA,
                     n ? "out of memory allocating a history of %zu samples"
                       : "a history of %zu samples", n);
        return NULL;
    }
    h->n = n;
    h->t = t;
    h->x = h->x_raw = x; /* one array until the stroke is smoothed */
    h->f = f;
    h->between = LF_BETWEEN_SMOOTH;
    /* calloc: pages are resident only once written */
    h->v = calloc(n, sizeof(double));
    h->u = calloc(n, sizeof(double));
    if (!h->v || !h->u) {
        lf_history_free(h);
        lf_error_set(err, LF_EINTERNAL, "out of memory allocating a history of %zu samples", n);
        return NULL;
    }
    return h;
}

void lf_history_free(lf_history *h)
{
    if (!h)
        return;
    free(h->t);
    if (h->x_raw != h->x)
        free(h->x_raw);
    free(h->x);
    free(h->v);
    free(h->u);
    free(h->f);
    free(h->volt);
    free(h->v_meas);
    free(h->mask);
    free(h->source);
    free(h);
}

lf_history *lf_history_copy(const lf_history *h, lf_error *err)
{
    lf_history *c;
    if (!h) {
        lf_error_set(err, LF_EINTERNAL, "lf_history_copy: NULL history");
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c)
        goto fail;
    *c = *h;
    c->t = c->x = c->x_raw = c->v = c->u = c->f = c->volt = c->v_meas = NULL;
    c->mask = NULL;
    c->source = NULL;
    c->t = dup_array(h->t, h->n);
    c->x = dup_array(h->x, h->n);
    c->x_raw = dup_array(h->x_raw, h->n);
    c->v = dup_array(h->v, h->n);
    c->u = h->u ? dup_array(h->u, h->n) : calloc(h->n ? h->n : 1, sizeof(double));
    if (!c->t || !c->x || !c->x_raw || (h->v && !c->v) || !c->u)
        goto fail;
    if (h->f && !(c->f = dup_array(h->f, h->n)))
        goto fail;
    if (h->volt && !(c->volt = dup_array(h->volt, h->n)))
        goto fail;
    if (h->v_meas && !(c->v_meas = dup_array(h->v_meas, h->n)))
        goto fail;
    if (h->mask) {
        c->mask = malloc(h->n);
        if (!c->mask)
            goto fail;
        memcpy(c->mask, h->mask, h->n);
    }
    if (h->source) {
        c->source = malloc(strlen(h->source) + 1);
        if (!c->source)
            goto fail;
        strcpy(c->source, h->source);
    }
    return c;
fail:
    lf_history_free(c);
    lf_error_set(err, LF_EINTERNAL, "out of memory copying a history");
    return NULL;
}

int lf_history_difference(lf_history *h, lf_error *err)
{
    size_t i;
    if (!h || h->n < 2)
        return lf_error_set(err, LF_EDATA, "a history needs at least 2 samples");
    if (h->v)
        h->v[0] = 0.0;
    for (i = 1; i < h->n; i++) {
        double dt = h->t[i] - h->t[i - 1], vi;
        if (!(dt > 0.0))
            return lf_error_set(err, LF_EDATA,
                                "time does not increase at sample %zu (t = %.9g s after %.9g s)",
                                i + 1, h->t[i], h->t[i - 1]);
        vi = (h->x[i] - h->x[i - 1]) / dt; /* lf_history_chord's expression */
        if (h->v)
            h->v[i] = vi;
        if (!isfinite(vi))
            return lf_error_set(err, LF_EDATA,
                                "the velocity at sample %zu is not finite (the stroke changes by "
                                "%.9g m in %.9g s)",
                                i + 1, h->x[i] - h->x[i - 1], dt);
    }
    return lf_history_slopes(h, err);
}

/* Rows of the slope system (see lf_history_slopes); i = 0 and i = n-1 are
 * the not-a-knot end rows. */
#define SLOPE_BLOCK 4096
static void slope_row(const lf_history *h, size_t i, double *a, double *b, double *c, double *r)
{
    const size_t n = h->n;
    if (i == 0) {
        double h0 = h->t[1] - h->t[0], h1 = h->t[2] - h->t[1];
        *a = 0.0;
        *b = h1;
        *c = h0 + h1;
        *r = ((h0 + 2.0 * (h0 + h1)) * h1 * lf_history_chord(h, 1) + h0 * h0 * lf_history_chord(h, 2)) / (h0 + h1);
    } else if (i + 1 < n) {
        double hl = h->t[i] - h->t[i - 1], hr = h->t[i + 1] - h->t[i];
        *a = hr;
        *b = 2.0 * (hl + hr);
        *c = hl;
        *r = 3.0 * (hr * lf_history_chord(h, i) + hl * lf_history_chord(h, i + 1));
    } else {
        double hl = h->t[i - 1] - h->t[i - 2], hr = h->t[i] - h->t[i - 1];
        *a = hl + hr;
        *b = hl;
        *c = 0.0;
        *r = (hr * hr * lf_history_chord(h, i - 1) + (2.0 * (hl + hr) + hr) * hl * lf_history_chord(h, i)) / (hl + hr);
    }
}

int lf_history_slopes(lf_history *h, lf_error *err)
{
    /* Tridiagonal system for the spline slopes m_i = u[i] (h_i = t[i+1] −
     * t[i], d_i = v[i+1] the chord of [t[i], t[i+1]]), interior rows
     *   h_i·m_{i−1} + 2(h_{i−1} + h_i)·m_i + h_{i−1}·m_{i+1}
     *                          = 3(h_i·d_{i−1} + h_{i−1}·d_i),
     * and the not-a-knot end rows (the third derivative continuous at t[1]
     * and t[n−2], so a cubic stroke is reproduced exactly):
     *   h_1·m_0 + (h_0 + h_1)·m_1 = ((h_0 + 2(h_0 + h_1))·h_1·d_0 + h_0²·d_1)/(h_0 + h_1)
     * and its mirror image; solved by the Thomas algorithm.  n = 3: the
     * parabola through the samples; n = 2: the chord. */
    size_t n, i, nb, b;
    double *ck, *cp;
    if (!h || h->n < 2 || !h->u)
        return lf_error_set(err, LF_EDATA, "a history needs at least 2 samples");
    n = h->n;
    if (n == 2) {
        h->u[0] = h->u[1] = lf_history_chord(h, 1);
        return LF_OK;
    }
    if (n == 3) {
        double h0 = h->t[1] - h->t[0], h1 = h->t[2] - h->t[1], d0 = lf_history_chord(h, 1),
               d1 = lf_history_chord(h, 2);
        double k = (d1 - d0) / (h0 + h1);
        h->u[0] = d0 - h0 * k;
        h->u[1] = d0 + h0 * k;
        h->u[2] = d1 + h1 * k;
        return LF_OK;
    }
    /* The forward sweep's c' (cp) depends on t alone.  Instead of an
     * n-long scratch array (8 bytes a sample, issue 13) it is kept at the
     * first index of every block of SLOPE_BLOCK rows and recomputed block
     * by block during the back substitution: the same operations in the
     * same order, so the same bits, for n/SLOPE_BLOCK + SLOPE_BLOCK
     * doubles of scratch. */
    nb = (n + SLOPE_BLOCK - 1) / SLOPE_BLOCK;
    ck = malloc(nb * sizeof *ck);
    cp = malloc((n < SLOPE_BLOCK ? n : SLOPE_BLOCK) * sizeof *cp);
    if (!ck || !cp) {
        free(ck);
        free(cp);
        return lf_error_set(err, LF_EINTERNAL, "out of memory computing the stroke's slopes");
    }
    /* forward sweep: row i is  a_i m_{i-1} + b_i m_i + c_i m_{i+1} = r_i */
    {
        double a, bb, c, r, cprev;
        slope_row(h, 0, &a, &bb, &c, &r);
        cprev = c / bb;
        ck[0] = cprev;
        h->u[0] = r / bb;
        for (i = 1; i < n; i++) {
            double den;
            slope_row(h, i, &a, &bb, &c, &r);
            den = bb - a * cprev;
            cprev = c / den;
            if (i % SLOPE_BLOCK == 0)
                ck[i / SLOPE_BLOCK] = cprev;
            h->u[i] = (r - a * h->u[i - 1]) / den;
        }
    }
    /* back substitution, block by block from the end */
    for (b = nb; b-- > 0;) {
        size_t lo = b * SLOPE_BLOCK, hi = lo + SLOPE_BLOCK < n ? lo + SLOPE_BLOCK : n;
        cp[0] = ck[b];
        for (i = lo + 1; i < hi; i++) {
            double a, bb, c, r;
            slope_row(h, i, &a, &bb, &c, &r);
            cp[i - lo] = c / (bb - a * cp[i - lo - 1]);
        }
        for (i = hi; i-- > lo;)
            if (i + 1 < n)
                h->u[i] -= cp[i - lo] * h->u[i + 1];
    }
    free(ck);
    free(cp);
    return LF_OK;
}

int lf_history_set_between(lf_history *h, lf_between between, lf_error *err)
{
    if (!h)
        return lf_error_set(err, LF_EINTERNAL, "lf_history_set_between: NULL history");
    if (between != LF_BETWEEN_SMOOTH && between != LF_BETWEEN_LINEAR)
        return lf_error_set(err, LF_EUSAGE, "unknown between-sample model %d", (int)between);
    h->between = between;
    return LF_OK;
}

int lf_between_parse(const char *name, lf_between *out, lf_error *err)
{
    if (name && out && strcmp(name, "smooth") == 0) {
        *out = LF_BETWEEN_SMOOTH;
        return LF_OK;
    }
    if (name && out && strcmp(name, "linear") == 0) {
        *out = LF_BETWEEN_LINEAR;
        return LF_OK;
    }
    return lf_error_set(err, LF_EUSAGE,
                        "--between '%s': expected 'smooth' (a C2 stroke through the samples, "
                        "the default) or 'linear' (a straight line between samples)",
                        name ? name : "(null)");
}

const char *lf_between_name(lf_between between)
{
    return between == LF_BETWEEN_LINEAR ? "linear" : "smooth";
}

size_t lf_history_count(const lf_history *h)
{
    size_t i, c = 0;
    if (!h)
        return 0;
    if (!h->mask)
        return h->n;
    for (i = 0; i < h->n; i++)
        c += h->mask[i] != 0;
    return c;
}

int lf_history_use_measured_velocity(lf_history *h, lf_error *err)
{
    size_t i;
    if (!h || !h->v_meas)
        return lf_error_set(err, LF_EDATA,
                            "--velocity measured: the data have no velocity column "
                            "(a column named 'velocity' or 'vel' with a unit such as [in/s])");
    if (!h->v && !(h->v = malloc(h->n * sizeof *h->v)))
        return lf_error_set(err, LF_EINTERNAL, "out of memory");
    h->v[0] = 0.0;
    for (i = 1; i < h->n; i++) {
        h->v[i] = 0.5 * h->v_meas[i - 1] + 0.5 * h->v_meas[i];
        if (!isfinite(h->v[i]))
            return lf_error_set(err, LF_EDATA, "--velocity measured: the velocity at sample %zu "
                                               "is not finite",
                                i + 1);
    }
    memcpy(h->u, h->v_meas, h->n * sizeof *h->u);
    return LF_OK;
}

static void compact_double(double *a, size_t lo, size_t cnt)
{
    if (a && lo)
        memmove(a, a + lo, cnt * sizeof *a);
}

int lf_history_window(lf_history *h, double t0, double t1, lf_error *err)
{
    size_t lo = 0, hi, cnt;
    if (!h || !h->n)
        return lf_error_set(err, LF_EDATA, "empty history");
    if (!(t0 <= t1))
        return lf_error_set(err, LF_EUSAGE, "--window %g:%g: the start must not exceed the end", t0, t1);
    while (lo < h->n && h->t[lo] < t0)
        lo++;
    hi = lo;
    while (hi < h->n && h->t[hi] <= t1)
        hi++;
    cnt = hi - lo;
    if (cnt < 2)
        return lf_error_set(err, LF_EDATA,
                            "--window %g:%g keeps %zu sample(s) of the %.6g–%.6g s record; at least 2 are needed",
                            t0, t1, cnt, h->t[0], h->t[h->n - 1]);
    compact_double(h->t, lo, cnt);
    compact_double(h->x, lo, cnt);
    if (h->x_raw != h->x)
        compact_double(h->x_raw, lo, cnt);
    compact_double(h->v, lo, cnt);
    compact_double(h->u, lo, cnt);
    compact_double(h->f, lo, cnt);
    compact_double(h->volt, lo, cnt);
    compact_double(h->v_meas, lo, cnt);
    if (h->mask && lo)
        memmove(h->mask, h->mask + lo, cnt);
    h->n = cnt;
    /* the first kept sample starts at rest by convention (a lean history's
     * chord of sample 0 is 0 already) */
    if (h->v)
        h->v[0] = 0.0;
    /* the spline slopes of the kept part */
    return lf_history_slopes(h, err);
}

int lf_history_max_stroke(lf_history *h, double max_abs, lf_error *err)
{
    size_t i, kept = 0;
    if (!h || !h->n)
        return lf_error_set(err, LF_EDATA, "empty history");
    if (!(max_abs > 0.0) || !isfinite(max_abs))
        return lf_error_set(err, LF_EUSAGE, "--max-stroke must be a positive length");
    if (!h->mask) {
        h->mask = malloc(h->n);
        if (!h->mask)
            return lf_error_set(err, LF_EINTERNAL, "out of memory");
        memset(h->mask, 1, h->n);
    }
    for (i = 0; i < h->n; i++) {
        if (!(fabs(h->x_raw[i]) < max_abs))
            h->mask[i] = 0;
        kept += h->mask[i] != 0;
    }
    if (!kept)
        return lf_error_set(err, LF_EDATA,
                            "--max-stroke %.6g m: no sample has a stroke below it", max_abs);
    return LF_OK;
}
