/* lugrefit — zero-phase smoothing of the stroke and what the stroke record
 * says about its own quantisation and noise. */
#include "lugrefit/history.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* Local quadratic regression with a Gaussian kernel (sd = width/2, cut at
 * ±1.5·width) evaluated at every sample: out[i] = fitted value at t[i]. */
static void local_quadratic(const double *t, const double *x, size_t n, double width,
                            double *out)
{
    const double sd = 0.5 * width, cut = 1.5 * width;
    const double inv2s2 = 1.0 / (2.0 * sd * sd);
    size_t i, lo = 0, hi = 0;
    for (i = 0; i < n; i++) {
        double s0 = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0, b0 = 0, b1 = 0, b2 = 0;
        size_t j, cnt;
        while (t[i] - t[lo] > cut)
            lo++;
        if (hi < i)
            hi = i;
        while (hi + 1 < n && t[hi + 1] - t[i] <= cut)
            hi++;
        cnt = hi - lo + 1;
        for (j = lo; j <= hi; j++) {
            double u = (t[j] - t[i]) / width, w = exp(-(t[j] - t[i]) * (t[j] - t[i]) * inv2s2);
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
        if (cnt >= 3) {
            /* Solve [s0 s1 s2; s1 s2 s3; s2 s3 s4] c = b for c0 (Cramer). */
            double det = s0 * (s2 * s4 - s3 * s3) - s1 * (s1 * s4 - s3 * s2) +
                         s2 * (s1 * s3 - s2 * s2);
            double scale = s0 * s2 * s4;
            if (fabs(det) > 1e-12 * fabs(scale) && scale > 0) {
                double d0 = b0 * (s2 * s4 - s3 * s3) - s1 * (b1 * s4 - s3 * b2) +
                            s2 * (b1 * s3 - s2 * b2);
                out[i] = x[i] + d0 / det;
                continue;
            }
        }
        out[i] = x[i] + (s0 > 0 ? b0 / s0 : 0.0);
    }
}

int lf_history_smooth(lf_history *h, double width, lf_error *err)
{
    if (!h || h->n < 2)
        return lf_error_set(err, LF_EDATA, "a history needs at least 2 samples");
    if (!isfinite(width))
        return lf_error_set(err, LF_EUSAGE, "--smooth: the width must be finite");
    if (width <= 0.0) {
        memcpy(h->x, h->x_raw, h->n * sizeof(double));
        h->smooth_width = 0.0;
    } else {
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

/* The transducer step: the smallest non-zero stroke change, accepted when
 * (nearly) every change is a whole multiple of it. */
static double detect_quantum(const double *x, size_t n, double *work)
{
    size_t i, m = 0, ok = 0;
    double q, span = 0.0;
    for (i = 1; i < n; i++) {
        double d = fabs(x[i] - x[i - 1]);
        span = fmax(span, fabs(x[i]));
        if (d > 0.0)
            work[m++] = d;
    }
    if (m < 10)
        return 0.0;
    qsort(work, m, sizeof *work, cmp_double);
    /* the 0.5 % quantile guards against a stray tiny step from rounding */
    q = work[m / 200];
    if (!(q > 1e-9 * fmax(span, 1e-300)))
        return 0.0;
    for (i = 0; i < m; i++) {
        double r = work[i] / q;
        if (fabs(r - floor(r + 0.5)) < 0.02)
            ok++;
    }
    return (double)ok >= 0.98 * (double)m ? q : 0.0;
}

static double rms_diff(const double *a, const double *b, size_t n)
{
    double s = 0.0;
    size_t i;
    for (i = 0; i < n; i++)
        s += (a[i] - b[i]) * (a[i] - b[i]);
    return sqrt(s / (double)n);
}

int lf_history_stroke_quality(const lf_history *h, lf_stroke_quality *q, lf_error *err)
{
    size_t n, i, moving = 0, stalls = 0;
    double *work = NULL, *sm = NULL, sigma_eff, lo, hi;
    int rc = LF_OK;
    if (!h || !q || h->n < 3)
        return lf_error_set(err, LF_EDATA, "a stroke analysis needs at least 3 samples");
    n = h->n;
    memset(q, 0, sizeof *q);
    work = malloc(n * sizeof *work);
    sm = malloc(n * sizeof *sm);
    if (!work || !sm) {
        rc = lf_error_set(err, LF_EINTERNAL, "out of memory");
        goto done;
    }
    for (i = 1; i < n; i++)
        work[i - 1] = h->t[i] - h->t[i - 1];
    q->dt = median_inplace(work, n - 1);
    q->quantum = detect_quantum(h->x_raw, n, work);

    /* White noise from second differences (robust: MAD), var(d2) = 6 σ². */
    for (i = 1; i + 1 < n; i++)
        work[i - 1] = h->x_raw[i + 1] - 2.0 * h->x_raw[i] + h->x_raw[i - 1];
    for (i = 0; i + 2 < n; i++)
        work[i] = fabs(work[i]);
    q->noise = 1.4826 * median_inplace(work, n - 2) / sqrt(6.0);
    if (q->quantum > 0.0 && q->noise < q->quantum / sqrt(12.0))
        q->noise = 0.0; /* the second differences only saw the staircase */

    for (i = 1; i + 1 < n; i++) {
        double a = h->x_raw[i] - h->x_raw[i - 1], b = h->x_raw[i + 1] - h->x_raw[i];
        if (a != 0.0 || b != 0.0) {
            moving++;
            if ((a == 0.0) != (b == 0.0))
                stalls++;
        }
    }
    q->chatter = moving ? (double)stalls / (double)moving : 0.0;

    /* Width by the discrepancy principle: the widest kernel whose smoothing
     * removes no more than the record's own noise (white + quantisation). */
    sigma_eff = sqrt(q->noise * q->noise + q->quantum * q->quantum / 12.0);
    q->width = 0.0;
    if (sigma_eff > 0.0 && q->dt > 0.0) {
        double span = h->t[n - 1] - h->t[0];
        int it;
        lo = 2.0 * q->dt;
        hi = fmin(1.0, 0.05 * span);
        if (hi > lo) {
            local_quadratic(h->t, h->x_raw, n, hi, sm);
            if (rms_diff(sm, h->x_raw, n) <= sigma_eff) {
                q->width = hi;
            } else {
                local_quadratic(h->t, h->x_raw, n, lo, sm);
                if (rms_diff(sm, h->x_raw, n) < sigma_eff) {
                    for (it = 0; it < 30 && hi / lo > 1.02; it++) {
                        double mid = sqrt(lo * hi);
                        local_quadratic(h->t, h->x_raw, n, mid, sm);
                        if (rms_diff(sm, h->x_raw, n) < sigma_eff)
                            lo = mid;
                        else
                            hi = mid;
                    }
                    q->width = lo;
                }
            }
        }
    }
done:
    free(work);
    free(sm);
    return rc;
}
