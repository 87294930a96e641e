/* lugrefit — private: the inner loops of the replay (no argument checks).
 *
 * Both exponentials of an exact-ZOH step depend only on the velocity of
 * the interval, not on z, so a block of samples is prepared in a
 * branch-free, vectorisable pass (e = exp(−a·h), c = (1 − e)·z_ss), and
 * the sequential pass is one multiply-add per sample:
 *     z ← e·z + c,   dz/dt = a·(z_ss − z),   F = σ0·z + σ1·dz/dt + σ2·v.
 */
#ifndef LF_REPLAY_KERNEL_H
#define LF_REPLAY_KERNEL_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

/* exp(x) for x <= 0, inlined (see lf_exp_nonpos). */
static inline double lf_exp_nonpos_inline(double x)
{
    /* Cody–Waite: x = k·ln2 + r, |r| <= ln2/2; e^r by its Taylor series to
     * r^13 (truncation < 4e-18); 2^k by building the exponent bits. */
    const double shift = 0x1.8p52, log2e = 1.4426950408889634;
    const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
    double t, k, r, p, s;
    uint64_t bits;
    x = x < -708.0 ? -708.0 : x;
    t = x * log2e + shift;
    k = t - shift;
    r = (x - k * ln2_hi) - k * ln2_lo;
    p = 1.0 / 6227020800.0;
    p = p * r + 1.0 / 479001600.0;
    p = p * r + 1.0 / 39916800.0;
    p = p * r + 1.0 / 3628800.0;
    p = p * r + 1.0 / 362880.0;
    p = p * r + 1.0 / 40320.0;
    p = p * r + 1.0 / 5040.0;
    p = p * r + 1.0 / 720.0;
    p = p * r + 1.0 / 120.0;
    p = p * r + 1.0 / 24.0;
    p = p * r + 1.0 / 6.0;
    p = p * r + 0.5;
    p = p * r + 1.0;
    p = p * r + 1.0;
    memcpy(&bits, &t, sizeof bits);
    /* low bits of t hold k (two's complement); 2^k = (k + 1023) << 52 */
    bits = (bits + 1023u) << 52;
    memcpy(&s, &bits, sizeof s);
    return p * s;
}


/* exp(x) for x <= 0 (clamped at -708), within 2 ulp of libm; vectorisable. */
double lf_exp_nonpos(double x);

/* force[i] (and z[i] if zout != NULL) for i = 0..n-1; z(t0) = 0.
 * p: base LuGre parameters (LF_P_* order). */
void lf_kernel_replay(const double *p, const double *t, const double *v, size_t n,
                      double *force, double *zout);

/* Samples a..b-1 of lf_kernel_replay (b <= n): v[i - a] is the velocity
 * of sample i (v = the whole array + a), force[i - a] (and zout[i - a]); *zstate is z at sample a-1 on entry (ignored for a = 0)
 * and z at sample b-1 on return.  Chunks in sequence give the bits of one
 * whole replay (each interval is prepared from its own samples only). */
void lf_kernel_replay_part(const double *p, const double *t, const double *v, size_t a,
                           size_t b, double *zstate, double *force, double *zout);

/* Σ mask·(f − F)² without storing F (mask may be NULL). */
double lf_kernel_ssr(const double *p, const double *t, const double *v, const double *f,
                     const unsigned char *mask, size_t n);

/* Variable-projection sums (see lf_replay_vp_sums). */
void lf_kernel_vp_sums(const double *p, const double *t, const double *v, const double *f,
                       const unsigned char *mask, size_t n, double *sums);

/* Force and its sensitivities, dF row-major n × np (base columns only). */
void lf_kernel_jacobian(const double *p, const double *t, const double *v, size_t n,
                        size_t np, double *force, double *dF);

#endif
