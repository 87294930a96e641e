/* lugrefit — model-free noise estimates from fourth differences
 * (core/noise.h, history.h). */
#include "core/noise.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "lugrefit/history.h"

#define D4_VAR 70.0          /* var(d4) / σ² for independent errors */
#define D4_CAP 25.0          /* the winsorising cap, in medians */
#define CHI2_1_MEDIAN 0.4549 /* the median of χ²₁ */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double lf_d4_variance(const double *y, size_t n, int mode)
{
    double *w, *tmp, med, ms = 0.0;
    size_t i, m = 0;
    if (!y || n < 5 || !(w = malloc(2 * n * sizeof *w)))
        return NAN;
    tmp = w + n;
    for (i = 2; i + 2 < n; i++) {
        double d4 = y[i - 2] - 4 * y[i - 1] + 6 * y[i] - 4 * y[i + 1] + y[i + 2];
        w[m++] = d4 * d4;
    }
    memcpy(tmp, w, m * sizeof *tmp);
    qsort(tmp, m, sizeof *tmp, cmp_double);
    med = tmp[m / 2];
    if (mode == LF_D4_MEDIAN) {
        free(w);
        return med / (CHI2_1_MEDIAN * D4_VAR);
    }
    for (i = 0; i < m; i++)
        ms += (med > 0 && w[i] > D4_CAP * med) ? D4_CAP * med : w[i];
    free(w);
    return ms / (double)m / D4_VAR;
}

double lf_force_noise_estimate(const lf_history *h)
{
    return h && h->f ? sqrt(lf_d4_variance(h->f, h->n, LF_D4_WINSORISED)) : NAN;
}

double lf_force_noise_pooled(const lf_history *const *h, size_t nh, const double *weights)
{
    double s = 0.0;
    size_t f, nn = 0;
    for (f = 0; f < nh; f++) {
        const double e = lf_force_noise_estimate(h[f]);
        const size_t c = h[f] ? lf_history_count(h[f]) : 0;
        if (!isfinite(e) || !c)
            continue;
        s += (weights ? weights[f] : 1.0) * e * e * (double)c;
        nn += c;
    }
    return nn ? sqrt(s / (double)nn) : NAN;
}
