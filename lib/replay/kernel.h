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

/* e^r for |r| <= ln2/2 by a polynomial of degree 11 (the Taylor series
 * economised on Chebyshev polynomials over |r| <= 0.35: truncation below
 * 3.5e-18 with exact coefficients, 7.3e-18 with these doubles, against
 * expl; the whole exp within 4.33e-16 relative of libm's over [-40, 0], as
 * the series to r^13 was, with two terms fewer: the batched kernel ~10 %
 * faster), by Estrin's scheme: pairs,
 * then pairs of pairs with r², r⁴, r⁸ — a chain of dependent operations a
 * third as long as Horner's, which is what bounds the kernels.  For a
 * double and for simd.h's lf_vd alike (the same operations, so the same
 * bits); the other arguments are the caller's temporaries of r's type, p
 * the result. */
#define LF_EXP_ESTRIN(r, r2, r4, r8, q0, q1, q2, q3, q4, q5, p)                            \
    do {                                                                                    \
        r2 = r * r;                                                                         \
        r4 = r2 * r2;                                                                       \
        r8 = r4 * r4;                                                                       \
        q0 = 1.0 + r;                                                                       \
        q1 = 0.500000000000002 + r * 0.16666666666666707;                                   \
        q2 = 0.041666666666473451 + r * 0.008333333333307576;                               \
        q3 = 0.0013888888956177352 + r * 0.00019841269913354009;                            \
        q4 = 2.4801481388916917e-05 + r * 2.7557221169532364e-06;                           \
        q5 = 2.7634139283366657e-07 + r * 2.511611881676255e-08;                            \
        p = ((q0 + q1 * r2) + (q2 + q3 * r2) * r4) + (q4 + q5 * r2) * r8;                   \
    } while (0)

/* The six sums of variable projection (lf_replay_vp_sums) of one sample,
 * added to S[0..5]: {w², w·v, v², w·y, v·y, y²} (double or lf_vd). */
#define LF_VP_ADD(S, w, vv, y)                                                              \
    do {                                                                                    \
        (S)[0] += (w) * (w);                                                                \
        (S)[1] += (w) * (vv);                                                               \
        (S)[2] += (vv) * (vv);                                                              \
        (S)[3] += (w) * (y);                                                                \
        (S)[4] += (vv) * (y);                                                               \
        (S)[5] += (y) * (y);                                                                \
    } while (0)

/* exp(x) for x <= 0, inlined (see lf_exp_nonpos).  simd.h's
 * lf_v_exp_nonpos is the same sequence of operations on a vector. */
static inline double lf_exp_nonpos_inline(double x)
{
    /* Cody–Waite: x = k·ln2 + r, |r| <= ln2/2; e^r (LF_EXP_ESTRIN); 2^k by
     * building the exponent bits. */
    const double shift = 0x1.8p52, log2e = 1.4426950408889634;
    const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
    double t, k, r, r2, r4, r8, q0, q1, q2, q3, q4, q5, p, s;
    uint64_t bits;
    x = x < -708.0 ? -708.0 : x;
    t = x * log2e + shift;
    k = t - shift;
    r = (x - k * ln2_hi) - k * ln2_lo;
    LF_EXP_ESTRIN(r, r2, r4, r8, q0, q1, q2, q3, q4, q5, p);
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

/* ---- the batched kernel ------------------------------------------------
 * LF_LANES parameter sets stepped in lock-step over one history, in SIMD
 * lanes.  Each lane computes exactly what the one-set kernel computes for
 * its set (the same expressions in the same order), so a set's result does
 * not depend on which lane or batch it ran in. */
#define LF_LANES 8

/* The lanes' base parameters and the constants derived from them. */
typedef struct lf_lanes {
    size_t n; /* lanes in use (1..LF_LANES); spare lanes run a copy of lane 0 */
    double s0[LF_LANES], s1[LF_LANES], s2[LF_LANES], fc[LF_LANES], df[LF_LANES];
    double inv_vs[LF_LANES], inv_s0[LF_LANES];
    double kn[LF_LANES]; /* the smooth criterion's 0.8578·|Fs − Fc|/vs */
    const double *p[LF_LANES]; /* each lane's parameter vector (LF_P_* order) */
} lf_lanes;

/* Fills L from min(nsets, LF_LANES) rows of P (row stride ld >= LF_P_NBASE). */
void lf_lanes_make(lf_lanes *L, const double *P, size_t ld, size_t nsets);

/* lf_kernel_ssr of each lane: ssr[LF_LANES]. */
void lf_kernel_ssr_lanes(const lf_lanes *L, const double *t, const double *v, const double *f,
                         const unsigned char *mask, size_t n, double *ssr);

/* The bristle state z[i] and its rate w[i] = dz/dt of one set (base
 * parameters p, linear model), for lf_kernel_cells_ssr: the force is
 * σ0·z + σ1·w + σ2·v, and z, w do not depend on σ1, σ2. */
void lf_kernel_zw(const double *p, const double *t, const double *v, size_t n, double *z,
                  double *w);

/* The SSR of ncells sets that share the trajectory z, w (lf_kernel_zw or
 * lf_kernel_s_zw) and σ0, and differ in σ1 = s1[c], σ2 = s2[c]:
 *     ssr[c] = Σ mask·(f − (σ0·z + σ1·w + σ2·vv))²,
 * vv the velocity term (v in the linear model, u in the smooth one).  The
 * very expression of the one-set kernels, so each ssr[c] is lf_kernel_ssr's
 * (lf_kernel_s_ssr's) for that set, bit for bit. */
void lf_kernel_cells_ssr(const double *z, const double *w, const double *vv, const double *f,
                         const unsigned char *mask, size_t n, double s0, const double *s1,
                         const double *s2, size_t ncells, double *ssr);

/* lf_kernel_vp_sums of each lane: sums[l*6 + k]. */
void lf_kernel_vp_sums_lanes(const lf_lanes *L, const double *t, const double *v,
                             const double *f, const unsigned char *mask, size_t n,
                             double *sums);

#endif
