/* lugrefit — private: the fourth-difference noise statistic, one home for
 * every model-free noise estimate of a sampled series (the measured force,
 * the stroke's white error). */
#ifndef LF_CORE_NOISE_H
#define LF_CORE_NOISE_H

#include <stddef.h>

/* How the squared fourth differences d4² are pooled. */
enum {
    LF_D4_WINSORISED = 0, /* their mean, each capped at 25 times their median:
                             a few reversals or spikes cannot dominate */
    LF_D4_MEDIAN = 1      /* their median over that of χ²₁ (0.4549): the
                             corners of a staircase are not Gaussian */
};

/* For independent errors of variance σ², var(d4) = 70·σ²: returns the
 * estimate of σ² from y[0..n-1] (the signal's own share, its fourth
 * derivative times dt⁴, is negligible at test rates).  NaN for n < 5 or
 * out of memory. */
double lf_d4_variance(const double *y, size_t n, int mode);

#endif
