/* lugrefit — private: eight doubles in one SIMD value, for the replay's
 * vectorised passes (kernel.c, smooth.c).
 *
 * lf_vd is a GCC/Clang vector of LF_VW doubles; every operation on it is
 * the IEEE operation of each element, so a formula computed on lf_vd gives
 * each element exactly the bits the same formula gives on a double.  The
 * one-set passes put consecutive samples in the elements (vectorised along
 * time), the batched kernel puts parameter sets in them (lanes) — through
 * the same functions, so a set's result does not depend on which way it
 * ran.  The compiler lowers lf_vd to what the clone's target has: one
 * AVX-512 register, two AVX2 registers or four SSE2 registers.
 *
 * Everything here is static inline and always inlined, so that no lf_vd
 * crosses a call (the clones' calling conventions differ).
 */
#ifndef LF_REPLAY_SIMD_H
#define LF_REPLAY_SIMD_H

#include <stdint.h>
#include <string.h>

#include "replay/kernel.h"

#define LF_VW 8

/* No lf_vd crosses a call (everything is inlined), so the warning that
 * passing one by value would depend on the target does not apply. */
#if defined(__clang__)
#pragma clang diagnostic ignored "-Wpsabi"
#elif defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

typedef double lf_vd __attribute__((vector_size(LF_VW * sizeof(double))));
typedef uint64_t lf_vu __attribute__((vector_size(LF_VW * sizeof(uint64_t))));
typedef int64_t lf_vm __attribute__((vector_size(LF_VW * sizeof(int64_t)))); /* masks: 0 / −1 */

#define LF_VI static inline __attribute__((always_inline))

LF_VI lf_vd lf_v_set1(double x)
{
    lf_vd v = {x, x, x, x, x, x, x, x};
    return v;
}
LF_VI lf_vd lf_v_load(const double *p)
{
    lf_vd v;
    memcpy(&v, p, sizeof v);
    return v;
}
LF_VI void lf_v_store(double *p, lf_vd v) { memcpy(p, &v, sizeof v); }

/* m ? a : b, elementwise */
LF_VI lf_vd lf_v_sel(lf_vm m, lf_vd a, lf_vd b)
{
    return (lf_vd)(((lf_vu)m & (lf_vu)a) | (~(lf_vu)m & (lf_vu)b));
}
/* m ? 1.0 : 0.0 */
LF_VI lf_vd lf_v_one_if(lf_vm m) { return lf_v_sel(m, lf_v_set1(1.0), lf_v_set1(0.0)); }
LF_VI lf_vd lf_v_abs(lf_vd x) { return (lf_vd)((lf_vu)x & (uint64_t)0x7fffffffffffffffu); }
/* (double)((x > 0) − (x < 0)) */
LF_VI lf_vd lf_v_sign(lf_vd x)
{
    return lf_v_sel(x > 0.0, lf_v_set1(1.0), lf_v_sel(x < 0.0, lf_v_set1(-1.0), lf_v_set1(0.0)));
}
/* a > b ? a : b, elementwise (the scalar code's max) */
LF_VI lf_vd lf_v_max(lf_vd a, lf_vd b) { return lf_v_sel(a > b, a, b); }
LF_VI lf_vd lf_v_min(lf_vd a, lf_vd b) { return lf_v_sel(a < b, a, b); }
/* The six sums of LF_VW lanes, S[k] element l, into sums[l*6 + k]. */
LF_VI void lf_v_put_sums6(const lf_vd *S, double *sums)
{
    double out[6][LF_VW];
    int k, l;
    for (k = 0; k < 6; k++)
        lf_v_store(out[k], S[k]);
    for (l = 0; l < LF_VW; l++)
        for (k = 0; k < 6; k++)
            sums[l * 6 + k] = out[k][l];
}

/* The lanes' parameters (kernel.h's lf_lanes) as vectors. */
typedef struct lf_lane_par {
    lf_vd s0, s1, s2, fc, df, inv_vs, inv_s0, kn;
} lf_lane_par;

LF_VI void lf_lane_par_load(const lf_lanes *L, lf_lane_par *q)
{
    q->s0 = lf_v_load(L->s0);
    q->s1 = lf_v_load(L->s1);
    q->s2 = lf_v_load(L->s2);
    q->fc = lf_v_load(L->fc);
    q->df = lf_v_load(L->df);
    q->inv_vs = lf_v_load(L->inv_vs);
    q->inv_s0 = lf_v_load(L->inv_s0);
    q->kn = lf_v_load(L->kn);
}

/* the start of a lane kernel of the six sums: L's parameters into q, S
 * (six vectors) zeroed */
LF_VI void lf_lane_sums_start(const lf_lanes *L, lf_lane_par *q, lf_vd *S)
{
    int k;
    for (k = 0; k < 6; k++)
        S[k] = lf_v_set1(0.0);
    lf_lane_par_load(L, q);
}

/* any element of m set */
LF_VI int lf_v_any(lf_vm m)
{
    int64_t a[LF_VW];
    int k, any = 0;
    memcpy(a, &m, sizeof a);
    for (k = 0; k < LF_VW; k++)
        any |= a[k] != 0;
    return any;
}

/* lf_exp_nonpos_inline (kernel.h), elementwise: the same operations in the
 * same order (LF_EXP_ESTRIN), hence the same bits. */
LF_VI lf_vd lf_v_exp_nonpos(lf_vd x)
{
    const double shift = 0x1.8p52, log2e = 1.4426950408889634;
    const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10;
    lf_vd t, k, r, r2, r4, r8, q0, q1, q2, q3, q4, q5, p;
    lf_vu bits;
    x = lf_v_sel(x < -708.0, lf_v_set1(-708.0), x);
    t = x * log2e + shift;
    k = t - shift;
    r = (x - k * ln2_hi) - k * ln2_lo;
    LF_EXP_ESTRIN(r, r2, r4, r8, q0, q1, q2, q3, q4, q5, p);
    bits = ((lf_vu)t + 1023u) << 52;
    return p * (lf_vd)bits;
}

#endif
