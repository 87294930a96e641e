/* lugrefit — zero-phase smoothing of the stroke and what the stroke record
 * says about its own quantisation and noise. */
#include "lugrefit/history.h"

#include "core/noise.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Local quadratic regression with a Gaussian kernel (sd = width/2, cut at
 * ±1.5·width) at sample i.  Returns the fitted value and, in *lev, the
 * weight of x[i] in its own fit (the smoother's diagonal, for Cp).
 * *lo / *hi carry the window between calls with increasing i. */
static double lq_point(const double *t, const double *x, size_t n, size_t i, double width,
                       size_t *lo, size_t *hi, double *lev)
{
    /* the cut is widened by a hair so that rounding of t never includes a
     * sample on one side only: the kernel stays symmetric (zero phase) */
    const double sd = 0.5 * width, cut = 1.5 * width * (1.0 + 1e-9);
    const double inv2s2 = 1.0 / (2.0 * sd * sd);
    double s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, b0 = 0, b1 = 0, b2 = 0;
    size_t j;
    while (t[i] - t[*lo] > cut)
        (*lo)++;
    if (*hi < i)
        *hi = i;
    while (*hi + 1 < n && t[*hi + 1] - t[i] <= cut)
        (*hi)++;
    for (j = *lo; j <= *hi; j++) {
        double d = t[j] - t[i], u = d / width, w = exp(-d * d * inv2s2);
        double y = x[j] - x[i], wu = w * u, wu2 = wu * u;
        s0 += w;
        s1 += wu;
        s2 += wu2;
        s3 += wu2 * u;
        s4 += wu2 * u * u;
        b0 += w * y;
        b1 += wu * y;
        b2 += wu2 * y;
    }
    if (*hi - *lo + 1 >= 3) {
        /* Solve [s0 s1 s2; s1 s2 s3; s2 s3 s4] c = b for c0 (Cramer). */
        double c00 = s2 * s4 - s3 * s3;
        double det = s0 * c00 - s1 * (s1 * s4 - s3 * s2) + s2 * (s1 * s3 - s2 * s2);
        double scale = s0 * s2 * s4;
        if (scale > 0 && fabs(det) > 1e-12 * scale) {
            double d0 = b0 * c00 - s1 * (b1 * s4 - s3 * b2) + s2 * (b1 * s3 - s2 * b2);
            *lev = c00 / det;
            return x[i] + d0 / det;
        }
    }
    *lev = s0 > 0 ? 1.0 / s0 : 1.0;
    return x[i] + (s0 > 0 ? b0 / s0 : 0.0);
}

static void local_quadratic(const double *t, const double *x, size_t n, double width,
                            double *out)
{
    size_t i, lo = 0, hi = 0;
    double lev;
    for (i = 0; i < n; i++)
        out[i] = lq_point(t, x, n, i, width, &lo, &hi, &lev);
}

/* Mallows' Cp risk of the stroke smoother per sample, up to a constant:
 * RSS/m + 2·σ²·(mean leverage), on every stride-th sample. */
static double cp_risk(const double *t, const double *x, size_t n, double width, double sigma2,
                      size_t stride)
{
    size_t i, lo = 0, hi = 0, m = 0;
    double rss = 0.0, tr = 0.0, lev;
    for (i = 0; i < n; i += stride) {
        double r = x[i] - lq_point(t, x, n, i, width, &lo, &hi, &lev);
        rss += r * r;
        tr += lev;
        m++;
    }
    return rss / (double)m + 2.0 * sigma2 * tr / (double)m;
}

int lf_history_smooth(lf_history *h, double width, lf_error *err)
{
    if (!h || h->n < 2)
        return lf_error_set(err, LF_EDATA, "a history needs at least 2 samples");
    if (!isfinite(width))
        return lf_error_set(err, LF_EUSAGE, "--smooth: the width must be finite");
    if (width <= 0.0) {
        if (h->x != h->x_raw)
            memcpy(h->x, h->x_raw, h->n * sizeof(double));
        h->smooth_width = 0.0;
    } else {
        if (h->x == h->x_raw) {
            /* the reader's one stroke array (lf_history_adopt): the
             * smoothed stroke needs its own */
            double *x = malloc(h->n * sizeof *x);
            if (!x)
                return lf_error_set(err, LF_EINTERNAL, "out of memory smoothing the stroke");
            h->x = x;
        }
        local_quadratic(h->t, h->x_raw, h->n, width, h->x);
        h->smooth_width = width;
    }
    return lf_history_difference(h, err);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median_inplace(double *a, size_t n)
{
    if (!n)
        return 0.0;
    qsort(a, n, sizeof *a, cmp_double);
    return n % 2 ? a[n / 2] : 0.5 * (a[n / 2 - 1] + a[n / 2]);
}

/* Refines a candidate step q on the small changes (below 12 q; work[] is
 * sorted) by least squares, q = Σd / Σround(d/q), and returns the fraction
 * of them that are whole multiples of it; *q is updated.  Large changes
 * (fast motion) say nothing about the step and a slightly non-uniform
 * converter would spoil them. */
static double small_multiples_fraction(const double *work, size_t m, double *q)
{
    size_t i, ok = 0, cnt = 0;
    int it;
    for (it = 0; it < 3; it++) {
        double sd = 0.0, sk = 0.0;
        for (i = 0; i < m && work[i] < 12.0 * *q; i++) {
            double k = floor(work[i] / *q + 0.5);
            if (k >= 1.0) {
                sd += work[i];
                sk += k;
            }
        }
        if (sk > 0.0)
            *q = sd / sk;
    }
    for (i = 0; i < m && work[i] < 12.0 * *q; i++) {
        double r = work[i] / *q;
        cnt++;
        if (fabs(r - floor(r + 0.5)) < 0.05)
            ok++;
    }
    return cnt >= 20 ? (double)ok / (double)cnt : 0.0;
}

/* The transducer step: the largest q of which (nearly) every small
 * non-zero stroke change is a whole multiple.  The smallest change seen
 * may be a few steps (a symmetric sine never moves by one step at its
 * peaks), so its divisors are tried too. */
static double detect_quantum(const double *x, size_t n, double *work)
{
    size_t i, m = 0;
    double span = 0.0, cand[2];
    int c, k;
    for (i = 1; i < n; i++) {
        double d = fabs(x[i] - x[i - 1]);
        span = fmax(span, fabs(x[i]));
        if (d > 0.0)
            work[m++] = d;
    }
    if (m < 20)
        return 0.0;
    qsort(work, m, sizeof *work, cmp_double);
    /* the smallest change, and the 0.5 % quantile in case a stray tiny
     * step (decimal rounding in the export) is the smallest */
    cand[0] = work[0];
    cand[1] = work[m / 200];
    for (c = 0; c < 2; c++) {
        if (!(cand[c] > 1e-9 * fmax(span, 1e-300)))
            continue;
        for (k = 1; k <= 4; k++) {
            double q = cand[c] / k;
            if (small_multiples_fraction(work, m, &q) >= 0.95)
                return q;
        }
    }
    return 0.0;
}

/* Width minimising Cp: a log grid, then golden section on log(width)
 * between the best grid point's neighbours. */
static double cp_width(const lf_history *h, double lo, double hi, double s2)
{
    enum { NGRID = 13 };
    const size_t n = h->n, stride = n > 4000 ? n / 4000 : 1;
    const double gr = 0.6180339887498949;
    double wgrid[NGRID], rgrid[NGRID], a, b, c, d, fc, fd, best;
    int k, kbest = 0, it;
    for (k = 0; k < NGRID; k++) {
        wgrid[k] = lo * pow(hi / lo, (double)k / (NGRID - 1));
        rgrid[k] = cp_risk(h->t, h->x_raw, n, wgrid[k], s2, stride);
        if (rgrid[k] < rgrid[kbest])
            kbest = k;
    }
    best = wgrid[kbest];
    a = log(wgrid[kbest > 0 ? kbest - 1 : 0]);
    b = log(wgrid[kbest < NGRID - 1 ? kbest + 1 : NGRID - 1]);
    c = b - gr * (b - a);
    d = a + gr * (b - a);
    fc = cp_risk(h->t, h->x_raw, n, exp(c), s2, stride);
    fd = cp_risk(h->t, h->x_raw, n, exp(d), s2, stride);
    for (it = 0; it < 8; it++) {
        if (fc < fd) {
            b = d;
            d = c;
            fd = fc;
            c = b - gr * (b - a);
            fc = cp_risk(h->t, h->x_raw, n, exp(c), s2, stride);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + gr * (b - a);
            fd = cp_risk(h->t, h->x_raw, n, exp(d), s2, stride);
        }
    }
    if (fmin(fc, fd) < rgrid[kbest])
        best = exp(fc < fd ? c : d);
    return best;
}

int lf_history_stroke_quality(const lf_history *h, lf_stroke_quality *q, lf_error *err)
{
    size_t n, i, moving = 0, stalls = 0;
    double *work = NULL, *tmp = NULL, sigma2;
    int rc = LF_OK;
    if (!h || !q || h->n < 5)
        return lf_error_set(err, LF_EDATA, "a stroke analysis needs at least 5 samples");
    n = h->n;
    memset(q, 0, sizeof *q);
    work = malloc(n * sizeof *work);
    tmp = malloc(n * sizeof *tmp);
    if (!work || !tmp) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    for (i = 1; i < n; i++)
        work[i - 1] = h->t[i] - h->t[i - 1];
    q->dt = median_inplace(work, n - 1);
    q->quantum = detect_quantum(h->x_raw, n, work);

    /* White noise from fourth differences (core/noise.h): var(d4) =
     * 70·(σ² + q²/12) for independent errors, a winsorised mean square */
    {
        double ms = lf_d4_variance(h->x_raw, n, LF_D4_WINSORISED) - q->quantum * q->quantum / 12.0;
        q->noise = ms > 0.0 ? sqrt(ms) : 0.0;
    }

    for (i = 1; i + 1 < n; i++) {
        double a = h->x_raw[i] - h->x_raw[i - 1], b = h->x_raw[i + 1] - h->x_raw[i];
        if (a != 0.0 || b != 0.0) {
            moving++;
            if ((a == 0.0) != (b == 0.0))
                stalls++;
        }
    }
    q->chatter = moving ? (double)stalls / (double)moving : 0.0;

    /* The width that minimises Mallows' Cp for the stroke: an unbiased
     * estimate of the smoothed stroke's mean squared error, with
     * σ² = white noise + q²/12.  The stroke error is what matters most for
     * the force: while sticking F ≈ σ0·z and z follows the stroke. */
    sigma2 = q->noise * q->noise + q->quantum * q->quantum / 12.0;
    q->width = 0.0;
    {
        double xmin = h->x_raw[0], xmax = h->x_raw[0];
        for (i = 1; i < n; i++) {
            xmin = fmin(xmin, h->x_raw[i]);
            xmax = fmax(xmax, h->x_raw[i]);
        }
        /* a record clean to 1e-7 of its range needs no smoothing */
        if (sqrt(sigma2) < 1e-7 * (xmax - xmin))
            sigma2 = 0.0;
    }
    if (sigma2 > 0.0 && q->dt > 0.0) {
        double lo = 2.0 * q->dt, hi = fmin(0.5, 0.05 * (h->t[n - 1] - h->t[0]));
        if (hi > lo)
            q->width = cp_width(h, lo, hi, sigma2);
    }
done:
    free(work);
    free(tmp);
    return rc;
}
